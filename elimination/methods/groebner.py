"""Gröbner-basis elimination: every jet an algebraic indeterminate.

Algorithm
---------
1. Prolong the MSO's equations as planned (or, for a whole model, every
   equation uniformly to order ``k = 0, 1, …`` until the first order whose
   basis has elements free of unknowns; the completed basis's unknown-free
   elements are returned — for a model
   with several outputs that may be fewer than one io-equation per output,
   and the next uniform order is usually far too expensive: use ``ritt``
   for the complete set).
2. Order the indeterminates lex with the unknown jets highest (higher
   derivatives first), then the known signal jets, then the parameters and
   constants (``coefficients="variables"``, the default: parameters are the
   lowest variables, so the computation stays in ``Z[…]`` on FLINT), or with
   parameters and constants in the coefficient field ``QQ(λ, c)``
   (``coefficients="field"``, sympy's ``groebner``; slower, see
   ``bench/groebner_domain.py``).
3. Where a leading coefficient (initial) of an input polynomial depends on
   jets, saturate by it (Rabinowitsch: add ``z·h − 1``), so that components
   on which an initial vanishes do not pollute the elimination ideal.
4. Buchberger's algorithm with the Gebauer–Möller pair criteria and the
   normal selection strategy (smallest lcm degree first), written here in
   Python around FLINT's S-polynomial and reduction (C) so that the clock is
   polled between pairs; the basis is then inter-reduced.
5. By the elimination theorem, the basis elements free of unknown jets
   generate the elimination ideal; their essential factors
   (:mod:`.factors`), canonical, are the relations (smallest first).

References
----------
.. [1] B. Buchberger (1965); T. Becker, V. Weispfenning, *Gröbner Bases*,
   Springer 1993, §5.5 (algorithm GRÖBNERNEW2, procedure UPDATE).
.. [2] D. Cox, J. Little, D. O'Shea, *Ideals, Varieties, and Algorithms*,
   Ch. 3 §1 (elimination theorem) and §2 (saturation).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import ClassVar

import flint
import sympy as sp

from ..arr import EliminationError
from ..budget import Budget, Clock, budget_exceeded, time_limit
from ..canonical import canonical_of
from ..jets import split
from ..ring import Ring, free_of, primitive
from .base import EliminationMethod, EliminationProblem, register
from .factors import essential_part
from .system import ProlongedSystem, prolonged_system, sort_relations, uniform_system

__all__ = ["Groebner", "GroebnerOptions", "buchberger", "leader"]

#: the fix when a degree overflows the packed monomials
TOO_DEEP = "this model is out of reach of the groebner method; try ritt"


def _lcm(a: tuple, b: tuple) -> tuple:
    return tuple(map(max, a, b))


def _disjoint(a: tuple, b: tuple) -> bool:
    return not any(map(min, a, b))


_W = 20                      # bits per exponent field in a packed monomial (top bit: guard)


def _pack(a: tuple) -> int:
    """Monomial as one int, fields of ``_W`` bits: ``a | b`` iff ``(pack(b) - pack(a)) & guard == 0``."""
    out = 0
    for i, e in enumerate(a):
        out |= e << (_W * i)
    return out


def _guard(n: int) -> int:
    return sum(1 << (_W * i + _W - 1) for i in range(n))


def buchberger(ring: Ring, polys: list, clock: Clock, budget: Budget, where: str,
               stop=None) -> list:
    """Gröbner basis of ``polys`` in ``ring``'s lex order (Becker–Weispfenning GRÖBNERNEW2).

    Pairs are selected by the normal strategy (smallest total degree of the
    lcm, then lex). ``stop(h)``: optional early exit, called with each new
    basis element; without it the basis is completed and inter-reduced
    (reduced Gröbner basis).
    """
    store: list = []   # every polynomial ever added
    lm: list[tuple] = []
    lmp: list[int] = []   # packed leading monomials
    active: list[int] = []
    pairs: dict[tuple[int, int], int] = {}   # (i, j) -> packed lcm of leading monomials
    heap: list = []
    guard = _guard(ring.nvars)
    if any(int(e) >= 1 << (_W - 1) for q in polys if not q.is_zero() for e in q.degrees()):
        raise budget_exceeded("a degree is too large for the Gröbner basis", where=where, fix=TOO_DEEP)

    def update(t: int):
        nonlocal active, pairs
        h, hp = lm[t], lmp[t]
        lcm_h = {g: _pack(_lcm(h, lm[g])) for g in active}
        C = list(active)
        D = []
        for k, g1 in enumerate(C):
            l1 = lcm_h[g1]
            if _disjoint(h, lm[g1]) or not (any((l1 - lcm_h[g2]) & guard == 0 for g2 in C[k + 1:])
                                           or any((l1 - lcm_h[g2]) & guard == 0 for g2 in D)):
                D.append(g1)
        E = {(g, t): lcm_h[g] for g in D if not _disjoint(h, lm[g])}
        keep = {}
        for (g1, g2), l12 in pairs.items():
            if (l12 - hp) & guard or lcm_h.get(g1, _pack(_lcm(lm[g1], h))) == l12 \
                    or lcm_h.get(g2, _pack(_lcm(lm[g2], h))) == l12:
                keep[(g1, g2)] = l12
        keep.update(E)
        pairs = keep
        for (g, _t), l in E.items():
            full = _lcm(h, lm[g])
            heapq.heappush(heap, (sum(full), full, (g, t)))
        active = [g for g in active if (lmp[g] - hp) & guard] + [t]

    def add(p):
        store.append(p)
        lm.append(ring.leading_monomial(p))
        lmp.append(_pack(lm[-1]))
        if max(lm[-1]) >= 1 << (_W - 1):
            raise budget_exceeded("a degree is too large for the Gröbner basis", where=where, fix=TOO_DEEP)
        update(len(store) - 1)

    for p in sorted((primitive(q) for q in polys if not q.is_zero()), key=lambda q: (ring.leading_monomial(q), len(q))):
        r = p.reduction_primitive_part(flint.fmpz_mpoly_vec([store[g] for g in active], ring.ctx)) if active else p
        if not r.is_zero():
            add(primitive(r))
            if stop is not None and stop(store[-1]):
                pairs = {}
                break
    while pairs:
        clock.check("Gröbner basis")
        _d, _l, (i, j) = heapq.heappop(heap)
        if (i, j) not in pairs:
            continue
        del pairs[(i, j)]
        s = store[i].spoly(store[j])
        if s.is_zero():
            continue
        h = s.reduction_primitive_part(flint.fmpz_mpoly_vec([store[g] for g in active], ring.ctx))
        if h.is_zero():
            continue
        h = primitive(h)
        if len(h) > budget.max_terms:
            raise budget_exceeded("terms", budget.max_terms, found=len(h), where=where, detail=" in the Gröbner basis")
        add(h)
        if stop is not None and stop(h):
            break
    basis = flint.fmpz_mpoly_vec([store[g] for g in active], ring.ctx)
    clock.check("Gröbner basis")
    if stop is None:
        basis = basis.autoreduction(groebner=True)
    return [primitive(basis[k]) for k in range(len(basis))]


def _order_unknowns(unknowns: tuple[sp.Symbol, ...]) -> list[sp.Symbol]:
    """Unknown jets, highest derivatives first (then by name)."""
    return sorted(unknowns, key=lambda s: (-split(s)[1], split(s)[0]))


def _order_known(known: tuple[sp.Symbol, ...], model) -> list[sp.Symbol]:
    """Known jets in the orderly ranking: higher derivatives first, then outputs (declared order) above inputs."""
    rank = {n: i for i, n in enumerate(model.known_signals)}
    return sorted(known, key=lambda s: (-split(s)[1], rank[split(s)[0]]))


def leader(expr: sp.Expr, model) -> sp.Symbol:
    """Highest known jet of a relation in the orderly ranking of :func:`_order_known`."""
    jets = [s for s in expr.free_symbols if s.name not in model.parameters and s.name not in model.constants]
    return _order_known(tuple(jets), model)[0]


@dataclass(frozen=True)
class GroebnerOptions:
    """Options of :class:`Groebner`.

    Parameters
    ----------
    coefficients : {"variables", "field"}
        Parameters and constants as the lowest lex variables (FLINT, default)
        or in the coefficient field ``QQ(params, constants)`` (sympy).
    saturate : bool
        Saturate by the jet-dependent initials of the input polynomials.
    complete : bool
        Complete and inter-reduce the basis before reading off the
        unknown-free elements. By default Buchberger stops at the first basis
        element free of unknowns: it lies in the elimination ideal, so it is a
        multiple of the MSO's relation, which :mod:`.factors` extracts
        (2–17x faster on the friction drive MSOs, same relation).
    """

    coefficients: str = "variables"
    saturate: bool = True
    complete: bool = False

    def __post_init__(self):
        if self.coefficients not in ("variables", "field"):
            raise ValueError("coefficients must be 'variables' or 'field'")
        for flag in ("saturate", "complete"):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f"groebner option {flag} must be true or false, got {getattr(self, flag)!r}")


@register
class Groebner(EliminationMethod):
    """Lex Gröbner basis of the prolonged system; unknown-free basis elements are the ARRs.

    Options: :class:`GroebnerOptions` (``coefficients``, ``saturate``, ``complete``).
    """

    name = "groebner"
    whole_model: ClassVar[bool] = True
    Options = GroebnerOptions

    # -- one prolonged system -> relations --------------------------------
    def _relations(self, system: ProlongedSystem, problem: EliminationProblem, clock: Clock,
                   budget: Budget, where: str, complete: bool | None = None) -> list[sp.Expr]:
        complete = self.complete if complete is None else complete
        model = problem.model
        unknowns = _order_unknowns(system.unknown_jets)
        if self.coefficients == "field":
            return self._relations_sympy(system, unknowns, problem, clock, where)
        z = sp.Dummy("z")
        ring = Ring([z] + unknowns + _order_known(system.known_jets, model) + list(system.coefficients))
        polys = [primitive(ring.from_sympy(p)) for p in system.polys]
        unknown_idx = {ring.index[u] for u in unknowns} | {0}
        signal_idx = {ring.index[s] for s in system.known_jets}
        coeff_idx = {ring.index[c] for c in system.coefficients}
        if self.saturate:
            h = ring.one()
            for p in polys:
                lead = min(ring.support(p))
                init = ring.coefficient_in(p, ring.symbols[lead], ring.degree(p, ring.symbols[lead]))
                if not free_of(ring, init, set(range(ring.nvars)) - coeff_idx):
                    for f, _e in init.factor()[1]:
                        if not free_of(ring, f, set(range(ring.nvars)) - coeff_idx):
                            h *= f
            if not h.is_constant():
                polys.append(ring.gen(z) * h - 1)
        def found(h):
            return free_of(ring, h, unknown_idx) and bool(ring.support(h) & signal_idx)

        basis = buchberger(ring, polys, clock, budget, where, stop=None if complete else found)
        out = []
        for g in basis:
            if free_of(ring, g, unknown_idx) and ring.support(g) & signal_idx:
                clock.check("factorisation")
                rel = essential_part(ring, g, signal_idx, model, where, clock)
                out.append(canonical_of(ring, rel, model.signals))
        return sort_relations(out, model)

    def _relations_sympy(self, system, unknowns, problem, clock, where):
        model = problem.model
        gens = unknowns + _order_known(system.known_jets, model)
        domain = sp.QQ.frac_field(*system.coefficients) if system.coefficients else sp.QQ
        with time_limit(clock, "Gröbner basis (sympy)"):
            G = sp.groebner(list(system.polys), *gens, order="lex", domain=domain)
        known = set(system.known_jets)
        out = []
        for g in G.exprs:
            fs = g.free_symbols
            if fs & known and not fs & set(unknowns):
                num = sp.numer(sp.together(g))
                ring = Ring(list(system.known_jets) + list(system.coefficients))
                rel = essential_part(ring, ring.from_sympy(num), {ring.index[s] for s in system.known_jets},
                                     model, where, clock)
                out.append(canonical_of(ring, rel, model.signals))
        return sort_relations(out, model)

    def eliminate(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[sp.Expr]:
        where = f"{self.name} on {problem.name}"
        clock = Clock(budget, where)
        if problem.plan is not None:
            out = self._relations(prolonged_system(problem, clock), problem, clock, budget, where)
            if not out:
                raise EliminationError("the Gröbner basis has no element free of unknowns", where=where,
                                       fix="the MSO's plan does not eliminate every unknown; check it")
            return out
        # whole model: prolong uniformly until an unknown-free basis element appears
        for k in range(budget.max_order + 1):
            # complete basis: every unknown-free element of the first productive order (cheap at
            # that order, and it may hold one io-equation per output, e.g. dc_motor)
            out = self._relations(uniform_system(problem, k, clock), problem, clock, budget, where, complete=True)
            if out:
                return out
        raise budget_exceeded("order", where=where, detail=f": no relation up to order {budget.max_order}")
