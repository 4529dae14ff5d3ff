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

from .network import SignalSurrogate


class UnknownNets(SignalSurrogate):
    """``U`` unknowns on ``S`` segments: a :class:`SignalSurrogate` with a standardisation per unknown.

    Parameters
    ----------
    names : list of str
        The unknowns, in the model's order.
    centres, halves : tensor ``(S,)``
        Each segment's time centre and half-length (seconds).
    hidden : sequence of int
    """

    def __init__(self, names, centres, halves, hidden, *, dtype, generator=None):
        U = len(names)
        super().__init__(names, torch.zeros(U, dtype=dtype), torch.ones(U, dtype=dtype), centres, halves, hidden,
                         dtype=dtype, generator=generator)
        self.U, self.S = U, len(centres)
        self.register_buffer("learn_scale", torch.zeros(U, dtype=torch.bool))
        self.log_scale = nn.Parameter(torch.zeros(U, dtype=dtype))

    def index(self, name: str) -> int:
        return self.names.index(name)

    def set_standardisation(self, name: str, mean: float, std: float, segment_means: torch.Tensor) -> None:
        """Set the unknown's ``mean``/``std`` and start each segment's output at ``segment_means`` (physical)."""
        j = self.index(name)
        with torch.no_grad():
            self.mean[j], self.std[j] = float(mean), float(std)
            b = self.net.biases[-1]                                              # (S, 1, U)
            b[:, 0, j] = (segment_means.to(b.dtype) - mean) / std

    def scale(self) -> torch.Tensor:
        """``std * exp(log_scale)`` for the unknowns with a learned scale, ``std`` for the others."""
        return self.std * torch.where(self.learn_scale, torch.exp(self.log_scale), torch.ones_like(self.log_scale))

    def standardised(self, t: torch.Tensor) -> torch.Tensor:
        """Raw network outputs ``(S, B, U)`` (``(x - mean) / std`` for an unknown with a fixed scale)."""
        return self(t)
