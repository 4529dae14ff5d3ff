"""Padded tensor layout of segmented data, mini-batch sampling and sample weights.

Segment ``s`` holds ``n_s`` samples stored at positions ``0..n_s-1`` of row
``s`` of ``(S, M)`` tensors (``M = max n_s``; the rest is padding). Losses are
weighted sums ``sum w * e^2`` with weights that make a full batch an ordinary
mean over the real samples and a mini-batch (the same number of random samples
from every segment) an unbiased estimate of it.
"""
from __future__ import annotations

import numpy as np
import torch

from .series import Series


class Layout:
    """Tensors of one :class:`Series` on a device.

    Attributes
    ----------
    t : ``(S, M)`` times; ``values[name]``: ``(S, M)`` raw signal values;
    lengths : ``(S,)`` samples per segment; valid : ``(S, M)`` bool;
    colloc : ``(S, M)`` bool, samples where residuals are collocated.
    """

    def __init__(self, series: Series, *, dtype, device, jump_margin: float = 0.0):
        segs = series.segments()
        S, M = len(segs), max(len(i) for i in segs)
        t = np.zeros((S, M))
        valid = np.zeros((S, M), bool)
        for s, idx in enumerate(segs):
            t[s, :len(idx)] = series.t[idx]
            t[s, len(idx):] = series.t[idx[-1]]
            valid[s, :len(idx)] = True
        colloc = valid.copy()
        if jump_margin > 0:
            for j in series.jumps:
                colloc &= ~((t >= j) & (t < j + jump_margin))
        self.series = series
        self.segments = segs
        self.S, self.M = S, M
        self.dtype, self.device = dtype, device
        self.t = torch.as_tensor(t, dtype=dtype, device=device)
        self.valid = torch.as_tensor(valid, device=device)
        self.colloc = torch.as_tensor(colloc & valid, device=device)
        self.lengths = torch.as_tensor([len(i) for i in segs], device=device)
        self.values = {}
        for name, v in series.signals.items():
            a = np.zeros((S, M))
            for s, idx in enumerate(segs):
                a[s, :len(idx)] = v[idx]
                a[s, len(idx):] = v[idx[-1]]
            self.values[name] = torch.as_tensor(a, dtype=dtype, device=device)
        n_valid = float(valid.sum())
        n_col = float(max((colloc & valid).sum(), 1))
        self.w_data = self.valid.to(dtype) / n_valid
        self.w_colloc = self.colloc.to(dtype) / n_col
        self.centres = torch.as_tensor([0.5 * (series.t[i[0]] + series.t[i[-1]]) for i in segs], dtype=dtype,
                                       device=device)
        self.halves = torch.as_tensor([max(0.5 * (series.t[i[-1]] - series.t[i[0]]), 1e-12) for i in segs],
                                      dtype=dtype, device=device)

    def stacked(self, names) -> torch.Tensor:
        """``(S, M, len(names))`` raw values."""
        return torch.stack([self.values[n] for n in names], dim=-1)

    def segment_means(self, names) -> torch.Tensor:
        """``(S, len(names))`` per-segment means of raw values."""
        v = self.stacked(names)
        w = self.valid.to(v.dtype).unsqueeze(-1)
        return (v * w).sum(1) / w.sum(1)

    def sample(self, batch: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Random indices ``(S, B)`` (``B = ceil(batch / S)``) and weights for data and collocation."""
        B = max(1, -(-batch // self.S))
        u = torch.rand(self.S, B, generator=generator, dtype=torch.float64).to(self.device)
        idx = torch.minimum((u * self.lengths[:, None]).long(), self.lengths[:, None] - 1)
        factor = (self.lengths[:, None].to(self.dtype) / B)
        wd = self.w_data.gather(1, idx) * factor
        wc = self.w_colloc.gather(1, idx) * factor
        return idx, wd, wc

    def full(self):
        """All positions with their weights (padding has weight 0)."""
        idx = torch.arange(self.M, device=self.device).expand(self.S, self.M)
        return idx, self.w_data, self.w_colloc

    def take(self, x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
        """Gather ``(S, M, ...)`` tensor at ``idx`` ``(S, B)``."""
        if x.dim() == 2:
            return x.gather(1, idx)
        return x.gather(1, idx.unsqueeze(-1).expand(-1, -1, x.shape[-1]))

    def to_numpy(self, x: torch.Tensor) -> np.ndarray:
        """``(S, M, ...)`` back to the original sample order ``(N, ...)``."""
        out = np.empty((self.series.n,) + tuple(x.shape[2:]))
        xn = x.detach().cpu().numpy()
        for s, idx in enumerate(self.segments):
            out[idx] = xn[s, :len(idx)]
        return out
