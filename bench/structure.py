"""Time MSO enumeration (Krysander, Åslund, Nyberg 2008) on seeded random structures.

Structures mimic lumped-parameter models: ``n - φ`` unknowns, each equation ``i``
contains unknown ``i`` plus one or two unknowns nearby (local coupling) and,
with a small probability, one far away; ``φ`` sensor equations measure one
unknown each. The structural redundancy is then exactly ``φ``.

Then runs the whole structural front end (MSOs and differentiation plans) on
every bundled system. Run: ``.venv/bin/python bench/structure.py`` (prints two
tables; not a test).
"""
from __future__ import annotations

import argparse
import random
import time

from rpinn.elimination.structural.dm import redundancy
from rpinn.elimination.structural.graph import Structure
from rpinn.elimination.structural.mso import find_msos


def random_structure(n: int, phi: int, seed: int, far: float = 0.4) -> Structure:
    rng = random.Random(seed)
    m = n - phi
    rows: dict[str, set[int]] = {}
    for i in range(m):
        row = {i}
        for _ in range(rng.randint(1, 2)):
            row.add(min(m - 1, max(0, i + rng.choice([-2, -1, 1, 2]))))
        if rng.random() < far:
            row.add(rng.randrange(m))
        rows[f"e{i}"] = row
    for k in range(phi):
        rows[f"s{k}"] = {rng.randrange(m)}
    variables = [f"x{j}" for j in range(m)]
    return Structure.from_mapping({e: [variables[j] for j in sorted(r)] for e, r in rows.items()}, variables)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args(argv)
    # (equations, redundancy, probability of a far coupling per equation)
    cases = [(50, 3, 0.4), (50, 4, 0.4), (100, 3, 0.4), (100, 4, 0.4), (200, 3, 0.4), (200, 4, 0.4),
             (50, 4, 0.5), (100, 4, 0.5), (200, 3, 0.5)]
    print(f"{'equations':>9} {'redundancy':>10} {'far':>5} {'MSOs':>7} {'seconds':>9} {'us/MSO':>8}")
    for n, phi, far in cases:
        s = random_structure(n, phi, seed=args.seed * 1000 + n + phi, far=far)
        assert redundancy(s) == phi
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            msos = find_msos(s)
            best = min(best, time.perf_counter() - t0)
        print(f"{n:>9} {phi:>10} {far:>5.2f} {len(msos):>7} {best:>9.3f} {1e6 * best / max(1, len(msos)):>8.0f}")
    # the whole front end (MSOs and differentiation plans) on the bundled systems
    from rpinn.elimination.structural import analyse
    from rpinn.systems import bundled, load
    print()
    print(f"{'system':>16} {'MSOs':>5} {'max sum c_e':>11} {'seconds':>9}")
    for name in bundled():
        model = load(name)
        t0 = time.perf_counter()
        report = analyse(model)
        dt = time.perf_counter() - t0
        top = max((sum(m.plan.equation_orders.values()) for m in report.msos), default=0)
        print(f"{name:>16} {len(report.msos):>5} {top:>11} {dt:>9.3f}")


if __name__ == "__main__":
    main()
