"""Successive derivation and substitution (the paper's Section III-A).

Algorithm
---------
1. Prolong the MSO's equations as its differentiation plan says
   (``D^k e`` for every planned ``k``): ``M + 1`` polynomial equations in
   ``M`` unknown jets for an MSO.
2. Match unknown jets to equations (a maximum matching that prefers
   equations *linear* in their unknown) and order the pairs causally
   (strongly connected components of the "uses the unknown solved by" graph,
   in topological order): the causal rank of each (equation, unknown).
3. Eliminate one unknown jet ``x`` at a time with a pivot ``p``, from every
   other equation ``q`` that contains it: ``q <- res_x(q, p)``. Pivots are
   chosen greedily: first one linear in ``x`` with a leading coefficient
   free of jets (plain substitution), then any linear one, then a
   non-linear one (lowest degree); ties by the cost of the step (the
   monomial products of its resultants), then causal rank, then fewest
   equations touched. When ``p = a*x + b`` is linear in ``x`` the resultant
   *is* substitution of ``x = -b/a`` followed by clearing the denominator
   (``res_x(q, p) = ± a^deg q * q(-b/a)``). When ``x`` enters only
   non-linearly (``w1`` through the squared contact law) the resultant
   eliminates it without choosing a root: it is the product of ``q`` over all
   roots of ``p``, so the relation holds on every branch of the state space.
   ``sympy.solve`` is never used to pick a branch.
4. After every step the content of the new equation over the parameters
   and constants is divided out
   (:func:`~.factors.without_coefficient_content`), and so are powers of
   single jets that do not vanish on sampled trajectories
   (:meth:`Pruner.monomial_part`); after a step that was not a plain
   substitution, every factor of the new equation that does not vanish on
   sampled trajectories (or is free of jets) is dropped as well
   (:class:`Pruner`). These keep later resultants small.
5. What is left of the residual equation is free of unknowns; its essential
   factor (:mod:`.factors`) in canonical form is the ARR.

Exact arithmetic runs on FLINT's ``fmpz_mpoly`` (:mod:`rpinn.elimination.ring`); the clock
is polled between resultants, whose sizes are checked against the
expression budget.

References
----------
.. [1] M. Staroswiecki, G. Comtet-Varga, "Analytical redundancy relations for
   fault detection and isolation in algebraic dynamic systems", Automatica
   37 (2001) 687–699 — elimination by successive derivation.
.. [2] The R-PINN paper (seed), Section III-A, Steps I–II, eqs. (2)–(8).
"""
from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import sympy as sp

from ..arr import EliminationError
from ..budget import Budget, Clock, bounded
from ..canonical import canonical_of
from ..ring import Ring, free_of, primitive
from ..sampling import rational_arguments, sample_points, vanishing_at
from .base import EliminationMethod, EliminationProblem, register
from .factors import essential_part, without_coefficient_content
from .system import prolonged_system, sort_relations

__all__ = ["Derivation", "DerivationOptions", "Pruner", "causal_matching"]


def causal_matching(ring: Ring, polys: list, unknowns: list[sp.Symbol], where: str) -> list[tuple[int, sp.Symbol]]:
    """``[(equation index, unknown jet)]`` in causal (solve) order.

    A maximum matching covering every unknown jet, with linear occurrences
    preferred (weight 10 against 1), then the strongly connected components of
    the dependency graph in topological order.
    """
    G = nx.Graph()
    eq_nodes = [("e", i) for i in range(len(polys))]
    G.add_nodes_from(eq_nodes)
    G.add_nodes_from(("x", u.name) for u in unknowns)
    for i, p in enumerate(polys):
        for u in unknowns:
            d = ring.degree(p, u)
            if d > 0:
                G.add_edge(("e", i), ("x", u.name), weight=10 if d == 1 else 1)
    matching = nx.max_weight_matching(G, maxcardinality=True)
    by_unknown = {}
    for a, b in matching:
        e, x = (a, b) if a[0] == "e" else (b, a)
        by_unknown[x[1]] = e[1]
    missing = [u.name for u in unknowns if u.name not in by_unknown]
    if missing:
        raise EliminationError(f"the prolonged equations cannot determine {', '.join(missing)}",
                               where=where, fix="the differentiation plan is not structurally solvable; "
                               "check the MSO and its plan")
    sym = {u.name: u for u in unknowns}
    eq_of = {by_unknown[u.name]: u for u in unknowns}
    D = nx.DiGraph()
    D.add_nodes_from(sorted(eq_of))
    for i, u in sorted(eq_of.items()):
        for j, v in sorted(eq_of.items()):
            if i != j and ring.degree(polys[i], v) > 0:
                D.add_edge(j, i)  # equation i uses the unknown solved by j
    C = nx.condensation(D)
    order = []
    for c in nx.lexicographical_topological_sort(C, key=lambda c: min(C.nodes[c]["members"])):
        for i in sorted(C.nodes[c]["members"]):
            order.append((i, sym[eq_of[i].name]))
    return order


