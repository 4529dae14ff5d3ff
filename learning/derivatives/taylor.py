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


def tanh_series(x: list) -> list[torch.Tensor]:
    """Normalised Taylor coefficients of ``tanh`` of a series ``x[0..q]``.

    ``x[k]`` may be ``None`` for a coefficient known to be zero (skipped). Products are fused
    (``torch.addcmul``) to keep the number of temporaries low.
    """
    q = len(x) - 1
    y0 = torch.tanh(x[0])
    y = [y0]
    z = [1.0 - y0 * y0]
    for k in range(1, q + 1):
        acc = None
        for j in range(1, k + 1):
            if x[j] is None:
                continue
            acc = x[j] * z[k - j] * (j / k) if acc is None else torch.addcmul(acc, x[j], z[k - j], value=j / k)
        y.append(acc if acc is not None else torch.zeros_like(y0))
        if k < q:
            # z_k = -sum_{i=0}^{k} y_i y_{k-i}, using the symmetry of the sum
            s = y[0] * y[k] * -2.0
            for i in range(1, (k + 1) // 2):
                s = torch.addcmul(s, y[i], y[k - i], value=-2.0)
            if k % 2 == 0:
                s = torch.addcmul(s, y[k // 2], y[k // 2], value=-1.0)
            z.append(s)
    return y


@register
class TaylorEngine(DerivativeEngine):
    """All time derivatives to order ``q`` in one Taylor-mode forward pass."""

    name = "taylor"

    def derivatives(self, net, x, time_col, order):
        layers = net.layers()
        S, M, _ = x.shape
        w0, b0 = layers[0]
        h0 = torch.baddbmm(b0, x, w0)
        if order == 0:
            h = h0.unsqueeze(0)
        else:
            # the input series is x + h*e_time: coefficient 1 is one row of W, the same for every point
            h1 = w0[:, time_col:time_col + 1, :].expand(S, M, -1)
            h = [h0, h1] + [None] * (order - 1)          # higher input coefficients are exactly zero
        for li in range(1, len(layers)):
            series = tanh_series(h if isinstance(h, list) else list(h.unbind(0)))
            w, b = layers[li]
            # one batched matmul for all coefficients: (q+1, S, M, a) @ (S, a, b)
            h = torch.matmul(torch.stack(series), w)
            h[0] += b          # bias on the value only (in place)
        if isinstance(h, list):                            # a network without hidden layers
            h = torch.stack([c if c is not None else torch.zeros_like(h[0]) for c in h])
        fact = torch.tensor([math.factorial(k) for k in range(order + 1)], dtype=x.dtype, device=x.device)
        return h * fact.view(-1, 1, 1, 1)
