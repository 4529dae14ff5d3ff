"""The state-PINN baseline on the first-order lag (model section with var nodes)."""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination.errors import TrainingError
from rpinn.learning import FitConfig, fit

from learning_fixtures import TRUE_A, TRUE_B, lag_bundle, lag_data

SMALL = dict(method="state-pinn", hidden=(16, 16), warmup_epochs=20, warmup_lbfgs=100, epochs=10,
             lbfgs_iters=300, batch_size=128)


def test_state_pinn_recovers_lag_parameters():
    data = lag_data()
    r = fit(lag_bundle(with_model=True), data, FitConfig(**SMALL))
    assert r.method == "state-pinn"
    assert abs(r.estimates["a"] - TRUE_A) / TRUE_A < 2e-2
    assert abs(r.estimates["b"] - TRUE_B) / TRUE_B < 2e-2
    np.testing.assert_allclose(r.fitted["y"], data.outputs["y"], atol=5e-3)


def test_state_pinn_needs_model_section():
    with pytest.raises(TrainingError, match="no model section"):
        fit(lag_bundle(), lag_data(), FitConfig(**SMALL))
