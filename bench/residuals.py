"""Benchmark: ARR residual evaluation and derivative estimation on a long record.

    .venv/bin/python bench/residuals.py [--samples 1000000] [--repeat 5]

Prints samples per second (best of ``--repeat``) for

1. evaluating each friction-drive ARR given the jets (values and derivatives):
   the compiled blocked program (library and exported module run the same
   code) against a naive evaluation that walks the AST with whole-array numpy
   operations (what straightforward generated code does), in the same process
   on the same data, with their ratio;
2. the first-order noise scale (the ARR's partial derivatives) used for
   normalisation;
3. estimating the jets from samples: Savitzky–Golay on a uniform grid, local
   polynomial fits on a non-uniform grid, and the smoothing spline.

The long record is a simulated 50 dB friction record (10^4 samples, dt = 1e-4 s)
repeated to the requested length (values matter little for speed).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from rpinn.elimination import arr as A
from rpinn.elimination.arr import ArrBundle
from rpinn.elimination.fdi import kernels as K
from rpinn.elimination.fdi.differentiators import SavitzkyGolay, SmoothingSpline
from rpinn.elimination.fdi.residuals import ResidualGenerator

HERE = Path(__file__).resolve().parent
FIXTURE = HERE.parent / "tests" / "elimination" / "fdi" / "friction_bundle.json"


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def naive(node, jets, values):
    """Whole-array tree walk: one temporary per node, no sharing, no blocking."""
    def mul(args):
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out

    def add(args):
        out = args[0]
        for a in args[1:]:
            out = out + a
        return out
    return A.fold(node, num=float, sig=lambda n, d: jets[(n, d)], par=lambda n: values[n], const=lambda n: values[n],
                  add=add, mul=mul, pow=lambda b, n: b ** n)


def bundle():
    try:
        from rpinn.elimination.derive import derive
        from rpinn.systems import load
        return derive(load("friction")), "derived"
    except Exception:  # noqa: BLE001 - the benchmark falls back to the hand-derived bundle
        return ArrBundle.from_json(FIXTURE.read_text()), "hand-derived (tests fixture)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    n = args.samples

    from rpinn.elimination.simulation import simulate
    sim = simulate("friction", seed=0, snr_db=50.0)
    b, origin = bundle()
    gen = ResidualGenerator(b)
    base = {"t": sim.t, "jump_times": sim.jump_times["U"], **sim.inputs, **sim.outputs}
    reps = -(-n // sim.t.size)
    jets_of = {}
    for name in gen.names:  # each ARR's own estimates (the Savitzky-Golay degree follows the ARR's order)
        jets_of[name] = {k: np.tile(v, reps)[:n].copy() for k, v in gen.jets(base, arr=name).items()}
    values = {**gen.parameters, **b.constants}

    print(f"friction drive, {len(gen.names)} ARRs ({origin}), {n:,} samples, best of {args.repeat}")
    print()
    print(f"{'ARR evaluation (jets given)':<28}{'ops':>11}{'compiled':>14}{'naive numpy':>14}{'ratio':>8}")
    for name in gen.names:
        comp = gen.compiled[name]
        jets = jets_of[name]
        tc = best(lambda: comp(jets), args.repeat)
        tn = best(lambda: naive(b.arr(name).expr, jets, values), args.repeat)
        ref = naive(b.arr(name).expr, jets, values)
        got = comp(jets)
        assert np.allclose(got, ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref))), name
        label = f"{name} ({len(b.arr(name).expr.get('args', []))} terms)"
        print(f"  {label:<26}{comp.program.n_ops:>11}"
              f"{n / tc:>12.3g}/s{n / tn:>12.3g}/s{tn / tc:>8.1f}")
    all_c = best(lambda: [c(jets_of[k]) for k, c in gen.compiled.items()], args.repeat)
    print(f"  {'all ARRs together':<37}{n / all_c:>12.3g}/s")

    print()
    print(f"{'normalisation (partials + scale)':<39}{'samples/s':>14}")
    sig = {x: 0.1 for x in gen.orders}
    cov = {x: np.eye(max(gen.orders.values()) + 1) for x in gen.orders}
    for name in gen.names:
        parts = gen.partials[name]
        tp = best(lambda: K.residual_scale({j: p(jets_of[name]) for j, p in parts.items()}, sig, cov), args.repeat)
        print(f"  {name + f' ({len(parts)} partials)':<37}{n / tp:>12.3g}/s")

    print()
    print(f"{'jet estimation, per signal':<39}{'samples/s':>14}")
    rng = np.random.default_rng(0)
    t = np.arange(n) * 1e-4
    x = np.sin(2 * np.pi * 5 * t) + 0.3 * np.cos(2 * np.pi * 1.3 * t) + rng.normal(0, 3e-3, n)  # smooth + noise
    orders = {"x": 2}
    sg = SavitzkyGolay(window=401, degree=2)
    ts = best(lambda: sg.jets(t, {"x": x}, orders), args.repeat)
    print(f"  {'savgol uniform (window 401, orders 0-2)':<37}{n / ts:>12.3g}/s")
    m = min(n, 200_000)
    tn_ = np.cumsum(rng.uniform(0.5e-4, 1.5e-4, m))
    tnu = best(lambda: sg.jets(tn_, {"x": x[:m]}, orders), max(1, args.repeat // 2))
    print(f"  {'local fits, non-uniform (401, 0-2)':<37}{m / tnu:>12.3g}/s   ({m:,} samples)")
    tsp = best(lambda: SmoothingSpline().derivatives(t[:m], x[:m], 2), max(1, args.repeat // 2))
    print(f"  {'smoothing spline (quintic, 0-2)':<37}{m / tsp:>12.3g}/s   ({m:,} samples)")
    print()
    print(f"(the default savgol window for {n:,} samples would be {SavitzkyGolay().effective_window(n, orders)}; "
          "the benchmark fixes 401 as for 10^4-sample records)")
    print(json.dumps({"samples": n, "evaluate_all_per_s": n / all_c, "savgol_per_s": n / ts}))


if __name__ == "__main__":
    main()
