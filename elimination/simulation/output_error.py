"""The output-error least-squares problem: scaled variables, residuals, Jacobian, covariance.

:class:`OutputErrorProblem` maps scaled variables ``z = x / scale`` over (free parameters,
initial state, step-input levels) to the residual vector: each output's simulated minus
measured samples divided by its noise level, then each estimated input level's samples
against it divided by the input's noise level. A trial at which the replay fails gets
:data:`PENALTY` for every sample from the failure on. :func:`finite_jacobian` differentiates it,
:func:`gauss_newton_covariance` turns a Jacobian into ``s² (JᵀJ)⁺`` with ``inf`` for the
directions the data do not determine. Used by :mod:`.refine` (the refinement and the
Cramér–Rao bound).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .replay import Replay, ReplayFailure

PENALTY = 1.0e3   # residual (in noise units) of each sample a failed simulation does not reach
RANK_RTOL = 1.0e-8



@dataclass(frozen=True)
class InputLevel:
    """One segment level of a step input, estimated with its own samples as measurements."""

    signal: int
    a: int
    b: int
    samples: np.ndarray
    sigma: float


class OutputErrorProblem:
    """Scaled variables ``z = x / scale`` over (free parameters, initial states, input levels)."""

    def __init__(self, replay: Replay, fixed: dict[str, float], free: Sequence[str], x0_labels: Sequence[str],
                 measured: Mapping[str, np.ndarray] | None, sigmas: Mapping[str, float],
                 fixed_x0: Sequence[float] = (), input_sigmas: Mapping[str, float] | None = None):
        self.replay, self.fixed, self.free, self.x0_labels = replay, fixed, tuple(free), tuple(x0_labels)
        self.fixed_x0 = [float(v) for v in fixed_x0]
        self.levels: list[InputLevel] = []
        level_names = []
        for i, sgl in enumerate(replay.signals):
            sig_u = (input_sigmas or {}).get(sgl.name, 0.0)
            if sgl.name not in replay.segments or not sig_u > 0:
                continue
            raw = replay.samples[sgl.name]
            for j, (a, b) in enumerate(replay.segments[sgl.name]):
                self.levels.append(InputLevel(i, a, b, raw[a:b], float(sig_u)))
                level_names.append(f"{sgl.name}[{j}]")
        self.n_core = len(self.free) + len(self.x0_labels)
        self.names = self.free + self.x0_labels + tuple(level_names)
        self.outputs = tuple(sigmas)
        self.sigmas = {y: float(sigmas[y]) for y in self.outputs}
        n = replay.t.size
        if measured is None:
            self.data = {y: np.zeros(n) for y in self.outputs}
            self.mask = {y: np.ones(n, dtype=bool) for y in self.outputs}
        else:
            self.data = {y: np.asarray(measured[y], dtype=float) for y in self.outputs}
            self.mask = {y: np.isfinite(self.data[y]) for y in self.outputs}
        self.scale = np.ones(len(self.names))
        self.nfev = 0

    def start_levels(self) -> list[float]:
        return [float(self.replay.signals[lv.signal].values[lv.a]) for lv in self.levels]

    def unpack(self, x: np.ndarray) -> tuple[dict[str, float], list[float]]:
        """Parameters and initial state of ``x``; sets the input levels in the replay's signals."""
        nf, nc = len(self.free), self.n_core
        params = dict(self.fixed)
        params.update({p: float(v) for p, v in zip(self.free, x[:nf])})
        x0 = [float(v) for v in x[nf:nc]] if self.x0_labels else list(self.fixed_x0)
        for lv, v in zip(self.levels, x[nc:]):
            self.replay.signals[lv.signal].values[lv.a:lv.b] = float(v)
        return params, x0

    def simulate(self, x: np.ndarray):
        params, x0 = self.unpack(x)
        self.nfev += 1
        try:
            return self.replay.outputs(params, x0), None
        except ReplayFailure as exc:
            return None, exc.k

    def residual(self, z: np.ndarray, raw: bool = False) -> np.ndarray:
        x = np.asarray(z) * self.scale
        out, k = self.simulate(x)
        parts = []
        for y in self.outputs:
            m = self.mask[y]
            if out is None:
                r = np.full(self.replay.t.size, PENALTY)
                if k:
                    r[:k] = 0.0
            else:
                r = (out[y] - self.data[y]) / self.sigmas[y] if not raw else out[y] / self.sigmas[y]
            parts.append(r[m])
        for lv, v in zip(self.levels, x[self.n_core:]):
            parts.append((np.full(lv.b - lv.a, v) - (0.0 if raw else lv.samples)) / lv.sigma)
        return np.concatenate(parts)

    def split(self, r: np.ndarray) -> dict[str, np.ndarray]:
        out, i = {}, 0
        for y in self.outputs:
            n = int(self.mask[y].sum())
            out[y], i = r[i:i + n], i + n
        for lv in self.levels:   # the input samples against the estimated levels, per input
            name = self.replay.signals[lv.signal].name
            n = lv.b - lv.a
            out[name], i = np.concatenate([out.get(name, np.zeros(0)), r[i:i + n]]), i + n
        return out


