"""``--method auto`` against each method alone, and whether ``--budget-seconds`` holds.

Usage::

    .venv/bin/python bench/portfolio.py                        # both tables
    .venv/bin/python bench/portfolio.py --models hiv crn --budget 10 --skip holds

Table 1 (``solved``): for every MSO of each model (bundled systems by name,
``bench/models/*.yaml`` by file stem), each method alone and ``auto`` through
:func:`rpinn.elimination.derive.derive` (``mso=NAME``, the given budget): the
wall seconds, and which method gave the ARR (``auto``) or ``-`` when none.

Table 2 (``holds``): the wall seconds a derivation takes to end on problems
that exceed the budget, with ritt's step prediction on and off (off:
``PRODUCTS_PER_SECOND = inf``), against the limit ``S + 1``.

Wall-clock figures: the work runs in child processes, so the parent's CPU time
says nothing; on a shared machine they are inflated by the load.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

from rpinn.elimination.arr import RpinnError  # noqa: E402
from rpinn.elimination.budget import Budget  # noqa: E402
from rpinn.elimination.derive import derive  # noqa: E402
from rpinn.elimination.methods import REGISTRY  # noqa: E402
from rpinn.elimination.model import load_model  # noqa: E402
from rpinn.elimination.structural import msos_of  # noqa: E402
from rpinn.systems import bundled, load  # noqa: E402


def model_named(name: str):
    path = HERE / "models" / f"{name}.yaml"
    return load_model(path) if path.exists() else load(name)


def one(model, method, mso, budget):
    """(wall seconds, what happened: the method that gave the ARR, or a short error)."""
    t = time.perf_counter()
    try:
        b = derive(model, method, mso=mso, budget=budget)
        arr = b.arrs[0]
        out = arr.method or method
    except RpinnError as exc:
        out = "- " + exc.what[:60]
    return time.perf_counter() - t, out


def solved(models, seconds):
    budget = Budget(seconds=seconds)
    methods = sorted(REGISTRY) + ["auto"]
    print(f"\nsolved: per MSO, budget {seconds:g} s (wall seconds; auto: the method that gave the ARR)")
    print(f"{'model':<16}{'MSO':<6}" + "".join(f"{m:>14}" for m in methods) + "  auto gave")
    totals = {m: 0 for m in methods}
    for name in models:
        model = model_named(name)
        failures: list = []
        for m in msos_of(model, budget, failures=failures):
            cells, gave = [], ""
            for method in methods:
                dt, out = one(model, method, m.name, budget)
                ok = not out.startswith("-")
                totals[method] += ok
                cells.append(f"{dt:>12.2f} {'+' if ok else '-'}")
                if method == "auto":
                    gave = out if ok else "none"
            print(f"{name:<16}{m.name:<6}" + "".join(cells) + f"  {gave}", flush=True)
    print("solved MSOs: " + ", ".join(f"{m} {totals[m]}" for m in methods))


def holds(problems, seconds):
    import rpinn.elimination.methods.ritt.method as ritt_module
    print(f"\nholds: wall seconds to the end of a derivation with --budget-seconds {seconds:g} "
          f"(limit {seconds + 1:g} s)")
    print(f"{'problem':<20}{'method':<12}{'prediction':<12}{'seconds':>9}  outcome")
    saved = ritt_module.PRODUCTS_PER_SECOND
    for name, mso in problems:
        model = model_named(name)
        msos_of(model)  # structural caches warm: the budget is the elimination's
        for method in sorted(REGISTRY) + ["auto"]:
            for prediction in (True, False):
                if not prediction and method not in ("ritt", "auto"):
                    continue
                ritt_module.PRODUCTS_PER_SECOND = saved if prediction else float("inf")
                try:
                    dt, out = one(model, method, mso, Budget(seconds=seconds, max_terms=10**8))
                finally:
                    ritt_module.PRODUCTS_PER_SECOND = saved
                flag = "" if dt <= seconds + 1 else "  OVER"
                print(f"{name + ' ' + mso:<20}{method:<12}{'on' if prediction else 'off':<12}{dt:>9.2f}  "
                      f"{out[:70]}{flag}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="*", default=None,
                    help="models for the solved table (default: every bundled system, then hiv and crn)")
    ap.add_argument("--budget", type=float, default=10.0, help="seconds per MSO in the solved table")
    ap.add_argument("--holds-budget", type=float, default=2.0, help="seconds in the holds table")
    ap.add_argument("--skip", default="", help="comma-separated tables to skip: solved, holds")
    args = ap.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    if "solved" not in skip:
        solved(args.models or [*bundled(), "hiv", "crn"], args.budget)
    if "holds" not in skip:
        holds([("hiv", "MSO1"), ("hiv", "MSO2"), ("crn", "MSO2"), ("siwr", "MSO1")], args.holds_budget)
    return 0


if __name__ == "__main__":
    sys.exit(main())
