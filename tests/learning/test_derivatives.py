"""The Taylor-mode and nested-autograd engines agree (float64, 1e-10), and match closed forms."""
from __future__ import annotations

import math

import pytest
import torch

from rpinn.elimination.arr import TrainingError
from rpinn.learning.derivatives import AutogradEngine, TaylorEngine, get_engine
from rpinn.learning.derivatives.taylor import tanh_series
from rpinn.learning.network import BatchedMLP, SignalSurrogate


@pytest.mark.parametrize("order", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("n_in,time_col,n_nets", [(1, 0, 1), (2, 1, 3), (3, 0, 2)])
def test_engines_agree(order, n_in, time_col, n_nets):
    g = torch.Generator().manual_seed(order * 10 + n_in)
    net = BatchedMLP(n_in, (12, 9, 7), 3, n_nets, generator=g)
    with torch.no_grad():
        for b in net.biases:
            b.uniform_(-0.5, 0.5, generator=g)
    x = torch.rand(n_nets, 25, n_in, dtype=torch.float64, generator=g) * 2 - 1
    a = TaylorEngine().derivatives(net, x, time_col, order)
    b = AutogradEngine().derivatives(net, x, time_col, order)
    assert a.shape == b.shape == (order + 1, n_nets, 25, 3)
    assert torch.allclose(a, b, rtol=0, atol=1e-10 * max(1.0, float(b.detach().abs().max())))


def _weight_grads(net, x, time_col, order, weight=None):
    """Flattened weight gradients of ``sum((D * weight)^2)`` through each engine: ``[taylor, autograd]``."""
    grads = []
    for eng in (TaylorEngine(), AutogradEngine()):
        net.zero_grad()
        d = eng.derivatives(net, x, time_col, order)
        (d if weight is None else d * weight).pow(2).sum().backward()
        grads.append(torch.cat([p.grad.reshape(-1) for p in net.parameters()]))
    return grads


def test_taylor_gradients_match_autograd_gradients():
    g = torch.Generator().manual_seed(3)
    net = BatchedMLP(1, (8, 8), 2, 1, generator=g)
    x = torch.rand(1, 30, 1, dtype=torch.float64, generator=g)
    grads = _weight_grads(net, x, 0, 3)
    assert torch.allclose(grads[0], grads[1], atol=1e-10)


def test_tanh_series_closed_form():
    # tanh(t) at t0: derivatives 1-y^2, -2y(1-y^2), (1-y^2)(6y^2-2)
    t0 = torch.tensor([0.3, -1.1], dtype=torch.float64)
    y = torch.tanh(t0)
    s = tanh_series([t0, torch.ones_like(t0), torch.zeros_like(t0), torch.zeros_like(t0)])
    d = [s[k] * math.factorial(k) for k in range(4)]
    assert torch.allclose(d[1], 1 - y ** 2)
    assert torch.allclose(d[2], -2 * y * (1 - y ** 2))
    assert torch.allclose(d[3], (1 - y ** 2) * (6 * y ** 2 - 2))


def test_surrogate_converts_to_physical_time():
    # a 1-hidden-layer network is a known function of tau = (t - c)/h; check d/dt = (1/h) d/dtau
    g = torch.Generator().manual_seed(0)
    sur = SignalSurrogate(["y"], [1.5], [2.0], [3.0], [0.5], (5,), generator=g)
    t = torch.linspace(2.5, 3.5, 11, dtype=torch.float64).reshape(1, -1)
    jets = sur.jets(t, None, 2, TaylorEngine())
    tt = t.clone().requires_grad_(True)
    y = sur(tt, None)[..., 0] * 2.0 + 1.5
    d1 = torch.autograd.grad(y.sum(), tt, create_graph=True)[0]
    d2 = torch.autograd.grad(d1.sum(), tt)[0]
    assert torch.allclose(jets[0, ..., 0], y.detach())
    assert torch.allclose(jets[1, ..., 0], d1.detach())
    assert torch.allclose(jets[2, ..., 0], d2)


def test_unknown_engine():
    with pytest.raises(TrainingError, match="unknown derivative engine 'magic'"):
        get_engine("magic")


@pytest.mark.parametrize("order,n_nets,time_col", [(1, 1, 0), (3, 1, 1), (4, 2, 0), (2, 3, 1)])
def test_taylor_hand_written_backward_passes_gradcheck(order, n_nets, time_col):
    # finite differences against the hand-written adjoint, for the weights, the biases and the input
    g = torch.Generator().manual_seed(order + 7 * n_nets)
    net = BatchedMLP(2, (5, 4), 2, n_nets, generator=g)
    with torch.no_grad():
        for b in net.biases:
            b.uniform_(-0.5, 0.5, generator=g)
    x = (torch.rand(n_nets, 6, 2, dtype=torch.float64, generator=g) * 2 - 1).requires_grad_(True)
    from rpinn.learning.derivatives.taylor import _TaylorMLP
    inputs = [x] + [p.detach().clone().requires_grad_(True) for wb in net.layers() for p in wb]
    assert torch.autograd.gradcheck(lambda x, *ps: _TaylorMLP.apply(x, time_col, order, *ps), inputs,
                                    eps=1e-6, atol=1e-8)


def test_taylor_gradients_match_autograd_on_several_segments_and_all_orders():
    g = torch.Generator().manual_seed(11)
    net = BatchedMLP(2, (7, 6, 5), 2, 3, generator=g)
    x = torch.rand(3, 20, 2, dtype=torch.float64, generator=g)
    w = torch.rand(5, 3, 20, 2, dtype=torch.float64, generator=g)
    grads = _weight_grads(net, x, 1, 4, w)
    assert torch.allclose(grads[0], grads[1], rtol=0, atol=1e-10 * float(grads[1].abs().max()))


def test_taylor_engine_is_once_differentiable():
    g = torch.Generator().manual_seed(1)
    net = BatchedMLP(1, (4,), 1, 1, generator=g)
    x = torch.rand(1, 5, 1, dtype=torch.float64, generator=g)
    loss = TaylorEngine().derivatives(net, x, 0, 2).pow(2).sum()
    (gw,) = torch.autograd.grad(loss, [net.weights[0]], create_graph=True)
    with pytest.raises(RuntimeError):
        torch.autograd.grad(gw.sum(), [net.weights[0]])


@pytest.mark.parametrize("n_nets", [1, 2])
@pytest.mark.parametrize("units, blocks, tail", [(0, 5, 4), (3, 3, 3), (6, 2, 2)])
def test_chunked_taylor_pass_equals_one_block(monkeypatch, n_nets, units, blocks, tail):
    # the forward and the backward sweep blocks of points, then run the narrow tail on all points at once;
    # neither the block boundaries nor the tail may change anything
    import rpinn.learning.derivatives.taylor as taylor
    g = torch.Generator().manual_seed(5)
    net = BatchedMLP(2, (7, 6, 3), 2, n_nets, generator=g)
    x0 = torch.rand(n_nets, 23, 2, dtype=torch.float64, generator=g)
    w = torch.rand(4, n_nets, 23, 2, dtype=torch.float64, generator=g)
    out = []
    for chunk in (False, True):
        if chunk:
            # 23 points of order-3 float64 series take 736 bytes per unit and network: the tail is the
            # layers of at most `units` units, and blocks of the 7-unit layer get the rest of the budget
            monkeypatch.setattr(taylor, "CHUNK_BYTES", max(1, 736 * n_nets * units))
            monkeypatch.setattr(taylor, "MIN_CHUNK", 5)
            c = taylor.chunk_points(3, n_nets, 7, 8, 23)
            assert len(range(0, 23, c)) == blocks
            assert taylor.tail_start([7, 6, 3], 3, n_nets, 8, 23) == tail
        net.zero_grad()
        x = x0.clone().requires_grad_(True)
        d = TaylorEngine().derivatives(net, x, 1, 3)
        (d * w).pow(2).sum().backward()
        out.append((d.detach(), torch.cat([p.grad.reshape(-1) for p in net.parameters()]), x.grad))
    for a, b in zip(*out):
        assert torch.allclose(a, b, rtol=1e-12, atol=1e-13)


def test_taylor_engine_in_float32_matches_float64():
    g = torch.Generator().manual_seed(9)
    net64 = BatchedMLP(2, (10, 8), 2, 2, generator=g)
    net32 = BatchedMLP(2, (10, 8), 2, 2, dtype=torch.float32)
    net32.load_state_dict({k: v.float() for k, v in net64.state_dict().items()})
    x = torch.rand(2, 40, 2, dtype=torch.float64, generator=g)
    d64 = TaylorEngine().derivatives(net64, x, 1, 3)
    d32 = TaylorEngine().derivatives(net32, x.float(), 1, 3)
    assert d32.dtype == torch.float32
    assert torch.allclose(d32.double(), d64, rtol=1e-4, atol=1e-5 * float(d64.detach().abs().max()))


def test_taylor_gradients_match_autograd_on_a_wide_padded_layer():
    # widths above 64 that are not a multiple of 16 take the padded input-gradient product
    g = torch.Generator().manual_seed(21)
    net = BatchedMLP(2, (70, 66), 2, 1, generator=g)
    x = torch.rand(1, 40, 2, dtype=torch.float64, generator=g)
    grads = _weight_grads(net, x, 1, 3)
    assert torch.allclose(grads[0], grads[1], rtol=0, atol=1e-10 * float(grads[1].abs().max()))


@pytest.mark.parametrize("n_out", [1, 2, 4])
def test_taylor_gradients_match_autograd_on_thin_output_layers(n_out):
    # the fit's default network: 24 -> n_out takes the column-by-column product and the transposed weight grad
    from rpinn.learning.derivatives.taylor import _thin
    assert _thin(24, n_out)
    g = torch.Generator().manual_seed(30 + n_out)
    net = BatchedMLP(2, (24, 24), n_out, 3, generator=g)
    x = torch.rand(3, 30, 2, dtype=torch.float64, generator=g)
    w = torch.rand(4, 3, 30, n_out, dtype=torch.float64, generator=g)
    grads = _weight_grads(net, x, 1, 3, w)
    assert torch.allclose(grads[0], grads[1], rtol=0, atol=1e-10 * float(grads[1].abs().max()))
