"""Structural count of continuous derivatives of the outputs across input jumps."""
from __future__ import annotations

import pytest

from rpinn.elimination.derive import derive
from rpinn.elimination.structural.continuity import SMOOTH, continuous_orders
from rpinn.systems import load


def _orders(name):
    b = derive(load(name))
    return continuous_orders(b.model, {s["name"]: s["role"] for s in b.signals})


def test_friction_drive():
    # L i' = U - ...: i' jumps with U, i does not; w2 is three integrations from U (w2''' holds i')
    assert _orders("friction") == {"y1": 1, "y2": 3}


def test_unknown_signal_without_equation_may_jump():
    # three tanks: the inflow q0 has only its sensor y3, so y3 may jump; p1' = (q0 - q1)/CT1, and
    # q2 = (p2 - p3)/Rv2 is two integrations from q0
    assert _orders("three_tank") == {"y1": 1, "y2": 2, "y3": 0}


def _eq(name, kind, *jets):
    args = [{"sig" if s else "var": n, "d": k} for n, k, s in jets]
    return {"name": name, "kind": kind, "faults": [], "expr": {"op": "add", "args": args}}


def test_chain_of_integrators_and_direct_feedthrough():
    # x1' = u, x2' = x1, x3' = x2; y1 = x3, y2 = x1 + u (direct feed-through: jumps), y3 = x2
    model = {"states": ["x1", "x2", "x3"], "algebraic": [], "equations": [
        _eq("e1", "dynamic", ("x1", 1, False), ("u", 0, True)),
        _eq("e2", "dynamic", ("x2", 1, False), ("x1", 0, False)),
        _eq("e3", "dynamic", ("x3", 1, False), ("x2", 0, False)),
        _eq("y1", "output", ("y1", 0, True), ("x3", 0, False)),
        _eq("y2", "output", ("y2", 0, True), ("x1", 0, False), ("u", 0, True)),
        _eq("y3", "output", ("y3", 0, True), ("x2", 0, False)),
    ]}
    roles = {"u": "input", "y1": "output", "y2": "output", "y3": "output"}
    assert continuous_orders(model, roles) == {"y1": 3, "y2": 0, "y3": 2}


def test_derivative_of_an_input_and_an_autonomous_part():
    # x1' = u' (the input's derivative: x1 itself jumps); x2' = -x2 is reached by no input: smooth
    model = {"states": ["x1", "x2"], "algebraic": ["z"], "equations": [
        _eq("e1", "dynamic", ("x1", 1, False), ("u", 1, True)),
        _eq("e2", "dynamic", ("x2", 1, False), ("x2", 0, False)),
        _eq("e3", "algebraic", ("z", 0, False), ("x1", 0, False), ("x2", 0, False)),
        _eq("y1", "output", ("y1", 0, True), ("z", 0, False)),
        _eq("y2", "output", ("y2", 0, True), ("x2", 0, False)),
    ]}
    roles = {"u": "input", "y1": "output", "y2": "output"}
    assert continuous_orders(model, roles) == {"y1": 0, "y2": SMOOTH}


@pytest.mark.parametrize("name", ["friction_linear", "dc_motor", "two_compartment"])
def test_every_bundled_output_gets_a_count(name):
    b = derive(load(name))
    out = _orders(name)
    assert sorted(out) == sorted(s["name"] for s in b.signals if s["role"] == "output")
    assert all(isinstance(v, int) and v >= 0 for v in out.values())


def test_the_bundle_carries_the_counts():
    bundle = derive(load("friction"))
    roles = {s["name"]: s["role"] for s in bundle.signals}
    assert bundle.model["continuity"] == continuous_orders(bundle.model, roles)
    assert bundle.model["continuity"]["y2"] >= 3      # w2 three integrations from U
