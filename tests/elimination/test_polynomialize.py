"""Polynomialisation (issue 14, docs/polynomialisation.md): each rule, the branch and non-zero
conditions, derived inputs, the errors, the YAML round trip, and the key property: the ARRs of
the polynomial twin vanish on trajectories of the ORIGINAL (non-polynomial) model."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest
import sympy as sp
from click.testing import CliRunner

from rpinn.elimination.arr import ModelError
from rpinn.elimination.jets import constant, jet, prolong, split
from rpinn.elimination.model import load_model
from rpinn.elimination.polynomial_twin import is_polynomial, twin_yaml
from rpinn.systems import load

NEW_SYSTEMS = ["three_tank_torricelli", "pendulum_friction", "cstr_arrhenius", "enzyme_mm"]


def model_of(equations: str, *, states="[x]", inputs="[u]", outputs="{y: x}", params="[a]", extra=""):
    text = textwrap.dedent(f"""\
        name: toy
        states: {states}
        inputs: {inputs}
        outputs: {outputs}
        parameters: {params}
        equations:
        """) + textwrap.indent(textwrap.dedent(equations), "  ") + textwrap.dedent(extra)
    return load_model(text)


def texts(m):
    return {e.name: e.text for e in m.equations}


def all_polynomial(m):
    return all(is_polynomial(e.residual) for e in m.equations)


# ----------------------------------------------------------------------------- the rules
def test_sqrt_is_one_algebraic_variable_with_its_branch():
    m = model_of("e1: der(x) = u - a*sqrt(x)\n")
    assert m.original is not None and m.original.equations[0].text == "der(x) = u - a*sqrt(x)"
    assert m.algebraic == ("sqrt1",) and m.states == ("x",)
    assert texts(m)["def_sqrt1"] == "sqrt1**2 = x"
    assert texts(m)["e1"] == "der(x) = -a*sqrt1 + u"
    assert any(b.startswith("sqrt1 >= 0") for b in m.branches)
    assert any(b.startswith("x >= 0") for b in m.branches)
    assert m.definitions == {"sqrt1": "sqrt(x)"} and all_polynomial(m)


def test_rational_powers_share_one_root():
    m = model_of("e1: der(x) = u - a*x^1.5 + x**(1/2) + x^(-1/2)\n")
    assert m.algebraic == ("sqrt1",)
    e1 = m.equation("e1")
    x, r = jet("x"), jet("sqrt1")
    assert sp.simplify(e1.rhs - (jet("u") - constant("a") * x * r + r + r / x)) == 0
    assert sp.expand(e1.denominator) == x  # x**(-1/2) = sqrt1/x: cleared, recorded non-zero
    assert any(z.startswith("x != 0") for z in m.nonzero)


def test_odd_root_has_no_branch():
    m = model_of("e1: der(x) = u - a*x^(1/3)\n")
    assert texts(m)["def_root1"] == "root1**3 = x" and m.branches == ()


def test_exp_is_differential_and_exp_of_a_multiple_is_a_power():
    m = model_of("e1: der(x) = u - a*exp(x) + exp(2*x)\n")
    assert m.states == ("x", "exp1")
    assert texts(m)["def_exp1"] == "der(exp1) = der(x)*exp1"
    assert sp.expand(m.equation("e1").rhs - (jet("u") - constant("a") * jet("exp1") + jet("exp1") ** 2)) == 0
    assert any(b.startswith("exp1 > 0") for b in m.branches)


def test_exp_of_a_rational_argument_clears_the_denominator():
    m = model_of("e1: der(x) = u - a*exp(-1/x)\n", extra="simulation: {valid_region: ['x > 0']}\n")
    eq = m.equation("def_exp1")
    x, e = jet("x"), jet("exp1")
    assert sp.expand(eq.residual - (x ** 2 * jet("exp1", 1) - e * jet("x", 1))) == 0 or \
        sp.expand(eq.residual + (x ** 2 * jet("exp1", 1) - e * jet("x", 1))) == 0
    assert any(z.startswith("x**2 != 0") for z in m.nonzero)


def test_log():
    m = model_of("e1: der(x) = u - a*log(x)\n")
    assert texts(m)["def_log1"] == "der(log1)*x = der(x)"
    assert any(b.startswith("x > 0") for b in m.branches)


def test_sin_and_cos_share_one_pair_two_relations():
    m = model_of("e1: der(x) = w\ne2: der(w) = -a*sin(x) + cos(x)*u\n", states="[x, w]")
    assert m.states == ("x", "w", "sin1") and m.algebraic == ("cos1",)
    t = texts(m)
    assert t["def_sin1"] == "der(sin1) = cos1*der(x)"
    assert t["def_cos1"] == "cos1**2 + sin1**2 = 1"
    assert len(m.equations) == 2 + 1 + 2  # no third, redundant relation der(c) = -s*der(x)


def test_cos_first_makes_cos_the_state():
    m = model_of("e1: der(x) = u - a*cos(x)\n")
    assert m.states == ("x", "cos1") and m.algebraic == ("sin1",)
    assert texts(m)["def_cos1"] == "der(cos1) = -der(x)*sin1"


def test_tan_and_tanh():
    m = model_of("e1: der(x) = u - a*tan(x) + tanh(x)\n")
    t = texts(m)
    assert t["def_tan1"] == "der(tan1) = der(x)*(tan1**2 + 1)"
    assert t["def_tanh1"] == "der(tanh1) = der(x)*(-tanh1**2 + 1)"


def test_abs_and_sign_take_the_sign_of_the_valid_region():
    m = model_of("e1: der(x) = u - a*abs(x - 1)*sign(x - 1)\n",
                 extra="simulation: {valid_region: ['x <= 0.5']}\n")
    assert m.algebraic == () and texts(m)["e1"] == "der(x) = a*(-x + 1) + u"


def test_function_of_inputs_is_a_derived_input():
    m = model_of("e1: der(x) = -a*x + sin(u) + exp(u)\n")
    assert m.unknowns == ("x",) and set(m.inputs) == {"u", "sin_1", "exp_1"}
    assert m.derived == {"sin_1": "sin(u)", "exp_1": "exp(u)"}
    from rpinn.elimination.polynomial_twin import derived_signals
    got = derived_signals(m, {"u": np.array([0.0, 1.0])})
    assert np.allclose(got["sin_1"], np.sin([0, 1])) and np.allclose(got["exp_1"], np.exp([0, 1]))


def test_function_of_constants_is_a_constant():
    m = load_model(textwrap.dedent("""\
        name: toy
        states: [x]
        inputs: [u]
        outputs: {y: x}
        constants: {g: 4.0}
        parameters: [a]
        equations:
          e1: der(x) = u - a*sqrt(g)*x
        """))
    assert m.constants["c_sqrt1"] == 2.0 and m.unknowns == ("x",)


def test_polynomial_models_are_untouched():
    m = load("friction")
    assert m.original is None and m.derived == {} and m.branches == ()


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize("eq, what", [
    ("der(x) = u - a*foo(x)", "unknown function foo()"),
    ("der(x) = u - a*abs(x)", "the sign of x in abs(x) is not fixed"),
    ("der(x) = u - a*x^sqrt(2)", "not an integer or a rational number"),
    ("der(x) = u - x^a", "not an integer or a rational number"),
    ("der(x) = u - exp(a)*x", "a function of parameters only"),
])
def test_what_cannot_be_polynomialised_is_a_clear_model_error(eq, what):
    with pytest.raises(ModelError) as info:
        model_of(f"e1: {eq}\n")
    assert what in info.value.what and info.value.where == "equation e1" and info.value.fix


def test_abs_error_names_the_fix():
    with pytest.raises(ModelError) as info:
        model_of("e1: der(x) = u - a*abs(x)\n")
    assert "valid_region" in info.value.fix


# ----------------------------------------------------------------------------- mixing, YAML
MIXED = """\
e1: der(x) = w
e2: der(w) = -a*sin(x) - b*w + u*exp(-x)
e3: der(z) = -c*sqrt(z) + (2 + sin(u))/(1 + z)
"""


def _mixed():
    text = textwrap.dedent("""\
        name: mixed
        states: [x, w, z]
        inputs: [u]
        outputs: {y1: x, y2: z}
        parameters:
          a: {true: 4.0}
          b: {true: 0.3}
          c: {true: 1.5}
        equations:
        """) + textwrap.indent(MIXED, "  ") + textwrap.dedent("""\
        simulation:
          solver: rk4
          dt: 0.002
          t_end: 4.0
          initial: {x: 0.4, w: 0, z: 1.0}
          inputs:
            u: {kind: sine, amplitude: 1.0, frequency: 0.5, offset: 0.2}
        """)
    return load_model(text)


def test_a_model_mixing_several_functions():
    m = _mixed()
    assert all_polynomial(m)
    assert set(m.definitions) == {"sin1", "cos1", "sqrt1", "exp1", "sin_1"} and m.derived == {"sin_1": "sin(u)"}
    assert set(m.states) == {"x", "w", "z", "sin1", "exp1"} and set(m.algebraic) == {"cos1", "sqrt1"}
    assert any(z.startswith("z + 1 != 0") for z in m.nonzero)
    assert twin_yaml(m) == twin_yaml(_mixed())  # deterministic


@pytest.mark.parametrize("name", ["mixed", *NEW_SYSTEMS])
def test_the_yaml_reads_back_to_the_same_twin(name, tmp_path):
    m = _mixed() if name == "mixed" else load(name)
    path = tmp_path / "twin.yaml"
    path.write_text(twin_yaml(m))
    back = load_model(str(path))
    assert back.original is None and back.unknowns == m.unknowns and back.inputs == m.inputs
    assert [e.name for e in back.equations] == [e.name for e in m.equations]
    for a, b in zip(m.equations, back.equations):
        assert sp.simplify(a.residual / b.residual).is_number, a.name


def test_cli_polynomialize(tmp_path):
    from rpinn.cli.main import cli
    out = tmp_path / "t.yaml"
    res = CliRunner().invoke(cli, ["polynomialize", "three_tank_torricelli", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "def_sqrt1" in out.read_text() and load_model(str(out)).algebraic == ("sqrt1", "sqrt2", "sqrt3")
    res = CliRunner().invoke(cli, ["derive", "pendulum_friction", "--method", "ritt"])
    assert res.exit_code == 0 and "ARR1" in res.output


# ----------------------------------------------------------------------------- simulation, data
def test_the_simulator_integrates_the_original_equations():
    from rpinn.elimination.simulation.compile import compile_model
    m = load("three_tank_torricelli")
    system = compile_model(m.original)
    assert "math.sqrt" in system.source
    run = m.simulate(snr_db=None)
    h1, h3 = run.clean["h1"], run.clean["h3"]
    dt = run.t[1] - run.t[0]
    d = np.gradient(h1, dt)[100:-100]   # der(h1) = u1 - k1*sqrt(h1 - h3), up to the step jumps
    rhs = (run.clean["u1"] - 0.4314 * np.sqrt(h1 - h3))[100:-100]
    assert np.median(np.abs(d - rhs)) < 1e-5


def test_derived_inputs_come_with_the_data(tmp_path):
    m = model_of("e1: der(x) = -a*x + sin(u)\n", params="{a: {true: 1.0}}", extra=textwrap.dedent("""\
        simulation:
          dt: 0.01
          t_end: 2.0
          initial: {x: 0}
          inputs: {u: {kind: sine, amplitude: 1, frequency: 0.5}}
        """))
    run = m.simulate(snr_db=None)
    assert np.allclose(run.inputs["sin_1"], np.sin(run.inputs["u"]))
    path = tmp_path / "d.csv"
    from rpinn.elimination.simulation import simulate
    simulate(m, snr_db=None).to_csv(str(path))       # the file holds the original signals only
    data = m.load_data(path)
    assert np.allclose(data.inputs["sin_1"], np.sin(data.inputs["u"]))
    run.to_csv(str(path))                              # or the derived ones as well
    assert np.allclose(m.load_data(path).inputs["sin_1"], np.sin(data.inputs["u"]))


# ----------------------------------------------------------------------------- the key property
DIGITS = 30


def _input_jets(spec, t, top):
    s = sp.Symbol("t")
    if isinstance(spec, dict) and spec.get("kind") == "sine":
        f = spec.get("offset", 0) + spec["amplitude"] * sp.sin(2 * sp.pi * spec["frequency"] * s + spec.get("phase", 0))
        return [sp.N(sp.diff(f, s, j).subs(s, sp.Float(repr(float(t)), DIGITS)), DIGITS) for j in range(top + 1)]
    return None


def _point(twin, run, k, top):
    """Every jet of the twin up to ``top`` at sample ``k`` of a run of the ORIGINAL model."""
    from rpinn.elimination.expressions import Scope, parse_expression
    orig = twin.original
    F = lambda v: sp.Float(repr(float(v)), DIGITS)  # noqa: E731
    vals = {constant(c): F(v) for c, v in twin.constants.items()}
    vals.update({constant(p): F(v) for p, v in run.meta["parameters"].items()})
    for u in orig.inputs:
        jets = _input_jets(run.meta["inputs"][u], run.t[k], top + 1) or [F(run.clean[u][k])] + [0] * (top + 1)
        vals.update({jet(u, j): sp.sympify(v) for j, v in enumerate(jets)})
    vals.update({jet(v, 0): F(run.clean[v][k]) for v in orig.unknowns})
    scope = Scope(signals=frozenset(orig.unknowns + orig.inputs), der_allowed=frozenset(),
                  constants=frozenset(orig.constants) | frozenset(orig.parameters), functions=True)
    for name, text in twin.definitions.items():
        if name in twin.constants:
            continue
        expr = parse_expression(text, scope, where=name)
        if name in twin.derived:   # a derived input: its jets from the input jets
            for j, d in enumerate(prolong(expr, frozenset(orig.inputs), top + 1)):
                vals[jet(name, j)] = sp.N(d.xreplace(vals), DIGITS)
        else:
            vals[jet(name, 0)] = sp.N(expr.xreplace(vals), DIGITS)
    ders = {e.name: prolong(e.residual, twin.signals, top) for e in twin.equations}
    for level in range(top + 1):
        unknowns = ([jet(s, level + 1) for s in twin.states]
                    + ([jet(z, level) for z in twin.algebraic] if level else [])
                    + [jet(y, level) for y in twin.outputs])
        eqs = [sp.expand(ders[e.name][level].xreplace(vals)) for e in twin.equations]
        eqs = [q for q in eqs if q.free_symbols]
        A, b = sp.linear_eq_to_matrix(eqs, unknowns)
        sol = (A.T * A).LUsolve(A.T * b)
        vals.update({u: sp.N(v, DIGITS) for u, v in zip(unknowns, sol)})
    return vals


def _vanish(twin, bundle, n_points=(1 / 3, 2 / 3), moved=None):
    from helpers import ast_to_sympy
    run = twin.simulate(snr_db=None)
    arrs = [(a.name, sp.expand(ast_to_sympy(a.to_dict()["expr"] if hasattr(a, "to_dict") else a.expr)))
            for a in bundle.arrs]
    top = max(max(a.orders.values(), default=0) for a in bundle.arrs)
    n = len(run.t)
    for frac in n_points:
        k = int(frac * n)
        point = _point(twin, run, k, top)
        for y in twin.outputs:
            assert abs(float(point[jet(y, 0)]) - run.clean[y][k]) <= 1e-9 * (1 + abs(run.clean[y][k]))
        sub = {}
        for sym, v in point.items():
            name, j = split(sym)
            key = (f"par_{name}" if name in twin.parameters else f"const_{name}" if name in twin.constants
                   else f"{name}_{j}")
            sub[sp.Symbol(key)] = v
        if moved:   # one parameter 1 % off: the relation no longer vanishes
            sub[sp.Symbol(f"par_{moved}")] *= sp.Float("1.01", DIGITS)
        for name, expr in arrs:
            terms = [t.xreplace(sub) for t in sp.Add.make_args(expr)]
            scale = sum(abs(t) for t in terms)
            assert scale > 0 and not any(t.free_symbols for t in terms), name
            assert abs(sp.Add(*terms)) / scale < 1e-12, f"{twin.name}/{name} at t = {run.t[k]}"


@pytest.mark.parametrize("name", ["three_tank_torricelli", "pendulum_friction", "cstr_arrhenius"])
def test_arrs_of_the_twin_vanish_on_the_original_trajectory(name):
    twin = load(name)
    assert twin.original is not None
    _vanish(twin, twin.derive("ritt"))


def test_arrs_of_the_mixed_model_vanish_on_its_original_trajectory():
    twin = _mixed()
    _vanish(twin, twin.derive("groebner"))


def test_the_vanishing_check_can_fail():
    twin = load("pendulum_friction")
    with pytest.raises(AssertionError):
        _vanish(twin, twin.derive("ritt"), n_points=(0.5,), moved="a")
