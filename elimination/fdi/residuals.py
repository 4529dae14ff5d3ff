"""Residual generation: ARRs of a bundle evaluated on measured data.

>>> from rpinn.elimination.fdi.residuals import ResidualGenerator        # doctest: +SKIP
>>> gen = ResidualGenerator(bundle, {"alpha": 200.0, "b1": 0.01})        # doctest: +SKIP
>>> res = gen.evaluate(data)       # res.values["ARR1"], res.valid["ARR1"]  # doctest: +SKIP

The residual of ``ARR: expr = 0`` at time ``t`` is ``expr`` evaluated on the
jets estimated from the samples (values and derivatives, by a swappable
:class:`~rpinn.elimination.fdi.differentiators.Differentiator`). It is ~0 on
fault-free data up to noise and derivative-estimation error. Near an input
jump an input's derivative does not exist and smoothing estimates are biased,
so every residual is *masked* there (``valid`` False), never reported as an
alarm; the same holds for the first and last few samples where the estimates
are extrapolated. Jump times come from the data set (simulation sidecar), from
the caller, or are detected in the input columns.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..arr import ArrBundle
from ..arr import DataError, FormatError, detect_jumps
from . import kernels as K
from .differentiators import Differentiator, make_differentiator
from .evaluate import BLOCK, CompiledArr
from .sensitivity import partial


@dataclass
class Residuals:
    """Residuals of several ARRs on one record.

    Attributes
    ----------
    t : ndarray
        Sample times.
    values : dict
        ARR name -> residual array (same length as ``t``).
    valid : dict
        ARR name -> boolean array, False where the residual is masked (input
        jumps, record edges, non-finite estimates).
    jump_times : list of float
        Input jump times used for masking.
    jump_source : str
        Where the jump times came from (``data``, ``given``, ``detected in U``, ``none``).
    differentiator : dict
        Description of the differentiator used.
    """

    t: np.ndarray
    values: dict[str, np.ndarray]
    valid: dict[str, np.ndarray]
    jump_times: list[float] = field(default_factory=list)
    jump_source: str = "none"
    differentiator: dict[str, Any] = field(default_factory=dict)
    scale: dict[str, np.ndarray] | None = None
    noise: dict[str, float] | None = None
    #: signals whose estimated noise was below ``kernels.NOISE_FLOOR`` x their peak (noise-free data)
    noise_floored: list[str] = field(default_factory=list)
    #: ARR name -> transient zones (:mod:`~rpinn.elimination.fdi.transients`): where the window's smoothing
    #: bias exceeds the noise; there the statistic at the short window (``short``, ``short_valid``) decides
    zones: dict[str, np.ndarray] | None = None
    short: dict[str, np.ndarray] | None = None
    short_valid: dict[str, np.ndarray] | None = None
    short_window: dict[str, int] | None = None

    @property
    def names(self) -> list[str]:
        return list(self.values)

    @property
    def normalised(self) -> bool:
        return self.scale is not None

    def statistic(self, name: str) -> np.ndarray:
        """What thresholds apply to: ``r / σ_r`` when normalised, else the raw residual ``r``."""
        if self.scale is None:
            return self.values[name]
        return K.normalise(self.values[name], self.scale[name], self.valid[name])

    def masked_fraction(self, name: str) -> float:
        return float(1.0 - np.mean(self.valid[name]))


def parameter_values(bundle: ArrBundle, given: Mapping[str, float] | None = None) -> dict[str, float]:
    """Parameter values: ``given`` overrides the bundle's ``true`` values; unknown names are an error."""
    known = {p["name"]: p for p in bundle.parameters}
    out = {n: float(p["true"]) for n, p in known.items() if p.get("true") is not None}
    for name, value in sorted((given or {}).items()):
        if name not in known:
            raise FormatError(f"parameter {name!r} is not a parameter of {bundle.system}",
                              where="parameters", fix=f"use one of: {', '.join(sorted(known)) or '(none)'}")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise FormatError(f"parameter {name!r} has non-numeric value {value!r}", where="parameters",
                              fix="give a number") from None
        if not np.isfinite(v):
            raise FormatError(f"parameter {name!r} is {v!r}", where="parameters", fix="give a finite number")
        out[name] = v
    return out