class Pruner:
    """Drop spurious factors from an intermediate eliminant.

    A resultant by a pivot whose leading coefficient depends on jets (or that
    is non-linear in the unknown) can introduce factors that are non-zero on
    the model's trajectories. Such a factor is dropped when it does not vanish
    at any of three sampled trajectory points (exact rational arithmetic on
    FLINT); factors free of jets (constants, parameters) are always dropped.
    Keeps later resultants small: on the friction drive the final eliminant of
    MSO2 has 315 terms instead of 9952. Without exact samples (a
    model the sampler cannot handle) only the jet-free factors are dropped.
    """

    LIMIT = 4000  # longer eliminants are left unfactored

    def __init__(self, ring: Ring, model, system, jet_idx: set[int], clock: Clock):
        self.ring, self.model, self.system, self.jet_idx, self.clock = ring, model, system, jet_idx, clock
        self._points = None

    def points(self):
        """``(qctx, args)`` of three exact sample points (:mod:`rpinn.elimination.sampling`), or ``(None, [])``."""
        if self._points is None:
            pts = sample_points(self.model, self.system.unknown_jets + self.system.known_jets, (11, 22, 33))
            exact = rational_arguments(self.ring, pts) if pts else None
            self._points = exact if exact is not None else (None, [])
        return self._points

    def monomial_part(self, q):
        """``q`` without the powers of single jets that divide it and are non-zero at every sample point.

        Cheap at any size (FLINT's monomial content): two eliminants that share
        such a factor (``x5^2`` on the CRN's MSO2) have an identically zero
        resultant.
        """
        if q.is_zero():
            return q
        mono = q.term_content().degrees()
        jets = [i for i in sorted(self.jet_idx) if int(mono[i])]
        if not jets:
            return q
        qctx, pts = self.points()
        if not pts:
            return q
        e = [0] * self.ring.nvars
        for i in jets:
            if not any(vanishing_at(self.ring.gen(self.ring.symbols[i]), qctx, pts)):
                e[i] = int(mono[i])
        return q / self.ring.ctx.from_dict({tuple(e): 1}) if any(e) else q

    def __call__(self, q):
        q = self.monomial_part(q)
        if len(q) > self.LIMIT or q.is_zero():
            return q
        self.clock.check("factorisation")
        _c, facs = q.factor()
        facs = [f for f, _e in facs if not free_of(self.ring, f, self.jet_idx)]
        if len(facs) <= 1:
            return primitive(facs[0]) if facs else q
        qctx, pts = self.points()
        if pts:
            vanishing = [f for f in facs if any(vanishing_at(f, qctx, pts))]
            facs = vanishing or facs
        out = facs[0]
        for f in facs[1:]:
            out *= f
        return primitive(out)


@dataclass(frozen=True)
class DerivationOptions:
    """Options of :class:`Derivation` (none yet: the algorithm is fixed)."""


