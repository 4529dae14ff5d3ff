"""Time the R-PINN paper's data set: 10000 RK4 steps (h = 1e-4) of the friction drive.

Prints a table. Compares, in the same process on the same input:

* ``compiled RK4 loop``: rpinn's generated integrator (right-hand side inlined, plain floats);
* ``simulate() total``: the whole ``simulate('friction')`` call (inputs, integration, outputs,
  valid-region check, noise) on an already-compiled model;
* ``naive RK4 (lambdify)``: the obvious implementation, a Python RK4 loop calling one
  sympy-lambdified numpy right-hand side of the state vector per stage;
* ``scipy solve_ivp``: rpinn's ``--solver scipy`` path (DOP853, rtol 1e-10).

Run:  .venv/bin/python bench/simulate.py [--repeat N]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import sympy as sp

from rpinn.elimination.jets import constant, jet
from rpinn.elimination.simulation import simulate
from rpinn.elimination.simulation.compile import compile_model
from rpinn.elimination.simulation.inputs import Grid, make_signal
from rpinn.elimination.simulation.noise import INPUT_STREAM, generator
from rpinn.elimination.simulation.solvers import rk4
from rpinn.systems import load


def timed(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def naive_rk4(model, u, dt):
    """Reference implementation: lambdified numpy rhs f(x, u) called 4 times per step."""
    subs = {constant(k): v for k, v in model.constants.items()}
    subs.update({constant(k): p.true for k, p in model.parameters.items()})
    x = [jet(s) for s in model.states]
    uu = jet("U")
    TL, Ts, Fc = (jet(v) for v in model.algebraic)
    sol = {Fc: model.equation("e6").rhs}
    sol[TL] = model.equation("e4").rhs.xreplace(sol)
    sol[Ts] = model.equation("e5").rhs.xreplace(sol)
    rhs = []
    for e, s in (("e1", "i"), ("e2", "w1"), ("e3", "w2")):
        eq = model.equation(e)
        d = sp.solve(eq.lhs - eq.rhs, jet(s, 1))[0]
        rhs.append(d.xreplace(sol).xreplace(subs))
    f = sp.lambdify([x, uu], rhs, "numpy")
    X = np.zeros((u.size, 3))
    xk = np.zeros(3)
    for k in range(u.size - 1):
        uk = u[k]
        k1 = np.array(f(xk, uk))
        k2 = np.array(f(xk + dt / 2 * k1, uk))
        k3 = np.array(f(xk + dt / 2 * k2, uk))
        k4 = np.array(f(xk + dt * k3, uk))
        xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        X[k + 1] = xk
    return X


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    model = load("friction")
    t0 = time.perf_counter()
    system = compile_model(model)
    t_compile = time.perf_counter() - t0
    grid = Grid(1e-4, 10000)
    sig = make_signal(model, "U", model.simulation["inputs"]["U"], grid, generator(0, INPUT_STREAM, "U"))
    params = [p.true for p in model.parameters.values()]
    zeros = np.zeros(grid.n)

    def loop():
        return rk4(system, [0.0, 0.0, 0.0], [sig], [zeros] * 3, params, [0.0, 0.0, 0.0], grid, 1e9)

    X, _, _ = loop()
    t_loop = timed(loop, args.repeat)
    t_total = timed(lambda: simulate(model), args.repeat)
    t_naive = timed(lambda: naive_rk4(model, sig.values, 1e-4), 1)
    Xn = naive_rk4(model, sig.values, 1e-4)
    t_scipy = timed(lambda: simulate(model, solver="scipy"), 1)
    agree = float(np.max(np.abs(Xn.T - X)))
    rows = [("compile (sympy, once per model)", t_compile),
            ("compiled RK4 loop, 10000 steps", t_loop),
            ("simulate() total (compiled model)", t_total),
            ("naive RK4 (lambdify per stage)", t_naive),
            ("scipy solve_ivp (DOP853)", t_scipy)]
    print("friction drive, paper protocol: RK4, h = 1e-4, N_d = 10000 samples")
    print(f"{'what':<38} {'seconds':>9} {'vs loop':>8}")
    for name, t in rows:
        print(f"{name:<38} {t:9.4f} {t / t_loop:8.1f}")
    print(f"max |compiled - naive| over the states: {agree:.2e}")


if __name__ == "__main__":
    main()
