"""The ARR bundle AST: closed vocabulary, validation naming the bad node, JSON round trip."""
from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination import arr as A
from rpinn.elimination.arr import FormatError


def bundle(expr=None):
    expr = expr or A.add(A.mul(A.const("Ke"), A.sig("y1", 0)), A.mul(A.num(-1), A.par("b1"), A.sig("y1", 1)))
    arr = A.Arr(name="ARR1", equations=["e1", "y1"], expr=expr, faults=["f1"], mso="MSO1")
    return A.ArrBundle(system="demo", method="groebner",
                       signals=[{"name": "y1", "role": "output"}, {"name": "U", "role": "input"}],
                       parameters=[{"name": "b1", "guess": 0.1, "bounds": [0.0, None], "true": None}],
                       constants={"Ke": 0.1}, arrs=[arr])


def test_arr_fields_are_derived_from_the_expression():
    a = bundle().arrs[0]
    assert a.orders == {"y1": 1}
    assert a.parameters == ["b1"]
    assert a.text == "Ke*y1 - b1*y1'"


def test_json_round_trip_is_byte_identical():
    text = bundle().to_json()
    again = A.ArrBundle.from_json(text)
    assert again.to_json() == text
    assert json.loads(text)["format"] == "rpinn-arr" and json.loads(text)["version"] == 1


leaf = st.one_of(st.integers(-9, 9).map(A.num), st.sampled_from([A.sig("y1", 0), A.sig("y1", 2), A.sig("U", 1)]),
                 st.just(A.par("b1")), st.just(A.const("Ke")))
tree = st.recursive(leaf, lambda kids: st.one_of(
    st.lists(kids, min_size=2, max_size=3).map(lambda a: A.add(*a)),
    st.lists(kids, min_size=2, max_size=3).map(lambda a: A.mul(*a)),
    st.tuples(kids, st.integers(2, 3)).map(lambda t: A.pow_(*t))), max_leaves=12)


@settings(max_examples=50, deadline=None)
@given(expr=tree)
def test_any_valid_tree_round_trips(expr):
    A.validate_expr(expr)
    text = bundle(expr).to_json()
    assert A.ArrBundle.from_json(text).to_json() == text


@pytest.mark.parametrize("node,needle", [
    ({"fun": "sin", "args": []}, "unknown node"),
    ({"op": "div", "args": [A.num(1), A.num(2)]}, "unknown operator 'div'"),
    ({"num": 0.5}, "must be a string"),
    ({"var": "w1", "d": 0}, "unknown variable 'w1'"),
    ({"op": "pow", "args": [A.sig("y1"), {"num": "1/2"}]}, "not an integer >= 2"),
    ({"sig": "y1", "d": -1}, "bad sig node"),
])
def test_validation_names_the_bad_node(node, needle):
    with pytest.raises(FormatError, match=needle.replace("(", r"\(")):
        A.validate_expr(A.add(A.num(1), node))


def test_bundle_validation_names_the_arr_and_the_missing_signal():
    d = bundle().to_dict()
    d["arrs"][0]["expr"] = A.add(A.sig("y9", 0), A.num(1))
    with pytest.raises(FormatError, match="ARR1 uses signal 'y9'"):
        A.ArrBundle.from_dict(d)
    d = bundle().to_dict()
    d["arrs"][0]["expr"] = {"op": "add", "args": [A.num(1), {"oops": 1}]}
    with pytest.raises(FormatError) as info:
        A.ArrBundle.from_dict(d)
    assert "arrs.ARR1" in info.value.one_line() and "oops" in info.value.one_line()


def test_fold_evaluates():
    from fractions import Fraction
    expr = bundle().arrs[0].expr
    val = A.fold(expr, num=lambda f: f, sig=lambda n, d: {("y1", 0): Fraction(2), ("y1", 1): Fraction(3)}[(n, d)],
                 par=lambda n: Fraction(1, 2), const=lambda n: Fraction(1, 10), add=sum,
                 mul=lambda a: __import__("math").prod(a), pow=lambda b, n: b ** n)
    assert val == Fraction(1, 10) * 2 - Fraction(1, 2) * 3


def test_not_a_bundle():
    with pytest.raises(FormatError, match="not an rpinn ARR bundle"):
        A.ArrBundle.from_json("{}")
    with pytest.raises(FormatError, match="invalid JSON"):
        A.ArrBundle.from_json("{", file="x.json")
