"""Output-error refinement (refine_output_error) and the Cramér–Rao bound on simulated data."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rpinn.elimination.simulation import simulate
from rpinn.elimination.simulation.refine import Refinement, cramer_rao, refine_output_error
from rpinn.elimination.simulation.replay import input_signal
from rpinn.systems import load


def _off(true: dict, factor=0.2) -> dict:
    """Every parameter moved by ±factor, alternating signs (deterministic)."""
    return {p: v * (1 + factor * (-1) ** i) for i, (p, v) in enumerate(sorted(true.items()))}


def _bound(model, record, noisy_input=True) -> dict:
    """The Cramér–Rao bound; with ``noisy_input`` the step levels are measured by the noisy input
    samples (errors in variables, what the refinement estimates), else the input is known."""
    sim = record.meta
    return cramer_rao(model, record.t, {u: record.clean[u] for u in model.inputs}, model.true_parameters(),
                      sim["initial"], {y: sim["noise_sigma"][y] for y in model.outputs}, jump_times=record.jump_times,
                      input_sigmas={u: sim["noise_sigma"][u] for u in model.inputs} if noisy_input else None)


@pytest.fixture(scope="module")
def friction():
    model = load("friction")
    record = simulate(model, seed=0)
    return model, record, model.refine(record, _off(model.true_parameters())), _bound(model, record)


@pytest.fixture(scope="module")
def dae():
    model = load("dae_lag")
    record = simulate(model, seed=0)
    return model, record, refine_output_error(model, record, _off(model.true_parameters())), _bound(model, record)


def test_friction_reaches_the_cramer_rao_bound(friction):
    model, record, res, cr = friction
    assert isinstance(res, Refinement) and res.success, res.message
    true = model.true_parameters()
    for p, v in true.items():
        assert abs(res.estimates[p] - v) < 4 * cr[p], (p, res.estimates[p], cr[p])
    # the bound of the issue, for a known input: alpha 0.07 %, b1 0.017 % (one standard deviation)
    known = _bound(model, record, noisy_input=False)
    assert known["alpha"] / true["alpha"] == pytest.approx(7e-4, rel=0.15)
    assert known["b1"] / true["b1"] == pytest.approx(1.7e-4, rel=0.15)
    assert all(cr[p] > known[p] for p in true)   # the 50 dB input noise costs information
    assert len(res.input_levels["U"]) == len(record.jump_times["U"]) + 1
    for y, r in res.rms.items():   # y1, y2 and the input U (samples against its estimated levels)
        assert 0.9 < r < 1.1, (y, r)
    assert set(res.initial_states) == {"i", "w1", "w2"}
    assert res.inputs == {"U": "levels"}
    for y, s in res.noise.items():  # the robust noise estimate vs the simulated noise level
        assert s == pytest.approx(record.meta["noise_sigma"][y], rel=0.1)


def test_dae_with_an_implicit_algebraic_block(dae):
    model, record, res, cr = dae
    from rpinn.elimination.simulation.compile import compile_model
    assert any(b.method == "newton" for b in compile_model(model).blocks)  # F is solved by Newton
    assert res.success, res.message
    for p, v in model.true_parameters().items():
        assert abs(res.estimates[p] - v) < 4 * cr[p], (p, res.estimates[p], cr[p])
    assert set(res.initial_states) == {"x", "der(x)"}   # the derivative state is estimated too
    assert all(0.9 < r < 1.1 for r in res.rms.values()), res.rms


@pytest.mark.parametrize("case", ["friction", "dae"])
def test_std_errors_agree_with_the_cramer_rao_bound(case, request):
    model, _, res, cr = request.getfixturevalue(case)
    for name, s in res.std_errors.items():
        assert 0.5 < s / cr[name] < 2.0, (name, s, cr[name])
    cov = np.array([[res.covariance[a][b] for b in res.std_errors] for a in res.std_errors])
    assert np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0)


def test_std_errors_agree_with_the_spread_over_seeds():
    """Errors divided by their own standard errors: root mean square ≈ 1 over seeds and parameters."""
    model = load("dae_lag")
    true = model.true_parameters()
    z = []
    for seed in range(6):
        rec = simulate(model, seed=seed, t_end=6.0)
        res = refine_output_error(model, rec, true)
        assert res.success, res.message
        z += [(res.estimates[p] - v) / res.std_errors[p] for p, v in true.items()]
    spread = math.sqrt(np.mean(np.square(z)))
    assert 0.5 < spread < 2.0, z


def test_model_mismatch_shows_in_the_rms():
    """Data from the linear contact law, refined with the squared law: the outputs are not explained."""
    model = load("friction")
    record = simulate(load("friction_linear"), seed=0, t_end=0.5)
    res = refine_output_error(model, record, model.true_parameters(), seconds=8.0)
    assert set(res.rms) == {"y1", "y2", "U"}
    assert max(res.rms.values()) > 1.2, res.rms   # 5000 samples: a consistent fit gives 1 ± 0.015


def test_budget_exhaustion_returns_the_best_point():
    model = load("dae_lag")
    record = simulate(model, seed=0)
    start = _off(model.true_parameters())
    res = refine_output_error(model, record, start, seconds=1e-4)
    assert res.success is False and "budget" in res.message
    assert all(math.isfinite(v) for v in res.estimates.values())
    json.dumps(res.to_dict(), allow_nan=False)


def test_a_start_that_does_not_simulate_is_not_an_error():
    """w2(0) = 1000 makes the slip negative and the squared law blow up at once."""
    model = load("friction")
    record = simulate(model, seed=0)
    res = refine_output_error(model, record, model.true_parameters(), initial_states={"w2": 1000.0}, seconds=8.0,
                              estimate_inputs=False)
    assert "does not simulate" in res.message
    assert res.initial_states["w2"] < 1.0 and all(r < 1.1 for r in res.rms.values())


def test_free_subset_and_json(dae):
    model, record, _, _ = dae
    start = _off(model.true_parameters())
    res = refine_output_error(model, record, start, free=["k"])
    assert res.free == ("k",) and set(res.std_errors) == {"k", "x", "der(x)"}
    assert res.estimates["d"] == start["d"] and res.estimates["c"] == start["c"]
    d = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert d["estimates"]["k"] == res.estimates["k"] and d["inputs"] == {"u": "levels"}
    fixed = refine_output_error(model, record, start, free=["k"], estimate_inputs=False)
    assert fixed.input_levels == {} and set(fixed.std_errors) == set(res.std_errors)


def test_unidentifiable_directions_get_infinite_std_errors():
    """No input and a zero initial state: the outputs stay zero whatever alpha and b1 are."""
    model = load("friction")
    record = simulate(model, seed=0, inputs={"U": 0.0}, t_end=0.2)
    res = refine_output_error(model, record, model.true_parameters(), estimate_initial=False,
                              initial_states={"i": 0.0, "w1": 0.0, "w2": 0.0})
    assert res.std_errors == {"alpha": math.inf, "b1": math.inf}
    assert res.to_dict()["std_errors"] == {"alpha": None, "b1": None}


def test_input_reconstruction_from_samples():
    rng = np.random.default_rng(0)
    t = np.arange(400) * 0.01
    clean = np.where(t < 2.0, 1.0, 3.0)
    noisy = clean + 0.01 * rng.standard_normal(t.size)
    s, how = input_signal("u", t, noisy, [2.0])
    assert how == "levels" and s.piecewise_constant and np.max(np.abs(s.values - clean)) < 0.005
    ramp = t + np.where(t < 2.0, 0.0, 1.0)   # jumps, but not constant between them: held samples
    s, how = input_signal("u", t, ramp, [2.0])
    assert how == "hold" and np.array_equal(s.values, ramp)
    s, how = input_signal("u", t, np.sin(t), [])
    assert how == "linear" and not s.piecewise_constant and s.mid[0] == pytest.approx(0.5 * math.sin(0.01))


def test_horizons_halve_the_record_down_to_a_floor():
    from rpinn.elimination.simulation.refine import MIN_PREFIX, horizons
    assert horizons(4000, 7) == [500, 1000, 2000, 4000]          # at most four stages
    assert horizons(3001, 6) == [375, 750, 1500, 3001]
    assert horizons(300, 3) == [150, 300] and MIN_PREFIX == 100  # no prefix under 100 samples
    assert horizons(150, 3) == [150]                             # too short to cut: the whole record
    assert horizons(1000, 30) == [500, 1000]                     # at least 10 samples per variable


def test_horizon_continuation_leaves_the_local_minimum_of_a_long_record():
    """two_mass_spring (order-4 oscillator, chirp to 2 Hz, x2 measured) from its YAML guesses: the
    whole-record fit stays in a local minimum far above the noise; fitting the first 125, 250 and
    then all 500 samples, each from the previous stage, reaches the truth and the noise level."""
    model = load("two_mass_spring")
    record = simulate(model, seed=0, dt=0.04)                    # 20 s, 500 samples
    true = model.true_parameters()
    guesses = {p: q.guess for p, q in model.parameters.items()}
    whole = refine_output_error(model, record, guesses)
    assert whole.rms["y"] > 10, whole.rms                        # the old refinement's end point
    grown = refine_output_error(model, record, guesses, continuation=True)
    for p, v in true.items():
        assert abs(grown.estimates[p] - v) < 0.01 * v, (p, grown.estimates[p])
    assert 0.8 < grown.rms["y"] < 1.2 and grown.cost < whole.cost / 100
    assert [h["samples"] for h in grown.horizons] == [125, 250, 500]
    assert grown.horizons[0]["cost"] < grown.horizons[-1]["cost"]    # each stage's cost on its prefix
    assert grown.start == guesses and "horizon continuation over 3 prefixes" in grown.message
    assert grown.nfev == sum(h["nfev"] for h in grown.horizons)
    json.dumps(grown.to_dict(), allow_nan=False)


def test_horizon_continuation_with_step_inputs_reaches_the_same_minimum(dae):
    """Prefixes cut a step input's segments (jump times past the prefix dropped, levels estimated
    per stage): from the same start the continuation ends where the whole-record fit does."""
    model, record, res, _ = dae
    grown = refine_output_error(model, record, _off(model.true_parameters()), continuation=True)
    assert [h["samples"] for h in grown.horizons] == [150, 300, 600, 1200]
    for p in model.parameters:
        assert grown.estimates[p] == pytest.approx(res.estimates[p], rel=1e-3), p
    assert grown.rms == pytest.approx(res.rms, rel=1e-3)
    assert len(grown.input_levels["u"]) == len(record.jump_times["u"]) + 1


MSD = """
name: msd
description: mass-spring-damper driven by a measured force, the velocity measured
source: K. Ogata, System Dynamics, 4th ed., Pearson, 2004, ch. 3 (values chosen)
states: [p, v]
inputs: [F]
outputs: {yv: v}
constants: {m: 2.0}
parameters:
  k: {guess: 3.0, bounds: [0, null], true: 5.0}
  c: {guess: 0.2, bounds: [0, null], true: 0.4}
