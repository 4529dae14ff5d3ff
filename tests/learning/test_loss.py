"""Variable projection in the ARR loss (learning/loss.py)."""
from __future__ import annotations

import math

import numpy as np

import torch

from rpinn.learning.loss import ArrLoss

from learning_fixtures import TRUE_A, TRUE_B, lag_bundle


def _jets(n=50, a=TRUE_A, b=TRUE_B):
    # y' + a y - b u = 0 exactly, with y and u not proportional: (a, b) is the only solution
    t = torch.linspace(0.0, 2.0, n, dtype=torch.float64)
    u = 1.0 + 0.5 * torch.sin(3.0 * t)
    y = torch.cos(t) + 2.0
    yd = b * u - a * y
    return {"y": torch.stack([y, yd]).unsqueeze(1), "u": u.view(1, 1, -1)}, torch.full((1, n), 1.0 / n,
                                                                                       dtype=torch.float64)


def test_projection_recovers_the_parameters_of_an_exact_residual():
    b = lag_bundle()
    loss = ArrLoss(b.arrs, b.constants, b.parameters, residual="sum_of_squares")
    jets, w = _jets()
    est = loss.solve(jets, w)
    assert math.isclose(est["a"], TRUE_A, rel_tol=1e-10) and math.isclose(est["b"], TRUE_B, rel_tol=1e-10)


def test_projection_on_non_finite_jets_gives_nan_not_a_linear_algebra_crash():
    # a diverged network: the solve must not raise numpy's LinAlgError; NaN parameters make the loss
    # non-finite, which the trainer turns into a clear error with the last good state
    b = lag_bundle()
    loss = ArrLoss(b.arrs, b.constants, b.parameters, residual="sum_of_squares")
    jets, w = _jets()
    jets["y"][0, 0, 3] = math.nan
    est = loss.solve(jets, w)
    assert math.isnan(est["a"]) and math.isnan(est["b"])


def test_least_squares_well_and_ill_conditioned():
    from rpinn.learning.loss import _least_squares
    g = torch.Generator().manual_seed(3)
    A = torch.rand(200, 3, dtype=torch.float64, generator=g) * torch.tensor([1e-3, 1.0, 1e4], dtype=torch.float64)
    x = torch.tensor([2.0, -1.0, 0.5], dtype=torch.float64)
    b = A @ x + 1e-3 * torch.randn(200, dtype=torch.float64, generator=g)
    want = np.linalg.lstsq(A.numpy(), b.numpy(), rcond=None)[0]
    np.testing.assert_allclose(_least_squares(A, b), want, rtol=1e-9)
    # two equal columns: the normal equations are singular; the SVD path gives the minimum-norm split
    B = torch.cat([A[:, :1], A[:, :1], A[:, 2:]], dim=1)
    got = _least_squares(B, b)
    want = np.linalg.lstsq(B.numpy() / np.linalg.norm(B.numpy(), axis=0), b.numpy(), rcond=None)[0] \
        / np.linalg.norm(B.numpy(), axis=0)
    np.testing.assert_allclose(got, want, rtol=1e-8)
    assert _least_squares(A, b * math.nan) is None
