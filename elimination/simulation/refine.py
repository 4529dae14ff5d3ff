"""Output-error refinement: least squares of the simulated outputs against the measured ones.

``refine_output_error(model, data, start)`` replays the model on the record (:mod:`.replay`:
rpinn's compiled simulator driven by the measured inputs, DAEs included) and estimates the
unknown parameters *and* the initial state (every component of the compiled state vector,
derivative states included) with :func:`scipy.optimize.least_squares` (trust-region
reflective, parameter bounds from the model). Each output's residual is divided by its noise
level, estimated robustly from the data (:func:`.replay.noise_level`), so the cost is a
chi-square and ``rms`` ≈ 1 for every output when the model explains the data.

Uncertainty: the Gauss–Newton covariance ``s² (JᵀJ)⁺`` from the final Jacobian (forward
differences in scaled variables), ``s²`` the residual variance; directions that the data do
not determine (singular values below ``1e-8`` of the largest) are left out of the
pseudo-inverse and every variable that has a component along them gets an infinite standard
error. :func:`cramer_rao` gives the bound for known noise at the true values (simulated data).
A measured input drives the simulation with its measurement noise, and that noise moves the
estimate as much as the outputs' noise or more (a mass–spring–damper at 50 dB: damping std 0.13 %
over input-noise draws against 0.024 % from the outputs' noise alone), so the covariance adds the
inputs' part (:func:`input_noise_covariance`: every input rebuilt ``"linear"`` perturbed by fresh
noise of its own estimated level, the Gauss–Newton step each perturbation causes, the covariance
of :data:`INPUT_NOISE_DRAWS` seeded draws). Step inputs rebuilt as levels need none: their levels
are estimated with their samples as measurements (errors in variables).

Horizon continuation (``continuation=True``): the output-error cost of a long record is
multimodal when the response oscillates or integrates over many time constants (a start whose
simulated response drifts out of phase sits in a local minimum, e.g. a stiffness near 0 with a
large damping). The standard remedy is to fit a short prefix of the record first, where the
basin of the true minimum is wide, and to extend the horizon: the record's first ``n/8``,
``n/4``, ``n/2`` samples and then all of them (:func:`horizons`: halvings down to
:data:`MIN_PREFIX` samples, at most :data:`CONTINUATION_STAGES` stages), each stage started from
the previous stage's parameters *and initial state*, the noise levels those of the whole
record. The budget is shared in proportion to the stages' lengths; ``horizons`` in the result
lists what each stage reached.

A trial point at which the simulation fails (diverges, a Newton block fails) is not an error:
its samples from the failure on get the residual :data:`.output_error.PENALTY` (noise units), so the solver
steps back. The ``seconds`` budget stops the solve at the best point so far (``success`` False,
the message says so).

References
----------
Ljung, L. (1999). System Identification: Theory for the User, 2nd ed., Prentice Hall,
Sec. 7.3 (output-error methods) and Sec. 9.2 (asymptotic covariance of the estimate).
Bock, H. G. (1983). Recent advances in parameter identification techniques for ODE, in
Numerical Treatment of Inverse Problems in Differential and Integral Equations, Birkhäuser
(why long-horizon single shooting is multimodal; growing horizons and multiple shooting).
Bard, Y. (1974). Nonlinear Parameter Estimation, Academic Press, Ch. 7 (Gauss–Newton covariance).
Kay, S. M. (1993). Fundamentals of Statistical Signal Processing: Estimation Theory,
Prentice Hall, Sec. 3.9 (Cramér–Rao bound for a signal in white Gaussian noise).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np

from ..arr import DataError
from .output_error import (PENALTY, RANK_RTOL, OutputErrorProblem, finite_jacobian, gauss_newton_covariance,
                           variable_scales)
from .replay import Replay, input_signal, noise_level, state_label

CONTINUATION_STAGES = 4
"""Stages of the horizon continuation: prefixes of n/8, n/4, n/2 and n samples (fewer when short)."""

MIN_PREFIX = 100
"""Fewest samples of the continuation's first prefix (and at least 10 per estimated variable)."""

