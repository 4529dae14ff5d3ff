"""The one FLINT ring: ``Ring`` and its jet specialisation ``JetRing``."""
from __future__ import annotations

import flint
import sympy as sp

from rpinn.elimination.canonical import canonical, canonical_of
from rpinn.elimination.jets import constant, jet
from rpinn.elimination.ring import JetRing, Ring, primitive


def test_ring_round_trip_and_canonical():
    y0, y1, a = jet("y", 0), jet("y", 1), sp.Symbol("a")
    ring = Ring([y1, y0, a])
    e = sp.expand(-sp.Rational(3, 2) * (y1 + a * y0 - 4))
    p = ring.from_sympy(e)
    assert isinstance(p, flint.fmpz_mpoly)
    assert sp.expand(ring.to_sympy(p) - 2 * e) == 0          # denominators cleared
    assert canonical_of(ring, primitive(p), {"y"}) == canonical(e, {"y"})


def test_jet_ring_is_a_ring():
    ring = JetRing(["x", "y"], 2, ["p"])
    assert isinstance(ring, Ring)
    assert ring.symbols == (jet("x", 0), jet("x", 1), jet("x", 2), jet("y", 0), jet("y", 1), jet("y", 2),
                            constant("p"))
    e = sp.expand(sp.Rational(1, 3) * constant("p") * jet("y", 2) - jet("x", 1) ** 2)
    f = ring.from_sympy(e)
    assert ring.index[jet("y", 2)] == ring.jet_index("y", 2) == 5
    assert sp.expand(ring.to_sympy(f) - 3 * e) == 0
    assert Ring(ring.symbols).from_sympy(e).to_dict() == f.to_dict()


# -- to_sympy without sympy's flattening builds the identical expression ---------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _slow(symbols, terms):
    return sp.Add(*[sp.Mul(sp.Integer(c), *[s ** e for s, e in zip(symbols, m) if e]) for m, c in terms])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.tuples(*[st.integers(0, 3)] * 5),
                          st.sampled_from([1, -1, 2, -3, 7, 10**30, -(10**25)])), max_size=25))
def test_to_sympy_terms_is_sympys_own_expression(raw):
    from rpinn.elimination.jets import constant, jet
    from rpinn.elimination.ring import to_sympy_terms
    symbols = [jet("y", 2), jet("y", 0), jet("u", 1), constant("k"), constant("a2")]
    terms = dict(raw)  # one coefficient per monomial, as in a polynomial
    fast = to_sympy_terms(symbols, list(terms.items()))
    slow = _slow(symbols, list(terms.items()))
    assert fast == slow
    assert fast.args == slow.args and hash(fast) == hash(slow)
    assert sp.srepr(fast) == sp.srepr(slow)


def test_pack_and_unpack_give_the_same_relation_back():
    """The form in which a method child sends its relations to the parent (derive._attempt)."""
    import pickle

    from rpinn.elimination.derive import derive
    from rpinn.elimination.jets import constant, jet
    from rpinn.elimination.ring import pack, unpack
    from rpinn.elimination.bridge import to_sympy
    from rpinn.systems import load
    rel = to_sympy(derive(load("two_compartment"), "derivation").arrs[0].expr)
    packed = pack(rel)
    assert packed[0] == "terms"
    back = unpack(pickle.loads(pickle.dumps(packed)))
    assert back == rel and sp.srepr(back) == sp.srepr(rel)
    odd = jet("y", 1) / 2 + constant("k") * jet("y", 0)  # a rational coefficient: passed through as it is
    assert pack(odd)[0] == "expr" and unpack(pack(odd)) == odd
