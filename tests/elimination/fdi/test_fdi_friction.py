"""Acceptance on the friction drive (issue 6, "done means").

Calibrate on one fault-free 50 dB record (seed 1), then on other records (seed 2, other input
staircase and noise): the nominal record raises no alarm, and each single fault injected at
t = 0.5 s alarms exactly the ARRs whose signature row contains it, with the true fault in the
diagnosis. Sizes are "clearly detectable" for this rig (inputs up to 24 V, currents up to ~80 A):
f1 5 V on e1, f2 3 N*m on e2, f3 5 N*m on e3, f4 10 A on the current sensor, f5 5 rad/s on the
speed sensor. (With rpinn's own bundle, six ARRs, two of them of third order, f1 = 2 V is missed
by the third-order ARR2 and diagnosed as "f1 or f4"; 5 V is clearly detected.)
"""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination.fdi.isolation import FaultSignature
from rpinn.elimination.fdi.report import calibrate_generator, diagnose
from rpinn.elimination.fdi.residuals import ResidualGenerator

from conftest import as_columns

SIZES = {"f1": 5.0, "f2": 3.0, "f3": 5.0, "f4": 10.0, "f5": 5.0}


@pytest.fixture(scope="module", params=["savgol", "spline"])
def setup(request, friction_bundle, simulate_friction):
    """Both differentiators with their defaults (savgol: normalised residuals; spline: raw)."""
    gen = ResidualGenerator(friction_bundle, differentiator=request.param)
    cal = calibrate_generator(gen, nominal=as_columns(simulate_friction(seed=1)), source="seed 1")
    return gen, cal


def test_nominal_record_raises_no_alarm(setup, simulate_friction):
    gen, cal = setup
    rep = diagnose(gen, as_columns(simulate_friction(seed=2)), cal)
    assert not any(a.alarm for a in rep.alarms.values()), rep.to_text()
    assert all(a.peak_ratio < 1.0 for a in rep.alarms.values())
    assert rep.diagnosis.diagnosis == [] and "no fault detected" in rep.diagnosis.note


@pytest.mark.parametrize("fault", sorted(SIZES))
def test_single_fault_alarms_exactly_its_signature(setup, simulate_friction, fault, friction_bundle):
    gen, cal = setup
    rep = diagnose(gen, as_columns(simulate_friction(seed=2, fault=f"{fault}={SIZES[fault]}@0.5")), cal)
    expected = set(FaultSignature.from_bundle(friction_bundle).sensitive[fault])
    alarmed = {n for n, a in rep.alarms.items() if a.alarm}
    assert alarmed == expected, rep.to_text()
    assert fault in rep.diagnosis.diagnosis
    # the first alarm comes after the fault, up to the differentiator's half window (non-causal fits)
    d = rep.residuals.differentiator
    half = (d["window"] // 2 if d["name"] == "savgol" else d["knot_spacing"]) * 1e-4
    for n in alarmed:
        assert 0.5 - half - 1e-9 <= rep.alarms[n].first_alarm <= 0.7
    report = rep.to_dict()
    assert set(report) >= {"arrs", "diagnosis"}
    assert report["arrs"][sorted(expected)[0]]["alarm"] is True


def test_fault_free_initial_window_calibration(friction_bundle, simulate_friction):
    """Without a separate nominal record: the first 0.3 s declared fault-free."""
    gen = ResidualGenerator(friction_bundle)
    data = as_columns(simulate_friction(seed=2, fault="f3=5.0@0.5"))
    cal = calibrate_generator(gen, data=data, fault_free_until=0.3)
    assert "initial window t <= 0.3" in cal.source
    rep = diagnose(gen, data, cal, after=0.3)
    assert {n for n, a in rep.alarms.items() if a.alarm} == {"ARR2", "ARR3"}
    assert rep.diagnosis.diagnosis == ["f3"]


@pytest.fixture(scope="module")
def derived(simulate_friction):
    derive_mod = pytest.importorskip("rpinn.elimination.derive")
    from rpinn.systems import load
    bundle = derive_mod.derive(load("friction"))
    gen = ResidualGenerator(bundle)
    return bundle, gen, calibrate_generator(gen, nominal=as_columns(simulate_friction(seed=1)))


@pytest.mark.parametrize("fault", [None] + sorted(SIZES))
def test_derived_bundle_detects_and_isolates(derived, simulate_friction, fault):
    """rpinn's own bundle (when derive is available): every MSO's ARR, all faults isolable."""
    bundle, gen, cal = derived
    sig = FaultSignature.from_bundle(bundle)
    data = simulate_friction(seed=2, fault=f"{fault}={SIZES[fault]}@0.5" if fault else None)
    rep = diagnose(gen, as_columns(data), cal)
    alarmed = {n for n, a in rep.alarms.items() if a.alarm}
    assert alarmed == (set(sig.sensitive[fault]) if fault else set()), rep.to_text()
    if fault:
        assert fault in rep.diagnosis.diagnosis
