"""``--method auto``: a portfolio of the registered methods, tried in turn on each problem.

For each problem (an MSO, or the whole model) :class:`Portfolio` puts the
methods of :data:`~.base.REGISTRY` in an order chosen from a cheap cost
estimate of the problem (:func:`estimate`), gives each one a share of the
problem's time budget, and :func:`rpinn.elimination.derive.derive` runs them in
that order until one returns a relation. The ARR records which method gave it
and why the earlier ones failed (``method`` and ``attempts`` in the bundle:
``docs/arr-format.md``).

The cost estimate
-----------------
It reads the prolonged system of the MSO (the structural plan's ``D^k e``, the
same polynomials every method starts from): ``v`` unknown jets, ``n`` known
jets and coefficients, and the degree ``d_i`` of each polynomial in the
unknown jets. Two textbook bounds give the order of magnitude (``log10`` of
the number of monomial operations) of each method:

- ``groebner``: a Gröbner basis is a row echelon form of the Macaulay matrix
  up to the degree of regularity, bounded by ``D = 1 + Σ (d_i - 1)``
  (Lazard 1983); that matrix has about ``C(v + D, D)`` columns and the
  elimination costs about their square: ``2 log10 C(v + D, D)``.
- ``derivation`` (successive resultants) and ``ritt`` (pseudo-division by a
  triangular chain): the eliminant has degree at most the Bézout number
  ``B = Π d_i`` in what remains, so at most ``C(n + B, B)`` terms, built in
  ``v`` elimination steps: ``log10 C(n + B, B) + log10 (v + 1)``. The bound
  does not tell the two apart.

Methods are sorted by their estimates rounded to whole decades (the bounds
are orders of magnitude, not predictions), ties broken by
:data:`PREFERENCE`. A linear system (every ``d_i = 1``) gives every method a
small estimate, so the preference decides there; on a strongly non-linear
MSO the Bézout bound grows much faster than the Macaulay one, so ``groebner``
comes first, then ``ritt`` and ``derivation`` in the preference's order. Whole-model problems
(``plan is None``) have no structural plan to estimate from; there the
methods that return a complete set of input–output equations come first
(:data:`~.base.DEFAULT_WHOLE_MODEL`: ``ritt``, then ``groebner``, whose
whole-model run stops at the first order that gives a relation).

Budget shares
-------------
The attempts share the problem's ``Budget.seconds``: attempt ``i`` of the
remaining ones gets the time left times ``w_i / Σ_{j ≥ i} w_j`` with weights
``2, 1, 1, …`` (:data:`WEIGHTS`): the first method half the budget, the
second half of what is left, the last all that is left; time a method does
not use goes to the next. The term and order budgets apply to each attempt
whole. Which ARR is chosen therefore does not depend on the machine's speed,
except where an attempt runs out of time (then a later method may give the
ARR, and the bundle says so in the ARR's ``attempts``).

References
----------
D. Lazard, "Gröbner bases, Gaussian elimination and resolution of systems of
algebraic equations", EUROCAL 1983, LNCS 162, 146–156 (the Macaulay-matrix
bound). D. Cox, J. Little, D. O'Shea, *Using Algebraic Geometry*, Springer
1998, ch. 3 (resultants and the Bézout bound).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from ..arr import EliminationError
from ..budget import Budget, Clock, time_limit
from .base import DEFAULT_WHOLE_MODEL, REGISTRY, EliminationMethod, EliminationProblem
from .system import prolonged_system

__all__ = ["Portfolio", "AUTO", "Features", "features", "estimate", "PREFERENCE", "WEIGHTS"]

#: the name of the portfolio (``--method auto``)
AUTO = "auto"
#: tie-break between methods of equal estimated cost: measured, fastest first (``bench/derive_methods.py``:
#: groebner on most bundled systems, then ritt; ``bench/portfolio.py`` on the literature models)
PREFERENCE = ("groebner", "ritt", "derivation")
#: budget weights of the attempts, first to last (the last weight repeats)
WEIGHTS = (2, 1)
#: registered methods the default portfolio leaves out (``--method NAME`` or ``Portfolio(methods=...)`` runs them):
#: ``interpolation`` repeats an inner method at many specialised points, and is only worth it where that
#: method fails on the symbolic parameters
OPT_IN = ("interpolation",)
#: share of the problem's time budget the cost estimate may take (it prolongs the equations)
ESTIMATE_SHARE = 0.1


@dataclass(frozen=True)
class Features:
    """What the cost estimate reads from a prolonged system."""

    unknown_jets: int
    known: int
    degrees: tuple[int, ...]

    @property
    def macaulay_degree(self) -> int:
        """``1 + Σ (d_i - 1)``: Lazard's bound on the degree of regularity."""
        return 1 + sum(max(d, 1) - 1 for d in self.degrees)

    @property
    def log10_bezout(self) -> float:
        """``log10 Π d_i``: the Bézout bound on the eliminant's degree."""
        return sum(math.log10(max(d, 1)) for d in self.degrees)


