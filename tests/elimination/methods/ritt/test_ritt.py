"""The Ritt–Wu characteristic-set method: literature io-equations, vanishing on trajectories, budgets."""
from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpinn.elimination.canonical import canonical, same_up_to_factor
from rpinn.elimination.check import vanishes
from rpinn.elimination.arr import BudgetExceededError, EliminationError
from rpinn.elimination.jets import constant, jet
from rpinn.elimination.methods.base import REGISTRY, Budget, EliminationProblem
from rpinn.elimination.methods.ritt import Ritt
from rpinn.elimination.model import load_model
from rpinn.systems import load

MODELS = Path(__file__).resolve().parents[4] / "bench" / "models"


def whole(model):
    return EliminationProblem(model, "whole model", tuple(e.name for e in model.equations), None)


def test_registered_and_whole_model():
    assert REGISTRY["ritt"] is Ritt
    assert Ritt.whole_model is True


def test_two_compartment_literature_io_equation():
    """Bellman & Åström, Math. Biosci. 7 (1970) 329–339; Meshkat, Sullivant & Eisenberg,
    Bull. Math. Biol. 77 (2015) 1620–1651: y'' + (a01 + a21 + a12) y' + a01 a12 y - a12 u - u' = 0."""
    m = load("two_compartment")
    (rel,) = Ritt().eliminate(whole(m))
    a01, a21, a12 = (constant(n) for n in ("a01", "a21", "a12"))
    y, u = (lambda k: jet("y", k)), (lambda k: jet("u", k))
    ref = y(2) + (a01 + a21 + a12) * y(1) + a01 * a12 * y(0) - a12 * u(0) - u(1)
    assert same_up_to_factor(rel, ref, m.signals)


def test_lotka_volterra_io_equation_by_hand():
    """x1' = a x1 - b x1 x2 + u, x2' = -c x2 + d x1 x2, y = x1. Solving the first equation for x2
    and substituting into the second (done by hand, times b y^2):
    y (a y' + u' - y'') - y' (a y + u - y') = y (a y + u - y') (d y - c)."""
    m = load_model(MODELS / "lotka_volterra.yaml")
    (rel,) = Ritt().eliminate(whole(m))
    a, c, d = (constant(n) for n in "acd")
    y0, y1, y2 = (jet("y", k) for k in range(3))
    u0, u1 = jet("u", 0), jet("u", 1)
    ref = y0 * (a * y1 + u1 - y2) - y1 * (a * y0 + u0 - y1) - y0 * (a * y0 + u0 - y1) * (d * y0 - c)
    assert same_up_to_factor(rel, ref, m.signals)


@pytest.mark.parametrize("system", ["friction", "friction_linear"])
def test_friction_io_equations_vanish_on_trajectories(system):
    m = load(system)
    rels = Ritt().eliminate(whole(m))
    assert len(rels) == 2  # two outputs, three states: redundancy 2
    for rel in rels:
        res = vanishes(m, rel)
        assert res.holds, res
        assert res.ok, res.sensitive  # and it is sensitive to every parameter it involves
        assert not ({"i", "w1", "w2", "TL", "Ts", "Fc"} & {s.name for s in rel.free_symbols})


def test_squared_law_is_not_solved_for_a_root():
    """w1 enters Fc = alpha*(r1*w1 - r2*w2)^2 quadratically: the relation must hold for both signs of
    the slip, so it vanishes at every sampled point (random states of both signs)."""
    m = load("friction")
    rels = Ritt().eliminate(EliminationProblem(m, "MSO", ("e1", "e3", "e5", "e6", "y1", "y2")))
    (rel,) = rels
    assert vanishes(m, rel, seed=11, points=6).holds
    # the slip appears squared: degree 2 in y1' (from w1 = (U - R*i - L*i')/Ke)
    assert sp.Poly(rel, jet("y1", 1)).degree() == 2


def test_per_mso_linear_arr_by_hand():
    """e1, e2, e3, e4, e5 with y1, y2 (Fc eliminated between TL and Ts, w1 from e1): by hand,
    r2*(Ke*i - b1*w1 - J1*w1') + r1*(-b2*w2 - J2*w2') = 0 with Ke*w1 = U - R*i - L*i'."""
    m = load("friction")
    (rel,) = Ritt().eliminate(EliminationProblem(m, "MSO3", ("e1", "e2", "e3", "e4", "e5", "y1", "y2")))
    c = {n: constant(n) for n in ("Ke", "b1", "J1", "b2", "J2", "r1", "r2", "R", "L")}
    i0, i1, i2 = (jet("y1", k) for k in range(3))
    w2, w2d = jet("y2", 0), jet("y2", 1)
    U, Ud = jet("U", 0), jet("U", 1)
    w1 = (U - c["R"] * i0 - c["L"] * i1) / c["Ke"]
    w1d = (Ud - c["R"] * i1 - c["L"] * i2) / c["Ke"]
    ref = c["r2"] * (c["Ke"] * i0 - c["b1"] * w1 - c["J1"] * w1d) + c["r1"] * (-c["b2"] * w2 - c["J2"] * w2d)
    ref = sp.numer(sp.together(ref))
    assert same_up_to_factor(rel, ref, m.signals)


