"""Benchmark of the learning backend (issue 5 targets). Prints small tables; not a test.

    .venv/bin/python bench/learning.py            # everything: seeds 0-4 (several minutes)
    .venv/bin/python bench/learning.py --quick    # seed 0 only, short runs

Sections (all in one process, so ratios are comparable on a noisy machine):

1. derivatives: the paper's network [188,144,64,32,16,8,4,2], 10000 time points, orders 2 and 4,
   derivatives plus the backward pass, Taylor mode vs nested autograd (best of 3), and the ratio;
2. threads: one full-batch loss+backward of our default R-PINN on 1 vs 2 intra-op threads;
3. friction drive at 50 dB SNR (the model's default data set, seeds 0-4): R-PINN (our default),
   state PINN, classical output-error least squares (scipy least_squares over RK4 simulations of
   the model, clean input), and the seconds per epoch of --paper (500 batches of 200).
   Each fit gets ``--budget`` seconds of training (default 120, the issue's target).

``--zoo MODELS`` (comma list, or ``all`` for ``bench/learning_zoo.py``'s zoo) runs only the R-PINN stage
(``fit_model(..., refine="none")``, our defaults) on every listed model and seed (default seed 0) and prints
its relative errors, CPU seconds (``time.process_time``: the measure to compare on a shared machine) and
wall seconds per fit, and one JSON line per fit (``--json FILE`` appends them there as well).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import torch


def best_of(fn, n=3):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_derivatives(quick):
    from rpinn.learning.derivatives import AutogradEngine, TaylorEngine
    from rpinn.learning.memory import keep_freed_memory
    from rpinn.learning.network import PAPER_HIDDEN, BatchedMLP
    torch.set_num_threads(1)
    keep_freed_memory()             # as every fit does (torch_context); it speeds both engines
    n = 2000 if quick else 10000
    g = torch.Generator().manual_seed(0)
    rows = []
    for dtype in (torch.float32, torch.float64):
        net = BatchedMLP(2, PAPER_HIDDEN, 2, 1, dtype=dtype, generator=g)
        x = torch.rand(1, n, 2, dtype=dtype, generator=g)
        for q in (2, 4):
            times = {}
            for eng in (TaylorEngine(), AutogradEngine()):
                def step():
                    net.zero_grad(set_to_none=True)
                    (eng.derivatives(net, x, 1, q)[q] ** 2).mean().backward()
                step()
                times[eng.name] = best_of(step)
            rows.append((str(dtype).split(".")[-1], q, times["taylor"], times["autograd"],
                         times["autograd"] / times["taylor"]))
    print(f"\n## Derivatives + backward, paper network, {n} points, 1 thread")
    print(f"{'dtype':8s} {'order':>5s} {'taylor s':>9s} {'autograd s':>10s} {'ratio':>6s}")
    for r in rows:
        print(f"{r[0]:8s} {r[1]:5d} {r[2]:9.3f} {r[3]:10.3f} {r[4]:6.2f}")


def friction_inputs():
    from rpinn.systems import load
    model = load("friction")
    try:
        from rpinn.elimination.derive import derive
        bundle = derive(model)
    except ImportError:
        from rpinn.elimination.arr import ArrBundle
        bundle = ArrBundle.from_json(open(sys.argv[sys.argv.index("--bundle") + 1]).read())
    return model, bundle


def bench_threads(bundle, data):
    from rpinn.learning import FitConfig, fit
    out = {}
    for th in (1, 2):
        cfg = FitConfig(threads=th, warmup_epochs=0, warmup_lbfgs=0, epochs=0, lbfgs_iters=25)
        t0 = time.perf_counter()
        fit(bundle, data, cfg)
        out[th] = time.perf_counter() - t0
    print("\n## Threads: 25 full-batch L-BFGS iterations of the default R-PINN (friction, 10000 points)")
    print(f"1 thread {out[1]:.2f} s   2 threads {out[2]:.2f} s   ratio 2/1 = {out[2] / out[1]:.2f}")


def output_error(model, data, seed):
    """Classical reference: least squares on simulated outputs, parameters in log scale."""
    from scipy.optimize import least_squares

    from rpinn.elimination.arr import RpinnError
    from rpinn.elimination.simulation import simulate
    names = list(model.parameters)
    guess = np.array([model.parameters[n].guess for n in names])
    outs = list(model.outputs)
    std = {o: np.std(data.outputs[o]) for o in outs}
    noise_free = {s: None for s in list(model.inputs) + outs}

    def resid(logp):
        try:
            sim = simulate(model, seed=seed, snr_db=noise_free, parameters=dict(zip(names, guess * np.exp(logp))))
        except RpinnError:
            return np.full(len(outs) * len(data.t), 1e3)
        return np.concatenate([(sim.outputs[o] - data.outputs[o]) / std[o] for o in outs])

    t0 = time.perf_counter()
    sol = least_squares(resid, np.zeros(len(names)), method="trf", x_scale=1.0, diff_step=1e-6)
    return dict(zip(names, guess * np.exp(sol.x))), time.perf_counter() - t0


def cramer_rao(model, seed):
    """Cramer-Rao lower bound (relative std, %) of the parameters for the model's default data set.

    The yardstick of any unbiased estimator: Fisher information ``J^T J`` of the outputs w.r.t. the
    parameters at their true values, with the initial state and the clean input known (what output-error
    least squares assumes) and each output's noise level taken from the simulation's own noise.
    """
    from rpinn.elimination.simulation import simulate
    names = list(model.parameters)
    outs = list(model.outputs)
    clean = {s: None for s in list(model.inputs) + outs}
    noisy, exact = simulate(model, seed=seed), simulate(model, seed=seed, snr_db=clean)
    sigma = {o: np.std(noisy.outputs[o] - exact.outputs[o]) for o in outs}
    p0 = np.array([model.parameters[n].true for n in names], dtype=float)

    def sim(p):
        s = simulate(model, seed=seed, snr_db=clean, parameters=dict(zip(names, p)))
        return np.concatenate([s.outputs[o] / sigma[o] for o in outs])

    cols = []
    for i in range(len(p0)):
        h = 1e-6 * abs(p0[i])
        up, dn = p0.copy(), p0.copy()
        up[i] += h
        dn[i] -= h
        cols.append((sim(up) - sim(dn)) / (2 * h))
    J = np.array(cols).T
    cov = np.linalg.inv(J.T @ J)
    return {n: 100 * float(np.sqrt(cov[i, i])) / abs(p0[i]) for i, n in enumerate(names)}


def bench_friction(model, bundle, seeds, quick, budget, methods):
    from rpinn.elimination.simulation import simulate
    from rpinn.learning import FitConfig, fit, paper
    true = model.true_parameters()
    rows = []
    for seed in seeds:
        data = simulate(model, seed=seed)
        for method, base, extra in (("rpinn", "rpinn", {}), ("rpinn-joined", "rpinn", {"continuity": "structural"}),
                                    ("state-pinn", "state-pinn", {}),
                                    ("state-pinn-joined", "state-pinn", {"continuity": "values"})):
            if method in methods:
                r = fit(bundle, data, FitConfig(method=base, seed=seed, max_seconds=budget, **extra))
                rows.append((method, seed, r.estimates, r.seconds))
                print(f"  {method} seed {seed}: {r.estimates} in {r.seconds:.1f} s", flush=True)
        if "oe" in methods:
            est, sec = output_error(model, data, seed)
            rows.append(("output-error LS", seed, est, sec))
            print(f"  output-error seed {seed}: {est} in {sec:.1f} s", flush=True)
    data = simulate(model, seed=seeds[0])
    nb = 50 if quick else 500
    r = fit(bundle, data, paper(epochs=1, batches_per_epoch=nb))
    per_epoch = r.history["seconds"][-1] * 500 / nb
    print("\n## Friction drive, 50 dB SNR, default data set (errors in %)")
    crb = cramer_rao(model, seeds[0])
    print("Cramer-Rao bound (std of an unbiased estimator, seed %d noise level): " % seeds[0]
          + ", ".join(f"{n} {v:.3f} %" for n, v in crb.items()))
    names = list(true)
    print(f"{'method':18s} {'seed':>4s} " + " ".join(f"{n + ' %':>10s}" for n in names) + f" {'seconds':>8s}")
    for m, s, est, sec in rows:
        errs = [100 * abs(est[n] - true[n]) / abs(true[n]) for n in names]
        print(f"{m:18s} {s:4d} " + " ".join(f"{e:10.3f}" for e in errs) + f" {sec:8.1f}")
    for m in ("rpinn", "rpinn-joined", "state-pinn", "state-pinn-joined", "output-error LS"):
        sel = [r for r in rows if r[0] == m]
        if not sel:
            continue
        worst = [max(100 * abs(r[2][n] - true[n]) / abs(true[n]) for r in sel) for n in names]
        print(f"{m:18s} worst over seeds: " + ", ".join(f"{n} {w:.3f} %" for n, w in zip(names, worst))
              + f"; max {max(r[3] for r in sel):.1f} s")
    print(f"--paper: {per_epoch:.1f} s per epoch (500 batches of 200; 1000 epochs = {per_epoch * 1000 / 3600:.1f} h)")


def bench_zoo_stage(models, seeds, json_path=None, max_seconds=None):
    """The R-PINN stage alone on zoo models (module docstring); the bundle is derived before the clock starts."""
    import json
    from rpinn.learning import FitConfig, fit_model
    from rpinn.systems import load
    print("\n## R-PINN stage on the zoo (refine none, defaults, 50 dB): relative errors %, CPU s, wall s")
    for name in models:
        model = load(name)
        bundle = model.derive()
        true = model.true_parameters()
        for seed in seeds:
            data = model.simulate(seed=seed, snr_db=50)
            c0, w0 = time.process_time(), time.perf_counter()
            try:
                budget = {} if max_seconds is None else {"max_seconds": max_seconds}
                r = fit_model(bundle, data, FitConfig(seed=seed, **budget), seed=seed, refine="none")
            except Exception as exc:              # one model's failure must not hide the others
                print(f"{name:18s} seed {seed}: failed: {exc}", flush=True)
                continue
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            err = {p: 100 * abs(r.estimates[p] - v) / abs(v) for p, v in sorted(true.items()) if v}
            print(f"{name:18s} seed {seed}: " + ", ".join(f"{p} {e:.3g}" for p, e in err.items())
                  + f" | cpu {cpu:.1f} s, wall {wall:.1f} s, stopped {r.stopped}", flush=True)
            line = json.dumps({"model": name, "seed": seed, "errors": err, "cpu": cpu, "wall": wall,
                               "epochs": r.epochs, "stopped": r.stopped})
            print("JSON " + line, flush=True)
            if json_path:
                with open(json_path, "a") as fh:
                    fh.write(line + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seeds", default=None, help="e.g. 0,1,2 (default 0-4, --quick: 0)")
    ap.add_argument("--skip", default="", help="comma list of sections to skip: derivatives,threads,friction")
    ap.add_argument("--bundle", default=None, help="ARR bundle JSON (only if derive() is unavailable)")
    ap.add_argument("--budget", type=float, default=120.0,
                    help="training seconds per fit (default 120; with --zoo: FitConfig's max_seconds unless given)")
    ap.add_argument("--methods", default="rpinn,state-pinn,oe",
                    help="subset of rpinn,rpinn-joined (--continuity structural),state-pinn,"
                         "state-pinn-joined (--continuity values: states joined across jumps),oe")
    ap.add_argument("--zoo", default=None, help="only the R-PINN stage on these zoo models (comma list or all)")
    ap.add_argument("--json", default=None, help="with --zoo: append one JSON line per fit to this file")
    a = ap.parse_args()
    if a.zoo:
        torch.set_num_threads(1)
        from learning_zoo import ZOO
        models = list(ZOO) if a.zoo == "all" else a.zoo.split(",")
        bench_zoo_stage(models, [int(s) for s in a.seeds.split(",")] if a.seeds else [0], a.json,
                        None if a.budget == 120.0 else a.budget)
        return
    skip = set(filter(None, a.skip.split(",")))
    seeds = [int(s) for s in a.seeds.split(",")] if a.seeds else ([0] if a.quick else [0, 1, 2, 3, 4])
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads available")
    if "derivatives" not in skip:
        bench_derivatives(a.quick)
    if skip >= {"threads", "friction"}:
        return
    from rpinn.elimination.simulation import simulate
    model, bundle = friction_inputs()
    if "threads" not in skip:
        bench_threads(bundle, simulate(model, seed=0))
    if "friction" not in skip:
        bench_friction(model, bundle, seeds, a.quick, a.budget, set(a.methods.split(",")))


if __name__ == "__main__":
    main()
