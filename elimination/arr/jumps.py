"""THE jump detector: times at which a sampled, piecewise-constant (or piecewise-smooth) input steps.

One definition for every consumer (data loading, learning segments, FDI masks);
numpy only.
"""
from __future__ import annotations

import numpy as np

MAD_TO_SIGMA = 1.482602218505602   # 1 / Phi^-1(3/4): the MAD of a normal sample times this is its sigma


def detect_jumps(t, u, *, factor: float = 8.0) -> list[float]:
    """Times at which a (possibly noisy) sampled signal jumps.

    A jump is a sample-to-sample change that departs from the typical change
    (the median increment, so a ramp is not a jump) by more than ``factor``
    robust standard deviations of the increments (median absolute deviation
    scaled by :data:`MAD_TO_SIGMA`). A run of consecutive large changes counts
    once, at its largest change. The returned time is that of the first sample
    carrying the new value, the simulator's convention. Smooth signals give no
    jumps; on a noise-free piecewise-constant signal every nonzero increment is
    a jump.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(11) / 10
    >>> u = t + np.where(t >= 0.3, 1.0, 0.0) + np.where(t >= 0.7, 1.0, 0.0)   # a ramp with two steps
    >>> detect_jumps(t, u)
    [0.3, 0.7]
    """
    t = np.asarray(t, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    if u.size < 3:
        return []
    d = np.diff(u)
    dev = np.abs(d - np.median(d))
    sigma = MAD_TO_SIGMA * float(np.median(dev))
    floor = 1e-9 * max(1.0, float(np.max(np.abs(u))))
    big = np.flatnonzero(dev > max(factor * sigma, floor))
    out: list[float] = []
    start = 0
    while start < big.size:
        stop = start
        while stop + 1 < big.size and big[stop + 1] == big[stop] + 1:
            stop += 1
        run = big[start:stop + 1]
        k = int(run[np.argmax(dev[run])])
        out.append(float(t[k + 1]))
        start = stop + 1
    return out


__all__ = ["detect_jumps", "MAD_TO_SIGMA"]
