"""FDI over a fleet of records on Dask: :func:`diagnose_fleet`, one row of alarms and diagnosis per record.

The residual generator (numpy only; its compiled ARR programs pickle as their emitted source) is
built once on the client and scattered to the workers; thresholds are calibrated once on the
client (fault-free records, or nominal records simulated by the model). Each record is read inside
its own task and diagnosed by :func:`~rpinn.elimination.fdi.report.diagnose` -- the single-record
pipeline, so a row equals the single-record report -- or, for a Parquet record of more than
``max_samples`` samples, out of core by :func:`~rpinn.elimination.fdi.chunked.diagnose_chunked`
(:func:`diagnose_large` is that path for one record). A record that fails is reported in its row
(``status`` ``error`` and the message); the others go on.
"""
from __future__ import annotations

import numbers
from types import SimpleNamespace
from typing import Any, Sequence

import numpy as np

from ..arr import DataError, load_data
from ..arr import fleet as F
from .report import (DEFAULT_FAULT_FREE_FRACTION, MODEL_MAX_SAMPLES, NOISE_MISMATCH, FdiReport,  # noqa: F401
                     calibrate_from_model, calibrate_generator, diagnose)
from .residuals import ResidualGenerator, Residuals
from .thresholds import Calibration, calibrate

#: Parquet records with more samples than this are diagnosed out of core.
MAX_IN_MEMORY = 5_000_000

#: Relative difference of sampling intervals above which a record does not match model-simulated thresholds.
DT_MISMATCH = 1e-3


def load_record(generator: ResidualGenerator, path: str):
    """A record (CSV, NPZ or Parquet) read for the generator's bundle signals."""
    b = generator.bundle
    return load_data(path, inputs=b.signal_names("input"), outputs=b.signal_names("output"), system=b.system)


def parquet_rows(path: str) -> int | None:
    """The number of rows of a Parquet record (its footer only), None for other files or unreadable ones."""
    if not str(path).endswith(".parquet"):
        return None
    import pyarrow.parquet as pq
    try:
        return int(pq.ParquetFile(path).metadata.num_rows)
    except Exception:  # noqa: BLE001 (the reader will say what is wrong)
        return None


def is_out_of_core(path: str, max_samples: int | None = None) -> bool:
    """True when ``path`` is a Parquet record of more than ``max_samples`` (default :data:`MAX_IN_MEMORY`) rows."""
    n = parquet_rows(path)
    return n is not None and n > (MAX_IN_MEMORY if max_samples is None else max_samples)


def head_record(generator: ResidualGenerator, path: str, n: int = MODEL_MAX_SAMPLES, *,
                max_samples: int | None = None):
    """A record's first ``n`` samples (a DataSet-like object), read without loading the rest: what the
    model-simulated calibration needs of a record (its sampling interval and noise levels)."""
    if not is_out_of_core(path, max_samples):
        return load_record(generator, path)
    from .chunked import ChunkSource
    src = ChunkSource.parquet(path, sorted(set(generator.orders) | set(generator.inputs)), chunk=min(n, 1 << 16))
    ts, parts = [], []
    for t, cols in src.blocks():  # batches may end at row groups: gather them up to n samples
        ts.append(t)
        parts.append(cols)
        if sum(map(len, ts)) >= n:
            break
    t = np.concatenate(ts)[:n]
    cols = {k: np.concatenate([c[k] for c in parts])[:n] for k in parts[0]}
    b = generator.bundle
    ins = set(b.signal_names("input"))
    jumps = None if src.jump_times is None else [j for j in src.jump_times if j <= t[-1]]
    return SimpleNamespace(t=t, inputs={k: v for k, v in cols.items() if k in ins},
                           outputs={k: v for k, v in cols.items() if k not in ins}, jump_times=jumps,
                           path=f"{path} (its first {len(t)} samples)")


def report_row(report: FdiReport) -> dict[str, Any]:
    """One flat row of a report: the diagnosis, then per ARR its alarm, first alarm, peak/threshold."""
    row: dict[str, Any] = {"diagnosis": list(report.diagnosis.diagnosis), "alarmed": list(report.diagnosis.alarmed),
                           "exact_match": report.diagnosis.exact}
    for name, a in report.alarms.items():
        row.update({f"{name}.alarm": a.alarm, f"{name}.first_alarm": a.first_alarm,
                    f"{name}.peak_ratio": a.peak_ratio, f"{name}.threshold": a.threshold,
                    f"{name}.masked_fraction": a.masked_fraction})
    row["calibration"] = report.calibration.source
    row["checked_after"] = report.checked_after
    row["note"] = report.diagnosis.note
    row["warnings"] = "; ".join(report.calibration.warnings) or None
    return row