def _columns(data: Any) -> tuple[np.ndarray, dict[str, np.ndarray], list[float] | None, str | None]:
    """(t, columns, jump_times or None, path) of a DataSet-like object or a mapping with key 't'."""
    if isinstance(data, Mapping):
        if "t" not in data:
            raise DataError("no time column 't'", fix="pass a mapping with a 't' array and one array per signal")
        if isinstance(data.get("signals"), Mapping):  # unambiguous form: any signal name allowed
            cols = dict(data["signals"])
        else:  # flat form: 't' and 'jump_times' are reserved keys
            cols = {k: v for k, v in data.items() if k not in ("t", "jump_times")}
        jumps = data.get("jump_times")
        return np.asarray(data["t"], dtype=float), cols, (list(jumps) if jumps is not None else None), None
    t = getattr(data, "t", None)
    if t is None:
        raise DataError(f"cannot read data from a {type(data).__name__}",
                        fix="pass a DataSet (rpinn.elimination.arr.load_data) or a dict with 't'")
    cols: dict[str, np.ndarray] = {}
    for group in ("outputs", "inputs"):
        part = getattr(data, group, None) or {}
        cols.update(dict(part))
    jumps = getattr(data, "jump_times", None)
    if isinstance(jumps, Mapping):  # DataSet: input name -> jump times (sidecar, or detected by load_data)
        jumps = sorted({float(x) for times in jumps.values() for x in times})
    return (np.asarray(t, dtype=float), cols, (list(jumps) if jumps is not None else None),
            getattr(data, "path", None))


#: Largest signal magnitude accepted (polynomial ARRs of degree ~5 in the signals and their derivatives
#: overflow double precision well before 1e308).
MAX_MAGNITUDE = 1e30


