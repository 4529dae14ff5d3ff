"""FDI with the default options on friction-drive records of several lengths.

For each record length: every single fault f1-f5 of docs/fdi.md's sizes (injected at mid-record)
detected and isolated? and how many of the fault-free seeds raise an alarm? -- with the default
calibration (nominal records simulated by the model at the record's noise level) and with a
separate fault-free record (``--calibrate``). Peak memory (ru_maxrss) is printed at the end.

    .venv/bin/python bench/fdi_defaults.py                       # 1, 3, 10, 100 s, 20 seeds (slow)
    .venv/bin/python bench/fdi_defaults.py --lengths 1,3 --seeds 3
"""
from __future__ import annotations

import argparse
import math
import resource
import sys
import time
from pathlib import Path

from rpinn.elimination.arr import ArrBundle, SimulationError
from rpinn.elimination.fdi import ResidualGenerator, diagnose
from rpinn.elimination.simulation import parse_fault, simulate
from rpinn.systems import load

#: Fault sizes (docs/fdi.md). f3 is a braking torque of 5 N*m on the driven wheel: a +5 N*m push makes
#: the driven wheel overrun the driver wherever b2*w2 < 5 N*m (w2 < 100 rad/s, the whole staircase),
#: the slip turns negative and the squared contact law as printed (friction.yaml) then has no valid
#: solution -- the model's limit, not the simulator's.
SIZES = {"f1": 5.0, "f2": 3.0, "f3": -5.0, "f4": 10.0, "f5": 5.0}


def record(sim):
    return {"t": sim.t, "jump_times": sorted(x for v in sim.jump_times.values() for x in v),
            "signals": {**sim.inputs, **sim.outputs}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", default="1,3,10,100", help="record lengths in seconds (comma-separated)")
    ap.add_argument("--seeds", type=int, default=20, help="fault-free seeds per length")
    ap.add_argument("--first-seed", type=int, default=100, help="the first fault-free seed (then the next ones)")
    ap.add_argument("--faults", default=",".join(SIZES), help="faults to inject (comma-separated)")
    ap.add_argument("--modes", default="model,calibrate", help="calibrations: model (default), calibrate")
    ap.add_argument("--bundle", default=None, help="ARR bundle JSON (default: derive)")
    ap.add_argument("--snr-db", type=float, default=50.0)
    ap.add_argument("--no-transient-zones", action="store_true",
                    help="one threshold for the whole record (the transient zones of fdi.transients never used): "
                    "the detector before issue 14's zones, for comparison")
    a = ap.parse_args(argv)
    if a.no_transient_zones:
        from rpinn.elimination.fdi import transients
        transients.GAIN = math.inf
    model = load("friction")
    bundle = ArrBundle.read(a.bundle) if a.bundle else model.derive()
    gen = ResidualGenerator(bundle)
    faults = [f for f in a.faults.split(",") if f]
    modes = [m for m in a.modes.split(",") if m]
    print(f"friction drive, {len(gen.names)} ARRs, {a.snr_db:g} dB, faults at mid-record")
    print(f"{'length':>7} {'samples':>9} {'calibration':<11} {'window':>6} {'faults found/isolated':<28} "
          f"{'false alarms':>12} {'zones':>5} {'s/record':>8}")
    for length in (float(x) for x in a.lengths.split(",")):
        nominal = None
        for mode in modes:
            if mode == "calibrate" and nominal is None:
                nominal = record(simulate(model, seed=999, t_end=length, snr_db=a.snr_db))
            cal = nominal if mode == "calibrate" else None
            t0 = time.perf_counter()
            runs, found, window = 0, [], None
            for f in faults:
                try:
                    sim = simulate(model, seed=2, t_end=length, snr_db=a.snr_db,
                                   faults=[parse_fault(f"{f}={SIZES[f]}@{length / 2:g}")])
                except SimulationError:  # the fault drives the model out of its valid region
                    found.append(f + "x")
                    continue
                rep = diagnose(gen, record(sim), cal, model=model)
                window = rep.residuals.differentiator.get("window")
                runs += 1
                hit = any(x.alarm for x in rep.alarms.values())
                found.append(f + ("" if not hit else "+" if list(rep.diagnosis.diagnosis) == [f] else "?"))
            alarms, zoned = 0, 0
            for seed in range(a.seeds):
                sim = simulate(model, seed=a.first_seed + seed, t_end=length, snr_db=a.snr_db)
                rep = diagnose(gen, record(sim), cal, model=model)
                runs += 1
                alarms += any(x.alarm for x in rep.alarms.values())
                zoned += any(x.transient is not None for x in rep.alarms.values())
            dt = (time.perf_counter() - t0) / max(runs, 1)
            w = window if not isinstance(window, dict) else ",".join(str(v) for v in dict.fromkeys(window.values()))
            print(f"{length:>6g}s {len(sim.t):>9} {mode:<11} {str(w):>6} {' '.join(found):<28} "
                  f"{alarms:>5} of {a.seeds:<4} {zoned:>5} {dt:>8.2f}", flush=True)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"(f+: detected and isolated, f?: detected, not isolated, f: missed, fx: not simulable; zones: fault-free "
          f"records diagnosed with transient zones)  peak memory {rss:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
