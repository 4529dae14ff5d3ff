"""Jump conditions (learning/jump_conditions.py): the ARR integrated across an input step.

Two-compartment PK with step doses (Bellman & Astrom 1970; systems/pk_two_step.yaml): the
relation b u' + b k12 u - y'' - (k01 + k12 + k21) y' - k01 k12 y = 0 holds inside every segment
with u' = 0, which leaves b out of reach of the segments; across a step it says b [u] = [y'].
"""
from __future__ import annotations

import pytest

from rpinn.elimination import arr as A
from rpinn.learning import FitConfig, fit_model
from rpinn.learning.jump_conditions import JumpConditions
from rpinn.learning.polynomial import Polynomials

from helpers import load_system


def plan(expr, counts):
    jc = JumpConditions.__new__(JumpConditions)       # the classification needs no layout
    jc.poly, jc.counts = Polynomials([expr], {}), counts
    terms, valid = jc._plan()
    return dict(zip(jc.poly.monos, terms)), bool(valid[0])


def mono(*leaves):
    return tuple(sorted(((n, d), e) for n, d, e in leaves))


def test_impulses_bounded_terms_and_undefined_products():
    y, u = (lambda d: A.sig("y", d)), (lambda d: A.sig("u", d))
    counts = {"u": 0, "y": 1}                          # u jumps; y is continuous, y' jumps
    terms, valid = plan(A.add(u(1), A.mul(A.num(-1), y(2)), A.mul(y(0), u(1)), y(1), u(0)), counts)
    assert valid
    assert terms[mono(("u", 1, 1))][0] == "impulse"                   # [u] delta
    assert terms[mono(("y", 2, 1))][0] == "impulse"                   # [y'] delta
    assert terms[mono(("u", 1, 1), ("y", 0, 1))][0] == "impulse"      # y(t_j) [u] delta: y continuous
    assert terms[mono(("y", 1, 1))] is None and terms[mono(("u", 0, 1))] is None     # bounded
    for bad in (A.mul(y(2), u(0)), A.mul(y(2), u(1)), u(2), A.pow_(u(1), 2)):
        _, ok = plan(A.add(y(0), bad), counts)
        assert not ok, bad                             # impulse x jump, two impulses, delta', delta^2


def test_the_step_input_pk_model_gets_all_four_parameters_at_the_rpinn_stage():
    """Issue 11: 39-197 % off before (b only acts at the jumps); now every parameter is found by the
    R-PINN alone (no refinement)."""
    from rpinn.elimination.simulation import simulate
    model = load_system("pk_two_step")
    # the record this was measured on (48 h, holds 2-6 h); the zoo's default is now longer
    data = simulate(model, seed=0, t_end=48.0, dt=0.02,
                    inputs={"u": {"kind": "steps", "levels": [0, 2], "hold": [2, 6]}})
    on = fit_model(model, data, config=FitConfig(seed=0), seed=0, refine="none")    # the default recipe
    assert all(e < 0.02 for e in on.rel_errors().values()), on.table()
    # the same small recipe with and without them: b (in b*u', the impulses at the jumps) is what they
    # give (measured 2026-12-22: b 0.11 % with, 3.2 % without; before the 2-turning-point windows,
    # 39-197 % without)
    small = dict(hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=300, lbfgs_iters=600, batch_size=256)
    with_ = fit_model(model, data, config=FitConfig(**small), seed=0, refine="none").rel_errors()
    off = fit_model(model, data, config=FitConfig(**small, jump_conditions=False), seed=0, refine="none").rel_errors()
    assert off["b"] > 0.01 and off["b"] > 10 * with_["b"], (with_, off)
