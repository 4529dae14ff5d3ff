"""Output-error refinement on the R-PINN paper's data set (friction drive, 50 dB, seeds 0-4).

For each seed: the refined errors of alpha and b1 against two Cramér–Rao standard deviations
(known output noise, initial state estimated too): ``CR`` with the input known exactly (the
issue's figures, alpha 0.07 %, b1 0.017 %) and ``CR-eiv`` with the input measured at its 50 dB
noise (the step levels are nuisance parameters measured by their samples: the bound the data
actually allow); the Gauss–Newton standard errors the refinement reports (``se``), the rms of
each output in noise units and the time. Runs, in the same process on the same data: the default
refinement (input levels estimated) from 20 % off the true values (an R-PINN-like start) and
from the model's guesses (alpha 100, b1 0.005: 50 % off); the refinement with the levels fixed
at their sample means (``levels fixed``) and driven by the raw held input samples (``raw u``).

Run:  .venv/bin/python bench/refine.py [--seeds 0 1 2 3 4]
"""
from __future__ import annotations

import argparse
import math
import time

from rpinn.elimination.simulation import simulate
from rpinn.elimination.simulation.refine import cramer_rao, refine_output_error
from rpinn.systems import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    ap.add_argument("--system", default="friction")
    args = ap.parse_args()
    model = load(args.system)
    true = model.true_parameters()
    names = list(true)
    starts = {"20% off": {p: v * (1.2 if i % 2 == 0 else 0.8) for i, (p, v) in enumerate(true.items())},
              "guesses": {p: model.parameters[p].guess for p in names}}
    head = " ".join(f"{'err ' + p + ' %':>11} {'CR %':>7} {'CR-eiv':>7} {'se %':>7} {'e/CReiv':>7}" for p in names)
    print(f"{args.system}: output-error refinement, 50 dB; errors and standard deviations in % of the truth")
    print(f"{'seed':>4} {'run':>13} {head} {'rms':>13} {'nfev':>5} {'s':>6}")
    runs = [("20% off", starts["20% off"], {}), ("guesses", starts["guesses"], {}),
            ("levels fixed", starts["20% off"], {"estimate_inputs": False}),
            ("raw u", starts["20% off"], {"estimate_inputs": False, "input_levels": False})]
    z = {(r[0], p): [] for r in runs for p in names}
    total = {r[0]: [] for r in runs}
    for seed in args.seeds:
        rec = simulate(model, seed=seed)
        cr = cramer_rao(model, rec.t, {u: rec.clean[u] for u in model.inputs}, true, rec.meta["initial"],
                        {y: rec.meta["noise_sigma"][y] for y in model.outputs}, jump_times=rec.jump_times)
        eiv = cramer_rao(model, rec.t, {u: rec.clean[u] for u in model.inputs}, true, rec.meta["initial"],
                         {y: rec.meta["noise_sigma"][y] for y in model.outputs}, jump_times=rec.jump_times,
                         input_sigmas={u: rec.meta["noise_sigma"][u] for u in model.inputs})
        for label, start, kw in runs:
            t0 = time.perf_counter()
            res = refine_output_error(model, rec, start, **kw)
            dt = time.perf_counter() - t0
            cells = []
            for p in names:
                err = (res.estimates[p] - true[p]) / true[p] * 100
                c, ce, se = (cr[p] / true[p] * 100, eiv[p] / true[p] * 100, res.std_errors[p] / true[p] * 100)
                cells.append(f"{err:+11.4f} {c:7.4f} {ce:7.4f} {se:7.4f} {err / ce:+7.2f}")
                z[label, p].append((err / c, err / ce))
            total[label].append(dt)
            rms = "/".join(f"{v:.3f}" for v in res.rms.values())
            flag = "" if res.success else "  (" + res.message + ")"
            print(f"{seed:>4} {label:>13} {' '.join(cells)} {rms:>13} {res.nfev:>5} {dt:6.2f}{flag}")
    print()
    print("rms over seeds of err/CR and err/CR-eiv (1 = at that bound), median time:")
    for label, _, _ in runs:
        cells = []
        for p in names:
            v = z[label, p]
            known = math.sqrt(sum(a * a for a, _ in v) / len(v))
            noisy = math.sqrt(sum(b * b for _, b in v) / len(v))
            cells.append(f"{p} {known:5.2f} / {noisy:5.2f}")
        ts = sorted(total[label])
        print(f"  {label:>13}: {'   '.join(cells)}   {ts[len(ts) // 2]:.2f} s")


if __name__ == "__main__":
    main()
