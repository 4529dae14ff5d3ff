"""The Ritt–Wu loop: the result is an autoreduced chain to which every input reduces to zero."""
from __future__ import annotations

import pytest
import sympy as sp

from rpinn.elimination.methods.ritt.charset import Hooks, Inconsistent, characteristic_set
from rpinn.elimination.methods.ritt.ranking import Ranking
from rpinn.elimination.methods.ritt.reduction import is_reduced, reduce
from rpinn.elimination.ring import JetRing
from rpinn.elimination.jets import constant, jet
from rpinn.systems import load


def friction_chain(factor=True):
    m = load("friction")
    unknowns, known = list(m.unknowns), list(m.outputs) + list(m.inputs)
    coeffs = list(m.parameters) + list(m.constants)
    ring = JetRing(unknowns + known, 6, coeffs)
    rk = Ranking(ring, (tuple(unknowns), tuple(m.outputs), tuple(m.inputs)))
    system = [ring.from_sympy(e.residual) for e in m.equations]
    return ring, rk, system, characteristic_set(ring, rk, system, factor=factor)


@pytest.mark.parametrize("factor", [True, False])
def test_chain_is_autoreduced_and_reduces_every_input(factor):
    ring, rk, system, chain = friction_chain(factor)
    assert [rk.key(e.leader) for e in chain] == sorted(rk.key(e.leader) for e in chain)
    for a in chain:
        for b in chain:
            if a is not b:
                assert is_reduced(ring, a.poly, b)
    for p in system:
        assert reduce(ring, rk, p, chain).is_zero()
    # one element per unknown (all six are determined) plus two io-equations
    assert len(chain) == 8
    assert len({e.name for e in chain}) == 8


def test_inconsistent_system():
    ring = JetRing(["x"], 2, ["p"])
    rk = Ranking(ring, (("x",),))
    sys_ = [ring.from_sympy(jet("x") - constant("p")), ring.from_sympy(jet("x") - constant("p") - 1)]
    with pytest.raises(Inconsistent):
        characteristic_set(ring, rk, sys_)


def test_hooks_are_called():
    ring = JetRing(["x", "y"], 3, [])
    rk = Ranking(ring, (("x",), ("y",)))
    seen = []
    hooks = Hooks(tick=lambda stage: seen.append(stage), order=lambda j: seen.append(j))
    chain = characteristic_set(ring, rk, [ring.from_sympy(jet("x", 1) - jet("x")),
                                          ring.from_sympy(jet("y") - jet("x") ** 2)], hooks)
    assert "characteristic set" in seen and 1 in seen
    io = [e for e in chain if e.name == "y"]
    # y = x^2, x' = x  =>  y' = 2 x x' = 2 y
    got, ref = ring.to_sympy(io[0].poly), jet("y", 1) - 2 * jet("y")
    assert sp.expand(got - ref) == 0 or sp.expand(got + ref) == 0
