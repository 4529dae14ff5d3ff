"""One contract, every method (REGISTRY), every MSO of the bundled systems.

Each method's relation for each MSO must: hold on random model trajectories and
react to each parameter it involves (numeric vanishing test); have exactly the
signal orders of the structural plan; be canonical; be deterministic; and agree
with the other methods up to a constant factor.
"""
from __future__ import annotations

import functools

import pytest
import sympy as sp

from rpinn.elimination.canonical import canonical, same_up_to_factor
from rpinn.elimination.check import vanishes
from rpinn.elimination.jets import jets_in
from rpinn.elimination.methods import REGISTRY, Budget, EliminationProblem
from rpinn.elimination.structural import msos_of
from rpinn.systems import load

SYSTEMS = ("friction", "friction_linear", "two_compartment", "dc_motor", "three_tank")
# interpolation repeats its engine at dozens of parameter points (seconds per MSO of friction): its
# contract (same relation as its engine) is tested in test_interpolation.py
METHODS = sorted(m for m in REGISTRY if m != "interpolation")


@functools.lru_cache(maxsize=None)
def model(name):
    return load(name)


@functools.lru_cache(maxsize=None)
def msos(name):
    return {m.name: m for m in msos_of(model(name))}


@functools.lru_cache(maxsize=None)
def relations(method, system, mso):
    m = msos(system)[mso]
    problem = EliminationProblem(model(system), m.name, tuple(m.equations), m.plan)
    return tuple(REGISTRY[method]().eliminate(problem, Budget(seconds=60)))


CASES = [(s, m) for s in SYSTEMS for m in sorted(msos(s))]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("system,mso", CASES)
def test_relation_holds_on_the_model(method, system, mso):
    rels = relations(method, system, mso)
    assert rels, "a method must return at least one relation"
    res = vanishes(model(system), rels[0], seed=7)
    assert res.holds, res
    assert all(res.sensitive.values()), res.sensitive


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("system,mso", CASES)
def test_orders_are_the_plans(method, system, mso):
    m = model(system)
    rel = relations(method, system, mso)[0]
    assert jets_in(rel, frozenset(m.known_signals)) == dict(sorted(msos(system)[mso].plan.signal_orders.items()))
    assert not jets_in(rel, frozenset(m.unknowns)), "unknowns must be eliminated"


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("system,mso", CASES)
def test_relation_is_canonical(method, system, mso):
    m = model(system)
    for rel in relations(method, system, mso):
        assert rel == canonical(rel, m.signals)
        poly = sp.Poly(rel, *sorted(rel.free_symbols, key=lambda s: s.name))
        assert all(c.is_Integer for c in poly.coeffs()), "exact integer coefficients after clearing"


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("system,mso", [("friction_linear", "MSO1"), ("friction", "MSO6"), ("three_tank", "MSO2")])
def test_deterministic(method, system, mso):
    m = msos(system)[mso]
    problem = EliminationProblem(model(system), m.name, tuple(m.equations), m.plan)
    again = REGISTRY[method]().eliminate(problem, Budget(seconds=60))
    assert [sp.srepr(r) for r in again] == [sp.srepr(r) for r in relations(method, system, mso)]


@pytest.mark.parametrize("system,mso", CASES)
def test_methods_agree_up_to_a_constant_factor(system, mso):
    m = model(system)
    first = relations(METHODS[0], system, mso)[0]
    for method in METHODS[1:]:
        other = relations(method, system, mso)[0]
        assert same_up_to_factor(first, other, m.signals), f"{METHODS[0]} and {method} differ on {mso}"


def test_registry_holds_the_methods():
    assert {"derivation", "groebner"} <= set(REGISTRY)
    for name, cls in REGISTRY.items():
        assert cls.name == name
    assert REGISTRY["groebner"].whole_model is True
    assert REGISTRY["derivation"].whole_model is False
