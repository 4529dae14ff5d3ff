"""Defaults against smoothing bias: steps of outputs the model lets jump are masked, and a data-chosen
window is halved where the fault-free statistic is bias-dominated (docs/fdi.md, "The zoo")."""
from __future__ import annotations

import numpy as np
import pytest

from rpinn.elimination import arr as A
from rpinn.elimination.arr import Arr, ArrBundle
from rpinn.elimination.fdi import ResidualGenerator, diagnose
from rpinn.elimination.fdi import report as R


def tank_bundle(continuity_q: int = 0) -> ArrBundle:
    """A tank p' = q - p, level sensor y = p, inflow sensor yq = q: ARR y' + y - yq = 0. The inflow q is
    a free variable (a staircase: continuity 0 in the model section) unless ``continuity_q`` says otherwise."""
    expr = A.add(A.sig("y", 1), A.sig("y", 0), A.mul(A.num(-1), A.sig("yq", 0)))
    return ArrBundle(system="tank", method="hand", signals=[{"name": "y", "role": "output"},
                                                            {"name": "yq", "role": "output"}],
                     parameters=[], constants={},
                     arrs=[Arr(name="ARR1", equations=["e1", "y", "yq"], expr=expr, faults=["f_leak"])],
                     model={"equations": [], "continuity": {"y": 1, "yq": continuity_q}})


def tank_record(seed: int, leak: float = 0.0, t_leak: float = 14.0, n: int = 4001) -> dict:
    """Exact tank response to a staircase inflow (steps at 2, 5, 9, 12 s), a leak ``leak`` from ``t_leak``
    (p' = q - p - leak), white noise 1e-3 on both sensors."""
    t = np.linspace(0.0, 20.0, n)
    steps = [(0.0, 1.0), (2.0, 2.0), (5.0, 0.5), (9.0, 1.5), (12.0, 1.0)]
    q = np.zeros(n)
    for t0, level in steps:
        q[t >= t0] = level
    # p' = q - p - leak: exact for the drive held constant over each sample interval (steps on the grid)
    drive = q - np.where(t >= t_leak, leak, 0.0)
    p = np.zeros(n)
    decay = np.exp(-(t[1] - t[0]))
    for i in range(1, n):
        p[i] = drive[i - 1] + (p[i - 1] - drive[i - 1]) * decay
    rng = np.random.default_rng(seed)
    return {"t": t, "jump_times": [], "signals": {"y": p + 1e-3 * rng.standard_normal(n),
                                                   "yq": q + 1e-3 * rng.standard_normal(n)}}


def test_steps_of_a_free_output_are_masked_and_a_small_leak_is_found():
    nominal, clean, leaky = tank_record(1), tank_record(2), tank_record(2, leak=0.05)
    new = ResidualGenerator(tank_bundle())
    old = ResidualGenerator(tank_bundle(), output_steps=False)
    # the old default: the inflow's steps break the fits across them, the threshold is charged with it
    # and the leak (0.05 against steps of 1.5) stays below it
    assert not diagnose(old, leaky, nominal).alarms["ARR1"].alarm
    found = diagnose(new, leaky, nominal)
    assert found.alarms["ARR1"].alarm and found.alarms["ARR1"].first_alarm > 13.0
    assert "steps detected in yq" in found.residuals.jump_source
    assert found.residuals.jump_times == pytest.approx([2.0, 5.0, 9.0, 12.0], abs=0.01)
    assert found.alarms["ARR1"].threshold < diagnose(old, leaky, nominal).alarms["ARR1"].threshold / 5
    assert not diagnose(new, clean, nominal).alarms["ARR1"].alarm          # the fault-free copy


def test_a_step_in_an_output_the_model_keeps_continuous_is_not_masked():
    gen = ResidualGenerator(tank_bundle(continuity_q=1))
    res = gen.evaluate(tank_record(1))
    assert res.jump_times == [] and "steps" not in res.jump_source


def lag_bundle() -> ArrBundle:
    """x' = -a x + b u, y = x: ARR y' + a y - b u (a = 2, b = 0.5)."""
    expr = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.const("b"), A.sig("u", 0)))
    return ArrBundle(system="lag", method="hand", signals=[{"name": "y", "role": "output"},
                                                           {"name": "u", "role": "input"}],
                     parameters=[{"name": "a", "guess": 1.0, "bounds": [0, None], "true": 2.0}],
                     constants={"b": 0.5}, arrs=[Arr(name="ARR1", equations=["e1", "y"], expr=expr, faults=["fu"])])


def fast_lag(seed: int, offset: float = 0.0, n: int = 8001) -> dict:
    """y = sin(4 t) + 0.5 sin(2.5 t) on 8 s at dt = 1e-3 (the default window of 401 samples, 0.4 s, is
    too long for it: the smoothing bias is ~300 noise sigma), u from the model, a sensor offset on u from
    t = 5."""
    t = np.linspace(0.0, 8.0, n)
    y = np.sin(4 * t) + 0.5 * np.sin(2.5 * t)
    dy = 4 * np.cos(4 * t) + 1.25 * np.cos(2.5 * t)
    u = (dy + 2.0 * y) / 0.5 + np.where(t >= 5.0, offset, 0.0)
    rng = np.random.default_rng(seed)
    return {"t": t, "jump_times": [], "signals": {"y": y + 1e-3 * rng.standard_normal(n),
                                                   "u": u + 1e-2 * rng.standard_normal(n)}}


def test_a_bias_dominated_window_is_halved(monkeypatch):
    gen = ResidualGenerator(lag_bundle())
    nominal, clean, faulty = fast_lag(1), fast_lag(2), fast_lag(2, offset=0.2)
    monkeypatch.setattr(R, "BIAS_HALVINGS", 0)                 # the old default: the data's window as it is
    before = diagnose(gen, faulty, nominal)
    assert before.residuals.differentiator["window"] == 401 and not before.notes
    assert not before.alarms["ARR1"].alarm
    monkeypatch.undo()
    after = diagnose(gen, faulty, nominal)
    assert after.residuals.differentiator["window"] < 401
    assert after.notes and "smoothing bias" in after.notes[0] and "window 401 ->" in after.to_text()
    assert after.alarms["ARR1"].alarm and after.alarms["ARR1"].first_alarm > 4.8
    assert after.alarms["ARR1"].threshold < before.alarms["ARR1"].threshold / 20
    assert not diagnose(gen, clean, nominal).alarms["ARR1"].alarm        # the fault-free copy
    # a window given by the caller is never changed
    from rpinn.elimination.fdi.differentiators import SavitzkyGolay
    fixed = ResidualGenerator(lag_bundle(), differentiator=SavitzkyGolay(401))
    assert diagnose(fixed, faulty, nominal).residuals.differentiator["window"] == 401


def test_the_exported_module_masks_the_same_output_steps(tmp_path):
    import importlib.util

    from rpinn.elimination.fdi import export_python

    gen = ResidualGenerator(tank_bundle())
    path = tmp_path / "tank_fdi.py"
    path.write_text(export_python(gen))
    spec = importlib.util.spec_from_file_location("tank_fdi", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rec = tank_record(3)
    values, valid, statistic = mod.residuals(rec["t"], rec["signals"])
    res = gen.evaluate(rec)
    assert np.array_equal(valid["ARR1"], res.valid["ARR1"]) and not valid["ARR1"][np.searchsorted(rec["t"], 5.0)]
    np.testing.assert_array_equal(statistic["ARR1"], res.statistic("ARR1"))
