"""The differentiation plan of an MSO: how often each equation is differentiated.

Let ``M`` be an MSO set in the differential sense (derivatives belong to
their variable). Differentiating equation ``e`` ``k`` times gives ``D^k e``,
which structurally contains the jets ``x^(m+k) … x^(s+k)`` of every unknown
``x`` that ``e`` contains at orders ``m … s`` (known signals likewise), and
the lower jets ``x^(m) …`` too where ``x`` occurs nonlinearly or with a
time-varying coefficient (the product rule keeps them; see
:class:`~.graph.DifferentialStructure`). This over-approximates the jets of
the true derivative, so a plan found structurally is also over-determined for
the actual polynomials (generically). For
orders ``c = (c_e)`` the *prolonged system* is ``P(c) = {D^k e : 0 ≤ k ≤ c_e}``
viewed algebraically: every jet is a separate variable.

The plan is the least ``c`` for which ``P(c)`` is structurally
over-determined, together with an algebraic MSO ``S ⊆ P(c)`` (jets as
variables). Every such ``S`` uses every equation of ``M`` (its projection onto
``M`` is differentially over-determined, and ``M`` is minimal) and, because
``c`` is minimal, the top derivative ``D^{c_e} e`` of every equation; so the
highest derivative of each known signal in the ARR, ``max_e (s_ey + c_e)``,
depends on ``c`` only.

(Proofs. If the projection of ``S`` onto ``M`` were not over-determined it
would have a matching ``e ↦ x_e`` covering its equations, and ``(e, k) ↦
x_e^(s + k)`` would then match every equation of ``S``. If ``S`` missed
``D^{c_e} e``, it would lie in ``P(c - 1_e)``, against the minimality of ``c``.)

Feasibility of ``P(c)`` is one maximum matching (``P(c)`` is over-determined
iff some prolonged equation is left unmatched) and it is monotone in ``c``
(adding equations keeps an over-determined subset). The search:

1. the smallest uniform order ``k`` with ``P(k, …, k)`` over-determined
   (bounded by ``max_order``);
2. a descent: each ``c_e`` in turn is lowered (binary search) to the least
   value that keeps ``P(c)`` over-determined. By monotonicity one pass ends at
   a *minimal* element: no equation can be differentiated fewer times.
3. The descent is run in model order and in reverse order. In every case we
   have checked (the property tests compare with brute force over all ``c``)
   the feasible set has a single minimal element, its componentwise minimum,
   so both descents agree and the result is also the least total ``Σ c_e``.
   Should they ever differ, an exact best-first search over ``c`` by
   ``(Σ c_e, highest known-signal order, sum of known-signal orders, c)``
   decides, pruned by the rule that every jet of an algebraic MSO lies in two
   of its equations (so the top jet ``x^(s_ex + c_e)`` of a top derivative must
   also be reached by another equation, ``s_e'x + c_e' ≥ s_ex + c_e``).

When ``P(c)`` has redundancy above one, non-top derivatives are dropped
(lowest first) until a single algebraic MSO remains; ``jets[e]`` lists the
derivatives of ``e`` it uses, usually ``0 … c_e`` but not always (for
``x + z = u, y1 = x', y2 = z'`` only ``D(x + z = u)`` is used).

References
----------
.. [1] M. Krysander, *Design and Analysis of Diagnosis Systems Using
   Structural Methods*, PhD thesis, Linköping University, 2006, ch. 7
   (differentiated equations as new equations, jets as new variables).
.. [2] C. C. Pantelides, "The consistent initialization of differential-algebraic
   systems", SIAM J. Sci. Stat. Comput. 9(2), 1988 (structural differentiation).
"""
from __future__ import annotations

import heapq
import time
from typing import Iterable, Mapping, Sequence

from ..arr import BudgetExceededError, StructuralError
from .dm import over_determined
from .graph import DifferentialStructure, Structure, max_matching
from .mso import is_mso
from .types import DifferentiationPlan


def prolong(ds: DifferentialStructure, jets: Mapping[str, Iterable[int]]):
    """The algebraic structure of ``{D^k e : k in jets[e]}``.

    Returns ``(nodes, jet_list, adj)``: ``nodes[i] = (e, k)``, ``jet_list[j] =
    (x, order)`` (sorted), ``adj[i]`` the jet indices of node ``i``.
    """
    nodes = [(e, k) for e in ds.equations if e in jets for k in sorted(set(jets[e]))]
    rows = []
    for e, k in nodes:
        rows.append([(x, o) for x in ds.unknown_orders.get(e, {}) for o in ds.jet_range(e, x, k)])
    jet_list = sorted({j for r in rows for j in r}, key=lambda j: (ds.unknowns.index(j[0]), j[1]))
    index = {j: i for i, j in enumerate(jet_list)}
    adj = [sorted(index[j] for j in r) for r in rows]
    return nodes, jet_list, adj


