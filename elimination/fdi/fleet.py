"""FDI over a fleet of records on Dask: :func:`diagnose_fleet`, one row of alarms and diagnosis per record.

The residual generator (numpy only; its compiled ARR programs pickle as their emitted source) is
built once on the client and scattered to the workers; thresholds are calibrated once on the
client when fault-free records are given. Each record is diagnosed by
:func:`~rpinn.elimination.fdi.report.diagnose` -- the single-record pipeline, so a row equals the
single-record report -- or, for a Parquet record of more than ``max_samples`` samples, out of
core by :func:`~rpinn.elimination.fdi.chunked.diagnose_chunked`. A record that fails is reported
in its row (``status`` ``error`` and the message); the others go on.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..arr import DataError, load_data
from ..arr import fleet as F
from .report import DEFAULT_FAULT_FREE_FRACTION, FdiReport, calibrate_generator, diagnose  # noqa: F401
from .residuals import ResidualGenerator, Residuals
from .thresholds import Calibration, calibrate

#: Parquet records with more samples than this are diagnosed out of core.
MAX_IN_MEMORY = 5_000_000


def load_record(generator: ResidualGenerator, path: str):
    """A record (CSV, NPZ or Parquet) read for the generator's bundle signals."""
    b = generator.bundle
    return load_data(path, inputs=b.signal_names("input"), outputs=b.signal_names("output"), system=b.system)


def report_row(report: FdiReport) -> dict[str, Any]:
    """One flat row of a report: the diagnosis, then per ARR its alarm, first alarm, peak/threshold."""
    row: dict[str, Any] = {"diagnosis": list(report.diagnosis.diagnosis), "alarmed": list(report.diagnosis.alarmed),
                           "exact_match": report.diagnosis.exact}
    for name, a in report.alarms.items():
        row.update({f"{name}.alarm": a.alarm, f"{name}.first_alarm": a.first_alarm,
                    f"{name}.peak_ratio": a.peak_ratio, f"{name}.threshold": a.threshold,
                    f"{name}.masked_fraction": a.masked_fraction})
    row["calibration"] = report.calibration.source
    row["note"] = report.diagnosis.note
    return row


def _parquet_rows(path: str) -> int | None:
    if not path.endswith(".parquet"):
        return None
    import pyarrow.parquet as pq
    try:
        return int(pq.ParquetFile(path).metadata.num_rows)
    except Exception:  # noqa: BLE001 (the reader will say what is wrong)
        return None


def diagnose_record(path: str, generator: ResidualGenerator, calibration: Any = None, *,
                    rule: dict | None = None, max_samples: int = MAX_IN_MEMORY) -> dict[str, Any]:
    """The row of one record (runs on a worker)."""
    rule = dict(rule or {})
    n = _parquet_rows(path)
    if n is not None and n > max_samples:
        if not isinstance(calibration, Calibration):
            raise DataError(f"the record has {n} samples (out of core) and needs ready thresholds", file=path,
                            fix="pass --calibrate NOMINAL (a fault-free record)")
        from .chunked import diagnose_chunked
        return {"samples": n, "out_of_core": True, **report_row(diagnose_chunked(generator, path, calibration))}
    data = load_record(generator, path)
    cal_rule = {} if isinstance(calibration, Calibration) else rule
    return {"samples": data.n, "out_of_core": False, **report_row(diagnose(generator, data, calibration, **cal_rule))}


def pooled_calibration(generator: ResidualGenerator, records: Sequence[Any], *, rule: dict | None = None) -> Calibration:
    """Thresholds from one or several fault-free records (paths or data sets), pooled: the quantile is
    taken over the statistics of all of them."""
    rule = dict(rule or {})
    items = [load_record(generator, r) if isinstance(r, str) else r for r in records]
    if len(items) == 1:
        return calibrate_generator(generator, nominal=items[0], **rule)
    pieces = [generator.evaluate(d) for d in items]
    names = pieces[0].names
    stat = {k: np.concatenate([p.statistic(k) for p in pieces]) for k in names}
    n = len(stat[names[0]])
    pooled = Residuals(t=np.arange(n, dtype=float), values=stat,
                       valid={k: np.concatenate([p.valid[k] for p in pieces]) for k in names},
                       scale={k: np.ones(n) for k in names} if pieces[0].normalised else None)
    where = ", ".join(getattr(d, "path", None) or "(in memory)" for d in items)
    return calibrate(pooled, source=f"{len(items)} fault-free records {where}", **{
        k: v for k, v in rule.items() if k in ("quantile", "margin", "persistence")})


def diagnose_fleet(generator: ResidualGenerator, records: str | Sequence[str], calibration: Any = None, *,
                   client: Any = None, scheduler: str | None = None, workers: int | None = None,
                   progress: bool | None = None, max_samples: int = MAX_IN_MEMORY,
                   **rule) -> list[dict[str, Any]]:
    """One row per record: ``record``, ``status`` (``ok``/``error``), ``error``, then the diagnosis.

    Parameters
    ----------
    generator : ResidualGenerator
        Built once here and scattered to the workers.
    records : glob, folder, file, or a list of paths
        The records (CSV, NPZ or Parquet; :func:`rpinn.elimination.arr.fleet.record_paths`).
    calibration : None, Calibration, or fault-free record(s)
        ``None``: each record calibrated as :func:`diagnose` does by default on its own
        (its first 25 %); a :class:`Calibration`; or fault-free records (a glob, a path, a list):
        calibrated once, here, pooled.
    client, scheduler, workers
        A ``dask.distributed.Client``; else a scheduler address; else a local cluster of
        ``workers`` threads (default: the cores).
    progress : bool, optional
        Progress bar over records on stderr (default: when stderr is a terminal).
    **rule
        ``quantile``, ``margin``, ``persistence`` of the thresholds.
    """
    paths = F.record_paths(records) if isinstance(records, str) else [str(p) for p in records]
    if calibration is not None and not isinstance(calibration, Calibration):
        nominal = F.record_paths(calibration) if isinstance(calibration, str) else list(calibration)
        calibration = pooled_calibration(generator, nominal, rule=rule)
    with F.fleet_client(client, scheduler=scheduler, workers=workers, processes=False) as c:
        results = F.map_records(c, diagnose_record, paths, progress=progress,
                                shared={"generator": generator, "calibration": calibration},
                                rule=rule, max_samples=max_samples)
    rows = []
    for path, res in zip(paths, results):
        row = {"record": F.record_name(path), "path": path, "status": "ok" if res["ok"] else "error",
               "error": None if res["ok"] else res["error"]}
        row.update(res.get("value") or {})
        rows.append(row)
    return rows


__all__ = ["MAX_IN_MEMORY", "diagnose_fleet", "diagnose_record", "report_row", "pooled_calibration", "load_record"]
