"""End-to-end R-PINN fits on the first-order lag y' + a*y - b*u = 0 (exact data, float64, seconds)."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from rpinn.elimination.arr import DataError, TrainingError
from rpinn.learning import FitConfig, fit, paper

from learning_fixtures import TRUE_A, TRUE_B, lag_bundle, lag_data

SMALL = dict(hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=100, epochs=10, lbfgs_iters=200, batch_size=128)


def test_rpinn_recovers_lag_parameters(bundle, data):
    r = fit(bundle, data, FitConfig(**SMALL))
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 1e-2
    assert abs(r.estimates["b"] - TRUE_B) / TRUE_B < 1e-2
    assert r.outcome["segments_used"] == 2                      # split at the input jump
    assert r.outcome["variable_projection"] is True
    assert r.outcome["arr_evaluation"] == "monomial basis"
    d = r.to_dict()
    assert set(d) == {"parameters", "seconds", "epochs", "history", "config", "outcome", "reported", "reason", "warnings",
                      "identifiable_combinations", "refinement", "identifiability"}
    assert set(d["parameters"]["a"]) >= {"estimate", "identifiable", "status", "std_error", "rpinn_estimate"}
    assert d["parameters"]["a"]["true"] == TRUE_A
    assert math.isclose(d["parameters"]["a"]["rel_error"], abs(r.estimates["a"] - TRUE_A) / TRUE_A)
    assert len(d["history"]["loss"]) == d["epochs"] == r.epochs
    json.loads(r.to_json())
    np.testing.assert_allclose(r.fitted["y"], data.outputs["y"], atol=2e-3)
    assert r.outcome["surrogate_misfit"] == {"y": None, "u": None}   # exact data: no noise to compare with
    assert r.outcome["final_reduced_solve"] is False and r.outcome["joint_extended"] == 0


def test_a_relation_not_affine_ends_with_the_reduced_solve(data):
    """``y' + a y - a c u`` (c = b / a: the product a c makes it non-affine) is fitted by gradient steps on
    the parameters; the stage ends with the reduced solve on the final networks (outcome says so), and
    the estimates are the lag's; the affine form has no such step (variable projection already is one)."""
    from rpinn.elimination import arr as A
    b = lag_bundle()
    expr = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.par("a"), A.par("c"), A.sig("u", 0)))
    bundle = A.ArrBundle(system="lag", method="hand", signals=b.signals,
                         parameters=[{"name": "a", "guess": 1.0, "bounds": [0.0, None], "true": TRUE_A},
                                     {"name": "c", "guess": 1.0, "bounds": [0.0, None], "true": TRUE_B / TRUE_A}],
                         constants={}, arrs=[A.Arr(name="ARR1", equations=["e1", "y"], expr=expr)])
    r = fit(bundle, data, FitConfig(**SMALL))
    assert r.outcome["variable_projection"] is False and r.outcome["final_reduced_solve"] is True
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 1e-2
    assert abs(r.estimates["c"] - TRUE_B / TRUE_A) / (TRUE_B / TRUE_A) < 1e-2


def test_surrogate_misfit_is_measured_against_the_records_noise_level():
    """About 1 when the networks fit a noisy record to its noise; far above 1 when they cannot (a
    network of two units, barely trained): the diagnostic of a biased R-PINN stage (docs/learning.md)."""
    noisy = lag_data(noise=2e-3, seed=1)
    good = fit(lag_bundle(), noisy, FitConfig(**SMALL)).outcome["surrogate_misfit"]["y"]
    poor = fit(lag_bundle(), noisy, FitConfig(**{**SMALL, "hidden": (2,), "warmup_epochs": 1, "warmup_lbfgs": 0,
                                                   "lbfgs_iters": 0, "epochs": 1})).outcome["surrogate_misfit"]["y"]
    assert 0.8 < good < 1.3 and poor > 3.0


def test_closure_fallback_fits_the_same(bundle, data, monkeypatch):
    # an ARR past the expansion budget is evaluated by the closures: same fit, to rounding-level path noise
    import rpinn.learning.polynomial as P
    cfg = FitConfig(**{**SMALL, "warmup_lbfgs": 25, "lbfgs_iters": 25})
    fast = fit(bundle, data, cfg)
    monkeypatch.setattr(P, "MAX_TERMS", 1)
    slow = fit(bundle, data, cfg)
    assert slow.outcome["arr_evaluation"] == "closures"
    for n in ("a", "b"):
        assert math.isclose(slow.estimates[n], fast.estimates[n], rel_tol=1e-6)


