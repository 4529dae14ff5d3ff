"""Ritt's relations against DifferentialAlgebra (F. Boulier's BLAD), on every bundled and bench model.

For every model of ``systems/`` and ``bench/models/`` and every problem (the
whole model and each MSO), DifferentialAlgebra's Rosenfeld–Gröbner
(``singsol='none'``, the same ranking unknowns >> outputs >> inputs,
parameters and constants as a base-field extension; ``bench/da_oracle.py``)
runs in a forked child killed at :data:`DA_CAP` seconds; problems it does not
finish in that time are not compared (they are counted, and a model none of
whose problems DA finishes is skipped). Where DA finishes, ritt must finish
too (within :data:`RITT_SECONDS`), and the two must describe the same
input–output relations:

1. the same number of relations, each of DA's equal to one of ritt's up to a
   factor free of signals (:func:`rpinn.elimination.canonical.same_up_to_factor`);
   or else
2. ritt's relations are irreducible and each side reduces to zero modulo the
   other's chain (ranking outputs >> inputs; Ritt's differential
   pseudo-remainder): the two chains have the same saturated ideal. Without
   the irreducibility a multiple ``y2·R`` of a relation ``R`` would pass, since
   the initial ``y2`` is saturated away; or else
3. DA's chain is not the general component: one of its relations does not
   vanish on the model's trajectories (:func:`rpinn.elimination.check.vanishes`,
   exact sample points), while every one of ritt's does. This happens on
   ``pendulum_friction``, where DA's only chain lies on ``cos = 0``.

Anything else fails. Skipped when DifferentialAlgebra is not importable (it is
a test dependency, never a runtime one).
"""
from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

import pytest
import sympy as sp
from helpers import da_oracle_module

pytest.importorskip("DifferentialAlgebra")

from rpinn.elimination.canonical import same_up_to_factor  # noqa: E402
from rpinn.elimination.check import vanishes  # noqa: E402
from rpinn.elimination.jets import jet, jets_in  # noqa: E402
from rpinn.elimination.methods.base import Budget, EliminationProblem  # noqa: E402
from rpinn.elimination.methods.ritt import Ritt  # noqa: E402
from rpinn.elimination.methods.ritt.ranking import Ranking  # noqa: E402
from rpinn.elimination.methods.ritt.reduction import make_element, reduce  # noqa: E402
from rpinn.elimination.model import load_model  # noqa: E402
from rpinn.elimination.ring import JetRing  # noqa: E402
from rpinn.elimination.structural import msos_of  # noqa: E402
from rpinn.systems import bundled, load  # noqa: E402

ROOT = Path(__file__).resolve().parents[4]
da_oracle = da_oracle_module()

#: seconds DifferentialAlgebra gets per problem (a forked child, killed then): the per-case cap
DA_CAP = 2.0
#: ritt's time budget per problem where DA finished
RITT_SECONDS = 20.0

BENCH = sorted(p.stem for p in (ROOT / "bench" / "models").glob("*.yaml"))
MODELS = sorted(bundled()) + [f"bench/{n}" for n in BENCH]


def _model(name):
    if name.startswith("bench/"):
        return load_model(ROOT / "bench" / "models" / f"{name[6:]}.yaml")
    return load(name)


def _da_child(conn, model, equations):
    try:
        conn.send(("ok", da_oracle.io_equations(model, equations=list(equations))))
    except Exception as exc:  # noqa: BLE001 - reported as "DA did not finish"
        conn.send(("error", repr(exc)))
    finally:
        conn.close()


