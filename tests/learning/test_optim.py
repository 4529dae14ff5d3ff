"""The training loops' guards (learning/optim.py)."""
from __future__ import annotations

import math

import pytest
import torch

from rpinn.elimination.arr import TrainingError
from rpinn.learning.optim import Trainer


def _trainer(p):
    return Trainer([p], lambda: {"p": float(p.detach())}, {})


@pytest.mark.parametrize("uphill", [math.inf, math.nan, 1e300])
def test_lbfgs_steps_back_from_a_line_search_trial_that_is_not_finite(uphill):
    # a pseudo-Huber loss sqrt(1 + (p - 3)^2) that "explodes" beyond p = 4: from p = 0 the flat tails make
    # L-BFGS's second trial land at p = 5.46. Left to the strong Wolfe search, the cubic interpolation on
    # that value gives a NaN step and the stage dies; with the wall the search shrinks the step instead
    p = torch.zeros((), dtype=torch.float64, requires_grad=True)

    def loss():
        f = torch.sqrt(1.0 + (p - 3.0) ** 2)
        if float(p.detach()) > 4.0:
            f = f + uphill
        return f, {}
    t = _trainer(p)
    t.lbfgs("L-BFGS", loss, iters=50, tol=1e-12, patience=2)
    assert abs(float(p.detach()) - 3.0) < 1e-6
    assert all(math.isfinite(v) for v in t.history["loss"])


def test_lbfgs_stage_that_cannot_leave_nan_stops_with_the_last_good_state():
    p = torch.ones((), dtype=torch.float64, requires_grad=True)
    calls = [0]

    def loss():
        calls[0] += 1
        return (p * math.nan if calls[0] > 1 else (p - 3.0) ** 2), {}
    t = _trainer(p)
    with pytest.raises(TrainingError, match="not finite") as e:
        t.lbfgs("L-BFGS", loss, iters=25, tol=1e-12, patience=2)
    assert e.value.last_good == {"p": 1.0}
    assert float(p.detach()) == 1.0


def test_a_variable_projected_when_the_trainer_was_built_is_trained_once_added():
    """A relation re-normalised after the warm-up switches variable projection off: the parameter
    variable, built without gradient, must join the trainer (``train_also``), else no stage moves it."""
    w = torch.zeros((), dtype=torch.float64, requires_grad=True)
    p = torch.zeros((), dtype=torch.float64, requires_grad=False)
    t = Trainer([w, p], lambda: {"p": float(p.detach())}, {})

    def loss():
        return (w - 1.0) ** 2 + (p - 3.0) ** 2, {}
    t.lbfgs("before", loss, iters=20, tol=1e-14, patience=2)
    assert float(p.detach()) == 0.0                    # not a trained variable yet
    t.train_also(p)
    t.train_also(p)                                    # once only
    assert sum(q is p for q in t.params) == 1
    t.lbfgs("after", loss, iters=20, tol=1e-14, patience=2)
    assert abs(float(p.detach()) - 3.0) < 1e-6


def _drifting(p, rate):
    """A loss whose minimum L-BFGS approaches slowly: p follows a target that moves by ``rate`` (relative)
    per call, so the estimate keeps moving as long as the target does."""
    state = {"target": 1.0, "calls": 0}

    def loss():
        state["calls"] += 1
        if state["calls"] % 5 == 0:
            state["target"] *= 1.0 + rate
        return 1.0 + (p - state["target"]) ** 2, {}
    return loss


@pytest.mark.parametrize("rate, extended", [(1e-2, True), (1e-7, False)])
def test_lbfgs_is_extended_only_while_the_estimates_still_move(rate, extended):
    p = torch.ones((), dtype=torch.float64, requires_grad=True)
    t = _trainer(p)
    t.lbfgs("joint L-BFGS", _drifting(p, rate), iters=300, tol=0.0, patience=3, per_epoch=25,
            param_tol=1e-9, scales={"p": 1.0}, extend=200, extend_tol=1e-3)
    assert (t.extended > 0) is extended
    assert t.extended <= 200 and t.epoch == 300 // 25 + t.extended // 25
