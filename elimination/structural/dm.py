"""Dulmage–Mendelsohn decomposition, structural redundancy and the PSO/SO verifiers.

Given any maximum matching of a bipartite structure, the *over-determined*
part ``M+`` is the set of equations reachable from an unmatched equation by an
alternating path (equation -> any variable -> the equation matched to it), and
``X+`` its variables; the *under-determined* part ``X-`` is the set of
variables reachable from an unmatched variable by an alternating path
(variable -> any equation -> its matched variable), with the equations ``M-``
reached. The rest is the just-determined part ``(M0, X0)``, which splits
further into Hall blocks, the strongly connected components of the matching's
directed graph, in an order in which they can be solved one after another.
All of this is independent of the maximum matching used.

Structural redundancy (degree of redundancy) of an equation set is
``φ(M) = |M+| - |X+|``.

References
----------
.. [1] A. L. Dulmage, N. S. Mendelsohn, "Coverings of bipartite graphs",
   Canad. J. Math. 10, 1958, pp. 517–534.
.. [2] M. Krysander, J. Åslund, M. Nyberg, "An efficient algorithm for finding
   minimal overconstrained subsystems for model-based diagnosis", IEEE Trans.
   SMC-A 38(1), 2008, pp. 197–206 (Definitions 1–3: PSO sets and redundancy).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import networkx as nx

from .graph import Structure, adjacency, alternating_reach, max_matching


@dataclass(frozen=True)
class DMDecomposition:
    """The coarse DM decomposition (names in structure order) and the Hall blocks of ``M0``."""

    under_equations: tuple[str, ...]
    under_variables: tuple[str, ...]
    just_equations: tuple[str, ...]
    just_variables: tuple[str, ...]
    over_equations: tuple[str, ...]
    over_variables: tuple[str, ...]
    blocks: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...] = ()

    @property
    def redundancy(self) -> int:
        """``|M+| - |X+|``."""
        return len(self.over_equations) - len(self.over_variables)

    def to_dict(self) -> dict:
        return {
            "under": {"equations": list(self.under_equations), "variables": list(self.under_variables)},
            "just": {"equations": list(self.just_equations), "variables": list(self.just_variables),
                     "blocks": [{"equations": list(e), "variables": list(v)} for e, v in self.blocks]},
            "over": {"equations": list(self.over_equations), "variables": list(self.over_variables)},
        }


def over_determined(adj: Sequence[Sequence[int]], equations: Iterable[int],
                    matching: dict[int, int] | None = None) -> tuple[set[int], set[int]]:
    """``(M+, X+)`` of the equations ``equations`` (indices into ``adj``)."""
    eqs = list(equations)
    var_of_eq = max_matching(adj, eqs) if matching is None else matching
    eq_of_var = {v: e for e, v in var_of_eq.items()}
    return alternating_reach(adj, [e for e in eqs if e not in var_of_eq], eq_of_var)


def _under_determined(adj, eqs, var_of_eq) -> tuple[set[int], set[int]]:
    eq_of_var = {v: e for e, v in var_of_eq.items()}
    var_eqs: dict[int, list[int]] = {}
    for e in eqs:
        for v in adj[e]:
            var_eqs.setdefault(v, []).append(e)
    reached_vars, reached_eqs = alternating_reach(var_eqs, [v for v in var_eqs if v not in eq_of_var], var_of_eq)
    return reached_eqs, reached_vars


def dulmage_mendelsohn(structure: Structure, equations: Iterable[str] | None = None) -> DMDecomposition:
    """DM decomposition of ``structure`` (or of the sub-structure ``equations``).

    Examples
    --------
    >>> s = Structure.from_mapping({"e1": ["x"], "e2": ["x"], "e3": ["x", "z"], "e4": ["z", "w"]})
    >>> dm = dulmage_mendelsohn(s)
    >>> dm.over_equations, dm.over_variables, dm.redundancy
    (('e1', 'e2'), ('x',), 1)
    """
    eqs = list(range(len(structure.equations))) if equations is None else structure.indices(equations)
    adj = adjacency(structure.incidence)
    var_of_eq = max_matching(adj, eqs)
    over_e, over_v = over_determined(adj, eqs, var_of_eq)
    under_e, under_v = _under_determined(adj, eqs, var_of_eq)
    all_v = set().union(*(structure.incidence[e] for e in eqs)) if eqs else set()
    just_e = [e for e in eqs if e not in over_e and e not in under_e]
    just_v = all_v - over_v - under_v
    blocks = _hall_blocks(adj, just_e, just_v, var_of_eq)
    eq_names = lambda ix: tuple(structure.equations[i] for i in sorted(ix))  # noqa: E731
    var_names = lambda ix: tuple(structure.variables[i] for i in sorted(ix))  # noqa: E731
    return DMDecomposition(eq_names(under_e), var_names(under_v), eq_names(just_e), var_names(just_v),
                           eq_names(over_e), var_names(over_v),
                           tuple((eq_names(b), var_names(var_of_eq[e] for e in b)) for b in blocks))


def _hall_blocks(adj, just_e, just_v, var_of_eq) -> list[list[int]]:
    """Strongly connected components of the just-determined part, in solving order."""
    if not just_e:
        return []
    eq_of_var = {v: e for e, v in var_of_eq.items()}
    g = nx.DiGraph()
    g.add_nodes_from(just_e)
    for e in just_e:
        for v in adj[e]:
            if v in just_v and eq_of_var[v] != e:
                g.add_edge(eq_of_var[v], e)   # e needs v, which eq_of_var[v] computes first
    cond = nx.condensation(g)
    order = list(nx.lexicographical_topological_sort(cond, key=lambda c: min(cond.nodes[c]["members"])))
    return [sorted(cond.nodes[c]["members"]) for c in order]


def redundancy(structure: Structure, equations: Iterable[str] | None = None) -> int:
    """Structural redundancy ``φ = |M+| - |X+|`` of ``structure`` (or of ``equations``)."""
    eqs = list(range(len(structure.equations))) if equations is None else structure.indices(equations)
    over_e, over_v = over_determined(adjacency(structure.incidence), eqs)
    return len(over_e) - len(over_v)


def is_so(structure: Structure, equations: Iterable[str]) -> bool:
    """Structurally over-determined: ``M+`` is not empty (some equation is left unmatched)."""
    eqs = structure.indices(equations)
    return len(max_matching(adjacency(structure.incidence), eqs)) < len(eqs)


def is_pso(structure: Structure, equations: Iterable[str]) -> bool:
    """Proper structurally over-determined: ``M+ = M`` and ``M`` is not empty."""
    eqs = structure.indices(equations)
    if not eqs:
        return False
    over_e, _ = over_determined(adjacency(structure.incidence), eqs)
    return len(over_e) == len(eqs)
