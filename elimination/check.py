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
the test is decisive, not a tolerance game.

References
----------
The output-jet construction is the Lie-derivative (successive derivation)
view of the paper, Section III-A, eqs. (2)–(8).
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field

import sympy as sp

from .arr import EliminationError
from .jets import constant, jet, jets_in, prolong
from .model import Model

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


def _draw(rng: random.Random) -> sp.Rational:
    """A non-zero rational of moderate size with a small denominator."""
    return rng.choice((-1, 1)) * sp.Rational(rng.randint(1, 60), rng.randint(1, 9))


def _parameter_value(rng: random.Random, base: float | None) -> sp.Rational:
    if not base:
        return sp.Rational(rng.randint(1, 60), rng.randint(1, 9))
    return sp.Rational(str(base)) * sp.Rational(rng.randint(60, 140), 100)


def _solve_level(eqs: list[sp.Expr], unknowns: list[sp.Symbol], rng: random.Random, level: int,
                 model: Model) -> dict[sp.Symbol, sp.Expr]:
    """Values of ``unknowns`` satisfying the polynomial equations ``eqs``."""
    fail = EliminationError(
        f"cannot compute the trajectory jets of order {level}: the model equations do not determine "
        f"{', '.join(s.name for s in unknowns)} at a random point", where=f"model {model.name}",
        fix="the numeric check needs a semi-explicit index-1 DAE: one derivative equation per state and "
            "algebraic equations that determine the algebraic variables")
    if len(eqs) != len(unknowns):
        raise fail
    linear = all(sp.Poly(e, *unknowns).total_degree() <= 1 for e in eqs if e != 0)
    if linear:
        A, b = sp.linear_eq_to_matrix(eqs, unknowns)
        if A.det() == 0:
            raise fail
        sol = A.LUsolve(b)
        return {u: (v if v.is_Rational else sp.N(sp.expand(v), 50)) for u, v in zip(unknowns, sol)}
    for attempt in range(12):
        start = [_draw(rng) + (sp.I * _draw(rng) if attempt >= 6 else 0) for _ in unknowns]
        try:
            sol = sp.nsolve(eqs, unknowns, start, prec=50, verify=True)
        except (ValueError, ZeroDivisionError, TypeError):
            continue
        return {u: sp.N(sol[i], 50) for i, u in enumerate(unknowns)}
    raise fail


_PROLONGED: dict[int, tuple[Model, int, dict]] = {}


def _prolonged(model: Model, top: int) -> dict[str, list[sp.Expr]]:
    """``D^k residual(e)`` for k <= top, cached per model object (small LRU)."""
    hit = _PROLONGED.get(id(model))
    if hit is not None and hit[0] is model and hit[1] >= top:
        return hit[2]
    ders = {e.name: prolong(e.residual, model.signals, top) for e in model.equations}
    if len(_PROLONGED) >= 8:
        _PROLONGED.pop(next(iter(_PROLONGED)))
    _PROLONGED[id(model)] = (model, top, ders)
    return ders


def free_algebraic(model: Model) -> tuple[str, ...]:
    """Algebraic variables that no algebraic equation determines (hidden inputs, e.g. an unmeasured inflow).

    The algebraic variables left unmatched by a maximum matching with the
    model's algebraic equations; :func:`sample_jets` draws their jets at
    random, like inputs.
    """
    import networkx as nx

    alg = [e for e in model.equations if e.kind == "algebraic"]
    G = nx.Graph()
    G.add_nodes_from(("z", z) for z in model.algebraic)
    G.add_nodes_from(("e", e.name) for e in alg)
    for e in alg:
        for z in model.variables_of(e.name):
            if z in model.algebraic:
                G.add_edge(("e", e.name), ("z", z))
    matching = nx.bipartite.hopcroft_karp_matching(G, top_nodes=[("z", z) for z in model.algebraic])
    return tuple(z for z in model.algebraic if ("z", z) not in matching)


def sample_jets(model: Model, orders: dict[str, int], seed: int = 0) -> dict[sp.Symbol, sp.Expr]:
    """A random point of the model's jet space, consistent with the model.

    Parameters
    ----------
    model : Model
    orders : dict
        Highest derivative order needed of each signal (outputs, inputs or
        unknowns) — e.g. an ARR's ``orders``.
    seed : int
        Seeds the draw of parameters, states and input jets.

    Returns
    -------
    dict
        ``Symbol -> value`` for every parameter and constant symbol and every
        jet of every signal up to the needed order (states one order more).
        Values are exact rationals unless an algebraic equation had to be
        solved numerically (then 50-digit sympy Floats). Algebraic variables
        that no algebraic equation determines (:func:`free_algebraic`) are
        drawn at random like inputs.
    """
    rng = random.Random(seed)
    top = max(orders.values(), default=0)
    vals: dict[sp.Symbol, sp.Expr] = dict(model.constant_values())
    for name, p in model.parameters.items():
        vals[constant(name)] = _parameter_value(rng, p.true if p.true is not None else p.guess)
    for s in model.states:
        vals[jet(s, 0)] = _draw(rng)
    free = free_algebraic(model)
    for u in model.inputs + free:
        for k in range(top + 2):
            vals[jet(u, k)] = _draw(rng)
    ders = _prolonged(model, top)
    determined = [z for z in model.algebraic if z not in free]
    for level in range(top + 1):
        unknowns = ([jet(s, level + 1) for s in model.states] + [jet(z, level) for z in determined]
                    + [jet(y, level) for y in model.outputs])
        eqs = [sp.expand(ders[e.name][level].xreplace(vals)) for e in model.equations]
        vals.update(_solve_level(eqs, unknowns, rng, level, model))
    return vals


def _evaluate(expr_terms: tuple[sp.Expr, ...], vals: dict) -> tuple[bool, float]:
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


def _relative(expr_terms: tuple[sp.Expr, ...], vals: dict) -> float:
    """Relative size of the relation at ``vals`` (0.0 exactly when it vanishes exactly)."""
    return _evaluate(expr_terms, vals)[1]


def _is_zero(expr_terms: tuple[sp.Expr, ...], vals: dict) -> bool:
    return _evaluate(expr_terms, vals)[0]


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
        zero, rel = _evaluate(terms, vals)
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
                sensitive[p] = not _is_zero(terms, moved)
    return CheckResult(holds=holds, residuals=tuple(residuals),
                       sensitive=sensitive, witness=witness, zero=tuple(zeros))


def expr_of(node: dict) -> sp.Expr:
    """sympy expression of an AST node (``sig``/``var`` leaves become jet symbols)."""
    from .arr import fold

    return fold(node, num=lambda f: sp.Rational(f.numerator, f.denominator), sig=jet, var=jet,
                par=constant, const=constant, add=lambda a: sp.Add(*a), mul=lambda a: sp.Mul(*a),
                pow=lambda b, n: b ** n)


def check_bundle(model: Model, bundle, *, seed: int = 0, points: int = 3) -> dict[str, CheckResult]:
    """:func:`vanishes` for every ARR of a bundle, by ARR name."""
    return {a.name: vanishes(model, expr_of(a.expr), seed=seed, points=points) for a in bundle.arrs}
