"""ResidualGenerator: residual values on exact signals, masking, parameters, input checks."""
from __future__ import annotations

import json

import numpy as np
import pytest

from rpinn.elimination import arr as A
from rpinn.elimination.arr import Arr, ArrBundle
from rpinn.elimination.arr import DataError, FormatError
from rpinn.elimination.fdi.differentiators import SavitzkyGolay, SmoothingSpline
from rpinn.elimination.fdi.residuals import ResidualGenerator, parameter_values, parameters_from_result

from conftest import as_columns


def first_order_bundle(true_a=2.0) -> ArrBundle:
    """x' = -a x + b u, y = x:  ARR  y' + a y - b u = 0 (b a known constant)."""
    expr = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.const("b"), A.sig("u", 0)))
    return ArrBundle(system="lag", method="hand", signals=[{"name": "y", "role": "output"},
                                                           {"name": "u", "role": "input"}],
                     parameters=[{"name": "a", "guess": 1.0, "bounds": [0, None], "true": true_a}],
                     constants={"b": 0.5}, arrs=[Arr(name="ARR1", equations=["e1", "y"], expr=expr, faults=["f1"])])


def analytic_lag(n=4001, a=2.0, b=0.5):
    t = np.linspace(0.0, 4.0, n)
    y = np.sin(5 * t) + 0.3 * np.cos(2 * t)
    dy = 5 * np.cos(5 * t) - 0.6 * np.sin(2 * t)
    u = (dy + a * y) / b
    return {"t": t, "y": y, "u": u, "jump_times": []}


@pytest.mark.parametrize("diff", [SavitzkyGolay(window=41, degree=4), SmoothingSpline()], ids=["savgol", "spline"])
def test_residual_of_exact_analytic_signals_is_zero(diff):
    gen = ResidualGenerator(first_order_bundle(), differentiator=diff)
    res = gen.evaluate(analytic_lag())
    r, v = res.values["ARR1"], res.valid["ARR1"]
    assert v.mean() > 0.9
    # the ARR's terms are O(10); savgol reaches ~1e-9, the spline ~1e-5
    assert np.max(np.abs(r[v])) < 1e-4


def test_wrong_parameter_gives_the_predicted_residual():
    """With a = 2.5 instead of 2, the residual moves by exactly (2.5 - 2) * y-estimate (linear in a),
    and the y-estimate is the true y to the smoothing bias (~1e-6 here)."""
    data = analytic_lag()
    diff = SavitzkyGolay(41, 4)
    good = ResidualGenerator(first_order_bundle(), differentiator=diff)
    bad = ResidualGenerator(first_order_bundle(), {"a": 2.5}, differentiator=diff)
    r_good, r_bad = good.evaluate(data), bad.evaluate(data)
    y_hat = good.jets(data)[("y", 0)]
    v = r_good.valid["ARR1"]
    np.testing.assert_allclose(r_bad.values["ARR1"] - r_good.values["ARR1"], 0.5 * y_hat, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r_bad.values["ARR1"][v], 0.5 * data["y"][v], atol=1e-5)


def test_friction_noise_free_residuals_vanish(friction_bundle, simulate_friction):
    """On the simulator's noise-free friction drive (RK4, dt = 1e-4), every ARR is ~0 away from the
    input jumps: with a short window (little smoothing bias) the peak is ~1e-7..1e-6 (measured
    4e-8, 1e-7, 7e-7) while the ARR terms are O(1..100) and 50 dB noise gives residuals > 1e-2."""
    gen = ResidualGenerator(friction_bundle, differentiator=SavitzkyGolay(window=51, degree=4))
    clean = gen.evaluate(as_columns(simulate_friction(seed=0, snr_db=float("inf"))))  # inf: no noise
    noisy = gen.evaluate(as_columns(simulate_friction(seed=0, snr_db=50.0)))
    for name in gen.names:
        v = clean.valid[name]
        peak_clean = np.max(np.abs(clean.values[name][v]))
        peak_noisy = np.max(np.abs(noisy.values[name][v]))
        assert peak_clean < 1e-5, (name, peak_clean)
        assert peak_clean < 1e-3 * peak_noisy, (name, peak_clean, peak_noisy)


def test_masking_around_jumps_and_edges():
    data = analytic_lag(n=1001)
    data["jump_times"] = [1.0, 3.0]
    gen = ResidualGenerator(first_order_bundle(), differentiator=SavitzkyGolay(window=21, degree=2))
    res = gen.evaluate(data)
    t, v = res.t, res.valid["ARR1"]
    h = t[1] - t[0]
    near = (np.abs(t - 1.0) <= 11 * h + 1e-12) | (np.abs(t - 3.0) <= 11 * h + 1e-12)
    edges = np.zeros_like(v)
    edges[:42] = edges[-21:] = True  # two full windows at the start (switch-on transient), one at the end
    np.testing.assert_array_equal(v, ~(near | edges))
    assert res.jump_source == "data" and res.jump_times == [1.0, 3.0]
    res2 = gen.evaluate(data, jump_times=[2.0])
    assert res2.jump_source == "given" and not res2.valid["ARR1"][np.searchsorted(t, 2.0)]