def test_names_that_clash_with_sympy():
    m = load_model(MODELS / "seir.yaml")  # S, E, I, N, beta, gamma
    (rel,) = Ritt().eliminate(whole(m))
    names = {s.name for s in rel.free_symbols}
    assert {"beta", "gamma", "N"} <= names
    assert not names & {"S", "E", "R"}
    assert vanishes(m, rel).holds


@pytest.mark.parametrize("system", ["friction", "friction_linear"])
def test_canonical_and_deterministic(system):
    m = load(system)
    a = Ritt().eliminate(whole(m))
    b = Ritt().eliminate(whole(m))
    assert [str(x) for x in a] == [str(x) for x in b]
    for x in a:
        assert canonical(x, m.signals) == x


def test_factor_stripping_removes_the_separant_factor():
    """Without factoring, the MSO {e1, e2, e4, e6} relation carries the reduced separant of e6 (the
    slip r1*w1 - r2*w2 written in outputs) as an extra factor."""
    m = load("friction")
    p = EliminationProblem(m, "MSO1", ("e1", "e2", "e4", "e6", "y1", "y2"))
    (plain,) = Ritt(factor=False).eliminate(p)
    (stripped,) = Ritt().eliminate(p)
    Ke, r1, r2, R, L = (constant(n) for n in ("Ke", "r1", "r2", "R", "L"))
    slip = Ke * r2 * jet("y2") + L * r1 * jet("y1", 1) + R * r1 * jet("y1") - r1 * jet("U")
    assert same_up_to_factor(plain, sp.expand(stripped * slip), m.signals)
    assert vanishes(m, stripped).holds


def test_time_budget():
    with pytest.raises(BudgetExceededError, match="time budget"):
        Ritt().eliminate(whole(load("friction")), Budget(seconds=0.0))


def test_size_budget():
    with pytest.raises(BudgetExceededError, match="expression size budget exceeded") as exc:
        Ritt().eliminate(whole(load("friction")), Budget(max_terms=5))
    assert "ritt" in exc.value.where


def test_order_budget():
    with pytest.raises(BudgetExceededError, match="prolongation order budget"):
        Ritt().eliminate(whole(load("two_compartment")), Budget(max_order=0))


def test_inconsistent_equations():
    m = load_model("""
name: contradiction
algebraic: [z]
outputs: {y: z}
parameters: [p]
equations:
  e1: z = p
  e2: z = p + 1
""")
    with pytest.raises(EliminationError, match="inconsistent"):
        Ritt().eliminate(whole(m))


def _linear_model(a, b, c):
    eqs = {}
    for i in range(2):
        rhs = " + ".join(f"({a[i][j]})*x{j + 1}" for j in range(2)) + f" + ({b[i]})*u"
        eqs[f"e{i + 1}"] = f"der(x{i + 1}) = {rhs}"
    out = " + ".join(f"({c[j]})*x{j + 1}" for j in range(2))
    return load_model({"name": "linear", "states": ["x1", "x2"], "inputs": ["u"], "outputs": {"y": out},
                       "equations": eqs})


ints = st.integers(-3, 3)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(a=st.lists(st.lists(ints, min_size=2, max_size=2), min_size=2, max_size=2),
       b=st.lists(ints, min_size=2, max_size=2), c=st.lists(ints, min_size=2, max_size=2))
def test_linear_systems_give_the_transfer_function(a, b, c):
    """For an observable, controllable x' = A x + b u, y = c x, the io-equation is
    det(D - A) y = c adj(D - A) b u (Kalman; the transfer function's numerator and denominator)."""
    A, B, C = sp.Matrix(a), sp.Matrix(b), sp.Matrix([c])
    obs = sp.Matrix.vstack(C, C * A).rank() == 2
    ctr = sp.Matrix.hstack(B, A * B).rank() == 2
    if not (obs and ctr):
        return
    s = sp.Symbol("s")
    den = sp.Poly((s * sp.eye(2) - A).det(), s)
    num = sp.Poly(sp.expand((C * (s * sp.eye(2) - A).adjugate() * B)[0]), s)
    ref = sum(co * jet("y", k) for (k,), co in den.terms()) - sum(co * jet("u", k) for (k,), co in num.terms())
    m = _linear_model(a, b, c)
    (rel,) = Ritt().eliminate(whole(m))
    assert same_up_to_factor(rel, ref, m.signals)


def test_a_step_that_cannot_finish_in_time_is_refused(monkeypatch):
    """FLINT multiplications cannot be interrupted: the budget refuses them before they start."""
    import rpinn.elimination.methods.ritt.method as ritt_module
    monkeypatch.setattr(ritt_module, "PRODUCTS_PER_SECOND", 1e-3)
    with pytest.raises(BudgetExceededError, match="pseudo-division step"):
        Ritt().eliminate(whole(load("friction")), Budget(seconds=5))


def test_no_redundancy_is_a_clear_error():
    m = load("friction")
    with pytest.raises(EliminationError, match="no element free of unknowns"):
        Ritt().eliminate(EliminationProblem(m, "just-determined", ("e1", "e2", "e3", "e4", "e5", "e6")))
