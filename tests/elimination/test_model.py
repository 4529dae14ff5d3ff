"""Model file loading and validation: every user mistake gets a clear ModelError."""
from __future__ import annotations

import textwrap

import pytest
import sympy as sp

from rpinn.elimination.arr import ModelError
from rpinn.elimination.jets import constant, jet
from rpinn.elimination.model import load_model
from rpinn.systems import bundled, load, resolve

BASE = """
name: toy
states: [x]
inputs: [u]
outputs: {y: x}
parameters: [a]
equations:
  e1: der(x) = -a*x + u
"""


def model_text(**over: str) -> str:
    """BASE with some top-level keys replaced (values are YAML snippets)."""
    lines = {k: v for k, v in (l.split(":", 1) for l in BASE.strip().splitlines() if not l.startswith("  "))}
    body = dict(lines)
    body["equations"] = "\n  e1: der(x) = -a*x + u"
    for k, v in over.items():
        body[k] = v
    return "\n".join(f"{k}:{v}" if v.startswith("\n") else f"{k}: {v.strip()}" for k, v in body.items()) + "\n"


def write(tmp_path, text: str, name: str = "m.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def error_of(tmp_path, text: str) -> ModelError:
    p = write(tmp_path, text)
    with pytest.raises(ModelError) as info:
        load_model(p)
    err = info.value
    assert err.file == str(p), "every model error names the file"
    assert err.fix, "every model error says how to fix it"
    return err


def test_base_model_loads(tmp_path):
    m = load_model(write(tmp_path, BASE))
    assert m.states == ("x",) and m.inputs == ("u",) and list(m.outputs) == ["y"]
    e1 = m.equation("e1")
    assert e1.kind == "dynamic"
    assert sp.expand(e1.residual - (jet("x", 1) + constant("a") * jet("x") - jet("u"))) == 0
    y = m.equation("y")
    assert y.kind == "output" and sp.expand(y.residual - (jet("y") - jet("x"))) == 0


def test_friction_drive_equations():
    m = load("friction")
    assert m.name == "friction_drive"
    assert m.unknowns == ("i", "w1", "w2", "TL", "Ts", "Fc")
    assert m.known_signals == ("y1", "y2", "U")
    assert [e.name for e in m.equations] == ["e1", "e2", "e3", "e4", "e5", "e6", "y1", "y2"]
    assert [e.kind for e in m.equations] == ["dynamic"] * 3 + ["algebraic"] * 3 + ["output"] * 2
    assert m.faults == {"f1": "e1", "f2": "e2", "f3": "e3", "f4": "y1", "f5": "y2"}
    e6 = m.equation("e6").residual
    a, r1, r2 = (constant(n) for n in ("alpha", "r1", "r2"))
    assert sp.expand(e6 - (jet("Fc") - a * (r1 * jet("w1") - r2 * jet("w2")) ** 2)) == 0
    assert m.parameters["alpha"].true == 200.0 and m.parameters["b1"].bounds == (0.0, None)
    assert m.constants["R"] == 0.08 and m.constants["Ke"] == 0.1 and m.constants["L"] == 0.005


def test_every_bundled_system_loads():
    names = bundled()
    assert "friction" in names and "friction_linear" in names
    for name in names:
        assert load(name).equations


def test_resolve_path_and_name(tmp_path):
    assert resolve("friction").name == "friction.yaml"
    assert resolve("systems/friction.yaml").name == "friction.yaml"
    with pytest.raises(ModelError, match="no such file or bundled system"):
        resolve("no_such_system")


@pytest.mark.parametrize("name", ["I", "E", "S", "N", "Q", "beta", "gamma", "lambda", "pi", "oo", "zeta"])
def test_sympy_builtin_names_stay_plain_symbols(tmp_path, name):
    text = f"""
    name: epi
    states: [{name}]
    parameters: [k]
    outputs: {{y: {name}}}
    equations:
      e1: der({name}) = -k*{name}**2
    """
    m = load_model(write(tmp_path, text))
    res = m.equation("e1").residual
    assert res.free_symbols == {jet(name, 1), jet(name), constant("k")}
    assert all(isinstance(s, sp.Symbol) for s in res.free_symbols)
    assert sp.expand(res - (jet(name, 1) + constant("k") * jet(name) ** 2)) == 0


def test_powers_rationals_and_der_orders(tmp_path):
    text = """
    name: p
    states: [x]
    inputs: [u]
    outputs: {y: x}
    constants: {c: 0.5}
    equations:
      e1: der(x, 2) + der(x) = c*x^2 - x**3/(1 + u) + 0.25
    """
    m = load_model(write(tmp_path, text))
    x, u, c = jet("x"), jet("u"), constant("c")
    expected = (jet("x", 2) + jet("x", 1) - c * x**2 - sp.Rational(1, 4)) * (1 + u) + x**3
    ratio = sp.cancel(m.equation("e1").residual / expected)
    assert ratio.is_Rational and ratio != 0, "denominators cleared up to a numeric factor"
    assert sp.cancel(m.equation("e1").denominator / (1 + u)).is_Rational


def test_yaml_syntax_error_has_line_number(tmp_path):
    err = error_of(tmp_path, "name: x\nstates: [a, b\ninputs: []\n")
    assert "YAML syntax error" in err.what and "line" in (err.where or "")


@pytest.mark.parametrize("text, what", [
    ("", "empty"),
    ("- a\n- b\n", "must be a mapping"),
    ("42\n", "must be a mapping"),
])
def test_empty_or_non_mapping(tmp_path, text, what):
    assert what in error_of(tmp_path, text).what


def test_unknown_key_suggests(tmp_path):
    err = error_of(tmp_path, BASE + "paramters: [b]\n")
    assert "unknown key 'paramters'" in err.what and "did you mean 'parameters'" in err.what


def test_missing_name(tmp_path):
    err = error_of(tmp_path, BASE.replace("name: toy\n", ""))
    assert "no name" in err.what


def test_undeclared_symbol_with_suggestion(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-aa*x + u"))
    assert err.where == "equation e1"
    assert "'aa' is used but not declared" in err.what and "did you mean 'a'" in err.what


def test_undeclared_symbol_in_output(tmp_path):
    err = error_of(tmp_path, BASE.replace("outputs: {y: x}", "outputs: {y: z}"))
    assert err.where == "output y" and "'z' is used but not declared" in err.what


def test_name_declared_twice(tmp_path):
    err = error_of(tmp_path, BASE.replace("states: [x]", "states: [x, x]"))
    assert "'x' is declared twice in states" in err.what


def test_name_in_two_roles(tmp_path):
    err = error_of(tmp_path, BASE.replace("parameters: [a]", "parameters: [a]\nconstants: {u: 1.0}"))
    assert "'u' is declared both in inputs and in constants" in err.what


def test_state_without_derivative(tmp_path):
    err = error_of(tmp_path, BASE.replace("states: [x]", "states: [x, z]").replace(
        "-a*x + u", "-a*x + u\n  e2: z = x"))
    assert err.where == "state z" and "has no equation with der(z)" in err.what
    assert "algebraic" in err.fix


def test_der_of_non_state(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-a*x + der(u)"))
    assert err.where == "equation e1" and "der(u): u is not a state" in err.what


def test_der_of_undeclared(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-a*x + der(q)"))
    assert "der(q): q is not declared" in err.what


def test_der_in_output(tmp_path):
    err = error_of(tmp_path, BASE.replace("outputs: {y: x}", "outputs: {y: der(x)}"))
    assert err.where == "output y" and "der(x)" in err.what


def test_guess_outside_bounds(tmp_path):
    err = error_of(tmp_path, BASE.replace("parameters: [a]", "parameters:\n  a: {guess: -1, bounds: [0, null]}"))
    assert err.where == "parameters.a.guess" and "outside its bounds" in err.what


def test_true_outside_bounds(tmp_path):
    err = error_of(tmp_path, BASE.replace("parameters: [a]",
                                          "parameters:\n  a: {guess: 1, bounds: [0, 2], true: 3}"))
    assert err.where == "parameters.a.true"


def test_unknown_function_named(tmp_path):
    # sqrt, exp, sin, log, ... are polynomialised (tests/elimination/test_polynomialize.py)
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-a*foo(x) + u"))
    assert err.where == "equation e1"
    assert "unknown function foo()" in err.what and "sqrt" in err.fix


def test_fractional_power_accepted(tmp_path):
    model = load_model(write(tmp_path, BASE.replace("-a*x + u", "-a*x^0.5 + u")))
    assert model.original is not None and "sqrt1" in model.algebraic


def test_symbolic_power_rejected(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-x^a + u"))
    assert "not an integer" in err.what


def test_equation_without_equals(tmp_path):
    err = error_of(tmp_path, BASE.replace("der(x) = -a*x + u", "der(x) + a*x - u"))
    assert "no '='" in err.what


def test_bad_character(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-a*x + u$"))
    assert "unexpected character '$'" in err.what


def test_unbalanced_parenthesis(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-a*(x + u"))
    assert "ends too early" in err.what or "expected ')'" in err.what


def test_fault_on_unknown_equation(tmp_path):
    err = error_of(tmp_path, BASE + "faults: {f1: e9}\n")
    assert err.where == "faults.f1" and "'e9', which does not exist" in err.what


def test_fault_attached_to_equation(tmp_path):
    m = load_model(write(tmp_path, BASE + "faults: {f1: e1, f2: y}\n"))
    assert m.equation("e1").faults == ("f1",) and m.equation("y").faults == ("f2",)


def test_output_used_in_equation(tmp_path):
    err = error_of(tmp_path, BASE.replace("-a*x + u", "-a*y + u"))
    assert "output 'y' is used inside a model equation" in err.what


def test_no_equations(tmp_path):
    err = error_of(tmp_path, "name: e\nstates: [x]\nequations: []\n")
    assert "no equations" in err.what


def test_yaml_booleans_do_not_eat_names(tmp_path):
    # YAML 1.1 would read 'on'/'no' as booleans; rpinn keeps them as names.
    text = BASE.replace("inputs: [u]", "inputs: [on]").replace("+ u", "+ on")
    m = load_model(write(tmp_path, text))
    assert m.inputs == ("on",)


def test_missing_file():
    with pytest.raises(ModelError) as info:
        load_model("/nonexistent/model.yaml")
    assert "file not found" in info.value.what


def test_parse_relation_rejects_unknowns():
    m = load("friction")
    r = m.parse_relation("der(y1, 2) - alpha*y2")
    assert r == jet("y1", 2) - constant("alpha") * jet("y2")
    with pytest.raises(ModelError) as info:
        m.parse_relation("w1 + y1")
    assert "unknown of the model" in info.value.what
