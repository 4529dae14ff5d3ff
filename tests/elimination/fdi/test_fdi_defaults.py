"""Default FDI settings chosen from the data, not from the record's length (issue 15)."""
from __future__ import annotations

import math
import numpy as np
import pytest

from helpers import load_system
from rpinn.elimination.fdi import ResidualGenerator, diagnose, kernels as K
from rpinn.elimination.fdi.differentiators import SavitzkyGolay
from rpinn.elimination.fdi.thresholds import MIN_THRESHOLD



def as_columns(sim) -> dict:
    """A SimulationResult as the mapping ResidualGenerator.evaluate accepts."""
    return {"t": sim.t, "jump_times": sorted(x for v in sim.jump_times.values() for x in v),
            **sim.inputs, **sim.outputs}


@pytest.fixture(scope="module")
def gen(friction_bundle):
    return ResidualGenerator(friction_bundle)


@pytest.fixture(scope="module")
def model():
    return load_system("friction")


def test_default_window_does_not_grow_with_the_record():
    h = 1e-4
    for n in (10_000, 100_000, 1_000_000):
        t = np.arange(n) * h
        assert K.default_window(t, [], 2) == K.MAX_WINDOW
    t = np.arange(100_000) * h
    # one short hold (0.03 s, 300 samples) is masked whole; it does not shorten the window everywhere
    assert K.default_window(t, [0.1, 0.13, 0.2], 2) == K.MAX_WINDOW
    assert K.default_window(np.arange(1000) * h, [], 2) == 165      # a short record: its edge masks (three
    assert K.default_window(np.arange(100) * h, [], 2) == 15        # windows) cover at most half of it, odd
    assert K.default_window(np.arange(12) * h, [], 3) == 7          # never below degree + 3 (odd)


def test_default_window_masks_at_most_half_the_record():
    h = 1e-4
    t = np.arange(100_000) * h
    jumps = list(np.arange(0.05, 10.0, 0.05))                       # a step every 500 samples
    w = K.default_window(t, jumps, 2)
    assert w < K.MAX_WINDOW and w % 2 == 1
    assert K.masked_fraction(t, jumps, w) <= K.MAX_MASKED < K.masked_fraction(t, jumps, w + 2)
    # the fraction is the one savgol_valid masks
    assert K.masked_fraction(t, jumps, w) == pytest.approx(1 - np.mean(K.savgol_valid(t, jumps, w)), abs=2e-5)


def test_third_order_arrs_get_a_longer_window():
    t = np.arange(100_000) * 1e-4
    assert K.window_cap(2) == K.MAX_WINDOW
    assert K.default_window(t, [], 3, order=3) == 2 * K.MAX_WINDOW - 1
    assert K.default_window(t, [], 3, order=2) == K.MAX_WINDOW
    d = SavitzkyGolay().for_orders({"y": 3, "U": 1}).for_record(t, [])
    assert (d.degree, d.order, d.window) == (3, 3, 2 * K.MAX_WINDOW - 1)


