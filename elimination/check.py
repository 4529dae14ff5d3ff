"""Numeric vanishing test of a relation on trajectories of a model.

A relation ``r(y, u, λ) = 0`` is an ARR of a model when it holds on *every*
trajectory. We test this at random points of the model's jet space: draw the
parameters, the states and the input jets; compute the algebraic variables and
every output jet from the model itself, order by order (the k-th time
derivative of the model equations is linear in the new jets
``x^(k+1), z^(k), y^(k)`` for ``k >= 1``, so each order is one exact linear
solve; at order 0 a system that is non-linear in its algebraic variables is
solved numerically with 50 digits); then evaluate ``r`` there. With exact
rational samples a true ARR evaluates to exactly zero; with 50-digit samples
it vanishes to ~1e-45 relative to the size of its terms. A relation that only
*looks* right (wrong sign, wrong parameter) is of order one there.

The point values are exact (sympy ``Rational``) wherever the model allows, so
the test is decisive, not a tolerance game. The points come from the one
sampler of jet points, :mod:`rpinn.elimination.sampling`.

References
----------
The output-jet construction is the Lie-derivative (successive derivation)
view of the paper, Section III-A, eqs. (2)–(8).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .jets import constant, jet, jets_in
from .model import Model
from .sampling import sample_jets

__all__ = ["ZERO", "PERTURB", "CheckResult", "vanishes", "check_bundle", "evaluate", "is_zero", "relative"]

#: relative size below which a value counts as zero (50-digit samples)
ZERO = 1e-25
#: relative size of the parameter perturbation in the sensitivity test
PERTURB = sp.Rational(1, 7)


@dataclass(frozen=True)
class CheckResult:
    """Outcome of :func:`vanishes`.

    ``residuals[i]``: ``|r| / Σ|terms of r|`` at point ``i``;
    ``holds``: all residuals are zero (to 50-digit rounding);
    ``sensitive[p]``: perturbing parameter ``p`` by 1/7 makes ``r`` non-zero
    at some point; ``witness``: the known jets and parameters of the first
    point where ``r`` does not vanish (``None`` when it holds); ``zero[i]``:
    ``r`` vanishes at point ``i`` (exactly with rational samples — a tiny
    non-zero exact value is *not* zero, whatever ``residuals[i]`` says).
    """

    holds: bool
    residuals: tuple[float, ...]
    sensitive: dict[str, bool] = field(default_factory=dict)
    witness: dict[str, float] | None = None
    zero: tuple[bool, ...] = ()

    @property
    def ok(self) -> bool:
        """Holds on the model and is sensitive to every parameter it involves."""
        return self.holds and all(self.sensitive.values())


def evaluate(expr_terms: tuple[sp.Expr, ...], vals: dict) -> tuple[bool, float]:
    """``(is zero, |Σ terms| / Σ |terms|)`` at ``vals``.

    With exact rational values "zero" is exact; with 50-digit values it is a
    relative size below :data:`ZERO`.
    """
    values = [t.xreplace(vals) for t in expr_terms]
    total = sp.Add(*values)
    if total == 0:
        return True, 0.0
    scale = sum(abs(sp.N(v, 50)) for v in values)
    rel = float("inf") if scale == 0 else float(abs(sp.N(total, 50)) / scale)
    if total.is_Rational:
        return False, rel
    return rel <= ZERO, rel


def relative(expr_terms: tuple[sp.Expr, ...], vals: dict) -> float:
    """Relative size of the relation at ``vals`` (0.0 exactly when it vanishes exactly)."""
    return evaluate(expr_terms, vals)[1]


def is_zero(expr_terms: tuple[sp.Expr, ...], vals: dict) -> bool:
    return evaluate(expr_terms, vals)[0]


def vanishes(model: Model, expr: sp.Expr, *, seed: int = 0, points: int = 3) -> CheckResult:
    """Does ``expr = 0`` hold on trajectories of ``model``? (numeric test)

    Parameters
    ----------
    model : Model
    expr : sympy.Expr
        A polynomial in known-signal jets (``jets.jet``), parameter and
        constant symbols (``jets.constant``).
    seed, points : int
        Points ``seed, seed+1, …`` are drawn with :func:`sample_jets`.

    Returns
    -------
    CheckResult
    """
    expr = sp.expand(expr)
    terms = sp.Add.make_args(expr)
    orders = jets_in(expr, frozenset(model.signals))
    params = sorted(s.name for s in expr.free_symbols if s.name in model.parameters)
    residuals, witness, holds, zeros = [], None, True, []
    sensitive = {p: False for p in params}
    for i in range(points):
        vals = sample_jets(model, orders, seed + i)
        zero, rel = evaluate(terms, vals)
        residuals.append(rel)
        zeros.append(zero)
        holds = holds and zero
        if not zero and witness is None:
            names = {jet(n, k) for n, top in orders.items() for k in range(top + 1)} | \
                {constant(p) for p in params}
            witness = {s.name: float(sp.N(vals[s], 17)) for s in sorted(names, key=lambda s: s.name)
                       if s in vals}
        for p in params:
            if not sensitive[p]:
                moved = dict(vals)
                moved[constant(p)] = vals[constant(p)] * (1 + PERTURB)
                sensitive[p] = not is_zero(terms, moved)
    return CheckResult(holds=holds, residuals=tuple(residuals),
                       sensitive=sensitive, witness=witness, zero=tuple(zeros))


def check_bundle(model: Model, bundle, *, seed: int = 0, points: int = 3) -> dict[str, CheckResult]:
    """:func:`vanishes` for every ARR of a bundle, by ARR name."""
    from .bridge import to_sympy

    return {a.name: vanishes(model, to_sympy(a.expr), seed=seed, points=points) for a in bundle.arrs}
