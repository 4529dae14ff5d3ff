"""Splitting (Rosenfeld–Gröbner style): factors, initials and separants; the generic component's chain."""
from __future__ import annotations

from pathlib import Path

import sympy as sp

import pytest

from rpinn.elimination.arr import BudgetExceededError
from rpinn.elimination.canonical import same_up_to_factor
from rpinn.elimination.check import vanishes
from rpinn.elimination.jets import jet
from rpinn.elimination.methods.base import EliminationProblem
from rpinn.elimination.methods.ritt import Ritt
from rpinn.elimination.methods.ritt import charset
from rpinn.elimination.methods.ritt.charset import characteristic_set, decompose
from rpinn.elimination.methods.ritt.ranking import Ranking
from rpinn.elimination.model import load_model
from rpinn.elimination.ring import JetRing

SEIR2 = Path(__file__).resolve().parents[4] / "bench" / "models" / "seir_two_outputs.yaml"


def ring_y(order=4):
    ring = JetRing(["y"], order, [])
    return ring, Ranking(ring, (("y",),))


def test_a_factored_remainder_splits_and_the_generic_factor_wins():
    """x = y', x^2 + x y - y^2 - x y' = 0: the second reduces to y (y' - y). The branch y = 0 is empty
    (there x = 0 and the separant 2x + y - y' of the second equation vanishes); the generic one is y' = y.
    Without splitting the chain kept the product y (y' - y)."""
    ring = JetRing(["x", "y"], 4, [])
    rk = Ranking(ring, (("x",), ("y",)))
    x0, y0, y1 = jet("x", 0), jet("y", 0), jet("y", 1)
    system = [ring.from_sympy(x0 - y1), ring.from_sympy(x0 ** 2 + x0 * y0 - y0 ** 2 - x0 * y1)]
    chain = characteristic_set(ring, rk, system)
    low = ring.to_sympy(chain[0].poly)
    assert sp.expand(low - (y1 - y0)) == 0 or sp.expand(low + (y1 - y0)) == 0
    assert len(chain) == 2


def test_an_input_initial_is_not_split_off():
    """y (y' - y) = 0: its initial y is assumed non-zero (the zero branch is only explored if needed)."""
    ring, rk = ring_y()
    y0, y1 = jet("y", 0), jet("y", 1)
    branches = decompose(ring, rk, [ring.from_sympy(y0 * (y1 - y0))])
    assert len(branches) == 1
    (only,) = branches[0].chain
    assert sp.expand(ring.to_sympy(only.poly) ** 2 - (y1 - y0) ** 2) == 0


def test_two_components_of_equal_rank_are_both_kept():
    """y'^2 = y^2: y' = y and y' = -y, both of order 1; decompose returns both."""
    ring, rk = ring_y()
    y0, y1 = jet("y", 0), jet("y", 1)
    branches = decompose(ring, rk, [ring.from_sympy(y1 ** 2 - y0 ** 2)])
    got = sorted(str(sp.expand(ring.to_sympy(b.chain[0].poly) ** 2)) for b in branches)
    assert got == sorted([str(sp.expand((y1 - y0) ** 2)), str(sp.expand((y1 + y0) ** 2))])
    assert branches[0].key(ring) == branches[1].key(ring) == (0, 1)


def test_separant_zero_branch_is_explored_when_the_general_one_is_empty():
    """y'^2 = 4 y and y'' = 0: where the separant 2 y' is non-zero the system is inconsistent
    (y'(y'' - 2) = 0 forces y'' = 2); the solutions are y = 0, on the separant's zero set."""
    ring, rk = ring_y()
    y0, y1, y2 = jet("y", 0), jet("y", 1), jet("y", 2)
    system = [ring.from_sympy(y1 ** 2 - 4 * y0), ring.from_sympy(y2)]
    branches = decompose(ring, rk, system)
    assert [[ring.to_sympy(e.poly) for e in b.chain] for b in branches] == [[y0]]
    assert branches[0].zero_split == 1


def test_without_the_zero_assumption_the_general_branch_is_kept():
    """y'^2 = 4 y alone: the general solution (t + c)^2 keeps the equation; y = 0 (separant zero) is not needed."""
    ring, rk = ring_y()
    y0, y1 = jet("y", 0), jet("y", 1)
    branches = decompose(ring, rk, [ring.from_sympy(y1 ** 2 - 4 * y0)])
    assert len(branches) == 1 and branches[0].zero_split == 0
    assert sp.expand(ring.to_sympy(branches[0].chain[0].poly) ** 2 - (y1 ** 2 - 4 * y0) ** 2) == 0


def _seir2():
    return load_model(SEIR2)


def test_seir_mso_has_an_arr_free_of_unknowns():
    """Issue 13: on SEIR with N a constant state, MSO {e1, e2, e3, e5, y1} was reported as having no element
    free of unknowns (the chain kept N·R(y1), led by N). Its ARR is R(y1), 34 terms, as derivation finds."""
    m = _seir2()
    (rel,) = Ritt().eliminate(EliminationProblem(m, "MSO1", ("e1", "e2", "e3", "e5", "y1")))
    names = {s.name for s in rel.free_symbols}
    assert not names & {"S", "E", "I", "R", "N"} and "y2" not in names
    assert len(sp.Add.make_args(rel)) == 34
    assert vanishes(m, rel).holds


def test_seir_whole_model_io_equation_is_not_a_multiple():
    """Whole model: the io-equation of y1 is R itself, not y2·R (irreducible), and y2' = 0."""
    m = _seir2()
    rels = Ritt().eliminate(EliminationProblem(m, "whole", tuple(e.name for e in m.equations)))
    assert len(rels) == 2
    assert any(same_up_to_factor(r, jet("y2", 1), m.signals) for r in rels)
    (r,) = [r for r in rels if not same_up_to_factor(r, jet("y2", 1), m.signals)]
    _c, facs = sp.factor_list(r)
    assert len(facs) == 1 and facs[0][1] == 1
    assert vanishes(m, r).holds
    assert sp.degree(r, jet("y2", 0)) == 1 and len(sp.Add.make_args(r)) == 10


def test_the_number_of_branches_is_bounded(monkeypatch):
    """Splitting past the branch limit is a budget error naming it, not an endless search."""
    monkeypatch.setattr(charset, "MAX_BRANCHES", 1)
    m = _seir2()
    with pytest.raises(BudgetExceededError, match="more than 1 branches"):
        Ritt().eliminate(EliminationProblem(m, "MSO1", ("e1", "e2", "e3", "e5", "y1")))
