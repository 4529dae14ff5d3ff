"""Time integration of a :class:`~.compile.CompiledSystem` on the sample grid.

``rk4`` is the classical fixed-step fourth-order Runge–Kutta method with step
``dt`` (the R-PINN paper's protocol), run by the compiled ``integrate`` loop.
``scipy`` calls :func:`scipy.integrate.solve_ivp` (default DOP853, rtol 1e-10,
atol 1e-12) segment by segment between input jumps and fault onsets, so the
adaptive method never steps across a discontinuity.

Both return the ODE state on the grid (one row per state component), the
algebraic variables on the grid, and ``None`` or a failure ``(k, reason, state)``.

References
----------
Hairer, E., Nørsett, S. P., Wanner, G. (1993). Solving Ordinary Differential
Equations I, 2nd ed., Springer, Sec. II.1 (RK4) and II.5 (DOP853).
"""
from __future__ import annotations

import numpy as np

from .compile import CompiledSystem, NumericFailure
from .inputs import Grid, Signal


def rk4(system: CompiledSystem, x0, signals: list[Signal], faults: list[np.ndarray], params, z0, grid: Grid,
        limit: float):
    """Fixed-step RK4 over the whole grid; inputs are sampled at the RK4 stage times."""
    ua, um, ub = [], [], []
    for s in signals:
        a, m, b = s.stages()
        ua.append(a.tolist())
        um.append(m.tolist())
        ub.append(b.tolist())
    fa = [f.tolist() for f in faults]
    rx, rz, fail = system.integrate(list(x0), ua, um, ub, fa, list(params), list(z0), grid.dt, limit, grid.n)
    return np.array(rx, dtype=float).reshape(len(x0), grid.n), np.array(rz, dtype=float).reshape(len(z0), grid.n), fail


def breakpoints(signals: list[Signal], faults: list[np.ndarray], grid: Grid) -> list[int]:
    """Sample indices where an input jumps or a fault starts, with 0 and n - 1."""
    idx = {0, grid.n - 1}
    for s in signals:
        if s.piecewise_constant:
            idx.update(int(k) for k in np.flatnonzero(np.diff(s.values) != 0) + 1)
    for f in faults:
        idx.update(int(k) for k in np.flatnonzero(np.diff(f) != 0) + 1)
    return sorted(idx)


def scipy_ivp(system: CompiledSystem, x0, signals: list[Signal], faults: list[np.ndarray], params, z0,
              grid: Grid, limit: float, options: dict):
    """Adaptive integration with :func:`scipy.integrate.solve_ivp`, restarted at every breakpoint."""
    from scipy.integrate import solve_ivp

    t = grid.t
    n_x = len(x0)
    X = np.zeros((n_x, grid.n))
    X[:, 0] = x0
    params = list(params)
    zcur = [list(z0)]
    bps = breakpoints(signals, faults, grid)
    budget = [int(options.get("max_evaluations", 0)) or 2000 * grid.n]
    for a, b in zip(bps, bps[1:]):
        F = [float(f[a]) for f in faults]

        def fun(tt, y, a=a, F=F):
            budget[0] -= 1
            if budget[0] < 0:
                raise NumericFailure(f"solve_ivp used up its budget of right-hand-side evaluations (the model may "
                                     f"be stiff: try simulation.scipy.method: Radau or LSODA)")
            U = [s.at(tt, a) for s in signals]
            dx, z = system.stage(list(y), U, F, params, zcur[0])
            zcur[0] = z
            return dx

        try:
            sol = solve_ivp(fun, (t[a], t[b]), X[:, a], method=options.get("method", "DOP853"),
                            t_eval=t[a:b + 1], rtol=options.get("rtol", 1e-10), atol=options.get("atol", 1e-12))
        except (ZeroDivisionError, OverflowError, ValueError, NumericFailure) as exc:
            return X, _algebraic(system, X, signals, faults, params, z0, grid, a), (a, exc, X[:, a].tolist())
        if sol.status != 0 or sol.y.shape[1] != b - a + 1:
            bad = a + max(sol.y.shape[1] - 1, 0)
            state = sol.y[:, -1].tolist() if sol.y.size else X[:, a].tolist()
            return X, _algebraic(system, X, signals, faults, params, z0, grid, a), (bad, sol.message, state)
        X[:, a:b + 1] = sol.y
        ok = np.all(np.isfinite(sol.y) & (np.abs(sol.y) < limit), axis=0)
        if not ok.all():
            k = a + int(np.argmin(ok))
            return X, _algebraic(system, X, signals, faults, params, z0, grid, a), (k, "limit", X[:, k].tolist())
    return X, _algebraic(system, X, signals, faults, params, z0, grid, grid.n), None


def _algebraic(system, X, signals, faults, params, z0, grid, upto: int) -> np.ndarray:
    """The algebraic variables at the samples ``0..upto-1`` (right-continuous inputs)."""
    Z = np.zeros((len(z0), grid.n))
    z = list(z0)
    values = [s.values.tolist() for s in signals]
    fvals = [f.tolist() for f in faults]
    for k in range(upto):
        try:
            _, z = system.stage(X[:, k].tolist(), [v[k] for v in values], [f[k] for f in fvals], params, z)
        except (ZeroDivisionError, OverflowError, ValueError, NumericFailure):
            break
        Z[:, k] = z
    return Z
