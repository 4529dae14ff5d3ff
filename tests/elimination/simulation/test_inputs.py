"""Input signals: steps, piecewise, sine, chirp, PRBS, CSV column."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rpinn.elimination.arr import SimulationError
from rpinn.elimination.simulation.inputs import LFSR_TAPS, Grid, lfsr_bits, make_signal
from rpinn.systems import load


@pytest.fixture(scope="module")
def model():
    return load("friction")


def rng(seed=0):
    return np.random.default_rng(seed)


def test_rising_steps_hold_times_and_jumps_on_grid(model):
    grid = Grid(1e-4, 10000)
    s = make_signal(model, "U", {"kind": "steps", "levels": [2, 24], "hold": [0.08, 0.2], "order": "rising"},
                    grid, rng())
    levels = s.spec["levels"]
    assert levels == sorted(levels) and 2 <= levels[0] and levels[-1] <= 24
    starts = s.spec["starts"] + [1.0]
    holds = np.diff(starts)
    assert np.all(holds[:-1] >= 0.08 - 1e-4) and np.all(holds[:-1] <= 0.2 + 1e-4)
    assert s.jump_times == sorted(s.jump_times) and len(s.jump_times) == len(levels) - 1
    t = grid.t
    for tj in s.jump_times:
        k = int(np.flatnonzero(t == tj)[0])          # exactly a sample time
        assert s.values[k] != s.values[k - 1]       # right-continuous: new value at the jump
    assert np.count_nonzero(np.diff(s.values)) == len(s.jump_times)
    assert np.all(np.diff(s.values) >= 0)


def test_steps_are_seeded(model):
    grid = Grid(1e-3, 1000)
    spec = {"kind": "steps", "levels": [0, 1], "hold": [0.05, 0.1]}
    a = make_signal(model, "U", spec, grid, rng(3))
    b = make_signal(model, "U", spec, grid, rng(3))
    c = make_signal(model, "U", spec, grid, rng(4))
    assert np.array_equal(a.values, b.values) and a.jump_times == b.jump_times
    assert not np.array_equal(a.values, c.values)


def test_piecewise_constant_stages_hold_the_step_value(model):
    grid = Grid(0.1, 10)
    s = make_signal(model, "U", {"kind": "piecewise", "times": [0, 0.5], "values": [1, 3]}, grid, rng())
    a, m, b = s.stages()
    assert list(a) == [1] * 5 + [3] * 5
    assert list(m) == list(b) == [1] * 5 + [3] * 4     # step k keeps u(t_k) until t_{k+1}
    assert s.jump_times == [0.5]


def test_sine_and_its_midpoints(model):
    grid = Grid(0.01, 100)
    s = make_signal(model, "U", {"kind": "sine", "amplitude": 2, "frequency": 3, "offset": 1}, grid, rng())
    t = grid.t
    assert np.allclose(s.values, 1 + 2 * np.sin(2 * np.pi * 3 * t))
    assert np.allclose(s.mid, 1 + 2 * np.sin(2 * np.pi * 3 * (t[:-1] + 0.005)))
    assert s.jump_times == [] and not s.piecewise_constant


def test_chirp_sweeps_from_f0_to_f1(model):
    grid = Grid(1e-4, 20000)
    s = make_signal(model, "U", {"kind": "chirp", "amplitude": 1, "f0": 1, "f1": 21}, grid, rng())
    # instantaneous frequency = d(phase)/dt / 2pi = f0 + (f1 - f0) t / T: count zero crossings per half
    t = grid.t
    zc = t[1:][np.diff(np.signbit(s.values)) != 0]
    first, second = np.sum(zc < 1.0), np.sum(zc >= 1.0)
    # cycles: integral of f over [0,1] = 1 + 10/2... = 6, over [1,2] = 16; two crossings per cycle
    assert abs(first - 12) <= 1 and abs(second - 32) <= 1


@pytest.mark.parametrize("order", sorted(LFSR_TAPS))
def test_lfsr_is_maximal_length(order):
    period = 2 ** order - 1
    bits = lfsr_bits(order, 1, 2 * period)
    assert bits[:period] == bits[period:]
    # no shorter period, and the balance property of m-sequences: 2^(n-1) ones per period
    assert all(bits[:period] != bits[p:p + period] for p in range(1, min(period, 300)))
    assert sum(bits[:period]) == 2 ** (order - 1)


@settings(max_examples=30, deadline=None)
@given(order=st.sampled_from(sorted(LFSR_TAPS)), data=st.data())
def test_lfsr_period_from_any_start(order, data):
    state = data.draw(st.integers(1, 2 ** order - 1))
    period = 2 ** order - 1
    bits = lfsr_bits(order, state, period + order)
    assert bits[:order] == bits[period:period + order]


def test_prbs_levels_and_bit_boundaries(model):
    grid = Grid(0.01, 1000)
    s = make_signal(model, "U", {"kind": "prbs", "low": -1, "high": 2, "period": 0.5, "register": 5}, grid, rng())
    assert set(np.unique(s.values)) <= {-1.0, 2.0}
    for tj in s.jump_times:
        assert abs(tj / 0.5 - round(tj / 0.5)) < 1e-9     # changes only at bit boundaries


def test_csv_column_linear_and_previous(tmp_path, model):
    f = tmp_path / "u.csv"
    f.write_text("t,volts\n0,0\n1,10\n2,0\n")
    grid = Grid(0.5, 4)
    lin = make_signal(model, "U", {"kind": "csv", "file": str(f), "column": "volts"}, grid, rng())
    assert list(lin.values) == [0, 5, 10, 5]
    assert list(lin.mid) == [2.5, 7.5, 7.5]
    prev = make_signal(model, "U", {"kind": "csv", "file": str(f), "column": "volts", "interpolate": "previous"},
                       grid, rng())
    assert list(prev.values) == [0, 0, 10, 10] and prev.jump_times == [1.0]


def test_csv_column_must_cover_the_record(tmp_path, model):
    f = tmp_path / "u.csv"
    f.write_text("t,U\n0,0\n1,10\n")
    with pytest.raises(SimulationError, match=r"covers t = 0..1 s but the simulation needs 0..1.5 s"):
        make_signal(model, "U", {"kind": "csv", "file": str(f)}, Grid(0.5, 4), rng())
    with pytest.raises(SimulationError, match=r"no column 'V'"):
        make_signal(model, "U", {"kind": "csv", "file": str(f), "column": "V"}, Grid(0.5, 2), rng())


@pytest.mark.parametrize("spec, message", [
    ({"kind": "square"}, "unknown input kind 'square'"),
    ({"kind": "steps", "levels": [5, 1], "hold": [0.1, 0.2]}, "low 5.0 is above high 1.0"),
    ({"kind": "steps", "levels": [1, 5], "hold": 0.1}, "expected a range"),
    ({"kind": "steps", "levels": [1, 5], "hold": [1e-5, 0.1]}, "shorter than the step"),
    ({"kind": "sine", "amplitude": 1}, "missing 'frequency'"),
    ({"kind": "sine", "amplitude": 1, "frequency": 1, "freq": 2}, "unknown key 'freq'"),
    ({"kind": "prbs", "low": 0, "high": 1, "period": 0.1, "register": 40}, "register length 40"),
    ("loud", "expected a number or a mapping"),
])
def test_bad_input_specs_are_named(model, spec, message):
    with pytest.raises(SimulationError, match=message) as info:
        make_signal(model, "U", spec, Grid(1e-3, 100), rng())
    assert "simulation.inputs.U" in str(info.value)


def test_csv_input_path_is_relative_to_the_model_file(tmp_path, monkeypatch):
    from rpinn.elimination.model import load_model
    from rpinn.elimination.simulation import simulate
    (tmp_path / "u.csv").write_text("t,u\n0,1\n10,1\n")
    (tmp_path / "m.yaml").write_text("name: lag\nstates: [x]\ninputs: [u]\noutputs: {y: x}\nequations:\n"
                                     "  e1: der(x) = -x + u\nsimulation: {dt: 0.01, t_end: 1, "
                                     "inputs: {u: {kind: csv, file: u.csv}}}\n")
    monkeypatch.chdir("/")
    r = simulate(load_model(str(tmp_path / "m.yaml")), snr_db=float("inf"))
    assert np.allclose(r.clean["x"], 1 - np.exp(-r.t), atol=1e-9)
