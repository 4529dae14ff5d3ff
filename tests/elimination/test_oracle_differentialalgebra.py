"""Ritt's whole-model io-equations agree with DifferentialAlgebra (BLAD Rosenfeld–Gröbner).

DifferentialAlgebra is an independent implementation (F. Boulier's BLAD, C) of
differential elimination; with the same ranking (unknowns >> outputs >> inputs,
parameters and constants as a base-field extension) and ``singsol='none'`` its
general component's chain must contain the same input–output equations as
ours, up to a constant factor. Skipped when the package is not installed.
"""
from __future__ import annotations

import pytest
from helpers import da_oracle_module, load_bench_or_bundled, load_system

from rpinn.elimination.canonical import same_up_to_factor
from rpinn.elimination.methods.base import EliminationProblem
from rpinn.elimination.methods.ritt import Ritt

pytest.importorskip("DifferentialAlgebra")

da_oracle = da_oracle_module()

CASES = ["friction", "friction_linear", "two_compartment", "lotka_volterra", "seir", "fitzhugh_nagumo",
         "goodwin", "hiv"]


_model = load_bench_or_bundled


@pytest.mark.parametrize("name", CASES)
def test_io_equations_agree_up_to_a_constant_factor(name):
    m = _model(name)
    ours = Ritt().eliminate(EliminationProblem(m, "whole model", tuple(e.name for e in m.equations), None))
    theirs = da_oracle.io_equations(m, timeout=60)
    assert len(ours) == len(theirs) >= 1
    for rel in theirs:
        matches = [r for r in ours if same_up_to_factor(rel, r, m.signals)]
        assert len(matches) == 1, f"DifferentialAlgebra's {rel} has no match among ritt's"


def test_per_mso_agrees_too():
    m = load_system("friction")
    eqs = ("e1", "e2", "e4", "e6", "y1", "y2")
    (ours,) = Ritt().eliminate(EliminationProblem(m, "MSO", eqs))
    theirs = da_oracle.io_equations(m, equations=eqs, timeout=60)
    assert len(theirs) == 1 and same_up_to_factor(ours, theirs[0], m.signals)
