"""Strip an eliminant down to the relation itself (shared by the methods).

An eliminant computed with resultants or S-polynomials is an element of the
ideal of the prolonged equations, free of unknowns: it vanishes on every
trajectory, but it may carry extra factors — integer content, powers of
constants and parameters (leading coefficients of pivots such as ``L`` or
``J1``), and, when a pivot's leading coefficient depends on signals, a factor
that is zero only on a degenerate part of the jet space. :func:`essential_part`
factors the eliminant over ``Z`` with FLINT and keeps the factors that involve
signal jets; when more than one distinct such factor remains, it keeps those
that vanish on sampled model trajectories (:mod:`rpinn.elimination.check`,
fixed seeds, exact arithmetic where possible) — a product of such factors when
no single one does (several branches of one relation). Repeated factors are
kept once (the relation is the square-free part).
"""
from __future__ import annotations

import flint
import sympy as sp

from ..arr import EliminationError
from ..model import Model
from ._ring import Ring, primitive

_SEEDS = (101, 202, 303)


def _vanishing_values(ring: Ring, factors: list, model: Model) -> list[list[bool]] | None:
    """``out[i][j]``: factor ``i`` vanishes at sample point ``j`` (None if sampling fails)."""
    from ..check import _is_zero, sample_jets
    from ..jets import jets_in

    used = sorted(set().union(*(ring.support(f) for f in factors)))
    probe = sp.Add(*(ring.symbols[i] for i in used))
    orders = jets_in(probe, frozenset(model.signals))
    try:
        points = [sample_jets(model, orders, s) for s in _SEEDS]
    except EliminationError:
        return None
    if all(isinstance(v, sp.Rational) for vals in points for v in vals.values()):
        # exact: evaluate on FLINT over Q
        qctx = flint.fmpq_mpoly_ctx.get(tuple(f"v{i}" for i in range(ring.nvars)), "lex")
        table = []
        for f in factors:
            q = qctx.from_dict(f.to_dict())
            row = []
            for vals in points:
                args = [flint.fmpq(int(v.p), int(v.q)) for v in
                        (sp.Rational(vals.get(s, 0)) for s in ring.symbols)]
                row.append(q(*args) == 0)
            table.append(row)
        return table
    exprs = [ring.to_sympy(f) for f in factors]
    return [[_is_zero(sp.Add.make_args(e), vals) for vals in points] for e in exprs]


#: eliminants longer than this are factored in a child process under the clock
_LONG = 2000


def essential_part(ring: Ring, poly: flint.fmpz_mpoly, signal_vars: set[int], model: Model,
                   where: str, clock=None) -> flint.fmpz_mpoly:
    """The relation inside an eliminant ``poly`` (see module docstring)."""
    if poly.is_zero():
        raise EliminationError("the eliminant is identically zero", where=where,
                               fix="the equations are dependent; check the MSO")
    if clock is not None and len(poly) > _LONG:
        from ._system import bounded
        facs = [(f, 1) for f in bounded(lambda: [f for f, _e in poly.factor()[1]], clock, "factorisation",
                                        ring.ctx)]
    else:
        facs = poly.factor()[1]
    keep = [primitive(f) for f, _e in facs if ring.support(f) & signal_vars]
    if not keep:
        raise EliminationError("the eliminant involves no signal: the equations force a relation among "
                               "parameters and constants only", where=where,
                               fix="check the model's constants and parameters for a contradiction")
    unique: dict[str, object] = {}
    for f in keep:
        unique.setdefault(str(f), f)
    keep = [unique[k] for k in sorted(unique, key=lambda k: (len(unique[k]), k))]
    if len(keep) == 1:
        return keep[0]
    table = _vanishing_values(ring, keep, model)
    if table is None:
        out = keep[0]
        for f in keep[1:]:
            out *= f
        return out
    always = [f for f, row in zip(keep, table) if all(row)]
    if always:
        return always[0]
    some = [f for f, row in zip(keep, table) if any(row)]
    out = ring.ctx.from_dict({tuple([0] * ring.nvars): 1})
    for f in (some or keep):
        out *= f
    return out
