"""`rpinn residuals` on the CSTR (issue 14): its thermal runaway no longer sets one threshold for the whole record.

The `fast` record of bench/fdi_zoo.py (the model's 10 min, sampled at 0.5 ms): the runaway's smoothing
bias made the record-wide threshold ~3600 noise standard deviations, and the temperature-sensor fault
`f_T` (11.6 K, at t = 5 min; its onset peaks at ~800 sigma, its persistent effect ~1.4 sigma) was missed.
The transient zones (rpinn.elimination.fdi.transients) find it, and the fault-free record stays quiet.
"""
from __future__ import annotations

import json

import pytest

from test_residuals_cmd import invoke


@pytest.fixture(scope="module")
def cstr_records(tmp_path_factory):
    sim = pytest.importorskip("rpinn.elimination.simulation")
    d = tmp_path_factory.mktemp("cstr")
    kw = dict(seed=2, t_end=10.0, dt=5e-4, snr_db=50.0)
    sim.simulate("cstr_arrhenius", faults=[sim.parse_fault("f_T=11.6@5")], **kw).to_csv(str(d / "f_T.csv"))
    sim.simulate("cstr_arrhenius", **kw).to_csv(str(d / "nominal.csv"))
    return d


def test_sensor_fault_detected_on_the_fast_record(cstr_records, tmp_path):
    r = invoke("residuals", "cstr_arrhenius", "--data", str(cstr_records / "f_T.csv"), "--format", "json",
               "--plots", str(tmp_path / "plots"))
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert (tmp_path / "plots" / "ARR1.png").stat().st_size > 10_000      # the zones drawn, the short statistic in them
    arr = rep["arrs"]["ARR1"]
    assert arr["alarm"] and 4.9 < arr["first_alarm"] < 5.1          # at the fault's onset, not at the runaway
    tr = arr["transient"]
    assert arr["threshold"] < 20 < 1000 < tr["record_threshold"]     # ~7 outside the zones, ~4000 record-wide
    assert tr["short_window"] < tr["window"] == 801 < tr["zone_window"]
    # the zones are reported: the runaway's (from the start of the valid record) and the fault's onset
    assert 0.05 < tr["desensitised"] < 0.5 and tr["n_zones"] >= 2
    assert tr["zones"][0][0] < 1.5 and any(lo < 5.0 < hi for lo, hi in tr["zones"])
    assert rep["diagnosis"] == ["f_T", "f_cool", "f_feed"]            # one ARR: the structure, not the detector
    assert "transient zones" in rep["calibration"]["rule"]
    assert not any("far above noise" in w for w in rep["calibration"]["warnings"])   # the zones explain it


def test_fault_free_fast_record_raises_no_alarm_and_the_report_says_what_is_desensitised(cstr_records):
    r = invoke("residuals", "cstr_arrhenius", "--data", str(cstr_records / "nominal.csv"))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    row = next(x for x in lines if x.startswith("ARR1 "))
    assert row.split()[1] == "no" and float(row.split()[-2]) < 1 and "diagnosis: none" in r.stdout
    line = next(x for x in lines if "transient zones cover" in x)
    assert "% of the record (1: 0.8" in line      # the runaway's zone, from the start of the valid record
    assert "801-sample residual differs from the 1603-sample one" in line and "one threshold for the whole record:" in line
