"""Joining the networks of neighbouring segments where the signals are continuous.

One network per segment (:mod:`rpinn.learning.network`) lets every segment
start afresh, but across an input jump the states do not jump: the measured
outputs and as many of their derivatives as :func:`~rpinn.elimination.structural.continuity.continuous_orders`
counts are continuous. :class:`Joins` adds the mismatch of those derivatives
between the end of segment ``s`` and the start of segment ``s+1`` (both
networks evaluated at the midpoint between the last sample before the jump and
the first after it) as a loss term, each derivative divided by its RMS size on
the warm-up fit.

A boundary between two *windows* (a cut inside a smooth stretch of a long record,
:func:`~rpinn.learning.series.windows`) joins every fitted signal's value and
derivatives up to the ARRs' order: nothing jumps there.
"""
from __future__ import annotations

import torch


class Joins:
    """Continuity residuals at the segment boundaries.

    Parameters
    ----------
    layout : Layout
    fitted : list of str
        The network outputs, in order.
    counts : dict
        Signal -> number of continuous derivatives to match (orders ``0..count-1``) at an input jump.
    smooth : list of bool, optional
        Per boundary, whether it is a window (smooth) boundary; there ``smooth_counts`` apply.
    smooth_counts : dict, optional
        Signal -> number of derivatives to match at a window boundary.
    """

    def __init__(self, layout, fitted, counts, smooth=None, smooth_counts=None):
        nb = layout.S - 1
        smooth = list(smooth) if smooth is not None else [False] * nb
        smooth_counts = smooth_counts or {}
        per = [smooth_counts if sm else counts for sm in smooth]       # per boundary: signal -> count
        top = {}
        for c in per:
            for n, k in c.items():
                if n in fitted and int(k) > 0:
                    top[n] = max(top.get(n, 0), int(k))
        self.counts = top
        #: (signal, order) -> (boundaries,) bool: where that derivative is matched
        self.masks = {(n, k): torch.tensor([int(c.get(n, 0)) > k for c in per], device=layout.device)
                      for n, c_top in top.items() for k in range(c_top)}
        self.index = {n: fitted.index(n) for n in self.counts}
        self.active = bool(self.counts) and layout.S > 1
        self.scales: dict = {}
        if not self.active:
            return
        lay = layout
        last = torch.stack([lay.t[s, int(lay.lengths[s]) - 1] for s in range(lay.S - 1)])
        first = lay.t[1:, 0]
        mid = 0.5 * (last + first)
        # row s: [start of segment s, end of segment s] (the outer ends are unused: the centre stands in)
        self.t = torch.stack([torch.cat([lay.centres[:1], mid]), torch.cat([mid, lay.centres[-1:]])], dim=1)
        self.order = max(self.counts.values()) - 1

    def set_scales(self, jets, weights) -> None:
        """RMS size of every matched derivative on the given jets (``weights`` sum to 1)."""
        with torch.no_grad():
            self.scales = {(n, k): float(torch.sqrt((jets[n][k] ** 2 * weights).sum())) or 1.0
                           for n, c in self.counts.items() for k in range(c)}

    def loss(self, net, engine) -> torch.Tensor | None:
        """Mean squared scaled mismatch over boundaries, summed over the matched derivatives."""
        if not self.active:
            return None
        d = net.jets(self.t, None, self.order, engine)              # (order+1, S, 2, n_out)
        total = d.new_zeros(())
        for n, c in self.counts.items():
            j = self.index[n]
            for k in range(c):
                m = self.masks[(n, k)]
                r = (d[k, :-1, 1, j] - d[k, 1:, 0, j])[m] / self.scales[(n, k)]
                total = total + (r * r).sum() / m.numel()
        return total
