"""Padded tensor layout of segmented data, mini-batch sampling and sample weights.

Segment ``s`` holds ``n_s`` samples stored at positions ``0..n_s-1`` of row
``s`` of ``(S, M)`` tensors (``M = max n_s``; the rest is padding). Losses are
weighted sums ``sum w * e^2`` with weights that make a full batch an ordinary
mean over the real samples and a mini-batch (the same number of random samples
from every segment) an unbiased estimate of it.

The networks are evaluated on a :class:`Batch`: ``R`` rows of ``L`` points,
every row belonging to one segment (its network). A mini-batch has one row per
segment. The full batch is *packed* (:meth:`Layout.packed`): segments of
unequal length would leave ``S M - N`` padded points, evaluated for nothing
(49 % more points than samples on the friction drive's eight segments), so each
segment's samples fill ``ceil(n_s / L)`` rows of a common length ``L`` chosen
to leave the fewest spare slots; spare slots repeat the segment's last sample
with weight 0, and extra points (e.g. the jump conditions' points at the
segment ends) can ride in them.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from .series import Series


ROW_COST = 64
"""The fixed cost of one more row of a packed batch, in points: on the friction drive's eight segments
(10000 samples, 2x24 networks, order 2) a forward and backward Taylor pass cost about ``a (1 + 55 / L)`` per
slot for rows of ``L`` points (measured for ``L`` from 83 to 1861)."""

MAX_ROWS = 64
"""Most rows one segment is cut into by :meth:`Layout.packed` (at the default cost, rows of a few hundred
points are the cheapest: far fewer rows than this)."""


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

    def batch(self, idx: torch.Tensor, wd: torch.Tensor, wc: torch.Tensor) -> "Batch":
        """The :class:`Batch` of positions ``idx`` ``(S, B)`` (row ``s`` of segment ``s``), e.g. of :meth:`sample`."""
        flat = idx + (torch.arange(self.S, device=self.device) * self.M)[:, None]
        return Batch(self, None, flat, wd, wc)

    def packed(self, extra: torch.Tensor | None = None, row_cost: float = ROW_COST) -> "Batch":
        """The full batch in rows of one length ``L`` (module docstring), with ``extra`` ``(S, E)`` times
        evaluated by each segment's network (``E`` spare slots of its last row; ``Batch.extra`` finds them).

        ``L`` minimises the estimated cost ``R (L + row_cost)`` of ``R = sum ceil((n_s + E) / L)`` rows
        (:data:`ROW_COST`; the longest rows on a tie). For given row counts ``r_s`` the shortest rows are
        ``L = max ceil((n_s + E) / r_s)``, so the candidates are the ``ceil((n_s + E) / r)`` for ``r`` up to
        :data:`MAX_ROWS` rows per segment.
        """
        E = 0 if extra is None else int(extra.shape[1])
        need = np.asarray([int(n) + E for n in self.lengths.tolist()])
        Ls = np.unique(-(-need[:, None] // np.arange(1, MAX_ROWS + 1)))
        cost = (-(-need[:, None] // Ls)).sum(0) * (Ls + row_cost)
        L = int(Ls[len(Ls) - 1 - int(np.argmin(cost[::-1]))])
        rows, flat, t_extra = [], [], []
        for s, n in enumerate(self.lengths.tolist()):
            r = math.ceil((n + E) / L)
            pos = np.minimum(np.arange(r * L), n - 1)                  # spare slots: the last sample again
            rows += [s] * r
            flat.append(s * self.M + pos)
        flat = torch.as_tensor(np.concatenate(flat).reshape(-1, L), device=self.device)
        rows = torch.as_tensor(rows, device=self.device)
        spare = torch.ones(flat.shape, dtype=torch.bool, device=self.device)
        start = 0
        for s, n in enumerate(self.lengths.tolist()):
            spare.view(-1)[start:start + n] = False
            start += math.ceil((n + E) / L) * L
        wd = torch.where(spare, 0.0, self.w_data.reshape(-1)[flat])
        wc = torch.where(spare, 0.0, self.w_colloc.reshape(-1)[flat])
        b = Batch(self, rows, flat, wd, wc)
        b.real = ~spare
        if E:
            # extra point e of segment s: slot n_s + e of the segment's slots (always spare: n_s + E <= r L)
            firsts, start = [], 0
            for s, n in enumerate(self.lengths.tolist()):
                firsts.append(start + n)
                start += math.ceil((n + E) / L) * L
            b.extra = torch.as_tensor(firsts, device=self.device)[:, None] + torch.arange(E, device=self.device)
            tt = b.t.reshape(-1).clone()
            tt[b.extra.reshape(-1)] = extra.reshape(-1).to(tt.dtype)
            b.t = tt.view(flat.shape)
        return b

    def to_numpy(self, x: torch.Tensor) -> np.ndarray:
        """``(S, M, ...)`` back to the original sample order ``(N, ...)``."""
        out = np.empty((self.series.n,) + tuple(x.shape[2:]))
        xn = x.detach().cpu().numpy()
        for s, idx in enumerate(self.segments):
            out[idx] = xn[s, :len(idx)]
        return out



class Batch:
    """Points where the networks are evaluated: ``R`` rows of ``L`` positions of a :class:`Layout`.

    Attributes
    ----------
    rows : ``(R,)`` segment (network) of every row, or None when row ``s`` is segment ``s``
    flat : ``(R, L)`` index into the layout's ``(S, M)`` tensors flattened
    t : ``(R, L)`` times; wd, wc : ``(R, L)`` data and collocation weights (0 on spare slots)
    real : ``(R, L)`` bool, the slots that hold a sample (None: all of them)
    extra : ``(S, E)`` flat slot index of the extra points of every segment (None: none)
    """

    def __init__(self, layout: Layout, rows, flat, wd, wc):
        self.layout, self.rows, self.flat, self.wd, self.wc = layout, rows, flat, wd, wc
        self.t = self.take(layout.t)
        self.real = None
        self.extra = None

    @property
    def colloc(self) -> torch.Tensor:
        """``(R, L)`` bool: the slots that hold a collocation sample (in the order of ``layout.colloc``)."""
        c = self.take(self.layout.colloc)
        return c if self.real is None else c & self.real

    def take(self, x: torch.Tensor) -> torch.Tensor:
        """``(S, M, ...)`` tensor at the batch's positions, ``(R, L, ...)``."""
        return x.reshape(-1, *x.shape[2:])[self.flat]

    def at_extra(self, x: torch.Tensor) -> torch.Tensor:
        """The extra points of ``x`` ``(..., R, L, n)``: ``(..., S, E, n)``."""
        lead = x.shape[:-3]
        return x.reshape(*lead, -1, x.shape[-1])[..., self.extra, :]