@register
class Derivation(EliminationMethod):
    """Successive derivation and substitution; resultants where an unknown enters non-linearly."""

    name = "derivation"
    whole_model = False
    Options = DerivationOptions

    @staticmethod
    def _choose(ring: Ring, polys: list, alive: set[int], todo: list, rank: dict, jet_idx: set[int]):
        """Next unknown jet and its pivot equation.

        Preference: a pivot linear in the unknown with a leading coefficient free
        of jets (plain substitution, no spurious factor); then any linear pivot;
        only then a non-linear one (lowest degree). Ties: the smallest cost of
        the step, ``sum over q of len(p)**deg_x(q) * len(q)**deg_x(p)`` (the
        products the Sylvester expansions of its resultants form: a step that
        raises the degree of the others in the unknowns left comes out dear),
        then the causal order of the matching, then the fewest equations
        touched, then the shortest pivot. On HIV's MSO3 the cost picks ``x``
        before ``v`` (both linear in a 7-term pivot): the last resultant has
        39 904 terms instead of 73 063 (the relation has 7814).
        """
        best, best_key = (todo[0], None), None
        for x in todo:
            occ = [j for j in sorted(alive) if ring.degree(polys[j], x) > 0]
            if not occ:
                return x, None
            degs = {j: ring.degree(polys[j], x) for j in occ}
            for j in occ:
                d = degs[j]
                if d == 1:
                    lc = ring.coefficient_in(polys[j], x, 1)
                    klass = 0 if free_of(ring, lc, jet_idx) else 1
                else:
                    klass = 2
                cost = sum(len(polys[j]) ** degs[i] * len(polys[i]) ** d for i in occ if i != j)
                key = (klass, d, cost, rank.get((j, x.name), len(rank)), len(occ), len(polys[j]), j, x.name)
                if best_key is None or key < best_key:
                    best, best_key = (x, j), key
        return best

    def eliminate(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[sp.Expr]:
        clock = Clock(budget, f"{self.name} on {problem.name}")
        model = problem.model
        system = prolonged_system(problem, clock)
        where = f"{self.name} on {problem.name}"
        ring = Ring(system.unknown_jets + system.known_jets + system.coefficients)
        polys = [primitive(ring.from_sympy(p)) for p in system.polys]
        unknowns = list(system.unknown_jets)
        unknown_idx = {ring.index[u] for u in unknowns}
        signal_idx = {ring.index[s] for s in system.known_jets}
        alive = set(range(len(polys)))
        rank = {(i, x.name): r for r, (i, x) in enumerate(causal_matching(ring, polys, unknowns, where))}
        todo = list(unknowns)
        pruner = Pruner(ring, model, system, unknown_idx | signal_idx, clock)
        while todo:
            clock.check("elimination")
            x, pivot = self._choose(ring, polys, alive, todo, rank, unknown_idx | signal_idx)
            todo.remove(x)
            if pivot is None:  # x occurs nowhere any more
                continue
            p = polys[pivot]
            alive.discard(pivot)
            dp = ring.degree(p, x)
            plain = dp == 1 and free_of(ring, ring.coefficient_in(p, x, 1), unknown_idx | signal_idx)
            for j in sorted(alive):
                dq = ring.degree(polys[j], x)
                if dq > 0:
                    clock.check(f"elimination of {x.name}")
                    # a FLINT resultant cannot be interrupted: one whose Sylvester expansion
                    # (products before merging) is large runs in a child process under the clock
                    estimate = len(p) ** dq * len(polys[j]) ** dp
                    if estimate > budget.max_terms:
                        qj, var = polys[j], ring.name(x)
                        q = primitive(bounded(lambda: [qj.resultant(p, var)], clock, f"elimination of {x.name}",
                                              ring.ctx)[0])
                    else:
                        q = primitive(polys[j].resultant(p, ring.name(x)))
                    clock.check_size(len(q), f"elimination of {x.name}")
                    q = without_coefficient_content(ring, q, unknown_idx | signal_idx)
                    polys[j] = pruner.monomial_part(q) if plain else pruner(q)
        out = []
        for j in sorted(alive):
            q = polys[j]
            if q.is_zero():
                continue
            if not free_of(ring, q, unknown_idx):
                raise EliminationError("an unknown survived elimination", where=where,
                                       fix="this is a bug in rpinn; please report it")
            clock.check("factorisation")
            rel = essential_part(ring, q, signal_idx, model, where, clock)
            out.append(canonical_of(ring, rel, model.signals))
        if not out:
            raise EliminationError("no relation left after elimination (the equations are dependent)",
                                   where=where, fix="check the MSO; try --method groebner")
        return sort_relations(out, model)
