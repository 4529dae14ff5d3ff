"""The sympy ⇄ AST bridge: the fast path equals the general path, and the AST reads back."""
from __future__ import annotations

import json

import pytest
import sympy as sp

from rpinn.elimination.bridge import fast_node, model_section, to_node, to_sympy
from rpinn.elimination.jets import constant, jet

from helpers import GOLDEN, load_system

SYSTEMS = sorted(p.name for p in GOLDEN.iterdir() if (p / "groebner.json").exists())


@pytest.mark.parametrize("system", SYSTEMS)
def test_fast_node_equals_to_node_on_every_golden_arr(system):
    model = load_system(system)
    bundle = json.loads((GOLDEN / system / "groebner.json").read_text())
    for a in bundle["arrs"]:
        e = sp.expand(to_sympy(a["expr"]))
        node = to_node(e, model)
        assert fast_node(e, model) == node == a["expr"], a["name"]


def test_fast_node_falls_back_on_non_expanded_input():
    model = load_system("friction_linear")
    e = (jet("y1", 1) - jet("U")) * (jet("y2") + 1)
    assert fast_node(e, model) == to_node(e, model)
    assert fast_node(sp.Integer(0), model) == to_node(sp.Integer(0), model) == {"num": "0"}
    assert fast_node(sp.Rational(3, 2), model) == to_node(sp.Rational(3, 2), model)


def test_model_section_reads_back_to_the_residuals():
    model = load_system("dc_motor")
    section = model_section(model)
    for eq, node in zip(model.equations, section["equations"]):
        assert sp.expand(to_sympy(node["expr"]) - eq.residual) == 0


def test_coefficients_come_first_in_products():
    model = load_system("friction_linear")
    par = next(iter(model.parameters))
    node = to_node(jet("y1", 1) * constant(par), model)
    assert "par" in node["args"][0]
