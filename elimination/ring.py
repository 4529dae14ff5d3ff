"""The exact polynomial ring of the elimination methods, on python-flint (one ring for all methods).

sympy's ``Poly`` is exact but slow; the heavy steps (resultants, S-polynomials,
pseudo-remainders, factorisation) run on FLINT's ``fmpz_mpoly`` (C).

- :class:`Ring`: ``Z[v0 > v1 > …]`` in lex order over given sympy symbols (the
  first variables are the highest): derivation and groebner build one per
  prolonged system, :func:`rpinn.elimination.canonical.canonical_of` one per
  relation.
- :class:`JetRing`: a :class:`Ring` whose variables are every jet
  ``(name, k)`` of some signals up to a fixed order, then the coefficients
  (parameters and constants, the base field of the differential ring; never
  leaders): it adds the calculus (total derivative) and the content over the
  coefficients that the Ritt–Wu method needs.

Rational coefficients are cleared to integers on the way in (a non-zero
integer factor does not change a relation ``p = 0``); the way out is an
expanded sympy expression. flint's variable names are internal (``v0``, … or
``x_0``, ``c_p``), so jet names such as ``y1''`` never meet flint's parser.
"""
from __future__ import annotations

import random
from dataclasses import dataclass
from math import factorial, lcm
from typing import Iterable, Sequence

import flint
import sympy as sp

from .jets import constant, jet, split

__all__ = ["Ring", "JetRing", "JetVar", "OrderOverflow", "primitive", "free_of", "to_sympy_terms", "pack", "unpack"]


