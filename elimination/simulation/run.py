"""``simulate(model, ...)``: one entry point from a model to a (noisy) data set."""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..arr import SimulationError
from .compile import NumericFailure, compile_model
from .inputs import Grid, make_signal
from .noise import INPUT_STREAM, NOISE_STREAM, add_noise, generator, noise_sigma
from .region import check_region, compile_conditions
from .solvers import rk4, scipy_ivp
from .spec import FaultInjection, SimulationSpec, resolve_spec

FORMAT = "rpinn-simulation"
VERSION = 1


@dataclass
class SimulationResult:
    """A simulated data set.

    ``inputs``/``outputs`` are the measured (noisy) signals, ``clean`` the noise-free inputs,
    outputs, states and algebraic variables, ``jump_times`` the sample times at which each input
    jumps, and ``meta`` everything needed to reproduce the run (written to the JSON sidecar).
    """

    t: np.ndarray
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    clean: dict[str, np.ndarray]
    jump_times: dict[str, list[float]]
    meta: dict[str, Any] = field(default_factory=dict)
    states: tuple[str, ...] = ()

    def to_csv(self, path: str | Path | None = None, with_states: bool = False) -> str:
        """CSV text ``t,<inputs>,<outputs>[,<states>,<algebraic>]``; with a path, also write the file
        and its JSON sidecar ``<path>.json``."""
        from ..arr import csv_text, write_dataset as write
        if path is None:
            return csv_text(self, with_states)
        return write(self, str(path), with_states)


def simulate(model, *, seed: int | None = None, t_end: float | None = None, dt: float | None = None,
             solver: str | None = None, snr_db: float | Mapping[str, float | None] | None = None,
             faults: Sequence[FaultInjection | str] = (), inputs: Mapping[str, Any] | None = None,
             n_points: int | None = None, parameters: Mapping[str, float] | None = None,
             initial: Mapping[str, float] | None = None) -> SimulationResult:
    """Simulate ``model`` (a Model, a path or a bundled name).

    Every argument left ``None`` comes from the model's ``simulation:`` section (see
    ``docs/simulation.md``); ``parameters`` overrides the true parameter values and ``initial``
    replaces ``simulation.initial``; ``inputs`` replaces the signal of the inputs it names.

    Raises
    ------
    SimulationError
        A bad simulation section or argument, an equation the simulator cannot solve, a run that
        diverges or leaves the model's valid region.
    """
    if not hasattr(model, "equations"):
        from rpinn.systems import load
        model = load(model)
    model = getattr(model, "original", None) or model  # a polynomial twin: integrate the original model
    spec = resolve_spec(model, seed=seed, t_end=t_end, dt=dt, solver=solver, snr_db=snr_db, faults=faults,
                        inputs=inputs, n_points=n_points, parameters=parameters, initial=initial)
    grid = Grid(spec.dt, spec.n_points)
    t = grid.t
    driven = tuple(z for z in model.algebraic if z in spec.inputs)
    signals = [make_signal(model, u, spec.inputs[u], grid, generator(spec.seed, INPUT_STREAM, u))
               for u in tuple(model.inputs) + driven]
    system = compile_model(model, driven)
    drive_sigma = {}
    if spec.input_noise == "driven":
        for s in signals:
            snr = spec.snr_db.get(s.name)
            if s.name in model.inputs and snr is not None:
                drive_sigma[s.name] = noise_sigma(s.values, snr)
                s.drive_noise = drive_sigma[s.name] * generator(spec.seed, NOISE_STREAM, s.name).standard_normal(grid.n)
    fault_values, fault_meta = _faults(model, spec, grid)
    eq_faults = [fault_values.get(f, np.zeros(grid.n)) for f in system.faults]
    params = [spec.parameters[p] for p in model.parameters]
    x0 = [spec.initial.get(c, 0.0) for c in system.ode]
    z_guess = [spec.initial_algebraic.get(z, math.nan) for z in system.algebraic]
    roots: list[dict] = []
    try:
        _, z0 = system.stage(x0, [float(s.applied[0]) for s in signals], [float(f[0]) for f in eq_faults], params,
                             z_guess, init=True, log=roots)
    except (ZeroDivisionError, OverflowError, ValueError, NumericFailure) as exc:
        raise SimulationError(f"cannot solve the algebraic equations at t = 0: {_reason(exc)}", file=model.path,
                              where="simulation.initial",
                              fix="check the initial states and the input at t = 0") from None
    _check_declared(model, system, spec, z0)
    if spec.solver == "rk4":
        X, Z, fail = rk4(system, x0, signals, eq_faults, params, z0, grid, spec.divergence_limit)
    else:
        X, Z, fail = scipy_ivp(system, x0, signals, eq_faults, params, z0, grid, spec.divergence_limit, spec.scipy)
    states = {s: X[system.ode.index((s, 0))] for s in model.states}
    alg = {z: Z[i] for i, z in enumerate(system.algebraic)}
    alg.update({s.name: s.applied for s in signals if s.name in driven})
    alg = {z: alg[z] for z in model.algebraic}
    clean_in = {s.name: s.applied for s in signals if s.name in model.inputs}
    region = compile_conditions(model, spec.valid_region)
    if fail is not None:
        raise _failure(model, system, spec, t, fail, region, {**states, **alg, **clean_in})
    clean_out = system.outputs(states, alg, clean_in, spec.parameters, fault_values)
    for y, v in clean_out.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise SimulationError(f"output {y} is not finite at t = {t[bad[0]]:.6g} s", file=model.path,
                                  where=f"output {y}", fix="check the output expression (a division by zero?)")
    check_region(model, region, t, {**states, **alg, **clean_in}, spec.parameters)
    snr = {k: (None if k in drive_sigma else v) for k, v in spec.snr_db.items()}
    noisy, sigmas = add_noise({**clean_in, **clean_out}, snr, spec.seed)
    sigmas.update(drive_sigma)
    jumps = {s.name: list(s.jump_times) for s in signals if s.name in model.inputs}
    meta = _meta(model, spec, signals, fault_meta, jumps, sigmas, roots)
    clean = {**clean_in, **clean_out, **states, **alg}
    return SimulationResult(t, {u: noisy[u] for u in model.inputs}, {y: noisy[y] for y in model.outputs}, clean,
                            jumps, meta, tuple(model.states) + tuple(model.algebraic))


