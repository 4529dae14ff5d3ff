"""Out of core: one record evaluated chunk by chunk, identical to evaluating it whole.

A record larger than memory (a Parquet file, read by row batches) or any record split into
blocks is evaluated block by block, each block extended by a *halo* of neighbouring samples
on both sides (the ``map_overlap`` pattern): the derivative estimates of a sample depend only
on the window around it, so the estimates of a block's own samples are those of the whole
record, and the halo (including the extended block's own edge masks) is cut away. What
depends on the whole record is computed first, in a streaming pass, and pinned:

- the input jump times (the record's sidecar, the caller's, or the record's own ``jump_times``);
- the differentiator's record-dependent settings (``Differentiator.for_record`` on the time
  column, memory-mapped from a spill file so that only the few samples it reads are loaded);
- the noise level of each signal (exact medians of its third differences, streamed; the same
  formula as :func:`kernels.noise_level` on a uniform grid);
- the floor of the normalisation (exact median of the residual scale over the valid samples).

Exact medians are order statistics found by histogram refinement over values spilled to a
temporary folder (never all in memory). Only local differentiators (``savgol``) and uniform
grids are supported; anything else is a :class:`DataError` naming the in-memory path.

:func:`evaluate_chunked` returns the whole :class:`Residuals` (for tests and moderate records);
:func:`diagnose_chunked` streams detection too and keeps only the report (for records larger
than memory). numpy (+ pyarrow for Parquet, imported lazily) only.
"""
from __future__ import annotations

import copy
import json
import math
import tempfile
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from ..arr import DataError
from . import kernels as K
from .isolation import FaultSignature, isolate
from .residuals import ResidualGenerator, Residuals
from .thresholds import Alarm, Calibration

#: Samples per block when reading a Parquet record.
CHUNK = 1 << 18
_BINS = 1 << 16
_COLLECT = 1 << 21
_MAD = 1.482602218505602


# -- sources: consecutive blocks of one record ---------------------------------------------------

class ChunkSource:
    """Consecutive blocks ``(t, {signal: values})`` of one record, readable several times.

    Build with :meth:`parquet` (a file read by row batches) or :meth:`split` (a record in memory,
    e.g. to check that chunked and whole evaluation agree).
    """

    def __init__(self, n: int, blocks, path: str | None, jump_times: list[float] | None):
        self.n, self._blocks, self.path, self.jump_times = int(n), blocks, path, jump_times

    def blocks(self) -> Iterator[tuple[np.ndarray, dict[str, np.ndarray]]]:
        return self._blocks()

    @classmethod
    def parquet(cls, path: str, names, chunk: int = CHUNK) -> "ChunkSource":
        import pyarrow.parquet as pq
        try:
            meta = pq.ParquetFile(path).metadata
        except FileNotFoundError:
            raise DataError("file not found", file=path, fix="check the path") from None
        except Exception as exc:  # noqa: BLE001 (pyarrow's errors)
            raise DataError(f"cannot read the Parquet file ({exc})", file=path, fix="write it with pyarrow") from None
        header = [meta.schema.column(i).name for i in range(meta.num_columns)]
        tname = next((c for c in ("t", "time") if c in header), None)
        missing = [s for s in names if s not in header]
        if tname is None or missing:
            raise DataError(f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing or ['t'])}",
                            file=path, fix=f"the ARRs need columns t, {', '.join(names)}; found {', '.join(header)}")
        jumps = None
        side = Path(path + ".json")
        if side.exists():
            try:
                jt = json.loads(side.read_text()).get("jump_times")
            except (OSError, ValueError, AttributeError):
                jt = None
            if isinstance(jt, Mapping):
                jumps = sorted({float(x) for times in jt.values() for x in times})

        def blocks():
            # pre_buffer=False: with Arrow's read-ahead cache every batch read stays allocated until the
            # file is closed (+14 MB a 2^20-row batch of 4 columns: 10^8 samples would need ~1.4 GB)
            for batch in pq.ParquetFile(path, pre_buffer=False).iter_batches(batch_size=chunk,
                                                                             columns=[tname, *names]):
                cols = {c: batch.column(c).to_numpy().astype(np.float64) for c in [tname, *names]}
                yield cols.pop(tname), cols
        return cls(meta.num_rows, blocks, path, jumps)

    @classmethod
    def split(cls, generator: ResidualGenerator, record: Any, parts: int = 10) -> "ChunkSource":
        t, cols, jumps, path = generator.read(record)
        edges = np.linspace(0, len(t), parts + 1).astype(int)

        def blocks():
            for a, b in zip(edges[:-1], edges[1:]):
                yield t[a:b], {k: v[a:b] for k, v in cols.items()}
        return cls(len(t), blocks, path, None if jumps is None else sorted(float(x) for x in jumps))


