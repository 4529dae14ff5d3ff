"""Measured data as the learning backend sees it: validated, segmented, padded.

Accepts any object with ``t``, ``inputs`` and ``outputs`` (mappings of name to
array) and optionally ``jump_times`` (mapping input -> list of times) and
``path`` — a :class:`rpinn.elimination.arr.DataSet` or a simulation result.

Segments: the seed paper's input is a step signal. Its derivative does not
exist at a jump and the outputs' higher derivatives jump there too, so no
smooth function of time fits them across a jump. We cut time at every input
jump — and at every jump of a measured output, such as a sensor on an unknown
piecewise-constant inflow — and fit one network per segment
(:mod:`rpinn.learning.network`); ARR residuals are then collocated only where
every derivative exists. Jump times come from the data set; if it has none
they are detected with :func:`rpinn.elimination.arr.detect_jumps` (a change
larger than 8 robust standard deviations of the sample-to-sample changes).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

from rpinn.elimination.arr import detect_jumps
from rpinn.elimination.arr import DataError

MIN_SEGMENT_POINTS = 16

MAX_FEATURES = 4
"""Most extrema (of any fitted signal) one network is asked to represent by default: a record with
more, e.g. eight periods of a forced oscillator, is cut into *windows* between input jumps (a small
tanh network of time fits two periods, not eight: the warm-up then stops at the signal's mean). The
state PINN uses this default; the R-PINN's ``FitConfig.max_features`` is 2 (one period): with 4 its
surrogates fitted long oscillations only to 2-25x their noise level after the warm-up and their
second derivatives 5-15 % off, and the forced Duffing oscillator's alpha and beta came out 19 / 16 %
off (seed 0); with 2, 2.0 / 1.6 % (docs/learning.md, "Where it fails")."""

MIN_WINDOW_POINTS = 4 * MIN_SEGMENT_POINTS
"""Fewest samples of a window."""


@dataclass
class Series:
    """Validated time series of named signals with segment boundaries."""

    t: np.ndarray
    signals: dict[str, np.ndarray]
    roles: dict[str, str]
    jumps: list[float] = field(default_factory=list)
    path: str | None = None
    warnings: list[str] = field(default_factory=list)
    #: boundaries inside smooth stretches (:func:`windows`): every signal is smooth across them
    windows: list[float] = field(default_factory=list)

    @property
    def boundaries(self) -> list[float]:
        """Segment boundaries: input jumps and windows, sorted."""
        return sorted(set(self.jumps) | set(self.windows))

    def smooth_boundary(self) -> list[bool]:
        """Per boundary: True for a window (smooth), False for a jump."""
        w = set(self.windows)
        return [b in w for b in self.boundaries]

    @property
    def n(self) -> int:
        return len(self.t)

    def segment_ids(self) -> np.ndarray:
        """Segment index of every sample (a boundary at ``tj`` starts a new segment at ``t >= tj``)."""
        return np.searchsorted(np.asarray(self.boundaries, float), self.t, side="right")

    def segments(self) -> list[np.ndarray]:
        ids = self.segment_ids()
        return [np.flatnonzero(ids == s) for s in range(len(self.boundaries) + 1)]


def _column(arr: Any, name: str, n: int, path: str | None) -> np.ndarray:
    try:
        a = np.asarray(arr, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"column {name!r} is not numeric", file=path, where=f"column {name}",
                        fix="provide one number per sample") from None
    if a.ndim != 1 or len(a) != n:
        raise DataError(f"column {name!r} has shape {a.shape}, expected ({n},) like t", file=path,
                        where=f"column {name}", fix="give every signal one value per time sample")
    bad = np.flatnonzero(~np.isfinite(a))
    if len(bad):
        raise DataError(f"column {name!r} has {len(bad)} non-finite values (first at row {bad[0]})", file=path,
                        where=f"column {name}", fix="remove or interpolate NaN/inf samples")
    return a


def _segment_jumps(t, signals, roles, given) -> list[float]:
    """Segment boundaries: every jump of an input, and every jump of a measured output.

    Input jumps come from the data set's ``jump_times`` when it has them, else from
    :func:`~rpinn.elimination.arr.detect_jumps`. A measured output can jump too (a sensor on an
    unknown piecewise-constant signal, e.g. an unmeasured inflow with a flow meter): its jumps are
    detected the same way (or taken from ``jump_times``). An output jump closer than
    ``MIN_SEGMENT_POINTS`` samples to the record's ends or to a kept jump is dropped — a fast but
    continuous transient right after an input step, or at the start of the record, is not a new
    segment — while input jumps are always kept (and too-close ones are reported by the caller).
    """
    def found(name):
        if given is not None and name in given:
            return [float(x) for x in given[name]]
        return detect_jumps(t, signals[name])

    inside = lambda j: t[0] < j <= t[-1]
    kept = sorted({round(j, 12) for n in signals if roles.get(n) == "input" for j in found(n) if inside(j)})
    candidates = sorted({round(j, 12) for n in signals if roles.get(n) == "output" for j in found(n)
                         if inside(j) and (given is not None and n in given or _sharp(t, signals[n], j))})
    if candidates:
        pos = lambda j: int(np.searchsorted(t, j))          # first sample of the new segment (as segment_ids)
        marks = [0, len(t)] + [pos(j) for j in kept]
        for j in candidates:
            k = pos(j)
            if min(abs(k - m) for m in marks) >= MIN_SEGMENT_POINTS:
                kept.append(j)
                marks.append(k)
        kept.sort()
    return kept


def extrema(x: np.ndarray, *, rel: float = 0.05, span: float | None = None) -> list[int]:
    """Indices of the turning points of ``x`` that reverse by more than ``rel * span`` (``span``:
    the range of ``x`` unless given, e.g. the whole record's), by a zig-zag filter on bin means
    of about ``len(x)/400`` samples, robust to noise."""
    x = np.asarray(x, float)
    span = (float(np.ptp(x)) if x.size else 0.0) if span is None else float(span)
    if x.size < 3 or span == 0.0:
        return []
    width = max(1, x.size // 400)
    nb = x.size // width
    means = x[:nb * width].reshape(nb, width).mean(1)
    h = rel * span
    out, direction, ext, k_ext = [], 0, means[0], 0
    lo = hi = means[0]
    for k, v in enumerate(means[1:], 1):
        if direction == 0:                     # the start is a boundary, not a turning point
            lo, hi = min(lo, v), max(hi, v)
            if v > lo + h:
                direction, ext, k_ext = 1, v, k
            elif v < hi - h:
                direction, ext, k_ext = -1, v, k
        elif direction > 0:
            if v > ext:
                ext, k_ext = v, k
            elif v < ext - h:
                out.append(k_ext * width + width // 2)
                direction, ext, k_ext = -1, v, k
        else:
            if v < ext:
                ext, k_ext = v, k
            elif v > ext + h:
                out.append(k_ext * width + width // 2)
                direction, ext, k_ext = 1, v, k
    return out


def windows(t: np.ndarray, signals: dict[str, np.ndarray], boundaries: list[float], *,
            max_features: int = MAX_FEATURES) -> list[float]:
    """Times at which to cut the stretches between ``boundaries`` so that no piece holds more than
    ``max_features`` extrema of any signal (pieces of at least :data:`MIN_WINDOW_POINTS` samples).

    The cuts fall midway between consecutive extrema, so a piece starts and ends on a flank.
    """
    edges = [0] + [int(np.searchsorted(t, b)) for b in boundaries] + [len(t)]
    cuts: list[float] = []
    for a, b in zip(edges[:-1], edges[1:]):
        if b - a < 2 * MIN_WINDOW_POINTS:
            continue
        found = [extrema(x[a:b], span=np.ptp(x)) for x in signals.values()]   # reversals of the record's scale
        ext = sorted({a + i for e in found for i in e})
        per = max((len(e) for e in found), default=0)
        pieces = -(-per // max_features) if per else 1
        if pieces <= 1:
            continue
        pieces = min(pieces, (b - a) // MIN_WINDOW_POINTS)
        last = a
        for k in range(1, pieces):
            i = ext[min(len(ext) - 1, (k * len(ext)) // pieces)]
            j = ext[max(0, (k * len(ext)) // pieces - 1)]
            cut = (i + j) // 2
            if cut - last >= MIN_WINDOW_POINTS and b - cut >= MIN_WINDOW_POINTS:
                cuts.append(float(t[cut]))
                last = cut
    return cuts


def noise_level(x: np.ndarray, pieces: Iterable[np.ndarray] | None = None, *, order: int = 4) -> float:
    """Standard deviation of white measurement noise on a densely sampled smooth signal ``x``,
    from its ``order``-th differences inside each of ``pieces`` (index arrays, e.g. the segments;
    default the whole record), never across a jump.

    The ``k``-th difference of white noise of deviation ``sigma`` has variance ``C(2k, k) sigma^2``
    (70 sigma^2 for ``k = 4``), that of a smooth signal ``O(dt^(2k))``; the deviation is taken
    robustly (1.4826 x the median absolute deviation), so a few steps and outliers do not count.
    The learning backend compares the surrogate's misfit with it (``outcome.surrogate_misfit``).
    Returns 0.0 with fewer than ``order + 2`` samples in every piece.

    References
    ----------
    Rice, J. (1984). Bandwidth choice for nonparametric regression. Ann. Statist. 12(4), 1215-1230
    (difference-based variance estimators).
    """
    x = np.asarray(x, float)
    pieces = [np.arange(x.size)] if pieces is None else list(pieces)
    d = np.concatenate([np.diff(x[idx], n=order) for idx in pieces if len(idx) >= order + 2] or [np.zeros(0)])
    if d.size == 0:
        return 0.0
    mad = float(np.median(np.abs(d - np.median(d))))
    return 1.4826 * mad / math.sqrt(math.comb(2 * order, order))


def _sharp(t, x, tj, *, reach: int = 3, share: float = 0.8) -> bool:
    """Whether the change of ``x`` at ``tj`` is a step (one increment carries at least ``share`` of the
    change over ``reach`` samples on either side) rather than the steep flank of a fast but
    continuous transient (a relaxation oscillator's upstroke spans several samples)."""
    k = int(np.searchsorted(t, tj))
    if k <= 0 or k >= len(x):
        return False
    lo, hi = max(0, k - 1 - reach), min(len(x) - 1, k + reach)
    total = abs(float(x[hi]) - float(x[lo]))
    return total > 0 and abs(float(x[k]) - float(x[k - 1])) >= share * total


def from_data(data: Any, names: Iterable[str], *, roles: dict[str, str], segment: bool = True,
              min_points: int = 10, max_features: int | None = MAX_FEATURES) -> Series:
    """Validate ``data`` and keep the signals ``names``.

    Raises
    ------
    DataError
        Missing column, wrong length, non-finite values, time not increasing,
        too few samples. A segment between jumps too short to fit is merged with its
        neighbour (``Series.warnings`` says so).
    """
    path = getattr(data, "path", None)
    path = str(path) if path is not None else None
    if not all(hasattr(data, a) for a in ("t", "inputs", "outputs")):
        raise DataError(f"{type(data).__name__} is not a data set (needs t, inputs, outputs)", file=path,
                        fix="load it with rpinn.elimination.arr.load_data or simulate the model")
    t = np.asarray(data.t, dtype=float)
    if t.ndim != 1:
        raise DataError("time column is not one-dimensional", file=path, where="column t", fix="one time per row")
    if len(t) < min_points:
        raise DataError(f"only {len(t)} samples; at least {min_points} are needed", file=path,
                        fix="provide a longer record")
    t = _column(t, "t", len(t), path)
    if np.any(np.diff(t) <= 0):
        row = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise DataError(f"time is not strictly increasing (row {row})", file=path, where="column t",
                        fix="sort the rows by time and drop duplicates")
    pool = {**{k: ("input", v) for k, v in dict(data.inputs).items()},
            **{k: ("output", v) for k, v in dict(data.outputs).items()}}
    signals = {}
    for name in names:
        if name not in pool:
            raise DataError(f"signal {name!r} is missing from the data", file=path, where=f"column {name}",
                            fix=f"add a column {name!r} (the data has: {', '.join(sorted(pool)) or 'none'})")
        signals[name] = _column(pool[name][1], name, len(t), path)
    jumps: list[float] = []
    if segment:
        jumps = _segment_jumps(t, signals, roles, getattr(data, "jump_times", None))
    series = Series(t=t, signals=signals, roles={n: roles[n] for n in signals}, jumps=jumps, path=path)
    while series.jumps:            # a segment too short to fit is merged into its neighbour, with a warning
        short = [s for s, idx in enumerate(series.segments()) if len(idx) < MIN_SEGMENT_POINTS]
        if not short:
            break
        s = short[0]
        drop = s - 1 if s > 0 else 0                     # the boundary at its start (the first: at its end)
        lo = series.jumps[s - 1] if s else t[0]
        n = len(series.segments()[s])
        series.warnings.append(f"segment {s} (from t={lo:g}) between jumps has only {n} samples "
                               f"(fewer than {MIN_SEGMENT_POINTS}): merged with its neighbour across the "
                               f"jump at t={series.jumps[drop]:g}")
        series.jumps = series.jumps[:drop] + series.jumps[drop + 1:]
    if segment and max_features:
        series.windows = windows(t, signals, series.jumps, max_features=max_features)
    return series
