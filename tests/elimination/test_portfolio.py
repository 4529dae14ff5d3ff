"""``--method auto`` (issue 13 item 2): the portfolio's order, budget shares, fall-back and provenance."""
from __future__ import annotations

import json

import pytest

from helpers import ALL_SYSTEMS, assert_equal_up_to_constant, golden, load_system

from rpinn.elimination.arr import ArrBundle, BudgetExceededError, EliminationError
from rpinn.elimination.budget import Budget, Clock
from rpinn.elimination.derive import derive
from rpinn.elimination.methods import REGISTRY, Derivation, Groebner, Ritt
from rpinn.elimination.methods.base import EliminationProblem, method_named
from rpinn.elimination.methods.portfolio import OPT_IN, Features, Portfolio, estimate, features, shares
from rpinn.elimination.structural import msos_of


#: the default portfolio's methods (``interpolation`` is opt-in)
METHODS = tuple(m for m in sorted(REGISTRY) if m not in OPT_IN)


def problem(system, name):
    model = load_system(system)
    m = {m.name: m for m in msos_of(model)}[name]
    return EliminationProblem(model, m.name, m.equations, m.plan)


def test_auto_is_the_default_and_gives_the_single_methods_arrs():
    model = load_system("dc_motor")
    auto = derive(model)
    assert auto.method == "auto" and auto.provenance["method"] == "auto"
    assert auto.provenance["options"]["methods"] == list(METHODS)
    for name in METHODS:
        assert [a.expr for a in derive(model, name).arrs] == [a.expr for a in auto.arrs]
    assert all(a.method in REGISTRY and a.attempts == [] for a in auto.arrs)
    d = json.loads(auto.to_json())
    assert [a["method"] for a in d["arrs"]] == [a.method for a in auto.arrs]
    assert ArrBundle.from_json(auto.to_json()).to_json() == auto.to_json()


def test_a_single_method_bundle_is_unchanged():
    """--method NAME writes no per-ARR method (the bundle's method says it all)."""
    d = json.loads(derive(load_system("dc_motor"), "groebner").to_json())
    assert d["method"] == "groebner" and all("method" not in a and "attempts" not in a for a in d["arrs"])


def test_a_failing_method_falls_back_to_the_next_and_says_so(monkeypatch):
    """The first method of the order refuses: the next gives the ARR, and the ARR records both."""
    model = load_system("dc_motor")
    order = [m.name for m, _c in Portfolio().order(problem("dc_motor", "MSO1"))]

    def refuse(self, problem, budget=Budget()):
        raise EliminationError("refused for the test", where=problem.name, fix="try another --method")

    monkeypatch.setattr(REGISTRY[order[0]], "eliminate", refuse)
    b = derive(model, mso="MSO1")
    (arr,) = b.arrs
    assert arr.method == order[1]
    assert arr.attempts == [{"method": order[0], "error": "refused for the test — try another --method"}]
    assert arr.expr == derive(model, order[1], mso="MSO1").arrs[0].expr
    again = ArrBundle.from_json(b.to_json())
    assert again.arrs[0].method == order[1] and again.arrs[0].attempts == arr.attempts


def test_an_mso_no_method_solves_is_one_failure_naming_every_attempt(monkeypatch):
    model = load_system("dc_motor")
    for cls in (Derivation, Groebner, Ritt):
        original = cls.eliminate

        def refuse(self, problem, budget=Budget(), _original=original):
            if problem.name == "MSO1":
                raise EliminationError(f"{self.name} refuses MSO1", where=problem.name, fix="try another --method")
            return _original(self, problem, budget)

        monkeypatch.setattr(cls, "eliminate", refuse)
    b = derive(model)
    assert [a.mso for a in b.arrs] == ["MSO2", "MSO3"]
    [f] = b.failures
    assert (f["mso"], f["method"]) == ("MSO1", "auto")
    assert sorted(t["method"] for t in f["attempts"]) == list(METHODS)
    for name in METHODS:
        assert f"{name} refuses MSO1" in f["error"]
    with pytest.raises(EliminationError, match="no method of the portfolio succeeded") as info:
        derive(model, mso="MSO1")
    assert "try another --method" not in str(info.value)  # every method was tried


def test_whole_model_portfolio_tries_the_complete_method_first():
    model = load_system("two_compartment")
    order = [m.name for m, _c in Portfolio().order(EliminationProblem(model, "model", ("e1", "e2", "y")))]
    assert order == ["ritt", "groebner"]
    b = derive(model, whole_model=True)
    assert b.method == "auto" and [a.method for a in b.arrs] == ["ritt"]
    assert [a.expr for a in b.arrs] == [a.expr for a in derive(model, "ritt", whole_model=True).arrs]


