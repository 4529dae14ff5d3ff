"""The one jump detector (rpinn.elimination.arr.jumps)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.arr import detect_jumps


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def test_detect_jumps_on_clean_and_smooth_signals():
    t = np.round(np.arange(1000) * 1e-3, 12)
    u = np.where(t >= 0.25, 2.0, 1.0) + np.where(t >= 0.7, -0.5, 0)
    assert detect_jumps(t, u) == [0.25, 0.7]
    assert detect_jumps(t, np.sin(2 * np.pi * 5 * t)) == []


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 31), n_jumps=st.integers(0, 6), snr=st.floats(30, 70))
def test_detect_jumps_on_noisy_steps(seed, n_jumps, snr):
    rng = np.random.default_rng(seed)
    t = np.arange(5000) * 1e-3
    idx = np.sort(rng.choice(np.arange(100, 4900, 50), size=n_jumps, replace=False))
    levels = np.cumsum(rng.uniform(1.0, 3.0, n_jumps + 1))
    u = levels[np.searchsorted(idx, np.arange(5000), side="right")]
    sigma = np.sqrt(np.mean(u ** 2) / 10 ** (snr / 10))
    noisy = u + sigma * rng.standard_normal(u.size)
    found = detect_jumps(t, noisy)
    true = [float(t[k]) for k in idx]
    # threshold: 8 robust sd of the differences = 11.3 sigma; a jump above 20 sigma clears it by > 6 sd
    clear = [float(t[k]) for k, a, b in zip(idx, levels, levels[1:]) if b - a > 20 * sigma]
    assert set(clear) <= set(found) <= set(true)       # no false jumps; every clear jump found, at its sample


def test_detect_jumps_on_a_noisy_staircase(rng):
    t = np.arange(0, 1, 1e-3)
    u = np.where(t < 0.3, 1.0, np.where(t < 0.7, 3.0, 2.0)) + rng.normal(0, 0.01, t.size)
    jumps = detect_jumps(t, u)
    assert len(jumps) == 2
    np.testing.assert_allclose(jumps, [0.3, 0.7], atol=1.5e-3)
    assert detect_jumps(t, np.sin(t)) == []


def test_a_ramp_is_not_a_jump_but_its_steps_are():
    # the two detectors of earlier rounds disagreed here ([0.7] vs [0.3, 0.7])
    t = np.round(np.arange(1001) * 1e-3, 12)
    u = 2.0 * t + np.where(t >= 0.3, 1.0, 0.0) + np.where(t >= 0.7, 1.0, 0.0)
    assert detect_jumps(t, u) == [0.3, 0.7]
    assert detect_jumps(t, 2.0 * t) == []
