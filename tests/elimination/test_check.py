"""The numeric vanishing test: exact trajectory jets, decisive zero test, sensitivity, witnesses."""
from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.bridge import to_node, to_sympy
from rpinn.elimination.check import vanishes
from rpinn.elimination.sampling import free_algebraic, sample_jets
from rpinn.elimination.arr import EliminationError
from rpinn.elimination.jets import constant, jet, prolong
from rpinn.elimination.model import load_model
from rpinn.systems import load

Ke, L, R, J2, r1, r2, b2, alpha = (constant(n) for n in "Ke L R J2 r1 r2 b2 alpha".split())
y1, y2, U = jet("y1"), jet("y2"), jet("U")


def arr5(law_power):
    """MSO5 of the friction drive derived by hand: w1 from e1, Fc from e6, Ts from e5, residual e3."""
    w1 = (U - R * y1 - L * jet("y1", 1)) / Ke
    expr = J2 * jet("y2", 1) - r2 * alpha * (r1 * w1 - r2 * y2) ** law_power + b2 * y2
    return sp.numer(sp.together(expr))


def test_hand_derived_arr_holds_only_for_its_own_contact_law():
    squared, linear = load("friction"), load("friction_linear")
    assert vanishes(squared, arr5(2)).ok
    assert vanishes(linear, arr5(1)).ok
    wrong = vanishes(squared, arr5(1))
    assert not wrong.holds
    assert wrong.witness is not None and {"y1", "y1'", "y2", "y2'", "U", "alpha"} <= set(wrong.witness)
    assert all(r > 1e-6 for r in wrong.residuals)


def test_exact_zero_on_rational_models():
    res = vanishes(load("friction"), arr5(2))
    assert res.residuals == (0.0, 0.0, 0.0)


def test_insensitive_parameter_is_reported():
    m = load("friction")
    b1 = constant("b1")
    # b1 multiplies a true ARR, so perturbing b1 changes nothing: holds but not ok
    res = vanishes(m, sp.expand((1 + b1) * arr5(2)))
    assert res.holds and res.sensitive == {"alpha": True, "b1": False} and not res.ok


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_sampled_jets_satisfy_every_prolonged_equation(seed):
    m = load("friction")
    vals = sample_jets(m, {"y1": 2, "y2": 2}, seed)
    for e in m.equations:
        for k, d in enumerate(prolong(e.residual, m.signals, 2)):
            assert d.xreplace(vals) == 0, (e.name, k)


def test_nonlinear_algebraic_equation_solved_to_50_digits():
    m = load_model("""
name: sqrt_law
states: [x]
algebraic: [w]
inputs: [u]
outputs: {y: w}
parameters: {k: {guess: 2.0}}
equations:
  e1: der(x) = u - k*w
  e2: w^2 + w = x
""")
    vals = sample_jets(m, {"y": 2}, 3)
    assert not all(v.is_Rational for v in vals.values())  # w from w**2 + w = x: 50-digit numbers
    for e in m.equations:
        for d in prolong(e.residual, m.signals, 2):
            assert abs(sp.N(d.xreplace(vals), 50)) < 1e-35
    y, u, k = (lambda n: jet("y", n)), jet("u"), constant("k")
    # y' (2y + 1) = x' = u - k y  is an ARR
    assert vanishes(m, y(1) * (2 * y(0) + 1) - u + k * y(0)).ok
    assert not vanishes(m, y(1) * (2 * y(0) + 1) - u + 2 * k * y(0)).holds


def test_hidden_input_is_drawn_freely():
    m = load("three_tank")
    assert free_algebraic(m) == ("q0",)
    vals = sample_jets(m, {"y1": 1, "y3": 1}, 0)
    assert jet("q0", 1) in vals


def test_free_algebraic_variable_found_by_matching():
    m = load_model("""
name: hidden
states: [x]
algebraic: [z, v]
outputs: {y: x}
equations:
  e1: der(x) = z + v
  e2: z = x^2
""")
    assert free_algebraic(m) == ("v",)
    assert vanishes(m, jet("y", 0)).holds is False


def test_expr_of_round_trips_the_ast():
    m = load("friction")
    e = arr5(2)
    assert sp.expand(to_sympy(to_node(e, m)) - e) == 0


def test_singular_level_raises():
    m = load_model("""
name: singular
states: [x]
algebraic: [z]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = u
  e2: z*u = x*u
""")
    # at a random point u != 0, z = x is determined; a degenerate model where the algebraic
    # equation does not involve z at order 0 is rejected
    vals = sample_jets(m, {"y": 1}, 0)
    assert vals[jet("z")] == vals[jet("x")]
    m3 = load_model("""
name: degenerate
states: [x]
algebraic: [z]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = u + z
  e2: z*0 + x = u
""")
    with pytest.raises(EliminationError, match="do not determine"):
        sample_jets(m3, {"y": 1}, 0)