def prolonged_structure(ds: DifferentialStructure, jets: Mapping[str, Iterable[int]]) -> Structure:
    """:func:`prolong` as a :class:`Structure` (equations ``e``, ``e'``, … named like jets)."""
    from ..jets import jet_name
    nodes, jet_list, adj = prolong(ds, jets)
    return Structure(tuple(jet_name(e, k) for e, k in nodes), tuple(jet_name(x, o) for x, o in jet_list),
                     tuple(frozenset(r) for r in adj))


def _signal_orders(ds: DifferentialStructure, jets: Mapping[str, Iterable[int]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for e in ds.equations:
        ks = list(jets.get(e, ()))
        if not ks:
            continue
        for y, (_m, s) in ds.known_orders.get(e, {}).items():
            out[y] = max(out.get(y, -1), s + max(ks))
    return dict(sorted(out.items()))


def differentiation_plan(ds: DifferentialStructure, equations: Sequence[str], *, max_order: int = 8,
                         seconds: float = 30.0, exact: bool = False) -> DifferentiationPlan:
    """Least differentiation plan of the MSO ``equations`` (see the module docstring).

    ``exact=True`` also runs the exact best-first search (exponential in the
    worst case; for checking) even when the two descents agree.

    Raises
    ------
    StructuralError
        ``equations`` is not an MSO set of ``ds``.
    BudgetExceededError
        No plan with every ``c_e ≤ max_order`` exists, or the search took
        longer than ``seconds``.
    """
    eqs = [e for e in ds.equations if e in set(equations)]
    missing = sorted(set(equations) - set(eqs))
    if missing:
        raise StructuralError(f"no equation named {missing[0]!r}", where="differentiation plan",
                              fix=f"use equations of the model: {', '.join(ds.equations)}")
    sub = ds.restrict(eqs)
    structure = sub.structure()
    if not is_mso(structure, eqs):
        raise StructuralError(f"equations {', '.join(eqs)} are not a minimal structurally over-determined "
                              "(MSO) set", where="differentiation plan",
                              fix="pass one of the MSO sets from `rpinn structure`")
    n = len(eqs)
    # per unknown: [(equation position, s_ex)]
    occurs: dict[str, list[tuple[int, int]]] = {}
    for i, e in enumerate(eqs):
        for x, (_m, s) in sub.unknown_orders.get(e, {}).items():
            occurs.setdefault(x, []).append((i, s))
    occ = [(x, occurs[x]) for x in sub.unknowns]

    def key(c: tuple[int, ...]):
        sig = _signal_orders(sub, {e: (c[i],) for i, e in enumerate(eqs)})
        vals = list(sig.values())
        return (sum(c), max(vals, default=0), sum(vals), c)

    def feasible(c: tuple[int, ...]) -> bool:
        nodes, _jets, adj = prolong(sub, {e: range(c[i] + 1) for i, e in enumerate(eqs)})
        return len(max_matching(adj)) < len(nodes)

    def violation(c: tuple[int, ...]):
        for x, lst in occ:
            tops = [s + c[i] for i, s in lst]
            best = max(tops)
            if tops.count(best) == 1:
                i_star = tops.index(best)
                return best, [(i, s) for j, (i, s) in enumerate(lst) if j != i_star]
        return None

    start = time.perf_counter()
    where = f"MSO {{{', '.join(eqs)}}}"

    def out_of_time() -> bool:
        return time.perf_counter() - start > seconds

    # 1. the smallest uniform prolongation that is over-determined
    uniform = None
    for k in range(max_order + 1):
        if out_of_time():
            raise BudgetExceededError(f"the differentiation plan search exceeded {seconds:g} s", where=where,
                                      fix="raise it with --budget-seconds")
        if feasible((k,) * n):
            uniform = k
            break
    if uniform is None:
        raise BudgetExceededError(f"no differentiation plan with at most {max_order} derivatives of each equation",
                                  where=where, fix="raise it with --max-order")
    # 2. lower each order as far as it goes; one pass gives a minimal element (monotonicity)
    forward = _descend(feasible, (uniform,) * n, range(n))
    backward = _descend(feasible, (uniform,) * n, range(n - 1, -1, -1))
    if forward == backward and not exact:
        best = forward
    else:
        best = _least_sum_search(key, feasible, violation, n, max_order, min(forward, backward, key=key),
                                 lambda: out_of_time())
    return _extract(sub, eqs, best)


def _descend(feasible, c: tuple[int, ...], order) -> tuple[int, ...]:
    """Lower ``c_i`` (in ``order``) to the least value that keeps ``P(c)`` over-determined.

    Feasibility is monotone, so when a coordinate cannot go lower it never can
    after the others have gone down: a single pass ends at a minimal element.
    """
    c = list(c)
    for i in order:
        lo, hi = 0, c[i]                    # feasible at hi; find the least feasible value
        while lo < hi:
            mid = (lo + hi) // 2
            trial = c[:i] + [mid] + c[i + 1:]
            if feasible(tuple(trial)):
                hi = mid
            else:
                lo = mid + 1
        c[i] = hi
    return tuple(c)


def _least_sum_search(key, feasible, violation, n, max_order, incumbent, out_of_time):
    """Exact best-first search for the least-key feasible ``c`` (see the module docstring).

    Used only if the feasible set has two different minimal elements; returns
    ``incumbent`` when the time budget runs out.
    """
    c0 = (0,) * n
    heap = [(key(c0), c0)]
    seen = {c0}
    limit = key(incumbent)
    while heap:
        k, c = heapq.heappop(heap)
        if k >= limit or out_of_time():
            return incumbent
        if feasible(c):
            return c
        v = violation(c)
        if v is not None:
            top, others = v
            children = []
            for i, s in others:
                child = list(c)
                child[i] = top - s
                children.append(tuple(child))
        else:
            children = [c[:i] + (c[i] + 1,) + c[i + 1:] for i in range(n)]
        for child in children:
            if max(child) <= max_order and child not in seen:
                seen.add(child)
                heapq.heappush(heap, (key(child), child))
    return incumbent


def _extract(sub: DifferentialStructure, eqs: list[str], c: tuple[int, ...]) -> DifferentiationPlan:
    """An algebraic MSO inside ``P(c)`` and the plan that describes it."""
    nodes, jet_list, adj = prolong(sub, {e: range(c[i] + 1) for i, e in enumerate(eqs)})
    over_e, over_v = over_determined(adj, range(len(nodes)))
    chosen = sorted(over_e)
    top = {q for q, (e, k) in enumerate(nodes) if k == c[eqs.index(e)]}
    # redundancy above one: drop non-top derivatives (lowest first) until one MSO is left; every
    # algebraic MSO of P(c) contains all top derivatives, as c is minimal
    while len(over_e) - len(over_v) > 1:
        for q in sorted((q for q in chosen if q not in top), key=lambda q: (nodes[q][1], q)):
            sub_e, sub_v = over_determined(adj, [p for p in chosen if p != q])
            if sub_e and top <= sub_e:
                over_e, over_v = sub_e, sub_v
                chosen = sorted(over_e)
                break
        else:  # pragma: no cover - excluded by minimality of c
            raise StructuralError("internal error: no algebraic MSO found in the prolongation",
                                  where=f"MSO {{{', '.join(eqs)}}}", fix="report this model")
    jets: dict[str, list[int]] = {}
    for q in chosen:
        e, k = nodes[q]
        jets.setdefault(e, []).append(k)
    if set(jets) != set(eqs):  # pragma: no cover - a theorem (module docstring); kept as a guard
        raise StructuralError("internal error: the algebraic MSO does not use every equation",
                              where=f"MSO {{{', '.join(eqs)}}}", fix="report this model")
    unknown_orders: dict[str, int] = {}
    for q in chosen:
        for j in adj[q]:
            x, o = jet_list[j]
            unknown_orders[x] = max(unknown_orders.get(x, -1), o)
    equation_orders = {e: c[i] for i, e in enumerate(eqs)}
    low = min(equation_orders.values())
    residual = next(e for e in eqs if equation_orders[e] == low)
    return DifferentiationPlan(
        equation_orders=equation_orders,
        signal_orders=_signal_orders(sub, jets),
        unknown_orders={x: unknown_orders[x] for x in sub.unknowns if x in unknown_orders},
        jets={e: tuple(sorted(jets[e])) for e in eqs},
        residual=residual,
    )


def is_plan(ds: DifferentialStructure, equations: Sequence[str], plan: DifferentiationPlan) -> bool:
    """Verify a plan: its jets form an algebraic MSO that uses every equation.

    Also checks that ``equation_orders`` are the top derivatives in ``jets``
    and that ``signal_orders`` / ``unknown_orders`` are the highest jets in it.
    (Minimality of ``Σ c_e`` is not checked here.)
    """
    eqs = [e for e in ds.equations if e in set(equations)]
    if set(plan.jets) != set(eqs) or any(not plan.jets[e] for e in eqs):
        return False
    if any(plan.equation_orders.get(e) != max(plan.jets[e]) for e in eqs):
        return False
    s = prolonged_structure(ds, plan.jets)
    if not is_mso(s, s.equations):
        return False
    if _signal_orders(ds, plan.jets) != dict(plan.signal_orders):
        return False
    nodes, jet_list, adj = prolong(ds, plan.jets)
    uo: dict[str, int] = {}
    for x, o in jet_list:
        uo[x] = max(uo.get(x, -1), o)
    return uo == dict(plan.unknown_orders)
