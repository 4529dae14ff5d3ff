"""Ritt–Wu characteristic sets: differential elimination by pseudo-division.

The problem's equations (one MSO, or the whole model) are brought into one
exact polynomial ring of jets (:class:`rpinn.elimination.ring.JetRing`),
ranked with the unknowns above the outputs above the inputs (orderly inside
each block, parameters and constants in the base field), and a characteristic
set is computed by the Ritt–Wu loop with Rosenfeld–Gröbner-style splitting
(:func:`rpinn.elimination.methods.ritt.charset.decompose`), and the chain of
the generic component is kept. Its elements free of unknowns are the
input–output relations (ARRs): each lies in ``[F] : H^∞``, so it holds on every
trajectory of the model along which the initials and separants do not vanish. The method never chooses a root: a non-linear
unknown is eliminated by pseudo-division, with the initial and separant as
multipliers.

The structural plan is not used (the method stands alone); the prolongation
orders follow from the reduction itself and are bounded by the budget.

References
----------
J. F. Ritt, *Differential Algebra*, AMS, 1950, ch. I and V.
Wu Wen-tsün, "Basic principles of mechanical theorem proving in elementary
geometries", J. Automated Reasoning 2 (1986) 221–252.
F. Boulier et al., "Computing representations for radicals of finitely
generated differential ideals", AAECC 20 (2009) 73–121 (rankings, io-equations).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ...arr import EliminationError
from ...budget import Budget, Clock, budget_exceeded, budget_predicted
from ...canonical import canonical_of
from ...jets import jets_in
from ...ring import JetRing, OrderOverflow
from ..base import EliminationMethod, EliminationProblem, register
from . import charset
from .charset import BranchLimit, Hooks, Inconsistent, decompose
from .ranking import Ranking
from .reduction import ChainElement

__all__ = ["Ritt", "RittOptions", "CharacteristicSet", "canonical_expr", "problem_polynomials", "problem_roles",
           "PRODUCTS_PER_SECOND"]


#: optimistic speed of FLINT sparse multiplication; a step that would overrun the time budget even
#: at this speed is refused before it starts (FLINT calls cannot be interrupted)
PRODUCTS_PER_SECOND = 5e6


def problem_polynomials(problem: EliminationProblem) -> list[tuple[str, sp.Expr]]:
    """``(equation name, residual)`` of the problem's equations (all of the model for whole-model)."""
    model = problem.model
    names = problem.equations or tuple(e.name for e in model.equations)
    return [(n, model.equation(n).residual) for n in names]


def problem_roles(problem: EliminationProblem, residuals) -> tuple[list[str], list[str], list[str], list[str]]:
    """Unknowns, outputs, inputs and coefficients that occur in the problem, in model order."""
    model = problem.model
    present = set()
    for _n, r in residuals:
        present |= set(jets_in(r, model.signals))
    unknowns = [u for u in model.unknowns if u in present]
    outputs = [y for y in model.outputs if y in present]
    inputs = [u for u in model.inputs if u in present]
    free = {s.name for _n, r in residuals for s in r.free_symbols}
    coeffs = [p for p in model.parameters if p in free] + [c for c in model.constants if c in free]
    return unknowns, outputs, inputs, coeffs


def canonical_expr(ring: JetRing, poly) -> sp.Expr:
    """Canonical form (:func:`rpinn.elimination.canonical.canonical`) of a chain polynomial.

    The content over the coefficients (integers, parameters, constants) is
    removed in full, then :func:`~rpinn.elimination.canonical.canonical_of`
    (the FLINT fast path of the canonical form) applies.
    """
    return canonical_of(ring, ring.primitive(poly, full=True))


@dataclass(frozen=True)
class CharacteristicSet:
    """A chain (ascending by rank) with the ring and ranking it lives in."""

    chain: list[ChainElement]
    ring: JetRing
    ranking: Ranking
    unknowns: tuple[str, ...]

    def io_elements(self) -> list[ChainElement]:
        """The chain elements free of unknowns: the input–output relations."""
        unknown = set(self.unknowns)
        return [e for e in self.chain if not (self.ring.signals_in(e.poly) & unknown)]


@dataclass(frozen=True)
class RittOptions:
    """Options of :class:`Ritt`.

    Parameters
    ----------
    factor : bool
        Factor every remainder and split (on its factors, and on initials
        and separants that may vanish), returning the generic component's
        relations (:mod:`.charset`); ``False``: one chain, no factoring, every
        element in the differential ideal ``[F]`` itself.
    """

    factor: bool = True

    def __post_init__(self):
        if not isinstance(self.factor, bool):
            raise ValueError(f"ritt option factor must be true or false, got {self.factor!r}")