def with_halo(blocks, halo: int):
    """``(start, stop, t_ext, cols_ext, offset)`` per block: the block ``[start, stop)`` extended by
    up to ``halo`` samples each side; its own samples are ``ext[offset:offset + stop - start]``."""
    buf_t, buf, b0, pending, pos = np.empty(0), None, 0, [], 0

    def emit(s, e):
        lo, hi = max(s - halo, b0), min(e + halo, b0 + len(buf_t))
        return s, e, buf_t[lo - b0:hi - b0], {k: v[lo - b0:hi - b0] for k, v in buf.items()}, s - lo

    for t, cols in blocks:
        if len(t) == 0:
            continue
        buf_t = np.concatenate([buf_t, t])
        buf = {k: np.concatenate([buf[k], v]) for k, v in cols.items()} if buf is not None else dict(cols)
        pending.append((pos, pos + len(t)))
        pos += len(t)
        while pending and pending[0][1] + halo <= b0 + len(buf_t):
            yield emit(*pending.pop(0))
            keep = (pending[0][0] if pending else pos) - halo
            if keep > b0:
                buf_t, buf = buf_t[keep - b0:], {k: v[keep - b0:] for k, v in buf.items()}
                b0 = keep
    while pending:
        yield emit(*pending.pop(0))


# -- spills and exact order statistics -----------------------------------------------------------

class Spill:
    """float64 values appended to a file in a temporary folder, read back block by block."""

    def __init__(self, folder: str, name: str, dtype=np.float64):
        self.path, self.dtype, self.n = str(Path(folder) / f"{name}.bin"), np.dtype(dtype), 0
        self.lo, self.hi = math.inf, -math.inf
        self._fh = open(self.path, "wb")

    def append(self, x: np.ndarray) -> None:
        x = np.ascontiguousarray(x, dtype=self.dtype)
        if x.size:
            self._fh.write(x.tobytes())
            self.n += x.size
            if self.dtype.kind == "f":
                self.lo, self.hi = min(self.lo, float(np.min(x))), max(self.hi, float(np.max(x)))

    def close(self) -> "Spill":
        self._fh.close()
        return self

    def blocks(self, size: int = CHUNK) -> Iterator[np.ndarray]:
        with open(self.path, "rb") as fh:
            while True:
                x = np.fromfile(fh, dtype=self.dtype, count=size)
                if not x.size:
                    return
                yield x

    def memmap(self) -> np.ndarray:
        return np.memmap(self.path, dtype=self.dtype, mode="r", shape=(self.n,))


def _bins(x: np.ndarray, lo: float, scale: float) -> np.ndarray:
    """Bin of each value of ``x`` (all in ``[lo, hi]``): ``floor((x - lo) * scale)``, capped. Rounded
    subtraction and multiplication by ``scale > 0`` are monotone, so every bin holds a contiguous
    range of values and the counts below a bin are exact."""
    return np.minimum(((x - lo) * scale).astype(np.int64), _BINS - 1)


