"""Export a residual generator as a standalone Python module (numpy only).

The written module contains

- the numerical kernels of :mod:`rpinn.elimination.fdi.kernels`, copied
  verbatim (the same derivative estimation, masking and alarm code as the
  library);
- one straight-line function per ARR, the very source the library compiles and
  runs (:func:`rpinn.elimination.fdi.evaluate.emit`), with the parameter and
  constant values folded in;
- the thresholds and the fault signature matrix when given.

Identifiers in the module are fixed by rpinn and never derived from model
names: signals are addressed by position and their names occur only as string
literals, so a model variable called ``t``, ``np`` or ``evaluate`` cannot
shadow anything. The module raises ``ValueError``/``KeyError`` on bad input
(it cannot depend on rpinn's exception classes), never prints and continues.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from ..arr import FormatError
from . import kernels
from ..arr import jumps
from .differentiators import SavitzkyGolay
from .isolation import FaultSignature
from .residuals import ResidualGenerator
from .thresholds import Calibration

_DRIVER = '''

def _blocked(fn, n_work, coef, xs, n, block=BLOCK):
    out = np.empty(n)
    work = [np.empty(block) for _ in range(n_work)]
    rows = np.empty((len(coef), block))
    for s in range(0, n, block):
        e = min(s + block, n)
        if e - s == block:
            fn([x[s:e] for x in xs], out[s:e], work, rows, coef)
        else:
            m = e - s
            fn([x[s:e] for x in xs], out[s:e], [w[:m] for w in work], np.empty((len(coef), m)), coef)
    return out


def evaluate(jets, names=None):
    """Residual arrays ``{ARR: array}`` from jets ``{(signal, order): array}`` (all of equal length)."""
    out = {}
    for name in (ARRS if names is None else names):
        if name not in _PROGRAMS:
            raise KeyError(f"no ARR named {name!r}; this module has {', '.join(ARRS)}")
        fn, n_work, needed, coef = _PROGRAMS[name]
        missing = [j for j in needed if j not in jets]
        if missing:
            raise KeyError(f"{name} needs jets {missing}")
        xs = [np.asarray(jets[j], dtype=float) for j in needed]
        n = len(xs[0]) if xs else len(next(iter(jets.values())))
        if any(x.shape != (n,) for x in xs):
            raise ValueError("jet arrays must be 1-D and of equal length")
        out[name] = _blocked(fn, n_work, coef, xs, n)
    return out


def _check(t, signals):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be a strictly increasing 1-D array")
    cols = {}
    for name in ORDERS:
        if name not in signals:
            raise KeyError(f"no signal {name!r}; the ARRs need {', '.join(ORDERS)}")
        x = np.asarray(signals[name], dtype=float)
        if x.shape != t.shape or not np.all(np.isfinite(x)):
            raise ValueError(f"signal {name!r} must be finite and have one value per time stamp")
        cols[name] = x
    return t, cols


def _window(t, jump_times, group):
    order = max(group["orders"].values(), default=0)
    return DIFFERENTIATOR["window"] or default_window(t, jump_times, group["degree"], order)


def _jumps(t, cols, given):
    """Input jumps (``given``, or detected in the inputs), and steps detected in the outputs the model
    lets jump (STEP_OUTPUTS), as the library's ResidualGenerator does."""
    jumps = (sorted(float(j) for j in given) if given is not None
             else sorted({j for u in INPUTS for j in detect_jumps(t, cols[u])}))
    steps = sorted({j for y in STEP_OUTPUTS for j in detect_jumps(t, cols[y])} - set(jumps))
    return sorted(set(jumps) | set(steps)) if steps else jumps


def estimate_jets(t, signals, arr):
    """Jets ARR ``arr`` needs, by the exported Savitzky-Golay differentiator."""
    if DIFFERENTIATOR is None:
        raise ValueError("exported without a differentiator: estimate the jets yourself and call evaluate()")
    t, cols = _check(t, signals)
    group = next(g for g in GROUPS if arr in g["arrs"])
    jump_times = _jumps(t, cols, None)
    window = _window(t, jump_times, group)
    if len(t) < window:
        raise ValueError(f"record has {len(t)} samples, fewer than the window of {window}")
    return savgol_jets(t, cols, group["orders"], window, group["degree"])