def reference_mismatch(report: FdiReport, dt: float | None, reference: dict[str, Any] | None) -> list[str]:
    """Where a record (its report, its sampling interval ``dt``) differs from the record the
    thresholds were made for (simulated like it, or calibrated on it): ``dt`` by more than
    :data:`DT_MISMATCH` relative, or a noise level by more than :data:`NOISE_MISMATCH` times."""
    if not reference:
        return []
    out = []
    if dt and reference["dt"] and abs(dt - reference["dt"]) > DT_MISMATCH * reference["dt"]:
        out.append(f"sampled at dt={dt:g}, the thresholds were made at dt={reference['dt']:g} for "
                   f"{reference['path']} (calibrate on a record like this one)")
    for x, s_ref in sorted((reference.get("noise") or {}).items()):
        s = (report.residuals.noise or {}).get(x)
        if s and s_ref and not 1.0 / NOISE_MISMATCH <= s / s_ref <= NOISE_MISMATCH:
            out.append(f"the noise on {x} is {s / s_ref:.3g} x that of {reference['path']}, which the thresholds "
                       "were made for (calibrate on a record of this noise level)")
    return out


def diagnose_record(path: str, generator: ResidualGenerator, calibration: Any = None, *,
                    rule: dict | None = None, max_samples: int | None = None,
                    reference: dict[str, Any] | None = None) -> dict[str, Any]:
    """The row of one record (runs on a worker: the record is read here, not on the client)."""
    rule = dict(rule or {})
    max_samples = MAX_IN_MEMORY if max_samples is None else max_samples
    n = parquet_rows(path)
    if n is not None and n > max_samples:
        if not isinstance(calibration, Calibration):
            raise DataError(f"the record has {n} samples (out of core) and needs ready thresholds", file=path,
                            fix="pass --calibrate NOMINAL (a fault-free record), or leave it out to calibrate on "
                                "records simulated by the model")
        from .chunked import diagnose_chunked
        report = diagnose_chunked(generator, path, calibration)
        t2 = head_record(generator, path, 2, max_samples=max_samples).t
        dt = float(t2[1] - t2[0])
        row = {"samples": n, "out_of_core": True, **report_row(report)}
    else:
        data = load_record(generator, path)
        cal_rule = {} if isinstance(calibration, Calibration) else rule
        report = diagnose(generator, data, calibration, **cal_rule)
        dt = float((data.t[-1] - data.t[0]) / (len(data.t) - 1)) if len(data.t) > 1 else None
        row = {"samples": data.n, "out_of_core": False, **report_row(report)}
    extra = reference_mismatch(report, dt, reference)
    if extra:
        row["warnings"] = "; ".join(filter(None, [row["warnings"], *extra]))
    return row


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


def record_reference(generator: ResidualGenerator, record: Any, path: str) -> dict[str, Any]:
    """``{"dt", "noise", "path"}`` of the record thresholds were made for (:func:`reference_mismatch`)."""
    from . import kernels as K
    t, cols, _, _ = generator.read(record)
    n = min(len(t), MODEL_MAX_SAMPLES)
    return {"dt": float((t[n - 1] - t[0]) / (n - 1)) if n > 1 else 0.0, "path": path,
            "noise": {x: K.noise_level(cols[x], t)[0] for x in generator.orders}}


def pinned_for(generator: ResidualGenerator, record: Any) -> ResidualGenerator:
    """The generator with its record-dependent settings (the default windows) fixed for ``record``
    (:meth:`ResidualGenerator.for_record`): thresholds made with it are comparable with the
    statistic of every record evaluated with it."""
    res = generator.evaluate(record)
    return generator.for_record(res.t, res.jump_times or [])


def model_calibration(generator: ResidualGenerator, model: Any, paths: Sequence[str], *, rule: dict | None = None,
                      max_samples: int | None = None) -> tuple[Calibration, dict[str, Any], ResidualGenerator]:
    """Thresholds from nominal records simulated by ``model`` (:func:`calibrate_from_model`) at the
    sampling and noise level of the first readable record of ``paths`` (at most its first
    :data:`MODEL_MAX_SAMPLES` samples are read), once for the whole fleet, with the windows of that
    record (:func:`pinned_for`); the reference (``dt``, ``noise``, ``path``) every record is compared
    with (:func:`reference_mismatch`); and the pinned generator every record is evaluated with."""
    first_error = None
    for path in paths:
        try:
            rec = head_record(generator, path, max_samples=max_samples)
        except DataError as exc:
            first_error = first_error or exc
            continue
        pinned = pinned_for(generator, rec)
        return (calibrate_from_model(pinned, model, rec, **dict(rule or {})), record_reference(generator, rec, path),
                pinned)
    raise DataError(f"no record of the fleet can be read to simulate nominal records like it ({first_error})",
                    fix="pass --calibrate NOMINAL (a fault-free record)")


