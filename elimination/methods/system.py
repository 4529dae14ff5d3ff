"""Shared plumbing of the elimination methods (not a method itself).

- :func:`prolonged_system`: the MSO's equations differentiated as the
  structural plan says (or uniformly, for whole-model problems);
- :func:`time_limit`: enforce the seconds budget around calls that cannot
  poll a :class:`~rpinn.elimination.methods.base.Clock`;
- :func:`essential_part`: strip factors of an eliminant that are not part of
  the relation (constant content, spurious factors introduced by the leading
  coefficients of pivots);
- :func:`sort_relations`: the deterministic "smallest first" order.

How the time budget is enforced
-------------------------------
Pure-Python loops call ``Clock.check`` between steps. A single long sympy call
cannot poll, so :func:`time_limit` arms ``SIGALRM`` (``signal.setitimer``)
for the remaining seconds when running in the main thread of a POSIX process;
the handler raises :class:`BudgetExceededError` inside the sympy call. FLINT
calls run in C and are not interruptible, so the methods split their work
into many short FLINT calls (one resultant, one S-polynomial reduction) and
poll the clock between them; a call that may be long (a resultant whose
Sylvester expansion is large) runs in a forked child process through
:func:`bounded`, which is killed when the budget runs out. Outside the main
thread only the polling applies.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass

import sympy as sp

from ..arr import BudgetExceededError, EliminationError
from ..jets import jets_in, prolong, split
from ..model import Model
from .base import Clock, EliminationProblem


@dataclass(frozen=True)
class ProlongedSystem:
    """Polynomials ``D^k residual(e)`` of one problem, with their labels.

    ``labels[i] = (equation, k)``. ``unknown_jets`` / ``known_jets`` are the
    jet symbols occurring, sorted (name, order); ``coefficients`` are the
    parameter and constant symbols, sorted by name.
    """

    labels: tuple[tuple[str, int], ...]
    polys: tuple[sp.Expr, ...]
    unknown_jets: tuple[sp.Symbol, ...]
    known_jets: tuple[sp.Symbol, ...]
    coefficients: tuple[sp.Symbol, ...]


def _jet_sort_key(s: sp.Symbol):
    name, k = split(s)
    return (name, k)


def build_system(model: Model, orders: dict[str, tuple[int, ...]], clock: Clock) -> ProlongedSystem:
    """Prolong each equation ``e`` to the derivative orders ``orders[e]``."""
    labels, polys = [], []
    signals = model.signals
    for e in sorted(orders, key=lambda n: [q.name for q in model.equations].index(n)):
        ks = tuple(sorted(set(orders[e])))
        if not ks:
            continue
        clock.check_order(ks[-1], f"prolongation of {e}")
        ders = prolong(model.equation(e).residual, signals, ks[-1])
        for k in ks:
            clock.check(f"prolongation of {e}")
            clock.check_terms(ders[k], f"prolongation of {e}")
            labels.append((e, k))
            polys.append(ders[k])
    unknown = set(model.unknowns)
    known = set(model.known_signals)
    free = set().union(*(p.free_symbols for p in polys)) if polys else set()
    uj, kj, co = [], [], []
    for s in free:
        try:
            name, _k = split(s)
        except ValueError:
            name = s.name
        if s.name in model.parameters or s.name in model.constants:
            co.append(s)
        elif name in unknown:
            uj.append(s)
        elif name in known:
            kj.append(s)
        else:  # pragma: no cover - model.py guarantees roles
            raise EliminationError(f"symbol {s.name} has no role", where="prolongation",
                                   fix="this is a bug in rpinn; please report it")
    return ProlongedSystem(tuple(labels), tuple(polys), tuple(sorted(uj, key=_jet_sort_key)),
                           tuple(sorted(kj, key=_jet_sort_key)), tuple(sorted(co, key=lambda s: s.name)))


def prolonged_system(problem: EliminationProblem, clock: Clock) -> ProlongedSystem:
    """The problem's equations prolonged as its differentiation plan says."""
    plan = problem.plan
    if plan is None:
        raise EliminationError("this method needs a differentiation plan (an MSO from structural analysis)",
                               where=problem.name, fix="pass an MSO, or use a method that supports --whole-model")
    orders = {}
    for e in problem.equations:
        ks = plan.jets.get(e)
        if ks is None:
            ks = tuple(range(plan.equation_orders.get(e, 0) + 1))
        orders[e] = tuple(ks)
    return build_system(problem.model, orders, clock)


