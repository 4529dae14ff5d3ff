"""Input signals for simulation: constant, steps, piecewise, sine, chirp, PRBS and a CSV column.

Every signal is evaluated on the sample grid ``t_k = k*dt``. Piecewise-constant
signals (steps, piecewise, PRBS, a CSV column with ``interpolate: previous``)
change value only *on* grid points, are right-continuous (the sample at a jump
time carries the new value) and are held constant over each integration step,
so a fixed-step solver stays exact across the jumps and the recorded jump times
are exactly sample times. Smooth signals (sine, chirp, linear CSV) are also
evaluated at the step midpoints, as RK4 needs.

Random signals draw from the generator they are given (seeded by the caller), so
the same seed gives the same signal.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..arr import DataError, SimulationError

KINDS = ("constant", "steps", "piecewise", "sine", "chirp", "prbs", "csv")

# Maximal-length Fibonacci LFSR feedback taps (XOR), register length -> taps (1-based).
# Table of primitive trinomials/pentanomials, e.g. Xilinx XAPP052 (Alfke, 1996), Table 3.
LFSR_TAPS = {3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4), 9: (9, 5), 10: (10, 7),
             11: (11, 9), 12: (12, 6, 4, 1), 13: (13, 4, 3, 1), 14: (14, 5, 3, 1), 15: (15, 14), 16: (16, 15, 13, 4)}


@dataclass
class Grid:
    """The sample grid: ``t[k] = round(k*dt)`` for ``k < n``."""

    dt: float
    n: int

    @property
    def decimals(self) -> int:
        return max(12, 6 - int(math.floor(math.log10(self.dt))))

    @property
    def t(self) -> np.ndarray:
        return np.round(np.arange(self.n) * self.dt, self.decimals)

    def snap(self, time: float) -> int:
        """Index of the grid point nearest ``time``."""
        return int(round(time / self.dt))


@dataclass
class Signal:
    """A sampled input signal.

    ``values`` holds the right-continuous samples on the grid; ``mid`` the values
    at the step midpoints (``None`` for piecewise-constant signals) and ``spec``
    the fully resolved, JSON-able description (random draws included).
    """

    name: str
    kind: str
    values: np.ndarray
    piecewise_constant: bool
    spec: dict[str, Any]
    mid: np.ndarray | None = None
    jump_times: list[float] = field(default_factory=list)
    function: Any = None  # scalar t -> value (smooth signals), for adaptive solvers
    drive_noise: np.ndarray | None = None  # noise added to the applied signal, held over each step

    @property
    def applied(self) -> np.ndarray:
        """The samples of the signal that drives the system (with drive noise, if any)."""
        return self.values if self.drive_noise is None else self.values + self.drive_noise

    def stages(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Values at ``t_k``, ``t_k + dt/2`` and ``t_{k+1}`` (left limit) for each step ``k``."""
        if self.piecewise_constant:
            a, m, b = self.values, self.values[:-1], self.values[:-1]
        else:
            a, m, b = self.values, self.mid, self.values[1:]
        if self.drive_noise is not None:
            n = self.drive_noise
            a, m, b = a + n, m + n[:-1], b + n[:-1]
        return a, m, b

    def at(self, t: float, start: int) -> float:
        """Value at time ``t`` inside a segment without jumps that starts at sample ``start``."""
        if self.piecewise_constant:
            return float(self.values[start])
        return float(self.function(t))


def _err(model, where: str, what: str, fix: str) -> SimulationError:
    return SimulationError(what, file=model.path, where=where, fix=fix)


def _keys(model, raw: dict, allowed: tuple[str, ...], where: str) -> None:
    for k in raw:
        if k not in allowed:
            raise _err(model, f"{where}.{k}", f"unknown key {k!r} for a {raw.get('kind')} input",
                       f"allowed keys: {', '.join(allowed)}")


