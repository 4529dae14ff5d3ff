"""The packed full batch (learning/layout.py): segments of unequal length in rows of one length.

The networks are evaluated on every sample once (no padded points), each by its own segment's
network, and the packed evaluation equals the padded one in values and weight gradients.
"""
from __future__ import annotations

import types

import numpy as np
import pytest
import torch

from rpinn.elimination import arr as A
from rpinn.learning.derivatives import AutogradEngine, TaylorEngine
from rpinn.learning.jump_conditions import JumpConditions
from rpinn.learning.layout import Layout
from rpinn.learning.network import SignalSurrogate
from rpinn.learning.polynomial import Polynomials
from rpinn.learning.series import from_data

LENGTHS = (50, 300, 170, 90, 301)          # unequal segments: padding them to 301 would waste 40 %


def _layout():
    n = sum(LENGTHS)
    t = np.linspace(0.0, 3.0, n)
    edges = np.cumsum(LENGTHS)[:-1]
    u = np.searchsorted(edges, np.arange(n), side="right").astype(float)      # a step at every edge
    rng = np.random.default_rng(0)
    y = np.sin(2 * t) + 0.01 * rng.normal(size=n)
    data = types.SimpleNamespace(t=t, inputs={"u": u}, outputs={"y": y},
                                 jump_times={"u": [float(0.5 * (t[e - 1] + t[e])) for e in edges]}, path="steps.csv")
    series = from_data(data, ["y", "u"], roles={"y": "output", "u": "input"})
    lay = Layout(series, dtype=torch.float64, device="cpu")
    assert [len(s) for s in lay.segments] == list(LENGTHS)
    return lay


def _net(lay):
    return SignalSurrogate(["y", "u"], [0.3, 1.0], [2.0, 0.5], lay.centres, lay.halves, (7, 6),
                           generator=torch.Generator().manual_seed(1))


def test_every_sample_once_in_order_each_row_of_one_segment():
    lay = _layout()
    b = lay.packed(row_cost=8.0)
    R, L = b.flat.shape
    n = sum(LENGTHS)
    assert n <= R * L < 0.8 * lay.S * lay.M                   # far fewer slots than the padded layout
    cost = lambda L: sum(-(-k // L) for k in LENGTHS) * (L + 8.0)
    assert cost(L) == min(cost(k) for k in range(1, max(LENGTHS) + 1))      # the cheapest row length
    assert lay.packed(row_cost=1e9).flat.shape == (lay.S, lay.M)            # rows dear: one per segment
    assert int(b.real.sum()) == n
    np.testing.assert_array_equal(b.t[b.real].numpy(), lay.series.t)          # every sample, in time order
    seg_of = torch.as_tensor(lay.series.segment_ids())
    flat_seg = b.flat // lay.M                                # the segment each slot reads from
    assert torch.equal(flat_seg, b.rows[:, None].expand(R, L))
    assert torch.equal(seg_of, b.rows[:, None].expand(R, L)[b.real])
    assert float(b.wd.sum()) == pytest.approx(1.0) and float(b.wc.sum()) == pytest.approx(1.0)
    assert float(b.wd[~b.real].abs().sum()) == 0.0 and float(b.wc[~b.real].abs().sum()) == 0.0
    assert torch.equal(lay.t[lay.colloc], b.t[b.colloc])      # the collocation points, in the same order


def test_extra_points_ride_in_spare_slots():
    lay = _layout()
    extra = torch.stack([lay.centres - 0.01, lay.centres + 0.02], dim=1)      # (S, 2)
    b = lay.packed(extra, row_cost=8.0)
    assert b.extra.shape == (lay.S, 2)
    got = b.at_extra(b.t.unsqueeze(-1))[..., 0]
    assert torch.equal(got, extra)
    assert not bool(b.real.reshape(-1)[b.extra.reshape(-1)].any())            # never a sample's slot
    assert torch.equal(b.rows[b.extra // b.flat.shape[1]], torch.arange(lay.S)[:, None].expand(-1, 2))
    assert int(b.real.sum()) == sum(LENGTHS)


@pytest.mark.parametrize("engine", [TaylorEngine(), AutogradEngine()], ids=["taylor", "autograd"])
def test_packed_jets_and_gradients_equal_the_padded_ones(engine):
    lay = _layout()
    net = _net(lay)
    b = lay.packed(row_cost=8.0)
    assert b.flat.shape[0] > lay.S                            # segments cut into several rows
    K = 2

    def grads(jets, w):
        net.zero_grad(set_to_none=True)
        ((jets ** 2).sum((0, -1)) * w).sum().backward()
        return [p.grad.clone() for p in net.parameters()]

    padded = net.jets(lay.t, None, K, engine)                  # (K+1, S, M, 2)
    packed = net.jets(b.t, None, K, engine, rows=b.rows)       # (K+1, R, L, 2)
    want = padded.reshape(K + 1, -1, 2)[:, b.flat[b.real]]
    assert torch.allclose(packed[:, b.real], want, rtol=1e-12, atol=1e-12)
    g_pad, g_pack = grads(padded, lay.w_data), grads(net.jets(b.t, None, K, engine, rows=b.rows), b.wd)
    for a, c in zip(g_pad, g_pack):
        assert float(a.abs().max()) > 0
        assert torch.allclose(a, c, rtol=1e-10, atol=1e-14)
    assert torch.allclose(net(b.t, rows=b.rows)[b.real], net(lay.t)[lay.valid], rtol=1e-12, atol=1e-12)


def test_jump_conditions_from_the_packed_batch_equal_their_own_pass():
    lay = _layout()
    net = _net(lay)
    y, u = (lambda d: A.sig("y", d)), (lambda d: A.sig("u", d))
    expr = A.add(A.mul(A.par("b"), u(1)), A.mul(A.num(-1), y(2)), A.mul(A.par("a"), y(1)), u(0))
    jc = JumpConditions(lay, ["y", "u"], Polynomials([expr], {}), {"u": 0, "y": 1})
    assert jc.active
    engine = TaylorEngine()
    b = lay.packed(jc.t, row_cost=8.0)
    d = net.jets(b.t, None, 2, engine, rows=b.rows)
    got, want = jc.forms_at(b.at_extra(d)), jc.forms(net, engine)
    assert float(want.detach().abs().max()) > 0
    assert torch.allclose(got, want, rtol=1e-12, atol=1e-14)


class _Counting(TaylorEngine):
    """The Taylor engine, recording the points of every pass."""

    def __init__(self):
        self.points = []

    def derivatives(self, net, x, time_col, order):
        self.points.append(x.shape[0] * x.shape[1])
        return super().derivatives(net, x, time_col, order)


def test_a_joint_step_is_one_network_pass_over_the_samples_and_the_jump_points():
    from rpinn.learning import FitConfig, fit
    from learning_fixtures import TRUE_A, lag_bundle, lag_data
    data = lag_data(jump=0.6)                                  # segments of 120 and 280 samples
    engine = _Counting()
    cfg = FitConfig(hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=50, lbfgs_iters=100, batch_size=128,
                    engine=engine)
    r = fit(lag_bundle(with_model=True), data, cfg)
    assert r.outcome["segments_used"] == 2 and r.outcome["jump_conditions"] == 1
    n = len(data.t)
    assert len(engine.points) > 10
    # every pass covers all samples plus the two jump points, with few spare slots (padding: 560 points)
    assert all(n + 2 <= p <= 1.15 * n for p in engine.points), sorted(set(engine.points))
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 1e-2       # and the fit is as good as ever
