"""Threshold calibration rule and alarm logic on synthetic residuals with known answers."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.arr import DataError
from rpinn.elimination.fdi import kernels as K
from rpinn.elimination.fdi.residuals import Residuals
from rpinn.elimination.fdi.thresholds import Calibration, calibrate, detect


def synthetic(values: dict, t=None, valid=None) -> Residuals:
    n = len(next(iter(values.values())))
    t = np.arange(n) * 0.01 if t is None else t
    return Residuals(t=t, values=values, valid={k: (np.ones(n, bool) if valid is None else valid) for k in values})


def test_threshold_is_margin_times_quantile(rng):
    r = rng.normal(0, 2.0, 5000)
    cal = calibrate(synthetic({"A": r}), quantile=0.99, margin=1.5)
    th = cal.thresholds["A"]
    assert th.threshold == pytest.approx(1.5 * np.quantile(np.abs(r), 0.99), rel=1e-12)
    assert th.n_samples == 5000
    # for a Gaussian, the 0.99 quantile of |r| is 2.576 sigma
    assert th.quantile_value == pytest.approx(2.576 * 2.0, rel=0.05)
    assert "1.5 x 0.99-quantile of |r|" in cal.rule()


def test_masked_samples_do_not_enter_the_calibration():
    r = np.ones(200)
    r[:20] = 1e6  # e.g. an input jump
    valid = np.ones(200, bool)
    valid[:20] = False
    cal = calibrate(synthetic({"A": r}, valid=valid), quantile=1.0, margin=2.0)
    assert cal.thresholds["A"].threshold == 2.0


def test_window_calibration():
    r = np.concatenate([np.full(100, 0.5), np.full(100, 10.0)])
    cal = calibrate(synthetic({"A": r}), quantile=1.0, margin=1.0, window=(0.0, 0.995))
    assert cal.thresholds["A"].threshold == 0.5


def test_first_alarm_time_and_persistence():
    t = np.arange(100) * 0.1
    r = np.zeros(100)
    r[30] = 5.0         # one isolated spike
    r[60:] = 3.0        # a persistent fault from t = 6.0
    res = synthetic({"A": r}, t=t)
    cal = Calibration(thresholds=calibrate(synthetic({"A": np.ones(100)}), quantile=1.0, margin=2.0).thresholds)
    a = detect(res, cal)["A"]
    assert a.alarm and a.first_alarm == pytest.approx(3.0) and a.threshold == 2.0 and a.peak_ratio == 2.5
    cal.persistence = 5
    a = detect(res, cal)["A"]
    assert a.first_alarm == pytest.approx(6.4)  # 5th sample of the run 6.0, 6.1, ..., 6.4
    assert detect(res, cal, after=7.0)["A"].first_alarm == pytest.approx(7.5)


def test_masked_samples_never_alarm():
    r = np.zeros(50)
    r[10:20] = 100.0
    valid = np.ones(50, bool)
    valid[5:25] = False
    res = synthetic({"A": r}, valid=valid)
    cal = calibrate(synthetic({"A": np.ones(50)}), quantile=1.0, margin=1.0)
    assert not detect(res, cal)["A"].alarm


@settings(max_examples=50, deadline=None)
@given(over=st.lists(st.booleans(), min_size=1, max_size=60), p=st.integers(1, 6))
def test_exceedances_match_a_naive_run_counter(over, p):
    r = np.where(over, 2.0, 0.0)
    got = K.exceedances(r, np.ones(len(r), bool), 1.0, p)
    run, want = 0, []
    for o in over:
        run = run + 1 if o else 0
        want.append(run >= p)
    assert got.tolist() == want


def test_calibration_round_trip_and_errors():
    cal = calibrate(synthetic({"A": np.linspace(-1, 1, 100)}))
    again = Calibration.from_dict(cal.to_dict())
    assert again.thresholds == cal.thresholds and again.rule() == cal.rule()
    with pytest.raises(DataError, match="quantile"):
        calibrate(synthetic({"A": np.ones(100)}), quantile=0.1)
    with pytest.raises(DataError, match="margin"):
        calibrate(synthetic({"A": np.ones(100)}), margin=0.5)
    with pytest.raises(DataError, match="only 10 usable fault-free samples for A"):
        calibrate(synthetic({"A": np.ones(10)}))
    with pytest.raises(DataError, match="no threshold for B"):
        detect(synthetic({"B": np.ones(100)}), cal)


def test_exact_data_gives_a_rounding_level_threshold():
    cal = calibrate(synthetic({"A": np.zeros(100)}))
    assert 0 < cal.thresholds["A"].threshold < 1e-15
