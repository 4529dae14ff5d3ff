"""Segmentation of the measured data at jumps of inputs and of measured outputs."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.arr import DataError
from rpinn.learning.series import MIN_SEGMENT_POINTS, from_data

ROLES = {"u": "input", "y": "output", "q": "output"}


def _data(t, inputs, outputs, jump_times=None):
    return SimpleNamespace(t=t, inputs=inputs, outputs=outputs, jump_times=jump_times)


def test_a_jumping_output_starts_a_segment():
    # a flow sensor on an unknown staircase inflow (the three-tank model's y3): no input, jumps in an output
    t = np.linspace(0, 1, 501)
    rng = np.random.default_rng(0)
    q = np.where(t < 0.4, 1.0, 2.5) + 1e-3 * rng.standard_normal(t.size)
    y = np.sin(3 * t) + 1e-3 * rng.standard_normal(t.size)
    s = from_data(_data(t, {}, {"q": q, "y": y}), ["q", "y"], roles=ROLES)
    assert s.jumps == [pytest.approx(0.4)]
    assert [len(i) for i in s.segments()] == [200, 301]


def test_smooth_outputs_and_start_transients_give_no_segment():
    # a fast decay at the start of the record is steep, not a jump of its own
    t = np.linspace(0, 1, 1001)
    y = np.exp(-200 * t) + np.sin(2 * t)
    s = from_data(_data(t, {}, {"y": y}), ["y"], roles=ROLES)
    assert s.jumps == []


def test_output_jump_next_to_an_input_jump_is_the_same_boundary():
    t = np.linspace(0, 1, 1001)
    u = np.where(t < 0.5, 1.0, 3.0)
    y = np.where(t < 0.503, 0.0, 1.0)          # the output's step lands 3 samples after the input's
    s = from_data(_data(t, {"u": u}, {"y": y}), ["u", "y"], roles=ROLES)
    assert s.jumps == [pytest.approx(0.5)]


def test_jump_times_given_for_an_output_are_used():
    t = np.linspace(0, 1, 1001)
    y = np.sin(4 * t)                           # smooth: detection would find nothing
    s = from_data(_data(t, {}, {"y": y}, jump_times={"y": [0.25, 0.7]}), ["y"], roles=ROLES)
    assert s.jumps == [0.25, 0.7]


def test_input_jumps_too_close_merge_the_short_segment_with_a_warning():
    t = np.linspace(0, 1, 1001)
    u = np.where(t < 0.5, 1.0, np.where(t < 0.505, 2.0, 3.0))
    s = from_data(_data(t, {"u": u}, {}), ["u"], roles=ROLES)
    assert s.jumps == [0.505]                    # the 5-sample segment joined the one before it
    assert len(s.warnings) == 1 and "only 5 samples" in s.warnings[0] and s.warnings[0].endswith("jump at t=0.5")


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(1, 499), min_size=1, max_size=12, unique=True), st.integers(0, 2 ** 31 - 1))
def test_output_segments_are_never_too_short(steps, seed):
    # whatever the step positions of a jumping output, no output-made segment is shorter than the minimum
    t = np.linspace(0, 1, 500)
    rng = np.random.default_rng(seed)
    q = np.zeros(t.size)
    for k in sorted(steps):
        q[k:] += rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)
    s = from_data(_data(t, {}, {"q": q}), ["q"], roles=ROLES)
    assert all(len(i) >= MIN_SEGMENT_POINTS for i in s.segments())
    # every kept boundary is a real step of q
    for j in s.jumps:
        assert int(np.argmin(np.abs(t - j))) in steps


def test_extrema_and_windows_of_a_long_oscillation():
    """Eight periods of a noisy sine (a forced Duffing oscillator's output, say) give 16 turning
    points and four windows of two periods, cut on the flanks; an exponential gives none."""
    from rpinn.learning.series import MAX_FEATURES, extrema, windows
    t = np.linspace(0, 40, 4000)
    x = np.sin(2 * np.pi * 0.2 * t) + 1e-3 * np.random.default_rng(0).standard_normal(t.size)
    assert len(extrema(x)) == 16
    cuts = windows(t, {"y": x}, [])
    assert len(cuts) == 16 // MAX_FEATURES - 1
    assert all(abs(np.sin(2 * np.pi * 0.2 * c)) < 0.05 for c in cuts)        # zero crossings: flanks
    assert windows(t, {"y": np.exp(-t)}, []) == []
    assert len(windows(t, {"y": x}, [], max_features=2)) == 7                   # the R-PINN's default: one period


def test_a_flat_noisy_input_piece_has_no_turning_points_on_the_record_scale():
    t = np.linspace(0, 1, 2001)
    u = np.where(t < 0.5, 1.0, 3.0) + 1e-3 * np.random.default_rng(1).standard_normal(t.size)
    s = from_data(_data(t, {"u": u}, {}), ["u"], roles=ROLES)
    assert s.jumps == [0.5] and s.windows == []


def test_a_steep_continuous_flank_is_not_an_output_jump():
    """A relaxation oscillator's upstroke (FitzHugh-Nagumo's v rises by ~3 within a few samples) is
    detected by the increment test but is continuous: it must not cut the record; a real step does."""
    t = np.linspace(0, 10, 1001)
    flank = np.tanh((t - 5.0) / 0.02)                    # a rise over ~4 samples
    step = np.where(t >= 5.0, 1.0, -1.0)
    noise = 1e-3 * np.random.default_rng(2).standard_normal(t.size)
    assert from_data(_data(t, {}, {"y": flank + noise}), ["y"], roles={"y": "output"}).jumps == []
    assert from_data(_data(t, {}, {"y": step + noise}), ["y"], roles={"y": "output"}).jumps == [5.0]


def test_noise_level_from_differences_within_segments():
    """The deviation of white noise on a smooth signal, from its 4th differences; a step between two
    segments (or a few outliers) does not count, and a noise-free signal gives about 0."""
    from rpinn.learning.series import noise_level
    t = np.linspace(0, 40, 4000)
    rng = np.random.default_rng(3)
    x = np.sin(2 * np.pi * 0.2 * t) + np.where(t < 20, 0.0, 5.0)
    noisy = x + 0.01 * rng.standard_normal(t.size)
    noisy[::500] += 1.0                                               # outliers
    pieces = [np.flatnonzero(t < 20), np.flatnonzero(t >= 20)]
    assert abs(noise_level(noisy, pieces) / 0.01 - 1) < 0.1
    assert noise_level(x, pieces) < 1e-6
    assert noise_level(x) < 1e-6                                     # robust: one step is not noise either
    assert noise_level(noisy[:4]) == 0.0
