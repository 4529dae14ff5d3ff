"""FDI with the default options on every bundled model that declares faults (the zoo).

For each model with a ``faults:`` section and each record configuration (the model's own
``simulation`` length and sampling, three times as long, and sampled twice as fast): every single
fault at a size taken from the model's own scales, injected at mid-record -- detected? isolated? --
the smallest detected size of a halving sweep, and how many fault-free seeds raise an alarm; with
the default calibration (nominal records simulated by the model) and with a separate fault-free
record (``--calibrate``). This is the library pipeline ``fdi.diagnose`` that ``rpinn residuals``
runs.

Fault sizes (from a noise-free nominal record of the model, seed 0):

- a sensor fault on output ``y``: ``SENSOR_FRACTION`` (10 %) of the peak-to-peak range of ``y``;
- a fault on equation ``e`` (added to its right-hand side): ``EQUATION_FRACTION`` (20 %) of the
  equation's scale, the median over the record of its largest term's magnitude (the flows the
  equation balances: ``U``, ``R*i``, ``Ke*w1`` for ``L*der(i) = U - R*i - Ke*w1``).

A positive step that drives the model out of its valid region is tried with the opposite sign
(shown as ``-``); ``x`` where neither can be simulated. ``SIZE_OVERRIDES`` replaces the rule's size
where the physics cannot see it (the CSTR's ``f_feed``: docs/fdi.md, "Transient zones").

    .venv/bin/python bench/fdi_zoo.py                          # every model, 10 seeds (slow)
    .venv/bin/python bench/fdi_zoo.py --models cstr_arrhenius --seeds 3 --configs base
    .venv/bin/python bench/fdi_zoo.py --explain --models three_tank --configs base   # physics or default?

``--explain`` prints, per fault and ARR, the fault's effect on the normalised residual against the
threshold (:func:`explain`; docs/fdi.md, "Model by model").
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from rpinn.elimination.arr import RpinnError, SimulationError
from rpinn.elimination.fdi import ResidualGenerator, diagnose
from rpinn.elimination.fdi.isolation import FaultSignature
from rpinn.elimination.simulation import FaultInjection, simulate
from rpinn.systems import load

SENSOR_FRACTION = 0.1
EQUATION_FRACTION = 0.2
#: Record configurations: (name, length factor, sampling-interval factor) on the model's simulation section.
CONFIGS = {"base": (1.0, 1.0), "long": (3.0, 1.0), "fast": (1.0, 0.5)}
SWEEP = 6          # halvings tried below the chosen size
#: (model, fault) -> size, where the scale rule gives a size whose effect no noise-level test can see. The CSTR's
#: feed-concentration fault (0.030 mol/(L min) by the rule) reaches the measured temperature only through the
#: reaction term: its largest effect on the normalised residual is 1.3 noise sigma on the base record (`--explain`),
#: below the floor of 6 at any threshold; it is detected from 0.12 (issue 14's transient zones), so the example
#: uses twice that (systems/cstr_arrhenius.yaml, faults).
SIZE_OVERRIDES = {("cstr_arrhenius", "f_feed"): 0.24}
SYSTEMS = Path(__file__).resolve().parent.parent / "systems"


def record(sim):
    return {"t": sim.t, "jump_times": sorted(x for v in sim.jump_times.values() for x in v),
            "signals": {**sim.inputs, **sim.outputs}}


def models_with_faults() -> list[str]:
    out = []
    for path in sorted(SYSTEMS.glob("*.yaml")):
        text = path.read_text()
        if "\nfaults:" in text:
            out.append(path.stem)
    return out


def fault_sizes(model) -> dict[str, float]:
    """Fault name -> size from the model's scales (see the module docstring)."""
    import sympy as sp

    base = getattr(model, "original", None) or model
    sim = simulate(model, seed=0, snr_db=math.inf)
    values = {k: np.asarray(v, dtype=float) for k, v in sim.clean.items()}
    values.update({k: float(v) for k, v in base.constants.items()})
    values.update({k: float(v) for k, v in base.true_parameters().items()})
    sizes = {}
    for fault, target in sorted(base.faults.items()):
        if target in base.outputs:
            y = values.get(target)
            sizes[fault] = SENSOR_FRACTION * float(np.ptp(y)) if y is not None else float("nan")
            continue
        eq = base.equation(target)
        terms = list(sp.Add.make_args(eq.rhs))
        if not any(isinstance(a, sp.Derivative) for a in sp.preorder_traversal(eq.lhs)) and "'" not in str(eq.lhs):
            terms += list(sp.Add.make_args(eq.lhs))
        mags = []
        for term in terms:
            names = [str(s) for s in term.free_symbols]
            if any(n not in values for n in names):
                continue
            f = sp.lambdify([sp.Symbol(n) for n in names], term, modules="numpy")
            v = np.abs(np.broadcast_to(np.asarray(f(*[values[n] for n in names]), dtype=float), sim.t.shape))
            mags.append(v)
        sizes[fault] = EQUATION_FRACTION * float(np.median(np.max(mags, axis=0))) if mags else float("nan")
    for (name, fault), size in SIZE_OVERRIDES.items():
        if name == base.name and fault in sizes:
            sizes[fault] = size
    return sizes


