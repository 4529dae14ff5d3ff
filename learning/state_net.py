"""The state PINN's networks: one MLP per segment with one output per model unknown.

The state PINN approximates every unknown ``x_u`` (states and algebraic variables) on every
segment ``s`` between input jumps by a tanh MLP of local time ``tau ∈ [-1, 1]``; the ``S``
networks (``U`` outputs each) are one :class:`~rpinn.learning.network.BatchedMLP`. We measured
the alternative, a separate network per unknown (``U * S`` networks with one output, which
would let the initialisation fit one unknown without touching the others): with 2x24 hidden
units on the friction drive (6 unknowns, 10000 samples) derivatives plus backward took 0.087 s
against 0.015 s for the shared form, 6x slower, so the initialisation instead keeps every
unknown fitted so far in each later regression.

Each unknown has its own standardisation ``x = mean + std * exp(log_scale) * net``: ``mean``
and ``std`` come from the values it is initialised to, and ``log_scale`` (learned only for the
unknowns that no pointwise solve reaches, whose magnitude is not known in advance) stays 0
otherwise.
"""
from __future__ import annotations

import torch
from torch import nn

from .network import BatchedMLP


class UnknownNets(nn.Module):
    """``U`` unknowns on ``S`` segments.

    Parameters
    ----------
    names : list of str
        The unknowns, in the model's order.
    centres, halves : tensor ``(S,)``
        Each segment's time centre and half-length (seconds).
    hidden : sequence of int
    """

    def __init__(self, names, centres, halves, hidden, *, dtype, generator=None):
        super().__init__()
        self.names = list(names)
        U, S = len(self.names), len(centres)
        self.U, self.S = U, S
        self.register_buffer("mean", torch.zeros(U, dtype=dtype))
        self.register_buffer("std", torch.ones(U, dtype=dtype))
        self.register_buffer("centres", torch.as_tensor(centres, dtype=dtype))
        self.register_buffer("halves", torch.as_tensor(halves, dtype=dtype))
        self.register_buffer("learn_scale", torch.zeros(U, dtype=torch.bool))
        self.log_scale = nn.Parameter(torch.zeros(U, dtype=dtype))
        self.net = BatchedMLP(1, hidden, U, S, dtype=dtype, generator=generator)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def set_standardisation(self, name: str, mean: float, std: float, segment_means: torch.Tensor) -> None:
        """Set the unknown's ``mean``/``std`` and start each segment's output at ``segment_means`` (physical)."""
        j = self.index(name)
        with torch.no_grad():
            self.mean[j], self.std[j] = float(mean), float(std)
            b = self.net.biases[-1]                                              # (S, 1, U)
            b[:, 0, j] = (segment_means.to(b.dtype) - mean) / std

    def _tau(self, t: torch.Tensor) -> torch.Tensor:
        return ((t - self.centres[:, None]) / self.halves[:, None]).unsqueeze(-1)  # (S, B, 1)

    def factor(self) -> torch.Tensor:
        return self.std * torch.where(self.learn_scale, torch.exp(self.log_scale), torch.ones_like(self.log_scale))

    def standardised(self, t: torch.Tensor) -> torch.Tensor:
        """Raw network outputs ``(S, B, U)`` (``(x - mean) / std`` for an unknown with a fixed scale)."""
        return self.net(self._tau(t))

    def jets(self, t: torch.Tensor, order: int, engine) -> torch.Tensor:
        """Physical values and time derivatives ``(order+1, S, B, U)``."""
        d = engine.derivatives(self.net, self._tau(t), 0, order)                # (K+1, S, B, U)
        k = torch.arange(order + 1, dtype=d.dtype, device=d.device)
        tscale = self.halves[None, :] ** (-k[:, None])                          # (K+1, S)
        out = d * tscale[:, :, None, None] * self.factor()
        out[0] = out[0] + self.mean
        return out
