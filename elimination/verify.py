"""Is a user's relation among measured signals a consequence of the model?

``verify(model, "der(y1) + R/L*y1 - U/L")`` decides whether the relation holds
on the trajectories of the model, in two independent ways:

1. **exact** — the relation is reduced (differential pseudo-remainder) by the
   characteristic set of the whole model under the elimination ranking
   unknowns >> outputs >> inputs (:mod:`rpinn.elimination.methods.ritt`).
   Remainder zero: ``H·p`` lies in the differential ideal of the model for a
   product ``H`` of initials and separants, so ``p`` vanishes on every
   trajectory where ``H`` does not (the general component).
2. **numeric** — :func:`rpinn.elimination.check.vanishes` evaluates the
   relation at random points of model trajectories (exact Lie derivatives of
   the model). A relation that does not hold is non-zero there; the first
   such point is the *witness* (parameter values, states, known-signal jets).

The verdict is "holds" when the remainder is zero and the numeric test agrees,
"does not hold" when the remainder is non-zero and the numeric test finds a
witness. Disagreement (possible only in degenerate cases: a model whose
trajectories lie where an initial or separant vanishes, or a reducible
general component) is reported as an :class:`EliminationError`, never as a
verdict.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .arr import EliminationError, ModelError
from .budget import Budget, budget_exceeded
from .jets import constant, jet, jets_in
from .methods.base import EliminationProblem
from .model import Model

__all__ = ["Verdict", "parse", "verify"]


@dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`verify`.

    ``relation``: the parsed relation (numerator, ``= 0`` form);
    ``remainder``: its differential pseudo-remainder by the model's
    characteristic set (0 when it holds); ``io_equations``: the model's
    input–output equations it was reduced by; ``residuals``: relative value
    ``|r| / Σ|terms|`` at each numeric sample point; ``witness``: values at
    the first point where it does not vanish (``None`` when it holds),
    ``witness_value``: the relation's value there.
    """

    holds: bool
    relation: sp.Expr
    remainder: sp.Expr
    io_equations: tuple[sp.Expr, ...]
    residuals: tuple[float, ...]
    witness: dict[str, float] | None = None
    witness_value: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_text(self, text: str, system: str) -> str:
        """The ``rpinn verify`` report of the relation ``text`` on the model ``system``."""
        fmt = lambda x: f"{x:.10g}"
        n_io = len(self.io_equations)
        io = f"{n_io} input-output equation{'s' if n_io != 1 else ''}"
        if self.holds:
            lines = [f"holds: {text} on every trajectory of {system}", f"  relation: {self.relation} = 0",
                     f"  exact: reduces to zero modulo the characteristic set of the whole model ({io})"]
            if self.residuals:
                lines.append(f"  numeric: vanishes at {len(self.residuals)} sampled trajectory points "
                             f"(largest relative residual {max(self.residuals):.1e})")
            lines += [f"  note: {note}" for note in self.notes]
            return "\n".join(lines) + "\n"
        n_terms = len(self.remainder.as_ordered_terms())
        lines = [f"does not hold: {text} is not a consequence of {system}", f"  relation: {self.relation} = 0",
                 f"  exact: non-zero remainder ({n_terms} term{'s' if n_terms != 1 else ''}) modulo the "
                 f"characteristic set of the whole model ({io})",
                 "  numeric: relative residuals " + ", ".join(f"{r:.3g}" for r in self.residuals),
                 f"  witness (a point of a model trajectory; the relation is {fmt(self.witness_value)} there):"]
        lines += [f"    {name} = {fmt(value)}" for name, value in self.witness.items()]
        return "\n".join(lines) + "\n"


def parse(model: Model, text: str, *, where: str = "--arr") -> sp.Expr:
    """Parse a user relation, with fixes that speak of relations, not model files."""
    known = ", ".join(list(model.outputs) + list(model.inputs)) or "none"
    try:
        return model.parse_relation(text, where=where)
    except ModelError as exc:
        fix = exc.fix or ""
        if fix.startswith("declare"):
            fix = (f"a relation may use only the measured signals ({known}), their der(), and the "
                   f"parameters and constants of {model.name}")
        raise ModelError(exc.what, file=model.path, where=exc.where or where, fix=fix) from None