def uniform_system(problem: EliminationProblem, order: int, clock: Clock) -> ProlongedSystem:
    """Every equation of the problem with its derivatives up to ``order`` (no planning)."""
    return build_system(problem.model, {e: tuple(range(order + 1)) for e in problem.equations}, clock)


@contextmanager
def time_limit(clock: Clock, stage: str):
    """Raise :class:`BudgetExceededError` if the block runs past the clock's budget.

    Uses ``SIGALRM`` in the main thread (interrupts pure-Python sympy code);
    elsewhere it only checks before and after the block.
    """
    clock.check(stage)
    remaining = clock.budget.seconds - clock.elapsed()
    usable = (threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
              and signal.getitimer(signal.ITIMER_REAL)[0] == 0)
    if not usable:
        yield
        clock.check(stage)
        return

    def _alarm(_sig, _frame):
        raise BudgetExceededError(f"time budget of {clock.budget.seconds:g} s exceeded during {stage}",
                                  where=clock.what, fix="raise it with --budget-seconds, or try another --method")

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, max(remaining, 1e-3))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    clock.check(stage)


def relation_size(expr: sp.Expr, model: Model) -> tuple:
    """Sort key: lowest total signal order, then highest order, then fewest terms."""
    orders = jets_in(expr, frozenset(model.known_signals))
    return (sum(orders.values()), max(orders.values(), default=0), len(sp.Add.make_args(expr)))


def sort_relations(exprs: list[sp.Expr], model: Model) -> list[sp.Expr]:
    """Distinct relations, smallest first (deterministic: ties keep the input order)."""
    if len(exprs) <= 1:
        return list(exprs)
    seen, out = set(), []
    for e in sorted(exprs, key=lambda x: relation_size(x, model)):
        if e not in seen:
            seen.add(e)
            out.append(e)
    return out


def _budget_error(clock: Clock, stage: str) -> BudgetExceededError:
    return BudgetExceededError(f"time budget of {clock.budget.seconds:g} s exceeded during {stage}",
                               where=clock.what, fix="raise it with --budget-seconds, or try another --method")


def bounded(fn, clock: Clock, stage: str, ctx):
    """``fn()`` (returning a list of FLINT polynomials of context ``ctx``) within the clock's remaining time.

    Runs in a forked child process so that an uninterruptible C call can be
    abandoned (the child is killed) when the seconds budget runs out. Where
    ``fork`` is unavailable, ``fn()`` runs inline and the clock is checked
    after it.
    """
    clock.check(stage)
    if not hasattr(os, "fork") or threading.current_thread() is not threading.main_thread():
        out = fn()
        clock.check(stage)
        return out
    mp = multiprocessing.get_context("fork")
    recv, send = mp.Pipe(duplex=False)

    def child():
        try:
            send.send(("ok", [[(tuple(int(e) for e in m), int(c)) for m, c in zip(poly.monoms(), poly.coeffs())]
                              for poly in fn()]))
        except BaseException as exc:  # pragma: no cover - reported to the parent
            send.send(("error", repr(exc)))
        finally:
            send.close()

    proc = mp.Process(target=child, daemon=True)
    proc.start()
    send.close()
    try:
        remaining = clock.budget.seconds - clock.elapsed()
        if not recv.poll(max(remaining, 0.0)):
            raise _budget_error(clock, stage)
        status, payload = recv.recv()
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        recv.close()
    if status != "ok":
        raise EliminationError(f"{stage} failed: {payload}", where=clock.what,
                               fix="this is a bug in rpinn or FLINT; please report it")
    return [ctx.from_dict(dict(terms)) for terms in payload]
