"""The stages after the R-PINN (learning/refinement.py, through learning.fit_model).

Models from ``systems/`` (their sources are cited in the YAML files):
- ``sir_scaled``: SIR observed as y = K*I; only gamma and beta/K are identifiable
  (Eisenberg, Robertson & Tien, J. Theor. Biol. 324, 2013; Tuncer & Le, 2018);
- ``dae_lag``: a DAE (an implicit algebraic damper law), so the refinement runs the simulator's
  Newton block;
- ``pk_two_step``: two-compartment PK with step doses, where cutting the record at the jumps
  loses the u' term: the refinement sees the whole record.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from rpinn.learning import FitConfig, fit_model
from rpinn.learning.refinement import MISMATCH_RMS, annotate, evaluate
from rpinn.elimination import arr as A

from helpers import load_system
from learning_fixtures import lag_bundle, lag_data

QUICK = dict(hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=150, lbfgs_iters=300, batch_size=256)


def rel(result, name):
    return abs(result.estimates[name] - result.true[name]) / abs(result.true[name])


@pytest.fixture(scope="module")
def sir():
    return fit_model(load_system("sir_scaled"), config=FitConfig(**QUICK), seed=0)


def test_non_identifiable_parameters_are_never_reported(sir):
    d = sir.to_dict()
    assert d["parameters"]["beta"]["identifiable"] is False and d["parameters"]["beta"]["estimate"] is None
    assert d["parameters"]["K"]["identifiable"] is False and d["parameters"]["K"]["estimate"] is None
    assert d["parameters"]["gamma"]["identifiable"] is True and rel(sir, "gamma") < 1e-2
    table = sir.table()
    assert table.count("not identifiable") == 2
    assert any("parameter K is not identifiable" in w and "beta/K" in w for w in sir.warnings)


def test_the_identifiable_combination_is_estimated(sir):
    combo = next(c for c in sir.combinations if c["text"] == "beta/K")
    truth = sir.true["beta"] / sir.true["K"]
    assert abs(combo["estimate"] - truth) / truth < 1e-2
    assert combo["std_error"] is not None and 0 < combo["std_error"] < 0.01 * truth
    assert "beta/K" in sir.table()


def test_refinement_reports_which_estimates_and_why(sir):
    d = json.loads(sir.to_json())
    assert d["reported"] == "output-error" and "explains the data better" in d["reason"]
    assert d["refinement"]["success"] in (True, False) and d["refinement"]["rpinn_cost"] >= d["refinement"]["cost"]
    assert d["parameters"]["gamma"]["rpinn_estimate"] is not None
    assert d["parameters"]["gamma"]["std_error"] > 0


def test_refinement_on_a_dae():
    model = load_system("dae_lag")
    r = fit_model(model, config=FitConfig(**QUICK), seed=0)
    assert r.reported == "output-error"
    for name in r.estimates:
        if r.identifiable.get(name):
            assert rel(r, name) < 1e-2, (name, r.estimates[name], r.true[name])
            assert r.std_errors[name] is not None and r.std_errors[name] > 0


def test_step_inputs_get_every_parameter():
    """Issue 11: with step doses the R-PINN alone was 39-197 % off; the whole record fixes b."""
    r = fit_model(load_system("pk_two_step"), config=FitConfig(**QUICK), seed=0)
    assert r.reported == "output-error"
    assert all(rel(r, n) < 1e-2 for n in r.estimates), r.table()


def test_refine_none_keeps_the_rpinn_estimates(bundle=None):
    r = fit_model(lag_bundle(), lag_data(), config=FitConfig(**QUICK), refine="none")
    assert r.reported == "rpinn" and "switched off" in r.reason
    assert r.estimates == r.rpinn_estimates and r.refinement is None


def test_a_bundle_alone_cannot_be_refined_and_says_so():
    r = fit_model(lag_bundle(), lag_data(), config=FitConfig(**QUICK))
    assert r.reported == "rpinn" and any("refinement skipped" in w for w in r.warnings)


def test_data_the_model_cannot_explain_are_flagged():
    """Issue 11: data that contradict the model gave a silently wrong estimate. Here the driven
    wheel's speed carries a 3 Hz oscillation no parameter of the model can produce: the refined
    output residual stays far above the noise level and a warning says so."""
    model = load_system("dae_lag")
    data = model.simulate(seed=0)
    y = next(iter(data.outputs))
    data.outputs[y] = data.outputs[y] + 0.05 * np.ptp(data.outputs[y]) * np.sin(2 * np.pi * 3 * data.t)
    r = fit_model(model, data, config=FitConfig(**QUICK))
    worst = max(v for v in r.refinement["rms"].values() if v is not None)
    assert worst > MISMATCH_RMS
    assert any(w.startswith("model mismatch") for w in r.warnings)


def test_consistent_data_raise_no_mismatch_warning(sir):
    assert not any(w.startswith("model mismatch") for w in sir.warnings)
    assert max(v for v in sir.refinement["rms"].values() if v is not None) < 1.5


def test_a_parameter_in_no_arr_is_not_identifiable_without_an_identifiability_section():
    b = lag_bundle()
    b.parameters.append({"name": "c", "guess": 1.0, "bounds": [None, None]})
    from rpinn.learning.result import FitResult
    r = FitResult(method="rpinn", estimates={"a": 1.0, "b": 2.0, "c": 1.0}, true={}, seconds=0, epochs=0,
                  history={}, config={})
    annotate(r, b)
    assert r.identifiable == {"a": None, "b": None, "c": False}
    assert any("parameter c is not identifiable (it is in no selected ARR)" in w for w in r.warnings)


def test_evaluate_a_parameter_expression():
    e = A.add(A.par("p1"), A.mul(A.num("1/2"), A.pow_(A.par("p3"), 2)))
    assert evaluate(e, {"p1": 1.0, "p3": 4.0}) == pytest.approx(9.0)


def test_a_record_that_cannot_identify_anything_is_said_so():
    """Issue 15: all-zero data returned alpha 0, b1 0 with exit 0 and no word."""
    model = load_system("dae_lag")
    data = model.simulate(seed=0)
    for d in (data.outputs, data.inputs):
        for k in d:
            d[k] = np.zeros_like(d[k])
    r = fit_model(model, data, config=FitConfig(**QUICK))
    text = " ".join(r.warnings)
    assert "carries no excitation" in text
    assert "bound" in text or "not determined" in text or "poorly determined" in text


def test_a_short_record_gets_poorly_determined_warnings():
    model = load_system("sir_scaled")
    data = model.simulate(seed=0)
    keep = slice(0, 40)
    data.t = data.t[keep]
    data.outputs = {k: v[keep] for k, v in data.outputs.items()}
    data.inputs = {k: v[keep] for k, v in data.inputs.items()}
    data.jump_times = {}
    r = fit_model(model, data, config=FitConfig(**QUICK))
    assert any("poorly determined" in w or "not determined" in w for w in r.warnings), r.warnings


class _FakeModel:
    """A duck-typed model whose output-error minimum is at a = 2, reached only from starts a > 1."""

    def __init__(self, continuation_finds_it=False):
        self.continuation_finds_it = continuation_finds_it
        self.calls = []

    def refine(self, data, start, free=None, seconds=30.0, continuation=False):
        from types import SimpleNamespace
        self.calls.append((dict(start), continuation))
        a0 = start["a"]
        a = a0 if free == () else (2.0 if a0 > 1.0 or (continuation and self.continuation_finds_it) else 0.1)
        cost = 0.5 * 400 * (1.0 + (a - 2.0) ** 2 * 100)
        rms = {"y": (2 * cost / 400) ** 0.5}
        return SimpleNamespace(estimates={"a": a, "b": 1.0}, std_errors={"a": 0.01, "b": 0.01}, covariance={},
                               covariance_pseudo={}, rms=rms, cost=cost, success=True, message="ok", at_bounds=(),
                               to_dict=lambda: {"rms": rms, "cost": cost, "success": True})


def test_a_bad_rpinn_start_falls_back_on_the_guesses():
    from rpinn.learning.refinement import refine
    from rpinn.learning.result import FitResult
    r = FitResult(method="rpinn", estimates={"a": 0.5, "b": 1.0}, true={"a": 2.0}, seconds=0, epochs=0,
                  history={}, config={})
    refine(r, _FakeModel(), None, guesses={"a": 1.5, "b": 1.0})
    assert r.estimates["a"] == 2.0 and "model's guesses" in r.refinement["started_from"]
    assert r.rpinn_estimates["a"] == 0.5 and r.reported == "output-error"
    good = FitResult(method="rpinn", estimates={"a": 1.9, "b": 1.0}, true={"a": 2.0}, seconds=0, epochs=0,
                     history={}, config={})
    refine(good, _FakeModel(), None, guesses={"a": 0.5, "b": 1.0})
    assert good.refinement["started_from"] == "the R-PINN estimates" and good.estimates["a"] == 2.0


def test_a_local_minimum_is_left_by_horizon_continuation():
    """From the R-PINN estimates the whole-record fit ends in a local minimum; the horizon
    continuation from the same start is tried next and wins (no guesses needed); a start that
    explains the data at once tries nothing else."""
    from rpinn.learning.refinement import candidates, refine
    from rpinn.learning.result import FitResult
    fake = _FakeModel(continuation_finds_it=True)
    r = FitResult(method="rpinn", estimates={"a": 0.5, "b": 1.0}, true={"a": 2.0}, seconds=0, epochs=0,
                  history={}, config={})
    refine(r, fake, None, guesses={"a": 0.4, "b": 1.0})
    assert r.estimates["a"] == 2.0 and r.refinement["started_from"] == "the R-PINN estimates, by horizon continuation"
    assert [c for _, c in fake.calls] == [False, False, True]            # base, whole record, continuation
    assert [a["start"] for a in r.refinement["attempts"]] == ["the R-PINN estimates",
                                                              "the R-PINN estimates, by horizon continuation"]
    assert "horizon continuation" in r.reason
    fake = _FakeModel(continuation_finds_it=True)
    good = FitResult(method="rpinn", estimates={"a": 1.9, "b": 1.0}, true={"a": 2.0}, seconds=0, epochs=0,
                     history={}, config={})
    refine(good, fake, None, guesses={"a": 0.4, "b": 1.0})
    assert len(fake.calls) == 2 and good.refinement["started_from"] == "the R-PINN estimates"
    labels = [c[0] for c in candidates({"a": 1.0}, {"a": 2.0})]
    assert labels == ["the R-PINN estimates", "the R-PINN estimates, by horizon continuation",
                      "the model's guesses, by horizon continuation", "the model's guesses"]


def test_a_far_rpinn_start_goes_to_horizon_continuation_first():
    """A start whose simulated output (initial state fitted) misses the data by more than FAR of the
    output's spread skips the whole-record fit that would end in a local minimum: the horizon
    continuation comes first and, reaching the noise level, is the only parameter fit; a near start
    still fits the whole record first (and only)."""
    from types import SimpleNamespace

    from rpinn.learning.refinement import FAR, candidates, far_start, refine
    from rpinn.learning.result import FitResult

    class Noisy(_FakeModel):            # noise level 0.01 on an output of spread 1
        def refine(self, *a, **k):
            r = super().refine(*a, **k)
            r.noise = {"y": 0.01}
            return r

    data = SimpleNamespace(outputs={"y": np.array([-1.0, 1.0] * 200)})
    fake = Noisy(continuation_finds_it=True)
    r = FitResult(method="rpinn", estimates={"a": 0.5, "b": 1.0}, true={"a": 2.0}, seconds=0, epochs=0,
                  history={}, config={})
    refine(r, fake, data, guesses={"a": 0.4, "b": 1.0})
    # base rms 15 noise levels = 0.15 of the spread > FAR: far; before the rule the calls were
    # [False, False, True] (base, whole record in its local minimum, continuation)
    assert [c for _, c in fake.calls] == [False, True]
    assert r.estimates["a"] == 2.0 and r.refinement["far_start"] is True
    assert r.refinement["started_from"] == "the R-PINN estimates, by horizon continuation"
    assert "far start" in r.reason
    near = Noisy(continuation_finds_it=True)
    good = FitResult(method="rpinn", estimates={"a": 1.9, "b": 1.0}, true={"a": 2.0}, seconds=0, epochs=0,
                     history={}, config={})
    refine(good, near, data, guesses={"a": 0.4, "b": 1.0})          # base rms 1.4 noise levels: near
    assert [c for _, c in near.calls] == [False, False] and good.refinement["far_start"] is False
    base = SimpleNamespace(rms={"y": 0.9 * FAR / 0.01}, noise={"y": 0.01}, cost=1.0)
    assert not far_start(base, data) and far_start(SimpleNamespace(**{**vars(base), "rms": {"y": 1.1 * FAR / 0.01}}), data)
    assert not far_start(base, None)                                  # no data: nothing is said
    assert [c[2] for c in candidates({"a": 1.0}, {"a": 2.0}, far=True)] == [True, False, True, False]