def _distinct(spill: Spill, lo: float, hi: float, below: int, ks) -> dict[int, float]:
    """Order statistics ``ks`` among the distinct values of ``[lo, hi]`` (few: the range is a handful of floats)."""
    vals, counts = np.unique(np.concatenate([x[(x >= lo) & (x <= hi)] for x in spill.blocks()]), return_counts=True)
    cum = below + np.cumsum(counts)
    return {k: float(vals[int(np.searchsorted(cum, k, side="right"))]) for k in ks}


def order_statistics(spill: Spill, ks) -> dict[int, float]:
    """The ``k``-th smallest values (0-based) of a spill for every ``k`` in ``ks``, exactly.

    Histogram refinement: one pass counts the values of the current range ``[lo, hi]`` in
    :data:`_BINS` equal bins (found by arithmetic, not search), a second pass collects the values of
    the bin holding ``k`` (when at most :data:`_COLLECT`; sorted, indexed) or that bin's least and
    largest value, the range of the next round. Order statistics in one bin share the passes.
    """
    out: dict[int, float] = {}
    rounds = [(spill.lo, spill.hi, 0, sorted(set(int(k) for k in ks)))]
    while rounds:
        lo, hi, below, group = rounds.pop()
        if lo == hi:
            out.update(dict.fromkeys(group, lo))
            continue
        scale = _BINS / (hi - lo)
        if not math.isfinite(scale) or scale == 0:  # a range of a few adjacent floats, or an overflow
            out.update(_distinct(spill, lo, hi, below, group))
            continue
        counts = np.zeros(_BINS, dtype=np.int64)
        for x in spill.blocks():
            sel = x[(x >= lo) & (x <= hi)]
            counts += np.bincount(_bins(sel, lo, scale), minlength=_BINS)
        cum = below + np.cumsum(counts)
        wanted: dict[int, list[int]] = {}
        for k in group:
            wanted.setdefault(int(np.searchsorted(cum, k, side="right")), []).append(k)
        got = {b: [] for b in wanted}
        span = {b: [math.inf, -math.inf] for b in wanted}
        for x in spill.blocks():
            sel = x[(x >= lo) & (x <= hi)]
            idx = _bins(sel, lo, scale)
            for b in wanted:
                v = sel[idx == b]
                if not v.size:
                    continue
                if counts[b] <= _COLLECT:
                    got[b].append(v)
                else:
                    span[b] = [min(span[b][0], float(v.min())), max(span[b][1], float(v.max()))]
        for b, ks_b in wanted.items():
            start = int(cum[b] - counts[b])
            if counts[b] <= _COLLECT:
                v = np.sort(np.concatenate(got[b]))
                out.update({k: float(v[k - start]) for k in ks_b})
            elif span[b] == [lo, hi]:  # no narrower (only where hi - lo overflows): count distinct values
                out.update(_distinct(spill, lo, hi, start, ks_b))
            else:
                rounds.append((span[b][0], span[b][1], start, ks_b))
    return out


def kth(spill: Spill, k: int) -> float:
    """The ``k``-th smallest value (0-based) of a spill, exactly (:func:`order_statistics`)."""
    return order_statistics(spill, [k])[k]


def median(spill: Spill) -> float:
    """``np.median`` of the spilled values, exactly."""
    if spill.n == 0:
        return math.nan
    a, b = (spill.n - 1) // 2, spill.n // 2
    v = order_statistics(spill, [a, b])
    return float(np.median(np.array([v[a]] if a == b else [v[a], v[b]])))


def _deviations(spill: Spill, centre: float, folder: str, name: str) -> Spill:
    out = Spill(folder, name)
    for x in spill.blocks():
        out.append(np.abs(x - centre))
    return out.close()


# -- the whole-record quantities ------------------------------------------------------------------

