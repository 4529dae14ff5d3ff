"""The learning zoo: rpinn against an independent output-error baseline on literature models.

    .venv/bin/python bench/learning_zoo.py                       # every zoo model, seeds 0-4 (long)
    .venv/bin/python bench/learning_zoo.py --quick               # three models, seed 0
    .venv/bin/python bench/learning_zoo.py --models duffing,sir_scaled --seeds 0,1 --json zoo.json
    .venv/bin/python bench/learning_zoo.py --models duffing --seeds 0,1 --refine none   # R-PINN stage alone

For each model (``docs/zoo.md``) and seed: simulate the model's default data set at 50 dB SNR
(``rpinn.elimination.simulation.simulate(model, seed=s, snr_db=50)``), then, in the same process
and on the same data,

* **rpinn**: ``rpinn.learning.fit_model(model, data)`` when the installed rpinn has it (R-PINN
  stage plus its output-error refinement), else ``rpinn.learning.fit(derive(model), data)``;
* **baseline**: classical output-error least squares written here, independent of rpinn's
  simulator: the model's equations are solved symbolically for the state derivatives (sympy,
  once), lambdified to numpy, integrated by fixed-step RK4 on the data's grid with the *clean*
  input (zero-order hold for piecewise-constant inputs, a cubic spline for smooth ones — the usual
  output-error assumption of a known input), parameters (log scale where bounded below by 0) and
  all initial states estimated by ``scipy.optimize.least_squares`` from the YAML guesses (initial
  states: the first sample for measured ones, the ``simulation.initial`` value for the others).
  The Jacobian's finite differences are integrated as one batch (one RK4 pass for all columns).

Printed per model: per-parameter relative errors (mean and max over seeds, %) of rpinn and the
baseline, seconds per fit, which start the refinement reported (``refinement.started_from``), the parameters rpinn flags as non-identifiable (``identifiable`` in
``result.to_dict()['parameters']``, when present) and those that are not identifiable from the
literature (with their identifiable combination, whose error is reported instead); last, one line
per method: "N of M identifiable parameters within 1 % on every seed". Not a test.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback

import numpy as np

#: the zoo (docs/zoo.md), in print order
ZOO = ("lotka_volterra", "pk_two_step", "pk_two_smooth", "duffing", "van_der_pol", "fitzhugh_nagumo",
       "sir_scaled", "three_tank_pumps", "kinetics_abc", "two_mass_spring", "rlc_nonlinear",
       "dc_motor", "two_compartment", "three_tank_torricelli",
       "brusselator", "chemostat_monod", "mass_spring_damper", "lorenz", "rosenzweig_macarthur", "bergman_minimal")
QUICK = ("duffing", "kinetics_abc", "sir_scaled")

#: what the literature says is NOT identifiable, and the identifiable combinations reported instead
#: (name -> function of the parameter dict); every other parameter of a zoo model is identifiable.
LITERATURE = {
    "sir_scaled": {"non_identifiable": ("beta", "K"),
                   "combinations": {"beta/K": lambda p: p["beta"] / p["K"]}},
}

SNR_DB = 50.0
WITHIN = 0.01


# ----------------------------------------------------------------------------- baseline
class OutputErrorModel:
    """A numpy right-hand side built from the model's equations (sympy once, no rpinn simulator)."""

    def __init__(self, model, driven=()):
        import sympy as sp

        from rpinn.elimination.jets import constant, jet

        self.model = model
        self.free = tuple(driven)          # algebraic variables given as signals, e.g. an unknown load
        self.driving = tuple(model.inputs) + self.free
        determined = [z for z in model.algebraic if z not in self.free]
        consts = {constant(c): sp.Rational(str(v)) for c, v in model.constants.items()}
        eqs = [e.residual.xreplace(consts) for e in model.equations if e.kind != "output"]
        if any(jets_order(e, model.states) > 1 for e in eqs):
            raise NotImplementedError("baseline: only first-order state equations")
        unknowns = [jet(s, 1) for s in model.states] + [jet(z, 0) for z in determined]
        sols = sp.solve(eqs, unknowns, dict=True)
        if len(sols) != 1:
            raise NotImplementedError(f"baseline: {len(sols)} solutions for the state derivatives")
        sol = sols[0]
        self.params = tuple(model.parameters)
        args = ([jet(s, 0) for s in model.states] + [jet(u, 0) for u in self.driving]
                + [constant(p) for p in self.params])
        self._f = sp.lambdify(args, [sol[jet(s, 1)] for s in model.states], "numpy")   # one call per stage
        outs = []
        for y in model.outputs:
            e = model.equation(y)
            ysol = sp.solve(e.residual.xreplace(consts), jet(y, 0))
            outs.append(ysol[0].xreplace({jet(z, 0): sol[jet(z, 0)] for z in determined}))
        self._h = sp.lambdify(args, outs, "numpy")

    def simulate(self, x0, p, u_a, u_m, dt, n):
        """RK4 on the grid; ``x0``: (n_states, batch), ``p``: (n_params, batch); u_a[i], u_m[i]:
        input i at t_k and t_k + dt/2 (arrays (n, 1)). Returns outputs (n_out, batch, n)."""
        x = [np.array(v, dtype=float) for v in x0]
        batch = x[0].shape
        X = np.empty((len(x), batch[0], n))
        f = self._f

        def F(xs, us):
            return [np.broadcast_to(v, batch) for v in f(*xs, *us, *p)]

        with np.errstate(all="ignore"):
            for k in range(n):
                for j, v in enumerate(x):
                    X[j, :, k] = v
                if k == n - 1:
                    break
                ua = [u[k] for u in u_a]
                um = [u[k] for u in u_m]
                # a held (piecewise-constant) input keeps its value over the whole step
                ub = [u[k] if pc else u[k + 1] for u, pc in zip(u_a, self.piecewise)]
                k1 = F(x, ua)
                k2 = F([a + 0.5 * dt * b for a, b in zip(x, k1)], um)
                k3 = F([a + 0.5 * dt * b for a, b in zip(x, k2)], um)
                k4 = F([a + dt * b for a, b in zip(x, k3)], ub)
                x = [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
            us = [u[:, 0][None, :] for u in u_a]
            ps = [np.asarray(v)[:, None] if np.ndim(v) else v for v in p]
            ys = self._h(*list(X), *us, *ps)
        return np.array([np.broadcast_to(y, (batch[0], n)) for y in ys])


def jets_order(expr, states):
    from rpinn.elimination.jets import jets_in
    orders = jets_in(expr, frozenset(states))
    return max(orders.values(), default=0)


def output_error(model, data, clean):
    """Output-error least squares; returns (estimates, seconds)."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    model = getattr(model, "original", None) or model   # a polynomial twin: the model as written (sqrt, ...)
    oe = OutputErrorModel(model, [z for z in model.algebraic if z in data.meta.get("inputs", {})])
    t = np.asarray(data.t, dtype=float)
    n, dt = len(t), float(t[1] - t[0])
    kinds = {u: spec.get("kind") for u, spec in data.meta.get("inputs", {}).items()}
    oe.piecewise = [kinds.get(u) in ("steps", "piecewise", "prbs", "constant", "csv") for u in oe.driving]
    u_a, u_m = [], []
    for u, pc in zip(oe.driving, oe.piecewise):
        vals = np.asarray(clean[u], dtype=float)
        u_a.append(vals[:, None])
        if pc:
            u_m.append(vals[:, None])
        else:
            u_m.append(CubicSpline(t, vals)(t + 0.5 * dt)[:, None])
    outs = list(model.outputs)
    Y = np.array([np.asarray(data.outputs[o], dtype=float) for o in outs])
    scale = np.array([np.std(y) or 1.0 for y in Y])
    names = list(oe.params)
    guess = np.array([model.parameters[p].guess for p in names], dtype=float)
    logs = np.array([(model.parameters[p].bounds[0] == 0 and model.parameters[p].guess > 0) for p in names])
    init = dict(model.simulation.get("initial") or {})
    measured = {model.outputs[o].strip(): Y[i, 0] for i, o in enumerate(outs)}
    x_start = np.array([measured.get(s, float(init.get(s, 0.0))) for s in model.states], dtype=float)
    x_unit = np.array([max(abs(v), 1e-3 * max(np.max(np.abs(Y)), 1.0)) for v in x_start])
    npar = len(names)

    def unpack(theta):                     # theta: (n_vars, batch)
        th_p, th_x = theta[:npar], theta[npar:]
        p = np.where(logs[:, None], guess[:, None] * np.exp(th_p), guess[:, None] * (1 + th_p))
        x0 = x_start[:, None] + x_unit[:, None] * th_x
        return p, x0

    def residuals_of(theta):               # (batch, n_out * n)
        p, x0 = unpack(theta)
        ys = oe.simulate(list(x0), list(p), u_a, u_m, dt, n)
        r = (ys - Y[:, None, :]) / scale[:, None, None]
        r = np.transpose(r, (1, 0, 2)).reshape(theta.shape[1], -1)
        return np.where(np.isfinite(r), np.clip(r, -1e6, 1e6), 1e6)

    cache = {}

    def fun(theta):
        key = theta.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = residuals_of(theta[:, None])[0]
        return cache[key]

    def jac(theta):
        h = 1e-7 * np.maximum(1.0, np.abs(theta))
        cols = theta[:, None] + np.diag(h)
        R = residuals_of(np.concatenate([theta[:, None], cols], axis=1))
        return ((R[1:] - R[0]) / h[:, None]).T

    theta0 = np.zeros(npar + len(model.states))
    sol = least_squares(fun, theta0, jac=jac, method="lm", xtol=1e-12, ftol=1e-12, max_nfev=400)
    p, _ = unpack(sol.x[:, None])
    return {name: float(p[i, 0]) for i, name in enumerate(names)}, time.perf_counter() - t0


# ----------------------------------------------------------------------------- rpinn
def rpinn_fit(model, data, seed, refine=None):
    """``fit_model(model, data)`` if available, else ``fit(derive(model), data)``; (result, which).
    ``refine``: passed to ``fit_model`` when given (``"none"``: the R-PINN stage alone)."""
    import inspect

    import rpinn.learning as L
    if hasattr(L, "fit_model"):
        kw = {"seed": seed} if "seed" in inspect.signature(L.fit_model).parameters else {}
        if refine is not None:
            kw["refine"] = refine
        return L.fit_model(model, data, **kw), "fit_model"
    from rpinn.elimination.derive import derive
    return L.fit(derive(model), data), "fit"


def flags_of(result):
    try:
        params = result.to_dict().get("parameters", {})
    except Exception:  # noqa: BLE001 - a bench reports, it does not fail
        return {}
    return {k: v.get("identifiable") for k, v in params.items() if isinstance(v, dict)}


# ----------------------------------------------------------------------------- table
def rel(est, true):
    if est is None or true in (None, 0) or not math.isfinite(est):
        return None
    return abs(est - true) / abs(true)


def quantities(model, estimates):
    """Identifiable parameters and combinations of ``model``: name -> value (None when missing)."""
    lit = LITERATURE.get(model.name, {})
    non = set(lit.get("non_identifiable", ()))
    out = {p: estimates.get(p) for p in model.parameters if p not in non}
    for c, fn in lit.get("combinations", {}).items():
        try:
            out[c] = float(fn(estimates))
        except (KeyError, TypeError, ZeroDivisionError):
            out[c] = None
    return out


def run_model(name, seeds, refine=None):
    from rpinn.elimination.simulation import simulate
    from rpinn.systems import load

    model = load(name)
    truth = quantities(model, model.true_parameters())
    row = {"model": name,
           "quantities": {q: {"true": v, "rpinn": [], "rpinn_stage": [], "baseline": [], "cramer_rao": []}
                          for q, v in truth.items()},
           "rpinn_seconds": [], "rpinn_cpu_seconds": [], "baseline_seconds": [], "flagged_non_identifiable": [], "entry": None,
           "reported": [], "started_from": [], "refinement_rms": [], "warnings": [],
           "non_identifiable_literature": list(LITERATURE.get(name, {}).get("non_identifiable", ())),
           "errors": []}
    for seed in seeds:
        data = simulate(model, seed=seed, snr_db=SNR_DB)
        clean = data.clean
        bound = cramer_rao_of(model, data, row)
        for q in truth:
            row["quantities"][q]["cramer_rao"].append(bound.get(q))
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            res, row["entry"] = rpinn_fit(model, data, seed, refine)
            row["rpinn_seconds"].append(time.perf_counter() - t0)
            row["rpinn_cpu_seconds"].append(time.process_time() - c0)
            est = dict(res.estimates)
            stage = dict(getattr(res, "rpinn_estimates", None) or est)
            row["reported"].append(getattr(res, "reported", "rpinn"))
            info = getattr(res, "refinement", None) or {}
            row["started_from"].append(info.get("started_from"))
            row["refinement_rms"].append(info.get("rms"))
            row["warnings"].extend(f"seed {seed}: {w}" for w in getattr(res, "warnings", []))
            flagged = sorted(p for p, ok in flags_of(res).items() if ok is False)
            row["flagged_non_identifiable"] = sorted(set(row["flagged_non_identifiable"]) | set(flagged))
        except Exception as exc:  # noqa: BLE001
            row["errors"].append(f"rpinn seed {seed}: {type(exc).__name__}: {exc}")
            est, stage = {}, {}
        try:
            base, sec = output_error(model, data, clean)
            row["baseline_seconds"].append(sec)
        except Exception as exc:  # noqa: BLE001
            row["errors"].append(f"baseline seed {seed}: {type(exc).__name__}: {exc}")
            traceback.print_exc(file=sys.stderr)
            base = {}
        for method, e in (("rpinn", est), ("rpinn_stage", stage), ("baseline", base)):
            for q, v in quantities(model, e).items():
                row["quantities"][q][method].append(rel(v, truth[q]))
        cpu = f" ({row['rpinn_seconds'][-1]:.1f} s, {row['rpinn_cpu_seconds'][-1]:.1f} CPU s)" if est else ""
        print(f"  {name} seed {seed}: rpinn {fmt_est(est)}{cpu} | baseline {fmt_est(base)}", flush=True)
    return row


def cramer_rao_of(model, data, row):
    """Relative Cramér–Rao standard deviations at the truth ({parameter: sd / |true|}), initial
    states estimated, measured step inputs' levels as nuisance parameters (errors in variables),
    as rpinn's refinement sees the record; {} (and a note in the row) when it cannot be computed."""
    from rpinn.elimination.simulation.refine import cramer_rao

    true = model.true_parameters()
    sig = {k: float(v) for k, v in (data.meta.get("noise_sigma") or {}).items()}
    try:
        cr = cramer_rao(model, data.t, {u: data.clean[u] for u in model.inputs}, true,
                        data.meta.get("initial") or {}, {y: sig[y] for y in model.outputs if y in sig},
                        jump_times=data.jump_times,
                        input_sigmas={u: sig[u] for u in model.inputs if u in sig and data.jump_times.get(u)} or None)
    except Exception as exc:  # noqa: BLE001 -- a reference only; its failure must not hide the fits
        row["errors"].append(f"Cramér–Rao bound: {type(exc).__name__}: {exc}")
        return {}
    return {p: v / abs(true[p]) for p, v in cr.items() if p in true and true[p]}


def ratio(errs, bounds):
    """max over seeds of error / Cramér–Rao sd, or "-"."""
    r = [e / b for e, b in zip(errs, bounds) if e is not None and b and math.isfinite(b)]
    return f"{max(r):.2f}" if r and len(r) == len(errs) else "-"


def fmt_est(est):
    return ", ".join(f"{k}={v:.6g}" for k, v in est.items()) or "-"


def pct(xs, how):
    vals = [x for x in xs if x is not None]
    if not xs or len(vals) < len(xs):
        return "fail"
    v = float(np.mean(vals) if how == "mean" else np.max(vals))
    return f"{100 * v:.3f}"


def print_row(row):
    secs = lambda xs: f"{np.mean(xs):.1f}" if xs else "-"  # noqa: E731
    print(f"\n### {row['model']}  (rpinn via {row['entry']}: {secs(row['rpinn_seconds'])} s/fit, "
          f"{secs(row['rpinn_cpu_seconds'])} CPU s/fit; "
          f"baseline: {secs(row['baseline_seconds'])} s/fit; ratio "
          f"{(np.mean(row['rpinn_seconds']) / np.mean(row['baseline_seconds'])) if row['rpinn_seconds'] and row['baseline_seconds'] else float('nan'):.2f})")
    print(f"{'quantity':10s} {'true':>10s} {'rpinn mean%':>12s} {'rpinn max%':>11s} {'R-PINN stage max%':>18s} "
          f"{'base mean%':>11s} {'base max%':>10s} {'CR sd% mean':>12s} {'max err/CR':>11s}")
    for q, d in row["quantities"].items():
        cr = [b for b in d.get("cramer_rao", []) if b is not None]
        crm = f"{100 * float(np.mean(cr)):.3f}" if cr and len(cr) == len(d["cramer_rao"]) else "-"
        print(f"{q:10s} {d['true']:10.4g} {pct(d['rpinn'], 'mean'):>12s} {pct(d['rpinn'], 'max'):>11s} "
              f"{pct(d['rpinn_stage'], 'max'):>18s} {pct(d['baseline'], 'mean'):>11s} {pct(d['baseline'], 'max'):>10s} "
              f"{crm:>12s} {ratio(d['rpinn'], d.get('cramer_rao', [])):>11s}")
    if row["reported"]:
        print(f"rpinn reported: {', '.join(row['reported'])}")
    if any(row["started_from"]):
        print(f"refined from: {'; '.join(str(s) for s in row['started_from'])}")
    lit = row["non_identifiable_literature"]
    print(f"not identifiable (literature): {', '.join(lit) or 'none'};  "
          f"flagged by rpinn: {', '.join(row['flagged_non_identifiable']) or 'none'}")
    for e in row["errors"]:
        print(f"  ! {e}")
    for w in row["warnings"]:
        print(f"  warning {w}")


def within(row, method):
    ok = sum(1 for d in row["quantities"].values()
             if d[method] and all(x is not None and x <= WITHIN for x in d[method]))
    return ok, len(row["quantities"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", default=None, help="comma-separated zoo models (default: all)")
    ap.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated seeds (default 0-4)")
    ap.add_argument("--quick", action="store_true", help=f"seed 0 and {', '.join(QUICK)} only")
    ap.add_argument("--json", default=None, help="write the table as JSON here")
    ap.add_argument("--refine", default=None, choices=("output-error", "none"),
                    help="rpinn's refinement (default: fit_model's default); none: the R-PINN stage alone")
    args = ap.parse_args(argv)
    models = tuple(args.models.split(",")) if args.models else (QUICK if args.quick else ZOO)
    seeds = [0] if args.quick and args.seeds == "0,1,2,3,4" else [int(s) for s in args.seeds.split(",")]
    print(f"# learning zoo: {len(models)} models, seeds {seeds}, {SNR_DB:g} dB SNR")
    rows = []
    for name in models:
        row = run_model(name, seeds, args.refine)
        print_row(row)
        rows.append(row)
    print()
    for method in ("rpinn", "baseline"):
        ok = sum(within(r, method)[0] for r in rows)
        total = sum(within(r, method)[1] for r in rows)
        print(f"{method}: {ok} of {total} identifiable parameters within 1 % on every seed")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"snr_db": SNR_DB, "seeds": seeds, "models": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
