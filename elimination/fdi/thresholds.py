"""Thresholds calibrated on fault-free data, and alarms.

Rule (documented in ``docs/fdi.md``): for each ARR ``j``, on the valid
(unmasked) samples of a fault-free record,

    threshold_j = margin · Q_q(|z_j|)

where ``z_j`` is the residual divided by its first-order noise standard
deviation (``r_j / σ_j(t)``, see :class:`~rpinn.elimination.fdi.residuals.ResidualGenerator`)
or the raw residual ``r_j`` when normalisation is off,
with ``Q_q`` the empirical ``q``-quantile (default ``q = 0.999``, margin 2).
The quantile ignores the few largest nominal values (a single outlier does
not inflate the threshold) and the margin covers what one nominal record does
not show (another noise realisation, slightly different operating points).
An ARR *alarms* when ``|z_j| > threshold_j`` holds for ``persistence``
consecutive valid samples (default 1); its first alarm time is the sample
completing that run. Plots show ``|z_j| / threshold_j`` (1 is the threshold).
Where a fast transient's smoothing bias sets ``threshold_j``, transient zones
(:mod:`~rpinn.elimination.fdi.transients`) calibrate it outside them and let a
shorter window's residual, with its own threshold, decide inside them.

A normalised threshold is never below :data:`MIN_THRESHOLD` noise standard
deviations (a calibration record that fits the model exactly does not make
every noise sample an alarm). The calibration is checked, never trusted blindly:
when its statistic reaches :data:`SUSPECT_RATIO` x the floor or changes over the
calibration window (the 0.99-quantiles of its two halves differ by more than
:data:`DRIFT_RATIO`), :attr:`Calibration.warnings` says that a fault (or a model
that does not fit) may have been absorbed into the threshold.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

import numpy as np

from ..arr import DataError, FormatError
from . import kernels as K
from .residuals import Residuals

QUANTILE = 0.999
MARGIN = 2.0
PERSISTENCE = 1
MIN_SAMPLES = 50
#: Smallest threshold of a normalised statistic (noise standard deviations).
MIN_THRESHOLD = 6.0
#: A calibration statistic above SUSPECT_RATIO x MIN_THRESHOLD does not look like noise.
SUSPECT_RATIO = 20.0
#: Ratio of the 0.99-quantiles of the calibration window's two halves above which it looks non-stationary.
DRIFT_RATIO = 4.0


@dataclass(frozen=True)
class Threshold:
    """Calibrated threshold of one ARR."""

    arr: str
    threshold: float
    quantile_value: float
    scale: float
    n_samples: int
    #: transient zones (:mod:`~rpinn.elimination.fdi.transients`): ``window``, ``zone_window``,
    #: ``short_window``, ``short_threshold``, ``record_threshold`` (the record-wide threshold ``threshold``
    #: replaces outside the zones), ``calibration_zone_fraction``; None: one threshold for the whole record
    transient: dict[str, Any] | None = None

    @property
    def record_wide(self) -> float:
        """The threshold for a record evaluated without transient zones (the exported module, the
        out-of-core path): the record-wide one the zones replaced, else ``threshold``."""
        return float(self.transient["record_threshold"]) if self.transient else self.threshold


@dataclass
class Calibration:
    """Thresholds of several ARRs and the rule that produced them."""

    thresholds: dict[str, Threshold]
    quantile: float = QUANTILE
    margin: float = MARGIN
    persistence: int = PERSISTENCE
    source: str = ""
    normalised: bool = False
    warnings: list[str] = field(default_factory=list)

    def rule(self) -> str:
        stat = "|r / sigma_r|" if self.normalised else "|r|"
        floor = f" (at least {MIN_THRESHOLD:g})" if self.normalised else ""
        zoned = sorted(n for n, th in self.thresholds.items() if th.transient)
        return (f"threshold = {self.margin:g} x {self.quantile:g}-quantile of {stat} on fault-free data{floor}"
                f"{'' if self.persistence <= 1 else f'; alarm after {self.persistence} samples in a row'}"
                + (f"; {', '.join(zoned)}: outside transient zones, the same rule on a shorter window's residual "
                   "in them (docs/fdi.md, Transient zones)" if zoned else ""))

    def to_dict(self) -> dict[str, Any]:
        return {"quantile": self.quantile, "margin": self.margin, "persistence": self.persistence,
                "source": self.source, "normalised": self.normalised, "rule": self.rule(),
                "warnings": list(self.warnings),
                "thresholds": {k: asdict(v) for k, v in self.thresholds.items()}}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Calibration":
        try:
            th = {k: Threshold(**v) for k, v in d["thresholds"].items()}
            return cls(thresholds=th, quantile=float(d["quantile"]), margin=float(d["margin"]),
                       persistence=int(d["persistence"]), source=str(d.get("source", "")),
                       normalised=bool(d.get("normalised", False)),
                       warnings=[str(w) for w in d.get("warnings", [])])
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise FormatError(f"bad calibration record ({exc})", fix="write it with Calibration.to_dict()") from None


def calibrate(nominal: Residuals, *, quantile: float = QUANTILE, margin: float = MARGIN,
              persistence: int = PERSISTENCE, source: str = "", window: tuple[float, float] | None = None,
              min_samples: int = MIN_SAMPLES) -> Calibration:
    """Thresholds from residuals of fault-free data.

    Parameters
    ----------
    nominal : Residuals
        Residuals on a record known to be fault-free.
    quantile, margin, persistence
        The rule's constants (see the module docstring).
    source : str
        Human-readable description of the calibration data (shown in reports).
    window : (t0, t1), optional
        Use only samples with ``t0 <= t <= t1`` (an initial window declared fault-free).
    min_samples : int
        Fewest valid samples accepted per ARR.

    Raises
    ------
    DataError
        Bad rule constants, or too few valid samples to calibrate an ARR.
    """
    if not 0.5 <= quantile <= 1.0:
        raise DataError(f"quantile {quantile!r} must be in [0.5, 1]", where="calibration", fix="e.g. 0.999")
    if not (np.isfinite(margin) and margin >= 1.0):
        raise DataError(f"margin {margin!r} must be >= 1", where="calibration", fix="e.g. 2")
    if int(persistence) < 1:
        raise DataError(f"persistence {persistence!r} must be >= 1", where="calibration", fix="e.g. 1")
    sel = np.ones(len(nominal.t), dtype=bool)
    if window is not None:
        sel = (nominal.t >= window[0]) & (nominal.t <= window[1])
    out, warnings = {}, []
    for name in nominal.names:
        r = np.abs(nominal.statistic(name)[nominal.valid[name] & sel])
        if len(r) < min_samples:
            raise DataError(f"only {len(r)} usable fault-free samples for {name} (need {min_samples})",
                            where="calibration", fix="calibrate on a longer fault-free record, or mask less "
                            "(smaller differentiator window)")
        q = float(np.quantile(r, quantile))
        scale = float(1.482602218505602 * np.median(r))  # robust sigma of a zero-mean residual
        thr = margin * q
        if nominal.normalised:
            thr = max(thr, MIN_THRESHOLD)
            if q > SUSPECT_RATIO * MIN_THRESHOLD:
                warnings.append(f"{name}: the calibration data reach |r / sigma_r| = {q:.3g} (0.999-quantile), far "
                                "above noise: they may not be fault-free (or the model or its parameters do not "
                                "fit them), and a fault in them is absorbed into the threshold")
        half = len(r) // 2
        if half >= min_samples:
            a, b = float(np.quantile(r[:half], 0.99)), float(np.quantile(r[half:], 0.99))
            lo, hi = min(a, b), max(a, b)
            if hi > DRIFT_RATIO * max(lo, MIN_THRESHOLD / 2 if nominal.normalised else 0.0) and hi > 0:
                warnings.append(f"{name}: the residual changes over the calibration data (0.99-quantile "
                                f"{a:.3g} in the first half, {b:.3g} in the second): a fault may be absorbed "
                                "into the threshold; calibrate on a known fault-free record (--calibrate)")
        if thr == 0.0:  # exact data: anything nonzero beyond rounding is an alarm
            thr = float(np.finfo(float).eps) * max(1.0, float(np.max(r)))
        out[name] = Threshold(arr=name, threshold=thr, quantile_value=q, scale=scale, n_samples=int(len(r)))
    return Calibration(thresholds=out, quantile=quantile, margin=margin, persistence=int(persistence),
                       source=source, normalised=nominal.normalised, warnings=warnings)


@dataclass(frozen=True)
class Alarm:
    """Detection outcome of one ARR on one record."""

    arr: str
    alarm: bool
    first_alarm: float | None
    threshold: float
    peak_ratio: float
    masked_fraction: float
    #: the transient zones used on this record (:func:`transients.describe`: how much of the record they
    #: desensitised, where, the short window and its threshold); None: the threshold held everywhere
    transient: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {"alarm": self.alarm, "first_alarm": self.first_alarm, "threshold": self.threshold,
               "peak_ratio": self.peak_ratio, "masked_fraction": self.masked_fraction}
        if self.transient is not None:
            out["transient"] = dict(self.transient)
        return out


def detect(residuals: Residuals, calibration: Calibration, *, after: float | None = None) -> dict[str, Alarm]:
    """Alarms of every ARR of ``residuals`` against the calibrated thresholds.

    ``after`` ignores samples before that time (e.g. the calibration window).
    """
    if residuals.normalised != calibration.normalised:
        raise DataError("the calibration and the residuals differ in normalisation", where="calibration",
                        fix="calibrate and evaluate with the same ResidualGenerator settings")
    out = {}
    sel = np.ones(len(residuals.t), dtype=bool) if after is None else residuals.t > after
    for name in residuals.names:
        if name not in calibration.thresholds:
            raise DataError(f"no threshold for {name}", where="calibration",
                            fix="calibrate with the same ARRs as you evaluate")
        th = calibration.thresholds[name]
        thr = th.threshold
        r, valid = residuals.statistic(name), residuals.valid[name] & sel
        zone = (residuals.zones or {}).get(name) if th.transient else None
        info = None
        if th.transient and zone is None:
            # zones calibrated, but not computed on this record (e.g. residuals evaluated elsewhere):
            # the record-wide threshold they replaced holds everywhere
            thr = th.record_wide
        if zone is None:
            first = K.first_alarm(residuals.t, r, valid, thr, calibration.persistence)
            peak = float(np.max(np.abs(r[valid])) / thr) if np.any(valid) else 0.0
        else:
            from .transients import describe
            info = describe(residuals, name, th)
            s_thr = float(th.transient["short_threshold"])
            s, s_valid = residuals.short[name], residuals.short_valid[name] & zone & sel
            outside = valid & ~zone
            firsts = [f for f in (K.first_alarm(residuals.t, r, outside, thr, calibration.persistence),
                                  K.first_alarm(residuals.t, s, s_valid, s_thr, calibration.persistence))
                      if f is not None]
            first = min(firsts) if firsts else None
            peak = max(float(np.max(np.abs(r[outside])) / thr) if np.any(outside) else 0.0,
                       float(np.max(np.abs(s[s_valid])) / s_thr) if np.any(s_valid) else 0.0)
        out[name] = Alarm(arr=name, alarm=first is not None, first_alarm=first, threshold=thr,
                          peak_ratio=peak, masked_fraction=residuals.masked_fraction(name), transient=info)
    return out
