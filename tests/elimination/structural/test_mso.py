"""MSO enumeration (Krysander, Aslund and Nyberg 2008) against brute force and literature counts."""
from __future__ import annotations

import pytest
from hypothesis import given, settings

from rpinn.elimination.arr import BudgetExceededError
from rpinn.elimination.structural.dm import is_so
from rpinn.elimination.structural.graph import Structure
from rpinn.elimination.structural.mso import find_msos, is_mso

from .strategies import brute_force_msos, structures

# The three-tank system in the formulation of Frisk, Krysander and Jung (2017), "A toolbox for
# analysis and design of model based diagnosis systems": unknowns p1-p3, q0-q3, sensors p1, q2, q0.
THREE_TANK = {"e1": ["q1", "p1", "p2"], "e2": ["q2", "p2", "p3"], "e3": ["q3", "p3"],
              "e4": ["p1", "q0", "q1"], "e5": ["p2", "q1", "q2"], "e6": ["p3", "q2", "q3"],
              "y1": ["p1"], "y2": ["q2"], "y3": ["q0"]}


def test_three_tank_has_six_msos():
    s = Structure.from_mapping(THREE_TANK)
    msos = find_msos(s)
    assert len(msos) == 6
    assert msos == brute_force_msos(s)
    # tank 1 alone: its level sensor, inflow sensor, outflow valve and tank 2's balance with y2 = q2
    assert ("e1", "e4", "e5", "y1", "y2", "y3") in msos


def test_single_variable_all_pairs():
    s = Structure.from_mapping({f"e{i}": ["x"] for i in range(5)})
    msos = find_msos(s)
    assert len(msos) == 10 and all(len(m) == 2 for m in msos)


def test_equation_without_unknowns_is_an_mso():
    s = Structure.from_mapping({"e1": [], "e2": ["x"], "e3": ["x"]}, variables=["x"])
    assert find_msos(s) == [("e1",), ("e2", "e3")]


def test_no_redundancy_no_msos():
    s = Structure.from_mapping({"e1": ["x", "z"], "e2": ["z"]})
    assert find_msos(s) == []


def test_restricted_to_equations():
    s = Structure.from_mapping({f"e{i}": ["x"] for i in range(4)})
    assert find_msos(s, ["e0", "e2", "e3"]) == [("e0", "e2"), ("e0", "e3"), ("e2", "e3")]


def test_time_budget():
    rows = {f"e{i}": ["x"] for i in range(40)}         # 780 MSOs
    with pytest.raises(BudgetExceededError, match="time budget"):
        find_msos(Structure.from_mapping(rows), seconds=0.0)


@settings(max_examples=200, deadline=None)
@given(structures(max_equations=9, max_variables=6))
def test_equals_brute_force(s):
    assert find_msos(s) == brute_force_msos(s)


@settings(max_examples=100, deadline=None)
@given(structures(max_equations=9, max_variables=6))
def test_every_mso_is_minimal(s):
    for m in find_msos(s):
        assert is_mso(s, m)
        for e in m:                       # removing any equation leaves nothing over-determined
            assert not is_so(s, [q for q in m if q != e])
