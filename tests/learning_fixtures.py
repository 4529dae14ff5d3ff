"""Small hand-written bundles with exact data for fast learning tests.

First-order lag ``y' + a*y - b*u = 0`` (one output y, one step input u):
exact solution between jumps ``y(t) = y_ss + (y0 - y_ss) exp(-a (t - t0))``
with ``y_ss = b u / a``.
"""
from __future__ import annotations

import types

import numpy as np
from rpinn.elimination import arr as A
from rpinn.elimination.structural.continuity import continuous_orders

TRUE_A, TRUE_B = 2.0, 3.0


def lag_bundle(guess_a=1.0, guess_b=1.0, *, with_model=False) -> A.ArrBundle:
    expr = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.par("b"), A.sig("u", 0)))
    model = None
    if with_model:
        model = {"states": ["x"], "algebraic": [], "equations": [
            {"name": "e1", "kind": "dynamic", "faults": [],
             "expr": A.add(A.var("x", 1), A.mul(A.par("a"), A.var("x", 0)),
                           A.mul(A.num(-1), A.par("b"), A.sig("u", 0)))},
            {"name": "y", "kind": "output", "faults": [], "expr": A.add(A.sig("y", 0), A.mul(A.num(-1), A.var("x", 0)))},
        ]}
        model["continuity"] = continuous_orders(model, {"y": "output", "u": "input"})   # as derive writes it
    return A.ArrBundle(system="lag", method="hand", signals=[{"name": "y", "role": "output"},
                                                            {"name": "u", "role": "input"}],
                       parameters=[{"name": "a", "guess": guess_a, "bounds": [0.0, None], "true": TRUE_A},
                                   {"name": "b", "guess": guess_b, "bounds": [0.0, None], "true": TRUE_B}],
                       constants={}, arrs=[A.Arr(name="ARR1", equations=["e1", "y"], expr=expr)], model=model)


def lag_data(n=400, t_end=2.0, jump=1.0, u0=1.0, u1=2.0, noise=0.0, seed=0):
    t = np.linspace(0.0, t_end, n)
    u = np.where(t < jump, u0, u1)
    y = np.empty(n)
    y_jump = (TRUE_B * u0 / TRUE_A) * (1 - np.exp(-TRUE_A * jump))
    first = t < jump
    y[first] = (TRUE_B * u0 / TRUE_A) * (1 - np.exp(-TRUE_A * t[first]))
    yss = TRUE_B * u1 / TRUE_A
    y[~first] = yss + (y_jump - yss) * np.exp(-TRUE_A * (t[~first] - jump))
    rng = np.random.default_rng(seed)
    y = y + noise * rng.normal(size=n)
    return types.SimpleNamespace(t=t, inputs={"u": u}, outputs={"y": y}, jump_times={"u": [float(t[~first][0])]},
                                 path="lag.csv")
