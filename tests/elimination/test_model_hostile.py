"""Model files a hostile or careless user writes: one clear ModelError each, never a traceback (issue 15)."""
from __future__ import annotations

import pytest

from helpers import TOY_MODEL_TEXT
from rpinn.elimination.arr import ModelError
from rpinn.elimination.model import load_model
from rpinn.systems import resolve

BASE = TOY_MODEL_TEXT


def error(text: str) -> str:
    with pytest.raises(ModelError) as exc:
        load_model(text, path="m.yaml")
    return str(exc.value)


@pytest.mark.parametrize("text, message", [
    (BASE.replace("constants: {c: 2}", "constants:\n  c: 2\n  c: 3"), r"line 7.*duplicate key 'c' \(first given on line 6\)"),
    (BASE + "equations:\n  e2: x = u\n", r"line 9.*duplicate key 'equations' \(first given on line 7\)"),
    (BASE + "  e1: der(x) = u\n", r"line 9.*duplicate key 'e1' \(first given on line 8\)"),
])
def test_duplicate_keys_are_errors_with_lines(text, message):
    import re
    msg = error(text)
    assert re.search(message, msg), msg
    assert "remove or rename" in msg


@pytest.mark.parametrize("equation, message", [
    ("der(x) = u/(c - 2)", r"divides by c - 2, which is zero with the constants' values \(c\)"),
    ("der(x) = u/0", r"division by zero"),
    ("der(x) = u/(x - x)", r"division by zero"),
])
def test_zero_divisors_are_errors(equation, message):
    import re
    msg = error(BASE.replace("-a*x + u", equation.split("= ", 1)[1]))
    assert re.search(message, msg), msg


def test_zero_divisor_in_an_output():
    assert "divides by" in error(BASE.replace("outputs: {y: x}", "outputs: {y: x/(c - 2)}"))


@pytest.mark.parametrize("equation", ["1 = 2", "c = 3", "2*c = 5"])
def test_false_equations_without_unknowns_are_errors(equation):
    msg = error(BASE + f"  e2: {equation}\n")
    assert "is false: it has no unknown" in msg and "e2" in msg


def test_true_equation_without_unknowns_is_an_error():
    assert "identically true" in error(BASE + "  e2: c = 2\n")


def test_deep_parentheses_are_one_line_errors():
    deep = "(" * 5000 + "x" + ")" * 5000
    msg = error(BASE.replace("-a*x + u", deep + " + u"))
    assert "nests 5000 parentheses deep (at most 100)" in msg


def test_many_unary_minus_signs_are_one_line_errors():
    msg = error(BASE.replace("-a*x + u", "-" * 20000 + "x"))
    assert "equation e1" in msg and "nested too deeply" in msg


def test_deeply_nested_yaml_is_a_one_line_error():
    assert "nested too deeply" in error(BASE + "description: " + "[" * 20000 + "]" * 20000 + "\n")


@pytest.mark.parametrize("path", ["./friction.yaml", "models/friction.yaml", "./friction"])
def test_a_missing_path_is_not_the_bundled_model(path):
    with pytest.raises(ModelError, match="file not found"):
        resolve(path)
    assert resolve("friction").name == "friction.yaml" == resolve("friction.yaml").name
