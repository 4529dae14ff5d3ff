"""Canonical form of a relation: the same relation always prints the same bytes.

Expanded polynomial with exact rational coefficients; the content with respect
to the signal jets (numeric, and any common factor in parameters/constants,
which are non-zero generically) removed; positive leading coefficient in a
fixed monomial order: jets sorted by (signal, order), then parameters and
constants by name.

:func:`canonical` is the definition (sympy, any expression);
:func:`canonical_of` is its fast path for a polynomial already held in a FLINT
:class:`~rpinn.elimination.ring.Ring` (every elimination method ends there),
tested equal to it in ``tests/elimination/test_canonical.py``.

>>> from rpinn.elimination.jets import constant, jet
>>> canonical(-2 * constant("L") * jet("y", 1) + 4 * constant("L") * jet("u"), {"y", "u"})
2*u - y'
"""
from __future__ import annotations

import sympy as sp

from .jets import split

__all__ = ["canonical", "canonical_of", "ordered_symbols", "same_up_to_factor"]


def _jet_key(s: sp.Symbol, signals: frozenset[str]) -> tuple:
    try:
        name, k = split(s)
    except ValueError:
        return (1, s.name, 0)
    if name in signals:
        return (0, name, k)
    return (1, s.name, 0)


def ordered_symbols(expr: sp.Expr, signals: frozenset[str]) -> list[sp.Symbol]:
    """Symbols of ``expr``: signal jets (by name, then descending order) then constants."""
    syms = sorted(expr.free_symbols, key=lambda s: _jet_key(s, signals))
    jets = [s for s in syms if _jet_key(s, signals)[0] == 0]
    jets.sort(key=lambda s: (_jet_key(s, signals)[1], -_jet_key(s, signals)[2]))
    return jets + [s for s in syms if _jet_key(s, signals)[0] == 1]


def canonical(expr: sp.Expr, signals: frozenset[str] | set[str]) -> sp.Expr:
    """Canonical representative of ``expr = 0`` (up to a non-zero constant factor).

    ``signals``: names of time-varying variables; every other symbol is treated
    as a coefficient (parameter or constant).
    """
    signals = frozenset(signals)
    expr = sp.expand(expr)
    if expr == 0:
        return sp.Integer(0)
    syms = ordered_symbols(expr, signals)
    jets = [s for s in syms if _jet_key(s, signals)[0] == 0]
    coeffs = [s for s in syms if _jet_key(s, signals)[0] == 1]
    if jets:
        poly = sp.Poly(expr, *jets, domain=sp.QQ[tuple(coeffs)] if coeffs else sp.QQ)
        content, prim = poly.primitive() if coeffs else (None, poly)
        if not coeffs:
            _c, prim = poly.primitive()
        expr = prim.as_expr()
        # a leftover purely-constant factor may remain when domain is QQ[coeffs]
        full = sp.Poly(sp.expand(expr), *syms)
    else:
        full = sp.Poly(expr, *syms)
    _c, full = full.primitive()
    lc = full.coeffs()[0]  # Poly terms are in lex order; order="lex" breaks on univariate polys (sympy 1.14)
    if lc < 0:
        full = -full
    return sp.expand(full.as_expr())


def same_up_to_factor(a: sp.Expr, b: sp.Expr, signals: frozenset[str] | set[str]) -> bool:
    """True when ``a = c*b`` for a non-zero factor ``c`` free of signal jets."""
    ca, cb = canonical(a, signals), canonical(b, signals)
    if ca == 0 or cb == 0:
        return ca == cb
    q = sp.cancel(ca / cb)
    return all(_jet_key(s, frozenset(signals))[0] == 1 for s in q.free_symbols) and q != 0


def canonical_of(ring, poly, signals: frozenset[str] | set[str] | None = None) -> sp.Expr:
    """:func:`canonical` of the FLINT polynomial ``poly`` of ``ring``, computed on FLINT.

    Valid for a polynomial without a factor free of signal jets (an essential
    part, or a :class:`~rpinn.elimination.ring.JetRing` polynomial whose
    content over the coefficients was removed): then the content with respect
    to the jets is an integer, and the canonical form is the integer-primitive
    polynomial whose leading coefficient is positive in the lex order of
    :func:`ordered_symbols`.

    Parameters
    ----------
    ring : Ring
    poly : flint.fmpz_mpoly
    signals : set of str, optional
        Names of time-varying variables (default: ``ring.signals``).
    """
    from .ring import Ring, primitive

    signals = frozenset(ring.signals if signals is None else signals)
    expr_syms = [ring.symbols[i] for i in sorted(ring.support(poly))]
    probe = sp.Add(*expr_syms) if expr_syms else sp.Integer(0)
    order = ordered_symbols(probe, signals)
    target = Ring(order)
    pos = [ring.index[s] for s in order]
    d = {}
    for monom, c in zip(poly.monoms(), poly.coeffs()):
        d[tuple(int(monom[i]) for i in pos)] = c
    q = primitive(target.ctx.from_dict(d)) if d else target.zero()
    return target.to_sympy(q)