def outcome(rep, fault: str, classes: dict[str, frozenset]) -> str:
    """'+' isolated, '=' diagnosed as its class of structurally equivalent faults, '?' detected only, '' missed."""
    if not any(a.alarm for a in rep.alarms.values()):
        return ""
    diag = frozenset(rep.diagnosis.diagnosis)
    if diag == {fault}:
        return "+"
    return "=" if len(classes[fault]) > 1 and diag == classes[fault] else "?"


def explain(name: str, cname: str, snr_db: float, seed: int = 2) -> None:
    """Per fault and ARR: what the fault does to the normalised residual on the record, against its threshold.

    The fault's effect is ``dz = z(faulty) - z(fault-free)`` on the same seed (same inputs and noise): the
    fault size times the ARR's sensitivity to it, divided by the residual's noise level, evaluated on the
    record (valid samples after the fault time). In noise standard deviations: ``med|dz|`` (what a persistent
    fault holds), ``q90|dz|``; the ARR's threshold, the floor MIN_THRESHOLD, and the fault-free statistic's
    0.999-quantile on this record (what the threshold must clear). ``limited by`` says which: ``physics``
    when ``q90|dz|`` is below the floor (no threshold a noise-level test may use sees it sample by sample),
    ``threshold`` when it clears the floor but not the threshold (a default: the threshold is inflated).
    """
    from rpinn.elimination.fdi.thresholds import MIN_THRESHOLD

    model = load(name)
    bundle = model.derive()
    gen = ResidualGenerator(bundle)
    sig = FaultSignature.from_bundle(bundle, gen.names)
    sizes = fault_sizes(model)
    lf, df = CONFIGS[cname]
    t_end, dt = float(model.simulation["t_end"]) * lf, float(model.simulation["dt"]) * df
    kw = dict(t_end=t_end, dt=dt, snr_db=snr_db)
    nom = diagnose(gen, record(simulate(model, seed=seed, **kw)), None, model=model)
    print(f"\n{name} {cname}: ARR thresholds "
          + ", ".join(f"{k}={a.threshold:.3g}" for k, a in nom.alarms.items()) + f" (floor {MIN_THRESHOLD:g})")
    print(f"  {'fault':<9} {'size':>8} {'ARR':<6} {'sens':>4} {'med|dz|':>9} {'q90|dz|':>9} {'max|dz|':>9} "
          f"{'thr':>8} {'q999 nom':>9} {'alarm':>5}  limited by")
    for fault in sorted(sizes):
        size = sizes[fault]
        rep = None
        for sgn in (1.0, -1.0):
            try:
                sim = simulate(model, seed=seed, faults=[FaultInjection(fault, sgn * size, t_end / 2)], **kw)
            except SimulationError:
                continue
            rep = diagnose(gen, record(sim), None, model=model)
            break
        if rep is None:
            print(f"  {fault:<9} not simulable")
            continue
        for arr in gen.names:
            z0, z1 = nom.residuals.statistic(arr), rep.residuals.statistic(arr)
            ok = nom.residuals.valid[arr] & rep.residuals.valid[arr] & (rep.residuals.t > t_end / 2)
            okn = nom.residuals.valid[arr]
            dz = np.abs(z1 - z0)[ok]
            thr = rep.alarms[arr].threshold
            q999 = float(np.quantile(np.abs(z0[okn]), 0.999))
            med, q90, mx = (float(np.median(dz)), float(np.quantile(dz, 0.9)), float(np.max(dz))) if len(dz) else (0, 0, 0)
            sens = arr in sig.sensitive[fault]
            why = ("-" if not sens else "detected" if rep.alarms[arr].alarm else
                   "physics" if q90 < MIN_THRESHOLD else "threshold")
            print(f"  {fault:<9} {sgn * size:>8.3g} {arr:<6} {'X' if sens else '.':>4} {med:>9.3g} {q90:>9.3g} "
                  f"{mx:>9.3g} {thr:>8.3g} {q999:>9.3g} {'YES' if rep.alarms[arr].alarm else 'no':>5}  {why}")
        print(f"  {'':<9} diagnosis: {', '.join(rep.diagnosis.diagnosis) or 'none'}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default=None, help="comma-separated (default: every bundled model with faults)")
    ap.add_argument("--configs", default=",".join(CONFIGS), help=f"record configurations: {', '.join(CONFIGS)}")
    ap.add_argument("--seeds", type=int, default=10, help="fault-free seeds per configuration")
    ap.add_argument("--modes", default="model,calibrate", help="calibrations: model (default), calibrate")
    ap.add_argument("--no-sweep", action="store_true", help="skip the halving sweep of the fault sizes")
    ap.add_argument("--snr-db", type=float, default=50.0)
    ap.add_argument("--explain", action="store_true",
                    help="per fault and ARR: the fault's effect on the normalised residual vs the threshold "
                    "(default calibration, seed 2; no sweep, no fault-free seeds)")
    ap.add_argument("--no-transient-zones", action="store_true",
                    help="one threshold for the whole record (the transient zones of fdi.transients never used): "
                    "the detector before issue 14's zones, for comparison")
    a = ap.parse_args(argv)
    if a.no_transient_zones:
        from rpinn.elimination.fdi import transients
        transients.GAIN = math.inf
    if a.explain:
        for name in (a.models.split(",") if a.models else models_with_faults()):
            for cname in [c for c in a.configs.split(",") if c]:
                explain(name, cname, a.snr_db)
        return 0
    names = a.models.split(",") if a.models else models_with_faults()
    modes = [m for m in a.modes.split(",") if m]
    print(f"FDI defaults on the zoo, {a.snr_db:g} dB, single faults at mid-record "
          f"(sensor {SENSOR_FRACTION:g} x range, equation {EQUATION_FRACTION:g} x scale)")
    for name in names:
        model = load(name)
        t0 = time.perf_counter()
        try:
            bundle = model.derive()
        except RpinnError as exc:
            print(f"{name}: cannot derive ({exc})")
            continue
        gen = ResidualGenerator(bundle)
        sig = FaultSignature.from_bundle(bundle, gen.names)
        cols = {f: tuple(sig.matrix()[i][j] for i in range(len(sig.arrs))) for j, f in enumerate(sig.faults)}
        classes = {f: frozenset(g for g in cols if cols[g] == cols[f]) for f in cols}
        sizes = fault_sizes(model)
        sim_spec = model.simulation
        print(f"\n{name}: {len(gen.names)} ARRs ({', '.join(gen.names)}), faults "
              + ", ".join(f"{f}={s:.3g}" for f, s in sizes.items())
              + f"  [derived in {time.perf_counter() - t0:.1f} s]")
        print(f"  {'config':<6} {'samples':>8} {'calibration':<11} {'window':>9} "
              f"{'faults (smallest detected size)':<58} {'false alarms':>12} {'zones':>5} {'s/rec':>6}")
        for cname in [c for c in a.configs.split(",") if c]:
            lf, df = CONFIGS[cname]
            t_end, dt = float(sim_spec["t_end"]) * lf, float(sim_spec["dt"]) * df
            sim_kw = dict(t_end=t_end, dt=dt, snr_db=a.snr_db)
            nominal = None
            for mode in modes:
                if mode == "calibrate" and nominal is None:
                    nominal = record(simulate(model, seed=999, **sim_kw))
                cal = nominal if mode == "calibrate" else None
                start, runs, shown, window = time.perf_counter(), 0, [], None

                def run(fault, size):
                    nonlocal runs, window
                    for sign in (1.0, -1.0):
                        try:
                            sim = simulate(model, seed=2, faults=[FaultInjection(fault, sign * size, t_end / 2)],
                                           **sim_kw)
                        except SimulationError:
                            continue
                        rep = diagnose(gen, record(sim), cal, model=model)
                        runs += 1
                        window = rep.residuals.differentiator.get("window")
                        return sign, outcome(rep, fault, classes)
                    return None, "x"

                for fault in sorted(sizes):
                    size = sizes[fault]
                    if not np.isfinite(size) or fault not in classes:
                        shown.append(f"{fault}x")
                        continue
                    sign, res = run(fault, size)
                    label = fault + ("-" if sign == -1.0 else "") + res
                    if res not in ("x",) and not a.no_sweep:
                        smallest = size if res else None
                        if res:
                            for k in range(1, SWEEP + 1):
                                _, r = run(fault, size / 2 ** k)
                                if r in ("", "x"):
                                    break
                                smallest = size / 2 ** k
                        else:
                            for k in range(1, 5):
                                _, r = run(fault, size * 2 ** k)
                                if r not in ("", "x"):
                                    smallest = size * 2 ** k
                                    break
                        label += f"({smallest:.2g})" if smallest is not None else f"(>{size * 16:.2g})"
                    shown.append(label)
                alarms, zoned = 0, 0
                for seed in range(a.seeds):
                    sim = simulate(model, seed=100 + seed, **sim_kw)
                    rep = diagnose(gen, record(sim), cal, model=model)
                    runs += 1
                    window = rep.residuals.differentiator.get("window")
                    alarms += any(x.alarm for x in rep.alarms.values())
                    zoned += any(x.transient is not None for x in rep.alarms.values())
                per = (time.perf_counter() - start) / max(runs, 1)
                w = window if not isinstance(window, dict) else ",".join(str(v) for v in dict.fromkeys(window.values()))
                print(f"  {cname:<6} {len(sim.t):>8} {mode:<11} {str(w):>9} {' '.join(shown):<58} "
                      f"{alarms:>5} of {a.seeds:<4} {zoned:>5} {per:>6.2f}", flush=True)
    print("\n(f+: detected and isolated; f=: detected, diagnosed as its class of structurally equivalent faults; "
          "f?: detected, not isolated; f: missed; fx: not simulable; f-: injected with the negative sign; "
          "(s): the smallest size of the halving sweep still detected; zones: fault-free records diagnosed with "
          "transient zones)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