def _prepare(generator: ResidualGenerator, source: ChunkSource, folder: str, jump_times=None):
    """Stream the record once: checks, the time column spilled, the noise level of every signal."""
    names = sorted(generator.orders)
    t_spill = Spill(folder, "t")
    third = {x: Spill(folder, f"d3_{x}") for x in names}
    peak = dict.fromkeys(names, 0.0)
    dmin, dmax, last = math.inf, -math.inf, None
    for s, e, t, cols, a in with_halo(source.blocks(), 3):
        core = t[a:a + e - s]
        if not np.all(np.isfinite(core)):
            raise DataError("time column has non-finite values", file=source.path, where="column t",
                            fix="remove NaN/inf rows")
        d = np.diff(t[a:])[: e - s] if len(t) > a + 1 else np.empty(0)
        if d.size:
            if np.any(d <= 0):
                i = s + int(np.flatnonzero(d <= 0)[0])
                raise DataError(f"time is not strictly increasing at row {i + 2}", file=source.path,
                                where="column t", fix="sort the rows by time and drop duplicated time stamps")
            dmin, dmax = min(dmin, float(d.min())), max(dmax, float(d.max()))
        t_spill.append(core)
        for x in names:
            v = cols[x]
            if not np.all(np.isfinite(v[a:a + e - s])):
                raise DataError(f"column {x!r} has a non-finite value", file=source.path, where=f"column {x}",
                                fix="remove or interpolate NaN/inf samples")
            peak[x] = max(peak[x], float(np.max(np.abs(v[a:a + e - s]))))
            third[x].append(np.diff(v[a:], 3)[: max(0, min(e, source.n - 3) - s)])
        last = core[-1]
    t_spill.close()
    n = source.n
    t0 = float(t_spill.memmap()[0])
    h = (float(last) - t0) / (n - 1)
    if not max(dmax - h, h - dmin) <= K.UNIFORM_RTOL * abs(h):
        raise DataError("out-of-core evaluation needs a uniformly sampled record", file=source.path,
                        fix="resample it, or evaluate it in memory (rpinn residuals on a CSV/NPZ record)")
    noise = {}
    for x in names:
        third[x].close()
        if n < 5:
            sigma = 0.0
        else:
            med = median(third[x])
            sigma = float(_MAD * median(_deviations(third[x], med, folder, f"ad_{x}")) / np.sqrt(20.0))
        floor = K.NOISE_FLOOR * (peak[x] if peak[x] > 0 else 1.0)
        noise[x] = (sigma, False) if sigma >= floor else (floor, True)
    if jump_times is not None:
        jumps, where = sorted(float(j) for j in jump_times), "given"
    elif source.jump_times is not None:
        jumps, where = source.jump_times, "data"
    elif not generator.inputs:
        jumps, where = [], "none"
    else:
        raise DataError("the input jump times of an out-of-core record are not known", file=source.path,
                        fix="write them in the record's sidecar <file>.json ('jump_times'), or pass jump_times")
    return t_spill, noise, jumps, where


def _pinned(generator: ResidualGenerator, t: np.ndarray, jumps) -> tuple[ResidualGenerator, int]:
    """A copy of ``generator`` with every record-dependent setting fixed for this record, and the halo."""
    pinned = copy.copy(generator)
    groups, halo = [], 0
    for d, names, orders in generator.groups:
        fixed = d.for_record(t, jumps) if hasattr(d, "for_record") else d
        w = fixed.describe().get("window")
        if fixed.name != "savgol" or w is None:
            raise DataError(f"out-of-core evaluation needs a local differentiator with a fixed window "
                            f"(got {fixed.describe()})", fix="use --differentiator savgol, or evaluate in memory")
        probe = np.arange(12 * w, dtype=float)
        ok = np.flatnonzero(fixed.valid(probe, [], orders))
        head, tail = (int(ok[0]), int(len(probe) - 1 - ok[-1])) if ok.size else (len(probe), len(probe))
        halo = max(halo, head, tail, w)
        groups.append((fixed, names, orders))
    pinned.groups = groups
    return pinned, halo + 2


