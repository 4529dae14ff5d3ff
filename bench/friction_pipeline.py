"""The friction drive through the whole learning pipeline (issue 11's friction targets). Not a test.

    .venv/bin/python bench/friction_pipeline.py [--seeds 0 1 2 3 4] [--rpinn-only]

For each seed, on the model's default data set (50 dB): ``fit_model(..., refine="none")`` (the
R-PINN alone: the issue's target is <= 0.5 % on alpha and b1 within 60 s), then the output-error
refinement of that result (``rpinn.learning.refinement.refine``, what the default
``refine="output-error"`` runs) in the same process on the same data; the errors are printed next
to the Cramér–Rao standard deviation with the input known exactly (the issue's alpha 0.07 %,
b1 0.017 %), from :func:`rpinn.elimination.simulation.refine.cramer_rao`. The R-PINN stage's time is
printed as wall seconds ``s`` and CPU seconds ``cpu`` (``time.process_time``; on a machine shared with other
jobs the wall time is inflated, the CPU time much less). ``--rpinn-only``: the R-PINN stage alone (no
refinement, no bound).
"""
from __future__ import annotations

import argparse
import copy
import time

from rpinn.elimination.simulation.refine import cramer_rao
from rpinn.learning import FitConfig, fit_model
from rpinn.learning.refinement import refine
from rpinn.systems import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    ap.add_argument("--rpinn-only", action="store_true", help="the R-PINN stage alone (no refinement, no bound)")
    ap.add_argument("--max-seconds", type=float, default=None,
                    help="training time budget of the R-PINN stage (default: FitConfig's); on a loaded machine the "
                         "default budget can stop the fit early (the stop reason is printed)")
    args = ap.parse_args()
    model = load("friction")
    true = model.true_parameters()
    print("friction drive, 50 dB: relative errors in %; CR = Cramér–Rao std (input known), % of the truth")
    print(f"{'seed':>4} {'R-PINN alpha':>12} {'b1':>8} {'s':>6} {'cpu':>6} | {'refined alpha':>13} {'b1':>8} "
          f"{'s':>5} | {'CR alpha':>8} {'CR b1':>7} | reported")
    bundle = model.derive()               # derived once, before the clock starts (as the CLI's cache does)
    e = lambda res, p: 100 * abs(res.estimates[p] - true[p]) / abs(true[p])
    for seed in args.seeds:
        data = model.simulate(seed=seed)
        t0, c0 = time.perf_counter(), time.process_time()
        budget = {} if args.max_seconds is None else {"max_seconds": args.max_seconds}
        r = fit_model(bundle, data, FitConfig(seed=seed, **budget), seed=seed, refine="none")
        t_r, c_r = time.perf_counter() - t0, time.process_time() - c0
        if r.stopped:
            print(f"  (seed {seed}: the R-PINN stage stopped early: {r.stopped})")
        if args.rpinn_only:
            print(f"{seed:>4} {e(r, 'alpha'):>12.3f} {e(r, 'b1'):>8.3f} {t_r:>6.1f} {c_r:>6.1f}", flush=True)
            continue
        t0 = time.perf_counter()
        ref = refine(copy.deepcopy(r), model, data,
                     guesses={n: p.guess for n, p in model.parameters.items()})
        t_ref = time.perf_counter() - t0
        clean = {k: data.clean[k] for k in model.inputs}
        sig = {y: float(v) for y, v in data.meta.get("noise_sigma", {}).items() if y in model.outputs}
        x0 = {k: v for k, v in (data.meta.get("initial") or {}).items()}
        try:
            cr = cramer_rao(model, data.t, clean, true, x0, sig, jump_times=data.jump_times)
        except Exception as exc:          # the bound is a reference; its failure must not hide the fit
            cr = {}
            print(f"  (Cramér–Rao bound not computed: {exc})")
        c = lambda p: f"{100 * cr[p] / abs(true[p]):.3f}" if p in cr else "-"
        print(f"{seed:>4} {e(r, 'alpha'):>12.3f} {e(r, 'b1'):>8.3f} {t_r:>6.1f} {c_r:>6.1f} | {e(ref, 'alpha'):>13.3f} "
              f"{e(ref, 'b1'):>8.3f} {t_ref:>5.1f} | {c('alpha'):>8} {c('b1'):>7} | {ref.reported}", flush=True)


if __name__ == "__main__":
    main()