def _num(model, raw: dict, key: str, where: str, default=None, positive=False) -> float:
    v = raw.get(key, default)
    if v is None:
        raise _err(model, f"{where}.{key}", f"missing {key!r}", f"add {key}: VALUE to the input")
    try:
        x = float(v)
        if isinstance(v, bool):
            raise ValueError
    except (TypeError, ValueError):
        raise _err(model, f"{where}.{key}", f"{v!r} is not a number", "write a plain number") from None
    if not math.isfinite(x) or (positive and x <= 0):
        raise _err(model, f"{where}.{key}", f"{v!r} must be a finite{' positive' if positive else ''} number",
                   "write e.g. 0.1")
    return x


def _range(model, raw: dict, key: str, where: str, positive=False) -> tuple[float, float]:
    v = raw.get(key)
    fix = f"write {key}: [LOW, HIGH]"
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise _err(model, f"{where}.{key}", f"expected a range [low, high], got {v!r}", fix)
    lo = _num(model, {key: v[0]}, key, where, positive=positive)
    hi = _num(model, {key: v[1]}, key, where, positive=positive)
    if lo > hi:
        raise _err(model, f"{where}.{key}", f"low {lo} is above high {hi}", "swap them")
    return lo, hi


def make_signal(model, name: str, raw: Any, grid: Grid, rng: np.random.Generator) -> Signal:
    """Build the input ``name`` from its ``simulation.inputs`` entry."""
    where = f"simulation.inputs.{name}"
    if isinstance(raw, (int, float)) and not isinstance(raw, bool):
        raw = {"kind": "constant", "value": raw}
    if not isinstance(raw, dict):
        raise _err(model, where, f"expected a number or a mapping with 'kind', got {raw!r}",
                   f"write e.g. {{kind: sine, amplitude: 1, frequency: 2}}; kinds: {', '.join(KINDS)}")
    kind = raw.get("kind")
    if kind not in KINDS:
        raise _err(model, f"{where}.kind", f"unknown input kind {kind!r}", f"use one of {', '.join(KINDS)}")
    builder = globals()[f"_{kind}"]
    return builder(model, name, raw, grid, rng, where)


def _from_jumps(name, kind, levels, jump_idx, grid: Grid, spec) -> Signal:
    t = grid.t
    values = np.empty(grid.n)
    bounds = [0, *jump_idx, grid.n]
    for j, level in enumerate(levels):
        values[bounds[j]:bounds[j + 1]] = level
    jumps = [float(t[k]) for k, (a, b) in zip(jump_idx, zip(levels, levels[1:])) if a != b]
    return Signal(name, kind, values, True, spec, None, jumps)


def _constant(model, name, raw, grid, rng, where):
    _keys(model, raw, ("kind", "value"), where)
    v = _num(model, raw, "value", where)
    return _from_jumps(name, "constant", [v], [], grid, {"kind": "constant", "value": v})


def _steps(model, name, raw, grid, rng, where):
    """Random steps: levels uniform in ``levels``, each held a time uniform in ``hold``."""
    _keys(model, raw, ("kind", "levels", "hold", "order"), where)
    lo, hi = _range(model, raw, "levels", where)
    hlo, hhi = _range(model, raw, "hold", where, positive=True)
    order = raw.get("order", "random")
    if order not in ("random", "rising", "falling"):
        raise _err(model, f"{where}.order", f"unknown order {order!r}", "use random, rising or falling")
    if hlo < grid.dt:
        raise _err(model, f"{where}.hold", f"hold time {hlo} is shorter than the step dt = {grid.dt}",
                   "make the shortest hold at least one step long")
    holds, total, t_end = [], 0.0, grid.n * grid.dt
    while total < t_end:
        h = float(rng.uniform(hlo, hhi))
        holds.append(h)
        total += h
    levels = [float(v) for v in rng.uniform(lo, hi, size=len(holds))]
    if order == "rising":
        levels.sort()
    elif order == "falling":
        levels.sort(reverse=True)
    starts = np.cumsum(holds)[:-1]
    idx = sorted({grid.snap(s) for s in starts if 0 < grid.snap(s) < grid.n})
    levels = levels[:len(idx) + 1]
    spec = {"kind": "steps", "levels_range": [lo, hi], "hold_range": [hlo, hhi], "order": order,
            "levels": levels, "starts": [0.0] + [float(grid.t[k]) for k in idx]}
    return _from_jumps(name, "steps", levels, idx, grid, spec)


