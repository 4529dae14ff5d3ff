"""Measurement noise: variance = mean signal power / 10^(SNR/10), seeded per signal."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from rpinn.elimination.simulation import simulate
from rpinn.elimination.simulation.noise import add_noise, measured_snr_db, noise_sigma


@settings(max_examples=25, deadline=None)
@given(snr=st.floats(0, 80), seed=st.integers(0, 2 ** 31), scale=st.floats(1e-3, 1e3))
def test_noise_matches_requested_snr(snr, seed, scale):
    t = np.linspace(0, 1, 10000)
    x = scale * (1.5 + np.sin(7 * t))
    noisy, sig = add_noise({"y": x}, {"y": snr}, seed)
    assert abs(measured_snr_db(x, noisy["y"]) - snr) < 0.5
    assert np.isclose(sig["y"], noise_sigma(x, snr))


def test_noise_is_reproducible_and_per_signal():
    x = np.ones(1000)
    a, _ = add_noise({"y1": x, "y2": x}, {"y1": 20, "y2": 20}, 1)
    b, _ = add_noise({"y1": x}, {"y1": 20}, 1)
    c, _ = add_noise({"y1": x}, {"y1": 20}, 2)
    assert np.array_equal(a["y1"], b["y1"])            # adding y2 does not change y1's noise
    assert not np.array_equal(a["y1"], a["y2"])
    assert not np.array_equal(a["y1"], c["y1"])


def test_no_noise_when_snr_is_none():
    x = np.arange(5.0)
    noisy, sig = add_noise({"y": x}, {"y": None}, 0)
    assert np.array_equal(noisy["y"], x) and sig["y"] == 0.0


def test_friction_data_has_50_db_on_outputs_and_input():
    r = simulate("friction")
    for name, noisy in {**r.inputs, **r.outputs}.items():
        assert abs(measured_snr_db(r.clean[name], noisy) - 50.0) < 0.5, name