def _chunks(generator, source, folder, jump_times=None):
    """Prepare, then yield ``(start, stop, Residuals of the block)`` and finally the context."""
    t_spill, noise, jumps, where = _prepare(generator, source, folder, jump_times)
    pinned, halo = _pinned(generator, t_spill.memmap(), jumps)
    sorted_jumps = np.asarray(jumps, dtype=float)
    for s, e, t, cols, a in with_halo(source.blocks(), halo):
        # the jumps near the block (its own length on either side: far beyond the halo, which already
        # covers every window and mask reaching its own samples); a long record has thousands
        span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
        lo, hi = np.searchsorted(sorted_jumps, [t[0] - span, t[-1] + span], side="left")
        near = [float(j) for j in sorted_jumps[lo:hi + 1] if t[0] - span <= j <= t[-1] + span]
        res = pinned.evaluate({"t": t, "signals": cols, "jump_times": near}, noise_levels=noise)
        sl = slice(a, a + e - s)
        yield s, e, Residuals(t=t[sl], values={k: v[sl] for k, v in res.values.items()},
                              valid={k: v[sl] for k, v in res.valid.items()}, jump_times=jumps, jump_source=where,
                              differentiator=res.differentiator,
                              scale=None if res.scale is None else {k: np.broadcast_to(v, t.shape)[sl]
                                                                    for k, v in res.scale.items()},
                              noise=res.noise, noise_floored=res.noise_floored)


def evaluate_chunked(generator: ResidualGenerator, source: ChunkSource | Any, *, parts: int = 10,
                     jump_times=None) -> Residuals:
    """The residuals of a record evaluated block by block (``source`` a :class:`ChunkSource`, or a
    record split in ``parts``), assembled: equal to ``generator.evaluate(record)``."""
    if not isinstance(source, ChunkSource):
        source = ChunkSource.split(generator, source, parts)
    pieces = []
    with tempfile.TemporaryDirectory(prefix="rpinn-chunks-") as folder:
        for _s, _e, res in _chunks(generator, source, folder, jump_times):
            pieces.append(res)
    first = pieces[0]
    cat = lambda get: {k: np.concatenate([get(p)[k] for p in pieces]) for k in first.names}  # noqa: E731
    return Residuals(t=np.concatenate([p.t for p in pieces]), values=cat(lambda p: p.values),
                     valid=cat(lambda p: p.valid), jump_times=first.jump_times, jump_source=first.jump_source,
                     differentiator=first.differentiator, scale=None if first.scale is None else cat(lambda p: p.scale),
                     noise=first.noise, noise_floored=first.noise_floored)


def _reacting(folder, names, alarms, floors, spills, t_all, calibration) -> list[str]:
    """:func:`~rpinn.elimination.fdi.isolation.reacting` on the spilled residuals: exact medians of
    ``|z|`` after the first alarm (one more pass per non-alarmed ARR, only when some ARR alarmed)."""
    from .isolation import REACT_MIN_SAMPLES, REACT_RATIO

    firsts = [a.first_alarm for a in alarms.values() if a.first_alarm is not None]
    if not firsts:
        return []
    t0, out = min(firsts), []
    for i, k in enumerate(names):
        base = calibration.thresholds[k].scale / 1.482602218505602
        if alarms[k].alarm or not base > 0:
            continue
        sp, floor = spills[k], floors.get(k)
        after = Spill(folder, f"react_{i}")
        streams = zip(t_all.blocks(), sp["r"].blocks(),
                      sp["scale"].blocks() if floor is not None else iter(lambda: None, 0), sp["valid"].blocks())
        for t, r, sc, v in streams:
            z = r if floor is None else r / np.maximum(np.where(np.isfinite(sc), sc, floor), floor)
            sel = v.astype(bool) & (t >= t0)
            after.append(np.abs(z[sel]))
        after.close()
        if after.n >= REACT_MIN_SAMPLES and median(after) > REACT_RATIO * base:
            out.append(k)
    return out