def finite_jacobian(problem: OutputErrorProblem, z: np.ndarray, r0: np.ndarray, step: float, central: bool = False,
              fun=None) -> np.ndarray:
    fun = fun or problem.residual
    J = np.empty((r0.size, z.size))
    for j in range(z.size):
        h = step * max(1.0, abs(z[j]))
        zp = z.copy()
        zp[j] += h
        if central:
            zm = z.copy()
            zm[j] -= h
            J[:, j] = (fun(zp) - fun(zm)) / (2 * h)
        else:
            J[:, j] = (fun(zp) - r0) / h
    return J


def gauss_newton_covariance(J: np.ndarray, s2: float, scale: np.ndarray, *, mask: bool = True) -> np.ndarray:
    """``s² (JᵀJ)⁺`` in the original variables, with ``inf`` where a direction is undetermined
    (``mask=False``: the pseudo-inverse as it is, right for the variance of an estimable function
    ``g`` whose gradient lies in the row space of ``J``, e.g. an identifiable combination)."""
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    U, sv, Vt = np.linalg.svd(J / norms, full_matrices=False)
    keep = sv > RANK_RTOL * (sv[0] if sv.size else 0.0)
    Vk = Vt[keep].T / sv[keep]
    cov = s2 * (Vk @ Vk.T) / np.outer(norms, norms)
    cov = cov * np.outer(scale, scale)
    null = Vt[~keep]
    if mask and null.size:
        bad = np.any(np.abs(null) > 1e-6, axis=0)
        cov[bad, :] = np.inf
        cov[:, bad] = np.inf
    return cov


def variable_scales(problem: OutputErrorProblem, x: np.ndarray) -> np.ndarray:
    """Parameters and input levels scale by their start value, initial states by the size of their
    trajectory."""
    scale = np.array([abs(v) if v != 0 else 1.0 for v in x], dtype=float)
    n_free = len(problem.free)
    if problem.x0_labels:
        replay = problem.replay
        params, x0 = problem.unpack(x)
        try:
            traj = state_sizes(replay, params, x0)
        except Exception:  # a start that does not simulate: fall back on the values
            traj = None
        for i in range(n_free, problem.n_core):
            size = traj[i - n_free] if traj is not None else 0.0
            scale[i] = max(abs(x[i]), size) or 1.0
    return scale


def state_sizes(replay: Replay, params, x0) -> list[float]:
    """max |x_k(t)| of each initial-state component along the start trajectory."""
    from .solvers import rk4
    system, grid = replay.system, replay.grid
    p = [float(params[q]) for q in replay.model.parameters]
    faults = [np.zeros(grid.n) for _ in system.faults]
    with np.errstate(all="ignore"):
        _, z0 = system.stage(list(x0), [float(s.applied[0]) for s in replay.signals], [0.0] * len(faults), p,
                             list(replay.z_guess), init=True, log=None)
        X, _, _ = rk4(system, list(x0), replay.signals, faults, p, z0, grid, replay.limit)
    sizes = np.nanmax(np.abs(np.where(np.isfinite(X), X, np.nan)), axis=1)
    return [float(s) if math.isfinite(s) else 0.0 for s in sizes]
