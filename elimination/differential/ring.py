"""One exact polynomial ring holding the jets of a system and its coefficients.

Every jet ``(name, k)`` of a time-varying variable up to a fixed order, and
every parameter or known constant, is one variable of a python-flint
``fmpz_mpoly`` ring (integer coefficients; rational inputs are scaled).
Parameters and constants belong to the coefficient field of the differential
ring; they are variables here only so that arithmetic stays exact and fast,
and they are never leaders.
"""
from __future__ import annotations

import random
from dataclasses import dataclass

import flint
import sympy as sp

from ..jets import constant, jet, split


class OrderOverflow(Exception):
    """A jet above the ring's highest allocated order was needed (internal)."""

    def __init__(self, name: str, order: int):
        super().__init__(f"{name}^({order})")
        self.name = name
        self.order = order


@dataclass(frozen=True)
class JetVar:
    name: str
    order: int
    index: int


class JetRing:
    """Jets ``name^(0..max_order)`` of ``signals`` plus ``coefficients`` as ring variables.

    Parameters
    ----------
    signals : sequence of str
        Time-varying variables (unknowns and known signals).
    max_order : int
        Highest jet order allocated for every signal.
    coefficients : sequence of str
        Parameters and constants (time-invariant, in the base field).
    """

    def __init__(self, signals, max_order: int, coefficients=()):
        self.signals = tuple(signals)
        self.max_order = int(max_order)
        self.coefficients = tuple(coefficients)
        names = [f"{s}_{k}" for s in self.signals for k in range(self.max_order + 1)]
        names += [f"c_{c}" for c in self.coefficients]
        self.ctx = flint.fmpz_mpoly_ctx.get(tuple(names), "lex")
        self.nvars = len(names)
        self._index: dict[tuple[str, int], int] = {}
        self.jet_of: list[JetVar | None] = []
        i = 0
        for s in self.signals:
            for k in range(self.max_order + 1):
                self._index[(s, k)] = i
                self.jet_of.append(JetVar(s, k, i))
                i += 1
        self.coeff_index = {c: i + j for j, c in enumerate(self.coefficients)}
        self.jet_of.extend([None] * len(self.coefficients))
        self.n_jets = i
        self._gens = self.ctx.gens()

    # -- variables -----------------------------------------------------
    def index(self, name: str, order: int) -> int:
        try:
            return self._index[(name, order)]
        except KeyError:
            if name in self.signals:
                raise OrderOverflow(name, order) from None
            raise

    def gen(self, index: int):
        return self._gens[index]

    def zero(self):
        return self.ctx.from_dict({})

    def next_index(self, index: int) -> int:
        """Index of the derivative of jet ``index``."""
        v = self.jet_of[index]
        return self.index(v.name, v.order + 1)

    # -- calculus ------------------------------------------------------
    def total_derivative(self, f):
        """d/dt of ``f``; coefficients are constants."""
        degs = f.degrees()
        out = self.zero()
        for i in range(self.n_jets):
            if degs[i]:
                out += f.derivative(i) * self._gens[self.next_index(i)]
        return out

    @staticmethod
    def coeff(f, index: int, k: int):
        """Coefficient of ``v^k`` in ``f`` seen as a polynomial in variable ``index``."""
        g = f
        for _ in range(k):
            g = g.derivative(index)
        g = g.subs({index: 0})
        if k > 1:
            g = g / _factorial(k)
        return g

    def jets_free(self, f) -> bool:
        """True when ``f`` involves no jet (only coefficients)."""
        degs = f.degrees()
        return not any(degs[: self.n_jets])

    def signals_in(self, f) -> set[str]:
        degs = f.degrees()
        return {self.jet_of[i].name for i in range(self.n_jets) if degs[i]}

    def orders_in(self, f) -> dict[str, int]:
        degs = f.degrees()
        out: dict[str, int] = {}
        for i in range(self.n_jets):
            if degs[i]:
                v = self.jet_of[i]
                out[v.name] = max(out.get(v.name, -1), v.order)
        return out

    # -- normalisation -------------------------------------------------
    def primitive(self, f, rng: random.Random | None = None, *, full: bool = False):
        """``f`` divided by its content over the coefficients (integers and parameters).

        The content with respect to the jets is a polynomial in parameters and
        constants, non-zero on the generic component, so removing it keeps the
        relation. By default only the integer content and the monomial content
        in the coefficients are removed (cheap, C-level); ``full`` also
        removes any polynomial content. Sign: positive leading coefficient in
        the ring's lex order.
        """
        if f.is_zero():
            return f
        _c, f = f.primitive()
        degs = f.degrees()
        if any(degs[self.n_jets:]):
            mono = f.term_content().degrees()
            if any(mono[self.n_jets:]):
                e = [0] * self.n_jets + list(mono[self.n_jets:])
                f = f / self.ctx.from_dict({tuple(e): 1})
            if full and any(degs[: self.n_jets]):
                f = self._divide_content(f, f.degrees(), rng or random.Random(len(f)))
        if f.leading_coefficient() < 0:
            f = -f
        return f

    def _divide_content(self, f, degs, rng: random.Random):
        """Divide out the content of ``f`` over the coefficients (a polynomial in parameters).

        The content divides every specialisation of the jets, so it divides the
        gcd of two random specialisations (small polynomials in the
        parameters): usually 1, which ends the search at once. Otherwise each
        irreducible factor of that gcd is divided out as often as it divides
        ``f`` exactly.
        """
        jets = [i for i in range(self.n_jets) if degs[i]]
        evals = []
        for _attempt in range(8):
            g = f.subs({i: rng.randint(2, 1 << 16) for i in jets})
            if not g.is_zero():
                evals.append(g)
                if len(evals) == 2:
                    break
        if not evals:
            return f
        cand = evals[0] if len(evals) == 1 else evals[0].gcd(evals[1])
        if cand.is_constant():
            return f
        _c, facs = cand.factor()
        for p, _e in facs:
            if p.is_constant():
                continue
            while True:
                q, r = divmod(f, p)
                if not r.is_zero():
                    break
                f = q
        return f

    def squarefree(self, f):
        """Product of the distinct square-free factors of ``f`` (same zero set), primitive."""
        if f.is_zero() or f.is_constant():
            return f
        _c, factors = f.factor_squarefree()
        if all(e == 1 for _p, e in factors):
            return self.primitive(f)
        out = self.ctx.from_dict({(0,) * self.nvars: 1})
        for p, _e in factors:
            if self.jets_free(p):
                continue
            out *= p
        return self.primitive(out)

    # -- conversion ----------------------------------------------------
    def from_sympy(self, expr: sp.Expr):
        """Exact conversion of a polynomial in jet and coefficient symbols (scaled to integers)."""
        expr = sp.expand(expr)
        syms = sorted(expr.free_symbols, key=lambda s: s.name)
        slots = [self._slot(s) for s in syms]
        if not syms:
            q = sp.Rational(expr)
            return self.ctx.from_dict({(0,) * self.nvars: int(q.p)} if q else {})
        poly = sp.Poly(expr, *syms, domain=sp.QQ)
        terms = poly.terms()
        den = 1
        for _m, c in terms:
            den = sp.ilcm(den, sp.Rational(c).q)
        out = {}
        for monom, c in terms:
            e = [0] * self.nvars
            for slot, k in zip(slots, monom):
                e[slot] += k
            q = sp.Rational(c) * den
            out[tuple(e)] = int(q)
        return self.ctx.from_dict(out)

    def _slot(self, s: sp.Symbol) -> int:
        if s.name in self.coeff_index:
            return self.coeff_index[s.name]
        name, k = split(s)
        if name not in self.signals:
            raise KeyError(f"symbol {s.name!r} is neither a signal nor a coefficient of this ring")
        return self.index(name, k)

    def symbols(self) -> list[sp.Symbol]:
        out: list[sp.Symbol] = []
        for v in self.jet_of:
            if v is not None:
                out.append(jet(v.name, v.order))
        out.extend(constant(c) for c in self.coefficients)
        return out

    def to_sympy(self, f) -> sp.Expr:
        syms = self.symbols()
        terms = []
        for monom, c in f.terms():
            factors = [sp.Integer(int(c))]
            for i, e in enumerate(monom):
                if e:
                    factors.append(syms[i] ** e)
            terms.append(sp.Mul(*factors))
        return sp.Add(*terms)


_FACT = {0: 1, 1: 1}


def _factorial(k: int) -> int:
    if k not in _FACT:
        _FACT[k] = k * _factorial(k - 1)
    return _FACT[k]
