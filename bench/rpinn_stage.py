"""Why the R-PINN stage is off: its surrogate's jets against the truth, and what the solve makes of them.

    .venv/bin/python bench/rpinn_stage.py van_der_pol --seeds 0,1
    .venv/bin/python bench/rpinn_stage.py duffing --seeds 0 --config '{"max_features": 4}'

For each seed: simulate the model's record at 50 dB (as ``bench/learning_zoo.py``), run the R-PINN
stage alone (``rpinn.learning.fit``, no refinement), then compare, at the samples, the jets the
networks give (each fitted signal and its derivatives up to the relations' order) with the *true*
jets (an interpolating spline of degree 9 through the clean simulated signal, per segment), and
print

* the data loss at the end of each stage against the record's noise floor (noise variance over
  the signal's variance, in the standardised units of ``loss_y``), and ``outcome.surrogate_misfit``;
* per fitted signal and derivative order, the relative RMS error of the networks' jets;
* the estimates along the joint stage (every 20th epoch: do they still move when it stops?);
* the stage's own solve (variable projection, or the reduced solve when not affine) on the true
  jets (about 0: the estimator is exact on exact jets), on the networks' jets (the stage's
  estimate), and on the true jets with one derivative order taken from the networks: which order's
  error makes the estimate's error.

The networks, the layout and the loss are taken from inside ``fit`` by wrapping the classes that
``rpinn.learning.fit`` builds them with (a bench, not an API). Not a test.
"""
from __future__ import annotations

import argparse
import importlib
import json
import time

import numpy as np
import torch
from scipy.interpolate import make_interp_spline

FIT = importlib.import_module("rpinn.learning.fit")
CAPTURED: dict = {}


def _recording(cls, key):
    class Recording(cls):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            CAPTURED[key] = self
    return Recording


FIT.SignalSurrogate = _recording(FIT.SignalSurrogate, "net")
FIT.Layout = _recording(FIT.Layout, "layout")
FIT.ArrLoss = _recording(FIT.ArrLoss, "loss")


def true_jets(lay, clean, names, K):
    """Derivatives 0..K of the clean signals at the layout's points (a degree-9 spline per segment)."""
    out = {}
    for n in names:
        a = torch.zeros((K + 1, lay.S, lay.M), dtype=torch.float64)
        for s, idx in enumerate(lay.segments):
            tt, yy = lay.series.t[idx], np.asarray(clean[n], float)[idx]
            spline = make_interp_spline(tt, yy, k=min(9, len(tt) - 1))
            for k in range(K + 1):
                v = spline.derivative(k)(tt) if k else yy
                a[k, s, :len(idx)] = torch.as_tensor(v)
                a[k, s, len(idx):] = float(v[-1])
        out[n] = a
    return out


def solve(loss, jets, w):
    """The stage's own parameter solve on fixed jets."""
    return loss.solve(jets, w) if loss.affine else loss.reduce(jets, w, loss.guess)


def run(name, seed, overrides):
    from rpinn.elimination.simulation import simulate
    from rpinn.learning import FitConfig, fit
    from rpinn.systems import load

    model = load(name)
    data = simulate(model, seed=seed, snr_db=50.0)
    config = FitConfig(seed=seed, **overrides)
    c0 = time.process_time()
    res = fit(model.derive(), data, config)
    cpu = time.process_time() - c0
    truth = model.true_parameters()
    net, lay, loss = CAPTURED["net"], CAPTURED["layout"], CAPTURED["loss"]
    names, K = list(net.names), loss.max_order
    print(f"\n## {name} seed {seed} {overrides or ''}: {cpu:.1f} CPU s, {lay.S} networks, "
          f"normalisers {res.outcome['normalisers']}")
    ends = {}
    for stage, ly in zip(res.history["stage"], res.history.get("loss_y", [])):
        ends[stage] = ly
    sig = {n: np.asarray((data.outputs if n in data.outputs else data.inputs)[n], float) - np.asarray(data.clean[n])
           for n in names}
    floor = np.mean([np.mean(sig[n] ** 2) / np.var(np.asarray(data.clean[n])) for n in names])
    print("loss_y at the end of each stage: " + ", ".join(f"{k} {v:.2e}" for k, v in ends.items())
          + f"; noise floor {floor:.2e}; surrogate_misfit "
          + ", ".join(f"{k} {v:.2f}" if v is not None else f"{k} -" for k, v in res.outcome["surrogate_misfit"].items()))
    joint = [i for i, st in enumerate(res.history["stage"]) if st.startswith("joint")]
    if joint:                                   # the estimates along the joint stage (stopping)
        marks = sorted({joint[0], *joint[::20], joint[-1]})
        print("estimates along the joint stage (epoch: % off): " + "; ".join(
            f"{res.history['epoch'][i]}: " + ", ".join(
                f"{p} {100 * (res.history['param_' + p][i] - truth[p]) / truth[p]:+.2f}" for p in loss.used)
            for i in marks))
    with torch.no_grad():
        d = net.jets(lay.t, None, K, config.engine)
    nets = {n: d[..., j] for j, n in enumerate(names)}
    exact = true_jets(lay, data.clean, names, K)
    valid = lay.valid
    for n in names:
        errs = []
        for k in range(K + 1):
            e, ref = (nets[n][k] - exact[n][k])[valid], exact[n][k][valid]
            errs.append(float(e.pow(2).mean().sqrt() / ref.pow(2).mean().sqrt().clamp_min(1e-300)))
        print(f"jets of {n}, relative RMS error by order: " + ", ".join(f"d{k} {v:.2e}" for k, v in enumerate(errs)))

    def show(label, jets):
        est = solve(loss, jets, lay.w_colloc)
        txt = "none" if est is None else ", ".join(f"{p} {100 * (est[p] - truth[p]) / truth[p]:+.3f} %" for p in loss.used)
        print(f"{label:40s} {txt}")
    print(f"{'R-PINN stage estimate':40s} " + ", ".join(
        f"{p} {100 * (res.estimates[p] - truth[p]) / truth[p]:+.3f} %" for p in loss.used))
    show("solve on the true jets", exact)
    show("solve on the networks' jets", nets)
    for k in range(K + 1):
        mixed = {n: exact[n].clone() for n in names}
        for n in names:
            mixed[n][k] = nets[n][k]
        show(f"true jets, order {k} from the networks", mixed)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model", help="a zoo model (systems/*.yaml)")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--config", default="{}", help="FitConfig fields as a JSON object, e.g. '{\"max_features\": 4}'")
    args = ap.parse_args(argv)
    for seed in (int(s) for s in args.seeds.split(",")):
        run(args.model, seed, json.loads(args.config))


if __name__ == "__main__":
    main()