class ResidualGenerator:
    """Evaluate the ARRs of a bundle on data.

    Parameters
    ----------
    bundle : ArrBundle
        The ARRs (``rpinn derive --format json``).
    parameters : mapping, optional
        Parameter values; missing ones fall back to the bundle's ``true``
        values (e.g. a simulated benchmark). Pass the ``parameters`` of a
        ``rpinn learn`` result to use learned values.
    arrs : sequence of str, optional
        Names of the ARRs to evaluate (default: all, in bundle order).
    differentiator : str or Differentiator, optional
        ``savgol`` (default), ``spline``, or an instance.
    block : int
        Samples per evaluation block.
    normalise : bool
        Divide each residual by its first-order noise standard deviation
        ``σ_r(t) = sqrt(Σ_x σ_x² gᵀ M g)`` (``g`` the residual's gradient with
        respect to the jets of signal ``x``, ``M`` the covariance of the jet
        estimates under unit white noise, ``σ_x`` the noise level estimated
        from the samples), so that one threshold fits every operating point;
        ``σ_r`` is floored at a quarter of its median over the record (where the
        linearisation predicts almost no noise). Needs a differentiator that
        knows its noise covariance (savgol); ignored otherwise.
    output_steps : bool
        Also mask around steps detected (:func:`rpinn.elimination.arr.detect_jumps`) in the outputs
        that the model lets jump: continuity 0 in the bundle's ``model.continuity`` (an output of a
        variable no equation keeps continuous, e.g. ``three_tank``'s sensor ``y3`` of the unmeasured
        staircase inflow ``q0``, or ``dc_motor``'s torque sensor of the stepping load). Such a step
        breaks every local fit across it like an input jump does. A step in an output the model keeps
        continuous is not masked: it is a fault. The report's jump source says where steps were found.

    Raises
    ------
    FormatError
        Unknown ARR name, unknown parameter, or a parameter without a value.
    """

    def __init__(self, bundle: ArrBundle, parameters: Mapping[str, float] | None = None, *,
                 arrs: Sequence[str] | None = None, differentiator: str | Differentiator | None = None,
                 block: int = BLOCK, normalise: bool = True, output_steps: bool = True):
        self.bundle = bundle
        names = [a.name for a in bundle.arrs]
        if not names:
            raise FormatError(f"bundle for {bundle.system} has no ARRs", fix="the model has no redundancy to test")
        if arrs is None:
            chosen = names
        else:
            chosen = list(dict.fromkeys(arrs))
            bad = [a for a in chosen if a not in names]
            if bad:
                raise FormatError(f"no ARR named {', '.join(map(repr, bad))}", where="--arrs",
                                  fix=f"use some of: {', '.join(names)}")
        self.arrs = [bundle.arr(n) for n in chosen]
        self.parameters = parameter_values(bundle, parameters)
        self.compiled = {a.name: CompiledArr(a.name, a.expr, self.parameters, bundle.constants, block=block)
                         for a in self.arrs}
        self.partials: dict[str, dict[tuple[str, int], CompiledArr]] = {}
        for a in self.arrs:
            parts = {}
            for jet in self.compiled[a.name].jets:
                d = partial(a.expr, jet)
                if d is not None:
                    parts[jet] = CompiledArr(f"{a.name}/d{jet[0]}_{jet[1]}", d, self.parameters, bundle.constants,
                                             block=block)
            self.partials[a.name] = parts
        self.differentiator = make_differentiator(differentiator)
        self.normalise = bool(normalise)
        self.orders = _orders(self.compiled.values())
        self.differentiator.check_orders(self.orders)
        # ARRs needing different estimator settings (e.g. the Savitzky-Golay degree follows each ARR's own
        # highest order) get their jets from their own configured differentiator; groups share one pass.
        groups: dict[str, tuple[Differentiator, list[str]]] = {}
        for a in self.arrs:
            d = self.differentiator.for_orders(_orders([self.compiled[a.name]]))
            key = repr((sorted(d.describe().items()), getattr(d, "order", None)))
            groups.setdefault(key, (d, []))[1].append(a.name)
        self.groups = [(d, names_, _orders(self.compiled[n] for n in names_)) for d, names_ in groups.values()]
        self.inputs = [s for s in bundle.signal_names("input")]
        #: outputs the model lets jump (continuity 0 in the bundle's model section: they measure a
        #: variable that no equation keeps continuous): their steps are masked like input jumps
        cont = (bundle.model or {}).get("continuity", {}) or {}
        self.measured = sorted(x for x in self.orders if x not in self.inputs and cont.get(x) == 0)
        self.output_steps = bool(output_steps)

    def for_record(self, t: Any, jump_times: Iterable[float]) -> "ResidualGenerator":
        """A copy with every record-dependent estimator setting (the default window) fixed for the record
        ``t`` with input jumps ``jump_times``: other records evaluated with it (calibration records) get
        the same windows, so their statistic is comparable with this record's (the smoothing bias grows
        with the window)."""
        pinned = copy.copy(self)
        t = np.asarray(t, dtype=float)
        jumps = sorted(float(x) for x in jump_times)
        pinned.groups = [(d.for_record(t, jumps), names, orders) for d, names, orders in self.groups]
        return pinned

    def group_of(self, name: str) -> tuple[Differentiator, list[str], dict[str, int]]:
        """(differentiator, ARR names, signal orders) of the group that evaluates ARR ``name``."""
        for g in self.groups:
            if name in g[1]:
                return g
        raise FormatError(f"no ARR named {name!r} in this generator", fix=f"use one of {', '.join(self.names)}")

    @property
    def names(self) -> list[str]:
        return [a.name for a in self.arrs]

    def read(self, data: Any) -> tuple[np.ndarray, dict[str, np.ndarray], list[float] | None, str | None]:
        """``(t, columns, jump_times or None, path)`` of a record, checked (the columns the ARRs need)."""
        return self._read(data)

    def _read(self, data: Any) -> tuple[np.ndarray, dict[str, np.ndarray], list[float] | None, str | None]:
        t, cols, jumps, path = _columns(data)
        if t.ndim != 1:
            raise DataError("time column must be 1-D", file=path, where="t", fix="one time stamp per row")
        needed = sorted(set(self.orders) | set(self.inputs))
        for name in needed:
            if name not in cols:
                raise DataError(f"no column {name!r} (needed by the ARRs)", file=path, where=f"column {name}",
                                fix=f"add a column {name!r}; the data have {', '.join(sorted(cols)) or 'none'}")
            x = np.asarray(cols[name], dtype=float)
            if x.shape != t.shape:
                raise DataError(f"column {name!r} has {x.shape[0] if x.ndim else 0} rows, t has {len(t)}",
                                file=path, where=f"column {name}", fix="give every column one value per time stamp")
            bad = np.flatnonzero(~np.isfinite(x))
            if len(bad):
                raise DataError(f"column {name!r} has a non-finite value at row {int(bad[0]) + 1}", file=path,
                                where=f"column {name}", fix="remove or interpolate NaN/inf samples")
            peak = float(np.max(np.abs(x))) if len(x) else 0.0
            if peak > MAX_MAGNITUDE:
                raise DataError(f"column {name!r} has values of magnitude {peak:.3g}: the ARR polynomials and "
                                "their derivatives overflow double precision", file=path, where=f"column {name}",
                                fix=f"give the data in units where they stay below {MAX_MAGNITUDE:g}")
            cols[name] = x
        return t, cols, jumps, path

    def jets(self, data: Any, arr: str | None = None) -> dict[tuple[str, int], np.ndarray]:
        """The estimated jets one ARR needs (``arr``; may be omitted when all ARRs share one estimator)."""
        t, cols, jumps, _ = self._read(data)
        if arr is None:
            if len(self.groups) > 1:
                raise FormatError("the ARRs use differently configured estimators", where="jets",
                                  fix="name the ARR: jets(data, arr=NAME)")
            diff, _names, orders = self.groups[0]
        else:
            diff, _names, orders = self.group_of(arr)
        return diff.for_record(t, jumps or []).jets(t, cols, orders, jumps or [])

    def evaluate(self, data: Any, *, jump_times: Iterable[float] | None = None,
                 noise_levels: Mapping[str, tuple[float, bool]] | None = None) -> Residuals:
        """Residuals of the chosen ARRs on ``data``.

        ``data`` is a :class:`~rpinn.elimination.arr.DataSet`, a mapping
        ``{"t": times, "signals": {name: array}, "jump_times": [...]}`` (any
        signal name), or a flat mapping ``{"t": times, name: array, …}`` in
        which ``t`` and ``jump_times`` are reserved.

        ``jump_times`` overrides the data's jump times; when neither is known
        the input columns are scanned for steps (:func:`rpinn.elimination.arr.detect_jumps`). Steps detected
        in the outputs are added to either (``output_steps``).
        """
        t, cols, data_jumps, path = self._read(data)
        if jump_times is not None:
            jumps, source = sorted(float(x) for x in jump_times), "given"
        elif data_jumps is not None:
            jumps, source = sorted(float(x) for x in data_jumps), "data"
        elif self.inputs:
            found = sorted({j for u in self.inputs for j in detect_jumps(t, cols[u])})
            jumps, source = found, f"detected in {', '.join(self.inputs)}"
        else:
            jumps, source = [], "none"
        if self.output_steps:
            steps = {y: detect_jumps(t, cols[y]) for y in self.measured}
            found = sorted({j for v in steps.values() for j in v} - set(jumps))
            if found:
                jumps = sorted(set(jumps) | set(found))
                source += f"; steps detected in {', '.join(y for y in self.measured if steps[y])}"
        values, valid, scale_all, noise = {}, {}, {}, None
        floored: list[str] = []
        groups = [(d.for_record(t, jumps), names, orders) for d, names, orders in self.groups]
        for diff, names, orders in groups:
            try:
                jets = diff.jets(t, cols, orders, jumps)
            except DataError as exc:
                raise exc.with_file(path) if path else exc
            base = diff.valid(t, jumps, orders)
            for name in names:
                with np.errstate(all="ignore"):
                    r = self.compiled[name](jets, n=len(t))
                values[name] = r
                valid[name] = base & np.isfinite(r)
            cov = diff.unit_covariance(t, orders) if (self.normalise and scale_all is not None) else None
            if cov is None:  # normalisation is all or nothing across the ARRs
                scale_all = None
                continue
            if noise is None:  # ``noise_levels`` given: a record evaluated in chunks (fdi.chunked) pins them
                levels = ({x: tuple(noise_levels[x]) for x in self.orders} if noise_levels is not None
                          else {x: K.noise_level(cols[x], t) for x in self.orders})
                noise = {x: v[0] for x, v in levels.items()}
                floored = [x for x, v in levels.items() if v[1]]
            covs = {x: cov for x in orders}
            for name in names:
                with np.errstate(all="ignore"):
                    g = {j: p(jets, n=len(t)) for j, p in self.partials[name].items()}
                    scale_all[name] = K.residual_scale(g, noise, covs) if g else np.zeros(len(t))
        values = {n: values[n] for n in self.names}
        valid = {n: valid[n] for n in self.names}
        desc = groups[0][0].resolved(len(t), groups[0][2])
        if len(groups) > 1:
            per = {n: d.resolved(len(t), o) for d, names, o in groups for n in names}
            for key in desc:
                vals = {n: per[n].get(key) for n in self.names}
                if len(set(map(repr, vals.values()))) > 1:
                    desc[key] = vals
        return Residuals(t=t, values=values, valid=valid, jump_times=jumps, jump_source=source,
                         differentiator=desc, scale=scale_all if scale_all else None,
                         noise=noise if scale_all else None, noise_floored=floored if scale_all else [])


