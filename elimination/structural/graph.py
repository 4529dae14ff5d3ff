"""The bipartite equation/unknown graph and maximum matchings on it.

A :class:`Structure` is the classic structural model of fault diagnosis: one
node per equation, one per *unknown* variable (states and algebraic
variables; a derivative of a variable belongs to the variable), an edge where
the unknown appears in the equation. Known signals (outputs and inputs) are
not nodes. :class:`DifferentialStructure` adds, for every equation, the lowest
and highest derivative order of each unknown and known signal it contains,
which the differentiation plan (:mod:`.plan`) needs.

Everything here is plain Python over integer indices, with no sympy, so that
random structures (tests, ``bench/structure.py``) and model structures go
through the same code.

References
----------
.. [1] M. Blanke, M. Kinnaert, J. Lunze, M. Staroswiecki, *Diagnosis and
   Fault-Tolerant Control*, 3rd ed., Springer, 2016, ch. 5 (structural analysis).
.. [2] J. E. Hopcroft, R. M. Karp, "An n^{5/2} algorithm for maximum matchings
   in bipartite graphs", SIAM J. Comput. 2(4), 1973.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

from ..arr import StructuralError


@dataclass(frozen=True)
class Structure:
    """Bipartite structure: ``incidence[i]`` is the set of variable indices of equation ``i``.

    Build one with :meth:`from_mapping`; equations and variables keep the order
    they are given in, which fixes every deterministic choice downstream.
    """

    equations: tuple[str, ...]
    variables: tuple[str, ...]
    incidence: tuple[frozenset[int], ...]

    def __post_init__(self):
        if len(self.incidence) != len(self.equations):
            raise ValueError("one incidence set per equation is required")
        if len(set(self.equations)) != len(self.equations):
            raise ValueError("equation names must be unique")
        if len(set(self.variables)) != len(self.variables):
            raise ValueError("variable names must be unique")
        n = len(self.variables)
        for row in self.incidence:
            if any(not 0 <= v < n for v in row):
                raise ValueError("incidence refers to a variable index out of range")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Iterable[str]],
                     variables: Sequence[str] | None = None) -> "Structure":
        """``{equation: variables}`` -> :class:`Structure`.

        ``variables`` fixes the variable order (and may list variables that
        appear in no equation); by default they are ordered by first appearance.
        """
        if variables is None:
            seen: dict[str, None] = {}
            for vs in mapping.values():
                for v in vs:
                    seen.setdefault(v, None)
            variables = tuple(seen)
        index = {v: i for i, v in enumerate(variables)}
        rows = []
        for e, vs in mapping.items():
            missing = [v for v in vs if v not in index]
            if missing:
                raise ValueError(f"equation {e} uses {missing[0]!r}, which is not among the variables")
            rows.append(frozenset(index[v] for v in vs))
        return cls(tuple(mapping), tuple(variables), tuple(rows))

    # -- lookups -----------------------------------------------------------
    def equation_index(self, name: str) -> int:
        try:
            return self._eq_index[name]
        except KeyError:
            raise StructuralError(f"no equation named {name!r}",
                                  fix=f"use one of {', '.join(self.equations)}") from None

    @property
    def _eq_index(self) -> dict[str, int]:
        cache = self.__dict__.get("_eq_index_cache")
        if cache is None:
            cache = {e: i for i, e in enumerate(self.equations)}
            object.__setattr__(self, "_eq_index_cache", cache)
        return cache

    def indices(self, names: Iterable[str]) -> list[int]:
        """Equation names -> sorted indices (raises for unknown names)."""
        return sorted({self.equation_index(n) for n in names})

    def names(self, indices: Iterable[int]) -> tuple[str, ...]:
        """Equation indices -> names in model order."""
        return tuple(self.equations[i] for i in sorted(indices))

    def variables_of(self, indices: Iterable[int]) -> frozenset[int]:
        out: set[int] = set()
        for i in indices:
            out |= self.incidence[i]
        return frozenset(out)

    def mapping(self) -> dict[str, tuple[str, ...]]:
        """``{equation: (variables…)}`` (variables in structure order)."""
        return {e: tuple(self.variables[v] for v in sorted(row))
                for e, row in zip(self.equations, self.incidence)}


@dataclass(frozen=True)
class DifferentialStructure:
    """Equations with the derivative orders of the unknowns and known signals they contain.

    ``unknown_orders[e][x] = (m, s)``: the lowest and highest derivative of
    unknown ``x`` in equation ``e``; ``known_orders`` likewise for known signals.
    Structurally, ``D^k e`` contains the jets ``x^(m+k) … x^(s+k)``, and also
    the lower ones ``x^(m) …`` when ``x`` is in ``sticky[e]``: when a jet of
    ``x`` occurs other than in a term ``constant * x^(j)`` (``x*z``, ``x^2``,
    ``u*x``), the product rule keeps the lower jets in every derivative, so
    ``D^k e`` contains ``x^(m) … x^(s+k)``.
    """

    equations: tuple[str, ...]
    unknowns: tuple[str, ...]
    unknown_orders: dict[str, dict[str, tuple[int, int]]]
    known_orders: dict[str, dict[str, tuple[int, int]]] = field(default_factory=dict)
    sticky: dict[str, frozenset[str]] = field(default_factory=dict)

    def jet_range(self, e: str, x: str, k: int) -> range:
        """Orders of the jets of unknown ``x`` in ``D^k e``."""
        m, s = self.unknown_orders[e][x]
        return range(m if x in self.sticky.get(e, ()) else m + k, s + k + 1)

    def structure(self) -> Structure:
        """The bipartite graph, derivatives belonging to their variable."""
        return Structure.from_mapping({e: [x for x in self.unknowns if x in self.unknown_orders.get(e, {})]
                                       for e in self.equations}, variables=self.unknowns)

    def restrict(self, equations: Iterable[str]) -> "DifferentialStructure":
        keep = set(equations)
        eqs = tuple(e for e in self.equations if e in keep)
        used = {x for e in eqs for x in self.unknown_orders.get(e, {})}
        return DifferentialStructure(eqs, tuple(x for x in self.unknowns if x in used),
                                     {e: dict(self.unknown_orders.get(e, {})) for e in eqs},
                                     {e: dict(self.known_orders.get(e, {})) for e in eqs},
                                     {e: self.sticky[e] for e in eqs if e in self.sticky})


# -- maximum matching ---------------------------------------------------------
def adjacency(incidence: Sequence[Iterable[int]]) -> list[list[int]]:
    """Sorted adjacency lists (deterministic search order)."""
    return [sorted(row) for row in incidence]


def max_matching(adj: Sequence[Sequence[int]], equations: Iterable[int] | None = None,
                 *, excluded: frozenset[int] = frozenset()) -> dict[int, int]:
    """Maximum matching ``{equation: variable}`` of the equations ``equations``.

    Greedy start, then one augmenting-path search per unmatched equation
    (Berge's theorem: a matching is maximum iff it has no augmenting path).
    ``adj[e]`` lists the variables of equation ``e``.
    """
    eqs = range(len(adj)) if equations is None else equations
    eq_of_var: dict[int, int] = {}
    var_of_eq: dict[int, int] = {}
    pending = []
    for e in eqs:
        if e in excluded:
            continue
        for v in adj[e]:
            if v not in eq_of_var:
                eq_of_var[v] = e
                var_of_eq[e] = v
                break
        else:
            pending.append(e)
    for e in pending:
        augment(adj, e, var_of_eq, eq_of_var)
    return var_of_eq


def augment(adj, root, match: dict, inverse: dict) -> bool:
    """Find an augmenting path from the unmatched vertex ``root``; flip it if found (breadth first).

    The graph is bipartite between two sides A and B: ``adj[a]`` lists the
    B-vertices of ``a`` (in search order), ``match`` maps matched A-vertices
    to B and ``inverse`` is its inverse; both are updated in place. Used from
    equations (A) to variables (B) by :func:`max_matching`, and from a freed
    variable to equations by the MSO enumeration
    (:mod:`rpinn.elimination.structural.mso`).
    """
    parent: dict = {}                    # B-vertex -> A-vertex it was reached from
    queue = deque([root])
    while queue:
        a = queue.popleft()
        for b in adj[a]:
            if b in parent:
                continue
            parent[b] = a
            nxt = inverse.get(b)
            if nxt is None:              # free B-vertex: flip the path back to root
                while True:
                    pa = parent[b]
                    prev = match.get(pa)
                    match[pa] = b
                    inverse[b] = pa
                    if pa == root:
                        return True
                    b = prev
            queue.append(nxt)
    return False


def alternating_reach(adj, starts: Iterable, inverse: dict) -> tuple[set, set]:
    """Vertices reachable from the unmatched A-vertices ``starts`` along alternating paths.

    ``adj[a]`` lists the B-vertices of ``a``; ``inverse`` maps every B-vertex
    met to its matched A-vertex (a maximum matching leaves none unmatched
    there). Returns ``(A-vertices reached, B-vertices reached)``: from the
    unmatched equations the over-determined part ``(M+, X+)``, from the
    unmatched variables the under-determined one
    (:mod:`rpinn.elimination.structural.dm`).
    """
    reached = set(starts)
    seen: set = set()
    queue = deque(sorted(reached))
    while queue:
        a = queue.popleft()
        for b in adj[a]:
            if b in seen:
                continue
            seen.add(b)
            nxt = inverse[b]
            if nxt not in reached:
                reached.add(nxt)
                queue.append(nxt)
    return reached, seen


def maximum_matching(structure: Structure, equations: Iterable[str] | None = None) -> dict[str, str]:
    """A maximum matching ``{equation: variable}`` of ``structure`` (restricted to ``equations``)."""
    eqs = range(len(structure.equations)) if equations is None else structure.indices(equations)
    m = max_matching(adjacency(structure.incidence), eqs)
    return {structure.equations[e]: structure.variables[v] for e, v in sorted(m.items())}


def is_matching(structure: Structure, matching: Mapping[str, str]) -> bool:
    """Is ``matching`` (equation -> variable) a matching of ``structure``?

    Every pair must be an edge, and no equation or variable may be used twice.
    """
    var_index = {v: i for i, v in enumerate(structure.variables)}
    used: set[str] = set()
    for e, v in matching.items():
        if e not in structure._eq_index or v not in var_index:
            return False
        if var_index[v] not in structure.incidence[structure._eq_index[e]] or v in used:
            return False
        used.add(v)
    return True
