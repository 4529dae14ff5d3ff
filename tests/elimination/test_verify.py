"""`verify`: exact reduction by the whole model's characteristic set, cross-checked numerically.

The paper's printed ARRs, eqs. (33) and (34) of "Redundancy-Aware Physics Informed Neural Networks"
(Section IV), typed in the model syntax; docs/paper.md reports these same verdicts. The paper's
ARR1 uses an undefined ``r^2``: every reasonable reading is tried.
"""
from __future__ import annotations

import pytest
import sympy as sp

from rpinn.elimination.arr import ModelError
from rpinn.elimination.model import load_model
from rpinn.elimination.verify import verify
from rpinn.systems import load

# (33) as printed, with r^2 left as a placeholder, i -> y1, w2 -> y2
ARR1 = ("Ke*y1 + (1/Ke)*(U - R*y1 - L*der(y1))*(-b1 - {r2}*alpha) - (J1/Ke)*(der(U) - R*der(y1) "
        "- L*der(y1, 2)) - y2*r1*r2*alpha")
# (33) with the sign of its last term flipped
ARR1_FLIPPED = ARR1.replace("- y2*r1*r2*alpha", "+ y2*r1*r2*alpha")
# (34) as printed
ARR2 = "-b2*y2 - J2*der(y2) + r2*alpha*(r1*(1/Ke)*(U - R*y1 - L*der(y1)) - r2*y2)"
READINGS = ["r1^2", "r2^2", "r1*r2"]


@pytest.fixture(scope="module")
def friction():
    return load("friction")


@pytest.fixture(scope="module")
def linear():
    return load("friction_linear")


@pytest.mark.parametrize("reading", READINGS)
def test_paper_arr1_as_printed_holds_for_no_reading(friction, linear, reading):
    for model in (friction, linear):
        v = verify(model, ARR1.format(r2=reading))
        assert not v.holds
        assert v.witness is not None and abs(v.witness_value) > 0


def test_paper_arr1_with_r1_and_flipped_sign_holds_for_the_linear_law(friction, linear):
    assert verify(linear, ARR1_FLIPPED.format(r2="r1^2")).holds
    assert not verify(friction, ARR1_FLIPPED.format(r2="r1^2")).holds
    for reading in ("r2^2", "r1*r2"):
        assert not verify(linear, ARR1_FLIPPED.format(r2=reading)).holds


def test_paper_arr1_printed_differs_from_the_linear_arr_by_one_term(linear):
    v = verify(linear, ARR1.format(r2="r1^2"))
    assert len(sp.Add.make_args(v.remainder)) == 1


def test_paper_arr2_holds_for_the_linear_law_only(friction, linear):
    assert verify(linear, ARR2).holds
    v = verify(friction, ARR2)
    assert not v.holds
    # the witness is a trajectory point: parameters, states and signal jets
    assert {"alpha", "b1", "i", "w1", "w2", "y1", "y1'", "y2", "y2'", "U"} <= set(v.witness)
    assert v.witness["y1"] == v.witness["i"] and v.witness["y2"] == v.witness["w2"]


def test_io_equation_of_the_model_holds(friction):
    # the squared-law MSO {e1, e3, e5, e6}: J2*w2' = r2*alpha*(r1*w1 - r2*w2)^2 - b2*w2, Ke*w1 = U - R*i - L*i'
    rel = "J2*der(y2) - r2*alpha*(r1*(U - R*y1 - L*der(y1))/Ke - r2*y2)^2 + b2*y2"
    v = verify(friction, rel)
    assert v.holds and v.witness is None and max(v.residuals) == 0.0
    assert not verify(friction, rel.replace("+ b2*y2", "- b2*y2")).holds


def test_equation_form_and_identity(friction):
    assert verify(friction, "der(y1) = der(y1)").holds
    assert verify(friction, "J2*der(y2) + b2*y2 = r2*alpha*(r1*(U - R*y1 - L*der(y1))/Ke - r2*y2)^2").holds


def test_parameter_only_relation_does_not_hold(friction):
    assert not verify(friction, "alpha - 200").holds


def test_two_compartment_literature_relation():
    m = load_model("""
name: two_compartment
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters: [a01, a21, a12]
equations:
  e1: der(x1) = -(a01 + a21)*x1 + a12*x2 + u
  e2: der(x2) = a21*x1 - a12*x2
""")
    assert verify(m, "der(y, 2) + (a01 + a21 + a12)*der(y) + a01*a12*y - a12*u - der(u)").holds
    assert not verify(m, "der(y, 2) + (a01 + a21 + a12)*der(y) + a01*a12*y - a12*u + der(u)").holds


@pytest.mark.parametrize("text, match", [
    ("y1 - w1", "w1 is an unknown"),
    ("der(w1) - y1", "w1"),
    ("alfa*y1", "did you mean 'alpha'"),
    ("y1 +* 2", "unexpected"),
])
def test_bad_relations_are_clear_errors(friction, text, match):
    with pytest.raises(ModelError, match=match) as exc:
        verify(friction, text)
    assert exc.value.where == "--arr"
    assert exc.value.fix


SQUARED_33 = ("Ke*y1 - b1*(U - R*y1 - L*der(y1))/Ke - J1*(der(U) - R*der(y1) - L*der(y1, 2))/Ke "
              "- r1*alpha*(r1*(U - R*y1 - L*der(y1))/Ke - r2*y2)^2")
SQUARED_34 = "-b2*y2 - J2*der(y2) + r2*alpha*(r1*(U - R*y1 - L*der(y1))/Ke - r2*y2)^2"


@pytest.mark.parametrize("rel", [SQUARED_33, SQUARED_34])
def test_squared_law_counterparts_hold_for_the_squared_law_only(friction, linear, rel):
    assert verify(friction, rel).holds
    assert not verify(linear, rel).holds


INDEX2 = """
name: index2
states: [x]
algebraic: [z]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = z
  e2: x = u
"""


def test_exact_verdict_stands_when_trajectories_cannot_be_sampled():
    """x = u makes the model index 2: the numeric sampler cannot draw a point, the exact test still decides."""
    from rpinn.elimination.arr import EliminationError
    m = load_model(INDEX2)
    v = verify(m, "y - u")
    assert v.holds and v.notes and "unavailable" in v.notes[0]
    with pytest.raises(EliminationError, match="no witness point"):
        verify(m, "y")