def _faults(model, spec: SimulationSpec, grid: Grid):
    values, meta = {}, []
    t_end = grid.n * grid.dt
    for f in spec.faults:
        if f.time >= t_end:
            raise SimulationError(f"fault {f.name} starts at t = {f.time:g} s, after the end of the record "
                                  f"(t_end = {t_end:g} s)", file=model.path, where="--fault",
                                  fix="give a start time inside the record, or a longer --t-end")
        onset = max(0, int(math.ceil(f.time / grid.dt - 1e-9)))
        v = np.zeros(grid.n)
        v[onset:] = f.size
        values[f.name] = v
        meta.append({"name": f.name, "equation": model.faults[f.name], "size": f.size, "time": f.time,
                     "onset": float(grid.t[onset])})
    return values, meta


def _check_declared(model, system, spec: SimulationSpec, z0) -> None:
    fixed = {v for b in system.blocks if b.method != "newton" for v in b.variables}
    for z, declared in spec.initial_algebraic.items():
        if z not in system.algebraic:
            raise SimulationError(f"simulation.initial.{z} is given, but {z} is driven by simulation.inputs.{z}",
                                  file=model.path, where=f"simulation.initial.{z}", fix=f"remove one of the two")
        value = z0[system.algebraic.index(z)]
        if z in fixed and abs(value - declared) > 1e-6 * (1.0 + abs(value)):
            raise SimulationError(f"the declared value {declared!r} contradicts the equations, which give "
                                  f"{z} = {value:.6g} at t = 0", file=model.path, where=f"simulation.initial.{z}",
                                  fix=f"remove {z} from simulation.initial (it follows from the states), or fix it")


def _reason(exc) -> str:
    if isinstance(exc, ZeroDivisionError):
        return "division by zero (a coefficient of a solved variable vanished)"
    if isinstance(exc, OverflowError):
        return "numbers overflowed"
    return str(exc)


def _diverged(model, system, spec: SimulationSpec, t: np.ndarray, fail) -> SimulationError:
    k, reason, state = fail
    k = min(int(k), len(t) - 1)
    time = k * spec.dt
    why = (f"a state left the range ±{spec.divergence_limit:g} (simulation.divergence_limit) or became non-finite"
           if reason == "limit" else _reason(reason))
    vals = ", ".join(f"{system.ode_label(i)} = {float(v):.6g}" for i, v in enumerate(state))
    return SimulationError(f"the simulation diverged at t = {time:.6g} s: {why}; state {vals}", file=model.path,
                           where=f"solver {spec.solver}",
                           fix=f"the model may have left its valid region (see its description), the input may drive "
                               f"it too hard, or the step dt = {spec.dt:g} may be too large (try a smaller --dt or "
                               f"--solver scipy)")


def _failure(model, system, spec: SimulationSpec, t: np.ndarray, fail, region, values) -> SimulationError:
    """The error for a failed run: leaving the valid region first, if it did, else the divergence."""
    k = min(int(fail[0]), len(t))
    if region and k > 0:
        try:
            check_region(model, region, t[:k], {n: v[:k] for n, v in values.items()}, spec.parameters)
        except SimulationError as left:
            left.what += f"; the simulation then diverged at t = {k * spec.dt:.6g} s"
            left.args = (left.one_line(),)
            return left
    return _diverged(model, system, spec, t, fail)


def _model_digest(model) -> str:
    if model.path and Path(model.path).is_file():
        data = Path(model.path).read_bytes()
    else:
        data = repr((model.name, [e.text for e in model.equations], model.constants)).encode()
    return hashlib.sha256(data).hexdigest()


def _meta(model, spec: SimulationSpec, signals, fault_meta, jumps, sigmas, roots) -> dict[str, Any]:
    try:
        from importlib.metadata import version
        rpinn_version = version("rpinn")
    except Exception:  # pragma: no cover - not installed
        rpinn_version = "unknown"
    meta = {
        "format": FORMAT, "version": VERSION, "rpinn": rpinn_version,
        "system": model.name, "model_file": Path(model.path).name if model.path else None,
        "model_sha256": _model_digest(model),
        "seed": spec.seed, "solver": spec.solver, "dt": spec.dt, "n_points": spec.n_points, "t_end": spec.t_end,
        "parameters": dict(spec.parameters), "constants": dict(model.constants),
        "initial": {(s if j == 0 else f"der({s},{j})"): v for (s, j), v in sorted(spec.initial.items())},
        "initial_algebraic": dict(sorted(spec.initial_algebraic.items())),
        "snr_db": dict(spec.snr_db), "noise_sigma": sigmas, "input_noise": spec.input_noise,
        "inputs": {s.name: s.spec for s in signals}, "faults": fault_meta, "jump_times": jumps,
        "valid_region": list(spec.valid_region), "divergence_limit": spec.divergence_limit,
    }
    if spec.solver == "scipy":
        meta["scipy"] = dict(spec.scipy)
    if roots:
        meta["algebraic_roots"] = roots
    return meta
