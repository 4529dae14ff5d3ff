"""Dulmage-Mendelsohn decomposition and structural redundancy."""
from __future__ import annotations

from hypothesis import given, settings

from rpinn.elimination.structural.dm import dulmage_mendelsohn, is_pso, is_so, redundancy
from rpinn.elimination.structural.graph import Structure

from .strategies import brute_force_msos, structures


def test_three_parts():
    # x is over-determined (e1, e2), {e3, e4} just determine z and w, e5 leaves u, v under-determined
    s = Structure.from_mapping({"e1": ["x"], "e2": ["x"], "e3": ["x", "z"], "e4": ["z", "w"],
                                "e5": ["u", "v", "w"]})
    dm = dulmage_mendelsohn(s)
    assert (dm.over_equations, dm.over_variables) == (("e1", "e2"), ("x",))
    assert (dm.just_equations, dm.just_variables) == (("e3", "e4"), ("z", "w"))
    assert (dm.under_equations, dm.under_variables) == (("e5",), ("u", "v"))
    assert dm.redundancy == 1 == redundancy(s)
    # the Hall blocks are solved in order: e3 gives z, then e4 gives w
    assert dm.blocks == ((("e3",), ("z",)), (("e4",), ("w",)))
    d = dm.to_dict()
    assert d["over"] == {"equations": ["e1", "e2"], "variables": ["x"]}


def test_algebraic_loop_is_one_block():
    s = Structure.from_mapping({"e1": ["x", "z"], "e2": ["x", "z"], "e3": ["z", "w"]})
    dm = dulmage_mendelsohn(s)
    assert dm.over_equations == () and dm.under_equations == ()
    assert dm.blocks == ((("e1", "e2"), ("x", "z")), (("e3",), ("w",)))


def test_verifiers():
    s = Structure.from_mapping({"e1": ["x"], "e2": ["x"], "e3": ["x", "z"]})
    assert is_so(s, ["e1", "e2", "e3"]) and not is_pso(s, ["e1", "e2", "e3"])
    assert is_pso(s, ["e1", "e2"]) and not is_so(s, ["e1", "e3"])
    assert redundancy(s, ["e1", "e3"]) == 0


@settings(max_examples=120, deadline=None)
@given(structures())
def test_decomposition_partitions_and_over_part_is_union_of_msos(s):
    dm = dulmage_mendelsohn(s)
    eqs = dm.under_equations + dm.just_equations + dm.over_equations
    assert sorted(eqs) == sorted(s.equations)
    used = set().union(*(set(v) for v in s.mapping().values()))
    assert sorted(dm.under_variables + dm.just_variables + dm.over_variables) == sorted(used)
    assert len(dm.just_equations) == len(dm.just_variables)
    assert len(dm.under_equations) < len(dm.under_variables) or not dm.under_variables
    # M+ is exactly the union of all MSO sets (Krysander et al. 2008)
    union = sorted({e for m in brute_force_msos(s) for e in m})
    assert sorted(dm.over_equations) == union
    assert (dm.redundancy > 0) == bool(union)