@register
class Ritt(EliminationMethod):
    """Ritt–Wu characteristic set under the elimination ranking unknowns >> outputs >> inputs."""

    name = "ritt"
    whole_model = True
    Options = RittOptions

    def eliminate(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[sp.Expr]:
        result = self.characteristic_set(problem, budget)
        io = result.io_elements()
        if not io:
            raise EliminationError(
                "the characteristic set has no element free of unknowns: the equations determine the "
                "unknowns without any redundancy", where=f"ritt on {problem.name}",
                fix="use an MSO from `rpinn structure`, or add a measured output")
        return [canonical_expr(result.ring, e.poly) for e in io]

    def characteristic_set(self, problem: EliminationProblem, budget: Budget = Budget(), *,
                           min_order: int = 0, every_signal: bool = False):
        """The characteristic set of the problem (chain, ring, ranking, unknowns).

        ``min_order``: allocate jets at least up to this order (for reducing
        other relations in the same ring afterwards); ``every_signal``: put
        every known signal, parameter and constant of the model in the ring,
        not only those of the problem's equations.
        """
        clock = Clock(budget, f"ritt on {problem.name}")
        residuals = problem_polynomials(problem)
        unknowns, outputs, inputs, coeffs = problem_roles(problem, residuals)
        if every_signal:
            model = problem.model
            outputs, inputs = list(model.outputs), list(model.inputs)
            coeffs = list(model.parameters) + list(model.constants)
        signals = unknowns + outputs + inputs
        eq_order = max((k for _n, r in residuals for k in jets_in(r, set(signals)).values()), default=0)
        cap = max(eq_order + budget.max_order + 1, min_order)
        top = min(cap, max(eq_order + len(unknowns) + 2, min_order))

        def size(poly, stage):
            clock.check_size(len(poly), stage)

        def work(n):
            remaining = clock.remaining()
            if n > PRODUCTS_PER_SECOND * max(remaining, 0.0):
                raise budget_predicted(n / PRODUCTS_PER_SECOND, remaining, budget.seconds, where=clock.what,
                                       step=f"the next pseudo-division step (about {n:.2g} monomial products)")

        hooks = Hooks(tick=clock.check, size=size, work=work,
                      order=lambda j: clock.check_order(j, "prolongation of a chain element"))
        while True:
            ring = JetRing(signals, top, coeffs)
            ranking = Ranking(ring, (tuple(unknowns), tuple(outputs), tuple(inputs)))
            try:
                system = [ring.from_sympy(r) for _n, r in residuals]
                branches = decompose(ring, ranking, system, hooks, factor=self.factor)
                chain = _generic(ring, branches, problem.model, tuple(unknowns))
                return CharacteristicSet(chain, ring, ranking, tuple(unknowns))
            except OrderOverflow as exc:
                if top >= cap:
                    raise budget_exceeded("order", where=clock.what,
                                          detail=f": {exc.name} needed to order {exc.order}") from None
                top = min(cap, 2 * top)
            except BranchLimit as exc:
                raise budget_exceeded(f"splitting needed more than {charset.MAX_BRANCHES} branches",
                                      where=clock.what, detail=f" ({exc.n} opened)",
                                      fix="try another --method, or ritt with factor: false") from None
            except Inconsistent as exc:
                raise EliminationError(
                    f"the equations are inconsistent: they imply {ring.to_sympy(exc.poly)} = 0",
                    where=clock.what, fix="check the model equations (signs, a missing term)") from None


def _generic(ring: JetRing, branches, model, unknowns) -> list[ChainElement]:
    """The chain of the generic component among the kept branches (most generic first).

    The first branch is the generic one unless others tie with it on
    ``(dimension, order)`` or it needed an "initial or separant = 0"
    assumption; then the branches' relations free of unknowns are tested at
    sample points of the model's trajectories (exact where the model allows,
    :func:`rpinn.elimination.methods.factors.vanishing_table`), and the first
    branch whose relations all vanish there is taken. When the model cannot be
    sampled the first branch is taken.
    """
    best = branches[0]
    ties = [b for b in branches if b.key(ring) == best.key(ring)]
    if len(ties) == 1 and best.zero_split == 0:
        return best.chain
    from ..factors import vanishing_table
    unknown = set(unknowns)
    for b in ties + [b for b in branches if b not in ties]:
        io = [e.poly for e in b.chain if not (ring.signals_in(e.poly) & unknown)]
        if not io:
            continue
        table = vanishing_table(ring, io, model)
        if table is None:
            return best.chain
        if all(all(row) for row in table):
            return b.chain
    return best.chain
