"""``fit_model``: the fit policy (bundle or derive, data set / file / simulation, configuration)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from rpinn.elimination.arr import DataError, TrainingError
from rpinn.learning import FitConfig, fit_model

from learning_fixtures import TRUE_A, lag_bundle, lag_data

FAST = dict(hidden=(8, 8), warmup_epochs=5, warmup_lbfgs=25, epochs=0, lbfgs_iters=25, batch_size=128)


class LagModel:
    """Model-like (duck-typed): derive() and simulate(seed=...), counted."""

    def __init__(self):
        self.derived, self.simulated = 0, []

    def derive(self):
        self.derived += 1
        return lag_bundle()

    def simulate(self, *, seed=None):
        self.simulated.append(seed)
        return lag_data()


def test_bundle_and_data_set_as_given():
    r = fit_model(lag_bundle(), lag_data(), FitConfig(**FAST))
    assert set(r.estimates) == {"a", "b"} and np.isfinite(r.estimates["a"])


def test_model_is_derived_and_simulated_with_the_seed():
    m = LagModel()
    r = fit_model(m, config=FitConfig(**FAST), seed=7)
    assert m.derived == 1 and m.simulated == [7]
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 0.2


def test_data_file_is_read_for_the_bundle_signals(tmp_path):
    d = lag_data()
    csv = tmp_path / "lag.csv"
    np.savetxt(csv, np.column_stack([d.t, d.inputs["u"], d.outputs["y"]]), delimiter=",", header="t,u,y",
               comments="", fmt="%.17g")
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({k: list(v) if isinstance(v, tuple) else v for k, v in FAST.items()}))
    r = fit_model(lag_bundle(), str(csv), str(cfg))             # config from a file too
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 0.2


def test_a_bundle_needs_data():
    with pytest.raises(DataError, match="no model to simulate"):
        fit_model(lag_bundle())


def test_config_file_over_a_base(tmp_path):
    cfg = tmp_path / "cfg.json"
    cfg.write_text('{"epochs": 3, "hidden": [4]}')
    c = FitConfig.from_file(str(cfg), base=FitConfig(lr=1e-2))
    assert (c.epochs, c.hidden, c.lr) == (3, (4,), 1e-2)
    cfg.write_text('{"hiden": [3]}')
    with pytest.raises(TrainingError, match=r"unknown configuration keys \['hiden'\]"):
        FitConfig.from_file(str(cfg))
    with pytest.raises(TrainingError, match="cannot read the configuration"):
        FitConfig.from_file(str(tmp_path / "missing.json"))
