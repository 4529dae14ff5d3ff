"""The coefficient map of a relation: parameters -> normalised coefficients (exact, sympy rings).

A relation ``R(jets; p) = 0`` (an ARR or an input–output equation) is collected as a
polynomial in the signal jets ``{"sig": NAME, "d": K}``; each coefficient is a polynomial in
the unknown parameters over QQ (known constants substituted with their exact decimal value).
A relation is defined up to a nonzero factor, so one coefficient is fixed to 1: a
parameter-free one when there is one (the normalised coefficients stay polynomials), else the
simplest coefficient, giving rational functions. Used by :mod:`.identifiability`.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Iterable

import sympy as sp
from sympy import QQ

from . import arr as A


@dataclass(frozen=True)
class Ratio:
    """A rational function ``num/den`` of the parameters (sympy ``PolyElement`` pair, den monic-ish)."""

    num: object
    den: object

    def is_constant(self) -> bool:
        return self.num.is_ground and self.den.is_ground

    def variables(self, gens: Iterable) -> tuple[int, ...]:
        """Indices of the parameters it involves."""
        return tuple(i for i, g in enumerate(gens) if self.num.degree(g) > 0 or self.den.degree(g) > 0)

    def key(self) -> tuple:
        return (tuple(sorted(self.num.terms())), tuple(sorted(self.den.terms())))

    def expr(self) -> sp.Expr:
        return self.num.as_expr() / self.den.as_expr()


@dataclass(frozen=True)
class Coefficient:
    """One normalised coefficient: ``value`` = (coefficient of ``monomial``) / (pivot coefficient)."""

    relation: str
    monomial: str       # the jet monomial it multiplies, as text (``y'^2*u``)
    value: Ratio


def ratio(num, den) -> Ratio:
    """``num/den`` in lowest terms, the denominator's leading coefficient 1 (deterministic)."""
    if den.is_ground:
        return Ratio(num.quo_ground(den.LC), den.quo_ground(den.LC))
    _g, num, den = num.cofactors(den)
    lc = den.LC
    return Ratio(num.quo_ground(lc), den.quo_ground(lc))


def tdeg(p) -> int:
    """Total degree of a ``PolyElement`` (0 for constants)."""
    return max((sum(m) for m in p.monoms()), default=0)


def _jets(node: A.Node, out: set) -> None:
    if "sig" in node:
        out.add((node["sig"], int(node["d"])))
    for a in node.get("args", ()):
        _jets(a, out)


def _jet_text(name: str, d: int, e: int) -> str:
    base = A.jet_text(name, d)
    return base if e == 1 else f"{base}^{e}"


def coefficient_polys(node: A.Node, ring, params: list[str], constants: dict[str, float]) -> dict[str, object]:
    """Coefficients of an ARR expression as polynomials in ``ring`` (the parameters), by jet monomial text.

    The ARR's jets become extra generators of a working ring; the result is keyed by the
    monomial's text (``"1"`` for the jet-free part) and sorted by exponent tuple, highest first.
    """
    jets = sorted(set_of_jets(node))
    pidx = {p: i for i, p in enumerate(params)}
    work, *gens = sp.ring(list(ring.symbols) + [sp.Symbol(f"_jet{k}") for k in range(len(jets))], QQ)
    jidx = {j: len(params) + k for k, j in enumerate(jets)}
    value = {c: QQ(Fraction(repr(float(v))).numerator, Fraction(repr(float(v))).denominator)
             for c, v in constants.items()}
    poly = A.fold(node, num=lambda f: work(QQ(f.numerator, f.denominator)),
                  sig=lambda s, d: gens[jidx[(s, d)]], par=lambda p: gens[pidx[p]],
                  const=lambda c: work(value[c]), add=lambda a: _sum(work, a),
                  mul=lambda a: _prod(a), pow=lambda b, n: b ** n)
    np_ = len(params)
    by_monom: dict[tuple, dict] = {}
    for monom, c in poly.terms():
        by_monom.setdefault(monom[np_:], {})[monom[:np_]] = c
    out = {}
    for jm in sorted(by_monom, reverse=True):
        text = "*".join(_jet_text(*jets[k], e) for k, e in enumerate(jm) if e) or "1"
        out[text] = ring.from_dict(by_monom[jm]) if np_ else ring(by_monom[jm][()])
    return out


def _sum(ring, polys):
    """The sum of ring elements in one pass (``sum()`` copies the partial sum at every term: quadratic,
    ten minutes on a relation of 2·10^5 terms)."""
    acc: dict = {}
    zero = ring.domain.zero
    for p in polys:
        for m, c in p.items():
            v = acc.get(m, zero) + c
            if v:
                acc[m] = v
            else:
                acc.pop(m, None)
    return ring.from_dict(acc) if acc else ring.zero


def set_of_jets(node: A.Node) -> set:
    out: set = set()
    _jets(node, out)
    return out


def _prod(args):
    r = args[0]
    for a in args[1:]:
        r = r * a
    return r


def normalised(name: str, coeffs: dict[str, object], gens) -> tuple[str, list[Coefficient]]:
    """Fix one coefficient of a relation to 1; return (pivot monomial, the other coefficients).

    Pivot: the first parameter-free nonzero coefficient (monomial order), else the coefficient
    with fewest terms, lowest total degree, first in monomial order. Constant normalised
    coefficients carry no information and are dropped.
    """
    items = [(m, c) for m, c in coeffs.items() if c]
    ground = [(m, c) for m, c in items if c.is_ground]
    if ground:
        pivot_m, pivot = ground[0]
    else:
        pivot_m, pivot = min(items, key=lambda mc: (len(mc[1].terms()), tdeg(mc[1]),
                                                    [k for k, _ in items].index(mc[0])))
    out = []
    for m, c in items:
        if m == pivot_m:
            continue
        r = ratio(c, pivot)
        if not r.is_constant():
            out.append(Coefficient(name, m, r))
    return pivot_m, out