def residuals(t, signals, jump_times=None):
    """``(values, valid, statistic)``: residual arrays, masks and the thresholded statistic ``{ARR: array}``.

    ``statistic`` is the residual divided by its noise standard deviation when
    NORMALISE is true, else the residual itself. ``jump_times`` are the input
    jump times (detected in the inputs when None).
    """
    if DIFFERENTIATOR is None:
        raise ValueError("exported without a differentiator: estimate the jets yourself and call evaluate()")
    t, cols = _check(t, signals)
    jump_times = _jumps(t, cols, jump_times)
    sigmas = {x: noise_level(cols[x], t)[0] for x in ORDERS} if NORMALISE else None
    values, valid, statistic = {}, {}, {}
    for group in GROUPS:
        window = _window(t, jump_times, group)
        if len(t) < window:
            raise ValueError(f"record has {len(t)} samples, fewer than the window of {window}")
        jets = savgol_jets(t, cols, group["orders"], window, group["degree"])
        base = savgol_valid(t, list(jump_times), window)
        values.update(evaluate(jets, group["arrs"]))
        for name in group["arrs"]:
            valid[name] = base & np.isfinite(values[name])
        if not NORMALISE:
            continue
        cov = savgol_unit_covariance(t, window, group["degree"], max(group["orders"].values()))
        for name in group["arrs"]:
            g = {}
            for jet, (fn, n_work, needed, coef) in _PARTIALS[name].items():
                g[jet] = _blocked(fn, n_work, coef, [jets[j] for j in needed], len(t))
            scale = residual_scale(g, sigmas, {x: cov for x in group["orders"]}) if g else np.zeros(len(t))
            statistic[name] = normalise(values[name], scale, valid[name])
    values = {n: values[n] for n in ARRS}
    valid = {n: valid[n] for n in ARRS}
    return values, valid, ({n: statistic[n] for n in ARRS} if NORMALISE else values)


def detect(t, signals, jump_times=None):
    """``{ARR: {"alarm", "first_alarm", "threshold"}}`` against the exported thresholds."""
    if THRESHOLDS is None:
        raise ValueError("exported without thresholds: calibrate in rpinn and export again")
    values, valid, statistic = residuals(t, signals, jump_times)
    t = np.asarray(t, dtype=float)
    out = {}
    for name in ARRS:
        first = first_alarm(t, statistic[name], valid[name], THRESHOLDS[name], PERSISTENCE)
        out[name] = {"alarm": first is not None, "first_alarm": first, "threshold": THRESHOLDS[name]}
    return out


def diagnose(alarmed):
    """Single-fault diagnosis of a set of alarmed ARR names: faults whose signature equals it,
    else the faults every alarmed ARR is sensitive to."""
    pattern = frozenset(alarmed)
    if not pattern:
        return []
    exact = [f for f in FAULTS if SIGNATURE[f] == pattern]
    return exact or [f for f in FAULTS if pattern <= SIGNATURE[f]]
