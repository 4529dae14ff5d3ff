"""All minimal structurally over-determined (MSO) sets: Krysander, Åslund and Nyberg (2008).

The algorithm works on proper structurally over-determined (PSO) sets. In a
PSO set ``S`` two equations are *equivalent* when removing either one drops
the other from the over-determined part: ``e ~ e'`` iff ``e' ∉ (S \\ {e})+``.
Every MSO subset of ``S`` is a union of equivalence classes, so each class is
*lumped* into one equation (its variables are the ones it shares with the
rest of ``S``; the class's private variables are one fewer than its
equations, so redundancy is preserved). Then every class that may still be
removed is removed in turn, each removal lowering the redundancy by one, and
the search recurses; a PSO set of redundancy one is an MSO. Classes removed
in an earlier branch are kept in the later ones, so every MSO is found exactly
once (the proof of Theorem 6 of [1]).

References
----------
.. [1] M. Krysander, J. Åslund, M. Nyberg, "An efficient algorithm for finding
   minimal overconstrained subsystems for model-based diagnosis", IEEE Trans.
   SMC-A 38(1), 2008, pp. 197–206, Algorithm 1 and Section V (lumping).
"""
from __future__ import annotations

import time
from typing import Callable, Iterable

from ..arr import BudgetExceededError
from .dm import is_pso, over_determined, redundancy
from .graph import Structure, adjacency, augment, max_matching


class _Lumped:
    """A PSO set of lumped equations: ``members[i]`` original equations, ``vars[i]`` shared variables."""

    __slots__ = ("members", "vars")

    def __init__(self, members: list[tuple[int, ...]], vars_: list[frozenset[int]]):
        self.members = members
        self.vars = vars_

    def redundancy(self) -> int:
        return len(self.members) - len(frozenset().union(*self.vars))


def _classes(s: _Lumped, var_of_eq: dict[int, int] | None = None) -> tuple[list[list[int]], dict[int, int]]:
    """Equivalence classes of the PSO set ``s`` (indices into ``s``), ordered by first member.

    With a maximum matching of ``s`` (it covers every variable), write
    ``q -> p`` when ``q`` contains the variable matched to ``p``; ``M+`` is
    what the unmatched equations reach. For an equation ``e`` the matching is
    first changed along an alternating path ``u -> … -> e`` from an unmatched
    ``u`` so that ``e`` is unmatched; ``(s \\ {e})+`` is then what the other
    unmatched equations reach, and the class of ``e`` is the rest. Reachability
    is computed on bit sets, one pass per class. ``var_of_eq``, a maximum
    matching of ``s`` if the caller has one, saves computing it; the matching
    used is returned with the classes.
    """
    n = len(s.members)
    adj = [sorted(v) for v in s.vars]
    if var_of_eq is None:
        var_of_eq = max_matching(adj)
    eq_of_var = {v: e for e, v in var_of_eq.items()}
    succ = []                                   # succ[q]: bit set of the equations q points to
    for q in range(n):
        m = 0
        for v in adj[q]:
            m |= 1 << eq_of_var[v]
        succ.append(m)
    unmatched = [q for q in range(n) if q not in var_of_eq]
    umask = 0
    for u in unmatched:
        umask |= 1 << u
    full = (1 << n) - 1
    # one BFS tree from the unmatched equations gives an alternating path to every equation
    parent = [-1] * n
    seen = umask
    frontier = list(unmatched)
    while frontier:
        nxt = []
        for q in frontier:
            new = succ[q] & ~seen
            seen |= new
            while new:
                low = new & -new
                p = low.bit_length() - 1
                new ^= low
                parent[p] = q
                nxt.append(p)
        frontier = nxt
    cls_of = [-1] * n
    classes: list[list[int]] = []
    for e in range(n):
        if cls_of[e] >= 0:
            continue
        # path u = q0 -> q1 -> ... -> qk = e; after the flip, the variable of q_i is matched to q_(i-1)
        remap: dict[int, int] = {}
        q = e
        while parent[q] >= 0:
            remap[q] = parent[q]
            q = parent[q]
        u = q
        pmask = 0
        for p in remap:
            pmask |= 1 << p
        reach = umask & ~(1 << u) if remap else umask & ~(1 << e)
        frontier_mask = reach
        while frontier_mask:
            nb = 0
            while frontier_mask:
                low = frontier_mask & -frontier_mask
                nb |= succ[low.bit_length() - 1]
                frontier_mask ^= low
            if nb & pmask:
                hit = nb & pmask
                nb &= ~pmask
                while hit:
                    low = hit & -hit
                    nb |= 1 << remap[low.bit_length() - 1]
                    hit ^= low
            frontier_mask = nb & ~reach
            reach |= frontier_mask
        rest = full & ~reach
        members = []
        while rest:
            low = rest & -rest
            members.append(low.bit_length() - 1)
            rest ^= low
        k = len(classes)
        for q in members:
            cls_of[q] = k
        classes.append(members)
    return classes, var_of_eq


