"""Taylor-mode (jet) forward propagation through Linear + tanh layers, with a hand-written backward.

A truncated Taylor series ``x(tau0 + h) = sum_k x_k h^k`` (normalised
coefficients ``x_k = x^(k)/k!``) is pushed through the network layer by layer:

- an affine layer maps every coefficient linearly, the bias goes to ``x_0`` only;
- ``y = tanh(x)`` satisfies ``y' = (1 - y^2) x'``, so with ``z = 1 - y^2``

  .. math:: y_k = \\frac1k \\sum_{j=1}^{k} j\\,x_j\\,z_{k-j},\\qquad
            z_0 = 1 - y_0^2,\\quad z_k = -\\sum_{i=0}^{k} y_i y_{k-i}\\ (k\\ge1)

  (the standard recurrences of automatic differentiation in Taylor arithmetic,
  Griewank & Walther, *Evaluating Derivatives*, 2nd ed., SIAM 2008, Sec. 13.2).

All orders ``0..q`` come out of one forward pass at a cost of ``O(q^2)``
element-wise products per tanh layer plus ``q+1`` matrix products per linear
layer, instead of the ``q`` nested backward passes per output of autograd.
Derivatives of order ``k`` are ``k! * y_k``.

The pass is one :class:`torch.autograd.Function` (:class:`_TaylorMLP`): the
forward writes every series into preallocated buffers, and the backward is
written by hand. For ``y(h) = tanh(x(h))`` a change of ``x_j`` changes ``y_k``
by ``z_{k-j}`` times as much (``z`` the series of ``tanh'(x(h)) = 1 - y(h)^2``),
so the grad of ``x_j`` is ``sum_{k>=j} gy_k z_{k-j}``: ``(q+1)(q+2)/2`` fused
multiply-adds per layer, with no adjoint of the recurrence and no need to keep
``x``. Each linear layer takes one matrix product for the weight gradient and
one for the input gradient over all coefficients at once. Left to autograd,
the same recurrence records a node per product and accumulates its gradients
by separate additions and copies -- that overhead, not the arithmetic, was
most of the element-wise time. The result is differentiable once with respect
to the network weights (what training needs); a second derivative through it
raises torch's error for ``once_differentiable`` functions.

The first layer is special: its input series is ``x + h e_time``, so the
pre-activation has ``x_1 = W[time_col]`` (the same for every point) and
``x_k = 0`` for ``k >= 2``; the first tanh layer skips those zeros.
"""
from __future__ import annotations

import math

import torch
from torch.autograd.function import once_differentiable

from .base import DerivativeEngine, register


def _fma(dst, a, b, value, first):
    """``dst = value*a*b`` when ``first`` else ``dst += value*a*b`` (one fused pass either way)."""
    if first:
        torch.addcmul(torch.zeros((), dtype=dst.dtype, device=dst.device), a, b, value=value, out=dst)
    else:
        dst.addcmul_(a, b, value=value)


def tanh_into(x, out):
    """``out = tanh(x)`` as ``2 sigmoid(2x) - 1``: four cheap passes, about 2-4x faster than ``torch.tanh`` on
    CPU (the absolute difference is a few units of the last place, far below the 1e-10 the engines agree to)."""
    torch.mul(x, 2.0, out=out)
    torch.sigmoid(out, out=out)
    out.mul_(2.0).sub_(1.0)


