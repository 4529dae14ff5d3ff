"""Networks: a stack of independent tanh MLPs evaluated in one batched pass.

``S`` networks with identical architecture but separate weights are stored as
tensors ``W_l`` of shape ``(S, n_in, n_out)``; evaluating all of them on
``(S, M, n_in)`` inputs is one ``baddbmm`` per layer. ``S = 1`` is an ordinary
MLP (the paper's); ``S > 1`` gives one network per segment between input jumps.

:class:`SignalSurrogate` wraps the MLP with the normalisations: local time
``tau = (t - centre_s) / half_s`` in ``[-1, 1]`` on each segment, standardised
signals ``y = mean + std * net``, and returns physical-time derivatives.
"""
from __future__ import annotations

import math
from typing import Sequence

import torch
from torch import nn

from .derivatives.taylor import tanh_into

PAPER_HIDDEN = (188, 144, 64, 32, 16, 8, 4, 2)
"""The seed paper's architecture (Sec. IV): 8 tanh hidden layers."""

DEFAULT_HIDDEN = (24, 24)
"""Our default per segment: small, since each segment's signal is smooth (2x24 beat 3x32 on the friction drive)."""


class BatchedMLP(nn.Module):
    """``S`` tanh MLPs ``n_in -> hidden... -> n_out`` (linear output layer), Xavier-initialised.

    Parameters
    ----------
    n_in, n_out : int
    hidden : sequence of int
    n_nets : int
        Number ``S`` of independent networks.
    generator : torch.Generator
        Seeded generator for the initial weights (determinism).
    """

    def __init__(self, n_in: int, hidden: Sequence[int], n_out: int, n_nets: int = 1, *,
                 dtype=torch.float64, generator: torch.Generator | None = None):
        super().__init__()
        sizes = [n_in, *hidden, n_out]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for a, b in zip(sizes[:-1], sizes[1:]):
            bound = math.sqrt(6.0 / (a + b))
            w = (torch.rand(n_nets, a, b, generator=generator, dtype=torch.float64) * 2 - 1) * bound
            self.weights.append(nn.Parameter(w.to(dtype)))
            self.biases.append(nn.Parameter(torch.zeros(n_nets, 1, b, dtype=dtype)))
        self.n_in, self.n_out, self.n_nets, self.hidden = n_in, n_out, n_nets, tuple(hidden)

    def layers(self):
        return list(zip(self.weights, self.biases))

    def rows(self, rows: torch.Tensor | None):
        """The networks ``rows`` ``(R,)`` as a stack of ``R`` (``self`` when None): row ``r`` is network
        ``rows[r]``, its weights gathered (differentiably) so that one batched pass evaluates segments cut into
        several rows (:meth:`~rpinn.learning.layout.Layout.packed`)."""
        return self if rows is None else _Rows(self, rows)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        layers = self.layers()
        for i, (w, b) in enumerate(layers):
            x = torch.baddbmm(b, x, w)
            if i < len(layers) - 1:
                x = _Tanh.apply(x)
        return x


class _Rows:
    """A :class:`BatchedMLP` seen through a row -> network index (what the derivative engines read)."""

    def __init__(self, net: BatchedMLP, rows: torch.Tensor):
        self.weights = [w.index_select(0, rows) for w in net.weights]
        self.biases = [b.index_select(0, rows) for b in net.biases]
        self.n_in, self.n_out, self.n_nets, self.hidden = net.n_in, net.n_out, int(rows.shape[0]), net.hidden

    def layers(self):
        return list(zip(self.weights, self.biases))

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        return BatchedMLP.forward(self, x)


class _Tanh(torch.autograd.Function):
    """``tanh`` as ``2 sigmoid(2x) - 1`` (several times faster than ``torch.tanh`` on CPU, within a few ulp;
    the Taylor engine evaluates it the same way), backward ``g (1 - y^2)`` from the saved output."""

    @staticmethod
    def forward(ctx, x):
        y = torch.empty_like(x)
        tanh_into(x, y)
        ctx.save_for_backward(y)
        return y

    @staticmethod
    def backward(ctx, g):
        (y,) = ctx.saved_tensors
        return g * (1.0 - y * y)


class SignalSurrogate(nn.Module):
    """Smooth surrogate of named signals on segments of time, with their derivatives.

    Parameters
    ----------
    names : list of str
        Signals approximated (network outputs, in this order).
    mean, std : tensor ``(n_out,)``
        Standardisation of the signals.
    centres, halves : tensor ``(S,)``
        Each segment's time centre and half-length (seconds).
    hidden : sequence of int
    n_cov : int
        Extra network inputs held constant in time (the paper's ``z = [u; t]``
        uses the measured inputs here); 0 for time-only networks.
    """

    def __init__(self, names, mean, std, centres, halves, hidden, *, n_cov: int = 0,
                 dtype=torch.float64, generator=None):
        super().__init__()
        self.names = list(names)
        self.register_buffer("mean", torch.as_tensor(mean, dtype=dtype))
        self.register_buffer("std", torch.as_tensor(std, dtype=dtype))
        self.register_buffer("centres", torch.as_tensor(centres, dtype=dtype))
        self.register_buffer("halves", torch.as_tensor(halves, dtype=dtype))
        self.n_cov = n_cov
        self.net = BatchedMLP(n_cov + 1, hidden, len(self.names), len(centres), dtype=dtype, generator=generator)

    def scale(self) -> torch.Tensor:
        """Physical units per network output unit, ``(n_out,)`` (the standard deviations here)."""
        return self.std

    def init_output_bias(self, seg_means: torch.Tensor) -> None:
        """Start each segment's output at its mean (standardised), shape ``(S, n_out)``."""
        with torch.no_grad():
            self.net.biases[-1].copy_(seg_means.unsqueeze(1).to(self.net.biases[-1].dtype))

    def inputs(self, t: torch.Tensor, cov: torch.Tensor | None = None, rows=None) -> torch.Tensor:
        c, h = (self.centres, self.halves) if rows is None else (self.centres[rows], self.halves[rows])
        tau = (t - c[:, None]) / h[:, None]
        parts = ([cov] if self.n_cov else []) + [tau.unsqueeze(-1)]
        return torch.cat(parts, dim=-1)

    def forward(self, t: torch.Tensor, cov: torch.Tensor | None = None, rows=None) -> torch.Tensor:
        """Standardised outputs ``(S, M, n_out)`` at times ``t`` ``(S, M)``; with ``rows`` ``(R,)``, ``t`` is
        ``(R, M)`` and row ``r`` is evaluated by network ``rows[r]`` (:meth:`BatchedMLP.rows`)."""
        return self.net.rows(rows)(self.inputs(t, cov, rows))

    def jets(self, t, cov, order: int, engine, rows=None) -> torch.Tensor:
        """Physical signals and derivatives ``(order+1, S, M, n_out)`` (``rows`` as in :meth:`forward`)."""
        d = engine.derivatives(self.net.rows(rows), self.inputs(t, cov, rows), self.n_cov, order)
        k = torch.arange(order + 1, dtype=d.dtype, device=d.device)
        halves = self.halves if rows is None else self.halves[rows]
        tscale = halves[None, :] ** (-k[:, None])                 # (K+1, S)
        out = d * tscale[:, :, None, None] * self.scale()
        out[0] = out[0] + self.mean
        return out