equations:
  e1: der(p) = v
  e2: m*der(v) = F - k*p - c*v
simulation:
  solver: rk4
  dt: 0.01
  t_end: 15.0
  seed: 0
  snr_db: 50
  initial: {p: 0.1, v: 0.0}
  inputs:
    F: {kind: sine, amplitude: 1.0, frequency: 0.7}
"""


def test_std_errors_include_the_measured_inputs_noise(tmp_path):
    """A measured sine input drives the replay with its 50 dB noise, which moves the damping estimate
    about five times more than the outputs' noise: the standard errors include it (linearised Monte
    Carlo over the input's noise) and agree with the spread over input-noise draws; with the clean
    input they are the outputs' part alone."""
    from types import SimpleNamespace
    from rpinn.elimination.model import load_model
    path = tmp_path / "msd.yaml"
    path.write_text(MSD)
    model = load_model(path)
    rec = simulate(model, seed=0)
    true = model.true_parameters()
    clean = refine_output_error(model, SimpleNamespace(t=rec.t, inputs={"F": rec.clean["F"]}, outputs=rec.outputs,
                                                       jump_times={}), true)
    noisy = refine_output_error(model, rec, true)
    assert set(noisy.input_noise) == {"F"} and noisy.input_noise["F"] == pytest.approx(
        rec.meta["noise_sigma"]["F"], rel=0.2)
    assert noisy.std_errors["c"] > 3 * clean.std_errors["c"]
    spread = []
    rng = np.random.default_rng(1)
    for _ in range(10):
        f = rec.clean["F"] + rec.meta["noise_sigma"]["F"] * rng.standard_normal(rec.t.size)
        res = refine_output_error(model, SimpleNamespace(t=rec.t, inputs={"F": f}, outputs=rec.outputs,
                                                         jump_times={}), true)
        spread.append(res.estimates["c"])
    ratio = float(np.std(spread)) / noisy.std_errors["c"]
    assert 0.5 < ratio < 1.6, (ratio, np.std(spread), noisy.std_errors["c"], clean.std_errors["c"])
