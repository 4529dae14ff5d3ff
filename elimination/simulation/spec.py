"""The ``simulation:`` section of a model file, and fault injections.

:func:`resolve_spec` merges the model's ``simulation:`` mapping with explicit
overrides (keyword arguments of :func:`rpinn.elimination.simulation.simulate`
or CLI options) into one validated :class:`SimulationSpec`. Every mistake is a
:class:`~rpinn.elimination.arr.SimulationError` naming the model file and
the key (``simulation.inputs.U.hold``), what is wrong and how to fix it.
The keys are documented in ``docs/simulation.md``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..arr import SimulationError

KEYS = ("t_end", "n_points", "dt", "solver", "seed", "snr_db", "input_noise", "initial", "inputs", "valid_region",
        "divergence_limit", "scipy")
INPUT_NOISE = ("measured", "driven")
SOLVERS = ("rk4", "scipy")
SCIPY_KEYS = ("method", "rtol", "atol", "max_evaluations")
SCIPY_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")
MAX_POINTS = 50_000_000  # a record longer than this is almost surely a typo in t_end or dt
_FAULT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([^@]+?)\s*@\s*(.+?)\s*$")
_DER = re.compile(r"^der\(\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:,\s*(\d+)\s*)?\)$")


@dataclass(frozen=True)
class FaultInjection:
    """A step fault: ``size`` is added to the right-hand side of the equation ``name`` enters,
    from ``time`` on (sensor faults on output equations add to the measured output)."""

    name: str
    size: float
    time: float = 0.0


def parse_fault(text: str) -> FaultInjection:
    """``"f1=0.5@0.5"`` -> ``FaultInjection("f1", 0.5, 0.5)``; ``"f1=0.5"`` starts at t = 0.

    Raises
    ------
    SimulationError
        If the text is not ``NAME=SIZE@TIME`` with finite numbers.
    """
    raw = str(text)
    body = raw if "@" in raw else raw + "@0"
    m = _FAULT.match(body)
    fix = "write NAME=SIZE@TIME, e.g. f1=0.5@0.5 (a step of size 0.5 in fault f1 from t = 0.5 s)"
    if m is None:
        raise SimulationError(f"cannot read the fault {raw!r}", where="--fault", fix=fix)
    name, size_s, time_s = m.groups()
    try:
        size, time = float(size_s), float(time_s)
    except ValueError:
        raise SimulationError(f"cannot read the fault {raw!r}: size and time must be numbers",
                              where="--fault", fix=fix) from None
    if not (math.isfinite(size) and math.isfinite(time)):
        raise SimulationError(f"fault {raw!r} has a non-finite size or time", where="--fault", fix=fix)
    if time < 0:
        raise SimulationError(f"fault {raw!r} starts at t = {time:g}, before the record (t >= 0)", where="--fault",
                              fix=fix)
    return FaultInjection(name, size, time)


@dataclass
class SimulationSpec:
    """A fully resolved simulation request (everything :func:`simulate` needs but the model)."""

    dt: float
    n_points: int
    solver: str
    seed: int
    snr_db: dict[str, float | None]
    initial: dict[tuple[str, int], float]
    initial_algebraic: dict[str, float]
    inputs: dict[str, Any]
    faults: tuple[FaultInjection, ...]
    parameters: dict[str, float]
    valid_region: tuple[str, ...] = ()
    divergence_limit: float = 1e9
    input_noise: str = "measured"
    scipy: dict[str, Any] = field(default_factory=dict)

    @property
    def t_end(self) -> float:
        """Length of the record: samples are ``t = 0, dt, …, t_end - dt``."""
        return self.n_points * self.dt


def _err(model, where: str, what: str, fix: str) -> SimulationError:
    return SimulationError(what, file=model.path, where=where, fix=fix)


def _num(model, value: Any, where: str, *, positive: bool = False, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or value is None:
        raise _err(model, where, f"{value!r} is not a number", "write a plain number such as 0.001")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise _err(model, where, f"{value!r} is not a number", "write a plain number such as 0.001") from None
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise _err(model, where, f"{value!r} is not finite", "write a finite number")
    if positive and not x > 0:
        raise _err(model, where, f"{value!r} must be positive", "write a number > 0")
    return x


def resolve_spec(model, *, seed=None, t_end=None, dt=None, solver=None, snr_db=None, faults=(),
                 inputs=None, n_points=None, parameters=None, initial=None) -> SimulationSpec:
    """Merge ``model.simulation`` with explicit overrides (an override wins when not ``None``).

    The record length comes from, in this order: ``n_points`` argument, ``t_end`` argument,
    ``simulation.n_points``, ``simulation.t_end`` (default 1 s); ``n_points = round(t_end/dt)``.
    """
    sim = model.simulation or {}
    for key in sim:
        if key not in KEYS:
            raise _err(model, f"simulation.{key}", f"unknown key {key!r}", f"allowed keys: {', '.join(KEYS)}")
    dt_v = _num(model, dt if dt is not None else sim.get("dt", 1e-3), "--dt" if dt is not None else
                "simulation.dt", positive=True)
    if n_points is not None:
        n = _int(model, n_points, "n_points")
    elif t_end is not None:
        n = _points(model, _num(model, t_end, "--t-end", positive=True), dt_v, "--t-end")
    elif "n_points" in sim:
        n = _int(model, sim["n_points"], "simulation.n_points")
    else:
        n = _points(model, _num(model, sim.get("t_end", 1.0), "simulation.t_end", positive=True), dt_v,
                    "simulation.t_end")
    if n < 2:
        raise _err(model, "t_end", f"the record has {n} sample(s)", "make t_end at least two steps dt long")
    if n > MAX_POINTS:
        raise _err(model, "t_end", f"the record would have {n} samples (more than {MAX_POINTS})",
                   "use a shorter t_end or a larger dt")
    solver_v = str(solver if solver is not None else sim.get("solver", "rk4"))
    if solver_v not in SOLVERS:
        raise _err(model, "solver", f"unknown solver {solver_v!r}", f"use one of {', '.join(SOLVERS)}")
    seed_raw = seed if seed is not None else sim.get("seed", 0)
    if isinstance(seed_raw, bool) or not isinstance(seed_raw, int) or seed_raw < 0:
        raise _err(model, "seed", f"seed {seed_raw!r} is not a non-negative integer", "write e.g. seed: 0")
    snr = _snr(model, snr_db if snr_db is not None else sim.get("snr_db"), from_user=snr_db is not None)
    init, init_alg = _initial(model, sim.get("initial") if initial is None else initial)
    raw_inputs = dict(sim.get("inputs") or {})
    if not isinstance(sim.get("inputs") or {}, dict):
        raise _err(model, "simulation.inputs", "expected a mapping input -> signal", "write inputs: {U: {kind: sine, ...}}")
    if inputs is not None:
        raw_inputs.update(dict(inputs))
    for name in raw_inputs:
        if name not in model.inputs and name not in model.algebraic:
            raise _err(model, f"simulation.inputs.{name}", f"{name!r} is not an input of the model",
                       f"give signals for the inputs ({', '.join(model.inputs) or 'none'}) or for algebraic "
                       f"variables that no equation determines")
    for name in model.inputs:
        if name not in raw_inputs:
            raise _err(model, f"simulation.inputs", f"no signal given for input {name!r}",
                       f"add simulation.inputs.{name}, e.g. {{kind: steps, levels: [0, 1], hold: [0.1, 0.2]}}")
    fault_list = tuple(parse_fault(f) if isinstance(f, str) else f for f in faults)
    seen = set()
    for f in fault_list:
        if f.name not in model.faults:
            raise _err(model, "--fault", f"unknown fault {f.name!r}",
                       f"the model's faults are: {', '.join(sorted(model.faults)) or '(none)'}")
        if f.name in seen:
            raise _err(model, "--fault", f"fault {f.name!r} is given twice", "give each fault once")
        seen.add(f.name)
    params = _parameters(model, parameters)
    valid = sim.get("valid_region") or []
    if isinstance(valid, str):
        valid = [valid]
    if not isinstance(valid, list) or not all(isinstance(v, str) for v in valid):
        raise _err(model, "simulation.valid_region", "expected a list of inequalities",
                   "write valid_region: ['r1*w1 - r2*w2 >= 0']")
    limit = _num(model, sim.get("divergence_limit", 1e9), "simulation.divergence_limit", positive=True)
    sp_opts = dict(sim.get("scipy") or {})
    for k in sp_opts:
        if k not in SCIPY_KEYS:
            raise _err(model, f"simulation.scipy.{k}", f"unknown key {k!r}", f"allowed keys: {', '.join(SCIPY_KEYS)}")
    method = str(sp_opts.get("method", "DOP853"))
    if method not in SCIPY_METHODS:
        raise _err(model, "simulation.scipy.method", f"unknown solve_ivp method {method!r}",
                   f"use one of {', '.join(SCIPY_METHODS)}")
    scipy_opts = {"method": method,
                  "rtol": _num(model, sp_opts.get("rtol", 1e-10), "simulation.scipy.rtol", positive=True),
                  "atol": _num(model, sp_opts.get("atol", 1e-12), "simulation.scipy.atol", positive=True),
                  "max_evaluations": int(_num(model, sp_opts.get("max_evaluations", 2000 * n),
                                              "simulation.scipy.max_evaluations", positive=True))}
    input_noise = str(sim.get("input_noise", "measured"))
    if input_noise not in INPUT_NOISE:
        raise _err(model, "simulation.input_noise", f"unknown input noise mode {input_noise!r}",
                   "use measured (the recorded input is noisy, the system sees the clean one) or driven "
                   "(the noisy input drives the system and is recorded)")
    if input_noise == "driven" and solver_v != "rk4":
        raise _err(model, "simulation.input_noise", "input_noise: driven needs the rk4 solver",
                   "use --solver rk4 (the noise is held over each fixed step)")
    return SimulationSpec(input_noise=input_noise, dt=dt_v, n_points=n, solver=solver_v, seed=seed_raw, snr_db=snr, initial=init,
                          initial_algebraic=init_alg, inputs=raw_inputs, faults=fault_list, parameters=params,
                          valid_region=tuple(valid), divergence_limit=limit, scipy=scipy_opts)


def _int(model, value, where) -> int:
    if isinstance(value, bool) or not isinstance(value, int) and not (isinstance(value, float) and value.is_integer()):
        raise _err(model, where, f"{value!r} is not a whole number", "write e.g. n_points: 10000")
    return int(value)


def _points(model, t_end: float, dt: float, where: str) -> int:
    n = t_end / dt
    if abs(n - round(n)) > 1e-6 * max(1.0, n):
        raise _err(model, where, f"t_end {t_end} is not a whole number of steps dt = {dt}",
                   f"use t_end = {round(n) * dt:g} or another dt")
    return int(round(n))


def _snr(model, raw, *, from_user: bool) -> dict[str, float | None]:
    measured = tuple(model.outputs) + tuple(model.inputs)
    where = "--snr-db" if from_user else "simulation.snr_db"
    if raw is None:
        return {s: None for s in measured}
    if isinstance(raw, Mapping):
        out: dict[str, float | None] = {s: None for s in measured}
        for name, v in raw.items():
            if name not in measured:
                raise _err(model, f"{where}.{name}", f"{name!r} is not a measured signal",
                           f"noise applies to outputs and inputs: {', '.join(measured)}")
            out[name] = None if v is None else _db(model, v, f"{where}.{name}")
        return out
    value = _db(model, raw, where)
    return {s: value for s in measured}


def _db(model, v, where) -> float | None:
    x = _num(model, v, where, allow_inf=True)
    if x == math.inf:
        return None
    if x == -math.inf:
        raise _err(model, where, "an SNR of -inf dB is pure noise", "give a finite SNR in dB, or inf for no noise")
    return x


def _initial(model, raw) -> tuple[dict[tuple[str, int], float], dict[str, float]]:
    raw = raw or {}
    if not isinstance(raw, Mapping):
        raise _err(model, "simulation.initial", "expected a mapping variable -> value", "write initial: {x1: 0.5}")
    states: dict[tuple[str, int], float] = {}
    alg: dict[str, float] = {}
    for key, value in raw.items():
        where = f"simulation.initial.{key}"
        key_s = str(key).replace(" ", "")
        m = _DER.match(key_s)
        name, order = (m.group(1), int(m.group(2) or 1)) if m else (key_s, 0)
        x = _num(model, value, where)
        if name in model.states:
            states[(name, order)] = x
        elif name in model.algebraic and order == 0:
            alg[name] = x
        else:
            raise _err(model, where, f"{key!r} is not a state or algebraic variable of the model",
                       f"give initial values for {', '.join(model.unknowns)} (or der(x) of a state x)")
    return states, alg


def _parameters(model, override) -> dict[str, float]:
    override = dict(override or {})
    for k in override:
        if k not in model.parameters:
            raise _err(model, f"parameters.{k}", f"{k!r} is not a parameter of the model",
                       f"the parameters are: {', '.join(model.parameters) or '(none)'}")
    out = {}
    for name, p in model.parameters.items():
        value = override.get(name, p.true)
        if value is None:
            raise _err(model, f"parameters.{name}", f"parameter {name!r} has no true value to simulate with",
                       f"add 'true: VALUE' to parameters.{name} in the model file")
        out[name] = _num(model, value, f"parameters.{name}")
    return out

