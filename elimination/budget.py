"""Budgets of the symbolic engine: limits, the clock, deadlines, the forked child, one message builder.

- :class:`Budget`: the limits of one elimination (seconds, prolongation
  order, expression size);
- :class:`Clock`: the wall-clock budget of one run, polled in loops;
- :func:`time_limit`: a deadline around a long sympy call that cannot poll;
- :func:`bounded`: an uninterruptible FLINT call run in a forked child that is
  killed when the seconds run out;
- :func:`budget_exceeded`: the one builder of every
  :class:`~rpinn.elimination.arr.BudgetExceededError` raised by the engine
  (elimination methods and structural analysis), so that the messages and
  fixes read alike; :func:`budget_predicted` for a step refused before it
  starts because it is *predicted* to overrun (what was predicted, not
  "exceeded").

How the time budget is enforced
-------------------------------
Pure-Python loops call :meth:`Clock.check` between steps. A single long sympy
call cannot poll, so :func:`time_limit` arms ``SIGALRM``
(``signal.setitimer``) for the remaining seconds when running in the main
thread of a POSIX process; the handler raises the budget error inside the
sympy call. FLINT calls run in C and are not interruptible, so the methods
split their work into many short FLINT calls and poll the clock between them;
a call that may be long runs in a forked child process through
:func:`bounded`. Outside the main thread only the polling applies.

Above all of this, :func:`rpinn.elimination.derive.derive` runs every method
attempt in a forked child that is killed at the deadline
(:func:`rpinn.elimination.runner.run_killable`), so the time budget holds
even where a method's own polling cannot stop it.

>>> str(budget_exceeded("seconds", 2, where="ritt on MSO1", stage="reduction"))
'ritt on MSO1: time budget of 2 s exceeded during reduction — raise it with --budget-seconds, or try another --method'
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass

import sympy as sp

from .arr import BudgetExceededError, EliminationError

__all__ = ["Budget", "Clock", "budget_exceeded", "budget_predicted", "time_limit", "bounded"]

#: the fix offered for each exhausted resource (``budget_exceeded``'s ``resource``)
FIXES = {
    "seconds": "raise it with --budget-seconds, or try another --method",
    "terms": "raise it with --max-terms, or try another --method",
    "order": "raise it with --max-order if the model really needs it",
}


def budget_exceeded(resource: str, limit: float | None = None, *, where: str, found=None, stage: str = "",
                    detail: str = "", fix: str | None = None) -> BudgetExceededError:
    """The budget error of the engine (returned, for the caller to raise).

    Parameters
    ----------
    resource : {"seconds", "terms", "order"} or str
        What ran out. The three known resources get a standard message; any
        other string is the message itself (``detail`` is appended).
    limit : float, optional
        The budget's value (seconds, terms, order).
    where : str
        The problem (e.g. ``"ritt on MSO2"``).
    found : optional
        The value that exceeded the limit (terms, order); without it the
        message omits the comparison.
    stage : str
        The step that ran out (``" during <stage>"``).
    detail : str
        Appended verbatim (e.g. ``": x needed to order 9"``).
    fix : str, optional
        Default: :data:`FIXES` of the resource.

    Returns
    -------
    BudgetExceededError
    """
    during = f" during {stage}" if stage else ""
    if resource == "seconds":
        what = f"time budget of {limit:g} s exceeded{detail}{during}"
    elif resource == "terms":
        what = f"expression size budget exceeded: {found} terms > {limit}{during}{detail}"
    elif resource == "order":
        head = "prolongation order budget exceeded"
        what = (f"{head}: order {found} > {limit}" if found is not None else head) + f"{during}{detail}"
    else:
        what = f"{resource}{during}{detail}"
    return BudgetExceededError(what, where=where, fix=fix or FIXES.get(resource))


def budget_predicted(predicted: float, left: float, limit: float, *, where: str, step: str,
                     fix: str | None = None) -> BudgetExceededError:
    """The error of a step refused *before* it starts because it is predicted to overrun the time budget.

    >>> str(budget_predicted(3.2, 1.5, 2, where="ritt on MSO1", step="the next pseudo-division"))
    'ritt on MSO1: predicted 3.2 s for the next pseudo-division > the 1.5 s left of the 2 s time budget (refused before starting) — raise it with --budget-seconds, or try another --method'
    """
    what = (f"predicted {predicted:.2g} s for {step} > the {max(left, 0.0):.2g} s left of the {limit:g} s "
            f"time budget (refused before starting)")
    return BudgetExceededError(what, where=where, fix=fix or FIXES["seconds"])


@dataclass(frozen=True)
class Budget:
    """Limits for one elimination; exceeding one raises :class:`BudgetExceededError`.

    Parameters
    ----------
    seconds : float
        Wall-clock seconds per problem (MSO or whole model).
    max_order : int
        Highest prolongation order of any equation.
    max_terms : int
        Largest intermediate polynomial (number of terms).
    """

    seconds: float = 60.0
    max_order: int = 8
    max_terms: int = 50_000

    def __post_init__(self):
        if not self.seconds >= 0:
            raise ValueError(f"Budget.seconds must be >= 0, got {self.seconds!r}")
        if self.max_order < 0 or self.max_terms < 1:
            raise ValueError(f"Budget.max_order must be >= 0 and max_terms >= 1, got {self.max_order!r}, "
                             f"{self.max_terms!r}")


class Clock:
    """Wall-clock budget shared by one run; call :meth:`check` in loops.

    Parameters
    ----------
    budget : Budget
    what : str
        The problem, named in every budget error (``where``).
    """

    def __init__(self, budget: Budget, what: str):
        self.budget = budget
        self.what = what
        self.start = time.perf_counter()

    def elapsed(self) -> float:
        """Seconds since the clock started."""
        return time.perf_counter() - self.start

    def remaining(self) -> float:
        """Seconds left (negative once the budget is spent)."""
        return self.budget.seconds - self.elapsed()

    def exceeded(self, stage: str = "", detail: str = "") -> BudgetExceededError:
        """The time-budget error of this clock (for the caller to raise)."""
        return budget_exceeded("seconds", self.budget.seconds, where=self.what, stage=stage, detail=detail)

    def check(self, stage: str = "") -> None:
        """Raise the time-budget error when the seconds are spent."""
        if self.elapsed() > self.budget.seconds:
            raise self.exceeded(stage)

    def check_terms(self, expr: sp.Expr, stage: str = "") -> None:
        """Raise the size-budget error when ``expr`` has too many terms."""
        self.check_size(len(sp.Add.make_args(expr)), stage)

    def check_size(self, n: int, stage: str = "") -> None:
        """Raise the size-budget error when ``n`` terms exceed the budget."""
        if n > self.budget.max_terms:
            raise budget_exceeded("terms", self.budget.max_terms, found=n, where=self.what, stage=stage)

    def check_order(self, order: int, stage: str = "") -> None:
        """Raise the order-budget error when ``order`` exceeds the budget."""
        if order > self.budget.max_order:
            raise budget_exceeded("order", self.budget.max_order, found=order, where=self.what, stage=stage)


@contextmanager
def time_limit(clock: Clock, stage: str):
    """Raise the time-budget error if the block runs past the clock's budget.

    Uses ``SIGALRM`` in the main thread (interrupts pure-Python sympy code);
    elsewhere it only checks before and after the block.
    """
    clock.check(stage)
    usable = (threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
              and signal.getitimer(signal.ITIMER_REAL)[0] == 0)
    if not usable:
        yield
        clock.check(stage)
        return

    def alarm(_sig, _frame):
        raise clock.exceeded(stage)

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, max(clock.remaining(), 1e-3))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    clock.check(stage)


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
        if not recv.poll(max(clock.remaining(), 0.0)):
            raise clock.exceeded(stage)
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
