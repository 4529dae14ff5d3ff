"""Continuity residuals between neighbouring segments' networks."""
from __future__ import annotations

import torch

from rpinn.learning import FitConfig, fit
from rpinn.learning.derivatives import TaylorEngine
from rpinn.learning.joins import Joins
from rpinn.learning.layout import Layout
from rpinn.learning.network import SignalSurrogate
from rpinn.learning.series import from_data

from learning_fixtures import TRUE_A, TRUE_B, lag_bundle, lag_data


def _setup():
    data = lag_data()
    series = from_data(data, ["y", "u"], roles={"y": "output", "u": "input"})
    lay = Layout(series, dtype=torch.float64, device="cpu")
    net = SignalSurrogate(["y", "u"], [0.0, 0.0], [1.0, 1.0], lay.centres, lay.halves, (6,),
                          generator=torch.Generator().manual_seed(0))
    return data, lay, net


def test_mismatch_is_the_jump_of_the_networks_at_the_boundary():
    data, lay, net = _setup()
    joins = Joins(lay, ["y", "u"], {"y": 2, "u": 0})
    assert joins.active and joins.counts == {"y": 2}
    joins.scales = {("y", 0): 2.0, ("y", 1): 5.0}
    got = joins.loss(net, TaylorEngine())
    # by hand: both segments' networks at the midpoint between the last sample before the jump and the first after
    t = torch.as_tensor(data.t)
    tj = float(data.jump_times["u"][0])
    mid = 0.5 * (float(t[t < tj][-1]) + tj)
    tt = torch.full((lay.S, 1), mid, dtype=torch.float64)
    d = net.jets(tt, None, 1, TaylorEngine())            # (2, S, 1, n_out)
    want = ((d[0, 0, 0, 0] - d[0, 1, 0, 0]) / 2.0) ** 2 + ((d[1, 0, 0, 0] - d[1, 1, 0, 0]) / 5.0) ** 2
    assert torch.allclose(got, want, rtol=1e-12)
    assert float(got.detach()) > 0


def test_inactive_without_counts_or_segments():
    _, lay, _ = _setup()
    assert not Joins(lay, ["y"], {}).active
    assert Joins(lay, ["y"], {"y": 0}).loss(None, None) is None


def test_fit_with_structural_continuity_joins_the_segments():
    data = lag_data()
    bundle = lag_bundle(with_model=True)
    cfg = dict(hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=100, lbfgs_iters=200, batch_size=128)
    r = fit(bundle, data, FitConfig(**cfg, continuity="structural", w_c=1.0))
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 1e-2
    assert abs(r.estimates["b"] - TRUE_B) / TRUE_B < 1e-2
    assert r.history["loss_c"][-1] < 1e-8                   # y (a state) is continuous at the jump
    assert r.history["loss_c"][0] > r.history["loss_c"][-1]