def verify(model: Model, text: str | sp.Expr, *, budget: Budget = Budget(), seed: int = 0,
           points: int = 3) -> Verdict:
    """Decide whether ``text`` (model expression syntax, or a parsed expression) holds on the model.

    Parameters
    ----------
    model : Model
    text : str or sympy.Expr
        ``"y1'' ..."`` is not accepted: write ``der(y1, 2)``. ``a = b`` means
        ``a - b = 0``.
    budget : Budget
        For the characteristic set of the whole model.
    seed, points : int
        Numeric sample points ``seed, …, seed + points - 1``.

    Returns
    -------
    Verdict

    Raises
    ------
    ModelError
        Bad relation (unknown symbol, with a did-you-mean; der of an unknown).
    EliminationError
        When the exact and the numeric test disagree, or the model's
        trajectories cannot be sampled for a witness.
    BudgetExceededError
        When the characteristic set does not fit the budget.
    """
    from .methods.ritt import Ritt, canonical_expr
    from .methods.ritt.reduction import reduce

    expr = parse(model, text) if isinstance(text, str) else sp.expand(text)
    known = frozenset(model.known_signals)
    orders = jets_in(expr, known)
    if expr != 0 and not expr.free_symbols:  # a non-zero number: never zero (and no ring element to reduce)
        raise ModelError(f"the relation is the constant {expr}: it never holds", where="--arr",
                         fix=f"write a relation among the measured signals of {model.name} "
                             f"({', '.join(list(model.outputs) + list(model.inputs))}) and their der()")
    top = max(orders.values(), default=0)
    if top > budget.max_order:  # the whole model would be prolonged past the order budget (memory blows up)
        worst = max(orders, key=orders.get)
        raise budget_exceeded("order", budget.max_order, where=f"verify on {model.name}", found=top,
                              detail=f": the relation needs der({worst}, {top})",
                              fix=f"write a relation of order at most {budget.max_order}")
    problem = EliminationProblem(model, "whole model", tuple(e.name for e in model.equations), None)
    cs = Ritt().characteristic_set(problem, budget, min_order=max(orders.values(), default=0) + 1,
                                   every_signal=True)
    ring, ranking = cs.ring, cs.ranking
    io = cs.io_elements()
    p = ring.primitive(ring.from_sympy(expr)) if expr != 0 else ring.zero()
    rem = reduce(ring, ranking, p, io, normalise=ring.primitive)
    exact_holds = rem.is_zero()
    remainder = sp.Integer(0) if exact_holds else canonical_expr(ring, rem)
    io_eqs = tuple(canonical_expr(ring, e.poly) for e in io)

    if expr == 0:
        return Verdict(True, expr, remainder, io_eqs, (), notes=("the relation is identically zero",))
    try:
        residuals, witness, value = _numeric(model, expr, seed, points)
    except EliminationError as exc:  # the model's trajectories cannot be sampled (e.g. high index)
        if exact_holds:
            return Verdict(True, expr, remainder, io_eqs, (),
                           notes=(f"numeric cross-check unavailable: {exc.what}",))
        raise EliminationError(
            f"the relation does not reduce to zero modulo the characteristic set, but no witness point "
            f"can be computed: {exc.what}", where=f"verify on {model.name}",
            fix=exc.fix or "check the relation by hand") from None
    numeric_holds = witness is None
    if exact_holds and numeric_holds:
        return Verdict(True, expr, remainder, io_eqs, residuals)
    if not exact_holds and not numeric_holds:
        return Verdict(False, expr, remainder, io_eqs, residuals, witness, value)
    if exact_holds:
        raise EliminationError(
            f"undecided: the relation reduces to zero modulo the characteristic set, but it is non-zero "
            f"(relative {max(residuals):.3g}) at a sampled model trajectory point",
            where=f"verify on {model.name}",
            fix="the model's trajectories may lie where an initial or separant vanishes; please report this")
    raise EliminationError(
        "undecided: the relation vanishes at every sampled trajectory point, but does not reduce to zero "
        "modulo the characteristic set (the general component may be reducible)",
        where=f"verify on {model.name}", fix="try more points (seed), or check the relation by hand")


def _numeric(model: Model, expr: sp.Expr, seed: int, points: int):
    """Residuals at ``points`` trajectory points, and the first witness (states included)."""
    from .check import ZERO, vanishes
    from .sampling import sample_jets

    result = vanishes(model, expr, seed=seed, points=points)
    residuals = tuple(result.residuals)
    if result.holds:
        return residuals, None, None
    i = next(k for k, r in enumerate(residuals) if r > ZERO)
    orders = jets_in(expr, frozenset(model.signals))
    vals = sample_jets(model, orders, seed + i)
    names = [constant(p) for p in model.parameters] + [jet(s, 0) for s in model.states]
    names += [jet(n, k) for n in model.known_signals for k in range(orders.get(n, 0) + 1)]
    witness = {s.name: float(sp.N(vals[s], 17)) for s in names if s in vals}
    value = float(sp.N(expr.xreplace(vals), 17))
    return residuals, witness, value
