"""Default ARR selection: lowest derivative order covering every parameter; overrides; warnings."""
from __future__ import annotations

import pytest

from rpinn.elimination import arr as A
from rpinn.elimination.arr import TrainingError
from rpinn.learning.select import arr_order, select_arrs


def bundle_of(*arrs, pars=("a", "b")):
    return A.ArrBundle(system="s", method="hand", signals=[{"name": "y", "role": "output"}, {"name": "u", "role": "input"}],
                       parameters=[{"name": p, "guess": 1.0, "bounds": [None, None]} for p in pars],
                       constants={}, arrs=list(arrs))


def arr(name, order, *pars):
    expr = A.add(A.sig("y", order), *[A.mul(A.par(p), A.sig("u", 0)) for p in pars]) if pars else \
        A.add(A.sig("y", order), A.sig("u", 0))
    return A.Arr(name=name, equations=["e"], expr=expr)


def test_lowest_order_that_covers_all_parameters():
    b = bundle_of(arr("R1", 1, "a"), arr("R2", 3, "a", "b"), arr("R3", 2, "b"), arr("R4", 2, "a"), arr("R5", 0))
    chosen, warnings = select_arrs(b)
    assert [a.name for a in chosen] == ["R1", "R3", "R4"]          # order <= 2, each with a parameter
    assert warnings == []
    assert arr_order(b.arrs[1]) == 3


def test_override_and_warning_for_unlearnable_parameter():
    b = bundle_of(arr("R1", 1, "a"), arr("R2", 3, "a", "b"))
    chosen, warnings = select_arrs(b, ["R1"])
    assert [a.name for a in chosen] == ["R1"]
    assert len(warnings) == 1 and "'b' appears in no selected ARR (R1)" in warnings[0]


def test_errors():
    with pytest.raises(TrainingError, match="no ARR named 'X'.*R1"):
        select_arrs(bundle_of(arr("R1", 1, "a")), ["X"])
    with pytest.raises(TrainingError, match="has no ARR"):
        select_arrs(bundle_of())


def test_affine_arrs_preferred_when_they_cover():
    nonlin = A.Arr(name="N", equations=["e"], expr=A.add(A.sig("y", 1), A.mul(A.par("a"), A.par("b"), A.sig("u", 0))))
    b = bundle_of(arr("R1", 1, "a"), nonlin, arr("R3", 1, "b"))
    chosen, _ = select_arrs(b)
    assert [a.name for a in chosen] == ["R1", "R3"]
    chosen, _ = select_arrs(bundle_of(arr("R1", 1, "a"), nonlin))
    assert [a.name for a in chosen] == ["R1", "N"]                 # b only in the non-affine one