#: seeded draws of :func:`input_noise_covariance` (the standard errors' own relative error is about
#: ``1/sqrt(2 * draws)``, 12 %)
INPUT_NOISE_DRAWS = 32



class _OutOfTime(Exception):
    pass


@dataclass
class Refinement:
    """The result of :func:`refine_output_error`.

    ``estimates`` every model parameter (fixed ones at their start value), ``initial_states``
    the estimated initial state by label (``x``, ``der(x)``), ``std_errors`` and ``covariance``
    over the estimated variables (parameters then initial states; ``inf`` where the data do not
    determine it), ``rms`` per output in units of its ``noise`` level (and per input whose step
    levels were estimated, its samples against ``input_levels``), ``cost`` half the sum of
    squared normalised residuals, ``inputs`` how each input was rebuilt from its samples.
    """

    estimates: dict[str, float]
    initial_states: dict[str, float]
    std_errors: dict[str, float]
    covariance: dict[str, dict[str, float]]
    rms: dict[str, float]
    cost: float
    success: bool
    message: str
    nfev: int
    seconds: float
    free: tuple[str, ...] = ()
    noise: dict[str, float] = field(default_factory=dict)
    inputs: dict[str, str] = field(default_factory=dict)
    start: dict[str, float] = field(default_factory=dict)
    at_bounds: tuple[str, ...] = ()
    n_samples: int = 0
    input_levels: dict[str, list[float]] = field(default_factory=dict)
    #: horizon continuation: per stage its samples, cost, output rms, evaluations and estimates
    horizons: list[dict[str, Any]] = field(default_factory=list)
    #: the pseudo-inverse covariance without the ``inf`` mask: right for identifiable combinations
    covariance_pseudo: dict[str, dict[str, float]] = field(default_factory=dict)
    #: noise levels of the inputs whose measurement noise the covariance includes (``"linear"`` ones)
    input_noise: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dictionary (non-finite numbers become ``None``)."""
        f = _finite
        return {
            "estimates": {k: f(v) for k, v in self.estimates.items()},
            "initial_states": {k: f(v) for k, v in self.initial_states.items()},
            "std_errors": {k: f(v) for k, v in self.std_errors.items()},
            "covariance": {k: {j: f(v) for j, v in row.items()} for k, row in self.covariance.items()},
            "rms": {k: f(v) for k, v in self.rms.items()},
            "cost": f(self.cost), "success": bool(self.success), "message": str(self.message),
            "nfev": int(self.nfev), "seconds": f(self.seconds), "free": list(self.free),
            "noise": {k: f(v) for k, v in self.noise.items()}, "inputs": dict(self.inputs),
            "start": {k: f(v) for k, v in self.start.items()}, "at_bounds": list(self.at_bounds),
            "n_samples": int(self.n_samples),
            "input_levels": {k: [f(v) for v in vs] for k, vs in self.input_levels.items()},
            "covariance_pseudo": {k: {j: f(v) for j, v in row.items()} for k, row in self.covariance_pseudo.items()},
            "input_noise": {k: f(v) for k, v in self.input_noise.items()},
            "horizons": [{"samples": int(h["samples"]), "cost": f(h["cost"]), "nfev": int(h["nfev"]),
                          "rms": {k: f(v) for k, v in h["rms"].items()},
                          "estimates": {k: f(v) for k, v in h["estimates"].items()}} for h in self.horizons],
        }


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _noise(data, outputs, t) -> dict[str, float]:
    sig = {}
    for y in outputs:
        v = np.asarray(data.outputs[y], dtype=float)
        s = noise_level(v[np.isfinite(v)], None)
        if not (s > 0 and math.isfinite(s)):
            scale = float(np.nanmax(np.abs(v))) if np.any(np.isfinite(v)) else 1.0
            s = 1e-6 * (scale or 1.0)   # noise-free record: weight by a tiny level, rms is then large
        sig[y] = s
    return sig


def refine_output_error(model, data, start: Mapping[str, float], *, initial_states: Mapping[str, float] | None = None,
                        seconds: float = 30.0, free: Sequence[str] | None = None,
                        sigmas: Mapping[str, float] | None = None, estimate_initial: bool = True,
                        solver: str | None = None, max_nfev: int | None = None,
                        input_levels: bool = True, estimate_inputs: bool = True,
                        continuation: bool = False, input_noise_draws: int = INPUT_NOISE_DRAWS) -> Refinement:
    """Refine ``start`` by output-error least squares on ``data`` (see the module docstring).

    Parameters
    ----------
    model : Model
    data : DataSet-like
        ``t``, ``inputs`` and ``outputs`` ({name: array}), optionally ``jump_times`` {input: [times]}.
    start : {parameter: value}
        The start (e.g. the R-PINN estimates); parameters not given start at the model's guess.
    initial_states : {label: value}, optional
        Start values of the initial state (labels ``x``, ``der(x)``); the others come from the
        first output samples, the model's ``simulation.initial``, or 0.
    seconds : float
        Budget for the solve in CPU seconds of this process (``time.process_time``, so that the
        load of a shared machine does not change the result); when it runs out the best point so
        far is returned with ``success=False``. ``Refinement.seconds`` is the wall time taken.
    free : parameters to estimate (default all); the others stay at ``start``.
    sigmas : {output: noise std}, optional
        Known noise levels; default: estimated from the data.
    estimate_initial : bool
        Estimate the initial state too (default), or keep it at its start value.
    solver : ``rk4`` or ``scipy`` (default: the model's ``simulation.solver``).
    max_nfev : int
        Limit of residual evaluations of the least-squares solver (default 200; Jacobians extra).
    input_levels : bool
        Replace a step input's flat segments by their means (default; see :mod:`.replay`), or
        drive the model with the raw held samples.
    estimate_inputs : bool
        Estimate the segment levels of a step input too (default), each with its own samples as
        measurements (noise level estimated from them): the errors-in-variables estimate, which
        keeps the input's measurement noise out of the parameters.
    continuation : bool
        Horizon continuation (see the module docstring): fit growing prefixes of the record, each
        from the previous one's estimates, instead of the whole record at once.
    input_noise_draws : int
        Draws of :func:`input_noise_covariance` added to the covariance (0: the outputs' noise alone).
    """
    model = getattr(model, "original", None) or model  # a polynomial twin: the original model
    options = dict(seconds=seconds, free=free, sigmas=sigmas, estimate_initial=estimate_initial, solver=solver,
                   max_nfev=max_nfev, input_levels=input_levels, estimate_inputs=estimate_inputs,
                   input_noise_draws=input_noise_draws)
    if continuation:
        return _continued(model, data, start, initial_states, options)
    t_begin = time.perf_counter()
    outputs = tuple(y for y in model.outputs if y in data.outputs)
    if not outputs:
        raise DataError("the record has none of the model's outputs", where="outputs",
                        fix=f"give at least one of {', '.join(model.outputs)}")
    values = {p: float(start.get(p, q.guess)) for p, q in model.parameters.items()}
    free = tuple(model.parameters) if free is None else tuple(free)
    unknown = [p for p in free if p not in model.parameters]
    if unknown:
        raise DataError(f"{unknown[0]} is not a parameter of {model.name}", where="free",
                        fix=f"choose among {', '.join(model.parameters)}")
    replay = Replay.build(model, data.t, data.inputs, getattr(data, "jump_times", None), data.outputs, solver,
                          input_levels)
    x0 = replay.initial_guess(data.outputs)
    for k, v in (initial_states or {}).items():
        k = state_label(k)
        if k not in x0:
            raise DataError(f"{k} is not a component of the initial state", where="initial_states",
                            fix=f"use {', '.join(replay.labels)}")
        x0[k] = float(v)
    sig = dict(sigmas) if sigmas else _noise(data, outputs, data.t)
    labels = replay.labels if estimate_initial else ()
    fixed = {p: v for p, v in values.items() if p not in free}
    fixed_x0 = [x0[lab] for lab in replay.labels]
    in_sig = {}
    if estimate_inputs:
        in_sig = {u: noise_level(replay.samples[u]) for u in replay.segments}
    problem = OutputErrorProblem(replay, fixed, free, labels, data.outputs, {y: sig[y] for y in outputs},
                       () if estimate_initial else fixed_x0, in_sig)
    x_start = np.array([values[p] for p in free] + [x0[lab] for lab in labels] + problem.start_levels(),
                       dtype=float)
    lo = np.full(x_start.size, -np.inf)
    hi = np.full(x_start.size, np.inf)
    for i, p in enumerate(free):
        b = model.parameters[p].bounds
        lo[i] = -np.inf if b[0] is None else float(b[0])
        hi[i] = np.inf if b[1] is None else float(b[1])
    x_start = _inside(x_start, lo, hi)
    x_start, note = _simulable_start(problem, replay, x_start, labels, data.outputs)
    problem.scale = variable_scales(problem, x_start)
    z0 = x_start / problem.scale
    zlo, zhi = lo / problem.scale, hi / problem.scale

    best = {"cost": math.inf, "z": z0.copy(), "r": None}
    last = {"z": None, "r": None}
    deadline = time.process_time() + float(seconds)     # CPU time: a loaded machine changes no result

    def fun(z):
        if time.process_time() > deadline:
            raise _OutOfTime
        r = problem.residual(z)
        c = 0.5 * float(r @ r)
        if c < best["cost"]:
            best.update(cost=c, z=z.copy(), r=r)
        last.update(z=z.copy(), r=r)
        return r

    def jac(z):
        r0 = last["r"] if last["z"] is not None and np.array_equal(last["z"], z) else problem.residual(z)
        J = finite_jacobian(problem, z, r0, 1e-7, fun=lambda zz: _timed(problem, zz, deadline))
        best["J"], best["Jz"] = J, z.copy()
        return J

    from scipy.optimize import least_squares
    success, message, J = False, "", None
    try:
        if z0.size == 0:
            fun(z0)
            success, message = True, "nothing to estimate"
        else:
            sol = least_squares(fun, z0, jac=jac, bounds=(zlo, zhi), method="trf", x_scale="jac",
                                max_nfev=max_nfev or 200, xtol=1e-10, ftol=1e-10, gtol=1e-10)
            success, message = bool(sol.success), str(sol.message)
            if 0.5 * float(sol.fun @ sol.fun) <= best["cost"]:
                best.update(cost=0.5 * float(sol.fun @ sol.fun), z=sol.x.copy(), r=sol.fun)
            if sol.status == 0:
                success = False
                message = f"the evaluation limit ran out ({sol.nfev} evaluations); {message}"
    except _OutOfTime:
        success = False
        message = (f"the time budget of {seconds:g} CPU s ran out after {problem.nfev} simulations; "
                   f"the best point so far is returned")
    z = best["z"]
    if best["r"] is None:
        best["r"] = problem.residual(z)
    r = best["r"]
    if z.size:
        if best.get("Jz") is not None and np.array_equal(best["Jz"], z):
            J = best["J"]
        else:
            J = finite_jacobian(problem, z, r, 1e-7)
    n_res, n_var = r.size, z.size
    s2 = float(r @ r) / max(n_res - n_var, 1)
    cov = gauss_newton_covariance(J, s2, problem.scale) if n_var else np.zeros((0, 0))
    pseudo = gauss_newton_covariance(J, s2, problem.scale, mask=False) if n_var else np.zeros((0, 0))
    cov_in, in_noise = input_noise_covariance(problem, z, r, J, input_noise_draws) \
        if n_var and input_noise_draws > 0 else (None, {})
    if cov_in is not None:
        cov, pseudo = cov + cov_in, pseudo + cov_in
    x = z * problem.scale
    params, x0_est = problem.unpack(x)
    if problem.simulate(x)[0] is None:
        success = False
        message = ("the model cannot be simulated at the returned point (the simulation fails or diverges "
                   "there); " + (message or "")).rstrip("; ")
    if note:
        message = f"{note}; {message}" if message else note
    names = problem.names[:problem.n_core]
    std = {nm: (math.sqrt(cov[i, i]) if math.isfinite(cov[i, i]) and cov[i, i] >= 0 else math.inf)
           for i, nm in enumerate(names)}
    levels: dict[str, list[float]] = {}
    for lv, v in zip(problem.levels, x[problem.n_core:]):
        levels.setdefault(replay.signals[lv.signal].name, []).append(float(v))
    parts = problem.split(r)
    rms = {y: float(np.sqrt(np.mean(v ** 2))) if v.size else math.nan for y, v in parts.items()}
    at_bounds = tuple(p for i, p in enumerate(free)
                      if (math.isfinite(lo[i]) and x[i] <= lo[i] + 1e-9 * max(1.0, abs(lo[i])))
                      or (math.isfinite(hi[i]) and x[i] >= hi[i] - 1e-9 * max(1.0, abs(hi[i]))))
    return Refinement(
        estimates=params, initial_states=dict(zip(replay.labels, x0_est)), std_errors=std,
        covariance={a: {b: float(cov[i, j]) for j, b in enumerate(names)} for i, a in enumerate(names)},
        covariance_pseudo={a: {b: float(pseudo[i, j]) for j, b in enumerate(names)} for i, a in enumerate(names)},
        rms=rms, cost=float(best["cost"] if math.isfinite(best["cost"]) else 0.5 * float(r @ r)),
        success=success, message=message, nfev=problem.nfev, seconds=time.perf_counter() - t_begin,
        free=free, noise=dict(problem.sigmas), inputs=dict(replay.reconstruction), start=dict(values),
        at_bounds=at_bounds, n_samples=int(n_res), input_levels=levels, input_noise=in_noise)


def input_noise_covariance(problem: OutputErrorProblem, z: np.ndarray, r: np.ndarray, J: np.ndarray,
                           draws: int = INPUT_NOISE_DRAWS, seed: int = 0):
    """The estimate's covariance from the measurement noise of the inputs that drive the replay.

    Every input rebuilt ``"linear"`` (sampled, no jumps) with a non-zero robust noise level
    ``σ_u`` (:func:`.replay.noise_level`) is perturbed by fresh white noise of that level; the
    whitened residual then moves by ``δ``, and the Gauss–Newton step that follows, ``J⁺ δ``, is what
    that noise does to the estimate (linearised). The covariance of ``draws`` such steps (seeded: the
    same record gives the same standard errors), in the original variables. Draws whose simulation
    fails are left out. Returns ``(None, {})`` when no input qualifies, else ``(covariance, {input:
    σ_u})``.
    """
    replay = problem.replay
    noisy = [(i, s.name) for i, s in enumerate(replay.signals) if replay.reconstruction.get(s.name) == "linear"]
    sigma = {u: noise_level(replay.samples[u], replay.t) for _, u in noisy}
    noisy = [(i, u) for i, u in noisy if math.isfinite(sigma[u]) and sigma[u] > 0]
    if not noisy or J is None or J.size == 0:
        return None, {}
    pinv = np.linalg.pinv(J, rcond=RANK_RTOL)
    rng = np.random.default_rng(seed)
    steps = []
    try:
        for _ in range(draws):
            signals = list(replay.signals)
            for i, u in noisy:
                v = replay.samples[u] + sigma[u] * rng.standard_normal(replay.t.size)
                signals[i], _how = input_signal(u, replay.t, v, [], True)
            problem.replay = replace(replay, signals=signals)
            rk = problem.residual(z)
            if rk.shape == r.shape and np.all(np.isfinite(rk)) and not np.any(rk == PENALTY):   # it simulated
                steps.append(pinv @ (rk - r))
    finally:
        problem.replay = replay
    if len(steps) < 2:
        return None, {}
    D = np.asarray(steps) * problem.scale
    return D.T @ D / len(steps), {u: float(sigma[u]) for _, u in noisy}


def horizons(n: int, n_vars: int) -> list[int]:
    """Sample counts of the continuation's stages on a record of ``n`` samples with ``n_vars``
    estimated variables: ``n`` halved while the prefix keeps :data:`MIN_PREFIX` samples (and 10 per
    variable), at most :data:`CONTINUATION_STAGES` stages, shortest first."""
    floor = max(MIN_PREFIX, 10 * n_vars)
    sizes = [int(n)]
    while len(sizes) < CONTINUATION_STAGES and sizes[-1] // 2 >= floor:
        sizes.append(sizes[-1] // 2)
    return sizes[::-1]


@dataclass
class _Prefix:
    """The first ``n`` samples of a record (what :func:`refine_output_error` reads of a data set)."""

    t: np.ndarray
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    jump_times: dict[str, list[float]]

    @classmethod
    def of(cls, data, n: int) -> "_Prefix":
        t = np.asarray(data.t, dtype=float)
        end = float(t[n - 1])
        return cls(t[:n], {k: np.asarray(v)[:n] for k, v in data.inputs.items()},
                   {k: np.asarray(v)[:n] for k, v in data.outputs.items()},
                   {k: [float(x) for x in v if float(x) <= end]
                    for k, v in (getattr(data, "jump_times", None) or {}).items()})


def _continued(model, data, start: Mapping[str, float], initial_states, options: dict) -> Refinement:
    """Horizon continuation (module docstring): growing prefixes, each from the previous estimates."""
    t_begin, cpu_begin = time.perf_counter(), time.process_time()
    n = int(np.asarray(data.t).size)
    outputs = tuple(y for y in model.outputs if y in data.outputs)
    if outputs and not options["sigmas"]:
        options["sigmas"] = _noise(data, outputs, data.t)   # the whole record's noise levels in every stage
    free = tuple(model.parameters) if options["free"] is None else tuple(options["free"])
    n_states = len(model.states) if options["estimate_initial"] else 0
    sizes = horizons(n, len(free) + n_states)
    seconds = float(options["seconds"])
    params = {p: float(start.get(p, q.guess)) for p, q in model.parameters.items()}
    first = dict(params)
    x0 = dict(initial_states) if initial_states else None
    stages, nfev, res = [], 0, None
    for i, size in enumerate(sizes):
        left = seconds - (time.process_time() - cpu_begin)
        share = left * size / sum(sizes[i:])
        part = data if size == n else _Prefix.of(data, size)
        res = refine_output_error(model, part, params, initial_states=x0,
                                  **{**options, "seconds": max(share, 0.0),     # the last stage's are reported
                                     "input_noise_draws": options["input_noise_draws"] if size == n else 0})
        nfev += res.nfev
        stages.append({"samples": size, "cost": res.cost, "rms": dict(res.rms), "nfev": res.nfev,
                       "estimates": dict(res.estimates)})
        if all(math.isfinite(v) for v in res.estimates.values()):
            params = dict(res.estimates)
            if options["estimate_initial"]:
                x0 = dict(res.initial_states)
    res.horizons, res.nfev, res.start = stages, nfev, first
    res.seconds = time.perf_counter() - t_begin
    note = f"horizon continuation over {len(sizes)} prefixes ({', '.join(str(s) for s in sizes)} samples)"
    res.message = f"{note}; {res.message}" if res.message else note
    return res


def _simulable_start(problem: OutputErrorProblem, replay: Replay, x: np.ndarray, labels, outputs):
    """``x`` if the model simulates there; else ``x`` with the initial state from the data (then
    the declared one, then zeros); returns the start and a note saying what was replaced."""
    if problem.simulate(x)[0] is not None or not labels:
        return x, ""
    n_free = len(problem.free)
    for what, guess in (("the first samples", replay.initial_guess(outputs)),
                        ("the model's simulation.initial", replay.initial_guess(None)),
                        ("zeros", {lab: 0.0 for lab in labels})):
        y = x.copy()
        y[n_free:problem.n_core] = [guess[lab] for lab in labels]
        if problem.simulate(y)[0] is not None:
            return y, (f"the model does not simulate from the given initial state; the refinement started "
                       f"from the initial state of {what}")
    return x, "the model does not simulate from the start point"


def _timed(problem: OutputErrorProblem, z, deadline: float) -> np.ndarray:
    if time.process_time() > deadline:
        raise _OutOfTime
    return problem.residual(z)


def _inside(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``x`` moved strictly inside finite bounds (least_squares needs a feasible start)."""
    x = x.copy()
    for i in range(x.size):
        width = hi[i] - lo[i]
        margin = 1e-6 * (abs(x[i]) if x[i] != 0 else 1.0)
        if math.isfinite(width):
            margin = min(margin, 0.25 * width)
        if x[i] <= lo[i]:
            x[i] = lo[i] + margin
        if x[i] >= hi[i]:
            x[i] = hi[i] - margin
    return x


def cramer_rao(model, t, inputs: Mapping[str, np.ndarray], true_params: Mapping[str, float],
               true_initial: Mapping[str, float], sigmas: Mapping[str, float], *,
               jump_times: Mapping[str, Sequence[float]] | None = None, free: Sequence[str] | None = None,
               estimate_initial: bool = True, input_sigmas: Mapping[str, float] | None = None) -> dict[str, float]:
    """Cramér–Rao standard deviations: ``sqrt(diag(F⁻¹))``, ``F = Σ_y S_yᵀ S_y / σ_y²``.

    ``S_y`` are the sensitivities of output ``y`` at the true values (central differences of
    the replayed model, driven by ``inputs``: pass the clean inputs of a simulation). With
    ``estimate_initial`` (default) the initial states are nuisance parameters, as in
    :func:`refine_output_error`, and their bounds are returned too. ``input_sigmas``
    ({input: noise std}) makes the levels of each step input (``jump_times``) nuisance
    parameters too, measured by their noisy samples: the bound when the input is measured with
    noise (errors in variables); without it the input is known exactly. ``inf`` marks a
    variable the outputs do not determine.
    """
    model = getattr(model, "original", None) or model  # a polynomial twin: the original model
    replay = Replay.build(model, t, inputs, jump_times)
    free = tuple(model.parameters) if free is None else tuple(free)
    x0 = replay.initial_guess(None)
    for k, v in true_initial.items():
        lab = state_label(k)
        if lab not in x0:
            raise DataError(f"{k} is not a component of the initial state", where="true_initial",
                            fix=f"use {', '.join(replay.labels)}")
        x0[lab] = float(v)
    outputs = tuple(y for y in model.outputs if y in sigmas)
    values = {p: float(true_params[p]) for p in model.parameters}
    labels = replay.labels if estimate_initial else ()
    problem = OutputErrorProblem(replay, {p: v for p, v in values.items() if p not in free}, free, labels, None,
                       {y: sigmas[y] for y in outputs}, [x0[lab] for lab in replay.labels], input_sigmas)
    x = np.array([values[p] for p in free] + [x0[lab] for lab in labels] + problem.start_levels(), dtype=float)
    problem.scale = variable_scales(problem, x)
    z = x / problem.scale
    fun = lambda zz: problem.residual(zz, raw=True)  # noqa: E731
    J = finite_jacobian(problem, z, fun(z), 1e-5, central=True, fun=fun)
    cov = gauss_newton_covariance(J, 1.0, problem.scale)
    return {nm: (math.sqrt(cov[i, i]) if math.isfinite(cov[i, i]) and cov[i, i] >= 0 else math.inf)
            for i, nm in enumerate(problem.names[:problem.n_core])}
