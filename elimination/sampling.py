"""The one sampler of jet points: random points of a model's jet space, consistent with the model.

Draw the parameters, the states and the input jets; compute the algebraic
variables and every output jet from the model itself, order by order (the
k-th time derivative of the model equations is linear in the new jets
``x^(k+1), z^(k), y^(k)`` for ``k >= 1``, so each order is one exact linear
solve; at order 0 a system that is non-linear in its algebraic variables is
solved numerically with 50 digits). The values are exact (sympy
``Rational``) wherever the model allows.

Used by the numeric vanishing test (:mod:`rpinn.elimination.check`), by the
methods to tell a relation's factor from a spurious one
(:func:`sample_points`, :func:`rational_arguments`), and by ``rpinn verify``
for its witness. Deterministic: the same model, orders and seed give the
same point under any ``PYTHONHASHSEED`` (``tests/test_determinism.py``).

References
----------
The output-jet construction is the Lie-derivative (successive derivation)
view of the paper, Section III-A, eqs. (2)–(8).
"""
from __future__ import annotations

import random
from typing import Iterable, Sequence

import flint
import sympy as sp

from .arr import EliminationError
from .jets import constant, jet, jets_in, prolong
from .model import Model
from .structural.graph import max_matching

__all__ = ["sample_jets", "free_algebraic", "sample_points", "rational_arguments", "vanishing_at"]


def draw(rng: random.Random) -> sp.Rational:
    """A non-zero rational of moderate size with a small denominator."""
    return rng.choice((-1, 1)) * sp.Rational(rng.randint(1, 60), rng.randint(1, 9))


def parameter_value(rng: random.Random, base: float | None) -> sp.Rational:
    """A parameter value within ±40 % of ``base`` (a positive draw when there is none)."""
    if not base:
        return sp.Rational(rng.randint(1, 60), rng.randint(1, 9))
    return sp.Rational(str(base)) * sp.Rational(rng.randint(60, 140), 100)


def solve_level(eqs: list[sp.Expr], unknowns: list[sp.Symbol], rng: random.Random, level: int,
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
        start = [draw(rng) + (sp.I * draw(rng) if attempt >= 6 else 0) for _ in unknowns]
        try:
            sol = sp.nsolve(eqs, unknowns, start, prec=50, verify=True)
        except (ValueError, ZeroDivisionError, TypeError):
            continue
        return {u: sp.N(sol[i], 50) for i, u in enumerate(unknowns)}
    raise fail


#: ``id(model) -> (model, top, prolonged residuals)`` (small LRU of :func:`prolonged`)
PROLONGED_CACHE: dict[int, tuple[Model, int, dict]] = {}


def prolonged(model: Model, top: int) -> dict[str, list[sp.Expr]]:
    """``D^k residual(e)`` for k <= top, cached per model object (small LRU)."""
    hit = PROLONGED_CACHE.get(id(model))
    if hit is not None and hit[0] is model and hit[1] >= top:
        return hit[2]
    ders = {e.name: prolong(e.residual, model.signals, top) for e in model.equations}
    if len(PROLONGED_CACHE) >= 8:
        PROLONGED_CACHE.pop(next(iter(PROLONGED_CACHE)))
    PROLONGED_CACHE[id(model)] = (model, top, ders)
    return ders


def free_algebraic(model: Model) -> tuple[str, ...]:
    """Algebraic variables that no algebraic equation determines (hidden inputs, e.g. an unmeasured inflow).

    The algebraic variables left unmatched by the deterministic maximum
    matching (:func:`rpinn.elimination.structural.graph.max_matching`, model
    order) with the model's algebraic equations; :func:`sample_jets` draws
    their jets at random, like inputs.
    """
    alg = [e for e in model.equations if e.kind == "algebraic"]
    index = {z: i for i, z in enumerate(model.algebraic)}
    adj = [sorted(index[z] for z in model.variables_of(e.name) if z in index) for e in alg]
    matched = set(max_matching(adj).values())
    return tuple(z for z in model.algebraic if index[z] not in matched)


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
        vals[constant(name)] = parameter_value(rng, p.true if p.true is not None else p.guess)
    for s in model.states:
        vals[jet(s, 0)] = draw(rng)
    free = free_algebraic(model)
    for u in model.inputs + free:
        for k in range(top + 2):
            vals[jet(u, k)] = draw(rng)
    ders = prolonged(model, top)
    determined = [z for z in model.algebraic if z not in free]
    for level in range(top + 1):
        unknowns = ([jet(s, level + 1) for s in model.states] + [jet(z, level) for z in determined]
                    + [jet(y, level) for y in model.outputs])
        eqs = [sp.expand(ders[e.name][level].xreplace(vals)) for e in model.equations]
        vals.update(solve_level(eqs, unknowns, rng, level, model))
    return vals


def sample_points(model: Model, symbols: Iterable[sp.Symbol], seeds: Sequence[int]) -> list[dict] | None:
    """:func:`sample_jets` at each seed, for the jets among ``symbols`` (``None`` when the model cannot be sampled)."""
    orders = jets_in(sp.Add(*symbols), frozenset(model.signals))
    try:
        return [sample_jets(model, orders, s) for s in seeds]
    except EliminationError:
        return None


def rational_arguments(ring, points: list[dict]):
    """``(qctx, args)`` to evaluate polynomials of the FLINT ``ring`` exactly at ``points``.

    ``qctx`` is the rational context of the ring's variables and ``args[j]``
    the values of ``ring.symbols`` at point ``j`` (0 where a symbol has no
    value). ``None`` when a value is not an exact rational (a numeric solve).
    """
    if not all(isinstance(v, sp.Rational) for vals in points for v in vals.values()):
        return None
    qctx = flint.fmpq_mpoly_ctx.get(tuple(f"v{i}" for i in range(ring.nvars)), "lex")
    args = [[flint.fmpq(int(v.p), int(v.q)) for v in (sp.Rational(vals.get(s, 0)) for s in ring.symbols)]
            for vals in points]
    return qctx, args


def vanishing_at(poly, qctx, args) -> list[bool]:
    """``out[j]``: the FLINT polynomial ``poly`` is zero at the ``j``-th argument vector (exact)."""
    q = qctx.from_dict(poly.to_dict())
    return [q(*a) == 0 for a in args]