'''


def _kernel_source() -> str:
    """The kernels module's code, then the one jump detector's (both numpy only), import lines dropped."""
    parts = []
    for mod in (kernels, jumps):
        text = Path(mod.__file__).read_text()
        start = text.index("\nimport ")
        body = text[start + 1:]
        parts.append(body.replace("__all__", "_exported_all"))
    return "\n\n".join(parts)


def export_python(generator: ResidualGenerator, calibration: Calibration | None = None) -> str:
    """Source of a standalone numpy-only module reproducing ``generator`` (and ``calibration``).

    Raises
    ------
    FormatError
        If the calibration does not cover the generator's ARRs.
    """
    diff = generator.differentiator
    normalise = generator.normalise and isinstance(diff, SavitzkyGolay)
    if isinstance(diff, SavitzkyGolay):
        dspec: Any = {"name": "savgol", "window": diff.window}
        groups: Any = [{"degree": d.effective_degree(orders), "orders": dict(orders), "arrs": list(names)}
                       for d, names, orders in generator.groups]
    else:
        dspec, groups = None, []
    if calibration is not None:
        missing = [n for n in generator.names if n not in calibration.thresholds]
        if missing:
            raise FormatError(f"calibration has no threshold for {', '.join(missing)}", where="export",
                              fix="calibrate the same ARRs you export")
        thresholds: Any = {n: calibration.thresholds[n].record_wide for n in generator.names}
        persistence = calibration.persistence
    else:
        thresholds, persistence = None, 1
    sig = FaultSignature.from_bundle(generator.bundle, generator.names)
    b = generator.bundle
    head = [
        f'"""Standalone ARR residual generator for {re.sub(r"[^A-Za-z0-9_ .-]", "?", b.system)} (numpy only).',
        "",
        f"Generated by rpinn from an ARR bundle (method {re.sub(r'[^A-Za-z0-9_ .-]', '?', b.method)}). Do not edit: re-export instead.",
        "Parameter values are folded into the coefficients: "
        + ", ".join(f"{k} = {v!r}" for k, v in generator.parameters.items()) + "." if generator.parameters
        else "The ARRs have no unknown parameters.",
        "",
        "Use: residuals(t, signals) -> (values, valid, statistic); detect(t, signals); evaluate(jets);",
        "diagnose(alarmed).",
        "Model names appear only as string keys, never as identifiers.",
        '"""',
    ]
    body = [_kernel_source().rstrip("\n"), "", "", "_np = np", f"BLOCK = {generator.compiled[generator.names[0]].block}",
            f"SYSTEM = {b.system!r}",
            f"ARRS = {list(generator.names)!r}",
            f"INPUTS = {list(generator.inputs)!r}",
            f"STEP_OUTPUTS = {list(generator.measured) if generator.output_steps else []!r}",
            f"ORDERS = {dict(generator.orders)!r}",
            f"PARAMETERS = {dict(generator.parameters)!r}",
            f"DIFFERENTIATOR = {dspec!r}",
            f"GROUPS = {groups!r}",
            f"THRESHOLDS = {thresholds!r}",
            f"PERSISTENCE = {persistence!r}",
            f"NORMALISE = {normalise!r}",
            f"FAULTS = {list(sig.faults)!r}",
            "SIGNATURE = {" + ", ".join(f"{f!r}: frozenset({sorted(sig.sensitive[f])!r})" for f in sig.faults) + "}",
            f"TEXT = {({n: generator.bundle.arr(n).text for n in generator.names})!r}",
            ""]
    programs, partials = [], []
    for i, name in enumerate(generator.names):
        comp = generator.compiled[name]
        src = comp.source.replace("def _arr(", f"def _arr_{i}(", 1)
        body.append(f"# {name}: {re.sub(r'[^ -~]', '?', generator.bundle.arr(name).text)[:200]}")
        body.append(src)
        body.append(f"_C_{i} = np.array({list(comp.coefficients)!r}, dtype=float)")
        programs.append(f"    {name!r}: (_arr_{i}, {comp.n_work}, {list(comp.jets)!r}, _C_{i}),")
        entries = []
        for j, (jet, p) in enumerate(generator.partials[name].items() if normalise else ()):
            body.append(p.source.replace("def _arr(", f"def _arr_{i}_d{j}(", 1))
            body.append(f"_C_{i}_d{j} = np.array({list(p.coefficients)!r}, dtype=float)")
            entries.append(f"{jet!r}: (_arr_{i}_d{j}, {p.n_work}, {list(p.jets)!r}, _C_{i}_d{j})")
        partials.append(f"    {name!r}: {{{', '.join(entries)}}},")
    body.append("_PROGRAMS = {\n" + "\n".join(programs) + "\n}")
    body.append("_PARTIALS = {\n" + "\n".join(partials) + "\n}")
    return "\n".join(head) + "\n" + "\n".join(body) + _DRIVER
