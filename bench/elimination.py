"""Elimination benchmark: every method on every model, against DifferentialAlgebra and a naive baseline.

Usage::

    .venv/bin/python bench/elimination.py                 # everything (bounded: caps per run)
    .venv/bin/python bench/elimination.py --models friction goodwin --cap 30

Models: every bundled system (``rpinn systems``) and every ``bench/models/*.yaml``
(harder public models from the identifiability literature; each file cites
its source). Problems: each MSO of structural analysis, and the whole model
(input–output equations) for the methods that support it.

For each problem, in the same run:

- every method of ``REGISTRY`` (``derivation``, ``groebner``, ``ritt``, ``interpolation``: derivation at
  specialised parameter points + sparse interpolation, per MSO only), each alone;
- **auto**: ``rpinn.elimination.derive.derive(model, method="auto")`` on the
  problem (the portfolio: the methods in turn, each with a share of the cap);
  the relations column names the method that gave them;
- **DA**: DifferentialAlgebra's Rosenfeld–Gröbner (Boulier's BLAD, C), ranking
  unknowns >> outputs >> inputs >> parameters, ``singsol='none'`` (skipped if
  the package is missing);
- **naive**: sympy's lex Gröbner basis of the equations prolonged uniformly to
  the full order (the MSO plan's highest equation order; the number of states
  for the whole model), unknown jets above known jets above parameters and
  constants (as lowest variables), no structural planning.

Every run is a forked child process killed at its cap (``--cap``, default 120 s
for the naive baseline and DA, ``--method-cap`` for the methods, whose own
time budget is set to the same value), so the total time is bounded;
a killed run prints ``timeout``. Columns: seconds, number of relations and
their sizes (terms), the ratio of the method's time to DA's (``/DA``) and the
naive baseline's time divided by the method's (``naive/``, a lower bound when
the baseline timed out). For whole-model problems the ``agree`` column says
whether the method's io-equations equal DA's up to constant factors; the
``exact`` column (``--check``) whether every relation a method returned vanishes
at exact sample points of the model's trajectories
(:func:`rpinn.elimination.check.vanishes`: a true relation evaluates to exactly
zero there, a wrong one to a non-zero rational), checked in a child process
with the method cap.
"""
from __future__ import annotations

import argparse
import importlib.util
import multiprocessing as mp
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import da_oracle  # noqa: E402
import sympy as sp  # noqa: E402

from rpinn.elimination.canonical import same_up_to_factor  # noqa: E402
from rpinn.elimination.check import vanishes  # noqa: E402
from rpinn.elimination.jets import prolong, split  # noqa: E402
from rpinn.elimination.methods import REGISTRY  # noqa: E402
from rpinn.elimination.methods.base import Budget, EliminationProblem  # noqa: E402
from rpinn.elimination.model import load_model  # noqa: E402
from rpinn.systems import bundled, load  # noqa: E402


# -- runs in a child process ---------------------------------------------------
def _child(conn, fn):
    try:
        t0 = time.perf_counter()
        rels = fn()
        dt = time.perf_counter() - t0
        conn.send(("ok", dt, [sp.expand(r) for r in rels], list(AUTO_BY)))
    except Exception as exc:  # noqa: BLE001 - reported in the table
        kind = type(exc).__name__
        msg = getattr(exc, "what", None) or str(exc).splitlines()[0] if str(exc) else kind
        conn.send(("budget" if kind == "BudgetExceededError" else "error", None, f"{kind}: {msg}"))
    except BaseException:  # pragma: no cover
        conn.send(("error", None, traceback.format_exc().splitlines()[-1]))
    finally:
        conn.close()


