"""The successive-derivation method: substitution, resultants for non-linear unknowns, budgets."""
from __future__ import annotations

import pytest
import sympy as sp

from rpinn.elimination.canonical import same_up_to_factor
from rpinn.elimination.check import vanishes
from rpinn.elimination.arr import BudgetExceededError, EliminationError
from rpinn.elimination.jets import constant, jet
from rpinn.elimination.methods import Budget, EliminationProblem
from rpinn.elimination.methods.derivation import Derivation
from rpinn.elimination.model import load_model
from rpinn.elimination.structural import msos_of, plan_for
from rpinn.elimination.structural.types import DifferentiationPlan
from rpinn.systems import load

# w enters only through w**2 = x1: a silently chosen root (w = sqrt(y1)) is wrong on half
# of the state space; the resultant keeps both branches.
SQUARE = """
name: square_root_sensor
states: [x1, x2]
algebraic: [w]
inputs: [u]
outputs: {y1: x1, y2: x2}
parameters: {c: {guess: 1.0, true: 0.5}}
equations:
  e1: der(x1) = u - x1
  e2: w^2 = x1
  e3: der(x2) = w - c*x2
"""

TWO = """
name: two_compartment_inline
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters: [a01, a21, a12]
equations:
  e1: der(x1) = -(a01 + a21)*x1 + a12*x2 + u
  e2: der(x2) = a21*x1 - a12*x2
"""


def _problem(model, eqs, orders):
    return EliminationProblem(model, "P", tuple(eqs), DifferentiationPlan(orders, {}))


def test_two_compartment_literature_io_equation():
    # Bellu, Saccomani, Audoly, D'Angio, "DAISY: a new software tool to test global identifiability
    # of biological and physiological systems", Comput. Methods Programs Biomed. 88 (2007) 52-61,
    # two-compartment example: y'' + (a01 + a21 + a12) y' + a01 a12 y - a12 u - u' = 0.
    m = load_model(TWO)
    y, u = (lambda k: jet("y", k)), (lambda k: jet("u", k))
    a01, a21, a12 = constant("a01"), constant("a21"), constant("a12")
    ref = y(2) + (a01 + a21 + a12) * y(1) + a01 * a12 * y(0) - a12 * u(0) - u(1)
    rel = Derivation().eliminate(_problem(m, ["e1", "e2", "y"], {"e1": 1, "y": 2}))[0]
    assert same_up_to_factor(rel, ref, m.signals)
    assert not same_up_to_factor(rel, ref + u(0), m.signals)


def test_nonlinear_unknown_is_eliminated_without_choosing_a_root():
    m = load_model(SQUARE)
    y1, y2 = jet("y1"), jet("y2")
    c = constant("c")
    rel = Derivation().eliminate(_problem(m, ["e2", "e3", "y1", "y2"], {"y2": 1}))[0]
    # the product of both branches (y2' + c*y2 - w)(y2' + c*y2 + w) with w**2 = y1
    assert same_up_to_factor(rel, (jet("y2", 1) + c * y2) ** 2 - y1, m.signals)
    for branch in (1, -1):   # holds on both branches, w = +sqrt(y1) and w = -sqrt(y1)
        w = sp.Integer(3) * branch
        point = {y1: w ** 2, y2: sp.Rational(2), c: sp.Rational(1, 2), jet("y2", 1): w - sp.Rational(1, 2) * 2}
        assert rel.xreplace(point) == 0
    assert vanishes(m, rel).holds


def test_squared_contact_law_friction_mso6():
    # w1 enters e6 squared and e2 linearly; MSO6 has no e1, so w1 is not given by the current
    model = load("friction")
    mso = {m.name: m for m in msos_of(model)}["MSO6"]
    rel = Derivation().eliminate(EliminationProblem(model, "MSO6", mso.equations, mso.plan))[0]
    assert vanishes(model, rel).ok


def test_time_budget_is_enforced():
    model = load("friction")
    mso = msos_of(model)[0]
    with pytest.raises(BudgetExceededError, match="time budget"):
        Derivation().eliminate(EliminationProblem(model, "MSO1", mso.equations, mso.plan), Budget(seconds=1e-4))


def test_order_budget_is_enforced():
    model = load("friction")
    mso = msos_of(model)[0]
    with pytest.raises(BudgetExceededError, match="order"):
        Derivation().eliminate(EliminationProblem(model, "MSO1", mso.equations, mso.plan), Budget(max_order=1))


def test_expression_budget_is_enforced():
    model = load("friction")
    mso = msos_of(model)[0]
    with pytest.raises(BudgetExceededError, match="expression size"):
        Derivation().eliminate(EliminationProblem(model, "MSO1", mso.equations, mso.plan), Budget(max_terms=30))


def test_needs_a_plan():
    model = load("two_compartment")
    with pytest.raises(EliminationError, match="plan"):
        Derivation().eliminate(EliminationProblem(model, "model", ("e1", "e2", "y"), None))


def test_underdetermined_plan_is_an_error():
    m = load_model(TWO)
    # without prolonging e1 the unknown x2 cannot be eliminated from y'' ... the plan is wrong
    with pytest.raises(EliminationError):
        Derivation().eliminate(_problem(m, ["e1", "y"], {"y": 1}))


def test_plan_for_gives_the_same_relation_as_msos_of():
    model = load("friction_linear")
    mso = msos_of(model)[4]
    plan = plan_for(model, mso.equations)
    a = Derivation().eliminate(EliminationProblem(model, "A", mso.equations, plan))[0]
    b = Derivation().eliminate(EliminationProblem(model, "B", mso.equations, mso.plan))[0]
    assert a == b