def test_gradient_path_without_variable_projection(bundle, data):
    r = fit(bundle, data, FitConfig(**{**SMALL, "varpro": False, "epochs": 40, "lbfgs_iters": 400}))
    assert r.outcome["variable_projection"] is False
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 2e-2
    assert abs(r.estimates["b"] - TRUE_B) / TRUE_B < 2e-2


def test_same_seed_same_result(bundle, data):
    cfg = FitConfig(**{**SMALL, "warmup_lbfgs": 25, "lbfgs_iters": 25})
    a, b = fit(bundle, data, cfg), fit(bundle, data, cfg)
    assert a.estimates == b.estimates
    assert a.history["loss"] == b.history["loss"]
    c = fit(bundle, data, FitConfig(**{**SMALL, "warmup_lbfgs": 25, "lbfgs_iters": 25, "seed": 1}))
    assert c.history["loss"] != a.history["loss"]


def test_autograd_engine_gives_the_same_fit(bundle, data):
    cfg = dict(SMALL, warmup_epochs=3, warmup_lbfgs=0, epochs=2, lbfgs_iters=0)
    a = fit(bundle, data, FitConfig(**cfg, engine="taylor"))
    b = fit(bundle, data, FitConfig(**cfg, engine="autograd"))
    assert np.allclose(a.history["loss"], b.history["loss"], rtol=1e-9)


def test_paper_config_runs_and_reports(bundle, data):
    cfg = paper(epochs=2, batches_per_epoch=5, hidden=(8, 4))
    r = fit(bundle, data, cfg)
    assert r.config["paper"] is True and r.outcome["segments_used"] == 1
    assert r.config["residual"] == "square_of_sum"
    assert r.epochs == 2 and np.isfinite(r.estimates["a"])


def test_unlearnable_parameter_is_warned(data):
    b = lag_bundle()
    b.parameters.append({"name": "c", "guess": 5.0, "bounds": [None, None], "true": None})
    r = fit(b, data, FitConfig(**{**SMALL, "warmup_lbfgs": 20, "lbfgs_iters": 20}))
    assert any("'c' appears in no selected ARR" in w for w in r.warnings)
    assert r.estimates["c"] == 5.0


def test_bad_data_errors(bundle):
    d = lag_data()
    d.outputs = {"z": d.outputs["y"]}
    with pytest.raises(DataError, match="signal 'y' is missing"):
        fit(bundle, d, FitConfig(**SMALL))
    d = lag_data()
    d.outputs["y"][5] = np.nan
    with pytest.raises(DataError, match="column 'y' has 1 non-finite"):
        fit(bundle, d, FitConfig(**SMALL))
    d = lag_data()
    d.t[10] = d.t[9]
    with pytest.raises(DataError, match="not strictly increasing"):
        fit(bundle, d, FitConfig(**SMALL))



def test_a_segment_too_short_is_merged_with_a_warning_not_refused(bundle):
    # issue 11: the three-tank fit was refused ("segment 4 has only 14 samples")
    r = fit(bundle, lag_data(jump=0.01), FitConfig(**SMALL))
    assert any("segment 0" in w and "only 3 samples" in w and "merged" in w for w in r.warnings)
    assert r.outcome["segments_used"] == 1


@pytest.mark.parametrize("opt,value,match", [
    ("method", "magic", "unknown method"), ("engine", "fd", "unknown derivative engine"),
    ("epochs", -1, "negative"), ("lr", 0.0, "learning rate"), ("residual", "abs", "unknown residual"),
    ("device", "tpu", "unknown device"), ("hidden", (), "hidden layer")])
def test_bad_options(bundle, data, opt, value, match):
    with pytest.raises(TrainingError, match=match):
        fit(bundle, data, FitConfig(**{opt: value}))


def test_unknown_arr_name(bundle, data):
    with pytest.raises(TrainingError, match="no ARR named 'ARR9'"):
        fit(bundle, data, FitConfig(arrs=["ARR9"]))