def timed(fn, cap: float):
    """``(status, seconds, relations or message)``; the child is killed at ``cap`` seconds."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, fn))
    t0 = time.perf_counter()
    proc.start()
    child.close()
    result = None
    if parent.poll(cap + 2):
        try:
            result = parent.recv()
        except EOFError:
            result = None
    proc.join(1)
    if proc.is_alive():
        proc.kill()
        proc.join()
    if result is None:
        if time.perf_counter() - t0 >= cap:
            return ("timeout", None, f"killed at {cap:g} s")
        return ("error", None, f"child died (exit code {proc.exitcode})")
    if len(result) == 4:  # ("ok", seconds, relations, the methods auto used)
        AUTO_BY[:] = result[3]
        return result[:3]
    AUTO_BY.clear()
    return result


# -- the runs ------------------------------------------------------------------
#: ``--interpolation-engine``: the engine of the interpolation row
INTERPOLATION_ENGINE = ["derivation"]


def method_run(name, problem, cap):
    def fn():
        opts = {"engine": INTERPOLATION_ENGINE[0]} if name == "interpolation" else {}
        return REGISTRY[name](**opts).eliminate(problem, Budget(seconds=cap))
    return fn


def auto_run(model, label, cap):
    """``derive(..., method="auto")`` on one MSO or the whole model; returns the relations (sympy)."""
    def fn():
        from rpinn.elimination.bridge import to_sympy
        from rpinn.elimination.derive import derive
        kwargs = {"whole_model": True} if label == "whole" else {"mso": label}
        bundle = derive(model, method="auto", budget=Budget(seconds=cap), **kwargs)
        rels = [to_sympy(a.expr) for a in bundle.arrs]
        AUTO_BY.clear()
        AUTO_BY.extend(sorted({a.method for a in bundle.arrs}))
        return rels
    return fn


#: the methods that gave auto's relations (set in the child; sent back with them)
AUTO_BY: list = []


def da_run(model, equations, cap):
    def fn():
        return da_oracle.io_equations(model, equations=list(equations), timeout=int(cap))
    return fn


def naive_run(model, equations, order):
    """sympy lex Gröbner basis of the uniformly prolonged equations; the elements free of unknowns."""
    def fn():
        polys = []
        for e in equations:
            polys.extend(prolong(model.equation(e).residual, model.signals, order))
        syms = set().union(*(p.free_symbols for p in polys))
        unknown = set(model.unknowns)

        def key(s):
            if s.name in model.parameters or s.name in model.constants:
                return (0, 0, s.name)
            name, k = split(s)
            return (2 if name in unknown else 1, k, name)

        gens = sorted(syms, key=key, reverse=True)
        basis = sp.groebner(polys, *gens, order="lex")
        out = []
        for g in basis.exprs:
            names = {split(s)[0] for s in g.free_symbols if s.name not in model.parameters
                     and s.name not in model.constants}
            if names and not names & unknown:
                out.append(g)
        return out
    return fn


def problems_of(model):
    """``(label, equations, plan, naive order)`` for each MSO and for the whole model."""
    from rpinn.elimination.structural import msos_of
    out = []
    try:
        msos = msos_of(model)
    except Exception as exc:  # noqa: BLE001
        print(f"  (no MSOs for {model.name}: {exc})")
        msos = []
    for mso in msos:
        order = max(mso.plan.equation_orders.values(), default=0)
        out.append((mso.name, tuple(mso.equations), mso.plan, order))
    out.append(("whole", tuple(e.name for e in model.equations), None, len(model.states)))
    return out


def models(selected):
    found = {name: (lambda n=name: load(n)) for name in bundled()}
    for path in sorted((HERE / "models").glob("*.yaml")):
        found.setdefault(path.stem, lambda p=path: load_model(p))
    if selected:
        missing = [s for s in selected if s not in found]
        if missing:
            raise SystemExit(f"unknown model(s) {missing}; choose from {sorted(found)}")
        return [(s, found[s]) for s in selected]
    return sorted(found.items())


def fmt_time(status, dt):
    if status == "ok":
        return f"{dt:9.3f}"
    return f"{status:>9}"


def default_methods() -> tuple[str, str]:
    """(default per-MSO method, default whole-model method) of ``rpinn derive``."""
    per_mso, whole = "ritt", "ritt"
    try:
        mod = importlib.import_module("rpinn.elimination.derive")
        name = getattr(mod, "DEFAULT_METHOD", None)
        if name in REGISTRY or name == "auto":
            per_mso = name
        for cand in getattr(mod, "DEFAULT_WHOLE_MODEL", ()):
            if cand in REGISTRY and REGISTRY[cand].whole_model:
                whole = cand
                break
    except Exception:  # noqa: BLE001 - derive.py not present: the benchmark still runs
        pass
    return per_mso, whole


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="*", help="model names (default: all)")
    ap.add_argument("--cap", type=float, default=120.0, help="cap per naive / DA run, seconds")
    ap.add_argument("--method-cap", type=float, default=60.0, help="cap per method run, seconds")
    ap.add_argument("--no-naive", action="store_true", help="skip the naive baseline")
    ap.add_argument("--whole-only", action="store_true", help="only whole-model problems")
    ap.add_argument("--methods", nargs="*", default=None,
                    help="rows to run among DA, naive, auto and the registry's methods (default: all)")
    ap.add_argument("--check", action="store_true",
                    help="exact vanishing test of every relation found (column exact)")
    ap.add_argument("--interpolation-engine", default="derivation", choices=["derivation", "groebner", "ritt", "modular"],
                    help="engine of the interpolation row (modular: explicit single-output ODE problems)")
    args = ap.parse_args(argv)
    INTERPOLATION_ENGINE[0] = args.interpolation_engine
    has_da = da_oracle.available()
    default = default_methods()
    summary: dict[str, dict[str, list]] = {}
    t_start = time.perf_counter()
    header = (f"{'model':<16} {'problem':<7} {'method':<13} {'seconds':>9} {'relations (terms)':<22} "
              f"{'/DA':>8} {'naive/':>8} {'agree':>5} {'exact':>5}")
    print(header)
    print("-" * len(header))
    for mname, loader in models(args.models):
        model = loader()
        for label, eqs, plan, order in problems_of(model):
            if args.whole_only and label != "whole":
                continue
            problem = EliminationProblem(model, label, eqs, plan)
            wanted = set(args.methods) if args.methods is not None else None

            def want(row):
                return wanted is None or row in wanted

            ref = (timed(da_run(model, eqs, args.cap), args.cap) if has_da and want("DA")
                   else ("n/a" if not has_da else "skipped", None, []))
            naive = (timed(naive_run(model, eqs, order), args.cap) if not args.no_naive and want("naive")
                     else ("skipped", None, []))
            rows = [("DA", ref), (f"naive(k={order})", naive)]
            for name, cls in REGISTRY.items():
                if (plan is None and not cls.whole_model) or not want(name):
                    continue
                rows.append((name, timed(method_run(name, problem, args.method_cap), args.method_cap + 5)))
            if want("auto"):
                # derive's attempts are killed at their share of the cap (plus its grace)
                rows.append(("auto", timed(auto_run(model, label, args.method_cap), args.method_cap + 10)))
                auto_by = list(AUTO_BY)
            for name, (status, dt, info) in rows:
                rel = ""
                if status == "ok":
                    sizes = ", ".join(str(len(sp.Add.make_args(r))) for r in info[:3])
                    rel = f"{len(info)} ({sizes}{', …' if len(info) > 3 else ''})"
                    if name == "auto":
                        rel += " " + ",".join(auto_by)
                elif status == "budget":
                    text = str(info)
                    rel = "budget: " + ("size" if "size" in text else "order" if "order budget" in text
                                        else "time")
                elif status == "error":
                    rel = str(info)[:22]
                vs_da = vs_naive = agree = exact = ""
                method_row = name in REGISTRY or name == "auto"
                if method_row and status == "ok":
                    if ref[0] == "ok" and ref[1] > 0:
                        vs_da = f"{dt / ref[1]:8.2f}"
                    if naive[0] == "ok":
                        vs_naive = f"{naive[1] / dt:8.1f}"
                    elif naive[0] == "timeout":
                        vs_naive = f">{args.cap / dt:7.0f}"
                    if label == "whole" and ref[0] == "ok":
                        agree = "yes" if _agree(model, info, ref[2]) else "NO"
                    if args.check:
                        exact = _exact(model, info, args.method_cap)
                    summary.setdefault(name, {}).setdefault(mname, []).append((label, dt))
                elif method_row:
                    summary.setdefault(name, {}).setdefault(mname, []).append((label, status))
                print(f"{mname:<16} {label:<7} {name:<13} {fmt_time(status, dt)} {rel:<22} {vs_da:>8} "
                      f"{vs_naive:>8} {agree:>5} {exact:>5}", flush=True)
    print()
    print("Which models each method solves (all problems, worst time):")
    for name in list(REGISTRY) + ["auto"]:
        cells = []
        for mname, runs in sorted(summary.get(name, {}).items()):
            times = [r for _l, r in runs if isinstance(r, float)]
            failed = [f"{lab}:{r}" for lab, r in runs if not isinstance(r, float)]
            cell = f"{mname} {max(times):.2f}s" if times and not failed else f"{mname} " + ",".join(failed)[:30]
            cells.append(cell)
        print(f"  {name:<13} " + "; ".join(cells))
    print(f"default method: {default[0]} per MSO, {default[1]} for the whole model; "
          f"total benchmark time {time.perf_counter() - t_start:.0f} s")


def _exact(model, rels, cap):
    """``yes`` when every relation vanishes at exact trajectory points, ``NO`` otherwise, ``-`` when undecided."""
    status, _dt, info = timed(lambda: [sp.Integer(int(vanishes(model, r).holds)) for r in rels], cap)
    if status != "ok":
        return "-"
    return "yes" if all(int(v) for v in info) else "NO"


def _agree(model, ours, theirs):
    if len(ours) != len(theirs):
        return False
    return all(any(same_up_to_factor(a, b, model.signals) for b in ours) for a in theirs)


if __name__ == "__main__":
    main()
