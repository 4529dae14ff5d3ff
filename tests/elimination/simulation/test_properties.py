"""Invariants of the simulator, checked on random cases."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from rpinn.elimination.model import load_model
from rpinn.elimination.simulation import FaultInjection, simulate

CLEAN = float("inf")


@settings(max_examples=15, deadline=None)
@given(a=st.floats(0.2, 20), b=st.floats(-5, 5), u0=st.floats(-3, 3), u1=st.floats(-3, 3), x0=st.floats(-2, 2))
def test_first_order_lag_matches_the_exact_solution(a, b, u0, u1, x0):
    """x' = -a x + b u with a piecewise-constant u has a closed-form solution; RK4 at dt = 1e-3
    must match it to its O(h^4) error (a h <= 0.02 here)."""
    m = load_model(f"""
name: lag
states: [x]
inputs: [u]
outputs: {{y: x}}
constants: {{b: {b!r}}}
parameters: {{a: {{true: {a!r}}}}}
equations:
  e1: der(x) = -a*x + b*u
simulation: {{dt: 0.001, t_end: 1, initial: {{x: {x0!r}}},
             inputs: {{u: {{kind: piecewise, times: [0, 0.5], values: [{u0!r}, {u1!r}]}}}}}}
""")
    r = simulate(m, snr_db=CLEAN)
    t = r.t
    x_half = u0 * b / a + (x0 - u0 * b / a) * np.exp(-a * 0.5)
    exact = np.where(t <= 0.5, u0 * b / a + (x0 - u0 * b / a) * np.exp(-a * t),
                     u1 * b / a + (x_half - u1 * b / a) * np.exp(-a * (t - 0.5)))
    assert np.max(np.abs(r.clean["x"] - exact)) <= 1e-9 * (1 + np.max(np.abs(exact)))


@settings(max_examples=8, deadline=None)
@given(size=st.floats(0.1, 3.0), seed=st.integers(0, 1000))
def test_actuator_fault_equals_an_input_shift(size, seed):
    """f1 enters e1 (L i' = U - R i - Ke w1 + f1): a step f1 from t = 0 is the same as U + size."""
    base = simulate("friction", seed=seed, snr_db=CLEAN, t_end=0.2)
    spec = base.meta["inputs"]["U"]
    shifted = {"U": {"kind": "piecewise", "times": spec["starts"], "values": [v + size for v in spec["levels"]]}}
    faulty = simulate("friction", seed=seed, snr_db=CLEAN, t_end=0.2, faults=[FaultInjection("f1", size, 0.0)])
    moved = simulate("friction", seed=seed, snr_db=CLEAN, t_end=0.2, inputs=shifted)
    for s in ("i", "w1", "w2"):
        assert np.allclose(faulty.clean[s], moved.clean[s], rtol=1e-12, atol=1e-12), s
