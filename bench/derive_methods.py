"""Which method should `rpinn derive` use by default? Time every method on every MSO of the bundled systems.

Run: ``.venv/bin/python bench/derive_methods.py [--repeat N] [SYSTEM ...]``

Prints, per system and method, the time to eliminate every MSO (best of N
runs, structural analysis excluded), the slowest single MSO, and the ratio to
the fastest method of that system; then the Gröbner coefficient-domain
comparison (parameters as lowest variables on FLINT vs ``QQ(params)`` in
sympy) on the MSOs both finish quickly. All methods run in the same process on
the same problems, so the ratios are comparable on a noisy machine.
"""
from __future__ import annotations

import argparse
import time

from rpinn.elimination.methods import REGISTRY, Budget, EliminationProblem
from rpinn.elimination.methods.groebner import Groebner
from rpinn.elimination.structural import msos_of
from rpinn.systems import bundled, load


def best_time(method, problem, repeat, budget):
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        method.eliminate(problem, budget)
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("systems", nargs="*", default=list(bundled()))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    budget = Budget(seconds=120)
    print(f"{'system':<18} {'method':<11} {'all MSOs [s]':>13} {'worst MSO [s]':>14} {'ratio':>7}")
    for name in args.systems:
        model = load(name)
        problems = [EliminationProblem(model, m.name, m.equations, m.plan) for m in msos_of(model)]
        rows = {}
        for method in sorted(REGISTRY):
            times = [best_time(REGISTRY[method](), p, args.repeat, budget) for p in problems]
            rows[method] = (sum(times), max(times))
        fastest = min(v[0] for v in rows.values())
        for method, (total, worst) in rows.items():
            print(f"{name:<18} {method:<11} {total:>13.3f} {worst:>14.3f} {total / fastest:>7.2f}")
    print()
    print("Groebner coefficient domain (same process, best of --repeat):")
    print(f"{'system':<18} {'MSO':<6} {'variables [s]':>14} {'field [s]':>10} {'field/variables':>16}")
    for name in ("friction_linear", "three_tank", "friction"):
        model = load(name)
        for m in msos_of(model):
            if name == "friction" and m.name in ("MSO1", "MSO2"):
                continue  # QQ(params) in sympy takes 10 s to > 30 s here
            p = EliminationProblem(model, m.name, m.equations, m.plan)
            tv = best_time(Groebner("variables"), p, args.repeat, budget)
            tf = best_time(Groebner("field"), p, args.repeat, budget)
            print(f"{name:<18} {m.name:<6} {tv:>14.3f} {tf:>10.3f} {tf / tv:>16.1f}")


if __name__ == "__main__":
    main()
