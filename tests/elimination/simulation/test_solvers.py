"""Solvers: RK4 is fourth-order accurate against scipy's high-accuracy solution; divergence is caught."""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination.arr import SimulationError
from rpinn.elimination.model import load_model
from rpinn.elimination.simulation import simulate

EXPLODE = """
name: explode
states: [x]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = x^2 + u
simulation:
  dt: 0.001
  t_end: 2
  initial: {x: 1}
  inputs: {u: 0}
"""

SINE = {"U": {"kind": "sine", "amplitude": 5, "frequency": 3, "offset": 10}}
CLEAN = float("inf")


def test_rk4_converges_at_fourth_order():
    """Global error of RK4 ~ C h^4 (Hairer, Norsett & Wanner 1993, Thm II.3.6): halving h divides it by 16."""
    kw = dict(snr_db=CLEAN, inputs=SINE, t_end=0.5)
    ref = simulate("friction_linear", solver="scipy", dt=5e-4, **kw)          # DOP853, rtol 1e-10
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        r = simulate("friction_linear", dt=dt, **kw)
        stride = int(round(dt / 5e-4))
        errors.append(max(np.max(np.abs(r.clean[s] - ref.clean[s][::stride])) for s in ("i", "w1", "w2")))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.5)), orders


def test_rk4_and_scipy_agree_on_the_paper_data_set():
    a = simulate("friction", snr_db=CLEAN, t_end=0.3)
    b = simulate("friction", snr_db=CLEAN, t_end=0.3, solver="scipy")
    for s in ("i", "w1", "w2", "Fc"):
        assert np.max(np.abs(a.clean[s] - b.clean[s])) <= 1e-6 * np.max(np.abs(b.clean[s])), s


def test_scipy_solver_restarts_at_input_jumps():
    m = load_model("""
name: integrator
states: [x]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = u
simulation: {dt: 0.01, t_end: 1, inputs: {u: {kind: piecewise, times: [0, 0.5], values: [1, -2]}}}
""")
    for solver in ("rk4", "scipy"):
        r = simulate(m, solver=solver, snr_db=CLEAN)
        exact = np.where(r.t <= 0.5, r.t, 0.5 - 2 * (r.t - 0.5))
        assert np.allclose(r.clean["x"], exact, atol=1e-9), solver


@pytest.mark.parametrize("solver", ["rk4", "scipy"])
def test_divergence_stops_with_time_state_and_hint(solver):
    # x' = x^2, x(0) = 1 blows up at t = 1
    with pytest.raises(SimulationError) as info:
        simulate(load_model(EXPLODE), solver=solver)
    msg = str(info.value)
    assert "diverged at t = " in msg and "state x = " in msg and "valid region" in msg and "--dt" in msg
    t = float(msg.split("diverged at t = ")[1].split(" s")[0])
    assert 0.9 < t < 1.01


def test_falling_input_leaves_the_friction_valid_region():
    falling = {"U": {"kind": "steps", "levels": [2, 24], "hold": [0.08, 0.2], "order": "falling"}}
    with pytest.raises(SimulationError, match=r"leaves the model's valid region \(r1\*w1 - r2\*w2 >= 0\) at t = "):
        simulate("friction", inputs=falling)


def test_scipy_has_an_evaluation_budget_and_checks_its_method():
    from rpinn.systems import load
    m = load("friction")
    m.simulation = {**m.simulation, "scipy": {"max_evaluations": 50}}
    with pytest.raises(SimulationError, match=r"used up its budget of right-hand-side evaluations"):
        simulate(m, solver="scipy", t_end=0.01)
    m.simulation = {**m.simulation, "scipy": {"method": "Euler"}}
    with pytest.raises(SimulationError, match=r"simulation.scipy.method: unknown solve_ivp method 'Euler'"):
        simulate(m, solver="scipy")
