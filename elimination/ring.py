"""Exact polynomial arithmetic for the elimination methods, on python-flint.

sympy's ``Poly`` is exact but slow; the heavy steps (resultants, S-polynomials,
reductions, factorisation) run on FLINT's ``fmpz_mpoly`` (C). A
:class:`Ring` fixes a lex order on the jets and coefficient symbols of one
problem: the first variables are the highest. Rational coefficients are
cleared to integers on the way in (a non-zero integer factor does not change
a relation ``p = 0``); the way out is an expanded sympy expression.

flint's variable names are internal (``v0``, ``v1``, …) so jet names such as
``y1''`` never meet flint's parser.
"""
from __future__ import annotations

from math import lcm
from typing import Iterable, Sequence

import flint
import sympy as sp


class Ring:
    """``Z[v0 > v1 > … ]`` in lex order, ``vi`` standing for ``symbols[i]``."""

    def __init__(self, symbols: Sequence[sp.Symbol]):
        self.symbols: tuple[sp.Symbol, ...] = tuple(symbols)
        if len(set(self.symbols)) != len(self.symbols):
            raise ValueError("repeated symbol in a ring")
        self.index = {s: i for i, s in enumerate(self.symbols)}
        names = tuple(f"v{i}" for i in range(len(self.symbols))) or ("v0",)
        self.ctx = flint.fmpz_mpoly_ctx.get(names, "lex")
        self.nvars = len(names)

    # -- conversion ------------------------------------------------------
    def from_sympy(self, expr: sp.Expr) -> flint.fmpz_mpoly:
        """Integer multiple of ``expr`` (denominators cleared) as a flint polynomial."""
        expr = sp.expand(expr)
        if expr == 0:
            return self.ctx.from_dict({})
        gens = self.symbols or (sp.Dummy("unused"),)
        poly = sp.Poly(expr, *gens, domain=sp.QQ)
        terms = poly.terms()
        den = lcm(*(int(c.denominator) for _m, c in terms)) if terms else 1
        d = {}
        for monom, c in terms:
            m = tuple(monom) + (0,) * (self.nvars - len(monom))
            d[m] = int(c.numerator) * (den // int(c.denominator))
        return self.ctx.from_dict(d)

    def to_sympy(self, poly: flint.fmpz_mpoly) -> sp.Expr:
        """Expanded sympy expression of a flint polynomial."""
        out = []
        for monom, c in zip(poly.monoms(), poly.coeffs()):
            factors = [sp.Integer(int(c))]
            for i, e in enumerate(monom):
                if int(e):
                    factors.append(self.symbols[i] ** int(e))
            out.append(sp.Mul(*factors))
        return sp.Add(*out)

    def gen(self, symbol: sp.Symbol) -> flint.fmpz_mpoly:
        return self.ctx.gens()[self.index[symbol]]

    def name(self, symbol: sp.Symbol) -> str:
        """flint's name of ``symbol`` (for ``resultant``, ``derivative``, …)."""
        return f"v{self.index[symbol]}"

    # -- structure -------------------------------------------------------
    def support(self, poly: flint.fmpz_mpoly) -> set[int]:
        """Indices of the variables that occur in ``poly``."""
        if poly.is_zero():
            return set()
        return {i for i, e in enumerate(poly.degrees()) if int(e) > 0}

    def degree(self, poly: flint.fmpz_mpoly, symbol: sp.Symbol) -> int:
        if poly.is_zero():
            return -1
        return int(poly.degrees()[self.index[symbol]])

    def leading_monomial(self, poly: flint.fmpz_mpoly) -> tuple[int, ...]:
        return tuple(int(e) for e in poly.monomial(0))

    def coefficient_in(self, poly: flint.fmpz_mpoly, symbol: sp.Symbol, k: int) -> flint.fmpz_mpoly:
        """Coefficient of ``symbol**k`` (a polynomial in the other variables)."""
        i = self.index[symbol]
        d = {}
        for monom, c in zip(poly.monoms(), poly.coeffs()):
            if int(monom[i]) == k:
                m = list(int(e) for e in monom)
                m[i] = 0
                d[tuple(m)] = c
        return self.ctx.from_dict(d)


def primitive(poly: flint.fmpz_mpoly) -> flint.fmpz_mpoly:
    """``poly`` divided by the gcd of its integer coefficients, leading coefficient positive."""
    if poly.is_zero():
        return poly
    c = poly.content()
    if poly.leading_coefficient() < 0:
        c = -c
    return poly / c if c != 1 else poly


def free_of(ring: Ring, poly: flint.fmpz_mpoly, indices: Iterable[int]) -> bool:
    """True when none of the variables ``indices`` occurs in ``poly``."""
    degs = poly.degrees()
    return all(int(degs[i]) == 0 for i in indices)


def to_canonical(ring: Ring, poly: flint.fmpz_mpoly, signals) -> sp.Expr:
    """:func:`rpinn.elimination.canonical.canonical` of ``poly``, computed on FLINT.

    Valid for a polynomial without a factor free of signal jets (an essential
    part): then the content with respect to the jets is an integer, and the
    canonical form is the integer-primitive polynomial whose leading
    coefficient is positive in lex order of ``canonical.ordered_symbols``.
    """
    from ..canonical import ordered_symbols

    expr_syms = [ring.symbols[i] for i in sorted(ring.support(poly))]
    probe = sp.Add(*expr_syms) if expr_syms else sp.Integer(0)
    order = ordered_symbols(probe, frozenset(signals))
    target = Ring(order)
    pos = [ring.index[s] for s in order]
    d = {}
    for monom, c in zip(poly.monoms(), poly.coeffs()):
        d[tuple(int(monom[i]) for i in pos)] = c
    q = primitive(target.ctx.from_dict(d)) if d else target.ctx.from_dict({})
    return target.to_sympy(q)
