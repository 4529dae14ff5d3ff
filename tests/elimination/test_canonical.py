"""Canonical form of relations: one representative per relation up to a constant factor."""
from __future__ import annotations

import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.canonical import canonical, ordered_symbols, same_up_to_factor
from rpinn.elimination.jets import constant, jet

SIGNALS = frozenset({"y", "u"})
y, u = (lambda k: jet("y", k)), (lambda k: jet("u", k))
a, b = constant("a"), constant("b")
ATOMS = [y(0), y(1), y(2), u(0), u(1), a, b]

monomial = st.tuples(st.integers(-5, 5), st.lists(st.sampled_from(ATOMS), min_size=1, max_size=3))
polynomial = st.lists(monomial, min_size=2, max_size=6).map(
    lambda ms: sp.expand(sum(c * sp.Mul(*f) for c, f in ms)))
scale = st.tuples(st.integers(1, 9), st.integers(1, 9), st.sampled_from([1, -1]),
                  st.sampled_from([sp.Integer(1), a, b, a + b, a * b]))


def _has_jet(p):
    return any(s.name not in ("a", "b") for s in p.free_symbols)


@settings(max_examples=60, deadline=None)
@given(p=polynomial, s=scale)
def test_invariant_under_constant_factors(p, s):
    if not _has_jet(p):
        return
    n, d, sign, coeff = s
    q = sp.expand(sign * sp.Rational(n, d) * coeff * p)
    assert canonical(q, SIGNALS) == canonical(p, SIGNALS)
    assert same_up_to_factor(p, q, SIGNALS)


@settings(max_examples=60, deadline=None)
@given(p=polynomial)
def test_idempotent_and_integral(p):
    c = canonical(p, SIGNALS)
    assert canonical(c, SIGNALS) == c
    if c != 0:
        poly = sp.Poly(c, *ordered_symbols(c, SIGNALS))
        assert all(k.is_Integer for k in poly.coeffs())
        assert poly.coeffs()[0] > 0
        assert sp.gcd_list([int(k) for k in poly.coeffs()]) == 1


def test_factor_with_signals_is_not_a_constant_factor():
    p = y(1) + a * y(0) - u(0)
    assert not same_up_to_factor(p, sp.expand(y(0) * p), SIGNALS)
    assert not same_up_to_factor(p, p + u(1), SIGNALS)
    assert same_up_to_factor(p, sp.expand(-3 * a * p), SIGNALS)


def test_known_value():
    # content 2*a removed, sign fixed by the leading jet term (u before y, by name)
    assert canonical(sp.expand(-2 * a * (u(0) - y(1))), SIGNALS) == u(0) - y(1)
    assert str(canonical(sp.expand(4 * y(2) + 6 * a * y(0)), SIGNALS)) == "3*a*y + 2*y''"


# -- the FLINT fast paths equal the definition ------------------------------------------------
def _essential(e):
    """``e`` without its content over the coefficients (what the fast paths are valid for)."""
    _c, prim = sp.Poly(e, *[s for s in ordered_symbols(e, SIGNALS) if s not in (a, b)],
                       domain=sp.QQ[a, b]).primitive()
    return sp.expand(prim.as_expr())


@settings(max_examples=60, deadline=None)
@given(polynomial, scale)
def test_canonical_of_a_ring_polynomial_equals_canonical(p, s):
    from rpinn.elimination.canonical import canonical_of
    from rpinn.elimination.ring import Ring

    if not p.free_symbols & set(ATOMS[:5]):
        return
    e = _essential(p) * s[2] * sp.Rational(s[0], s[1])
    ring = Ring(ATOMS)
    assert canonical_of(ring, ring.from_sympy(e), SIGNALS) == canonical(e, SIGNALS)


@settings(max_examples=60, deadline=None)
@given(polynomial, scale)
def test_canonical_of_a_jet_ring_polynomial_equals_canonical(p, s):
    from rpinn.elimination.methods.ritt import canonical_expr
    from rpinn.elimination.ring import JetRing

    if not p.free_symbols & set(ATOMS[:5]):
        return
    e = sp.expand(p * s[2] * sp.Rational(s[0], s[1]) * s[3])
    ring = JetRing(["y", "u"], 2, ["a", "b"])
    assert canonical_expr(ring, ring.from_sympy(e)) == canonical(e, SIGNALS)
