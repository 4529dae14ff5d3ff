"""The Gröbner-basis method: options agree, whole-model io-equations, budgets, the Buchberger core."""
from __future__ import annotations

import flint
import pytest
import sympy as sp

from rpinn.elimination.canonical import same_up_to_factor
from rpinn.elimination.check import vanishes
from rpinn.elimination.arr import BudgetExceededError
from rpinn.elimination.jets import constant, jet
from rpinn.elimination.methods import Budget, Clock, EliminationProblem
from rpinn.elimination.ring import Ring
from rpinn.elimination.methods.groebner import Groebner, buchberger
from rpinn.elimination.structural import msos_of
from rpinn.systems import load


def _problems(system):
    model = load(system)
    return model, [EliminationProblem(model, m.name, m.equations, m.plan) for m in msos_of(model)]


@pytest.mark.parametrize("options", [dict(coefficients="field"), dict(complete=True), dict(saturate=False)])
def test_options_give_the_same_relations(options):
    model, problems = _problems("friction_linear")
    for p in problems:
        assert Groebner(**options).eliminate(p)[0] == Groebner().eliminate(p)[0], p.name


def test_whole_model_two_compartment_literature():
    # Meshkat, Eisenberg, DiStefano, "An algorithm for finding globally identifiable parameter
    # combinations of nonlinear ODE models using Groebner bases", Math. Biosci. 222 (2009) 61-72,
    # and Bellu et al., DAISY (2007): y'' + (a01 + a21 + a12) y' + a01 a12 y - a12 u - u' = 0.
    model = load("two_compartment")
    eqs = tuple(e.name for e in model.equations)
    rels = Groebner().eliminate(EliminationProblem(model, "model", eqs, None))
    y, u = (lambda k: jet("y", k)), (lambda k: jet("u", k))
    a01, a21, a12 = constant("a01"), constant("a21"), constant("a12")
    ref = y(2) + (a01 + a21 + a12) * y(1) + a01 * a12 * y(0) - a12 * u(0) - u(1)
    assert len(rels) == 1 and same_up_to_factor(rels[0], ref, model.signals)


def test_whole_model_friction_relation_holds():
    model = load("friction")
    eqs = tuple(e.name for e in model.equations)
    rels = Groebner().eliminate(EliminationProblem(model, "model", eqs, None))
    assert rels and all(vanishes(model, r).ok for r in rels)


def test_time_budget_is_enforced():
    model, problems = _problems("friction")
    with pytest.raises(BudgetExceededError, match="time budget"):
        Groebner().eliminate(problems[1], Budget(seconds=1e-3))


def test_expression_budget_is_enforced():
    model, problems = _problems("friction")
    with pytest.raises(BudgetExceededError, match="expression size"):
        Groebner().eliminate(problems[0], Budget(max_terms=20))


def test_whole_model_order_budget():
    model = load("two_compartment")
    eqs = tuple(e.name for e in model.equations)
    with pytest.raises(BudgetExceededError, match="order"):
        Groebner().eliminate(EliminationProblem(model, "model", eqs, None), Budget(max_order=0))


def test_buchberger_textbook_example():
    # Cox, Little, O'Shea, Ideals, Varieties, and Algorithms, Ch. 2 §8 / Ch. 3 §1 example:
    # x**2 + y + z - 1, x + y**2 + z - 1, x + y + z**2 - 1 in lex x > y > z; the last basis
    # element is z**6 - 4 z**4 + 4 z**3 - z**2.
    x, y, z = sp.symbols("x y z")
    ring = Ring([x, y, z])
    F = [ring.from_sympy(p) for p in (x**2 + y + z - 1, x + y**2 + z - 1, x + y + z**2 - 1)]
    G = buchberger(ring, F, Clock(Budget(), "test"), Budget(), "test")
    exprs = [ring.to_sympy(g) for g in G]
    assert sp.expand(z**6 - 4 * z**4 + 4 * z**3 - z**2) in exprs
    assert flint.fmpz_mpoly_vec(G, ring.ctx).is_groebner()
    sym = sp.groebner([x**2 + y + z - 1, x + y**2 + z - 1, x + y + z**2 - 1], x, y, z, order="lex")
    assert sorted(map(str, exprs)) == sorted(map(str, sym.exprs))


def test_unknown_option_rejected():
    with pytest.raises(ValueError):
        Groebner(coefficients="ring")