def diagnose_chunked(generator: ResidualGenerator, source: ChunkSource | str, calibration: Calibration, *,
                     after: float | None = None, jump_times=None, chunk: int = CHUNK):
    """:func:`~rpinn.elimination.fdi.report.diagnose` of a record larger than memory, against ready
    thresholds (``calibration``: :func:`calibrate_generator` on a fault-free record). Residuals are
    spilled to a temporary folder, never held whole; the report keeps no residual arrays."""
    from .report import FdiReport
    if isinstance(source, (str, Path)):
        source = ChunkSource.parquet(str(source), sorted(set(generator.orders) | set(generator.inputs)), chunk)
    names = generator.names
    with tempfile.TemporaryDirectory(prefix="rpinn-chunks-") as folder:
        spills = {k: {p: Spill(folder, f"{p}_{i}", np.uint8 if p == "valid" else np.float64)
                      for p in ("r", "scale", "valid", "ok")} for i, k in enumerate(names)}
        t_all = Spill(folder, "t_main")
        head = None
        for _s, _e, res in _chunks(generator, source, folder, jump_times):
            head = head or res
            t_all.append(res.t)
            for k in names:
                sp = spills[k]
                sp["r"].append(res.values[k])
                sp["valid"].append(res.valid[k])
                if res.scale is not None:
                    sc = res.scale[k]
                    sp["scale"].append(sc)
                    sp["ok"].append(sc[res.valid[k] & np.isfinite(sc)])
        for sp in [t_all, *(s for d in spills.values() for s in d.values())]:
            sp.close()
        if head.normalised != calibration.normalised:
            raise DataError("the calibration and the residuals differ in normalisation", where="calibration",
                            fix="calibrate and evaluate with the same ResidualGenerator settings")
        alarms, floors = {}, {}
        for k in names:
            if k not in calibration.thresholds:
                raise DataError(f"no threshold for {k}", where="calibration",
                                fix="calibrate with the same ARRs as you evaluate")
            sp = spills[k]
            floor = None
            if head.normalised:
                med = median(sp["ok"]) if sp["ok"].n else 0.0
                floor = 0.25 * med if med > 0 else 1.0
            floors[k] = floor
            thr, persist = calibration.thresholds[k].record_wide, calibration.persistence
            first, peak, run, n_valid = None, -math.inf, 0, 0
            streams = zip(t_all.blocks(), sp["r"].blocks(),
                          sp["scale"].blocks() if floor is not None else iter(lambda: None, 0), sp["valid"].blocks())
            for t, r, sc, v in streams:
                v = v.astype(bool)
                z = r if floor is None else r / np.maximum(np.where(np.isfinite(sc), sc, floor), floor)
                n_valid += int(np.count_nonzero(v))
                sel = v if after is None else v & (t > after)
                if np.any(sel):
                    peak = max(peak, float(np.max(np.abs(z[sel]))))
                over = (np.abs(z) > thr) & sel
                if first is None:
                    idx = np.arange(len(over))
                    last_false = np.maximum.accumulate(np.where(~over, idx, -1))
                    runs = np.where(last_false < 0, run + idx + 1, idx - last_false)
                    hits = np.flatnonzero(runs >= max(persist, 1))
                    if hits.size:
                        first = float(t[hits[0]])
                    run = int(runs[-1]) if over[-1] else 0
            alarms[k] = Alarm(arr=k, alarm=first is not None, first_alarm=first, threshold=thr,
                              peak_ratio=peak / thr if peak > -math.inf else 0.0,
                              masked_fraction=float(1.0 - n_valid / source.n))
        react = _reacting(folder, names, alarms, floors, spills, t_all, calibration)
    sig = FaultSignature.from_bundle(generator.bundle, names)
    diag = isolate({k: v.alarm for k, v in alarms.items()}, sig, react)
    summary = Residuals(t=np.empty(0), values={}, valid={}, jump_times=head.jump_times, jump_source=head.jump_source,
                        differentiator=head.differentiator, scale=None, noise=head.noise,
                        noise_floored=head.noise_floored)
    return FdiReport(alarms=alarms, diagnosis=diag, calibration=calibration, signature=sig, residuals=summary,
                     parameters=dict(generator.parameters), checked_after=after)


__all__ = ["CHUNK", "ChunkSource", "with_halo", "Spill", "order_statistics", "kth", "median", "evaluate_chunked", "diagnose_chunked"]
