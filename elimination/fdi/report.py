"""One entry point for fault detection and isolation on a record: :func:`diagnose`.

Residuals -> calibrated thresholds -> alarms -> single-fault isolation, with a
report that says how the thresholds were obtained (which fault-free data) and
where the residuals were masked.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..arr import DataError
from .isolation import Diagnosis, FaultSignature, isolate
from .residuals import ResidualGenerator, Residuals
from .thresholds import MARGIN, PERSISTENCE, QUANTILE, Alarm, Calibration, calibrate, detect


@dataclass
class FdiReport:
    """Alarms and diagnosis of one record."""

    alarms: dict[str, Alarm]
    diagnosis: Diagnosis
    calibration: Calibration
    signature: FaultSignature
    residuals: Residuals
    parameters: dict[str, float]
    checked_after: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"arrs": {NAME: {"alarm", "first_alarm", "threshold", …}}, "diagnosis": [...], …}``."""
        iso = self.diagnosis.to_dict()
        iso.pop("diagnosis")
        return {
            "arrs": {k: v.to_dict() for k, v in self.alarms.items()},
            "diagnosis": list(self.diagnosis.diagnosis),
            "isolation": iso,
            "signature": {"arrs": list(self.signature.arrs), "faults": list(self.signature.faults),
                          "matrix": self.signature.matrix()},
            "calibration": {"source": self.calibration.source, "rule": self.calibration.rule(),
                            "checked_after": self.checked_after},
            "masking": {"jump_source": self.residuals.jump_source, "jump_times": self.residuals.jump_times},
            "differentiator": self.residuals.differentiator,
            "parameters": dict(self.parameters),
        }

    def to_text(self) -> str:
        lines = [f"calibration: {self.calibration.source}", f"  rule: {self.calibration.rule()}"]
        if self.checked_after is not None:
            lines.append(f"  alarms are checked only after t = {self.checked_after:g}")
        d = self.residuals.differentiator
        lines.append("derivatives: " + ", ".join(f"{k}={v}" for k, v in d.items()))
        jt = ", ".join(f"{x:g}" for x in self.residuals.jump_times) or "none"
        lines.append(f"masked near input jumps ({self.residuals.jump_source}): {jt}")
        w = max(len(n) for n in self.alarms)
        lines.append(f"{'ARR':<{w}}  alarm  first alarm   threshold     peak/thr  masked")
        for name, a in self.alarms.items():
            first = f"{a.first_alarm:.6g}" if a.first_alarm is not None else "-"
            lines.append(f"{name:<{w}}  {'YES' if a.alarm else 'no':<5}  {first:<12}  {a.threshold:<12.4g}  "
                         f"{a.peak_ratio:<8.3g}  {100 * a.masked_fraction:.0f}%")
        diag = self.diagnosis
        lines.append("diagnosis: " + (", ".join(diag.diagnosis) if diag.diagnosis else "none"))
        if diag.note:
            lines.append(f"  {diag.note}")
        return "\n".join(lines) + "\n"


def calibrate_generator(generator: ResidualGenerator, *, nominal: Any = None, data: Any = None,
                        fault_free_until: float | None = None, quantile: float = QUANTILE,
                        margin: float = MARGIN, persistence: int = PERSISTENCE,
                        source: str | None = None) -> Calibration:
    """Thresholds from a separate fault-free record (``nominal``) or from the start of ``data``.

    Exactly one of ``nominal`` and ``fault_free_until`` (with ``data``) must be given.
    """
    if (nominal is None) == (fault_free_until is None):
        raise DataError("give either a fault-free record or a fault-free initial window", where="calibration",
                        fix="pass --calibrate NOMINAL.csv, or --fault-free-until T")
    if nominal is not None:
        res = generator.evaluate(nominal)
        where = getattr(nominal, "path", None)
        return calibrate(res, quantile=quantile, margin=margin, persistence=persistence,
                         source=source or f"fault-free record {where or '(in memory)'}")
    if data is None:
        raise DataError("no data to take the fault-free window from", where="calibration",
                        fix="pass the data record")
    res = generator.evaluate(data)
    t0 = float(res.t[0])
    if not t0 < fault_free_until <= float(res.t[-1]):
        raise DataError(f"fault-free window end {fault_free_until!r} is outside the record "
                        f"[{t0:g}, {float(res.t[-1]):g}]", where="--fault-free-until",
                        fix="give a time inside the record")
    return calibrate(res, quantile=quantile, margin=margin, persistence=persistence,
                     window=(t0, fault_free_until),
                     source=source or f"initial window t <= {fault_free_until:g} of the data itself, "
                     "declared fault-free")


def diagnose(generator: ResidualGenerator, data: Any, calibration: Calibration, *,
             after: float | None = None, jump_times=None) -> FdiReport:
    """Residuals of ``data``, alarms against ``calibration``, and the single-fault diagnosis.

    Parameters
    ----------
    generator : ResidualGenerator
    data : DataSet or mapping
        The record to diagnose.
    calibration : Calibration
        Thresholds (from :func:`calibrate_generator`).
    after : float, optional
        Check alarms only for ``t > after`` (used when the calibration window is
        the start of this same record).
    """
    res = generator.evaluate(data, jump_times=jump_times)
    alarms = detect(res, calibration, after=after)
    sig = FaultSignature.from_bundle(generator.bundle, generator.names)
    diag = isolate({k: v.alarm for k, v in alarms.items()}, sig)
    return FdiReport(alarms=alarms, diagnosis=diag, calibration=calibration, signature=sig, residuals=res,
                     parameters=dict(generator.parameters), checked_after=after)


def normalised(report: FdiReport, name: str) -> np.ndarray:
    """``|r| / threshold`` of one ARR (NaN where masked), for plots."""
    r = np.abs(report.residuals.statistic(name)) / report.alarms[name].threshold
    return np.where(report.residuals.valid[name], r, np.nan)
