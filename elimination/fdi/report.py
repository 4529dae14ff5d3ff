"""One entry point for fault detection and isolation on a record: :func:`diagnose`.

Residuals (the record evaluated once) -> calibrated thresholds (a separate
fault-free record, nominal records simulated by the model, or the start of the record: the 25 %
window when no model is given) ->
alarms -> single-fault isolation, with a report that says how the thresholds
were obtained (which fault-free data) and where the residuals were masked.
:meth:`FdiReport.to_text` renders it; :mod:`~rpinn.elimination.fdi.plots` draws it.
"""
from __future__ import annotations

import copy
import numbers
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..arr import DataError
from .isolation import Diagnosis, FaultSignature, isolate, reacting
from .residuals import ResidualGenerator, Residuals
from .thresholds import MARGIN, PERSISTENCE, QUANTILE, Alarm, Calibration, calibrate, detect
from .transients import ZONE_LEVEL, calibrate_transients, with_zones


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
    #: windows shortened by :func:`bias_checked`, one line each
    notes: list[str] = field(default_factory=list)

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
                            "checked_after": self.checked_after, "warnings": list(self.calibration.warnings)},
            "noise": {"sigma": dict(self.residuals.noise or {}), "floored": list(self.residuals.noise_floored)},
            "masking": {"jump_source": self.residuals.jump_source, "jump_times": self.residuals.jump_times},
            "differentiator": {**self.residuals.differentiator,
                               **({"notes": list(self.notes)} if self.notes else {})},
            "parameters": dict(self.parameters),
        }

    def to_text(self) -> str:
        lines = [f"calibration: {self.calibration.source}", f"  rule: {self.calibration.rule()}"]
        if self.checked_after is not None:
            lines.append(f"  alarms are checked only after t = {self.checked_after:g}")
        for w in self.calibration.warnings:
            lines.append(f"  warning: {w}")
        if self.residuals.noise_floored:
            lines.append(f"  note: no measurable noise on {', '.join(self.residuals.noise_floored)}: noise level "
                         "taken as 1e-6 x the signal's peak (noise-free data; any inconsistency alarms)")
        d = self.residuals.differentiator
        lines.append("derivatives: " + ", ".join(f"{k}={v}" for k, v in d.items()))
        for note in self.notes:
            lines.append(f"  {note}")
        jt = ", ".join(f"{x:g}" for x in self.residuals.jump_times) or "none"
        lines.append(f"masked near input jumps ({self.residuals.jump_source}): {jt}")
        w = max(len(n) for n in self.alarms)
        lines.append(f"{'ARR':<{w}}  alarm  first alarm   threshold     peak/thr  masked")
        for name, a in self.alarms.items():
            first = f"{a.first_alarm:.6g}" if a.first_alarm is not None else "-"
            lines.append(f"{name:<{w}}  {'YES' if a.alarm else 'no':<5}  {first:<12}  {a.threshold:<12.4g}  "
                         f"{a.peak_ratio:<8.3g}  {100 * a.masked_fraction:.0f}%")
        for name, a in self.alarms.items():
            tr = a.transient
            if tr is None:
                continue
            where = ", ".join(f"{lo:g}-{hi:g}" for lo, hi in tr["zones"]) + (", ..." if tr["n_zones"] > 4 else "")
            lines.append(f"  {name}: transient zones cover {100 * tr['desensitised']:.1f}% of the record "
                         f"({tr['n_zones']}: {where or 'none'}; there the {tr['window']}-sample residual differs "
                         f"from the {tr['zone_window']}-sample one by more than {ZONE_LEVEL:g} sigma): alarms there from the "
                         f"{tr['short_window']}-sample residual, threshold {tr['short_threshold']:.4g}; elsewhere "
                         f"{a.threshold:.4g} (one threshold for the whole record: {tr['record_threshold']:.4g})")
        diag = self.diagnosis
        lines.append("diagnosis: " + (", ".join(diag.diagnosis) if diag.diagnosis else "none"))
        if diag.note:
            lines.append(f"  {diag.note}")
        return "\n".join(lines) + "\n"