def resolve_calibration(generator: ResidualGenerator, paths: Sequence[str], calibration: Any, *, model: Any = None,
                        rule: dict | None = None, max_samples: int | None = None):
    """``(calibration for the records, reference or None, generator)``: the thresholds of a fleet, made
    once here, and the generator to evaluate every record with.

    - fault-free record(s) (a path, a glob, a list): calibrated on, pooled, with the windows of the
      first (:func:`pinned_for`; it is also the reference of :func:`reference_mismatch`);
    - a :class:`Calibration`: as it is;
    - a time ``T``: every record calibrated on its own samples ``t <= T`` (``--fault-free-until``);
    - ``None`` with a ``model``: :func:`model_calibration` (the default of ``rpinn residuals``);
      with thresholds made once, every record is evaluated with the windows they were made with;
    - ``None`` without a model: every record calibrated on its own first
      :data:`DEFAULT_FAULT_FREE_FRACTION` (25 %), as :func:`diagnose` does; a fault in that window is
      absorbed into the thresholds, which the row's ``calibration`` says.
    """
    if isinstance(calibration, Calibration):
        return calibration, None, generator
    if isinstance(calibration, numbers.Real) and not isinstance(calibration, bool):
        return float(calibration), None, generator
    if calibration is None:
        if model is None:
            return None, None, generator
        return model_calibration(generator, model, paths, rule=rule, max_samples=max_samples)
    nominal = F.record_paths(calibration) if isinstance(calibration, str) else list(calibration)
    items = [load_record(generator, r) if isinstance(r, str) else r for r in nominal]
    first = nominal[0] if isinstance(nominal[0], str) else (getattr(items[0], "path", None) or "the calibration record")
    pinned = pinned_for(generator, items[0])
    return pooled_calibration(pinned, items, rule=rule), record_reference(generator, items[0], first), pinned


def diagnose_fleet(generator: ResidualGenerator, records: str | Sequence[str], calibration: Any = None, *,
                   model: Any = None, client: Any = None, scheduler: str | None = None, workers: int | None = None,
                   processes: bool = True, progress: bool | None = None, max_samples: int | None = None,
                   **rule) -> list[dict[str, Any]]:
    """One row per record: ``record``, ``status`` (``ok``/``error``), ``error``, then the diagnosis.

    Parameters
    ----------
    generator : ResidualGenerator
        Built once here and scattered to the workers.
    records : glob, folder, file, or a list of paths
        The records (CSV, NPZ or Parquet; :func:`rpinn.elimination.arr.fleet.record_paths`).
    calibration : None, Calibration, a time, or fault-free record(s)
        See :func:`resolve_calibration`: with ``model`` and no calibration, nominal records simulated
        by the model at the first record's sampling and noise level, once (rows whose record is
        sampled or noisy otherwise carry a warning).
    model : optional
        Anything with ``simulate`` (a :class:`rpinn.elimination.model.Model`), used only to calibrate.
    client, scheduler, workers, processes
        A ``dask.distributed.Client``; else a scheduler address; else a local cluster of ``workers``
        single-threaded processes (default: the cores; ``processes=False``: threads of this process).
    progress : bool, optional
        Progress bar over records on stderr (default: when stderr is a terminal).
    **rule
        ``quantile``, ``margin``, ``persistence`` of the thresholds.
    """
    paths = F.record_paths(records) if isinstance(records, str) else [str(p) for p in records]
    max_samples = MAX_IN_MEMORY if max_samples is None else max_samples
    calibration, reference, fleet_generator = resolve_calibration(generator, paths, calibration, model=model,
                                                                  rule=rule, max_samples=max_samples)
    with F.fleet_client(client, scheduler=scheduler, workers=workers, processes=processes) as c:
        results = F.map_records(c, diagnose_record, paths, progress=progress,
                                shared={"generator": fleet_generator, "calibration": calibration},
                                rule=rule, max_samples=max_samples, reference=reference)
    rows = []
    for path, res in zip(paths, results):
        row = {"record": F.record_name(path), "path": path, "status": "ok" if res["ok"] else "error",
               "error": None if res["ok"] else res["error"]}
        row.update(res.get("value") or {})
        rows.append(row)
    return rows


def diagnose_large(generator: ResidualGenerator, path: str, calibration: Any = None, *, model: Any = None,
                   **rule) -> FdiReport:
    """The report of one Parquet record too large for memory, in this process and out of core
    (:func:`~rpinn.elimination.fdi.chunked.diagnose_chunked`): thresholds from fault-free record(s)
    or, with ``model`` and no calibration, simulated at the record's sampling and noise level, with
    the windows chosen on its first :data:`MODEL_MAX_SAMPLES` samples (:func:`pinned_for`). No
    residual sample is kept: the report has alarms and the diagnosis only."""
    from .chunked import diagnose_chunked
    if isinstance(calibration, numbers.Real) and not isinstance(calibration, bool):
        raise DataError("--fault-free-until is not available out of core", file=path, where="--fault-free-until",
                        fix="pass --calibrate NOMINAL (a fault-free record), or leave both out to calibrate on "
                            "records simulated by the model")
    cal, _, pinned = resolve_calibration(generator, [path], calibration, model=model, rule=rule, max_samples=0)
    if not isinstance(cal, Calibration):
        raise DataError("an out-of-core record needs ready thresholds", file=path,
                        fix="pass --calibrate NOMINAL (a fault-free record), or a model to simulate nominal records")
    return diagnose_chunked(pinned, path, cal)


__all__ = ["MAX_IN_MEMORY", "DT_MISMATCH", "diagnose_fleet", "diagnose_record", "diagnose_large", "report_row",
           "pooled_calibration", "model_calibration", "record_reference", "pinned_for", "resolve_calibration", "reference_mismatch", "load_record",
           "head_record", "parquet_rows", "is_out_of_core"]