def _orders(compiled: Iterable[CompiledArr]) -> dict[str, int]:
    """Highest order of each signal over some compiled ARRs."""
    orders: dict[str, int] = {}
    for c in compiled:
        for name, d in c.jets:
            orders[name] = max(orders.get(name, 0), d)
    return dict(sorted(orders.items()))


def parameters_from_result(source: str | Mapping[str, Any]) -> dict[str, float]:
    """Parameter values from a ``rpinn learn`` result (``{"parameters": {NAME: {"estimate": x}}}``).

    Also accepts ``{"parameters": {NAME: x}}`` and a flat ``{NAME: x}``.

    Raises
    ------
    FormatError
        Unreadable file, or an entry without a numeric estimate (naming it).
    """
    import json

    path = None
    if isinstance(source, Mapping):
        d: Any = source
    else:
        path = str(source)
        try:
            with open(path) as fh:
                d = json.load(fh)
        except FileNotFoundError:
            raise FormatError("file not found", file=path, fix="give the result.json written by `rpinn learn`") from None
        except (OSError, ValueError) as exc:
            raise FormatError(f"cannot read the result ({exc})", file=path,
                              fix="give the result.json written by `rpinn learn`") from None
    pars = d.get("parameters", d) if isinstance(d, Mapping) else None
    if not isinstance(pars, Mapping):
        raise FormatError("no 'parameters' object", file=path, fix="give the result.json written by `rpinn learn`")
    out = {}
    for name, v in pars.items():
        value = v.get("estimate") if isinstance(v, Mapping) else v
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise FormatError(f"parameter {name!r} has no finite estimate ({value!r})", file=path,
                              where=f"parameters.{name}", fix="re-run `rpinn learn`, or give --param NAME=VALUE")
        out[str(name)] = float(value)
    return out
