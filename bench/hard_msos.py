"""The hard MSOs of HIV and CRN (issue 13): every method alone and DifferentialAlgebra, per MSO.

Usage::

    .venv/bin/python bench/hard_msos.py                       # hiv and crn, every MSO, 20 s cap
    .venv/bin/python bench/hard_msos.py --models hiv --msos MSO3 --cap 20
    .venv/bin/python bench/hard_msos.py --integer             # parameters replaced by integers
    .venv/bin/python bench/hard_msos.py --models siwr pharm hiv crn --sizes     # relation sizes, modular engine
    .venv/bin/python bench/hard_msos.py --models siwr --methods interpolation/modular --cap 600 --max-terms 300000

Each run is a forked child killed at ``--cap`` seconds (the method's own time
budget is the same cap; the term budget is --max-terms, default 50 000). Columns: wall
seconds, CPU seconds of the child and of the processes it waited for (FLINT
calls that run under the clock in a child of their own), the status and the
number of terms of each relation. ``--integer`` replaces every parameter by
a fixed random integer in 2..9 (seed 7) before structural analysis, which
shows how much of a relation's size is due to the symbolic parameters.
DifferentialAlgebra (``bench/da_oracle.py``, Boulier's BLAD, ``singsol='none'``,
the ranking of ritt) is given the same cap and the MSO's equations.
``interpolation/modular`` is interpolation with its modular engine
(``Interpolation(engine="modular")``: explicit single-output ODE problems).
``--sizes`` runs only the modular engine once per MSO, at one random integer
parameter point modulo a 31-bit prime, and prints the size of the relation
there: monomials in the signal jets and total degree (how large the relation
is before its coefficients become polynomials in the parameters).
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import random
import re
import resource
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import da_oracle  # noqa: E402
import sympy as sp  # noqa: E402
import yaml  # noqa: E402

from rpinn.elimination.methods import REGISTRY  # noqa: E402
from rpinn.elimination.methods.base import Budget, EliminationProblem  # noqa: E402
from rpinn.elimination.model import load_model  # noqa: E402
from rpinn.elimination.structural import msos_of  # noqa: E402

METHODS = ("derivation", "groebner", "ritt")


def integer_copy(path: Path, out: Path) -> Path:
    """The model file with every parameter name replaced by an integer in 2..9 (seed 7)."""
    d = yaml.safe_load(path.read_text())
    rnd = random.Random(7)
    values = {p: rnd.randint(2, 9) for p in d.get("parameters") or {}}
    eqs = {}
    for name, text in d["equations"].items():
        for p, v in values.items():
            text = re.sub(rf"\b{re.escape(p)}\b", str(v), text)
        eqs[name] = text
    d.update(equations=eqs, parameters={}, name=d["name"] + "_int")
    out.write_text(yaml.safe_dump(d, sort_keys=False))
    return out


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _child(conn, fn):
    c0, t0 = _cpu(), time.perf_counter()
    try:
        rels = fn()
        # the relations are expanded (canonical): no sp.expand, which takes a minute on 2·10^5 terms
        conn.send(("ok", time.perf_counter() - t0, _cpu() - c0, [len(sp.Add.make_args(r)) for r in rels]))
    except Exception as exc:  # noqa: BLE001 - reported in the table
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        kind = "budget" if type(exc).__name__ == "BudgetExceededError" else "error"
        conn.send((kind, time.perf_counter() - t0, _cpu() - c0, text))
    finally:
        conn.close()


def timed(fn, cap: float, child_main=None):
    """``fn()`` in a forked child killed at ``cap`` s; ``child_main`` (default :func:`_child`) sends its result."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=child_main or _child, args=(child, fn))
    t0 = time.perf_counter()
    proc.start()
    child.close()
    result = parent.recv() if parent.poll(cap + 5) else None
    proc.join(1)
    if proc.is_alive():
        proc.kill()
        proc.join()
    return result or ("killed", time.perf_counter() - t0, float("nan"), f"killed at {cap:g} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="*", default=["hiv", "crn"])
    ap.add_argument("--msos", nargs="*", help="only these MSOs (default: all)")
    ap.add_argument("--methods", nargs="*", default=list(METHODS) + ["DA"])
    ap.add_argument("--cap", type=float, default=20.0, help="seconds per run (the methods' time budget)")
    ap.add_argument("--integer", action="store_true", help="parameters replaced by integers")
    ap.add_argument("--max-terms", type=int, default=Budget().max_terms, help="term budget of every run")
    ap.add_argument("--max-points", type=int, default=20000,
                    help="engine calls of interpolation/modular (Interpolation(max_points=...))")
    ap.add_argument("--sizes", action="store_true", help="only the relation's size at one specialised point "
                    "(modular engine)")
    args = ap.parse_args(argv)
    if args.sizes:
        return sizes(args)
    print(f"{'model':<8} {'mso':<5} {'method':<10} {'wall s':>7} {'cpu s':>7}  result")
    for name in args.models:
        path = HERE / "models" / f"{name}.yaml"
        if args.integer:
            path = integer_copy(path, Path("/tmp") / f"rpinn_hard_{name}_int.yaml")
        model = load_model(path)
        for mso in msos_of(model):
            if args.msos and mso.name not in args.msos:
                continue
            problem = EliminationProblem(model, mso.name, tuple(mso.equations), mso.plan)
            for method in args.methods:
                if method == "DA":
                    if not da_oracle.available():
                        continue
                    fn = (lambda eqs=tuple(mso.equations):
                          da_oracle.io_equations(model, equations=list(eqs), timeout=int(args.cap)))
                elif method == "interpolation/modular":
                    fn = lambda: REGISTRY["interpolation"](engine="modular", max_points=args.max_points).eliminate(
                        problem, Budget(seconds=args.cap, max_terms=args.max_terms))
                else:
                    fn = lambda m=method: REGISTRY[m]().eliminate(problem, Budget(seconds=args.cap,
                                                                                  max_terms=args.max_terms))
                status, wall, cpu, out = timed(fn, args.cap)
                shown = f"ok {out} terms" if status == "ok" else f"{status}: {out[:90]}"
                print(f"{name:<8} {mso.name:<5} {method:<10} {wall:7.2f} {cpu:7.2f}  {shown}", flush=True)


def _size(problem, cap):
    from rpinn.elimination.methods.base import Clock
    from rpinn.elimination.methods.interpolation import MODULAR_PRIMES
    from rpinn.elimination.methods.modular import LieProjection
    model = problem.model
    used = {s.name for e in problem.equations for s in model.equation(e).residual.free_symbols}
    params = sorted(p for p in model.parameters if p in used)
    lie = LieProjection(problem, params, Clock(Budget(seconds=cap), f"modular engine on {problem.name}"))
    rng = random.Random(0)
    theta = tuple(rng.randint(2, 1000) for _ in params)
    rel = lie.relation(theta, MODULAR_PRIMES[0])
    return [(len(rel), max(sum(m) for m in rel))]


def sizes(args):
    print(f"{'model':<8} {'mso':<5} {'wall s':>7} {'cpu s':>7}  relation at one specialised point (mod p)")
    for name in args.models:
        model = load_model(HERE / "models" / f"{name}.yaml")
        for mso in msos_of(model):
            if args.msos and mso.name not in args.msos:
                continue
            problem = EliminationProblem(model, mso.name, tuple(mso.equations), mso.plan)
            status, wall, cpu, out = timed_raw(lambda: _size(problem, args.cap), args.cap)
            shown = (f"{out[0][0]} monomials in the signal jets, total degree {out[0][1]}" if status == "ok"
                     else f"{status}: {out[:110]}")
            print(f"{name:<8} {mso.name:<5} {wall:7.2f} {cpu:7.2f}  {shown}", flush=True)


def _child_raw(conn, fn):
    c0, t0 = _cpu(), time.perf_counter()
    try:
        out = fn()
        conn.send(("ok", time.perf_counter() - t0, _cpu() - c0, out))
    except Exception as exc:  # noqa: BLE001 - reported in the table
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        conn.send(("error", time.perf_counter() - t0, _cpu() - c0, text))
    finally:
        conn.close()


def timed_raw(fn, cap: float):
    """:func:`timed` with the child returning ``fn()``'s value as it is."""
    return timed(fn, cap, _child_raw)


if __name__ == "__main__":
    main()
