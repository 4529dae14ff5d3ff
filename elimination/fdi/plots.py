"""Figures of an :class:`~rpinn.elimination.fdi.report.FdiReport`: one PNG per ARR.

Each figure shows ``|statistic| / threshold`` (1 is the threshold, log scale), the
masked zones near input jumps, the calibration window when it is the start of the
record, the first alarm and the injected faults recorded in the data's sidecar.
matplotlib is imported only when a figure is drawn.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..arr import DataError
from .report import FdiReport, normalised


def fault_times(meta: Mapping[str, Any] | None) -> list[tuple[str, float]]:
    """Injected faults recorded in a simulation sidecar (``meta["faults"]``), as (name, time).

    >>> fault_times({"faults": [{"name": "f1", "time": 0.5}, "f2=3@0.7", "bad"]})
    [('f1', 0.5), ('f2', 0.7)]
    """
    out = []
    for f in (meta or {}).get("faults", []) or []:
        if isinstance(f, dict) and "time" in f:
            try:
                out.append((str(f.get("name", "fault")), float(f["time"])))
            except (TypeError, ValueError):
                continue
        elif isinstance(f, str) and "@" in f:
            try:
                out.append((f.split("=")[0], float(f.split("@")[1])))
            except ValueError:
                continue
    return out


def write_plots(report: FdiReport, folder: str, faults: list[tuple[str, float]] = ()) -> list[Path]:
    """One ``<ARR>.png`` per ARR of ``report`` in ``folder`` (created); returns the paths written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(folder)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DataError(f"cannot create the plot folder ({exc.strerror or exc})", file=folder,
                        fix="give a writable folder") from None
    t = report.residuals.t
    written = []
    for name, alarm in report.alarms.items():
        fig, ax = plt.subplots(figsize=(8, 3.2))
        r = normalised(report, name)
        ax.plot(t, r, lw=0.8, label=f"|{name}| / threshold")
        ax.axhline(1.0, color="r", lw=1, label="threshold")
        masked = ~report.residuals.valid[name]
        if masked.any():
            ax.fill_between(t, 0, 1, where=masked, transform=ax.get_xaxis_transform(), color="0.85",
                            label="masked", step="mid")
        if alarm.transient is not None:
            zone = report.residuals.zones[name]
            ax.fill_between(t, 0, 1, where=zone, transform=ax.get_xaxis_transform(), color="orange", alpha=0.15,
                            label=f"transient zones ({alarm.transient['short_window']}-sample residual)", step="mid")
        for fname, ft in faults:
            ax.axvline(ft, color="k", ls="--", lw=1, label=f"{fname} injected")
        if alarm.first_alarm is not None:
            ax.axvline(alarm.first_alarm, color="r", ls=":", lw=1, label="first alarm")
        if report.checked_after is not None:
            ax.axvspan(t[0], report.checked_after, color="g", alpha=0.08, label="calibration window")
        finite = r[np.isfinite(r)]
        if finite.size and np.max(finite) > 0:
            ax.set_yscale("log")
            ax.set_ylim(max(np.min(finite[finite > 0], initial=1e-3), 1e-4), max(10.0, 2 * np.max(finite)))
        ax.set_xlabel("t")
        ax.set_title(f"{name}: {'ALARM at t = %g' % alarm.first_alarm if alarm.alarm else 'no alarm'}")
        ax.legend(loc="upper left", fontsize=7)
        fig.tight_layout()
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
