"""Transient zones (``fdi.transients``, issue 14) on the CSTR's base record: the runaway's smoothing bias is
found, a sensor step is found, a persistent offset is not; the gate, the report and the stored form."""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination.fdi import report as R
from rpinn.elimination.fdi import transients as T
from rpinn.elimination.fdi.residuals import ResidualGenerator
from rpinn.elimination.fdi.thresholds import Calibration, detect


@pytest.fixture(scope="module")
def cstr():
    sim = pytest.importorskip("rpinn.elimination.simulation")
    from rpinn.systems import load

    model = load("cstr_arrhenius")
    gen = ResidualGenerator(model.derive())
    s = sim.simulate(model, seed=2, snr_db=50.0)            # 10 min at 1 ms: the runaway at t ~ 1.1 min
    rec = {"t": s.t, "signals": {**s.inputs, **s.outputs}, "jump_times": []}
    res = gen.evaluate(rec)
    return model, gen.for_record(res.t, res.jump_times), rec


def with_output(rec, y):
    return {"t": rec["t"], "signals": {**rec["signals"], "y": y}, "jump_times": []}


def test_zones_find_the_runaway_and_a_sensor_step_not_an_offset(cstr):
    _model, gen, rec = cstr
    t, y = rec["t"], rec["signals"]["y"]
    res = gen.evaluate(rec)
    z = T.zones(gen, rec, res, ["ARR1"], 801)["ARR1"]
    assert z[(t > 1.7) & (t < 2.5)].all()                   # the runaway's aftermath (before it: masked)
    assert not z[t > 4.0].any()
    step = with_output(rec, y + 11.6 * (t >= 6.0))         # a temperature-sensor step at t = 6
    zs = T.zones(gen, step, gen.evaluate(step), ["ARR1"], 801)["ARR1"]
    # the 1603-sample residual sees the step 0.8 min away, the zone is dilated by 0.4 min: 4.8 to 7.2
    assert zs[np.abs(t - 6.0) < 0.6].all() and not zs[(t > 4.0) & (t < 4.7)].any() and not zs[t > 7.3].any()
    offset = with_output(rec, y + 11.6)                     # the same offset on the whole record: no transient
    zo = T.zones(gen, offset, gen.evaluate(offset), ["ARR1"], 801)["ARR1"]
    assert not zo[t > 4.0].any()


def test_the_gate_keeps_one_threshold_unless_the_zones_pay(cstr, monkeypatch):
    model, gen, rec = cstr
    keep: list = []
    cal = R.calibrate_from_model(gen, model, rec, keep=keep)
    refined = T.calibrate_transients(gen, cal, [keep])
    th, old = refined.thresholds["ARR1"], cal.thresholds["ARR1"]
    tr = th.transient
    assert tr is not None and tr["record_threshold"] == old.threshold
    gain = old.threshold / th.threshold
    assert gain >= T.GAIN and th.threshold >= 6.0            # ~100 record-wide, ~7 outside the zones
    assert tr["short_window"] in T._halvings(801, 3) and 6.0 <= tr["short_threshold"] < old.threshold
    monkeypatch.setattr(T, "GAIN", gain * 1.01)               # zones that would pay less than GAIN: not used
    assert T.calibrate_transients(gen, cal, [keep]) is cal


def test_detect_and_the_stored_form(cstr):
    model, gen, rec = cstr
    keep: list = []
    cal = T.calibrate_transients(gen, R.calibrate_from_model(gen, model, rec, keep=keep), [keep])
    again = Calibration.from_dict(cal.to_dict())
    assert again.thresholds == cal.thresholds
    t, y = rec["t"], rec["signals"]["y"]
    faulty = with_output(rec, y + 11.6 * (t >= 6.0))
    res = gen.evaluate(faulty)
    plain = detect(res, again)["ARR1"]                      # no zones computed: the record-wide threshold
    assert plain.transient is None and plain.threshold == cal.thresholds["ARR1"].transient["record_threshold"]
    zoned = detect(T.with_zones(gen, res, faulty, again), again)["ARR1"]
    assert zoned.alarm and 5.5 < zoned.first_alarm < 6.1 and zoned.threshold == cal.thresholds["ARR1"].threshold
    info = zoned.to_dict()["transient"]
    assert 0 < info["desensitised"] < 0.5 and any(lo < 6.0 < hi for lo, hi in info["zones"])
    quiet = detect(T.with_zones(gen, gen.evaluate(rec), rec, again), again)["ARR1"]
    assert not quiet.alarm and quiet.peak_ratio < 1
    # without zones (the exported module, the out-of-core path) the record-wide threshold is the one used
    from rpinn.elimination.fdi import export_python
    wide = again.thresholds["ARR1"].record_wide
    assert wide == again.thresholds["ARR1"].transient["record_threshold"] > 4 * again.thresholds["ARR1"].threshold
    assert f"'ARR1': {wide!r}" in export_python(gen, again)


def test_halvings_and_dilation():
    assert T._halvings(801, 3) == [401, 201, 101, 51, 25, 13, 7]
    assert T._halvings(7, 3) == [7]
    assert T._dilate(np.array([0, 0, 1, 0, 0, 0], bool), 1).tolist() == [False, True, True, True, False, False]
    assert T.intervals(np.arange(6.0), np.array([1, 1, 0, 0, 1, 0], bool)) == [(0.0, 1.0), (4.0, 4.0)]