def _log10_binomial(n: int, b: float) -> float:
    """``log10 C(n + b, n) = Σ_{i ≤ n} log10 (1 + b / i)`` (exact for a huge ``b`` too)."""
    return sum(math.log10(1 + b / i) for i in range(1, n + 1))


def features(problem: EliminationProblem, clock: Clock) -> Features:
    """The features of an MSO problem's prolonged system (the plan's ``D^k e``)."""
    system = prolonged_system(problem, clock)
    unknowns = system.unknown_jets
    degrees = []
    for p in system.polys:
        clock.check("cost estimate")
        degrees.append(sp.Poly(p, *unknowns).total_degree() if unknowns else 0)
    return Features(len(unknowns), len(system.known_jets) + len(system.coefficients), tuple(degrees))


def estimate(method: str, f: Features) -> float:
    """``log10`` of the estimated number of monomial operations of ``method`` (module docstring)."""
    v = f.unknown_jets
    if method == "groebner":
        return 2 * _log10_binomial(v, f.macaulay_degree)
    bezout = 10 ** min(f.log10_bezout, 300.0)
    return _log10_binomial(f.known, bezout) + math.log10(v + 1)  # derivation, ritt (and any later method)


class Portfolio:
    """``--method auto``: every registered method, tried in turn (see the module docstring).

    Parameters
    ----------
    methods : sequence of str, optional
        The methods to try (names of :data:`~.base.REGISTRY`); default: all but :data:`OPT_IN`.
    """

    name = AUTO
    whole_model = True

    def __init__(self, methods=None):
        names = sorted(m for m in REGISTRY if m not in OPT_IN) if methods is None else list(dict.fromkeys(methods))
        bad = [m for m in names if m not in REGISTRY]
        if bad or not names:
            raise EliminationError(f"unknown method {bad[0]!r} in the portfolio" if bad else "an empty portfolio",
                                   where="--method auto", fix=f"use some of {', '.join(sorted(REGISTRY))}")
        self.methods = tuple(names)

    def __repr__(self) -> str:
        return f"Portfolio(methods={self.methods!r})"

    def provenance(self) -> dict:
        """``{"method": "auto", "options": {...}}`` (JSON-ready, sorted keys)."""
        return {"method": AUTO, "options": {"methods": list(self.methods),
                                            "preference": [m for m in PREFERENCE if m in self.methods],
                                            "weights": list(WEIGHTS)}}

    def order(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[tuple[EliminationMethod, float | None]]:
        """The methods to try on ``problem``, first to last, with their cost estimates (None: not estimated)."""
        rank = {m: (PREFERENCE.index(m) if m in PREFERENCE else len(PREFERENCE), m) for m in self.methods}
        if problem.plan is None:
            able = [m for m in self.methods if REGISTRY[m].whole_model]
            if not able:
                raise EliminationError("no method of the portfolio can eliminate a whole model",
                                       where="--whole-model", fix="add ritt or groebner to the portfolio")
            first = [m for m in DEFAULT_WHOLE_MODEL if m in able]
            names = first + sorted((m for m in able if m not in first), key=rank.__getitem__)
            return [(REGISTRY[m](), None) for m in names]
        clock = Clock(Budget(seconds=budget.seconds * ESTIMATE_SHARE, max_order=budget.max_order,
                             max_terms=budget.max_terms), f"cost estimate of {problem.name}")
        try:
            with time_limit(clock, "cost estimate"):
                f = features(problem, clock)
        except EliminationError:  # no estimate in the time allowed (or no prolongation): the preference order
            return [(REGISTRY[m](), None) for m in sorted(self.methods, key=rank.__getitem__)]
        costs = {m: estimate(m, f) for m in self.methods}
        names = sorted(self.methods, key=lambda m: (math.floor(costs[m] + 0.5), rank[m]))
        return [(REGISTRY[m](), costs[m]) for m in names]


def shares(left: float, count: int, index: int) -> float:
    """Seconds for attempt ``index`` (0-based) of ``count`` when ``left`` seconds remain (:data:`WEIGHTS`)."""
    weights = [WEIGHTS[min(i, len(WEIGHTS) - 1)] for i in range(count)]
    return left * weights[index] / sum(weights[index:])
