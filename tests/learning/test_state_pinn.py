"""The state-PINN baseline on the first-order lag (model section with var nodes)."""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination.arr import TrainingError
from rpinn.learning import FitConfig, fit

from learning_fixtures import TRUE_A, TRUE_B, lag_bundle, lag_data

SMALL = dict(method="state-pinn", hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=100, epochs=10,
             lbfgs_iters=300, batch_size=128)


def test_state_pinn_recovers_lag_parameters():
    data = lag_data()
    r = fit(lag_bundle(with_model=True), data, FitConfig(**SMALL))
    assert r.method == "state-pinn"
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 2e-2
    assert abs(r.estimates["b"] - TRUE_B) / TRUE_B < 2e-2
    np.testing.assert_allclose(r.fitted["y"], data.outputs["y"], atol=5e-3)


def test_state_pinn_needs_model_section():
    with pytest.raises(TrainingError, match="no model section"):
        fit(lag_bundle(), lag_data(), FitConfig(**SMALL))


# -- a second-order drive with an unmeasured state and an unmeasured algebraic force --------------
# x1' = x2 - x1,  x2' = u - F,  F = a*x2^2 + b*x2,  y = x1 (x2 and F are not measured).
# Like the friction drive (seed paper eqs. 27-32) in miniature: the parameters multiply unmeasured
# terms only, so a fit that lets the unmeasured unknowns shrink can drive a and b to 0.
DRIVE_A, DRIVE_B = 0.5, 1.0


def drive_bundle(guess=(0.25, 0.5)):
    from rpinn.elimination import arr as A
    neg = A.num(-1)
    eqs = [
        {"name": "e1", "kind": "dynamic", "faults": [],
         "expr": A.add(A.var("x1", 1), A.var("x1", 0), A.mul(neg, A.var("x2", 0)))},
        {"name": "e2", "kind": "dynamic", "faults": [],
         "expr": A.add(A.var("x2", 1), A.var("F", 0), A.mul(neg, A.sig("u", 0)))},
        {"name": "e3", "kind": "algebraic", "faults": [],
         "expr": A.add(A.var("F", 0), A.mul(neg, A.par("a"), A.pow_(A.var("x2", 0), 2)),
                       A.mul(neg, A.par("b"), A.var("x2", 0)))},
        {"name": "y", "kind": "output", "faults": [], "expr": A.add(A.sig("y", 0), A.mul(neg, A.var("x1", 0)))},
    ]
    return A.ArrBundle(system="drive", method="hand",
                       signals=[{"name": "y", "role": "output"}, {"name": "u", "role": "input"}],
                       parameters=[{"name": "a", "guess": guess[0], "bounds": [0.0, None], "true": DRIVE_A},
                                   {"name": "b", "guess": guess[1], "bounds": [0.0, None], "true": DRIVE_B}],
                       constants={}, arrs=[], model={"states": ["x1", "x2"], "algebraic": ["F"], "equations": eqs})


def drive_data(n=600, t_end=6.0, jump=3.0, u0=1.0, u1=2.0, snr_db=None, seed=0):
    import types

    from scipy.integrate import solve_ivp
    t = np.linspace(0.0, t_end, n)

    def rhs(_, x, u):
        return [x[1] - x[0], u - DRIVE_A * x[1] ** 2 - DRIVE_B * x[1]]
    first = t < jump
    s0 = solve_ivp(rhs, (0.0, t[first][-1]), [0.0, 0.0], t_eval=t[first], args=(u0,), rtol=1e-11, atol=1e-12)
    t1 = t[~first]
    x_jump = solve_ivp(rhs, (0.0, t1[0]), [0.0, 0.0], args=(u0,), rtol=1e-11, atol=1e-12).y[:, -1]
    s1 = solve_ivp(rhs, (t1[0], t_end), x_jump, t_eval=t1, args=(u1,), rtol=1e-11, atol=1e-12)
    x1 = np.concatenate([s0.y[0], s1.y[0]])
    u = np.where(first, u0, u1)
    if snr_db is not None:      # white noise at the given SNR (RMS signal / RMS noise), as rpinn simulate does
        rng = np.random.default_rng(seed)
        x1 = x1 + np.sqrt(np.mean(x1 ** 2)) * 10 ** (-snr_db / 20) * rng.normal(size=n)
        u = u + np.sqrt(np.mean(u ** 2)) * 10 ** (-snr_db / 20) * rng.normal(size=n)
    return types.SimpleNamespace(t=t, inputs={"u": u}, outputs={"y": x1}, jump_times={"u": [float(t1[0])]},
                                 path="drive.csv")


