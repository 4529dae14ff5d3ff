"""The Ritt–Wu loop: a characteristic set of a finite system of differential polynomials.

Start from an empty chain and a queue holding the system. Repeatedly take the
lowest-ranked polynomial of the queue and reduce it by the chain
(:func:`~.reduction.reduce`). A zero remainder is dropped; a non-zero one is
reduced with respect to the chain, so adding it keeps the chain autoreduced
once the chain elements that are not reduced with respect to it are sent back
to the queue. The rank of the chain decreases at each insertion, so the loop
ends (Ritt's well-ordering of autoreduced sets). A final pass reduces every
input polynomial by the final chain and feeds non-zero remainders back, so on
return every input reduces to zero (Wu's characteristic-set property).

Every remainder is ``H f - Σ q θA`` with ``f`` and the chain in the
differential ideal ``[F]``, hence every chain element lies in ``[F]`` itself:
elements free of unknowns are genuine consequences of the system (they hold
on every solution), and under an elimination ranking they are its
input–output equations.

References
----------
J. F. Ritt, *Differential Algebra*, AMS, 1950, ch. I, §§9–13 (basic sets,
characteristic sets). Wu Wen-tsün, "Basic principles of mechanical theorem
proving in elementary geometries", J. Automated Reasoning 2 (1986) 221–252
(the characteristic-set loop). L. Denis-Vidal, G. Joly-Blanchard, C. Noiret,
"Some effective approaches to check the identifiability of uncontrolled
nonlinear systems", Math. Comput. Simul. 57 (2001) 35–44 (io-equations from
characteristic sets).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .ranking import Ranking
from .reduction import ChainElement, is_reduced, make_element, reduce
from ...ring import JetRing
from ..factors import signal_factors


#: remainders larger than this (terms) are not factored (FLINT factoring cannot be interrupted);
#: they enter the chain as they are, which is sound but may keep spurious factors
FACTOR_LIMIT = 20_000


class Inconsistent(Exception):
    """The system reduces to a non-zero element of the coefficient field (no generic solution)."""

    def __init__(self, poly):
        super().__init__(str(poly))
        self.poly = poly


@dataclass
class Hooks:
    """Budget hooks: ``tick(stage)`` (time), ``size(poly, stage)`` (terms), ``order(j)``,
    ``work(n)`` (a pseudo-division step about to form ``n`` monomial products)."""

    tick: Callable[[str], None] = lambda stage: None
    size: Callable[[object, str], None] = lambda poly, stage: None
    order: Callable[[int], None] = lambda j: None
    work: Callable[[int], None] = lambda n: None


def characteristic_set(ring: JetRing, ranking: Ranking, system: list, hooks: Hooks | None = None,
                       *, factor: bool = True) -> list[ChainElement]:
    """A characteristic set (ascending by rank) of ``system`` under ``ranking``.

    With ``factor`` (default), every remainder is factored before it enters
    the chain: repeated factors are kept once, factors free of jets dropped,
    and an irreducible factor that divides the reduced form of an initial or
    separant met so far is dropped too (the chain describes the general
    component, where initials and separants do not vanish, i.e. the ideal
    ``[F] : H^∞``). When several other factors remain their product is kept.

    Raises
    ------
    Inconsistent
        When a remainder is a non-zero polynomial free of jets.
    """
    hooks = hooks or Hooks()

    def normalise(p):
        return ring.primitive(p)

    def check(p):
        hooks.size(p, "differential reduction")
        hooks.tick("differential reduction")

    def red(p, chain):
        return reduce(ring, ranking, p, chain, normalise=normalise, check=check, order_check=hooks.order,
                      guard=hooks.work)

    nonzero: list = []   # initials and separants that involve jets (assumed non-zero)

    def essential(r, chain):
        if not factor or len(r) > FACTOR_LIMIT:
            return ring.primitive(r, full=True)
        return essential_factor(ring, r, lambda: nonzero_factors(ring, [red(h, chain) for h in nonzero]))

    originals = [ring.primitive(p) for p in system if not p.is_zero()]
    queue = list(originals)
    chain: list[ChainElement] = []
    while True:
        while queue:
            hooks.tick("characteristic set")
            queue.sort(key=ranking.rank)
            q = queue.pop(0)
            r = red(q, chain)
            if r.is_zero():
                continue
            if ring.jets_free(r):
                raise Inconsistent(r)
            r = essential(r, chain)
            element = make_element(ring, ranking, r)
            for h in (element.initial, element.separant):
                if not ring.jets_free(h):
                    nonzero.append(h)
            keep, back = [], []
            for e in chain:
                (keep if is_reduced(ring, e.poly, element) else back).append(e)
            chain = sorted(keep + [element], key=lambda e: ranking.key(e.leader))
            queue.extend(e.poly for e in back)
        # Wu's property: every input reduces to zero by the final chain
        pending = [r for r in (red(p, chain) for p in originals) if not r.is_zero()]
        if not pending:
            return chain
        queue.extend(pending)  # each one lowers the chain's rank again: still terminates


def nonzero_factors(ring: JetRing, polys) -> set[str]:
    """Printed irreducible factors, involving jets, of ``polys`` (reduced initials and separants)."""
    jets = set(range(ring.n_jets))
    out: set[str] = set()
    for p in polys:
        if p.is_zero() or ring.jets_free(p):
            continue
        out.update(str(f) for f in signal_factors(ring, p.factor()[1], jets))
    return out


def essential_factor(ring: JetRing, r, nonzero: Callable[[], set[str]]):
    """Square-free part of ``r`` without jet-free factors and without factors known to be non-zero.

    The factors involving jets are those of
    :func:`rpinn.elimination.methods.factors.signal_factors` (the same
    "essential part" rule as the other methods); ``nonzero()`` (called only
    when ``r`` has several distinct factors) returns the irreducible factors,
    as strings of primitive polynomials, of the reduced initials and
    separants.
    """
    distinct = signal_factors(ring, r.factor()[1], set(range(ring.n_jets)))
    if not distinct:
        return ring.primitive(r)
    if len(distinct) > 1:
        nz = nonzero()
        distinct = [f for f in distinct if str(f) not in nz] or distinct
    out = distinct[0]
    for f in distinct[1:]:
        out = out * f
    return ring.primitive(out)