def _lump(s: _Lumped, classes: list[list[int]], var_of_eq: dict[int, int]) -> tuple[_Lumped, dict[int, int]]:
    """Lump each class into one equation; also carry the matching over.

    In a PSO set a class ``C`` has one private variable fewer than equations,
    all matched inside ``C``; so at most one member of ``C`` is matched to a
    shared variable, and that pair is the lumped equation's match.
    """
    count: dict[int, int] = {}
    for vs in s.vars:
        for v in vs:
            count[v] = count.get(v, 0) + 1
    members, vars_, match = [], [], {}
    for k, cl in enumerate(classes):
        inside: dict[int, int] = {}
        for q in cl:
            for v in s.vars[q]:
                inside[v] = inside.get(v, 0) + 1
        shared = frozenset(v for v, c in inside.items() if count[v] > c)
        members.append(tuple(sorted(m for q in cl for m in s.members[q])))
        vars_.append(shared)
        for q in cl:
            v = var_of_eq.get(q)
            if v is not None and v in shared:
                match[k] = v
    return _Lumped(members, vars_), match


def _rematch(vars_: list[frozenset[int]], var_of_eq: dict[int, int], freed: int) -> bool:
    """Augment the matching along an alternating path from the free variable ``freed`` (:func:`.graph.augment`)."""
    var_eqs: dict[int, list[int]] = {}
    for e, vs in enumerate(vars_):
        for v in vs:
            var_eqs.setdefault(v, []).append(e)
    if freed not in var_eqs:
        return True                           # the variable left with the removed class
    eq_of_var = {v: e for e, v in var_of_eq.items()}
    return augment(var_eqs, freed, eq_of_var, var_of_eq)


def find_msos(structure: Structure, equations: Iterable[str] | None = None, *,
              seconds: float | None = None, on_mso: Callable[[tuple[int, ...]], None] | None = None
              ) -> list[tuple[str, ...]]:
    """All MSO sets of ``structure`` (or of the sub-structure ``equations``).

    Each MSO is a tuple of equation names in structure order; the list is
    sorted by the equations' structure indices. ``seconds`` bounds the run
    (:class:`~rpinn.elimination.arr.BudgetExceededError` when exceeded).

    Examples
    --------
    >>> s = Structure.from_mapping({"e1": ["x"], "e2": ["x"], "e3": ["x"]})
    >>> find_msos(s)
    [('e1', 'e2'), ('e1', 'e3'), ('e2', 'e3')]

    References
    ----------
    Krysander, Åslund and Nyberg (2008), Algorithm 1 with the lumping of
    Section V; see the module docstring.
    """
    eqs = list(range(len(structure.equations))) if equations is None else structure.indices(equations)
    adj = adjacency(structure.incidence)
    over_e, _ = over_determined(adj, eqs)
    found: list[tuple[int, ...]] = []
    if not over_e:
        return []
    start = time.perf_counter()
    root_ix = sorted(over_e)
    root = _Lumped([(e,) for e in root_ix], [structure.incidence[e] for e in root_ix])

    def check():
        if seconds is not None and time.perf_counter() - start > seconds:
            raise BudgetExceededError(f"MSO enumeration exceeded its time budget of {seconds:g} s "
                                      f"({len(found)} MSOs found so far)", where="structural analysis",
                                      fix="raise it with --budget-seconds, or analyse a smaller sub-model")

    def recurse(s: _Lumped, removable: list[bool], matching: dict[int, int] | None):
        check()
        if s.redundancy() == 1:
            mso = tuple(sorted(m for ms in s.members for m in ms))
            found.append(mso)
            if on_mso is not None:
                on_mso(mso)
            return
        classes, matching = _classes(s, matching)
        rem = [all(removable[q] for q in cl) for cl in classes]
        order = [i for i, r in enumerate(rem) if r]
        if s.redundancy() == 2:
            # removing any class leaves redundancy one: each removable class gives an MSO directly
            every = [m for ms in s.members for m in ms]
            for i in order:
                drop = {m for q in classes[i] for m in s.members[q]}
                mso = tuple(sorted(m for m in every if m not in drop))
                found.append(mso)
                if on_mso is not None:
                    on_mso(mso)
            return
        lumped, lmatch = _lump(s, classes, matching)
        n = len(classes)
        keep = [True] * n
        for i in order:
            # remove class i; classes removed in earlier branches stay (are no longer removable)
            rem[i] = False
            keep[i] = False
            idx = [q for q in range(n) if keep[q]]
            child = _Lumped([lumped.members[q] for q in idx], [lumped.vars[q] for q in idx])
            child_match = {j: lmatch[q] for j, q in enumerate(idx) if q in lmatch}
            freed = lmatch.get(i)
            if freed is not None and not _rematch(child.vars, child_match, freed):
                child_match = None             # pragma: no cover - a PSO child always rematches
            recurse(child, [rem[q] for q in idx], child_match)
            keep[i] = True

    recurse(root, [True] * len(root_ix), None)
    found.sort()
    names = structure.equations
    return [tuple(names[i] for i in m) for m in found]


def is_mso(structure: Structure, equations: Iterable[str]) -> bool:
    """Minimal structurally over-determined: PSO with redundancy 1.

    A PSO set with redundancy one has no proper SO subset (Krysander et al.
    2008, Theorem 3), so this is equivalent to: SO, and removing any one
    equation leaves a set that is not SO.
    """
    eqs = list(equations)
    return is_pso(structure, eqs) and redundancy(structure, eqs) == 1
