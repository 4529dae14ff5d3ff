"""Differentiation plans: worked examples, exactness against brute force, invariants."""
from __future__ import annotations

from itertools import product

import networkx as nx
import pytest
from hypothesis import assume, given, settings

from rpinn.elimination.arr import BudgetExceededError, StructuralError
from rpinn.elimination.structural.graph import DifferentialStructure
from rpinn.elimination.structural.mso import find_msos
from rpinn.elimination.structural.plan import differentiation_plan, is_plan, prolonged_structure

from .strategies import dae_structures, differential_structures


def ds_of(rows: dict, known: dict | None = None) -> DifferentialStructure:
    unknowns = tuple(dict.fromkeys(x for r in rows.values() for x in r))
    return DifferentialStructure(tuple(rows), unknowns, rows, known or {})





def test_sum_of_derivatives_needs_only_the_derivative():
    # e1: x + z = u, y1 = x', y2 = z'  ->  ARR y1 + y2 = u' uses D e1 but not e1 itself
    ds = ds_of({"e1": {"x": (0, 0), "z": (0, 0)}, "y1": {"x": (1, 1)}, "y2": {"z": (1, 1)}},
               {"e1": {"u": (0, 0)}, "y1": {"y1": (0, 0)}, "y2": {"y2": (0, 0)}})
    plan = differentiation_plan(ds, ["e1", "y1", "y2"])
    assert plan.equation_orders == {"e1": 1, "y1": 0, "y2": 0}
    assert plan.jets == {"e1": (1,), "y1": (0,), "y2": (0,)}
    assert plan.signal_orders == {"u": 1, "y1": 0, "y2": 0}
    assert plan.unknown_orders == {"x": 1, "z": 1}
    assert is_plan(ds, ["e1", "y1", "y2"], plan)


def test_two_compartment_structure():
    # Bellman and Astrom (1970): x1' = -(a01+a21) x1 + a12 x2 + u, x2' = a21 x1 - a12 x2, y = x1;
    # the input-output equation is y'' + (a01+a21+a12) y' + a01 a12 y = u' + a12 u
    ds = ds_of({"e1": {"x1": (0, 1), "x2": (0, 0)}, "e2": {"x1": (0, 0), "x2": (0, 1)}, "y": {"x1": (0, 0)}},
               {"e1": {"u": (0, 0)}, "y": {"y": (0, 0)}})
    plan = differentiation_plan(ds, ["e1", "e2", "y"])
    assert plan.signal_orders == {"u": 1, "y": 2}
    assert plan.equation_orders == {"e1": 1, "e2": 0, "y": 2}
    assert plan.residual == "e2"


def test_not_an_mso_is_refused():
    ds = ds_of({"e1": {"x": (0, 1)}, "e2": {"x": (0, 0)}, "e3": {"x": (0, 0)}})
    with pytest.raises(StructuralError, match="not a minimal structurally over-determined"):
        differentiation_plan(ds, ["e1", "e2", "e3"])
    with pytest.raises(StructuralError, match="no equation named 'e7'"):
        differentiation_plan(ds, ["e1", "e7"])


def test_nonlinear_occurrence_keeps_lower_jets():
    # e1: x*x' = u (nonlinear), y = x: D(e1) = x'^2 + x*x'' = u' still contains x
    ds = DifferentialStructure(("e1", "y"), ("x",), {"e1": {"x": (0, 1)}, "y": {"x": (0, 0)}},
                               {"e1": {"u": (0, 0)}, "y": {"y": (0, 0)}}, {"e1": frozenset({"x"})})
    assert list(ds.jet_range("e1", "x", 2)) == [0, 1, 2, 3]
    plan = differentiation_plan(ds, ["e1", "y"])
    assert plan.equation_orders == {"e1": 0, "y": 1} and plan.signal_orders == {"u": 0, "y": 1}


