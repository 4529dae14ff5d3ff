"""Nested ``torch.autograd.grad``: the textbook way of PINN derivatives."""
from __future__ import annotations

import torch

from .base import DerivativeEngine, register


@register
class AutogradEngine(DerivativeEngine):
    """``q`` nested reverse-mode passes per network output (``create_graph=True``)."""

    name = "autograd"

    def derivatives(self, net, x, time_col, order):
        tau = x[..., time_col:time_col + 1].detach().requires_grad_(True)
        xin = torch.cat([x[..., :time_col], tau, x[..., time_col + 1:]], dim=-1)
        y = net(xin)
        out = [y]
        if order >= 1:
            cols = []
            for o in range(y.shape[-1]):
                g = y[..., o]
                ds = []
                for _ in range(order):
                    g = torch.autograd.grad(g.sum(), tau, create_graph=True)[0][..., 0]
                    ds.append(g)
                cols.append(torch.stack(ds))
            out_d = torch.stack(cols, dim=-1)
            return torch.cat([y.unsqueeze(0), out_d], dim=0)
        return y.unsqueeze(0)
