"""Pseudo-division, differential reduction, rankings and the jet ring."""
from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.methods.ritt.ranking import Ranking
from rpinn.elimination.methods.ritt.reduction import is_reduced, make_element, prem, reduce
from rpinn.elimination.ring import JetRing, OrderOverflow
from rpinn.elimination.jets import constant, jet


@pytest.fixture
def ring():
    return JetRing(["x", "y"], 4, ["p"])


def test_round_trip_and_rational_scaling(ring):
    e = sp.Rational(1, 2) * jet("x", 2) * constant("p") - 3 * jet("y") ** 2 + sp.Rational(1, 3)
    f = ring.from_sympy(e)
    assert sp.expand(ring.to_sympy(f) - 6 * e) == 0


def test_total_derivative_matches_jets_module(ring):
    from rpinn.elimination.jets import total_derivative
    e = jet("x", 1) ** 2 * jet("y") + constant("p") * jet("x")
    d = ring.to_sympy(ring.total_derivative(ring.from_sympy(e)))
    assert sp.expand(d - total_derivative(e, {"x", "y"})) == 0


def test_order_overflow(ring):
    with pytest.raises(OrderOverflow):
        ring.from_sympy(jet("x", 5))


def test_primitive_removes_parameter_content(ring):
    p = constant("p")
    f = ring.from_sympy(sp.expand((p ** 2 + 1) * 6 * (jet("x") - p * jet("y"))))
    assert sp.expand(ring.to_sympy(ring.primitive(f, full=True)) - (jet("x") - p * jet("y"))) == 0
    # the cheap default removes the integer and the monomial content only
    g = ring.from_sympy(sp.expand(6 * p ** 2 * (jet("x") - p * jet("y"))))
    assert sp.expand(ring.to_sympy(ring.primitive(g)) - (jet("x") - p * jet("y"))) == 0
    assert len(ring.primitive(f)) == 4


def test_ranking_is_orderly_inside_blocks_and_eliminating_between(ring):
    elim = Ranking(ring, (("x",), ("y",)))
    assert elim.key(ring.jet_index("x", 0)) > elim.key(ring.jet_index("y", 4))
    orderly = Ranking(ring, (("x", "y"),))
    assert orderly.key(ring.jet_index("y", 2)) > orderly.key(ring.jet_index("x", 1))
    assert orderly.key(ring.jet_index("x", 1)) > orderly.key(ring.jet_index("y", 1))
    f = ring.from_sympy(jet("y", 3) + jet("x") ** 2)
    assert elim.leader(f) == ring.jet_index("x", 0)
    assert orderly.leader(f) == ring.jet_index("y", 3)


def test_differential_reduction_by_hand(ring):
    """x = y^2 reduces x'' + x to 2*y*y'' + 2*y'^2 + y^2 (Ritt's remainder, separant 1)."""
    rk = Ranking(ring, (("x",), ("y",)))
    chain = [make_element(ring, rk, ring.from_sympy(jet("x") - jet("y") ** 2))]
    r = reduce(ring, rk, ring.from_sympy(jet("x", 2) + jet("x")), chain)
    y0, y1, y2 = (jet("y", k) for k in range(3))
    assert sp.expand(ring.to_sympy(r) - (2 * y0 * y2 + 2 * y1 ** 2 + y0 ** 2)) == 0
    assert is_reduced(ring, r, chain[0])


def test_separant_multiplies_when_nonlinear(ring):
    """Chain x^2 - y: D(x^2 - y) = 2 x x' - y', so x' reduces with the separant 2x."""
    rk = Ranking(ring, (("x",), ("y",)))
    chain = [make_element(ring, rk, ring.from_sympy(jet("x") ** 2 - jet("y")))]
    r = ring.to_sympy(reduce(ring, rk, ring.from_sympy(jet("x", 1)), chain))
    # 2x * x' - (2 x x' - y') = y' ; then nothing of degree >= 2 in x remains
    assert sp.expand(r - jet("y", 1)) == 0


polys = st.lists(st.tuples(st.integers(0, 3), st.integers(0, 2), st.integers(0, 1), st.integers(-5, 5)),
                 min_size=1, max_size=6)


def _poly(ring, terms):
    e = sum(c * jet("x") ** i * jet("y") ** j * constant("p") ** k for i, j, k, c in terms)
    return ring.from_sympy(e)


@settings(max_examples=60, deadline=None)
@given(f=polys, g=polys)
def test_prem_property(f, g):
    """prem(f, g): degree below deg g, and I^k f - prem is a multiple of g for some k <= deg f - deg g + 1."""
    ring = JetRing(["x", "y"], 1, ["p"])
    F, G = _poly(ring, f), _poly(ring, g)
    v = ring.jet_index("x", 0)
    d = G.degrees()[v]
    if G.is_zero() or d == 0:
        return
    initial = JetRing.coeff(G, v, d)
    r = prem(F, G, v, d, initial)
    assert r.is_zero() or r.degrees()[v] < d
    n = F.degrees()[v] if not F.is_zero() else 0
    ok = False
    for k in range(max(n - d + 1, 0) + 1):
        try:
            (initial ** k * F - r) / G
            ok = True
            break
        except Exception:  # flint DomainError: not exact
            continue
    assert ok


@settings(max_examples=40, deadline=None)
@given(terms=polys, k=st.integers(0, 3))
def test_coefficient_extraction(terms, k):
    ring = JetRing(["x", "y"], 1, ["p"])
    F = _poly(ring, terms)
    v = ring.jet_index("x", 0)
    ref = sp.Poly(ring.to_sympy(F), jet("x")).as_expr().coeff(jet("x"), k) if k else \
        ring.to_sympy(F).subs(jet("x"), 0)
    assert sp.expand(ring.to_sympy(JetRing.coeff(F, v, k)) - ref) == 0
