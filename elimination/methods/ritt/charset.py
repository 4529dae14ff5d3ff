"""Characteristic sets with splitting: a Rosenfeld–Gröbner-style decomposition, and its generic component.

A *branch* is ``(queue, chain, nonzero)``: equations still to process, an
autoreduced chain, and inequations (polynomials assumed non-zero on the
branch). Start from one branch holding the system; its inequations are the
initials and separants of the input equations (the model's own
non-degeneracy: a coefficient of ``x'`` or a denominator such as ``N`` in
``N S' = -beta S I``); for each of them a zero branch holds it as an
equation instead. Then, in a branch, repeatedly take the lowest-ranked
polynomial of the queue and reduce it by the chain
(:func:`~.reduction.reduce`; the multipliers are the chain's initials and
separants, non-zero on the branch):

- remainder zero: dropped;
- remainder free of jets (a non-zero polynomial in the parameters): the
  branch is inconsistent and is dropped;
- otherwise the remainder is factored (FLINT). Repeated factors count once,
  factors free of jets (products of parameters) and factors of the
  inequations are dropped (non-zero on the branch). If nothing is left the
  branch is inconsistent. If several factors ``f1, …, fk`` are left, the
  branch **splits** into ``k`` branches, the ``i``-th adding ``fi = 0`` and
  ``f1, …, f(i-1) != 0``;
- the single factor ``f`` joins the chain (chain elements not reduced with
  respect to it go back to the queue) once its initial and separant, reduced
  by the chain, are known to be non-zero. If one may vanish, the branch
  **splits on it**: the branch goes on with it as an inequation, and a
  *zero branch* receives it as an equation (with ``f`` put back in the
  queue).

When the queue of a branch is empty, every input equation is reduced by the
chain and non-zero remainders go back to the queue (Wu's property). A
finished branch is kept when every inequation, reduced by the chain, is
non-zero (a necessary condition of regularity); it is dropped otherwise (its
chain would describe the empty set).

Zero branches describe the solutions on which an initial or separant
vanishes: they are explored only when no branch without such an assumption
succeeds (the solutions of a model live, generically, where its initials and
separants do not vanish — the same choice as DifferentialAlgebra's
``singsol='none'``). Every branch is bounded by the budget hooks; the number
of branches by :data:`MAX_BRANCHES`.

The *generic component* among the kept branches is the one of largest
differential dimension (number of signals that lead no chain element), then
largest order (sum of the leaders' derivative orders): a branch added by a
factor that is zero only on a special family of solutions (e.g. ``S = 0`` in
an epidemic model) describes a subset of the general solution, of lower
order. Ties are left to the caller (:func:`decompose` returns every kept
branch, best first).

Every remainder is ``H f - Σ q θA`` with ``H`` a product of initials and
separants: chain elements lie in ``[F] : H^∞``, so on the generic component
(where ``H`` does not vanish) the elements free of unknowns hold on every
trajectory, and under an elimination ranking they are its input–output
equations.

References
----------
J. F. Ritt, *Differential Algebra*, AMS, 1950, ch. I, §§9–13 (characteristic
sets), ch. II (components). F. Boulier, D. Lazard, F. Ollivier, M. Petitot,
"Computing representations for radicals of finitely generated differential
ideals", AAECC 20 (2009) 73–121 (Rosenfeld–Gröbner: splitting on initials
and separants, regular chains). E. Hubert, "Factorization-free decomposition
algorithms in differential algebra", J. Symb. Comput. 29 (2000) 641–662.
Wu Wen-tsün, "Basic principles of mechanical theorem proving in elementary
geometries", J. Automated Reasoning 2 (1986) 221–252.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .ranking import Ranking
from .reduction import ChainElement, is_reduced, make_element, reduce
from ...ring import JetRing
from ..factors import signal_factors


#: remainders larger than this (terms) are not factored (FLINT factoring cannot be interrupted);
#: they enter the chain as they are (square-free part only is not computed either), which is sound
#: but may keep spurious factors
FACTOR_LIMIT = 20_000

#: most branches one decomposition may open (each is bounded by the budget hooks)
MAX_BRANCHES = 64


class Inconsistent(Exception):
    """The system reduces to a non-zero element of the coefficient field (no generic solution)."""

    def __init__(self, poly):
        super().__init__(str(poly))
        self.poly = poly


@dataclass
class Hooks:
    """Budget hooks: ``tick(stage)`` (time), ``size(poly, stage)`` (terms), ``order(j)``,
    ``work(n)`` (a pseudo-division step about to form ``n`` monomial products), ``branches(n)``
    (a decomposition is about to hold ``n`` branches)."""

    tick: Callable[[str], None] = lambda stage: None
    size: Callable[[object, str], None] = lambda poly, stage: None
    order: Callable[[int], None] = lambda j: None
    work: Callable[[int], None] = lambda n: None
    branches: Callable[[int], None] = lambda n: None


@dataclass
class Branch:
    """One branch of the decomposition: the chain (ascending by rank) and its inequations."""

    chain: list[ChainElement]
    nonzero: list            # polynomials assumed non-zero on the branch (primitive, involving jets)
    queue: list = field(default_factory=list)
    zero_split: int = 0      # how many "initial/separant = 0" assumptions made this branch

    def dimension(self, ring: JetRing) -> int:
        return len(ring.signals) - len({e.name for e in self.chain})

    def order(self) -> int:
        return sum(e.order for e in self.chain)

    def key(self, ring: JetRing) -> tuple[int, int]:
        """Larger is more generic: (differential dimension, order)."""
        return (self.dimension(ring), self.order())


def characteristic_set(ring: JetRing, ranking: Ranking, system: list, hooks: Hooks | None = None,
                       *, factor: bool = True) -> list[ChainElement]:
    """The chain (ascending by rank) of the generic component of ``system`` (see module docstring).

    With ``factor=False`` no splitting is done (one branch, remainders enter
    the chain as they are, only their content removed): every element then
    lies in the differential ideal ``[F]`` itself.

    Raises
    ------
    Inconsistent
        When every branch is inconsistent (the first remainder free of jets that was met).
    """
    return decompose(ring, ranking, system, hooks, factor=factor)[0].chain


def decompose(ring: JetRing, ranking: Ranking, system: list, hooks: Hooks | None = None,
              *, factor: bool = True) -> list[Branch]:
    """The kept branches, most generic first (largest ``(dimension, order)``; ties in discovery order).

    Branches without a zero assumption are explored first (depth first); the
    zero branches only when none of those is kept, and so on by the number
    of zero assumptions.
    """
    hooks = hooks or Hooks()
    originals = [ring.primitive(p) for p in system if not p.is_zero()]
    nonzero0: list = []
    if factor:
        for p in originals:
            e = make_element(ring, ranking, p) if not ring.jets_free(p) else None
            if e is not None:
                for h in (e.initial, e.separant):
                    _add_nonzero(ring, nonzero0, h)
    levels: dict[int, list[Branch]] = {0: [Branch([], nonzero0, list(originals))]}
    # the input equations' initials and separants may vanish too: those branches come after
    for i, h in enumerate(nonzero0):
        levels.setdefault(1, []).append(Branch([], list(nonzero0[:i]), list(originals) + [h], 1))
    opened = len(nonzero0) + 1
    first_inconsistency = None
    kept: list[Branch] = []
    level = 0
    while level in levels:
        stack = levels.pop(level)
        stack.reverse()  # pop() takes them in discovery order
        while stack:
            hooks.tick("characteristic set")
            b = stack.pop()
            try:
                children = _run(ring, ranking, b, originals, hooks, factor)
            except Inconsistent as exc:
                first_inconsistency = first_inconsistency or exc
                continue
            if children is None:   # finished
                if _regular(ring, ranking, b, hooks):
                    kept.append(b)
                continue
            same, zero = children
            opened += len(same) + len(zero)
            hooks.branches(opened)
            if opened > MAX_BRANCHES:
                raise BranchLimit(opened)
            stack.extend(reversed(same))   # the first child next
            for z in zero:
                levels.setdefault(z.zero_split, []).append(z)
        if kept:
            break
        level = min(levels, default=level + 1)
    if not kept:
        raise first_inconsistency or Inconsistent(ring.one())
    order = sorted(range(len(kept)), key=lambda i: (tuple(-k for k in kept[i].key(ring)), i))
    return [kept[i] for i in order]


class BranchLimit(Exception):
    """More than :data:`MAX_BRANCHES` branches were needed (internal; the method raises the budget error)."""

    def __init__(self, n: int):
        super().__init__(f"{n} branches")
        self.n = n


def _add_nonzero(ring: JetRing, nonzero: list, h) -> None:
    """Add the irreducible factors of ``h`` that involve jets to ``nonzero`` (no duplicates)."""
    if h.is_zero() or ring.jets_free(h):
        return
    have = {str(f) for f in nonzero}
    facs = _factors(ring, h)
    for f in facs:
        if str(f) not in have:
            nonzero.append(f)
            have.add(str(f))


def _factors(ring: JetRing, p) -> list:
    """Distinct primitive irreducible factors of ``p`` that involve jets (``[p]`` itself when too large)."""
    if len(p) > FACTOR_LIMIT:
        return [ring.primitive(p, full=True)]
    return [ring.primitive(f) for f in signal_factors(ring, p.factor()[1], set(range(ring.n_jets)))]


def _reducer(ring, ranking, hooks):
    def check(p):
        hooks.size(p, "differential reduction")
        hooks.tick("differential reduction")

    def red(p, chain):
        return reduce(ring, ranking, p, chain, normalise=ring.primitive, check=check, order_check=hooks.order,
                      guard=hooks.work)
    return red


def _known_nonzero(ring, red, b: Branch) -> set[str]:
    """Printed irreducible factors of the inequations reduced by the chain (and unreduced)."""
    out = {str(f) for f in b.nonzero}
    for h in b.nonzero:
        r = red(h, b.chain) if b.chain else h
        if r.is_zero() or ring.jets_free(r):
            continue
        out.update(str(f) for f in _factors(ring, r))
    return out


def _run(ring, ranking, b: Branch, originals, hooks, factor):
    """Process branch ``b`` in place until it finishes (``None``) or splits (``(same, zero)`` children).

    ``same``: branches with as many zero assumptions as ``b`` (factor splits,
    ``b`` itself first when it goes on); ``zero``: branches with one more.
    """
    red = _reducer(ring, ranking, hooks)
    cache: list = [None, -1, None]   # the chain (its elements), the number of inequations, the set

    def known():
        chain, n, value = cache
        if (value is None or n != len(b.nonzero) or len(chain) != len(b.chain)
                or any(x is not y for x, y in zip(chain, b.chain))):
            cache[:] = [list(b.chain), len(b.nonzero), _known_nonzero(ring, red, b)]
        return cache[2]

    while True:
        while b.queue:
            hooks.tick("characteristic set")
            b.queue.sort(key=ranking.rank)
            q = b.queue.pop(0)
            r = red(q, b.chain)
            if r.is_zero():
                continue
            if ring.jets_free(r):
                raise Inconsistent(r)
            if not factor:
                f = ring.primitive(r, full=True)
            else:
                plain = {str(h) for h in b.nonzero}
                facs = [f for f in _factors(ring, r) if str(f) not in plain]
                if len(facs) > 1:   # only then are the inequations reduced by the chain (costly)
                    nz = known()
                    facs = [f for f in facs if str(f) not in nz]
                if not facs:
                    raise Inconsistent(r)   # a product of non-zero factors cannot vanish on this branch
                if len(facs) > 1:
                    children = []
                    for i, f in enumerate(facs):
                        c = Branch(list(b.chain), list(b.nonzero), list(b.queue) + [f], b.zero_split)
                        for g in facs[:i]:
                            _add_nonzero(ring, c.nonzero, g)
                        children.append(c)
                    return children, []
                f = facs[0]
            element = make_element(ring, ranking, f)
            zero = []
            if factor:
                for h in (element.initial, element.separant):
                    if ring.jets_free(h):
                        continue
                    hr = red(h, b.chain)
                    if hr.is_zero():   # cannot happen: r is reduced, so are its initial and separant
                        continue
                    if ring.jets_free(hr):
                        continue
                    # compared with the inequations as they are (a needless zero branch costs
                    # nothing unless it is explored)
                    plain = {str(g) for g in b.nonzero}
                    new = [g for g in _factors(ring, hr) if str(g) not in plain]
                    if new:
                        z = Branch(list(b.chain), list(b.nonzero), list(b.queue) + [hr, f], b.zero_split + 1)
                        zero.append(z)
                        for g in new:
                            _add_nonzero(ring, b.nonzero, g)
            keep, back = [], []
            for e in b.chain:
                (keep if is_reduced(ring, e.poly, element) else back).append(e)
            b.chain = sorted(keep + [element], key=lambda e: ranking.key(e.leader))
            b.queue.extend(e.poly for e in back)
            if zero:
                return [b], zero
        pending = [r for r in (red(p, b.chain) for p in originals) if not r.is_zero()]
        if not pending:
            return None
        b.queue.extend(pending)


def _regular(ring, ranking, b: Branch, hooks) -> bool:
    """Every inequation of a finished branch is non-zero modulo its chain (else the branch is empty)."""
    red = _reducer(ring, ranking, hooks)
    return all(not red(h, b.chain).is_zero() for h in b.nonzero)