def _piecewise(model, name, raw, grid, rng, where):
    """Given levels ``values`` from the given ``times`` (the first time must be 0)."""
    _keys(model, raw, ("kind", "times", "values"), where)
    times, values = raw.get("times"), raw.get("values")
    if not isinstance(times, list) or not isinstance(values, list) or len(times) != len(values) or not times:
        raise _err(model, where, "times and values must be lists of the same, non-zero length",
                   "write e.g. {kind: piecewise, times: [0, 0.5], values: [1, 3]}")
    ts = [_num(model, {"times": x}, "times", where) for x in times]
    vs = [_num(model, {"values": x}, "values", where) for x in values]
    if ts[0] != 0 or any(b <= a for a, b in zip(ts, ts[1:])):
        raise _err(model, f"{where}.times", "times must start at 0 and increase strictly",
                   "write e.g. times: [0, 0.2, 0.5]")
    idx = [grid.snap(s) for s in ts[1:]]
    keep = [j for j, k in enumerate(idx) if 0 < k < grid.n]
    idx = [idx[j] for j in keep]
    levels = [vs[0]] + [vs[j + 1] for j in keep]
    return _from_jumps(name, "piecewise", levels, idx, grid, {"kind": "piecewise", "times": ts, "values": vs})


def _smooth(name, kind, fn, grid: Grid, spec) -> Signal:
    t = grid.t
    mid = t[:-1] + 0.5 * grid.dt
    return Signal(name, kind, fn(t), False, spec, fn(mid), [], lambda s: fn(np.float64(s)))


def _sine(model, name, raw, grid, rng, where):
    _keys(model, raw, ("kind", "amplitude", "frequency", "offset", "phase"), where)
    a = _num(model, raw, "amplitude", where)
    f = _num(model, raw, "frequency", where, positive=True)
    off = _num(model, raw, "offset", where, default=0.0)
    ph = _num(model, raw, "phase", where, default=0.0)
    spec = {"kind": "sine", "amplitude": a, "frequency": f, "offset": off, "phase": ph}
    return _smooth(name, "sine", lambda t: off + a * np.sin(2 * np.pi * f * t + ph), grid, spec)


def _chirp(model, name, raw, grid, rng, where):
    """Linear chirp: the frequency sweeps from ``f0`` at t = 0 to ``f1`` at ``duration`` (default t_end)."""
    _keys(model, raw, ("kind", "amplitude", "f0", "f1", "offset", "duration"), where)
    a = _num(model, raw, "amplitude", where)
    f0 = _num(model, raw, "f0", where)
    f1 = _num(model, raw, "f1", where)
    off = _num(model, raw, "offset", where, default=0.0)
    dur = _num(model, raw, "duration", where, default=grid.n * grid.dt, positive=True)
    k = (f1 - f0) / dur
    spec = {"kind": "chirp", "amplitude": a, "f0": f0, "f1": f1, "offset": off, "duration": dur}
    return _smooth(name, "chirp", lambda t: off + a * np.sin(2 * np.pi * (f0 * t + 0.5 * k * t * t)), grid, spec)


def lfsr_bits(order: int, state: int, count: int) -> list[int]:
    """``count`` output bits of the maximal-length Fibonacci LFSR of length ``order``.

    The sequence has period ``2**order - 1`` for every non-zero start ``state``.
    """
    taps = LFSR_TAPS[order]
    out = []
    for _ in range(count):
        out.append(state & 1)
        fb = 0
        for tap in taps:
            fb ^= (state >> (order - tap)) & 1
        state = (state >> 1) | (fb << (order - 1))
    return out