#: Fraction of the record declared fault-free when no other calibration is given.
DEFAULT_FAULT_FREE_FRACTION = 0.25


def _rule(quantile, margin, persistence) -> dict[str, Any]:
    return {"quantile": QUANTILE if quantile is None else quantile, "margin": MARGIN if margin is None else margin,
            "persistence": PERSISTENCE if persistence is None else persistence}


def _window_calibration(res: Residuals, until: float, rule: Mapping[str, Any], source: str) -> Calibration:
    """Thresholds from the samples ``t <= until`` of already evaluated residuals."""
    t0 = float(res.t[0])
    if not t0 < until <= float(res.t[-1]):
        raise DataError(f"fault-free window end {until!r} is outside the record "
                        f"[{t0:g}, {float(res.t[-1]):g}]", where="--fault-free-until",
                        fix="give a time inside the record")
    return calibrate(res, window=(t0, until), source=source, **rule)


def _window_source(until: float, record: Any, default: bool) -> str:
    where = getattr(record, "path", None) or "the data itself"
    return (f"initial window t <= {until:g} of {where}, declared fault-free"
            + (" (no --calibrate given: default first 25 % of the record; "
               "pass --calibrate NOMINAL.csv to calibrate on a separate fault-free record)" if default else ""))


#: Seeds of the nominal records :func:`calibrate_from_model` simulates, in this order, and the most
#: samples each. At least MODEL_MIN_RECORDS records; more (up to all seeds) until they hold
#: MODEL_MIN_JUMPS input steps together (none: smooth inputs, MODEL_MIN_RECORDS): each step's
#: response has its own smoothing bias, and a threshold calibrated on a few steps is exceeded by
#: larger steps of other records.
MODEL_SEEDS = tuple(range(1001, 1009))
MODEL_MIN_RECORDS = 2
MODEL_MIN_JUMPS = 40
MODEL_MAX_SAMPLES = 200_000


#: A nominal statistic whose median |z| exceeds this (pure noise: 0.674, the median of |N(0, 1)|) is
#: dominated by the smoothing bias at most samples, not by the noise: the window is longer than the
#: signals' time scale allows, every threshold calibrated on it is inflated by that bias, and
#: :func:`diagnose` halves a data-chosen window (at most BIAS_HALVINGS times, never below the
#: degree's smallest window) until the median falls below it.
BIAS_MEDIAN = 2.0
BIAS_HALVINGS = 3


