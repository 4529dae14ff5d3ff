"""derive(): the one entry point — bundle assembly, MSO selection, whole model, determinism, errors."""
from __future__ import annotations

import json

import pytest

from rpinn.elimination.arr import ArrBundle
from rpinn.elimination.check import check_bundle
from rpinn.elimination.derive import DEFAULT_METHOD, derive
from rpinn.elimination.arr import EliminationError, StructuralError
from rpinn.elimination.structural import msos_of
from rpinn.systems import load


@pytest.fixture(scope="module")
def linear():
    return load("friction_linear")


@pytest.fixture(scope="module")
def bundle(linear):
    return derive(linear)


def test_bundle_contents(linear, bundle):
    assert bundle.system == "friction_drive_linear" and bundle.method == DEFAULT_METHOD
    assert bundle.signals == [{"name": "y1", "role": "output"}, {"name": "y2", "role": "output"},
                              {"name": "U", "role": "input"}]
    assert bundle.parameters[0] == {"name": "alpha", "guess": 100.0, "bounds": [0.0, None], "true": 200.0}
    assert bundle.constants["Ke"] == 0.1
    msos = msos_of(linear)
    assert [a.name for a in bundle.arrs] == [f"ARR{i}" for i in range(1, len(msos) + 1)]
    for a, m in zip(bundle.arrs, msos):
        assert a.mso == m.name and a.equations == list(m.equations)
        assert a.orders == dict(sorted(m.plan.signal_orders.items()))
        assert a.faults == sorted(m.faults)
        assert set(a.parameters) <= set(m.parameters)
        assert "Derivative" not in a.text
    assert {e["name"] for e in bundle.model["equations"]} == {e.name for e in linear.equations}
    assert all(r.ok for r in check_bundle(linear, bundle).values())


def test_constants_stay_symbolic(bundle):
    text = json.dumps(bundle.arrs[4].expr)
    assert '"const": "Ke"' in text and '"0.1"' not in text


def test_byte_identical_json(linear, bundle):
    again = derive(load("friction_linear"))
    assert again.to_json() == bundle.to_json()
    assert ArrBundle.from_json(bundle.to_json()).to_json() == bundle.to_json()


@pytest.mark.parametrize("method", ["derivation", "groebner"])
def test_methods_give_the_same_bundle_relations(linear, bundle, method):
    other = derive(linear, method)
    assert [a.expr for a in other.arrs] == [a.expr for a in bundle.arrs]
    assert other.method == method


def test_single_mso(linear):
    b = derive(linear, mso="MSO5")
    assert [(a.name, a.mso) for a in b.arrs] == [("ARR5", "MSO5")]
    assert b.arrs[0].orders == {"U": 0, "y1": 1, "y2": 1}


def test_unknown_mso_names_the_choices(linear):
    with pytest.raises(StructuralError, match="MSO9") as info:
        derive(linear, mso="MSO9")
    assert "MSO1" in info.value.fix


def test_unknown_method(linear):
    with pytest.raises(EliminationError, match="unknown method 'magic'"):
        derive(linear, "magic")


def test_whole_model_two_compartment():
    b = derive("two_compartment", whole_model=True)
    assert len(b.arrs) == 1 and b.arrs[0].mso is None
    assert b.arrs[0].orders == {"u": 1, "y": 2}
    assert b.arrs[0].equations == ["e1", "e2", "y"]


def test_whole_model_refuses_a_plan_only_method(linear):
    with pytest.raises(EliminationError, match="cannot eliminate a whole model"):
        derive(linear, "derivation", whole_model=True)
    with pytest.raises(StructuralError, match="exclude"):
        derive(linear, "groebner", whole_model=True, mso="MSO1")


def test_check_flag_passes_on_true_arrs(linear):
    assert derive(linear, mso="MSO3", check=True).arrs[0].name == "ARR3"


def test_model_by_name_or_path(bundle):
    from rpinn.systems import resolve
    assert derive(str(resolve("friction_linear"))).to_json() == bundle.to_json()


# -- per-MSO independence (issue 13): dc_motor's MSO1 needs more than 5 terms, MSO2 and MSO3 do not ----

def test_one_failing_mso_does_not_hide_the_others():
    from rpinn.elimination.budget import Budget
    b = derive(load("dc_motor"), "groebner", budget=Budget(max_terms=5))
    assert [a.mso for a in b.arrs] == ["MSO2", "MSO3"]
    assert b.arrs == [a for a in derive(load("dc_motor"), "groebner").arrs if a.mso != "MSO1"]
    [f] = b.failures
    assert (f["mso"], f["method"]) == ("MSO1", "groebner")
    assert "expression size budget exceeded" in f["error"] and "--max-terms" in f["error"]
    d = json.loads(b.to_json())
    assert d["failures"] == [f]
    again = ArrBundle.from_json(b.to_json())
    assert again.failures == [f] and again.to_json() == b.to_json()


def test_no_failures_key_when_every_mso_gives_its_arr(bundle):
    assert bundle.failures == [] and "failures" not in json.loads(bundle.to_json())


def test_every_mso_failing_raises_naming_each():
    from rpinn.elimination.arr import BudgetExceededError
    from rpinn.elimination.budget import Budget
    with pytest.raises(BudgetExceededError) as info:
        derive(load("dc_motor"), "groebner", budget=Budget(max_terms=2))
    msg = str(info.value)
    assert "no MSO gave an ARR" in msg and all(f"MSO{i}:" in msg for i in (1, 2, 3))
    assert "--max-terms" in msg and "--whole-model" in msg


def test_one_mso_asked_for_keeps_its_own_error():
    from rpinn.elimination.arr import BudgetExceededError
    from rpinn.elimination.budget import Budget
    with pytest.raises(BudgetExceededError, match="groebner on MSO1: expression size budget exceeded"):
        derive(load("dc_motor"), "groebner", mso="MSO1", budget=Budget(max_terms=5))


@pytest.mark.parametrize("bad", [{"mso": "MSO1"}, "MSO1", {"mso": "MSO1", "method": "groebner", "error": 3}])
def test_bad_failures_are_refused(bundle, bad):
    from rpinn.elimination.arr import FormatError
    d = json.loads(bundle.to_json())
    d["failures"] = [bad]
    with pytest.raises(FormatError, match="bad failures"):
        ArrBundle.from_dict(d)


def test_an_mso_without_a_plan_is_one_failure_not_the_end():
    """friction's MSO1 and MSO2 need a third derivative: with --max-order 2 structural analysis finds no
    plan for them, and the other MSOs are still derived (this aborted the whole run before)."""
    from rpinn.elimination.budget import Budget
    b = derive(load("friction"), "groebner", mso=["MSO1", "MSO3", "MSO5"], budget=Budget(max_order=2))
    assert [a.mso for a in b.arrs] == ["MSO3", "MSO5"]
    [f] = b.failures
    assert (f["mso"], f["method"]) == ("MSO1", "structure")
    assert "no differentiation plan with at most 2 derivatives" in f["error"] and "--max-order" in f["error"]
    with pytest.raises(EliminationError, match="at most 2 derivatives") as info:
        derive(load("friction"), "groebner", mso="MSO1", budget=Budget(max_order=2))
    assert "MSO1" in str(info.value)
