"""The prolonged system of an elimination problem, and the order of its relations.

- :func:`prolonged_system`: the MSO's equations differentiated as the
  structural plan says; :func:`uniform_system`: every equation to one order
  (whole-model problems);
- :func:`relation_size` / :func:`sort_relations`: the deterministic
  "smallest first" order of relations, used by every method and by
  :func:`rpinn.elimination.derive.derive`.

The budgets (clock, deadlines, the forked child) are in
:mod:`rpinn.elimination.budget`.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..arr import EliminationError
from ..budget import Clock
from ..jets import jets_in, prolong, split
from ..model import Model
from .base import EliminationProblem

__all__ = ["ProlongedSystem", "build_system", "prolonged_system", "uniform_system", "relation_size",
           "sort_relations"]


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


def jet_sort_key(s: sp.Symbol) -> tuple[str, int]:
    """``(name, order)`` of a jet symbol."""
    return split(s)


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
    return ProlongedSystem(tuple(labels), tuple(polys), tuple(sorted(uj, key=jet_sort_key)),
                           tuple(sorted(kj, key=jet_sort_key)), tuple(sorted(co, key=lambda s: s.name)))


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