class Ring:
    """``Z[v0 > v1 > … ]`` in lex order, ``vi`` standing for ``symbols[i]``.

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        The variables, highest first.
    names : sequence of str, optional
        flint's names of the variables (default ``v0``, ``v1``, …).
    """

    def __init__(self, symbols: Sequence[sp.Symbol], names: Sequence[str] | None = None):
        self.symbols: tuple[sp.Symbol, ...] = tuple(symbols)
        if len(set(self.symbols)) != len(self.symbols):
            raise ValueError("repeated symbol in a ring")
        self.index = {s: i for i, s in enumerate(self.symbols)}
        names = tuple(names) if names is not None else tuple(f"v{i}" for i in range(len(self.symbols)))
        names = names or ("v0",)
        self.ctx = flint.fmpz_mpoly_ctx.get(names, "lex")
        self.nvars = len(names)

    # -- conversion ------------------------------------------------------
    def slot(self, symbol: sp.Symbol) -> int:
        """Variable index of ``symbol`` (``KeyError`` when it is not a variable of the ring)."""
        return self.index[symbol]

    def from_sympy(self, expr: sp.Expr) -> flint.fmpz_mpoly:
        """Integer multiple of ``expr`` (denominators cleared) as a flint polynomial."""
        expr = sp.expand(expr)
        if expr == 0:
            return self.zero()
        syms = sorted(expr.free_symbols, key=lambda s: s.name)
        if not syms:
            q = sp.Rational(expr)
            return self.ctx.from_dict({(0,) * self.nvars: int(q.p)})
        slots = [self.slot(s) for s in syms]
        terms = sp.Poly(expr, *syms, domain=sp.QQ).terms()
        den = lcm(*(int(c.denominator) for _m, c in terms))
        d = {}
        for monom, c in terms:
            e = [0] * self.nvars
            for slot, k in zip(slots, monom):
                e[slot] += int(k)
            d[tuple(e)] = int(c.numerator) * (den // int(c.denominator))
        return self.ctx.from_dict(d)

    def to_sympy(self, poly: flint.fmpz_mpoly) -> sp.Expr:
        """Expanded sympy expression of a flint polynomial (:func:`to_sympy_terms`)."""
        return to_sympy_terms(self.symbols, [(tuple(int(e) for e in m), int(c))
                                             for m, c in zip(poly.monoms(), poly.coeffs())])

    def zero(self) -> flint.fmpz_mpoly:
        """The zero polynomial."""
        return self.ctx.from_dict({})

    def one(self) -> flint.fmpz_mpoly:
        """The constant polynomial 1."""
        return self.ctx.from_dict({(0,) * self.nvars: 1})

    def gen(self, symbol: sp.Symbol) -> flint.fmpz_mpoly:
        """The variable of ``symbol``."""
        return self.ctx.gens()[self.index[symbol]]

    def name(self, symbol: sp.Symbol) -> str:
        """flint's name of ``symbol`` (for ``resultant``, ``derivative``, …)."""
        return self.ctx.names()[self.index[symbol]]

    # -- structure -------------------------------------------------------
    def support(self, poly: flint.fmpz_mpoly) -> set[int]:
        """Indices of the variables that occur in ``poly``."""
        if poly.is_zero():
            return set()
        return {i for i, e in enumerate(poly.degrees()) if int(e) > 0}

    def degree(self, poly: flint.fmpz_mpoly, symbol: sp.Symbol) -> int:
        """Degree of ``poly`` in ``symbol`` (-1 for the zero polynomial)."""
        if poly.is_zero():
            return -1
        return int(poly.degrees()[self.index[symbol]])

    def leading_monomial(self, poly: flint.fmpz_mpoly) -> tuple[int, ...]:
        """Exponents of the lex-leading monomial."""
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


def _class_key(cls) -> tuple:
    """The class part of :meth:`sympy.Basic.compare` (``sympy.core.basic._cmp_name``) as a sort key."""
    from sympy.core.basic import ordering_of_classes
    name = cls.__name__
    try:
        return (ordering_of_classes.index(name), name)
    except ValueError:
        return (len(ordering_of_classes) + 1, name)


def _sort_key(expr) -> tuple:
    """A key whose order is :meth:`sympy.Basic.compare`'s on the expressions a polynomial is made of
    (integers, symbols, powers, products): class, then length of the hashable content, then its items."""
    content = expr._hashable_content()
    return (_class_key(type(expr)), len(content),
            tuple(_sort_key(x) if isinstance(x, sp.Basic) else x for x in content))


def to_sympy_terms(symbols, terms) -> sp.Expr:
    """``Σ c · Π symbols[i]**e_i`` over ``terms = [(exponents, c)]`` as the expanded sympy expression that
    ``sp.Add(*[sp.Mul(c, *powers)])`` builds, without sympy's flattening.

    ``Mul`` and ``Add`` keep their arguments sorted by ``Basic.compare`` (number first); here the
    arguments are put in that order by :func:`_sort_key` (computed once per distinct factor) and the
    objects made with ``_from_args``. On 2·10^5 terms this is about ten times faster than the sympy
    constructors; ``tests/elimination/test_ring.py`` checks it builds the identical expression.
    """
    terms = [(m, c) for m, c in terms if c]
    if not terms:
        return sp.Integer(0)
    factors: dict[tuple[int, int], tuple] = {}

    def factor(i, e):
        f = factors.get((i, e))
        if f is None:
            obj = symbols[i] if e == 1 else sp.Pow(symbols[i], e)
            f = factors[(i, e)] = (_sort_key(obj), obj)
        return f

    mul_key = _class_key(sp.Mul)
    out, number = [], None
    for m, c in terms:
        fs = sorted((factor(i, e) for i, e in enumerate(m) if e), key=lambda f: f[0])
        coeff = sp.Integer(c)
        if not fs:
            number = coeff
            continue
        if c == 1 and len(fs) == 1:
            key, obj = fs[0]
        else:
            args = ([coeff] if c != 1 else []) + [f[1] for f in fs]
            keys = ([_sort_key(coeff)] if c != 1 else []) + [f[0] for f in fs]
            obj = sp.Mul._from_args(args, is_commutative=True)
            key = (mul_key, len(args), tuple(keys))
        out.append((key, obj))
    out.sort(key=lambda t: t[0])
    args = ([number] if number is not None else []) + [obj for _k, obj in out]
    if len(args) == 1:
        return args[0]
    return sp.Add._from_args(args, is_commutative=True)


def pack(expr: sp.Expr):
    """A compact, fast-to-pickle form of an expanded polynomial with integer coefficients (what the
    elimination methods return); :func:`unpack` rebuilds the identical expression with
    :func:`to_sympy_terms`. Unpickling a sympy sum re-runs its constructors: 30 s on 2·10^5 terms,
    against a few seconds this way. Anything else is passed through as it is."""
    syms = sorted(expr.free_symbols, key=lambda s: s.name)
    idx = {s: i for i, s in enumerate(syms)}
    terms = []
    for term in sp.Add.make_args(expr):
        c, m = 1, [0] * len(syms)
        for f in sp.Mul.make_args(term):
            if f.is_Integer:
                c *= int(f)
            elif f.is_Symbol and f in idx:
                m[idx[f]] += 1
            elif f.is_Pow and f.base in idx and f.exp.is_Integer and f.exp > 0:
                m[idx[f.base]] += int(f.exp)
            else:
                return ("expr", expr)
        terms.append((tuple(m), c))
    out = ("terms", tuple(syms), terms)
    return out if unpack(out) == expr or len(terms) > 2000 else ("expr", expr)


def unpack(packed) -> sp.Expr:
    """The expression :func:`pack` packed."""
    if packed[0] == "expr":
        return packed[1]
    _tag, syms, terms = packed
    return to_sympy_terms(list(syms), terms)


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


class OrderOverflow(Exception):
    """A jet above the ring's highest allocated order was needed (internal)."""

    def __init__(self, name: str, order: int):
        super().__init__(f"{name}^({order})")
        self.name = name
        self.order = order


@dataclass(frozen=True)
class JetVar:
    """The jet ``(name, order)`` held by variable ``index`` of a :class:`JetRing`."""

    name: str
    order: int
    index: int


class JetRing(Ring):
    """Jets ``name^(0..max_order)`` of ``signals`` plus ``coefficients`` as ring variables.

    The variables, highest first: the jets of the first signal by ascending
    order, then those of the next signal, …, then the coefficients.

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
        symbols = [jet(s, k) for s in self.signals for k in range(self.max_order + 1)]
        symbols += [constant(c) for c in self.coefficients]
        super().__init__(symbols, names)
        self.jet_of: list[JetVar | None] = []
        self.jets: dict[tuple[str, int], int] = {}
        i = 0
        for s in self.signals:
            for k in range(self.max_order + 1):
                self.jets[(s, k)] = i
                self.jet_of.append(JetVar(s, k, i))
                i += 1
        self.coeff_index = {c: i + j for j, c in enumerate(self.coefficients)}
        self.jet_of.extend([None] * len(self.coefficients))
        self.n_jets = i
        self._gens = self.ctx.gens()

    # -- variables -----------------------------------------------------
    def jet_index(self, name: str, order: int) -> int:
        """Variable index of the jet ``(name, order)``; :class:`OrderOverflow` above ``max_order``."""
        try:
            return self.jets[(name, order)]
        except KeyError:
            if name in self.signals:
                raise OrderOverflow(name, order) from None
            raise

    def slot(self, symbol: sp.Symbol) -> int:
        """Variable index of a coefficient or jet symbol (:class:`OrderOverflow` above ``max_order``)."""
        if symbol.name in self.coeff_index:
            return self.coeff_index[symbol.name]
        name, k = split(symbol)
        if name not in self.signals:
            raise KeyError(f"symbol {symbol.name!r} is neither a signal nor a coefficient of this ring")
        return self.jet_index(name, k)

    def next_index(self, index: int) -> int:
        """Index of the derivative of jet ``index``."""
        v = self.jet_of[index]
        return self.jet_index(v.name, v.order + 1)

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
            g = g / factorial(k)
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
        """Divide out the content of ``f`` over the coefficients (:func:`divide_content`)."""
        return divide_content(f, [i for i in range(self.n_jets) if degs[i]], rng)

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


def divide_content(f, jets: list[int], rng: random.Random):
    """``f`` divided by its polynomial content over the coefficients (the variables not in ``jets``).

    The content divides every specialisation of the jets, so it divides the gcd
    of two random integer specialisations (small polynomials in the
    parameters): usually 1, which ends the search at once. Otherwise each
    irreducible factor of that gcd is divided out as often as it divides ``f``
    exactly. ``jets``: the indices of the jet variables that occur in ``f``,
    in increasing order (the draws of ``rng`` follow it).
    """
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
