"""Pseudo-division and differential reduction by an autoreduced chain.

For a chain element ``A`` with leader ``u`` of degree ``d``: the *initial*
``I_A`` is the coefficient of ``u^d``, the *separant* ``S_A = dA/du``. Any
proper derivative ``D^j A`` (j >= 1) is linear in its leader ``u^(j)`` with
coefficient ``S_A``. The differential pseudo-remainder of ``f`` by a chain
first removes every proper derivative of a leader (highest-ranked first,
pseudo-dividing by ``D^j A``, multiplier a power of ``S_A``), then reduces the
degree in each leader below ``d`` (pseudo-dividing by ``A``, multiplier a power
of ``I_A``). The result ``r`` satisfies ``H f = r + (combination of the chain
and its derivatives)`` with ``H`` a product of initials and separants.

References
----------
J. F. Ritt, *Differential Algebra*, AMS, 1950, ch. I §§5–9 (reduction, Ritt's
remainder). E. R. Kolchin, *Differential Algebra and Algebraic Groups*, 1973,
ch. I §9.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .ranking import Ranking
from ...ring import JetRing


@dataclass
class ChainElement:
    """A polynomial of an autoreduced chain with its leader data and cached derivatives."""

    poly: object
    leader: int           # jet index of the leader
    name: str             # variable of the leader
    order: int            # derivative order of the leader
    degree: int           # degree in the leader
    initial: object
    separant: object
    derivatives: list = field(default_factory=list)  # derivatives[j] = D^j poly

    def derivative(self, ring: JetRing, j: int):
        while len(self.derivatives) <= j:
            self.derivatives.append(ring.total_derivative(self.derivatives[-1]))
        return self.derivatives[j]


def make_element(ring: JetRing, ranking: Ranking, f) -> ChainElement:
    lead = ranking.leader(f)
    if lead is None:
        raise ValueError("a chain element must involve a jet")
    v = ring.jet_of[lead]
    d = f.degrees()[lead]
    return ChainElement(poly=f, leader=lead, name=v.name, order=v.order, degree=d,
                        initial=JetRing.coeff(f, lead, d), separant=f.derivative(lead),
                        derivatives=[f])


def prem(f, g, index: int, degree: int, initial, guard=None):
    """Sparse pseudo-remainder of ``f`` by ``g`` in variable ``index``.

    ``g`` has degree ``degree`` and leading coefficient ``initial`` in that
    variable. Each step multiplies by ``initial`` once and lowers the degree of
    ``f`` by one, so the multiplier is ``initial^(deg f - degree + 1)`` at most.
    ``guard(n)`` is called before each step with ``n``, the number of monomial
    products the step will form (FLINT multiplications cannot be interrupted,
    so a budget must refuse a step before it starts).
    """
    n = f.degrees()[index]
    if n < degree:
        return f
    tail = g - initial * _power(f, index, degree)
    while n >= degree and not f.is_zero():
        c = JetRing.coeff(f, index, n)
        if guard is not None:
            guard(len(initial) * len(f) + len(c) * len(tail))
        xn = _power(f, index, n)
        shift = _power(f, index, n - degree)
        f = initial * (f - c * xn) - c * shift * tail
        n = f.degrees()[index] if not f.is_zero() else -1
    return f


def _power(f, index: int, k: int):
    ctx = f.context()
    e = [0] * ctx.nvars()
    e[index] = k
    return ctx.from_dict({tuple(e): 1})


def is_reduced(ring: JetRing, f, element: ChainElement) -> bool:
    """``f`` has no proper derivative of the leader and a lower degree in it."""
    degs = f.degrees()
    if degs[element.leader] >= element.degree:
        return False
    top = ring.max_order
    base = element.leader - element.order  # index of order 0 of this variable
    for k in range(element.order + 1, top + 1):
        if degs[base + k]:
            return False
    return True


def reduce(ring: JetRing, ranking: Ranking, f, chain: list[ChainElement], *, normalise=None,
           check=None, order_check=None, guard=None):
    """Differential pseudo-remainder of ``f`` by ``chain`` (reduced with respect to every element).

    ``normalise(p)`` is applied after each division step (e.g. content
    removal); ``check(p)`` is a budget hook called after every step;
    ``order_check(j)`` is called before a ``j``-th derivative of a chain
    element is formed; ``guard(n)`` before each pseudo-division step (see
    :func:`prem`).
    """
    by_name = {e.name: e for e in chain}
    while not f.is_zero():
        degs = f.degrees()
        target = None
        for i in ranking.descending:
            if degs[i]:
                v = ring.jet_of[i]
                e = by_name.get(v.name)
                if e is not None and v.order > e.order:
                    target = (i, e, v.order - e.order)
                    break
        if target is None:
            break
        i, e, j = target
        if order_check is not None:
            order_check(j)
        dj = e.derivative(ring, j)
        f = prem(f, dj, i, 1, e.separant, guard)
        if normalise is not None:
            f = normalise(f)
        if check is not None:
            check(f)
    for e in sorted(chain, key=lambda c: ranking.key(c.leader), reverse=True):
        if f.is_zero():
            break
        if f.degrees()[e.leader] >= e.degree:
            f = prem(f, e.poly, e.leader, e.degree, e.initial, guard)
            if normalise is not None:
                f = normalise(f)
            if check is not None:
                check(f)
    return f
