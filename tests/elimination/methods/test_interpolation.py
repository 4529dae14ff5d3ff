"""Specialise–eliminate–interpolate (issue 13 item 6): the relation with symbolic parameters, checked exactly."""
from __future__ import annotations

import functools

import pytest

from rpinn.elimination.arr import BudgetExceededError, EliminationError
from rpinn.elimination.methods import REGISTRY, Budget, Derivation, EliminationProblem, Groebner, Interpolation
from rpinn.elimination.methods import interpolation as I
from rpinn.elimination.model import load_model
from rpinn.elimination.structural import msos_of
from rpinn.systems import load

#: the output scaled by an unknown gain: the leading coefficient of the relation is a power of k,
#: so the normalisation needs a non-zero exponent
SCALED = """
name: scaled_output
states: [x1, x2]
inputs: [u]
outputs: {y: k*x1}
parameters: [a, b, k]
equations:
  e1: der(x1) = -a*x1 + x2*x1 + u
  e2: der(x2) = -b*x2 + x1
"""


@functools.lru_cache(maxsize=None)
def problem(system, mso="MSO1"):
    model = load_model(SCALED) if system == "scaled" else load(system)
    m = {m.name: m for m in msos_of(model)}[mso]
    return EliminationProblem(model, m.name, tuple(m.equations), m.plan)


@pytest.mark.parametrize("system", ["two_compartment", "sir_scaled", "kinetics_abc", "scaled"])
def test_interpolated_relation_is_the_symbolic_one(system):
    p = problem(system)
    method = Interpolation()
    got = method.eliminate(p, Budget(seconds=60))
    assert got == Derivation().eliminate(p, Budget(seconds=60))
    assert method.points > 2  # it did interpolate, from specialised eliminations (beyond the two support points)
    plain = Interpolation(symmetries=False)
    assert plain.eliminate(p, Budget(seconds=60)) == got
    assert plain.points >= method.points  # a scaling symmetry only saves points


def test_the_normalising_exponent_is_found():
    p = problem("scaled")
    [rel] = Interpolation().eliminate(p)
    k = next(s for s in rel.free_symbols if s.name == "k")
    assert rel.as_poly(k).degree() >= 1  # k survives in the coefficients: not set to a number


def test_another_engine_gives_the_same_relation():
    p = problem("two_compartment")
    assert Interpolation(engine="groebner").eliminate(p) == Groebner().eliminate(p)


def test_too_few_points_are_caught_by_the_check(monkeypatch):
    original = I._Zippel.lines

    def short(self):  # one point too few along the highest-degree variable: terms are lost
        original(self)
        top = max(range(self.n), key=lambda i: self.d[i])
        self.d[top] -= 1

    monkeypatch.setattr(I._Zippel, "lines", short)
    with pytest.raises(EliminationError, match="failed its exact check"):
        Interpolation().eliminate(problem("two_compartment"))


def test_a_wrong_coefficient_is_caught_by_the_check(monkeypatch):
    original = I._combine

    def wrong(*args):
        poly = original(*args)
        m = max(poly)
        mu = min(poly[m])
        poly[m][mu] += 1
        return poly

    monkeypatch.setattr(I, "_combine", wrong)
    with pytest.raises(EliminationError, match="not proportional to the engine's relation"):
        Interpolation().eliminate(problem("two_compartment"))


def test_a_lost_monomial_is_caught_by_the_check(monkeypatch):
    original = I._combine

    def lossy(*args):
        poly = original(*args)
        del poly[max(poly)]
        return poly

    monkeypatch.setattr(I, "_combine", lossy)
    with pytest.raises(EliminationError, match="monomials of the support got no coefficient"):
        Interpolation().eliminate(problem("two_compartment"))


def test_a_support_that_changes_is_an_error(monkeypatch):
    original = I._Oracle.relation
    calls = []

    def drifting(self, theta):
        rel = original(self, theta)
        calls.append(theta)
        return rel if len(calls) == 1 else rel + sorted(rel.free_symbols, key=str)[0] ** 7

    monkeypatch.setattr(I._Oracle, "relation", drifting)
    with pytest.raises(EliminationError, match="support is not the same at every parameter point"):
        Interpolation().eliminate(problem("two_compartment"))


def test_the_point_budget_holds():
    with pytest.raises(BudgetExceededError, match="more than 6 specialised eliminations"):
        Interpolation(max_points=6).eliminate(problem("two_compartment"))


def test_the_time_budget_holds():
    with pytest.raises(BudgetExceededError, match="time budget"):
        Interpolation().eliminate(problem("two_compartment"), Budget(seconds=0.05))


def test_options_and_provenance():
    assert REGISTRY["interpolation"] is Interpolation and Interpolation.whole_model is False
    assert Interpolation().provenance() == {"method": "interpolation", "options": {
        "engine": "derivation", "max_points": 4000, "primes": 0, "seed": 0, "symmetries": True, "workers": 0}}
    with pytest.raises(ValueError, match="engine must be one of"):
        Interpolation(engine="interpolation")
    with pytest.raises(ValueError, match="engine must be one of"):
        Interpolation(engine="magic")
    with pytest.raises(ValueError, match="max_points"):
        Interpolation(max_points=1)


def test_rational_reconstruction():
    p = I.PRIMES[0] * I.PRIMES[1]
    for n, d in [(3, 7), (-12345, 678), (0, 1), (2 ** 40, 3)]:
        assert I.rational_reconstruction(n * pow(d, -1, p) % p, p) == I.Fraction(n, d)


#: every coefficient of the relation (a + b) y' + (a b + 1) y - (a + 1) u is a binomial: no
#: normalisation keeps them polynomial, and the method must say so rather than guess
NO_MONOMIAL = """
name: no_monomial
states: [x]
inputs: [u]
outputs: {y: x}
parameters: [a, b]
equations:
  e1: der(x) = ((a + 1)*u - (a*b + 1)*x)/(a + b)
"""


def test_no_monomial_coefficient_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(I, "LINE_POINTS", 12)
    model = load_model(NO_MONOMIAL)
    m = msos_of(model)[0]
    p = EliminationProblem(model, m.name, tuple(m.equations), m.plan)
    with pytest.raises(EliminationError, match=r"none of the 3 coefficients left is a monomial in a \(after 13 points"):
        Interpolation().eliminate(p)


def test_derive_records_the_method_and_its_engine():
    from rpinn.elimination.derive import derive
    model = load("two_compartment")
    bundle = derive(model, "interpolation")
    assert bundle.provenance["method"] == "interpolation"
    assert bundle.provenance["options"]["engine"] == "derivation"
    assert [a.expr for a in bundle.arrs] == [a.expr for a in derive(model, "derivation").arrs]


def test_an_engine_failure_names_the_engine_and_keeps_its_class():
    with pytest.raises(BudgetExceededError, match=r"interpolation on MSO1 \(its engine derivation on MSO1, "
                       r"specialised point 1\): expression size budget exceeded"):
        Interpolation().eliminate(problem("two_compartment"), Budget(max_terms=3))