def test_edge_estimates_match_the_dense_formula():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(301)
    window, degree = 41, 3
    got = K.savgol_uniform(x, 0.01, window, degree, 2)
    m = window // 2
    u = np.arange(-m, m + 1, dtype=float)
    pinv = np.linalg.pinv(u[:, None] ** np.arange(degree + 1)[None, :])
    for k in range(3):
        head = np.array([K._derivative_weights(pinv, degree, k, float(i - m)) for i in range(m)]) / 0.01 ** k
        tail = np.array([K._derivative_weights(pinv, degree, k, float(i + 1)) for i in range(m)]) / 0.01 ** k
        np.testing.assert_allclose(got[k, :m], head @ x[:window], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(got[k, -m:], tail @ x[-window:], rtol=1e-9, atol=1e-9)


def test_a_ten_second_record_finds_the_fault(gen, model, simulate_friction):
    sim = pytest.importorskip("rpinn.elimination.simulation")
    rec = sim.simulate("friction", seed=2, t_end=10.0, snr_db=50.0, faults=[sim.parse_fault("f2=3@5")])
    rep = diagnose(gen, as_columns(rec), model=model)
    windows = set(rep.residuals.differentiator["window"].values()) if isinstance(
        rep.residuals.differentiator["window"], dict) else {rep.residuals.differentiator["window"]}
    assert max(windows) <= K.MAX_WINDOW
    assert list(rep.diagnosis.diagnosis) == ["f2"]
    assert min(a.first_alarm for a in rep.alarms.values() if a.alarm) > 4.9


def test_model_calibration_does_not_absorb_an_early_fault(gen, model):
    sim = pytest.importorskip("rpinn.elimination.simulation")
    rec = as_columns(sim.simulate("friction", seed=2, snr_db=50.0, faults=[sim.parse_fault("f4=10@0")]))
    rep = diagnose(gen, rec, model=model)
    assert "simulated by the model" in rep.calibration.source
    assert "f4" in rep.diagnosis.diagnosis      # (f5 shares its column in these three ARRs)
    # the old default (the record's first 25 % declared fault-free) absorbs it -- and now says so
    old = diagnose(gen, rec)
    assert old.calibration.warnings and "fault" in old.calibration.warnings[0]
    assert "warning:" in old.to_text()


def test_noise_free_inconsistent_data_alarm(gen, model):
    t = np.arange(3000) * 1e-4
    rec = {"t": t, "signals": {"U": np.ones_like(t), "y1": 2 * np.ones_like(t), "y2": 3 * np.ones_like(t)},
           "jump_times": []}
    res = gen.evaluate(rec)
    assert sorted(res.noise_floored) == ["U", "y1", "y2"]
    assert all(v == pytest.approx(1e-6 * p) for v, p in zip((res.noise["U"], res.noise["y1"], res.noise["y2"]),
                                                            (1, 2, 3)))
    rep = diagnose(gen, rec, model=model)
    assert any(a.alarm for a in rep.alarms.values())
    assert "no measurable noise" in rep.to_text()


def test_normalised_thresholds_have_a_floor(gen, model):
    sim = pytest.importorskip("rpinn.elimination.simulation")
    clean = as_columns(sim.simulate("friction", seed=3, snr_db=math.inf))
    rep = diagnose(gen, clean, 0.5)
    assert all(th.threshold >= MIN_THRESHOLD for th in rep.calibration.thresholds.values())
    assert f"at least {MIN_THRESHOLD:g}" in rep.calibration.rule()


def test_for_record_fixes_the_window(simulate_friction):
    rec = simulate_friction(seed=1)
    t = rec.t
    jumps = sorted(x for v in rec.jump_times.values() for x in v)
    d = SavitzkyGolay(degree=2).for_record(t, jumps)
    assert d.window == K.default_window(t, jumps, 2) <= K.MAX_WINDOW
    assert SavitzkyGolay(window=51, degree=2).for_record(t, jumps).window == 51


def test_a_calibration_record_of_another_noise_level_is_reported(gen, simulate_friction):
    rep = diagnose(gen, as_columns(simulate_friction(seed=2, snr_db=70.0)), as_columns(simulate_friction(seed=1)))
    assert any("that of the calibration record" in w for w in rep.calibration.warnings)
    same = diagnose(gen, as_columns(simulate_friction(seed=2)), as_columns(simulate_friction(seed=1)))
    assert not any("calibration record" in w for w in same.calibration.warnings)


@pytest.fixture(scope="module")
def derived_gen(model):
    derive_mod = pytest.importorskip("rpinn.elimination.derive")
    return ResidualGenerator(derive_mod.derive(model))


def test_a_three_second_record_isolates_the_electrical_fault(derived_gen, model):
    """On records of 3 s and more, f1 (5 V) was detected but not isolated: the third-order ARR2 (U, y2''')
    missed it on a window of a third of the shortest hold (295 samples); on its order's longer window
    it sees the fault, and the diagnosis is f1 alone."""
    sim = pytest.importorskip("rpinn.elimination.simulation")
    rec = sim.simulate("friction", seed=2, t_end=3.0, snr_db=50.0, faults=[sim.parse_fault("f1=5@1.5")])
    rep = diagnose(derived_gen, as_columns(rec), model=model)
    assert rep.alarms["ARR2"].alarm, rep.to_text()
    assert list(rep.diagnosis.diagnosis) == ["f1"]
    window = rep.residuals.differentiator["window"]
    assert window["ARR2"] > window["ARR6"] == K.MAX_WINDOW
    assert all(a.masked_fraction <= K.MAX_MASKED for a in rep.alarms.values())


def test_a_short_calibration_record_is_completed_by_the_model(derived_gen, model):
    """One 1 s fault-free record shows six input steps: its thresholds miss other records' larger step
    transients. With a model, each ARR keeps the larger of the record's and the model's threshold."""
    sim = pytest.importorskip("rpinn.elimination.simulation")
    cal = as_columns(sim.simulate("friction", seed=999, snr_db=50.0))
    rec = as_columns(sim.simulate("friction", seed=101, snr_db=50.0))
    alone = diagnose(derived_gen, rec, cal)
    rep = diagnose(derived_gen, rec, cal, model=model)
    mine, theirs = alone.calibration.thresholds, rep.calibration.thresholds
    assert all(theirs[n].threshold >= mine[n].threshold for n in mine)
    raised = [n for n in mine if theirs[n].threshold > mine[n].threshold]
    assert raised and "simulated by the model" in rep.calibration.source
    assert f"the model's for {', '.join(raised)}" in rep.calibration.source
    assert not any(a.alarm for a in rep.alarms.values()), rep.to_text()


def test_a_model_that_cannot_simulate_leaves_the_record_thresholds(gen, simulate_friction):
    class NoSimulation:
        def simulate(self, **kwargs):
            raise RuntimeError("no simulation section")

    cal, rec = as_columns(simulate_friction(seed=1)), as_columns(simulate_friction(seed=2))
    rep = diagnose(gen, rec, cal, model=NoSimulation())
    plain = diagnose(gen, rec, cal)
    assert rep.calibration.thresholds == plain.calibration.thresholds
    assert "no nominal records simulated by the model" in rep.calibration.source


def test_model_calibration_simulates_until_it_has_enough_input_steps(gen, model, simulate_friction):
    """Each step's response has its own smoothing bias: the model's nominal records are simulated until
    they hold MODEL_MIN_JUMPS steps (at least MODEL_MIN_RECORDS records, at most len(MODEL_SEEDS)),
    just MODEL_MIN_RECORDS when the inputs have no steps."""
    from rpinn.elimination.fdi import report as R

    class Counting:
        def __init__(self, steps):
            self.calls, self.steps = 0, steps

        def simulate(self, **kw):
            self.calls += 1
            sim = model.simulate(**kw)
            if not self.steps:
                sim.jump_times = {}
            return sim

    rec = as_columns(simulate_friction(seed=2))
    stepped, smooth = Counting(True), Counting(False)
    cal = R.calibrate_from_model(gen, stepped, rec)
    assert " input steps" in cal.source
    steps = int(cal.source.split(" input steps")[0].rsplit(" ", 1)[1])
    assert R.MODEL_MIN_RECORDS < stepped.calls <= len(R.MODEL_SEEDS)
    assert steps >= R.MODEL_MIN_JUMPS and f"{stepped.calls} nominal records" in cal.source
    R.calibrate_from_model(gen, smooth, rec)
    assert smooth.calls == R.MODEL_MIN_RECORDS
