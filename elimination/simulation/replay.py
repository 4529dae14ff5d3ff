"""Replay a model on a measured record: the compiled simulator driven by the sampled inputs.

:class:`Replay` rebuilds each input as a :class:`~.inputs.Signal` on the record's uniform grid
from its samples and runs the compiled system (:mod:`.compile`, :mod:`.solvers`, DAEs
included: the algebraic blocks are solved at every stage) for given parameter values and
initial states, returning the model's outputs at the sample times. It is the forward model of
the output-error refinement (:mod:`.refine`).

Input reconstruction
--------------------
* An input with jump times (``data.jump_times[u]`` non-empty) is piecewise constant and
  right-continuous, like the simulator's own step signals. If every segment between jumps is
  flat within the input's noise level (its sample spread at most 1.5 times the robust noise
  estimate of :func:`rpinn.elimination.fdi.kernels.noise_sigma`, plus a relative 1e-9), the
  segment is replaced by the mean of its samples (``"levels"``: the measurement noise of a
  step input averages out instead of driving the model); otherwise the samples are held
  (``"hold"``, zero-order hold).
* An input without jumps is interpolated linearly between samples (``"linear"``, the
  midpoint values RK4 needs are the averages of neighbouring samples).

An algebraic variable that the model's ``simulation.inputs`` drives (no equation determines
it, e.g. the three-tank inflow ``q0``) is taken from ``data.inputs`` when present, else from an
output that measures it directly (``y3: q0``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..arr import DataError, SimulationError
from .compile import NumericFailure, compile_model
from .inputs import Grid, Signal
from .solvers import rk4, scipy_ivp
from .spec import resolve_spec

NUMERIC_ERRORS = (ZeroDivisionError, OverflowError, ValueError, FloatingPointError, NumericFailure,
                  SimulationError, np.linalg.LinAlgError)


class ReplayFailure(Exception):
    """The simulation failed at a trial point; ``k`` is the first sample that is not valid."""

    def __init__(self, k: int, why: str):
        super().__init__(why)
        self.k = k


def noise_level(x, t=None) -> float:
    """Robust white-noise standard deviation of a sampled signal (MAD of third differences,
    :func:`rpinn.elimination.fdi.kernels.noise_sigma`)."""
    from ..fdi.kernels import noise_sigma
    return noise_sigma(np.asarray(x, dtype=float), t)


def state_label(key) -> str:
    """The label of an initial-state component: ``x``, ``der(x)``, ``der(x,2)``; accepts ``(x, j)``,
    ``der(x,1)`` and spaces (the simulation sidecar writes ``der(x,1)``)."""
    if isinstance(key, tuple):
        s, j = key
    else:
        text = str(key).replace(" ", "")
        if not (text.startswith("der(") and text.endswith(")")):
            return text
        inner = text[4:-1]
        s, _, j = inner.partition(",")
        j = j or 1
    j = int(j)
    return s if j == 0 else (f"der({s})" if j == 1 else f"der({s},{j})")


def _segments(n: int, t: np.ndarray, jumps) -> list[tuple[int, int]]:
    idx = sorted({int(k) for k in np.searchsorted(t, np.asarray(jumps, dtype=float) - 1e-9 * (t[-1] - t[0] + 1.0))
                  if 0 < k < n})
    bounds = [0, *idx, n]
    return list(zip(bounds, bounds[1:]))


def input_signal(name: str, t: np.ndarray, values: np.ndarray, jumps, levels: bool = True) -> tuple[Signal, str]:
    """The signal rebuilt from samples (see the module docstring) and how: levels, hold or linear.

    ``levels=False`` never averages a segment (the raw samples are held)."""
    v = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(v)):
        raise DataError(f"input {name} has missing or non-finite samples", where=f"column {name}",
                        fix="fill the gaps before refining (the simulator needs the input everywhere)")
    t0 = t - t[0]
    if jumps:
        segs = _segments(len(v), t, jumps)
        sigma = noise_level(v, t)
        tol = 1.5 * sigma + 1e-9 * (float(np.max(np.abs(v))) + 1e-300)
        flat = levels and all(float(np.std(v[a:b])) <= tol for a, b in segs)
        if flat:
            values = np.empty_like(v)
            for a, b in segs:
                values[a:b] = float(np.mean(v[a:b]))
            how = "levels"
        else:
            values, how = v.copy(), "hold"
        jt = [float(t[a]) for a, _ in segs[1:]]
        return Signal(name, "samples", values, True, {"kind": "samples", "reconstruction": how}, None, jt), how
    mid = 0.5 * (v[:-1] + v[1:])
    return Signal(name, "samples", v.copy(), False, {"kind": "samples", "reconstruction": "linear"}, mid, [],
                  lambda s: float(np.interp(s, t0, v))), "linear"


@dataclass
class Replay:
    """The compiled model on a measured record (see the module docstring).

    ``labels`` names the initial-state components (``system.ode``: each state and its
    derivatives below the model's highest order, e.g. ``x``, ``der(x)``); ``segments`` the
    sample ranges of each input rebuilt as levels, ``samples`` the measured input samples.
    """

    model: Any
    t: np.ndarray
    system: Any
    signals: list
    reconstruction: dict[str, str]
    solver: str
    limit: float
    scipy: dict
    z_guess: list
    declared: dict[str, float]
    segments: dict[str, list[tuple[int, int]]]
    samples: dict[str, np.ndarray]

    @classmethod
    def build(cls, model, t, inputs: Mapping[str, np.ndarray], jump_times: Mapping[str, Any] | None = None,
              outputs: Mapping[str, np.ndarray] | None = None, solver: str | None = None,
              levels: bool = True) -> "Replay":
        model = getattr(model, "original", None) or model  # a polynomial twin: the original model
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 3:
            raise DataError("the record needs at least 3 samples", where="column t", fix="give a longer record")
        d = np.diff(t)
        if not np.all(np.abs(d - d[0]) <= 1e-6 * abs(d[0])) or d[0] <= 0:
            raise DataError("the output-error refinement needs a uniform, increasing time grid",
                            where="column t", fix="resample the record onto a uniform grid")
        sim = model.simulation or {}
        sim_inputs = sim.get("inputs") or {}
        driven = tuple(z for z in model.algebraic if z in sim_inputs or z in inputs)
        jump_times = jump_times or {}
        signals, how, segments, samples = [], {}, {}, {}
        for u in tuple(model.inputs) + driven:
            if u in inputs:
                values = inputs[u]
            else:
                ys = [y for y, e in model.outputs.items() if str(e).strip() == u]
                if not ys or outputs is None or ys[0] not in outputs:
                    raise DataError(f"the record has no samples of {u}, which drives the model",
                                    where=f"signal {u}", fix=f"add a column {u} to the data")
                values = outputs[ys[0]]
            if len(values) != t.size:
                raise DataError(f"signal {u} has {len(values)} samples for {t.size} times", where=f"column {u}",
                                fix="give every signal on the same time grid")
            s, how[u] = input_signal(u, t, values, list(jump_times.get(u) or ()), levels)
            signals.append(s)
            samples[u] = np.asarray(values, dtype=float)
            if how[u] == "levels":
                segments[u] = _segments(t.size, t, jump_times[u])
        system = compile_model(model, driven)
        solver_v, limit, opts, declared, z_alg = "rk4", 1e9, {}, {}, {}
        try:
            spec = resolve_spec(model, dt=float(d[0]), n_points=int(t.size),
                                parameters={p: (q.true if q.true is not None else q.guess)
                                            for p, q in model.parameters.items()})
            solver_v, limit, opts = spec.solver, spec.divergence_limit, dict(spec.scipy)
            declared = {system.ode_label(k): float(spec.initial[c]) for k, c in enumerate(system.ode)
                        if c in spec.initial}
            z_alg = dict(spec.initial_algebraic)
        except SimulationError:
            pass
        solver_v = solver or solver_v
        if solver_v not in ("rk4", "scipy"):
            raise SimulationError(f"unknown solver {solver_v!r}", where="solver", fix="use rk4 or scipy")
        z_guess = [float(z_alg.get(z, math.nan)) for z in system.algebraic]
        return cls(model, t, system, signals, how, solver_v, float(limit), opts, z_guess, declared, segments,
                   samples)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.system.ode_label(k) for k in range(len(self.system.ode)))

    @property
    def grid(self) -> Grid:
        return Grid(float(self.t[1] - self.t[0]), int(self.t.size))

    def outputs(self, params: Mapping[str, float], x0) -> dict[str, np.ndarray]:
        """Model outputs at the samples for ``params`` (every model parameter) and initial state
        ``x0`` (in :attr:`labels` order). Raises :class:`ReplayFailure` when the run fails."""
        system, grid = self.system, self.grid
        p = [float(params[q]) for q in self.model.parameters]
        faults = [np.zeros(grid.n) for _ in system.faults]
        x0 = [float(v) for v in x0]
        try:
            with np.errstate(all="ignore"):
                _, z0 = system.stage(x0, [float(s.applied[0]) for s in self.signals], [0.0] * len(faults), p,
                                     list(self.z_guess), init=True, log=None)
                if self.solver == "rk4":
                    X, Z, fail = rk4(system, x0, self.signals, faults, p, z0, grid, self.limit)
                else:
                    X, Z, fail = scipy_ivp(system, x0, self.signals, faults, p, z0, grid, self.limit, self.scipy)
        except NUMERIC_ERRORS as exc:
            raise ReplayFailure(0, f"at t = 0: {exc}") from None
        n_ok = grid.n if fail is None else max(0, min(int(fail[0]), grid.n))
        states = {s: X[system.ode.index((s, 0))] for s in self.model.states}
        alg = {z: Z[i] for i, z in enumerate(system.algebraic)}
        alg.update({s.name: s.applied for s in self.signals if s.name not in self.model.inputs})
        alg = {z: alg[z] for z in self.model.algebraic}
        ins = {s.name: s.applied for s in self.signals if s.name in self.model.inputs}
        with np.errstate(all="ignore"):
            out = system.outputs(states, alg, ins, dict(params), {})
        if fail is not None:
            raise ReplayFailure(n_ok, f"the simulation failed at t = {self.t[min(n_ok, grid.n - 1)]:.6g} s")
        for y, v in out.items():
            bad = np.flatnonzero(~np.isfinite(v))
            if bad.size:
                raise ReplayFailure(int(bad[0]), f"output {y} is not finite")
        return out

    def initial_guess(self, outputs: Mapping[str, np.ndarray] | None = None) -> dict[str, float]:
        """Initial states: from the first samples of an output that equals a state (value and, for a
        derivative state, slope of a quadratic through the first samples), else the model's declared
        ``simulation.initial``, else 0."""
        guess = {lab: self.declared.get(lab, 0.0) for lab in self.labels}
        if not outputs:
            return guess
        n = self.t.size
        m = int(min(max(5, n // 200), 50, n))
        tt = self.t[:m] - self.t[0]
        for y, expr in self.model.outputs.items():
            s = str(expr).strip()
            if s not in self.model.states or y not in outputs:
                continue
            v = np.asarray(outputs[y][:m], dtype=float)
            ok = np.isfinite(v)
            if ok.sum() < 3:
                continue
            c = np.polynomial.polynomial.polyfit(tt[ok], v[ok], 2)
            for k, (st, j) in enumerate(self.system.ode):
                if st == s and j <= 2:
                    guess[self.labels[k]] = float(c[j] * math.factorial(j))
        return guess
