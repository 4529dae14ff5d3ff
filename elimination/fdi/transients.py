"""Transient zones: where the window's smoothing bias inflates the statistic, a shorter window decides.

A Savitzky-Golay window long enough to average the noise away cannot follow a transient faster
than itself (the CSTR's thermal runaway: 45 K in 50 samples under an 801-sample window). There
the normalised residual holds the smoothing bias, hundreds of noise standard deviations, and a
record-wide threshold calibrated on such records is charged to every sample
(docs/fdi.md, "Transient zones: the CSTR's runaway (issue 14)").

A transient zone of an ARR is where its residual at the record's window ``w`` differs from the
residual at the longer window ``2w + 1`` by more than :data:`ZONE_LEVEL` noise standard
deviations of the ``w`` residual (``|r_w - r_2w| / sigma_r``), dilated by half a window. Noise
and a persistent fault (an offset, a changed coefficient) change both residuals alike; the
smoothing bias, which grows with the window, does not. Zones are computed on every record the
same way, from that record alone: the calibration records and the record being diagnosed.

In a zone, alarms come from the residual at a *short* window ``ws`` instead (its own
normalisation and threshold): the bias falls like a power of the window, a fault's onset (a
sensor step, a kink) does not vanish. Outside the zones the ``w`` statistic keeps its
threshold, now calibrated on the samples outside the calibration records' zones. ``ws`` is the
longest halving of ``w`` whose statistic on the calibration records' zone samples stays below
:data:`SHORT_TARGET` (the smoothing bias gone), or the halving with the lowest threshold.

The zones are used for an ARR only when they pay: its threshold outside the zones is at most
``1 / GAIN`` of the record-wide one, and the zones cover at most :data:`MAX_ZONE` of the
calibration records' valid samples. Otherwise its threshold is the record-wide one, as without
this module. The report says, per ARR, how much of the record the zones desensitised (where the
short statistic, noisier for a persistent fault, replaced the long one).

Used by :func:`rpinn.elimination.fdi.report.diagnose` for Savitzky-Golay windows chosen from the
data (a ``--window`` given by the user is used as it is), with calibrations it makes itself from
fault-free records (``--calibrate``, the model's nominal records); not with ``--fault-free-until``,
the out-of-core path or the exported module (a record-wide threshold there).
"""
from __future__ import annotations

import copy
from typing import Any, Mapping, Sequence

import numpy as np

from . import kernels as K
from .residuals import ResidualGenerator, Residuals
from .thresholds import MIN_THRESHOLD, SUSPECT_RATIO, Calibration, Threshold

#: ``|r_w - r_2w| / sigma_r`` above this: the window's smoothing bias exceeds what noise explains.
ZONE_LEVEL = 6.0
#: The zones are used for an ARR only when its threshold outside them is at most 1/GAIN of the record-wide one.
GAIN = 4.0
#: ... and when they cover at most this fraction of the calibration records' valid samples.
MAX_ZONE = 0.5
#: The short window is halved until the 0.999-quantile of its statistic on the zone samples is at most this.
SHORT_TARGET = MIN_THRESHOLD
#: Fewest zone samples (pooled over the calibration records) to calibrate the short statistic on.
MIN_ZONE_SAMPLES = 50


def _group_generator(generator: ResidualGenerator, names: Sequence[str], window: int) -> ResidualGenerator | None:
    """A copy of ``generator`` evaluating only the ARRs ``names`` (one group) with a Savitzky-Golay window."""
    from .differentiators import SavitzkyGolay

    for d, group, orders in generator.groups:
        if set(names) <= set(group):
            break
    else:
        return None
    g = copy.copy(generator)
    new = SavitzkyGolay(int(window), d.degree, order=d.order)
    g.groups = [(new, list(names), orders)]
    g.arrs = [a for a in generator.arrs if a.name in names]
    return g


def auto_groups(generator: ResidualGenerator) -> list[tuple[int, int, list[str]]]:
    """``(window, degree, names)`` of every normalised Savitzky-Golay group whose window was chosen from the data."""
    if not generator.normalise:
        return []
    out = []
    for d, names, orders in generator.groups:
        if getattr(d, "auto", False) and getattr(d, "window", None) is not None:
            out.append((int(d.window), int(d.effective_degree(orders)), list(names)))
    return out


