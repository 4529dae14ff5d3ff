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
fixed seeds, exact arithmetic where possible; the points come from
:mod:`rpinn.elimination.sampling`) — a product of such factors when
no single one does (several branches of one relation). Repeated factors are
kept once (the relation is the square-free part).
"""
from __future__ import annotations

import random

import flint
import sympy as sp

from ..arr import EliminationError
from ..budget import bounded
from ..check import is_zero
from ..model import Model
from ..ring import Ring, divide_content, primitive
from ..sampling import rational_arguments, sample_points, vanishing_at

__all__ = ["essential_part", "signal_factors", "without_coefficient_content"]

#: seeds of the sample points that tell the relation's factor from a spurious one
SEEDS = (101, 202, 303)


def vanishing_table(ring: Ring, factors: list, model: Model) -> list[list[bool]] | None:
    """``out[i][j]``: factor ``i`` vanishes at sample point ``j`` (None if sampling fails)."""
    used = sorted(set().union(*(ring.support(f) for f in factors)))
    points = sample_points(model, [ring.symbols[i] for i in used], SEEDS)
    if points is None:
        return None
    exact = rational_arguments(ring, points)
    if exact is not None:  # exact: evaluate on FLINT over Q
        qctx, args = exact
        return [vanishing_at(f, qctx, args) for f in factors]
    exprs = [ring.to_sympy(f) for f in factors]
    return [[is_zero(sp.Add.make_args(e), vals) for vals in points] for e in exprs]


def signal_factors(ring: Ring, facs, signal_vars: set[int]) -> list:
    """The distinct primitive factors among ``facs`` (FLINT ``(factor, exponent)`` pairs) that involve a signal.

    Sorted by (number of terms, printed form): the deterministic order of
    :func:`essential_part`.
    """
    unique: dict[str, object] = {}
    for f, _e in facs:
        if ring.support(f) & signal_vars:
            f = primitive(f)
            unique.setdefault(str(f), f)
    return [unique[k] for k in sorted(unique, key=lambda k: (len(unique[k]), k))]


def without_coefficient_content(ring: Ring, poly: flint.fmpz_mpoly, jet_vars: set[int]) -> flint.fmpz_mpoly:
    """``poly`` divided by its content over the coefficients: the gcd, a polynomial in the
    parameters and constants, of its coefficients as a polynomial in the jets ``jet_vars``.

    The content is non-zero for generic parameter values, so dropping it keeps
    the relation ``poly = 0``; resultants by pivots whose leading coefficient is
    a parameter expression (``k4 + k5``) pile such factors up: on the CRN's MSO5
    an intermediate eliminant of 6682 terms is ``k1 k5^2 k3^6 (k2 + k3)^2 (k4 + k5)^7``
    times 827 terms. The content divides every specialisation of the jets, so
    it divides the gcd of two random integer specialisations (usually 1, which
    ends the search); each irreducible factor of that gcd is divided out as
    often as it divides ``poly`` exactly (:func:`rpinn.elimination.ring.divide_content`, shared
    with :meth:`JetRing.primitive`). The monomial content in the
    coefficients is removed first. Deterministic (seeded by the size of ``poly``).
    """
    if poly.is_zero():
        return poly
    degs = poly.degrees()
    jets = [i for i in sorted(jet_vars) if degs[i]]
    coeffs = [i for i in range(ring.nvars) if i not in jet_vars and degs[i]]
    if not jets or not coeffs:
        return poly
    mono = poly.term_content().degrees()
    if any(mono[i] for i in coeffs):
        e = [0] * ring.nvars
        for i in coeffs:
            e[i] = int(mono[i])
        poly = poly / ring.ctx.from_dict({tuple(e): 1})
    out = divide_content(poly, jets, random.Random(len(poly)))
    return poly if out is poly else primitive(out)


#: eliminants longer than this are factored in a child process under the clock
LONG = 2000


def essential_part(ring: Ring, poly: flint.fmpz_mpoly, signal_vars: set[int], model: Model,
                   where: str, clock=None) -> flint.fmpz_mpoly:
    """The relation inside an eliminant ``poly`` (see module docstring)."""
    if poly.is_zero():
        raise EliminationError("the eliminant is identically zero", where=where,
                               fix="the equations are dependent; check the MSO")
    if clock is not None and len(poly) > LONG:
        facs = [(f, 1) for f in bounded(lambda: [f for f, _e in poly.factor()[1]], clock, "factorisation",
                                        ring.ctx)]
    else:
        facs = poly.factor()[1]
    keep = signal_factors(ring, facs, signal_vars)
    if not keep:
        raise EliminationError("the eliminant involves no signal: the equations force a relation among "
                               "parameters and constants only", where=where,
                               fix="check the model's constants and parameters for a contradiction")
    if len(keep) == 1:
        return keep[0]
    table = vanishing_table(ring, keep, model)
    if table is None:
        out = keep[0]
        for f in keep[1:]:
            out *= f
        return out
    always = [f for f, row in zip(keep, table) if all(row)]
    if always:
        return always[0]
    some = [f for f, row in zip(keep, table) if any(row)]
    out = ring.one()
    for f in (some or keep):
        out *= f
    return out
