"""Bipartite structure and maximum matching (cross-checked against networkx's Hopcroft-Karp)."""
from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given, settings

from rpinn.elimination.arr import StructuralError
from rpinn.elimination.structural.graph import Structure, is_matching, maximum_matching

from .strategies import structures


def test_from_mapping_orders_and_indices():
    s = Structure.from_mapping({"e1": ["b", "a"], "e2": ["a"]})
    assert s.variables == ("b", "a")
    assert s.mapping() == {"e1": ("b", "a"), "e2": ("a",)}
    assert s.indices(["e2", "e1"]) == [0, 1]
    with pytest.raises(StructuralError, match="no equation named 'e9'"):
        s.indices(["e9"])


def test_from_mapping_rejects_undeclared_variable():
    with pytest.raises(ValueError, match="uses 'z'"):
        Structure.from_mapping({"e1": ["z"]}, variables=["x"])


def test_is_matching_rejects_non_edges_and_reuse():
    s = Structure.from_mapping({"e1": ["x", "z"], "e2": ["x"]})
    assert is_matching(s, {"e1": "z", "e2": "x"})
    assert not is_matching(s, {"e2": "z"})            # not an edge
    assert not is_matching(s, {"e1": "x", "e2": "x"})  # x used twice
    assert not is_matching(s, {"e3": "x"})            # no such equation


def _nx_size(s: Structure) -> int:
    g = nx.Graph()
    eqs = [("e", i) for i in range(len(s.equations))]
    g.add_nodes_from(eqs, bipartite=0)
    g.add_nodes_from([("v", j) for j in range(len(s.variables))], bipartite=1)
    g.add_edges_from((("e", i), ("v", j)) for i, row in enumerate(s.incidence) for j in row)
    m = nx.bipartite.hopcroft_karp_matching(g, top_nodes=eqs)
    return len(m) // 2


@settings(max_examples=150, deadline=None)
@given(structures())
def test_maximum_matching_is_a_maximum_matching(s):
    m = maximum_matching(s)
    assert is_matching(s, m)
    assert len(m) == _nx_size(s)
