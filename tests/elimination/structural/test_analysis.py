"""Model-level structural analysis: the bundled literature systems and the public API."""
from __future__ import annotations

import json

import pytest

from rpinn.elimination.arr import BudgetExceededError, StructuralError
from rpinn.elimination.methods.base import Budget
from rpinn.elimination.model import load_model
from rpinn.elimination.structural import analyse, msos_of, plan_for
from rpinn.elimination.structural.plan import prolonged_structure
from rpinn.elimination.structural.analysis import differential_structure
from rpinn.systems import load

# The R-PINN paper's friction drive (Section IV, eqs. (27)-(32)), with outputs y1 = i, y2 = w2:
# redundancy 2 and six MSOs; highest derivative of each known signal per MSO (issue 2), keyed by
# the equations the MSO does without (exactly one MSO lacks each of these sets).
FRICTION_ORDERS = {
    ("e1",): {"y1": 0, "y2": 2},
    ("e2",): {"U": 0, "y1": 1, "y2": 1},
    ("e3", "e5"): {"U": 1, "y1": 2, "y2": 0},
    ("e6",): {"U": 1, "y1": 2, "y2": 1},
    ("y1",): {"U": 0, "y2": 3},
    ("y2",): {"U": 2, "y1": 3},
}
ALL = ("e1", "e2", "e3", "e4", "e5", "e6", "y1", "y2")


@pytest.fixture(scope="module")
def friction():
    return analyse(load("friction"))


def test_friction_redundancy_and_orders(friction):
    assert friction.redundancy == 2
    assert len(friction.msos) == 6
    for without, orders in FRICTION_ORDERS.items():
        (m,) = [m for m in friction.msos if not set(without) & set(m.equations)]
        assert m.plan.signal_orders == orders, without


def test_friction_worked_example_without_y1(friction):
    # y2 gives w2's jets, e3 Ts, e5 Fc, e6 w1, e4 TL, e2 i; e1 needs i', so e2 is differentiated
    # once, e4 once, e3/e5/e6 twice and y2 three times: 18 prolonged equations, 17 unknown jets
    m = next(m for m in friction.msos if "y1" not in m.equations)
    assert m.plan.equation_orders == {"e1": 0, "e2": 1, "e3": 2, "e4": 1, "e5": 2, "e6": 2, "y2": 3}
    s = prolonged_structure(differential_structure(load("friction")), m.plan.jets)
    assert (len(s.equations), len(s.variables)) == (18, 17)
    assert m.plan.unknown_orders == {"i": 1, "w1": 2, "w2": 3, "TL": 1, "Ts": 2, "Fc": 2}
    assert m.plan.residual == "e1"


def test_friction_parameters_faults_names(friction):
    names = [m.name for m in friction.msos]
    assert names == [f"MSO{i}" for i in range(1, 7)]
    def without(*eqs):
        (m,) = [m for m in friction.msos if not set(eqs) & set(m.equations)]
        return m
    assert without("e2").parameters == ("alpha",)       # b1 enters only e2
    assert without("e6").parameters == ("b1",)          # alpha enters only e6
    assert without("e1").faults == ("f2", "f3", "f4", "f5")
    assert friction.fault_signature["f1"] == [m.name for m in friction.msos if "e1" in m.equations]
    assert friction.detectable == ("f1", "f2", "f3", "f4", "f5")
    assert friction.isolability == {f: [] for f in ("f1", "f2", "f3", "f4", "f5")}


def test_to_dict_is_json_with_the_issue_keys(friction):
    d = json.loads(json.dumps(friction.to_dict()))
    assert d["system"] == "friction_drive" and d["redundancy"] == 2
    assert set(d["msos"][0]) >= {"name", "equations", "orders", "parameters", "faults"}
    assert "isolability" in d and d["dm"]["over"]["variables"] == ["i", "w1", "w2", "TL", "Ts", "Fc"]


def test_three_tank_has_six_msos():
    # Frisk, Krysander, Jung (2017): three-tank system with sensors on p1, q2 and q0
    r = analyse(load("three_tank"))
    assert r.redundancy == 2 and len(r.msos) == 6
    assert r.isolability["fV2"] == ["fT3", "fV3"]


def test_two_compartment_orders():
    # Bellman and Astrom (1970): y'' + (a01 + a21 + a12) y' + a01 a12 y = u' + a12 u
    (m,) = msos_of(load("two_compartment"))
    assert m.equations == ("e1", "e2", "y") and m.plan.signal_orders == {"u": 1, "y": 2}
    assert m.parameters == ("a01", "a12", "a21")


def test_dc_motor_unknown_load_is_just_determined():
    r = analyse(load("dc_motor"))
    assert r.dm.just_equations == ("e2", "e4") and r.dm.just_variables == ("Tm", "Tl")
    assert r.redundancy == 2
    assert [m.equations for m in r.msos] == [("e1", "e3", "yi", "yT"), ("e1", "yi", "yw"), ("e3", "yw", "yT")]
    assert r.isolability["fR"] == ["fi"] and r.isolability["fw"] == []


NO_REDUNDANCY = """
name: plain
states: [x]
algebraic: [z]
inputs: [u]
outputs: {y: x + z}
equations:
  e1: der(x) = u*z
"""


def test_no_redundancy_is_a_report_not_an_error():
    r = analyse(load_model(NO_REDUNDANCY))
    assert r.redundancy == 0 and r.msos == () and r.dm.just_equations == ("e1", "y")
    with pytest.raises(StructuralError, match="not structurally over-determined"):
        plan_for(load_model(NO_REDUNDANCY), ["e1", "y"])


def test_plan_for_checks_its_set():
    model = load("friction")
    with pytest.raises(StructuralError, match="redundancy 2, not 1"):
        plan_for(model, list(ALL))
    with pytest.raises(StructuralError, match="no equation named 'e9'") as exc:
        plan_for(model, ["e1", "e9"])
    assert exc.value.file and exc.value.fix
    mso = next(m for m in msos_of(model) if "y1" not in m.equations)
    assert plan_for(model, mso.equations) == mso.plan
    # a redundancy-one set with an extra just-determined equation: planned on its MSO
    plan = plan_for(load("dc_motor"), ["e1", "yi", "yw", "e2"])
    assert set(plan.equation_orders) == {"e1", "yi", "yw"}


def test_order_budget_names_the_mso():
    with pytest.raises(BudgetExceededError, match="at most 2 derivatives") as exc:
        msos_of(load("friction"), Budget(max_order=2))
    assert "MSO1" in exc.value.where and exc.value.file and "MSO1" in str(exc.value)


def test_an_mso_without_a_plan_stays_in_the_report():
    """With --max-order 2 friction's MSO1 and MSO2 have no plan: the report lists them with the reason,
    the other MSOs with their plans, and the fault signature is unchanged (it depends on equations)."""
    full = analyse(load("friction"))
    short = analyse(load("friction"), Budget(max_order=2))
    assert [n for n, _e, _r in short.unplanned] == ["MSO1", "MSO2"]
    assert [m.name for m in short.msos] == ["MSO3", "MSO4", "MSO5", "MSO6"]
    assert short.fault_signature == full.fault_signature and full.unplanned == ()
    d = short.to_dict()
    assert [u["name"] for u in d["unplanned"]] == ["MSO1", "MSO2"] and "unplanned" not in full.to_dict()
    assert "at most 2 derivatives" in d["unplanned"][0]["error"]
    text = short.to_text()
    assert "MSO sets: 6" in text and "  MSO1: {e1, e2, e3, e4, e5, e6, y1}\n    no differentiation plan" in text
