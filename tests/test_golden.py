"""Every ARR of every bundled system, by every method, against its golden file.

The golden files were written by the code as it stood before the layout change of
issue 12 (``tests/golden/<system>/<method>.json``); a restructuring must leave each
relation identical up to a constant factor, with the same name, equations, orders,
parameters and faults. Regenerate them (``tests/golden/regenerate.py``) only when a change of the
relations is meant.
"""
from __future__ import annotations

import sympy as sp
import pytest

from helpers import ALL_METHODS, ALL_SYSTEMS, assert_equal_up_to_constant, golden, load_system

from rpinn.elimination.derive import derive


@pytest.mark.parametrize("method", ALL_METHODS)
@pytest.mark.parametrize("system", ALL_SYSTEMS)
def test_arrs_match_the_golden_bundle(system, method):
    want = golden(system, method)
    got = derive(load_system(system), method=method).to_dict()
    assert [a["name"] for a in got["arrs"]] == [a["name"] for a in want["arrs"]]
    for g, w in zip(got["arrs"], want["arrs"]):
        for key in ("equations", "orders", "parameters", "faults", "mso"):
            assert g.get(key) == w.get(key), f"{system}/{method}/{w['name']}: {key}"
        assert_equal_up_to_constant(g["expr"], w["expr"], what=f"{system}/{method}/{w['name']}")


def test_the_comparison_can_fail():
    assert_equal_up_to_constant("2*x + 4*y", "x + 2*y")
    with pytest.raises(AssertionError):
        assert_equal_up_to_constant("2*x + 4*y", "x + 3*y")
    with pytest.raises(AssertionError):
        assert_equal_up_to_constant(sp.Symbol("x") + 1, "x")
