"""Taylor-mode (jet) forward propagation through Linear + tanh layers.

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
Derivatives of order ``k`` are ``k! * y_k``. The result is differentiable
with respect to the network weights by ordinary (reverse-mode) autograd.
"""
from __future__ import annotations

import math

import torch

from .base import DerivativeEngine, register


def tanh_series(x: list[torch.Tensor]) -> list[torch.Tensor]:
    """Normalised Taylor coefficients of ``tanh`` of a series ``x[0..q]``."""
    q = len(x) - 1
    y = [torch.tanh(x[0])]
    z = [1.0 - y[0] * y[0]]
    for k in range(1, q + 1):
        acc = x[1] * z[k - 1]
        for j in range(2, k + 1):
            acc = acc + j * x[j] * z[k - j]
        y.append(acc / k)
        if k < q:
            s = y[0] * y[k]
            for i in range(1, (k + 1) // 2):
                s = s + y[i] * y[k - i]
            s = 2.0 * s
            if k % 2 == 0:
                s = s + y[k // 2] * y[k // 2]
            z.append(-s)
    return y


@register
class TaylorEngine(DerivativeEngine):
    """All time derivatives to order ``q`` in one Taylor-mode forward pass."""

    name = "taylor"

    def derivatives(self, net, x, time_col, order):
        n_in = x.shape[-1]
        series = [x]
        if order >= 1:
            seed = torch.zeros(n_in, dtype=x.dtype, device=x.device)
            seed[time_col] = 1.0
            series.append(seed.expand_as(x))
        layers = net.layers()
        for li, (w, b) in enumerate(layers):
            if li == 0 and order >= 1:
                # the input series is x0 + h*e_time: coefficient 1 is one row of W, the same for every point
                h = [torch.baddbmm(b, x, w), w[:, time_col:time_col + 1, :].expand(-1, x.shape[1], -1)]
            else:
                h = [torch.baddbmm(b, series[0], w)] + [torch.bmm(s, w) for s in series[1:]]
            h += [torch.zeros_like(h[0])] * (order + 1 - len(h))
            series = tanh_series(h) if li < len(layers) - 1 else h
        return torch.stack([s * math.factorial(k) for k, s in enumerate(series)])