def da_relations(model, equations, cap=DA_CAP):
    """DA's io-relations, or ``None`` when it does not finish within ``cap`` seconds (or fails)."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_da_child, args=(child, model, equations), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(cap):
            return None
        status, payload = parent.recv()
    except EOFError:
        return None
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        parent.close()
    return payload if status == "ok" and payload else None


def _chain_reduces(model, rels, chain_rels) -> bool:
    """Every one of ``rels`` reduces to zero modulo the autoreduced chain ``chain_rels`` (outputs >> inputs)."""
    known = set(model.known_signals)
    orders: dict[str, int] = {}
    for r in list(rels) + list(chain_rels):
        for n, k in jets_in(r, known).items():
            orders[n] = max(orders.get(n, 0), k)
    outputs = [y for y in model.outputs if y in orders]
    inputs = [u for u in model.inputs if u in orders]
    ring = JetRing(outputs + inputs, max(orders.values(), default=0) + 2,
                   list(model.parameters) + list(model.constants))
    rk = Ranking(ring, (tuple(outputs), tuple(inputs)))
    chain = sorted((make_element(ring, rk, ring.primitive(ring.from_sympy(c))) for c in chain_rels),
                   key=lambda e: rk.key(e.leader))
    if len({e.name for e in chain}) != len(chain):
        return False  # two relations led by the same signal: not an autoreduced chain
    return all(reduce(ring, rk, ring.from_sympy(r), chain).is_zero() for r in rels)


def _irreducible(model, rel) -> bool:
    """``rel`` has exactly one factor involving a signal, to the first power."""
    coefficients = set(model.parameters) | set(model.constants)
    _c, facs = sp.factor_list(sp.expand(rel))
    with_signals = [(f, e) for f, e in facs if any(s.name not in coefficients for s in f.free_symbols)]
    return len(with_signals) == 1 and with_signals[0][1] == 1


def compare(model, ours, theirs) -> str:
    """``"equal"``, ``"same ideal"`` or ``"DA not general"`` (see module docstring); ``AssertionError`` otherwise."""
    signals = set(model.signals)
    if len(ours) == len(theirs) and all(any(same_up_to_factor(t, o, signals) for o in ours) for t in theirs):
        return "equal"
    if (len(ours) == len(theirs) and all(_irreducible(model, o) for o in ours)
            and _chain_reduces(model, theirs, ours) and _chain_reduces(model, ours, theirs)):
        return "same ideal"
    da_holds = [vanishes(model, t).holds for t in theirs]
    ours_hold = [vanishes(model, o).holds for o in ours]
    assert all(ours_hold), f"ritt's relations {ours} do not all vanish on {model.name}'s trajectories"
    assert not all(da_holds), (f"ritt {[str(o)[:60] for o in ours]} and DA {[str(t)[:60] for t in theirs]} "
                               f"differ on {model.name}, and both vanish on its trajectories")
    return "DA not general"


def problems(model):
    out = [("whole model", tuple(e.name for e in model.equations), None)]
    out += [(m.name, tuple(m.equations), m.plan) for m in msos_of(model)]
    return out


@pytest.mark.parametrize("name", MODELS)
def test_ritt_agrees_with_differentialalgebra(name):
    model = _model(name)
    compared, skipped = [], []
    for label, eqs, plan in problems(model):
        theirs = da_relations(model, eqs)
        if theirs is None:
            skipped.append(label)
            continue
        ours = Ritt().eliminate(EliminationProblem(model, label, eqs, plan), Budget(seconds=RITT_SECONDS))
        compared.append((label, compare(model, ours, theirs)))
    if not compared:
        pytest.skip(f"DifferentialAlgebra finished none of {name}'s problems within {DA_CAP:g} s")
    if name == "pendulum_friction":  # the documented case 3: keep it visible
        assert ("whole model", "DA not general") in compared


def test_the_comparison_can_fail():
    """A multiple y2·R of the SEIR io-equation R (what ritt returned before splitting) is rejected."""
    model = load_model(ROOT / "bench" / "models" / "seir_two_outputs.yaml")
    theirs = da_relations(model, [e.name for e in model.equations], cap=30)
    assert theirs is not None
    y2 = jet("y2", 0)
    r = next(t for t in theirs if len(sp.Add.make_args(t)) > 1)
    bad = [y2 * r if t is r else t for t in theirs]
    with pytest.raises(AssertionError):
        compare(model, bad, theirs)
    assert compare(model, theirs, theirs) == "equal"
