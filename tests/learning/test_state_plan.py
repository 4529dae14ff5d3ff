"""Consistent-initialisation planning of the state PINN (pure AST, no torch)."""
from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination import arr as A
from rpinn.elimination.arr import signal_orders
from rpinn.learning.state_plan import degree_in, plan_initialisation
from rpinn.systems import load


def _friction_section():
    from rpinn.elimination.bridge import model_section
    return model_section(load("friction"))


def test_degree_in_counts_one_unknown_only():
    e = A.add(A.var("Fc", 0), A.mul(A.num(-1), A.par("alpha"), A.pow_(A.add(A.var("w1", 0), A.var("w2", 0)), 2)))
    assert degree_in(e, "Fc") == 1
    assert degree_in(e, "w1") == 2
    assert degree_in(e, "i") == 0
    assert degree_in(A.mul(A.var("x", 1), A.var("x", 0)), "x") == 2


def test_friction_plan_matches_the_hand_derivation():
    sec = _friction_section()
    plan = plan_initialisation(sec["equations"], sec["states"] + sec["algebraic"])
    got = [[(s.unknown, s.equation) for s in lvl] for lvl in plan.levels]
    # level 0: the outputs; level 1: w1 from (27), Ts from (29), Fc from (30b), TL from (30a);
    # (28) and (31) are left over: the redundancy that determines b1 and alpha
    assert got == [[("i", "y1"), ("w2", "y2")], [("w1", "e1"), ("Ts", "e3"), ("Fc", "e5"), ("TL", "e4")]]
    assert plan.undetermined == []
    assert not any(s.uses_parameters for lvl in plan.levels for s in lvl)
    assert sorted(set(e["name"] for e in sec["equations"]) - set(plan.used_equations)) == ["e2", "e6"]


def test_nonlinear_only_unknown_stays_undetermined():
    # y = x^2: the root is never picked silently; x is left to the physics fit
    eqs = [{"name": "y", "kind": "output", "expr": A.add(A.sig("y", 0), A.mul(A.num(-1), A.pow_(A.var("x", 0), 2)))},
           {"name": "e1", "kind": "dynamic", "expr": A.add(A.var("x", 1), A.mul(A.par("a"), A.var("x", 0)))}]
    plan = plan_initialisation(eqs, ["x"])
    assert plan.levels == []
    assert plan.undetermined == ["x"]


def test_derivative_of_a_pointwise_unknown_waits_for_the_next_level():
    # x1 = y; x2 = x1' + x1 (needs x1's network: level 1); F = u - x2' (needs x2's network: level 2)
    eqs = [{"name": "y", "kind": "output", "expr": A.add(A.sig("y", 0), A.mul(A.num(-1), A.var("x1", 0)))},
           {"name": "e1", "kind": "dynamic", "expr": A.add(A.var("x1", 1), A.var("x1", 0), A.mul(A.num(-1), A.var("x2", 0)))},
           {"name": "e2", "kind": "dynamic", "expr": A.add(A.var("x2", 1), A.var("F", 0), A.mul(A.num(-1), A.sig("u", 0)))},
           {"name": "e3", "kind": "algebraic",
            "expr": A.add(A.var("F", 0), A.mul(A.num(-1), A.par("a"), A.pow_(A.var("x2", 0), 2)))}]
    plan = plan_initialisation(eqs, ["x1", "x2", "F"])
    got = [[(s.unknown, s.equation) for s in lvl] for lvl in plan.levels]
    # F could come from e3 at level 1, but only at the guess of a (whose estimate would then start at
    # the guess): the parameter-free route e2 one level later is preferred, and e3 determines a
    assert got == [[("x1", "y")], [("x2", "e1")], [("F", "e2")]]
    assert plan.undetermined == []


def test_parameter_equation_used_when_nothing_else_reaches():
    # z appears only in e1, which has a parameter: solved at the guess, one step at a time
    eqs = [{"name": "y", "kind": "output", "expr": A.add(A.sig("y", 0), A.mul(A.num(-1), A.var("x", 0)))},
           {"name": "e1", "kind": "algebraic", "expr": A.add(A.var("z", 0), A.mul(A.num(-1), A.par("a"), A.var("x", 0)))}]
    plan = plan_initialisation(eqs, ["x", "z"])
    assert [[(s.unknown, s.equation, s.uses_parameters) for s in lvl] for lvl in plan.levels] == \
        [[("x", "y", False)], [("z", "e1", True)]]


# -- property: every plan is a valid causal order ------------------------------------------------
UNKNOWNS = ["x0", "x1", "x2", "x3"]


@st.composite
def systems(draw):
    def term():
        factors = [A.var(draw(st.sampled_from(UNKNOWNS)), draw(st.integers(0, 1)))
                   for _ in range(draw(st.integers(1, 2)))]
        if draw(st.booleans()):
            factors.append(A.par("p"))
        if draw(st.booleans()):
            factors.append(A.sig("u", 0))
        return A.mul(*factors) if len(factors) > 1 else factors[0]
    eqs = []
    for k in range(draw(st.integers(1, 5))):
        terms = [term() for _ in range(draw(st.integers(1, 3)))]
        eqs.append({"name": f"e{k}", "kind": draw(st.sampled_from(["dynamic", "algebraic", "output"])),
                    "expr": A.add(*terms, A.sig("y", 0)) if terms else A.sig("y", 0)})
    return eqs


@settings(max_examples=150, deadline=None)
@given(systems())
def test_plan_is_a_valid_causal_order(eqs):
    plan = plan_initialisation(eqs, UNKNOWNS)
    by_name = {e["name"]: e for e in eqs}
    fitted: set = set()
    seen_eq, seen_u = set(), set()
    for lvl in plan.levels:
        assert lvl, "no empty level"
        pointwise: set = set()
        for step in lvl:
            e = by_name[step.equation]["expr"]
            orders = signal_orders(e, "var")
            assert orders[step.unknown] == 0 and degree_in(e, step.unknown) == 1
            for other, k in orders.items():
                if other != step.unknown:
                    assert other in fitted or (other in pointwise and k == 0)
            assert step.equation not in seen_eq and step.unknown not in seen_u
            seen_eq.add(step.equation)
            seen_u.add(step.unknown)
            pointwise.add(step.unknown)
        fitted |= pointwise
    assert sorted(plan.undetermined) == sorted(set(UNKNOWNS) - seen_u)
    assert plan_initialisation(eqs, UNKNOWNS) == plan          # deterministic