def _dilate(mask: np.ndarray, k: int) -> np.ndarray:
    if k <= 0 or not mask.any():
        return mask
    c = np.concatenate([[0], np.cumsum(mask, dtype=np.int64)])
    i = np.arange(len(mask))
    lo, hi = np.clip(i - k, 0, len(mask)), np.clip(i + k + 1, 0, len(mask))
    return (c[hi] - c[lo]) > 0


def zones(generator: ResidualGenerator, data: Any, res: Residuals, names: Sequence[str], window: int
          ) -> dict[str, np.ndarray] | None:
    """ARR name -> boolean mask of its transient zones on the record ``data`` (evaluated as ``res`` with
    ``window``), or None when the record is too short for the comparison window ``2 window + 1``."""
    long_w = 2 * int(window) + 1
    n = len(res.t)
    if n < 2 * long_w or res.scale is None:
        return None
    g = _group_generator(generator, names, long_w)
    if g is None:
        return None
    other = g.evaluate(data, jump_times=res.jump_times)
    # the comparison window's own masks are its jumps and its off-centre half-windows; its start mask
    # (two windows) would hide the zones of a start-up transient exactly where they are needed
    step = float(np.max(np.diff(res.t)))
    near = K.jump_mask(res.t, res.jump_times, (long_w // 2 + 1) * step) | K.edge_mask(n, long_w // 2)
    out = {}
    for name in names:
        ok = res.valid[name] & ~near & np.isfinite(other.values[name])
        with np.errstate(all="ignore"):
            d = np.abs(K.normalise(res.values[name] - other.values[name], res.scale[name], res.valid[name]))
        out[name] = _dilate(ok & (d > ZONE_LEVEL), int(window) // 2) & res.valid[name]
    return out


def short_statistic(generator: ResidualGenerator, data: Any, res: Residuals, names: Sequence[str], window: int
                    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``(statistic, valid)`` per ARR of ``names`` at the short ``window`` on ``data``."""
    g = _group_generator(generator, names, window)
    short = g.evaluate(data, jump_times=res.jump_times)
    return ({n: short.statistic(n) for n in names}, {n: short.valid[n] for n in names})


def _halvings(window: int, degree: int) -> list[int]:
    low = degree + 3 + degree % 2
    out, w = [], int(window)
    while True:
        w = max(low, (w // 2) | 1)
        if out and w == out[-1]:
            break
        out.append(w)
        if w == low:
            break
    return out


def calibrate_transients(generator: ResidualGenerator, cal: Calibration,
                         sources: Sequence[Sequence[tuple[Any, Residuals]]]) -> Calibration:
    """``cal`` with transient zones for the ARRs where they pay (see the module docstring).

    ``sources``: per calibration source (a fault-free record, the model's nominal records), its
    ``(record, residuals)`` pairs, the residuals evaluated with ``generator``. Each ARR's
    thresholds (outside the zones; the short statistic's in them) are the larger over the sources,
    like the record-wide ones.
    """
    if not cal.normalised or not sources:
        return cal
    q, margin = cal.quantile, cal.margin
    thresholds = dict(cal.thresholds)
    warnings = list(cal.warnings)
    for window, degree, names in auto_groups(generator):
        cands = [n for n in names if n in thresholds and thresholds[n].threshold >= GAIN * MIN_THRESHOLD]
        if not cands:
            continue
        masks = []   # per source, per record: {name: zone}
        for src in sources:
            per = []
            for data, res in src:
                z = zones(generator, data, res, cands, window)
                if z is None:
                    break
                per.append(z)
            else:
                masks.append(per)
                continue
            masks = None
            break
        if not masks:
            continue
        keep = {}
        for name in cands:
            outside, total, in_zone, n_valid = [], 0, 0, 0
            for src, per in zip(sources, masks):
                vals = np.concatenate([np.abs(res.statistic(name)[res.valid[name] & ~z[name]])
                                       for (_d, res), z in zip(src, per)])
                in_zone += sum(int(z[name].sum()) for z in per)
                n_valid += sum(int(res.valid[name].sum()) for _d, res in src)
                if len(vals) < MIN_ZONE_SAMPLES:
                    break
                outside.append(max(margin * float(np.quantile(vals, q)), MIN_THRESHOLD))
            else:
                thr_out = max(outside)
                if (in_zone >= MIN_ZONE_SAMPLES and in_zone <= MAX_ZONE * n_valid
                        and GAIN * thr_out <= thresholds[name].threshold):
                    keep[name] = (thr_out, in_zone / max(n_valid, 1))
        if not keep:
            continue
        chosen = sorted(keep)
        best = None
        for ws in _halvings(window, degree):
            per_src = []
            for src, per in zip(sources, masks):
                stats = [short_statistic(generator, data, res, chosen, ws) for data, res in src]
                per_src.append({n: np.concatenate([np.abs(s[n][v[n] & z[n]]) for (s, v), z in zip(stats, per)])
                                for n in chosen})
            qs = {n: max(float(np.quantile(p[n], q)) if len(p[n]) else np.inf for p in per_src) for n in chosen}
            if best is None or max(qs.values()) < max(best[1].values()):
                best = (ws, qs)
            if max(qs.values()) <= SHORT_TARGET:
                break
        ws, qs = best
        for name in chosen:
            if not np.isfinite(qs[name]):
                continue
            short_thr = max(margin * qs[name], MIN_THRESHOLD)
            old = thresholds[name]
            thr_out, frac = keep[name]
            if short_thr >= old.threshold:   # the short statistic is no better in the zones: nothing gained
                continue
            thresholds[name] = Threshold(
                arr=name, threshold=thr_out, quantile_value=thr_out / margin, scale=old.scale,
                n_samples=old.n_samples,
                transient={"window": int(window), "zone_window": 2 * int(window) + 1, "short_window": int(ws),
                           "short_threshold": short_thr, "record_threshold": old.threshold,
                           "calibration_zone_fraction": frac})
            # the warning that the calibration data lie far above noise was about the record-wide quantile,
            # which the zones explain; it stays when the samples outside them are far above noise too
            if thr_out / margin <= SUSPECT_RATIO * MIN_THRESHOLD:
                warnings = [w for w in warnings if not w.startswith(f"{name}: the calibration data reach")]
    if thresholds == cal.thresholds:
        return cal
    return Calibration(thresholds=thresholds, quantile=cal.quantile, margin=cal.margin, persistence=cal.persistence,
                       source=cal.source, normalised=cal.normalised, warnings=warnings)


def with_zones(generator: ResidualGenerator, res: Residuals, data: Any, cal: Calibration) -> Residuals:
    """``res`` with the transient zones and the short statistic of every ARR whose threshold has them."""
    plan: dict[tuple[int, int], list[str]] = {}
    for name in res.names:
        tr = getattr(cal.thresholds.get(name), "transient", None)
        if tr:
            plan.setdefault((int(tr["window"]), int(tr["short_window"])), []).append(name)
    if not plan:
        return res
    out = copy.copy(res)
    out.zones, out.short, out.short_valid, out.short_window = dict(res.zones or {}), {}, {}, {}
    for (window, ws), names in sorted(plan.items()):
        by_group: dict[int, list[str]] = {}
        for n in names:
            by_group.setdefault(next(i for i, g in enumerate(generator.groups) if n in g[1]), []).append(n)
        for group in by_group.values():
            z = zones(generator, data, res, group, window)
            if z is None:
                continue
            s, v = short_statistic(generator, data, res, group, ws)
            for n in group:
                out.zones[n], out.short[n], out.short_valid[n], out.short_window[n] = z[n], s[n], v[n], ws
    return out


def intervals(t: np.ndarray, mask: np.ndarray, most: int = 4) -> list[tuple[float, float]]:
    """The first ``most`` runs of True in ``mask`` as ``(t_start, t_end)``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    runs = list(zip(edges[0::2], edges[1::2] - 1))
    return [(float(t[a]), float(t[b])) for a, b in runs[:most]]


def describe(res: Residuals, name: str, threshold: Threshold) -> Mapping[str, Any] | None:
    """What the report says about ``name``'s transient zones on the record (None: none used)."""
    tr = threshold.transient
    if not tr or not res.zones or name not in res.zones:
        return None
    z = res.zones[name]
    runs = intervals(res.t, z, most=10**9)
    return {"desensitised": float(np.mean(z)), "zones": [list(r) for r in runs[:4]], "n_zones": len(runs),
            "window": tr["window"], "zone_window": tr["zone_window"], "short_window": tr["short_window"],
            "short_threshold": tr["short_threshold"], "record_threshold": tr["record_threshold"]}