def test_state_pinn_recovers_parameters_behind_unmeasured_unknowns():
    # 50 dB noise on y and u, default recipe. Before the consistent initialisation (random networks for
    # x2 and F, raw equations) this fit collapsed to a = 0, b = 29; tying the physics weight to the
    # warm-up misfit instead of the term sizes gave a 4 % off.
    r = fit(drive_bundle(), drive_data(snr_db=50), FitConfig(**SMALL))
    plan = r.outcome["initialisation"]
    # consistent start: x1 = y, then x2 = x1' + x1, then F = u - x2' (parameter-free), e3 left for a, b
    assert [[(s["unknown"], s["equation"]) for s in lvl] for lvl in plan["levels"]] == \
        [[("x1", "y")], [("x2", "e1")], [("F", "e2")]]
    assert abs(r.estimates["a"] - DRIVE_A) / DRIVE_A < 1.5e-2
    assert abs(r.estimates["b"] - DRIVE_B) / DRIVE_B < 1.5e-2
    assert r.outcome["residual_balance"] == 1.0


def test_state_pinn_exact_data_recovers_drive_parameters_closely():
    # 600 joint L-BFGS iterations: after 300 the error still depends on rounding-level details of the
    # path (0.01-0.36 % on a, measured); 450 and 600 both give 0.11 %
    r = fit(drive_bundle(), drive_data(), FitConfig(**{**SMALL, "lbfgs_iters": 600}))
    assert abs(r.estimates["a"] - DRIVE_A) / DRIVE_A < 3e-3
    assert abs(r.estimates["b"] - DRIVE_B) / DRIVE_B < 3e-3


def test_state_pinn_is_deterministic():
    cfg = FitConfig(**{**SMALL, "lbfgs_iters": 50, "warmup_lbfgs": 50})
    a, b = fit(drive_bundle(), drive_data(), cfg), fit(drive_bundle(), drive_data(), cfg)
    assert a.estimates == b.estimates
    assert a.history["loss"] == b.history["loss"]


def test_unknown_reached_by_no_pointwise_solve_gets_a_physics_fit():
    # the output is x^2: x is never solved from it (no root is picked); the physics fit finds it
    from rpinn.elimination import arr as A
    b = lag_bundle(with_model=True)
    eqs = [dict(e) for e in b.model["equations"]]
    eqs[1]["expr"] = A.add(A.sig("y", 0), A.mul(A.num(-1), A.pow_(A.var("x", 0), 2)))
    b.model = {**b.model, "equations": eqs}
    data = lag_data()
    data.outputs = {"y": data.outputs["y"] ** 2}
    r = fit(b, data, FitConfig(**{**SMALL, "lbfgs_iters": 100}))
    assert r.outcome["initialisation"]["undetermined"] == ["x"]
    assert "physics init" in r.history["stage"]
    assert all(np.isfinite(v) for v in r.estimates.values())


def test_vanishing_coefficient_is_a_clear_error():
    # x2 = x1' + x1 needs the coefficient of x2 in e1; scaled by an input that is identically 0 it vanishes
    from rpinn.elimination import arr as A
    b = drive_bundle()
    eqs = [dict(e) for e in b.model["equations"]]
    eqs[0]["expr"] = A.add(A.var("x1", 1), A.var("x1", 0), A.mul(A.num(-1), A.sig("u", 0), A.var("x2", 0)))
    b.model = {**b.model, "equations": eqs}
    data = drive_data()
    data.inputs = {"u": np.zeros_like(data.t)}
    data.jump_times = {"u": []}
    with pytest.raises(TrainingError, match="e1 cannot be solved for x2"):
        fit(b, data, FitConfig(**SMALL))


def test_state_continuity_joins_segments_at_the_jump():
    # states do not jump with the input: continuity="values" matches x1 and x2 (not F) at the boundary
    data = drive_data(snr_db=50)
    r = fit(drive_bundle(), data, FitConfig(**SMALL, continuity="values"))
    assert "loss_c" in r.history and r.history["loss_c"][-1] < 1e-4
    assert abs(r.estimates["a"] - DRIVE_A) / DRIVE_A < 1.5e-2
    assert abs(r.estimates["b"] - DRIVE_B) / DRIVE_B < 1.5e-2
    off = fit(drive_bundle(), data, FitConfig(**SMALL))
    assert "loss_c" not in off.history