def test_the_cost_estimate_follows_degrees_and_sizes():
    linear = Features(unknown_jets=10, known=8, degrees=(1,) * 11)
    quadratic = Features(unknown_jets=10, known=8, degrees=(2,) * 6 + (1,) * 5)
    for m in ("groebner", "derivation", "ritt"):
        assert estimate(m, quadratic) > estimate(m, linear) + 1
    # more unknowns, same degrees: the Macaulay matrix grows, groebner's estimate with it
    wide = Features(unknown_jets=30, known=8, degrees=(2,) * 6 + (1,) * 25)
    assert estimate("groebner", wide) > estimate("groebner", quadratic)
    # many quadratic equations: the Bézout bound explodes, the resultant chains' estimates first
    many = Features(unknown_jets=35, known=13, degrees=(2,) * 29 + (1,) * 7)
    assert estimate("derivation", many) > 9 and estimate("ritt", many) == estimate("derivation", many)
    assert estimate("groebner", many) < estimate("derivation", many) - 10


def test_the_order_is_read_from_the_prolonged_system():
    f = features(problem("friction_linear", "MSO1"), Clock(Budget(), "t"))
    assert f.degrees == (1,) * 15 and f.unknown_jets == 14
    # a linear system: every estimate within a decade, the preference decides
    assert [m.name for m, _c in Portfolio().order(problem("friction_linear", "MSO1"))] == \
        ["groebner", "ritt", "derivation"]
    f = features(problem("friction", "MSO2"), Clock(Budget(), "t"))
    assert sorted(f.degrees, reverse=True)[:3] == [2, 2, 2]
    costs = dict((m.name, c) for m, c in Portfolio().order(problem("friction", "MSO2")))
    assert costs == {m: estimate(m, f) for m in METHODS}


def test_budget_shares():
    assert shares(60, 3, 0) == 30 and shares(30, 3, 1) == 15 and shares(15, 3, 2) == 15
    assert shares(10, 1, 0) == 10 and shares(10, 2, 0) == pytest.approx(20 / 3)


def test_auto_and_unknown_names():
    assert isinstance(method_named("auto"), Portfolio) and isinstance(method_named(None), Portfolio)
    with pytest.raises(EliminationError, match="use one of auto, derivation, groebner, interpolation, ritt"):
        method_named("magic")
    with pytest.raises(EliminationError, match="unknown method 'magic' in the portfolio"):
        Portfolio(["groebner", "magic"])


def test_every_method_out_of_time_is_a_budget_error():
    with pytest.raises(BudgetExceededError, match="no method of the portfolio succeeded") as info:
        derive(load_system("friction"), mso="MSO2", budget=Budget(seconds=0.05))
    assert "--budget-seconds" in info.value.fix and "--method" not in info.value.fix


@pytest.mark.parametrize("system", ALL_SYSTEMS)
def test_auto_gives_the_golden_relations(system):
    """The default changed from groebner to auto: on every bundled system the relations are the golden
    ones (what learn and residuals consume), each from a registered method. (Every MSO named: the
    identifiability section, unchanged by the method, is left out to keep this quick.)"""
    model = load_system(system)
    want = golden(system, "groebner")
    got = derive(model, mso=[m.name for m in msos_of(model)])
    assert [a.name for a in got.arrs] == [a["name"] for a in want["arrs"]]
    for g, w in zip(got.arrs, want["arrs"]):
        assert g.method in REGISTRY and g.attempts == []
        assert (g.equations, g.orders, g.parameters, g.faults, g.mso) == \
            (w["equations"], w["orders"], w["parameters"], w["faults"], w.get("mso"))
        assert_equal_up_to_constant(g.expr, w["expr"], what=f"{system}/auto/{w['name']}")


def test_a_bad_per_arr_method_is_a_format_error():
    from rpinn.elimination.arr import FormatError
    d = json.loads(derive(load_system("two_compartment")).to_json())
    assert d["arrs"][0]["method"] in REGISTRY and d["arrs"][0]["attempts"] == []
    for bad in ({"method": 3}, {"attempts": "groebner failed"}, {"attempts": [{"method": "ritt"}]}):
        broken = json.loads(json.dumps(d))
        broken["arrs"][0].update(bad)
        with pytest.raises(FormatError, match="ARR1 has a bad method or attempts"):
            ArrBundle.from_dict(broken)
