"""Compilation: matching, causal order, block kinds, and the errors for models that cannot be simulated."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from rpinn.elimination.arr import SimulationError
from rpinn.elimination.model import load_model
from rpinn.elimination.simulation import simulate
from rpinn.elimination.simulation.compile import compile_model
from rpinn.systems import load


def test_friction_blocks_are_explicit_in_causal_order():
    c = compile_model(load("friction"))
    assert [b.method for b in c.blocks] == ["explicit"] * 6
    order = [b.equations[0] for b in c.blocks]
    pairs = {b.equations[0]: b.variables[0] for b in c.blocks}
    assert pairs == {"e1": "der(i)", "e2": "der(w1)", "e3": "der(w2)", "e4": "TL", "e5": "Ts", "e6": "Fc"}
    # each variable is computed before it is used
    assert order.index("e6") < order.index("e4") < order.index("e2")
    assert order.index("e6") < order.index("e5") < order.index("e3")
    # the matching is a perfect matching of the bipartite equation-unknown graph (networkx check)
    m = load("friction")
    g = nx.Graph()
    unknowns = {f"der({s})" for s in m.states} | set(m.algebraic)
    for e in ("e1", "e2", "e3", "e4", "e5", "e6"):
        vs = set(m.variables_of(e))
        for v in vs:
            label = f"der({v})" if v in m.states and m.variables_of(e)[v] > 0 else v
            if label in unknowns:
                g.add_edge(("eq", e), ("var", label))
    matching = {(("eq", e), ("var", v)) for e, v in pairs.items()}
    assert nx.is_perfect_matching(g, matching)


def test_no_sympy_in_the_time_loop():
    src = compile_model(load("friction")).source
    assert "sympy" not in src and "sp." not in src
    assert src.count("d_i = ") == 6        # stage (init and plain) + four RK4 stages inlined


def test_nonlinear_algebraic_equation_uses_newton_from_declared_root(branch_yaml):
    m = load_model(branch_yaml)
    assert [b.method for b in compile_model(m).blocks] == ["newton", "explicit"]
    r = simulate(m)
    roots = r.meta["algebraic_roots"][0]
    assert roots["roots"] == [-1.0, 1.0] and roots["chosen"] == -1.0 and "declared" in roots["reason"]
    assert np.allclose(r.clean["z"], -np.sqrt(r.clean["x"] + 1), atol=1e-10)   # stays on the declared branch
    pos = simulate(m, initial={"x": 0, "z": 0.9})
    assert np.allclose(pos.clean["z"], np.sqrt(pos.clean["x"] + 1), atol=1e-10)


def test_several_roots_without_a_declared_value_is_an_error(branch_yaml):
    m = load_model(branch_yaml.replace("initial: {x: 0, z: -1}", "initial: {x: 0}"))
    with pytest.raises(SimulationError, match=r"2 real solutions for z at t = 0: -1, 1.*simulation.initial.z"):
        simulate(m)


def test_single_real_root_is_taken_and_reported():
    m = load_model("""
name: cubic
states: [x]
algebraic: [z]
inputs: [u]
outputs: {y: z}
equations:
  e1: der(x) = -x + u
  e2: z^3 + z = x + 2
simulation: {dt: 0.01, t_end: 0.5, inputs: {u: 1}}
""")
    r = simulate(m, snr_db=float("inf"))
    assert r.meta["algebraic_roots"][0]["reason"] == "the only real root"
    z, x = r.clean["z"], r.clean["x"]
    assert np.allclose(z ** 3 + z, x + 2, atol=1e-9) and r.clean["z"][0] == pytest.approx(1.0)


def test_coupled_derivatives_and_algebraic_loop_are_linear_blocks():
    m = load_model("""
name: coupled
states: [x1, x2]
algebraic: [z1, z2]
inputs: [u]
outputs: {y: x1}
equations:
  e1: der(x1) + der(x2) = u - x1 + z1
  e2: der(x1) - der(x2) = -x2
  e3: z1 = z2 + x1
  e4: z2 = -z1/2 + u
