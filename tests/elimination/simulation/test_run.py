"""simulate(): the paper's protocol for the friction drive, faults, reproducibility, CSV + sidecar."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rpinn.elimination.arr import SimulationError
from rpinn.elimination.simulation import FaultInjection, parse_fault, simulate

CLEAN = float("inf")


@pytest.fixture(scope="module")
def paper():
    return simulate("friction")


def test_friction_default_is_the_paper_protocol(paper):
    """R-PINN paper, Sec. IV: RK4, h = 1e-4, N_d = 10000, step input, 50 dB SNR on outputs and input."""
    m = paper.meta
    assert (m["solver"], m["dt"], m["n_points"], m["seed"]) == ("rk4", 1e-4, 10000, 0)
    assert m["snr_db"] == {"y1": 50.0, "y2": 50.0, "U": 50.0}
    assert paper.t.size == 10000 and paper.t[0] == 0.0 and paper.t[-1] == 0.9999
    assert list(paper.inputs) == ["U"] and list(paper.outputs) == ["y1", "y2"]
    assert m["parameters"] == {"alpha": 200.0, "b1": 0.01}
    u = paper.clean["U"]
    assert np.all(np.diff(u) >= 0) and u.max() <= 24 and len(paper.jump_times["U"]) >= 4
    assert set(paper.jump_times["U"]) <= set(paper.t.tolist())


def test_friction_stays_in_the_valid_region_and_is_excited(paper):
    c = paper.clean
    slip = 0.05 * c["w1"] - 0.10 * c["w2"]
    assert slip.min() >= 0 and slip[1:].min() > 0
    # both unknown parameters change the outputs far beyond the noise: 10 % of alpha or b1 moves the
    # outputs by (rms change) * sqrt(N) >> noise sigma, so both are identifiable from the record
    for name, value in (("alpha", 220.0), ("b1", 0.011)):
        other = simulate("friction", parameters={name: value})
        snr = max(np.sqrt(np.sum((other.clean[y] - c[y]) ** 2)) / paper.meta["noise_sigma"][y] for y in ("y1", "y2"))
        assert snr > 50, (name, snr)


def test_output_equations_give_the_outputs(paper):
    noise = paper.meta["noise_sigma"]
    assert np.array_equal(paper.clean["y1"], paper.clean["i"]) and np.array_equal(paper.clean["y2"], paper.clean["w2"])
    assert abs(np.std(paper.outputs["y1"] - paper.clean["y1"]) / noise["y1"] - 1) < 0.05


def test_actuator_fault_changes_the_trajectory_only_after_onset():
    base = simulate("friction", snr_db=CLEAN, t_end=0.3)
    f = simulate("friction", snr_db=CLEAN, t_end=0.3, faults=[parse_fault("f1=2@0.1")])
    k = int(np.flatnonzero(base.t == 0.1)[0])
    assert np.array_equal(base.clean["i"][:k + 1], f.clean["i"][:k + 1])
    assert np.all(f.clean["i"][k + 5:] > base.clean["i"][k + 5:])           # +2 V on e1 raises the current
    assert f.meta["faults"] == [{"name": "f1", "equation": "e1", "size": 2.0, "time": 0.1, "onset": 0.1}]


def test_sensor_fault_adds_to_the_measured_output_only():
    base = simulate("friction", snr_db=CLEAN, t_end=0.2)
    f = simulate("friction", snr_db=CLEAN, t_end=0.2, faults=[FaultInjection("f4", 0.5, 0.05)])
    k = int(np.flatnonzero(base.t == 0.05)[0])
    d = f.outputs["y1"] - base.outputs["y1"]
    assert np.all(d[:k] == 0) and np.allclose(d[k:], 0.5)
    assert np.array_equal(f.clean["i"], base.clean["i"])


def test_same_seed_gives_byte_identical_files(tmp_path):
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    simulate("friction", seed=7).to_csv(a)
    simulate("friction", seed=7).to_csv(b)
    simulate("friction", seed=8).to_csv(c)
    assert a.read_bytes() == b.read_bytes()
    assert (tmp_path / "a.csv.json").read_bytes() == (tmp_path / "b.csv.json").read_bytes()
    assert a.read_bytes() != c.read_bytes()


def test_sidecar_is_enough_to_reproduce(tmp_path):
    p = tmp_path / "d.csv"
    simulate("friction", seed=3, faults=["f2=0.01@0.5"]).to_csv(p, with_states=True)
    meta = json.loads((tmp_path / "d.csv.json").read_text())
    assert meta["system"] == "friction_drive" and meta["seed"] == 3
    assert meta["columns"]["states"] == ["i", "w1", "w2", "TL", "Ts", "Fc"]
    again = simulate("friction", seed=meta["seed"], dt=meta["dt"], n_points=meta["n_points"], solver=meta["solver"],
                     snr_db=meta["snr_db"], faults=[FaultInjection(f["name"], f["size"], f["time"]) for f in meta["faults"]],
                     parameters=meta["parameters"])
    q = tmp_path / "e.csv"
    again.to_csv(q, with_states=True)
    assert p.read_bytes() == q.read_bytes()
    header = p.read_text().splitlines()[0]
    assert header == "t,U,y1,y2,i,w1,w2,TL,Ts,Fc"


def test_to_csv_without_path_returns_text():
    r = simulate("friction", t_end=0.001)
    text = r.to_csv()
    lines = text.splitlines()
    assert lines[0] == "t,U,y1,y2" and len(lines) == 11 and lines[1].startswith("0.0,")


@pytest.mark.parametrize("text, fault", [
    ("f1=0.5@0.5", FaultInjection("f1", 0.5, 0.5)),
    (" f2 = -1e-3 @ 0.25 ", FaultInjection("f2", -1e-3, 0.25)),
    ("f3=2", FaultInjection("f3", 2.0, 0.0)),
])
def test_parse_fault(text, fault):
    assert parse_fault(text) == fault


@settings(max_examples=30, deadline=None)
@given(size=st.floats(-1e6, 1e6, allow_nan=False), time=st.floats(0, 1e3, allow_nan=False))
def test_parse_fault_round_trip(size, time):
    assert parse_fault(f"f1={size!r}@{time!r}") == FaultInjection("f1", size, time)


@pytest.mark.parametrize("text", ["f1", "f1=big@1", "=1@2", "f1=1@nan", "f1=1@inf"])
def test_bad_fault_text(text):
    with pytest.raises(SimulationError, match="NAME=SIZE@TIME"):
        parse_fault(text)


@pytest.mark.parametrize("kwargs, message", [
    ({"faults": ["f9=1@0.5"]}, r"unknown fault 'f9' — the model's faults are: f1, f2, f3, f4, f5"),
    ({"faults": ["f1=1@2"]}, r"fault f1 starts at t = 2 s, after the end of the record"),
    ({"faults": ["f1=1@0.1", "f1=2@0.2"]}, r"fault 'f1' is given twice"),
    ({"t_end": 0.00015}, r"not a whole number of steps"),
    ({"dt": -1}, r"--dt: -1 must be positive"),
    ({"solver": "euler"}, r"unknown solver 'euler'"),
    ({"parameters": {"beta": 1}}, r"'beta' is not a parameter"),
    ({"inputs": {"V": 1}}, r"'V' is not an input"),
    ({"initial": {"q": 1}}, r"'q' is not a state or algebraic variable"),
    ({"initial": {"i": 0, "TL": 3}}, r"simulation.initial.TL: the declared value 3.0 contradicts the equations, which give TL = 0"),
])
def test_bad_requests_are_explained(kwargs, message):
    with pytest.raises(SimulationError, match=message):
        simulate("friction", **kwargs)


def test_parameter_without_true_value():
    from rpinn.systems import load
    m = load("friction")
    from dataclasses import replace
    m.parameters = {**m.parameters, "b1": replace(m.parameters["b1"], true=None)}
    with pytest.raises(SimulationError, match=r"parameter 'b1' has no true value.*add 'true: VALUE' to parameters.b1"):
        simulate(m)


def test_unknown_simulation_key():
    from rpinn.systems import load
    m = load("friction")
    m.simulation = {**m.simulation, "tend": 2}
    with pytest.raises(SimulationError, match=r"simulation.tend: unknown key 'tend'"):
        simulate(m)


@pytest.mark.parametrize("system", ["friction", "friction_linear", "dc_motor", "three_tank", "two_compartment"])
def test_every_bundled_system_simulates(system):
    from rpinn.systems import bundled
    if system not in bundled():
        pytest.skip(f"{system} not bundled")
    r = simulate(system, t_end=None)
    for name, v in {**r.clean, **r.outputs, **r.inputs}.items():
        assert np.all(np.isfinite(v)), name
    assert r.t.size == r.meta["n_points"]


def test_driven_input_noise_is_what_the_system_sees():
    """input_noise: driven — the noisy input drives the system (held over each step) and is recorded."""
    from rpinn.elimination.model import load_model
    from rpinn.elimination.simulation.noise import measured_snr_db
    m = load_model("""
name: integrator
states: [x]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = u
simulation: {dt: 0.01, t_end: 2, snr_db: 30, input_noise: driven,
             inputs: {u: {kind: steps, levels: [1, 2], hold: [0.2, 0.5]}}}
""")
    r = simulate(m)
    u = r.inputs["u"]
    assert np.array_equal(u, r.clean["u"])                             # recorded = applied
    x = np.concatenate([[0.0], np.cumsum(0.01 * u[:-1])])             # exact for a held input
    assert np.allclose(r.clean["x"], x, atol=1e-12)
    base = simulate(m, snr_db=float("inf"))
    assert abs(measured_snr_db(base.clean["u"], u) - 30) < 0.5
    with pytest.raises(SimulationError, match="input_noise: driven needs the rk4 solver"):
        simulate(m, solver="scipy")
