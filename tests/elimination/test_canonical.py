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