def bias_checked(generator: ResidualGenerator, nominal: Any
                 ) -> tuple[ResidualGenerator, list[str], Residuals | None]:
    """``generator`` with each data-chosen Savitzky-Golay window halved while the fault-free record
    ``nominal`` has a median ``|r / sigma_r|`` above :data:`BIAS_MEDIAN` for any ARR of its group, a
    note per change for the report, and ``nominal``'s residuals under the returned generator (None when
    not evaluated with it). Windows given by the caller, unnormalised residuals and other
    differentiators are left as they are."""
    from .differentiators import SavitzkyGolay

    notes: list[str] = []
    res = None
    for attempt in range(BIAS_HALVINGS + 1):
        if not generator.normalise or not any(getattr(d, "auto", False) for d, _n, _o in generator.groups):
            break
        res = generator.evaluate(nominal)
        if not res.normalised or attempt == BIAS_HALVINGS:   # the last halving's residuals, kept
            break
        groups, changed = [], False
        for d, names, orders in generator.groups:
            if not getattr(d, "auto", False):
                groups.append((d, names, orders))
                continue
            med = {n: float(np.median(np.abs(res.statistic(n)[res.valid[n]]))) if np.any(res.valid[n]) else 0.0
                   for n in names}
            worst = max(med, key=lambda n: med[n])
            deg = d.effective_degree(orders)
            low = deg + 3 + deg % 2
            w = int(d.window)
            half = max(low, (w // 2) | 1)
            if med[worst] > BIAS_MEDIAN and half < w:
                new = SavitzkyGolay(half, d.degree, order=d.order)
                new.auto = True
                groups.append((new, names, orders))
                changed = True
                notes.append(f"window {w} -> {half} for {', '.join(names)}: on the fault-free calibration data the "
                             f"median |r / sigma_r| of {worst} was {med[worst]:.3g} (noise alone: 0.674), the "
                             f"smoothing bias dominates (above {BIAS_MEDIAN:g})")
            else:
                groups.append((d, names, orders))
        if not changed:
            break
        generator = copy.copy(generator)
        generator.groups = groups
        res = None
    return generator, notes, res


def _first_model_record(generator: ResidualGenerator, model: Any, record: Any) -> dict[str, Any] | None:
    """The first nominal record :func:`calibrate_from_model` would simulate (None: it cannot)."""
    from . import kernels as K

    t, cols, _, _ = generator.read(record)
    if len(t) < 3 or not K.is_uniform(t, 1e-3):
        return None
    dt = float((t[-1] - t[0]) / (len(t) - 1))
    n = min(len(t), MODEL_MAX_SAMPLES)
    sigma = {x: K.noise_level(cols[x], t)[0] for x in generator.orders}
    seed = MODEL_SEEDS[0]
    try:
        sim = model.simulate(seed=seed, t_end=n * dt, dt=dt, snr_db=float("inf"), parameters=dict(generator.parameters))
    except Exception:  # calibrate_from_model says why
        return None
    rng = np.random.default_rng(seed)
    signals = {**sim.inputs, **sim.outputs}
    noisy = {x: np.asarray(signals[x], dtype=float) + sigma.get(x, 0.0) * rng.standard_normal(len(sim.t))
             for x in signals}
    jumps = sorted(float(j) for times in getattr(sim, "jump_times", {}).values() for j in times)
    return {"t": sim.t, "signals": noisy, "jump_times": jumps}


def calibrate_from_model(generator: ResidualGenerator, model: Any, record: Any, *, quantile: float = QUANTILE,
                         margin: float = MARGIN, persistence: int = PERSISTENCE,
                         seeds: tuple[int, ...] | None = None, keep: list | None = None) -> Calibration:
    """Thresholds from nominal records simulated by ``model`` at ``record``'s sampling and noise level.

    ``model`` is anything with ``simulate(seed=, t_end=, dt=, snr_db=, parameters=)`` returning ``t``,
    ``inputs``, ``outputs`` and ``jump_times`` (a :class:`rpinn.elimination.model.Model`): each seed
    (default :data:`MODEL_SEEDS`, as many as needed for :data:`MODEL_MIN_JUMPS` input steps, at
    least :data:`MODEL_MIN_RECORDS`, just those when their inputs have no steps; all those given
    otherwise)
    gives a noise-free nominal record with the model's own input staircase, as long as the record
    (at most :data:`MODEL_MAX_SAMPLES` samples) at its sampling interval, with the generator's
    parameter values and estimator settings (:func:`diagnose` passes one whose windows are fixed for
    ``record``: :meth:`ResidualGenerator.for_record`); white noise of the standard deviation estimated on each signal of ``record``
    (:func:`kernels.noise_level`) is added. No sample of ``record`` enters the thresholds, so a fault
    anywhere in it is detected. ``keep``, a list: the ``(nominal record, residuals)`` pairs are
    appended to it (:func:`diagnose` calibrates the transient zones on them).

    Raises
    ------
    DataError
        A non-uniform record, or a model that cannot simulate (the message says why).
    """
    from . import kernels as K

    t, cols, _, path = generator.read(record)
    if len(t) < 3 or not K.is_uniform(t, 1e-3):
        raise DataError("the record is not uniformly sampled: cannot simulate nominal records like it",
                        file=path, fix="pass --calibrate NOMINAL.csv (a fault-free record)")
    dt = float((t[-1] - t[0]) / (len(t) - 1))
    n = min(len(t), MODEL_MAX_SAMPLES)
    sigma = {x: K.noise_level(cols[x], t)[0] for x in generator.orders}
    pieces, steps = [], 0
    for seed in (MODEL_SEEDS if seeds is None else seeds):
        if seeds is None and len(pieces) >= MODEL_MIN_RECORDS and (steps >= MODEL_MIN_JUMPS or steps == 0):
            break
        try:
            sim = model.simulate(seed=seed, t_end=n * dt, dt=dt, snr_db=float("inf"),
                                 parameters=dict(generator.parameters))
        except Exception as exc:  # a SimulationError, or a model without a simulation section
            raise DataError(f"cannot simulate nominal records to calibrate on ({exc})", file=path,
                            fix="pass --calibrate NOMINAL.csv (a fault-free record)") from None
        rng = np.random.default_rng(seed)
        signals = {**sim.inputs, **sim.outputs}
        noisy = {x: np.asarray(signals[x], dtype=float) + sigma.get(x, 0.0) * rng.standard_normal(len(sim.t))
                 for x in signals}
        jumps = sorted(float(j) for times in getattr(sim, "jump_times", {}).values() for j in times)
        steps += len(jumps)
        nominal = {"t": sim.t, "signals": noisy, "jump_times": jumps}
        pieces.append(generator.evaluate(nominal))
        if keep is not None:
            keep.append((nominal, pieces[-1]))
    res = _concatenate(pieces)
    noise = ", ".join(f"{x}={v:.3g}" for x, v in sigma.items())
    source = (f"{len(pieces)} nominal records simulated by the model ({len(pieces[0].t)} samples each at dt={dt:g}, "
              f"{steps} input steps, "
              f"noise estimated from {path or 'the data'}: {noise}); no sample of the record is used")
    return calibrate(res, source=source, **_rule(quantile, margin, persistence))


def _concatenate(pieces: list[Residuals]) -> Residuals:
    """One Residuals of several records (time shifted to follow each other) for a pooled calibration."""
    first = pieces[0]
    ts, shift = [], 0.0
    for p in pieces:
        ts.append(p.t - p.t[0] + shift)
        shift = float(ts[-1][-1]) + 1.0
    names = first.names
    full = lambda a, n: np.broadcast_to(np.asarray(a, dtype=float), (n,))
    scale = None
    if first.scale is not None:
        scale = {k: np.concatenate([full(p.scale[k], len(p.t)) for p in pieces]) for k in names}
    return Residuals(t=np.concatenate(ts), values={k: np.concatenate([p.values[k] for p in pieces]) for k in names},
                     valid={k: np.concatenate([p.valid[k] for p in pieces]) for k in names},
                     differentiator=first.differentiator, scale=scale, noise=first.noise,
                     noise_floored=first.noise_floored)


def calibrate_generator(generator: ResidualGenerator, *, nominal: Any = None, data: Any = None,
                        fault_free_until: float | None = None, quantile: float = QUANTILE,
                        margin: float = MARGIN, persistence: int = PERSISTENCE,
                        source: str | None = None) -> Calibration:
    """Thresholds from a separate fault-free record (``nominal``) or from the start of ``data``.

    Exactly one of ``nominal`` and ``fault_free_until`` (with ``data``) must be given.
    To calibrate and diagnose one record, :func:`diagnose` evaluates it once.
    """
    if (nominal is None) == (fault_free_until is None):
        raise DataError("give either a fault-free record or a fault-free initial window", where="calibration",
                        fix="pass --calibrate NOMINAL.csv, or --fault-free-until T")
    rule = _rule(quantile, margin, persistence)
    if nominal is not None:
        where = getattr(nominal, "path", None)
        return calibrate(generator.evaluate(nominal), source=source or f"fault-free record {where or '(in memory)'}",
                         **rule)
    if data is None:
        raise DataError("no data to take the fault-free window from", where="calibration",
                        fix="pass the data record")
    return _window_calibration(generator.evaluate(data), fault_free_until, rule,
                               source or _window_source(fault_free_until, None, False))


def diagnose(generator: ResidualGenerator, record: Any, calibration: Any = None, *,
             after: float | None = None, jump_times=None, quantile: float | None = None,
             margin: float | None = None, persistence: int | None = None,
             source: str | None = None, model: Any = None) -> FdiReport:
    """The whole FDI pipeline on one record: residuals (evaluated once), thresholds, alarms, isolation.

    Parameters
    ----------
    generator : ResidualGenerator
    record : DataSet or mapping
        The record to diagnose.
    calibration : Calibration, fault-free record, float or None
        Where the thresholds come from:

        - a :class:`~rpinn.elimination.fdi.thresholds.Calibration`: used as it is;
        - a fault-free record (DataSet or mapping): evaluated and calibrated on (the source
          names its ``path``);
        - a time ``T``: the record itself up to ``T`` is declared fault-free, and alarms are
          checked only after ``T``;
        - ``None`` (default) with a ``model``: nominal records simulated by the model at the
          record's sampling and noise level (:func:`calibrate_from_model`);
        - ``None`` without a model: the record up to the first
          :data:`DEFAULT_FAULT_FREE_FRACTION` (25 %), declared fault-free; the report says so and
          warns when that window does not look fault-free.
    after : float, optional
        Check alarms only for ``t > after`` (default: the end of the calibration window, if any).
    jump_times : optional
        Input jump times overriding the record's (for masking).
    quantile, margin, persistence : optional
        The threshold rule (:mod:`~rpinn.elimination.fdi.thresholds`; defaults 0.999, 2, 1) when
        thresholds are calibrated here.
    source : str, optional
        Description of the calibration data for the report (default: derived as above).
    model : optional
        A model that can ``simulate``: with ``calibration`` None, its nominal records give the
        thresholds; with a fault-free record, each ARR's threshold is raised to theirs where higher
        (one record shows only its own input steps); unused with a time or ready thresholds.

    Raises
    ------
    DataError
        A window end outside the record, too few fault-free samples, or a rule given with
        ready thresholds.
    """
    res = generator.evaluate(record, jump_times=jump_times)
    # calibration records are evaluated with this record's windows: the same smoothing, the same statistic
    same = generator.for_record(res.t, res.jump_times)
    notes: list[str] = []
    probed = None
    if not isinstance(calibration, (Calibration, numbers.Real)):
        # a window chosen from the data is shortened where the fault-free data show smoothing bias
        # (never with ready thresholds: they were made with the windows they were made with)
        probe = calibration if calibration is not None else (
            _first_model_record(same, model, record) if model is not None else None)
        if probe is not None:
            same, notes, probed = bias_checked(same, probe)
            if notes:
                res = same.evaluate(record, jump_times=jump_times)
    given = {k: v for k, v in (("quantile", quantile), ("margin", margin), ("persistence", persistence))
             if v is not None}
    rule = _rule(quantile, margin, persistence)
    sources: list[list] = []     # the fault-free records (and their residuals) the thresholds come from
    if isinstance(calibration, Calibration):
        if given:
            raise DataError(f"threshold rule {sorted(given)} given with ready thresholds", where="calibration",
                            fix="calibrate with the rule, or drop it")
        cal = calibration
    elif calibration is None and model is not None:
        sources.append([])
        cal = calibrate_from_model(same, model, record, keep=sources[-1], **rule)
    elif calibration is None or (isinstance(calibration, numbers.Real) and not isinstance(calibration, bool)):
        t0, t1 = float(res.t[0]), float(res.t[-1])
        until = t0 + DEFAULT_FAULT_FREE_FRACTION * (t1 - t0) if calibration is None else float(calibration)
        cal = _window_calibration(res, until, rule, source or _window_source(until, record, calibration is None))
        after = until if after is None else after
    else:
        where = getattr(calibration, "path", None)
        nominal = probed if probed is not None else same.evaluate(calibration)
        cal = calibrate(nominal, source=source or f"fault-free record {where or '(in memory)'}", **rule)
        cal.warnings.extend(_noise_mismatch(nominal, res))
        sources.append([(calibration, nominal)])
        if model is not None:
            sources.append([])
            cal = _with_model(cal, same, model, record, rule, keep=sources[-1])
            if not sources[-1]:
                sources.pop()
    if sources:   # where a fast transient inflates a record-wide threshold: zones with a shorter window
        cal = calibrate_transients(same, cal, sources)
    res = with_zones(same, res, record, cal)
    alarms = detect(res, cal, after=after)
    sig = FaultSignature.from_bundle(generator.bundle, generator.names)
    firsts = [a.first_alarm for a in alarms.values() if a.first_alarm is not None]
    unzoned = {k: (res.valid[k] & ~res.zones[k]) if res.zones and k in res.zones else res.valid[k] for k in res.names}
    react = reacting({k: res.statistic(k) for k in res.names if not alarms[k].alarm},
                     unzoned, res.t, min(firsts) if firsts else None,
                     {k: th.scale / 1.482602218505602 for k, th in cal.thresholds.items()}) if firsts else []
    diag = isolate({k: v.alarm for k, v in alarms.items()}, sig, react)
    return FdiReport(alarms=alarms, diagnosis=diag, calibration=cal, signature=sig, residuals=res,
                     parameters=dict(generator.parameters), checked_after=after, notes=notes)


def _with_model(cal: Calibration, generator: ResidualGenerator, model: Any, record: Any,
                rule: Mapping[str, Any], keep: list | None = None) -> Calibration:
    """A fault-free record's thresholds, each raised to that of the model's nominal records where higher.

    One fault-free record shows only its own input steps and their transients (a 1 s friction record:
    six steps, a few dozen independent windows): its 0.999-quantile misses larger transients of
    other records, whose smoothing bias the noise model does not cover. The model's nominal records
    (:func:`calibrate_from_model`) add more steps; the larger threshold of the two is kept per ARR.
    When the model cannot simulate them, the record's thresholds stay and the source says why.
    """
    try:
        extra = calibrate_from_model(generator, model, record, keep=keep, **rule)
    except DataError as exc:
        cal.source += f" (no nominal records simulated by the model: {exc.what})"
        return cal
    raised = sorted(n for n, th in cal.thresholds.items()
                    if n in extra.thresholds and extra.thresholds[n].threshold > th.threshold)
    thresholds = {n: (extra.thresholds[n] if n in raised else th) for n, th in cal.thresholds.items()}
    source = (f"{cal.source}, and {extra.source.split(' (')[0]} at the data's sampling and noise level: per ARR "
              f"the larger threshold ("
              + (f"the model's for {', '.join(raised)})" if raised else "the record's for all)"))
    return Calibration(thresholds=thresholds, quantile=cal.quantile, margin=cal.margin, persistence=cal.persistence,
                       source=source, normalised=cal.normalised, warnings=list(cal.warnings))


#: Noise levels of the calibration record and the data differing by more than this factor are reported.
NOISE_MISMATCH = 3.0


def _noise_mismatch(nominal: Residuals, data: Residuals) -> list[str]:
    """Warnings where the calibration record is much noisier or cleaner than the data (the smoothing bias
    relative to the noise, and with it the normalised statistic, then differs between the two)."""
    out = []
    for x, s_data in sorted((data.noise or {}).items()):
        s_cal = (nominal.noise or {}).get(x)
        if not s_cal or not s_data:
            continue
        ratio = s_data / s_cal
        if ratio > NOISE_MISMATCH or ratio < 1.0 / NOISE_MISMATCH:
            out.append(f"the noise on {x} is {ratio:.3g} x that of the calibration record: the thresholds may not "
                       "fit the data (calibrate on a record of the same noise level, or omit --calibrate to "
                       "calibrate on records simulated at the data's noise level)")
    return out


def normalised(report: FdiReport, name: str) -> np.ndarray:
    """``|r| / threshold`` of one ARR (NaN where masked), for plots; in its transient zones the short
    window's ``|r| / threshold``."""
    res = report.residuals
    r = np.abs(res.statistic(name)) / report.alarms[name].threshold
    out = np.where(res.valid[name], r, np.nan)
    tr = report.alarms[name].transient
    if tr is not None:
        z = res.zones[name]
        s = np.abs(res.short[name]) / tr["short_threshold"]
        out = np.where(z, np.where(res.short_valid[name], s, np.nan), out)
    return out
