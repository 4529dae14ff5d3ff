"""The expression parser: round trips and precedence (property tests)."""
from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from rpinn.elimination.arr import ModelError
from rpinn.elimination.expressions import Scope, parse_equation, parse_expression
from rpinn.elimination.jets import constant, jet

SCOPE = Scope(signals=frozenset({"x", "u", "I"}), der_allowed=frozenset({"x"}),
              constants=frozenset({"a", "lambda", "E"}))
LEAVES = {"x": jet("x"), "u": jet("u"), "I": jet("I"), "a": constant("a"), "lambda": constant("lambda"),
          "E": constant("E"), "der(x)": jet("x", 1), "der(x, 2)": jet("x", 2)}


def parse(text: str) -> sp.Expr:
    return parse_expression(text, SCOPE, where="test")


@st.composite
def expressions(draw, depth=3):
    """(text, sympy value) pairs built from the grammar."""
    if depth == 0 or draw(st.booleans()):
        if draw(st.booleans()):
            n = draw(st.integers(0, 50))
            d = draw(st.sampled_from([1, 2, 4, 10]))
            text = str(n) if d == 1 else (f"{n}/{d}" if draw(st.booleans()) else f"{n / d!r}")
            return f"({text})", sp.Rational(n, d)
        leaf = draw(st.sampled_from(sorted(LEAVES)))
        return leaf, LEAVES[leaf]
    op = draw(st.sampled_from(["+", "-", "*", "^", "**", "neg"]))
    lt, lv = draw(expressions(depth=depth - 1))
    if op == "neg":
        return f"-({lt})", -lv
    if op in ("^", "**"):
        k = draw(st.integers(0, 3))
        return f"({lt}){op}{k}", lv ** k
    rt, rv = draw(expressions(depth=depth - 1))
    val = {"+": lv + rv, "-": lv - rv, "*": lv * rv}[op]
    return f"({lt}) {op} ({rt})", val


@settings(max_examples=200, deadline=None)
@given(expressions())
def test_round_trip_against_sympy(pair):
    text, value = pair
    assert sp.expand(parse(text) - value) == 0


@pytest.mark.parametrize("text, expected", [
    ("-x^2", -jet("x") ** 2),
    ("2^3^2", sp.Integer(2 ** 9)),
    ("a*x/u", constant("a") * jet("x") / jet("u")),
    ("x - u - a", jet("x") - jet("u") - constant("a")),
    ("x**-1", 1 / jet("x")),
    ("1e-3*x", sp.Rational(1, 1000) * jet("x")),
    ("lambda*I + E", constant("lambda") * jet("I") + constant("E")),
    ("der(x,2) - der(x)", jet("x", 2) - jet("x", 1)),
])
def test_precedence_and_names(text, expected):
    assert sp.expand(parse(text) - expected) == 0


def test_equation_sides():
    lhs, rhs = parse_equation("der(x) = -a*x + u", SCOPE, where="e1")
    assert lhs == jet("x", 1) and sp.expand(rhs - (-constant("a") * jet("x") + jet("u"))) == 0


@pytest.mark.parametrize("text, fragment", [
    ("x +", "ends too early"),
    ("x = u = a", "more than one '='"),
    ("der(u)", "u is not a state"),
    ("der(x, 0)", "not a positive integer"),
    ("der(3)", "needs a variable name"),
    ("x y", "unexpected 'y'"),
    ("x / 0", "division by zero"),
])
def test_errors(text, fragment):
    with pytest.raises(ModelError) as info:
        if "=" in text:
            parse_equation(text, SCOPE, where="e1")
        else:
            parse(text)
    assert fragment in info.value.what