def _tanh_forward(X, Y, Z, x1=None):
    """Fill ``Y[:, k]`` (tanh series) and ``Z[:, k]`` (``1 - y^2`` series) from ``X``, ``k = 0..q``.

    Series are stored coefficient-second: ``X, Y, Z`` have shape ``(S, q+1, ...)``.
    The recurrence needs ``z_k`` for ``k < q`` only; ``z_q`` is for the
    backward (:func:`_tanh_backward`). If ``x1`` is given the input series is
    sparse: ``x_0 = X[:, 0]``, ``x_1 = x1`` (broadcast), ``x_k = 0`` for
    ``k >= 2`` (only ``X[:, 0]`` is read).
    """
    X, Y, Z = X.unbind(1), Y.unbind(1), Z.unbind(1)
    q = len(Y) - 1
    tanh_into(X[0], Y[0])
    torch.addcmul(torch.ones((), dtype=Y[0].dtype, device=Y[0].device), Y[0], Y[0], value=-1.0, out=Z[0])
    for k in range(1, q + 1):
        yk = Y[k]
        if x1 is not None:
            torch.mul(Z[k - 1], x1 * (1.0 / k), out=yk)          # y_k = x_1 z_{k-1} / k
        else:
            for j in range(1, k + 1):
                _fma(yk, X[j], Z[k - j], j / k, j == 1)
        zk = Z[k]
        for i in range((k + 1) // 2):                           # the symmetric pairs twice ...
            _fma(zk, Y[i], Y[k - i], -2.0, i == 0)
        if k % 2 == 0:                                          # ... and the middle square once
            zk.addcmul_(Y[k // 2], Y[k // 2], value=-1.0)


def _tanh_backward(GY, Z, x1=None):
    """Adjoint of :func:`_tanh_forward`: the grad of ``X`` from the grad ``GY`` of ``Y``.

    ``y(h) = tanh(x(h))``, so a change of ``x_j`` by ``e`` changes ``y(h)`` by
    ``tanh'(x(h)) e h^j = z(h) e h^j`` to first order: ``dy_k/dx_j = z_{k-j}``
    and ``gx_j = sum_{k>=j} gy_k z_{k-j}`` -- ``(q+1)(q+2)/2`` multiply-adds,
    with no adjoint of the recurrence itself and no need of ``X``. With a
    sparse input (``x1`` given) only the grads of ``x_0`` and ``x_1`` are
    returned (shape ``(S, 2, ...)``; that of ``x_1`` is not reduced over its
    broadcast dimensions).
    """
    S, K = GY.shape[:2]
    J = 2 if x1 is not None else K
    GXt = torch.empty((S, J, *GY.shape[2:]), dtype=GY.dtype, device=GY.device)
    GX, GY, Z = GXt.unbind(1), GY.unbind(1), Z.unbind(1)
    for j in range(min(J, K)):
        torch.mul(GY[j], Z[0], out=GX[j])
        for k in range(j + 1, K):
            GX[j].addcmul_(GY[k], Z[k - j])
    if J > K:                                                   # order 0 with a sparse input: x_1 unused
        GX[1].zero_()
    return GXt


def tanh_series(x: list) -> list[torch.Tensor]:
    """Normalised Taylor coefficients of ``tanh`` of a series ``x[0..q]``.

    ``x[k]`` may be ``None`` for a coefficient known to be zero. (A list front
    end to the buffer kernel the engine uses.)
    """
    x0 = x[0]
    X = torch.stack([c if c is not None else torch.zeros_like(x0) for c in x]).unsqueeze(0)
    Y = torch.empty_like(X)
    Z = torch.empty_like(X)
    _tanh_forward(X, Y, Z)
    return list(Y[0].unbind(0))


THIN = 4
"""Output widths up to this (with inputs at least 4x wider) are computed one column at a time, and their
weight gradient as ``(G^T Y)^T``: about 2x and 4x faster than MKL's batched products on such thin shapes."""


def _thin(a: int, n: int) -> bool:
    return n <= THIN and 4 * n <= a


def _linear(Y, w, b=None):
    """``Y (S, K, M, a) @ w (S, a, n)`` for every coefficient (one batched product); ``b`` added to coefficient 0."""
    S, K, M, a = Y.shape
    n = w.shape[-1]
    Yf = Y.view(S, K * M, a)
    if _thin(a, n):
        H = torch.empty((S, K * M, n), dtype=Y.dtype, device=Y.device)
        for j in range(n):
            torch.bmm(Yf, w[:, :, j:j + 1], out=H[:, :, j:j + 1])
        H = H.view(S, K, M, n)
    else:
        H = torch.bmm(Yf, w).view(S, K, M, n)
    if b is not None:
        H[:, 0] += b
    return H


def _linear_backward(G, Y, w, gw, gb):
    """Grad of :func:`_linear` w.r.t. ``Y`` (returned); those of ``w`` and ``b`` are added to ``gw``, ``gb``."""
    S, K, M, n = G.shape
    a = Y.shape[-1]
    Gf = G.reshape(S, K * M, n)
    if _thin(a, n):      # thin outputs: (G^T Y)^T is several times faster than Y^T G on these shapes
        gw.add_(torch.bmm(Gf.transpose(1, 2), Y.view(S, K * M, a)).transpose(1, 2))
    else:
        gw.baddbmm_(Y.view(S, K * M, a).transpose(1, 2), Gf)
    gb += G[:, 0].sum(1, keepdim=True)
    # a wide product is padded to a multiple of 16 columns (zero weights): MKL is ~1.5x faster on such widths
    # (the paper's 188 units: 3.8 ms instead of 5.9 ms per block); the pad is sliced off as a view
    wt = w.transpose(1, 2)
    if a > 64 and a % 16:
        wt = torch.nn.functional.pad(wt, (0, -a % 16))
    return torch.bmm(Gf, wt)[..., :a].unflatten(1, (K, M))


CHUNK_BYTES = 4 << 20
"""Working-set target of one chunk of points: a series buffer of the widest layer (about the L2/L3 cache)."""

MIN_CHUNK = 512
"""Fewest points per chunk (the Python overhead per chunk is fixed)."""


def chunk_points(order: int, n_nets: int, width: int, itemsize: int, n_points: int) -> int:
    """Points per chunk: the network is run on blocks of points whose series fit :data:`CHUNK_BYTES`.

    Points are independent, so the forward and the backward can each sweep
    block by block; every element-wise pass and matrix product then works on
    data that is still in cache (on the paper's network with 10000 points this
    cuts the element-wise time and speeds the matrix products). Never fewer
    than :data:`MIN_CHUNK` points per chunk.
    """
    per_point = (order + 1) * n_nets * width * itemsize
    c = max(MIN_CHUNK, CHUNK_BYTES // max(per_point, 1))
    return n_points if c >= n_points else int(c)


def tail_start(widths, order: int, n_nets: int, itemsize: int, n_points: int) -> int:
    """Index of the first tanh layer of the *narrow tail*: the layers run on all points at once.

    ``widths[l]`` is the width of tanh layer ``l + 1``. The tail is the longest
    suffix of layers (never the first, whose input series is sparse) whose
    series for all ``n_points`` fit :data:`CHUNK_BYTES`: there a block sweep
    would only multiply the fixed cost per operation (on the paper's network,
    the layers of 16, 8, 4 and 2 units). Returns ``len(widths) + 1`` when the
    tail is empty.
    """
    s = len(widths) + 1
    while s > 2 and (order + 1) * n_nets * widths[s - 2] * itemsize * n_points <= CHUNK_BYTES:
        s -= 1
    return s


def _propagate(X, ws, bs, K, saved, x1=None):
    """Push the pre-activation series ``X`` through ``tanh`` and ``ws[i]`` for every ``i``; save each ``Y, Z``.

    ``x1`` marks a sparse input series (first layer: only ``X[:, 0]`` stored, ``x_1 = x1``).
    """
    S, _, c, _ = X.shape
    for i in range(len(ws)):
        Y = torch.empty((S, K, c, X.shape[-1]), dtype=X.dtype, device=X.device)
        Z = torch.empty_like(Y)
        _tanh_forward(X, Y, Z, x1 if i == 0 else None)
        saved += [Y, Z]
        X = _linear(Y, ws[i], bs[i])
    return X


def _propagate_backward(G, ws, series, gws, gbs, x1=None):
    """Adjoint of :func:`_propagate`: accumulate the weight grads, return the grad of its input series."""
    for i in range(len(ws) - 1, -1, -1):
        Y, Z = series[2 * i:2 * i + 2]
        GY = _linear_backward(G, Y, ws[i], gws[i], gbs[i])
        G = _tanh_backward(GY, Z, x1 if i == 0 else None)
    return G


def _forward_chunk(x, ws, bs, time_col, K, saved):
    """Series ``(S, K, c, n)`` of the output of ``ws[-1]`` for the points ``x (S, c, n_in)``."""
    X = torch.baddbmm(bs[0], x, ws[0]).unsqueeze(1)          # only x_0 is stored for the first layer
    x1 = ws[0][:, time_col:time_col + 1, :]                   # (S, 1, a): the same for every point
    return _propagate(X, ws[1:], bs[1:], K, saved, x1)


def _backward_chunk(G, x, ws, series, time_col, gws, gbs):
    """Adjoint of :func:`_forward_chunk`: accumulate the weight grads, return the grad of ``x``'s pre-activation."""
    x1 = ws[0][:, time_col:time_col + 1, :]
    G = _propagate_backward(G, ws[1:], series, gws[1:], gbs[1:], x1)
    g0 = G[:, 0]                                                # (S, c, a): grad of the first pre-activation
    gws[0].baddbmm_(x.transpose(1, 2), g0)
    gws[0][:, time_col, :] += G[:, 1].sum(1)                    # x_1 = W[time_col] at every point
    gbs[0] += g0.sum(1, keepdim=True)
    return g0


class _TaylorMLP(torch.autograd.Function):
    """Taylor coefficients ``(S, q+1, M, n_out)`` of a tanh :class:`BatchedMLP` along one input column.

    The layers before the narrow tail (:func:`tail_start`) sweep blocks of
    points (:func:`chunk_points`); the tail runs on all points at once.
    """

    @staticmethod
    def forward(ctx, x, time_col, order, *params):
        ws, bs = params[0::2], params[1::2]
        K = order + 1
        S, M, _ = x.shape
        c = chunk_points(order, S, max(w.shape[-1] for w in ws), x.element_size(), M)
        bounds = [(i, min(i + c, M)) for i in range(0, M, c)]
        s = tail_start([w.shape[-1] for w in ws[:-1]], order, S, x.element_size(), M) if len(bounds) > 1 \
            else len(ws)
        saved = []
        if len(bounds) == 1:
            out = _forward_chunk(x, ws, bs, time_col, K, saved)
        else:
            head = torch.empty((S, K, M, ws[s - 1].shape[-1]), dtype=x.dtype, device=x.device)
            for i, j in bounds:
                head[:, :, i:j] = _forward_chunk(x[:, i:j], ws[:s], bs[:s], time_col, K, saved)
            out = _propagate(head, ws[s:], bs[s:], K, saved)
        ctx.time_col, ctx.n_params, ctx.bounds, ctx.tail = time_col, len(params), bounds, s
        ctx.save_for_backward(x, *params, *saved)
        return out

    @staticmethod
    @once_differentiable
    def backward(ctx, G):
        x, *rest = ctx.saved_tensors
        params, series = rest[:ctx.n_params], rest[ctx.n_params:]
        ws, s = params[0::2], ctx.tail
        gws = [torch.zeros_like(w) for w in ws]
        gbs = [torch.zeros_like(b) for b in params[1::2]]
        gx = torch.empty_like(x) if ctx.needs_input_grad[0] else None
        per = 2 * (s - 1)                                        # series saved per block of the head
        if s < len(ws):
            G = _propagate_backward(G, ws[s:], series[len(ctx.bounds) * per:], gws[s:], gbs[s:])
        for n, (i, j) in enumerate(ctx.bounds):
            g0 = _backward_chunk(G[:, :, i:j].contiguous(), x[:, i:j], ws[:s], series[n * per:(n + 1) * per],
                                 ctx.time_col, gws[:s], gbs[:s])
            if gx is not None:
                torch.bmm(g0, ws[0].transpose(1, 2), out=gx[:, i:j])
        grads = [g for wb in zip(gws, gbs) for g in wb]
        return (gx, None, None, *grads)


@register
class TaylorEngine(DerivativeEngine):
    """All time derivatives to order ``q`` in one Taylor-mode forward pass."""

    name = "taylor"

    def derivatives(self, net, x, time_col, order):
        if order == 0 or len(net.weights) == 1:
            if order == 0:
                return net(x).unsqueeze(0)
            w0, b0 = net.weights[0], net.biases[0]             # an affine map: x_1 = W[time_col], no more
            h = [torch.baddbmm(b0, x, w0), w0[:, time_col:time_col + 1, :].expand(x.shape[0], x.shape[1], -1)]
            h += [torch.zeros_like(h[0])] * (order - 1)
            return torch.stack(h)
        params = [p for wb in net.layers() for p in wb]
        h = _TaylorMLP.apply(x, time_col, order, *params).transpose(0, 1)
        fact = torch.tensor([math.factorial(k) for k in range(order + 1)], dtype=x.dtype, device=x.device)
        return h * fact.view(-1, 1, 1, 1)