def _prbs(model, name, raw, grid, rng, where):
    """Pseudo-random binary sequence: an LFSR of ``register`` bits, one bit per ``period`` seconds."""
    _keys(model, raw, ("kind", "low", "high", "period", "register"), where)
    low = _num(model, raw, "low", where)
    high = _num(model, raw, "high", where)
    period = _num(model, raw, "period", where, positive=True)
    order = raw.get("register", 10)
    if order not in LFSR_TAPS:
        raise _err(model, f"{where}.register", f"register length {order!r} is not supported",
                   f"use one of {min(LFSR_TAPS)}..{max(LFSR_TAPS)}")
    if period < grid.dt:
        raise _err(model, f"{where}.period", f"bit period {period} is shorter than the step dt = {grid.dt}",
                   "make the period at least one step long")
    n_bits = int(math.ceil(grid.n * grid.dt / period)) + 1
    state = int(rng.integers(1, 2 ** order))
    bits = lfsr_bits(order, state, n_bits)
    idx_all = [grid.snap(j * period) for j in range(1, n_bits)]
    idx, levels = [], [high if bits[0] else low]
    for j, k in enumerate(idx_all, start=1):
        if 0 < k < grid.n and (not idx or k > idx[-1]):
            idx.append(k)
            levels.append(high if bits[j] else low)
    spec = {"kind": "prbs", "low": low, "high": high, "period": period, "register": order, "start_state": state}
    return _from_jumps(name, "prbs", levels, idx, grid, spec)


def _csv(model, name, raw, grid, rng, where):
    """A column of a CSV file (path relative to the model file), interpolated onto the grid."""
    from ..arr import read_table
    _keys(model, raw, ("kind", "file", "column", "time_column", "interpolate"), where)
    file = raw.get("file")
    if not isinstance(file, str):
        raise _err(model, f"{where}.file", "missing file name", "add file: inputs.csv")
    path = Path(file)
    if not path.is_absolute() and model.path:
        path = Path(model.path).parent / path
    column = str(raw.get("column", name))
    tcol = str(raw.get("time_column", "t"))
    interp = raw.get("interpolate", "linear")
    if interp not in ("linear", "previous"):
        raise _err(model, f"{where}.interpolate", f"unknown interpolation {interp!r}", "use linear or previous")
    try:
        header, cols = read_table(str(path))
    except DataError as exc:
        raise SimulationError(exc.what, file=exc.file, where=exc.where, fix=exc.fix) from None
    for c in (tcol, column):
        if c not in cols:
            raise SimulationError(f"no column {c!r} (columns: {', '.join(header)})", file=str(path),
                                  where=f"input {name}", fix=f"set {where}.column / time_column")
    ts, vs = cols[tcol], cols[column]
    bad = np.flatnonzero(np.diff(ts) <= 0)
    if bad.size:
        raise SimulationError(f"time is not strictly increasing at row {bad[0] + 2}", file=str(path),
                              where=f"column {tcol}", fix="sort the rows by time and remove duplicates")
    t = grid.t
    if ts[0] > t[0] or ts[-1] < t[-1]:
        raise SimulationError(f"the column covers t = {ts[0]:g}..{ts[-1]:g} s but the simulation needs "
                              f"{t[0]:g}..{t[-1]:g} s", file=str(path), where=f"column {column}",
                              fix="shorten t_end or extend the file")
    spec = {"kind": "csv", "file": str(file), "column": column, "time_column": tcol, "interpolate": interp}
    if interp == "linear":
        return _smooth(name, "csv", lambda s: np.interp(s, ts, vs), grid, spec)
    values = vs[np.searchsorted(ts, t, side="right") - 1]
    idx = [int(k) for k in np.flatnonzero(np.diff(values) != 0) + 1]
    levels = [float(values[0])] + [float(values[k]) for k in idx]
    return _from_jumps(name, "csv", levels, idx, grid, spec)