simulation: {dt: 0.01, t_end: 1, inputs: {u: 1}}
""")
    assert sorted(b.method for b in compile_model(m).blocks) == ["linear", "linear"]
    a, b = simulate(m), simulate(m, solver="scipy")
    assert np.max(np.abs(a.clean["x1"] - b.clean["x1"])) < 1e-8
    z1, z2, x1 = a.clean["z1"], a.clean["z2"], a.clean["x1"]
    assert np.allclose(z1, z2 + x1) and np.allclose(z2, -z1 / 2 + 1)


def test_second_order_state():
    m = load_model("""
name: oscillator
states: [x]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x, 2) = -4*x + u
simulation: {dt: 0.001, t_end: 1, initial: {x: 1, der(x): 0}, inputs: {u: 0}}
""")
    r = simulate(m, snr_db=float("inf"))
    assert np.allclose(r.clean["x"], np.cos(2 * r.t), atol=1e-10)


@pytest.mark.parametrize("equations, message", [
    ("  e1: der(x)^2 = x + u\n", r"not linear in der\(x\) \(degree 2\)"),
    ("  e1: der(x) = z\n  e2: z = x\n  e3: z = u\n", r"3 dynamic and algebraic equations for 2 unknowns"),
    ("  e1: der(x) = z + w\n  e2: z = u\n", r"1 equations|2 dynamic and algebraic equations for 3 unknowns"),
])
def test_unsimulatable_models_are_explained(equations, message):
    alg = "algebraic: [z, w]\n" if "w" in equations else ("algebraic: [z]\n" if "z" in equations else "")
    m = load_model(f"name: bad\nstates: [x]\n{alg}inputs: [u]\noutputs: {{y: x}}\nequations:\n{equations}"
                   "simulation: {dt: 0.1, t_end: 1, inputs: {u: 1}}\n")
    with pytest.raises(SimulationError, match=message):
        simulate(m)


def test_missing_equation_hints_at_driving_the_variable():
    m = load("three_tank")
    m.simulation = {k: v for k, v in m.simulation.items() if k != "inputs"}
    with pytest.raises(SimulationError, match=r"give the algebraic variables that no equation determines"):
        simulate(m)


def test_driven_algebraic_variable_is_recorded():
    r = simulate("three_tank", snr_db=float("inf"))
    assert np.array_equal(r.clean["q0"], r.outputs["y3"])        # y3 = q0, no noise
    assert list(r.inputs) == [] and r.jump_times == {}


NONLINEAR_LOOP = """
name: loop
states: [x]
algebraic: [z1, z2]
inputs: [u]
outputs: {y: z1}
equations:
  e1: der(x) = -x + u
  e2: z1 + z2^3 = x + 2
  e3: z1*z2 = 1
simulation: {dt: 0.01, t_end: 1, inputs: {u: 0.5}, initial: {x: 0, z1: 1, z2: 1}}
"""


def test_nonlinear_algebraic_loop_uses_multivariate_newton():
    m = load_model(NONLINEAR_LOOP)
    assert [b.method for b in compile_model(m).blocks] == ["explicit", "newton"]
    r = simulate(m, snr_db=float("inf"))
    z1, z2, x = r.clean["z1"], r.clean["z2"], r.clean["x"]
    assert np.allclose(z1 + z2 ** 3, x + 2, atol=1e-10) and np.allclose(z1 * z2, 1, atol=1e-10)
    assert z2[-1] > 1          # followed the branch through (1, 1) as x rises


def test_nonlinear_loop_needs_a_starting_point():
    m = load_model(NONLINEAR_LOOP.replace(", initial: {x: 0, z1: 1, z2: 1}", ""))
    with pytest.raises(SimulationError, match=r"equations e2, e3 are nonlinear in z1, z2 jointly.*declare simulation.initial values for z1, z2"):
        simulate(m)