def test_order_budget():
    # x^(3) = u, y = x: the ARR y''' = u needs y differentiated three times
    ds = ds_of({"e1": {"x": (3, 3)}, "y": {"x": (0, 0)}})
    assert differentiation_plan(ds, ["e1", "y"]).equation_orders == {"e1": 0, "y": 3}
    with pytest.raises(BudgetExceededError, match="at most 2 derivatives"):
        differentiation_plan(ds, ["e1", "y"], max_order=2)


# -- brute force ---------------------------------------------------------------
def feasible_nx(ds: DifferentialStructure, eqs, c) -> bool:
    """Is P(c) structurally over-determined? Built here from the definition, matched by networkx."""
    g = nx.Graph()
    nodes = [(e, k) for e, ce in zip(eqs, c) for k in range(ce + 1)]
    g.add_nodes_from(nodes)
    for e, k in nodes:
        for x, (m, s) in ds.unknown_orders[e].items():
            low = m if x in ds.sticky.get(e, ()) else m + k      # the product rule keeps low jets
            for o in range(low, s + k + 1):
                g.add_edge((e, k), ("jet", x, o))
    m = nx.bipartite.hopcroft_karp_matching(g, top_nodes=nodes) if g.number_of_edges() else {}
    return sum(1 for n in nodes if n in m) < len(nodes)


def compositions(total: int, parts: int):
    if parts == 1:
        yield (total,)
        return
    for first in range(total + 1):
        for rest in compositions(total - first, parts - 1):
            yield (first,) + rest


def sig_key(ds, eqs, c):
    sig = {}
    for e, ce in zip(eqs, c):
        for y, (_m, s) in ds.known_orders.get(e, {}).items():
            sig[y] = max(sig.get(y, -1), s + ce)
    return (max(sig.values(), default=0), sum(sig.values()))


def check_least_and_consistent(ds):
    msos = find_msos(ds.structure())
    assume(msos)
    for mso in msos[:3]:
        eqs = [e for e in ds.equations if e in mso]
        plan = differentiation_plan(ds, eqs)
        assert is_plan(ds, eqs, plan)
        assert differentiation_plan(ds, eqs, exact=True) == plan   # the exact search agrees
        c = tuple(plan.equation_orders[e] for e in eqs)
        total = sum(c)
        if len(eqs) <= 5:                 # c is the componentwise minimum of the feasible set
            for d in product(range(max(c) + 2), repeat=len(eqs)):
                if feasible_nx(ds, eqs, d):
                    assert all(a <= b for a, b in zip(c, d)), (c, d)
        assert feasible_nx(ds, eqs, c)
        assume(total <= 8)
        for t in range(total):            # nothing cheaper is feasible
            assert not any(feasible_nx(ds, eqs, d) for d in compositions(t, len(eqs)))
        ties = [d for d in compositions(total, len(eqs)) if feasible_nx(ds, eqs, d)]
        assert sig_key(ds, eqs, c) == min(sig_key(ds, eqs, d) for d in ties)
        # the prolonged set is an algebraic MSO: one more equation than unknown jets
        s = prolonged_structure(ds, plan.jets)
        assert len(s.equations) == len(s.variables) + 1
        assert sum(o + 1 for o in plan.unknown_orders.values()) >= len(s.variables)


@settings(max_examples=60, deadline=None)
@given(differential_structures(max_equations=5, max_unknowns=3, max_order=1))
def test_plan_is_least_on_random_structures(ds):
    check_least_and_consistent(ds)


@settings(max_examples=80, deadline=None)
@given(dae_structures())
def test_plan_is_least_on_state_space_structures(ds):
    check_least_and_consistent(ds)


def test_brute_force_helper_can_fail():
    ds = ds_of({"e1": {"x": (0, 1)}, "y": {"x": (0, 0)}})
    assert not feasible_nx(ds, ["e1", "y"], (0, 0))
    assert feasible_nx(ds, ["e1", "y"], (0, 1))
