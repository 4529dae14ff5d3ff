"""Differentiators: one contract run over every implementation, plus exactness properties."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.arr import DataError
from rpinn.elimination.fdi import kernels as K
from rpinn.elimination.fdi.differentiators import (REGISTRY, Given, SavitzkyGolay, SmoothingSpline,
                                                   make_differentiator, noise_sigma)

ESTIMATORS = {"savgol": lambda: SavitzkyGolay(window=41, degree=4), "spline": lambda: SmoothingSpline()}


def test_registry_has_the_documented_methods():
    assert {"savgol", "spline", "given"} <= set(REGISTRY)


@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_contract_smooth_signal_derivatives(name):
    """x = sin(3t) + 0.5 t^2 on 2000 samples: values and two derivatives close to the truth."""
    t = np.linspace(0.0, 2.0, 2001)
    x = np.sin(3 * t) + 0.5 * t ** 2
    truth = [x, 3 * np.cos(3 * t) + t, -9 * np.sin(3 * t) + 1.0]
    d = make_differentiator(name) if name != "savgol" else ESTIMATORS[name]()
    est = d.derivatives(t, x, 2)
    assert est.shape == (3, t.size)
    inner = slice(100, -100)
    for k, tol in zip(range(3), (1e-7, 1e-5, 1e-3)):
        assert np.max(np.abs(est[k][inner] - truth[k][inner])) < tol * max(1.0, np.max(np.abs(truth[k])))
    jets = d.jets(t, {"x": x, "z": 2 * x}, {"x": 2, "z": 1})
    assert set(jets) == {("x", 0), ("x", 1), ("x", 2), ("z", 0), ("z", 1)}
    np.testing.assert_allclose(jets[("z", 1)], 2 * jets[("x", 1)], rtol=1e-9, atol=1e-9)
    assert d.describe()["name"] == name
    valid = d.valid(t, [1.0], {"x": 2})
    assert not valid[0] and not valid[-1] and not valid[np.searchsorted(t, 1.0)] and valid[500]


@settings(max_examples=30, deadline=None)
@given(coef=st.lists(st.floats(-3, 3), min_size=4, max_size=4), window=st.sampled_from([5, 9, 21]))
def test_savgol_is_exact_on_polynomials_of_its_degree(coef, window):
    t = np.linspace(-1.0, 1.5, 60)
    p = np.polynomial.Polynomial(coef)
    est = SavitzkyGolay(window=window, degree=3).derivatives(t, p(t), 2)
    scale = 1.0 + sum(abs(c) for c in coef)
    for k in range(3):
        np.testing.assert_allclose(est[k], p.deriv(k)(t), atol=1e-8 * scale * 10 ** k)  # edges included


def test_nonuniform_path_equals_savgol_on_a_uniform_grid(rng):
    t = np.linspace(0, 1, 500)
    x = np.sin(7 * t) + rng.normal(0, 0.01, t.size)
    uni = K.savgol_uniform(x, t[1] - t[0], 31, 4, 2)
    jets, cov = K.local_poly_jets(t, {"x": x}, {"x": 2}, 31, 4, chunk=97)
    for k in range(3):
        np.testing.assert_allclose(jets[("x", k)], uni[k], rtol=1e-7, atol=1e-7 * np.max(np.abs(uni[k])))
    # the unit-noise covariance of the centre estimates: per sample = the uniform (Savitzky-Golay) one
    cov_uni = K.savgol_unit_covariance(t, 31, 4, 2)
    d = np.sqrt(np.diag(cov_uni))
    np.testing.assert_allclose(cov[15:-15] / np.outer(d, d), np.broadcast_to(cov_uni / np.outer(d, d),
                               cov[15:-15].shape), rtol=1e-6, atol=1e-9)
    # and it is the variance of the estimate: Monte Carlo check at the centre
    noise = rng.normal(size=(4000, 31))
    w = K.savgol_uniform(np.eye(31)[15], 1.0, 31, 4, 2)  # impulse response = weights (uniform, h = 1)
    h = t[1] - t[0]
    est = noise @ np.array([K.savgol_uniform(np.eye(31)[j], h, 31, 4, 2)[:, 15] for j in range(31)])
    np.testing.assert_allclose(np.var(est, axis=0), np.diag(cov_uni), rtol=0.1)
    assert w.shape == (3, 31)


def test_nonuniform_grid_is_fitted_in_its_own_abscissae(rng):
    t = np.sort(rng.uniform(0, 2, 3000))
    t = np.unique(t)
    x = np.exp(-t) * np.cos(4 * t)
    d = SavitzkyGolay(window=31, degree=4)
    assert not K.is_uniform(t)
    est = d.derivatives(t, x, 2)
    d1 = -np.exp(-t) * np.cos(4 * t) - 4 * np.exp(-t) * np.sin(4 * t)
    d2 = np.exp(-t) * (-15 * np.cos(4 * t) + 8 * np.sin(4 * t))
    inner = slice(50, -50)
    assert np.max(np.abs(est[1][inner] - d1[inner])) < 1e-5
    assert np.max(np.abs(est[2][inner] - d2[inner])) < 1e-3


def test_default_window_and_degree():
    d = SavitzkyGolay()
    assert d.effective_window(10000, {"y": 2}) == 401
    assert d.effective_degree({"y": 2, "u": 1}) == 2
    assert d.effective_degree({"y": 3}) == 3
    assert d.effective_window(20, {"y": 3}) == 7  # at least degree + 3 (odd)


def test_bad_options_and_grids_are_data_errors():
    with pytest.raises(DataError, match="odd integer"):
        SavitzkyGolay(window=40)
    with pytest.raises(DataError, match="exceeds the Savitzky-Golay degree 2"):
        SavitzkyGolay(window=11, degree=2).check_orders({"y1": 3})
    t = np.linspace(0, 1, 30)
    with pytest.raises(DataError, match="fewer than the window"):
        SavitzkyGolay(window=41).derivatives(t, t, 1)
    with pytest.raises(DataError, match="not strictly increasing at sample 3"):
        SavitzkyGolay(window=5).derivatives(np.array([0, 1, 1, 2, 3, 4.0]), np.zeros(6), 1)
    with pytest.raises(DataError, match="unknown differentiator 'magic'"):
        make_differentiator("magic")
    with pytest.raises(DataError, match="needs a spline of degree > 3"):
        SmoothingSpline(degree=3).check_orders({"y": 3})
    with pytest.raises(DataError, match="no estimate of y' was given"):
        Given({}).jets(t, {"y": t}, {"y": 2})


def test_given_passes_through_and_checks_shapes():
    t = np.linspace(0, 1, 11)
    g = Given({("y", 1): np.ones(11)})
    jets = g.jets(t, {"y": t}, {"y": 1})
    assert np.array_equal(jets[("y", 0)], t) and np.array_equal(jets[("y", 1)], np.ones(11))
    with pytest.raises(DataError, match="shape"):
        Given({("y", 1): np.ones(3)}).jets(t, {"y": t}, {"y": 1})


def test_spline_segments_at_jumps():
    """A step in the signal is not smeared when fitted segment by segment."""
    t = np.linspace(0, 1, 1001)
    x = np.where(t < 0.5, t, t + 1.0)
    est = SmoothingSpline(smoothing=0.0).derivatives(t, x, 1, jump_times=[0.5])
    np.testing.assert_allclose(est[1][10:-10], 1.0, atol=1e-6)


def test_noise_sigma_estimate(rng):
    t = np.linspace(0, 1, 20000)
    x = np.sin(2 * np.pi * t) + rng.normal(0, 0.05, t.size)
    assert noise_sigma(x) == pytest.approx(0.05, rel=0.05)


@settings(max_examples=25, deadline=None)
@given(coef=st.lists(st.floats(-3, 3), min_size=3, max_size=3), seed=st.integers(0, 2 ** 32 - 1))
def test_local_fits_are_exact_on_polynomials_on_any_grid(coef, seed):
    """Non-uniform grid: a degree-2 fit reproduces any quadratic and its derivatives exactly."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.5, 1.5, 80)) * 1e-2
    p = np.polynomial.Polynomial(coef)
    est = SavitzkyGolay(window=9, degree=2).derivatives(t, p(t), 2)
    scale = 1.0 + sum(abs(c) for c in coef)
    for k in range(3):
        np.testing.assert_allclose(est[k], p.deriv(k)(t), atol=1e-7 * scale * 100 ** k)