def test_jumps_are_detected_in_the_inputs_when_unknown():
    data = analytic_lag(n=2001)
    del data["jump_times"]
    data["u"] = data["u"] + np.where(data["t"] > 2.0, 1.0, 0.0)
    res = ResidualGenerator(first_order_bundle(), differentiator=SavitzkyGolay(21, 2)).evaluate(data)
    assert res.jump_source == "detected in u"
    assert res.jump_times == pytest.approx([2.002], abs=1e-9)  # first sample with the new value


def test_arr_selection_and_parameter_sources(friction_bundle):
    gen = ResidualGenerator(friction_bundle, arrs=["ARR3", "ARR1"])
    assert gen.names == ["ARR3", "ARR1"]
    assert gen.parameters == {"alpha": 200.0, "b1": 0.01}
    assert ResidualGenerator(friction_bundle, {"b1": 0.02}).parameters == {"alpha": 200.0, "b1": 0.02}
    assert gen.orders == {"U": 1, "y1": 2, "y2": 2}
    with pytest.raises(FormatError, match="no ARR named 'ARR9'.*use some of: ARR1, ARR2, ARR3"):
        ResidualGenerator(friction_bundle, arrs=["ARR9"])
    with pytest.raises(FormatError, match="'gamma' is not a parameter"):
        ResidualGenerator(friction_bundle, {"gamma": 1.0})
    b = first_order_bundle()
    b.parameters[0]["true"] = None
    with pytest.raises(FormatError, match="parameter 'a' has no value.*--param a=VALUE"):
        ResidualGenerator(b)
    assert parameter_values(b, {"a": 3}) == {"a": 3.0}


def test_bad_data_is_a_data_error_naming_the_column():
    gen = ResidualGenerator(first_order_bundle(), differentiator=SavitzkyGolay(21, 2))
    data = analytic_lag(n=200)
    with pytest.raises(DataError, match="no column 'u'"):
        gen.evaluate({k: v for k, v in data.items() if k != "u"})
    bad = dict(data, y=np.where(np.arange(200) == 17, np.nan, data["y"]))
    with pytest.raises(DataError, match="column 'y' has a non-finite value at row 18"):
        gen.evaluate(bad)
    with pytest.raises(DataError, match="column 'y' has 10 rows"):
        gen.evaluate(dict(data, y=np.zeros(10)))
    with pytest.raises(DataError, match="no time column"):
        gen.evaluate({"y": data["y"]})


def test_dataset_from_a_simulated_csv(tmp_path, friction_bundle, simulate_friction):
    from rpinn.elimination.arr import load_data
    sim = simulate_friction(seed=3, snr_db=50.0)
    sim.to_csv(str(tmp_path / "d.csv"))
    ds = load_data(tmp_path / "d.csv", inputs=["U"], outputs=["y1", "y2"])
    gen = ResidualGenerator(friction_bundle)
    a, b = gen.evaluate(ds), gen.evaluate(as_columns(sim))
    assert a.jump_times == b.jump_times
    for name in gen.names:  # the CSV round trip keeps enough digits
        np.testing.assert_allclose(a.values[name], b.values[name], rtol=1e-6,
                                   atol=1e-6 * np.max(np.abs(b.values[name])))


def test_parameters_from_learn_result(tmp_path):
    p = tmp_path / "result.json"
    p.write_text(json.dumps({"parameters": {"alpha": {"estimate": 199.5, "true": 200.0}, "b1": {"estimate": 0.011}}}))
    assert parameters_from_result(str(p)) == {"alpha": 199.5, "b1": 0.011}
    assert parameters_from_result({"parameters": {"a": 1}}) == {"a": 1.0}
    assert parameters_from_result({"a": 2.0}) == {"a": 2.0}
    p.write_text(json.dumps({"parameters": {"alpha": {"estimate": None}}}))
    with pytest.raises(FormatError, match="'alpha' has no finite estimate"):
        parameters_from_result(str(p))
    with pytest.raises(FormatError, match="file not found"):
        parameters_from_result(str(tmp_path / "none.json"))


def test_nonuniform_sampling_residuals_and_normalisation(rng):
    """Jittered time stamps: local fits in the true abscissae keep the exact relation ~0, and the
    normalised residual of noisy data has unit-order spread (its scale is the predicted noise)."""
    t = np.sort(rng.uniform(0.0, 4.0, 3000))
    a, b = 2.0, 0.5
    y = np.sin(5 * t) + 0.3 * np.cos(2 * t)
    u = (5 * np.cos(5 * t) - 0.6 * np.sin(2 * t) + a * y) / b
    gen = ResidualGenerator(first_order_bundle(), differentiator=SavitzkyGolay(window=41, degree=4))
    res = gen.evaluate({"t": t, "y": y, "u": u, "jump_times": []})
    v = res.valid["ARR1"]
    assert np.max(np.abs(res.values["ARR1"][v])) < 1e-4
    noisy = gen.evaluate({"t": t, "y": y + rng.normal(0, 1e-3, t.size), "u": u + rng.normal(0, 1e-2, t.size),
                          "jump_times": []})
    z = noisy.statistic("ARR1")[v]
    assert noisy.normalised and 0.7 < np.std(z) < 1.3  # first-order noise model is exact for a linear ARR
    assert noisy.noise["y"] == pytest.approx(1e-3, rel=0.2) and noisy.noise["u"] == pytest.approx(1e-2, rel=0.2)