def test_divergence_is_a_clear_error_with_last_good_state(data):
    from rpinn.elimination import arr as A
    b = lag_bundle()
    # a relation that overflows float64 in the joint stage: (1e10 * y)^40 * a
    b.arrs[0].expr = A.add(b.arrs[0].expr, A.mul(A.par("a"), A.pow_(A.mul(A.const("big"), A.sig("y", 0)), 40)))
    b.constants["big"] = 1e10
    with pytest.raises(TrainingError, match="loss (is not finite|grew)") as info:
        fit(b, data, FitConfig(**{**SMALL, "varpro": False, "arr_scale": "none"}))
    assert "last good state" in str(info.value) and "joint" in str(info.value)
    assert info.value.last_good == {"a": 1.0, "b": 1.0}
    assert info.value.result.epochs == SMALL["warmup_epochs"] + 4     # warm-up epochs were kept


def test_import_does_not_load_sympy():
    code = "import sys, rpinn.learning, rpinn.learning.fit, rpinn.learning.state_pinn; print('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_registries_hold_exactly_the_names_the_cli_offers():
    from rpinn.cli.options import ENGINE_NAMES, METHOD_NAMES, REFINE_NAMES
    from rpinn.learning.derivatives import ENGINES
    from rpinn.learning.methods import METHODS
    from rpinn.learning.refinement import REFINE_MODES
    assert set(METHODS) == set(METHOD_NAMES) and set(ENGINES) == set(ENGINE_NAMES)
    assert set(REFINE_MODES) == set(REFINE_NAMES)


def test_config_is_frozen_validated_at_construction_and_takes_objects():
    import dataclasses
    from rpinn.learning.derivatives import AutogradEngine, TaylorEngine
    from rpinn.learning.methods import RPinn, StatePinn
    c = FitConfig(engine="autograd", method="state-pinn")
    assert c.engine == AutogradEngine() and c.method == StatePinn()
    assert FitConfig(engine=TaylorEngine(), method=RPinn()) == FitConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.lr = 1.0
    with pytest.raises(TrainingError, match="lr = 'fast' is not a finite number"):
        FitConfig(lr="fast")
    with pytest.raises(TrainingError, match="max_seconds = nan"):
        FitConfig(max_seconds=float("nan"))
    assert c.to_dict()["engine"] == "autograd" and c.to_dict()["method"] == "state-pinn"
    assert not hasattr(c, "extra")


def test_the_joint_stage_stops_when_the_estimates_have_converged(bundle, data):
    """param_tol: the joint L-BFGS stops once every estimate stayed within param_tol of its size over
    `patience` epochs (the rest would only polish the networks); with 0 it runs every iteration."""
    cfg = dict(SMALL, epochs=0, warmup_lbfgs=50, lbfgs_iters=250, patience=2, tol=0.0)
    full = fit(bundle, data, FitConfig(**cfg, param_tol=0.0))
    short = fit(bundle, data, FitConfig(**cfg, param_tol=1e-4))
    joint = lambda r: sum(1 for s in r.history["stage"] if s == "joint L-BFGS")  # noqa: E731
    assert joint(full) == 250 // 25 and full.outcome["parameters_converged"] is None
    assert joint(short) < joint(full) and short.outcome["parameters_converged"].startswith("joint L-BFGS")
    for n, true in (("a", TRUE_A), ("b", TRUE_B)):
        assert abs(short.estimates[n] - true) / true < 1e-2
        assert math.isclose(short.estimates[n], full.estimates[n], rel_tol=2e-3)


def test_converged_parameters_are_judged_on_their_size():
    from rpinn.learning.optim import Trainer
    t = Trainer([], lambda: {}, {})
    steady = [{"k": 2.0 + 1e-5 * i, "z": 1e-3 * (i % 2) * 1e-3} for i in range(5)]
    assert t.converged_params(steady, 1e-4, 3, {"k": 1.0, "z": 0.3})      # z near 0 is judged on its guess 0.3
    assert not t.converged_params(steady, 1e-4, 3, {"k": 1.0, "z": 0.0})  # ... and on its value without one
    assert not t.converged_params(steady[:3], 1e-4, 3, {"k": 1.0, "z": 0.3})   # fewer than patience + 1 epochs
    moving = [{"k": 2.0 * (1 + 1e-3 * i)} for i in range(5)]
    assert not t.converged_params(moving, 1e-4, 3, {"k": 1.0})
    assert not t.converged_params(steady, 0.0, 3, {"k": 1.0, "z": 0.3})   # 0: off
    assert not t.converged_params([{}] * 5, 1e-4, 3)                     # no parameters (a warm-up)
