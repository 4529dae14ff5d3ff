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

from ..errors import BudgetExceededError
from .dm import is_pso, over_determined, redundancy
from .graph import Structure, adjacency, augment_from_variable, max_matching


class _Lumped:
    """A PSO set of lumped equations: ``members[i]`` original equations, ``vars[i]`` shared variables."""

    __slots__ = ("members", "vars")

    def __init__(self, members: list[tuple[int, ...]], vars_: list[frozenset[int]]):
        self.members = members
        self.vars = vars_

    def redundancy(self) -> int:
        return len(self.members) - len(frozenset().union(*self.vars))


def _classes(s: _Lumped) -> list[list[int]]:
    """Equivalence classes of the PSO set ``s`` (indices into ``s``), ordered by first member.

    One maximum matching of ``s`` is computed once; the over-determined part
    of ``s`` minus one equation is obtained from it by re-matching the freed
    variable (one alternating search) and one alternating sweep.
    """
    n = len(s.members)
    adj = [sorted(v) for v in s.vars]
    var_eqs: dict[int, list[int]] = {}
    for e, vs in enumerate(adj):
        for v in vs:
            var_eqs.setdefault(v, []).append(e)
    base = max_matching(adj)
    base_inv = {v: e for e, v in base.items()}
    cls_of = [-1] * n
    classes: list[list[int]] = []
    for e in range(n):
        if cls_of[e] >= 0:
            continue
        var_of_eq = dict(base)
        eq_of_var = dict(base_inv)
        v = var_of_eq.pop(e, None)
        if v is not None:
            del eq_of_var[v]
            augment_from_variable(var_eqs, v, var_of_eq, eq_of_var, lambda q, _e=e: q != _e)
        # alternating sweep from the unmatched equations of s \ {e}
        reached = [q for q in range(n) if q != e and q not in var_of_eq]
        seen_e = set(reached)
        seen_v: set[int] = set()
        i = 0
        while i < len(reached):
            q = reached[i]
            i += 1
            for w in adj[q]:
                if w in seen_v:
                    continue
                seen_v.add(w)
                nxt = eq_of_var.get(w)
                if nxt is not None and nxt not in seen_e:
                    seen_e.add(nxt)
                    reached.append(nxt)
        members = [q for q in range(n) if q not in seen_e]     # includes e
        k = len(classes)
        for q in members:
            cls_of[q] = k
        classes.append(members)
    return classes


def _lump(s: _Lumped, classes: list[list[int]]) -> _Lumped:
    count: dict[int, int] = {}
    for vs in s.vars:
        for v in vs:
            count[v] = count.get(v, 0) + 1
    members, vars_ = [], []
    for cl in classes:
        inside: dict[int, int] = {}
        for q in cl:
            for v in s.vars[q]:
                inside[v] = inside.get(v, 0) + 1
        members.append(tuple(sorted(m for q in cl for m in s.members[q])))
        vars_.append(frozenset(v for v, c in inside.items() if count[v] > c))
    return _Lumped(members, vars_)


def find_msos(structure: Structure, equations: Iterable[str] | None = None, *,
              seconds: float | None = None, on_mso: Callable[[tuple[int, ...]], None] | None = None
              ) -> list[tuple[str, ...]]:
    """All MSO sets of ``structure`` (or of the sub-structure ``equations``).

    Each MSO is a tuple of equation names in structure order; the list is
    sorted by the equations' structure indices. ``seconds`` bounds the run
    (:class:`~rpinn.elimination.errors.BudgetExceededError` when exceeded).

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
                                      fix="raise the time budget, or analyse a smaller sub-model")

    def recurse(s: _Lumped, removable: list[bool]):
        check()
        if s.redundancy() == 1:
            mso = tuple(sorted(m for ms in s.members for m in ms))
            found.append(mso)
            if on_mso is not None:
                on_mso(mso)
            return
        classes = _classes(s)
        lumped = _lump(s, classes)
        rem = [all(removable[q] for q in cl) for cl in classes]
        order = [i for i, r in enumerate(rem) if r]
        n = len(classes)
        keep = [True] * n
        for i in order:
            # remove class i; classes removed in earlier branches stay (are no longer removable)
            rem[i] = False
            keep[i] = False
            idx = [q for q in range(n) if keep[q]]
            child = _Lumped([lumped.members[q] for q in idx], [lumped.vars[q] for q in idx])
            recurse(child, [rem[q] for q in idx])
            keep[i] = True

    recurse(root, [True] * len(root_ix))
    found.sort()
    return [structure.names(m) for m in found]


def is_mso(structure: Structure, equations: Iterable[str]) -> bool:
    """Minimal structurally over-determined: PSO with redundancy 1.

    A PSO set with redundancy one has no proper SO subset (Krysander et al.
    2008, Theorem 3), so this is equivalent to: SO, and removing any one
    equation leaves a set that is not SO.
    """
    eqs = list(equations)
    return is_pso(structure, eqs) and redundancy(structure, eqs) == 1
