"""The data loader: round trip with the simulator, and every error named by file, line and column."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rpinn.elimination.arr import DataSet, load_data
from rpinn.elimination.arr import DataError

SIG = dict(inputs=["U"], outputs=["y1", "y2"], system="friction_drive")


def write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def table(n=12, header="t,U,y1,y2", t=None):
    t = (np.arange(n) * 0.1 if t is None else np.asarray(t, dtype=float)).tolist()
    rows = [header] + [f"{ti!r},{1.0 + (ti > 0.5)},{2 * ti!r},{3 * ti!r}" for ti in t]
    return "\n".join(rows) + "\n"


def test_round_trip_with_the_simulator(tmp_path):
    from rpinn.elimination.simulation import simulate
    r = simulate("friction", t_end=0.5)
    p = tmp_path / "sim.csv"
    r.to_csv(p, with_states=True)
    d = load_data(p, **SIG)
    assert isinstance(d, DataSet) and d.n == 5000 and d.uniform and d.dt == pytest.approx(1e-4)
    assert np.array_equal(d.t, r.t) and np.array_equal(d.outputs["y1"], r.outputs["y1"])
    assert np.array_equal(d.inputs["U"], r.inputs["U"])
    assert d.jump_times == r.jump_times and d.meta["seed"] == 0
    assert np.array_equal(d.states["Fc"], r.clean["Fc"])


def test_without_sidecar_jumps_are_detected_from_the_noisy_input(tmp_path):
    from rpinn.elimination.simulation import simulate
    r = simulate("friction", t_end=0.5)
    p = tmp_path / "sim.csv"
    p.write_text(r.to_csv())
    d = load_data(p, **SIG)
    assert d.meta == {}
    big = [tj for tj, a, b in zip(r.jump_times["U"], r.meta["inputs"]["U"]["levels"], r.meta["inputs"]["U"]["levels"][1:])
           if b - a > 10 * r.meta["noise_sigma"]["U"]]
    assert set(big) <= set(d.jump_times["U"]) <= set(r.jump_times["U"])


def test_npz(tmp_path):
    p = tmp_path / "d.npz"
    t = np.linspace(0, 1, 20)
    np.savez(p, t=t, U=np.ones(20), y1=t, y2=2 * t)
    d = load_data(p, **SIG)
    assert np.array_equal(d.outputs["y2"], 2 * t) and d.jump_times == {"U": []}


def test_non_uniform_sampling_is_allowed(tmp_path):
    t = np.cumsum(np.r_[0, np.linspace(0.01, 0.2, 14)])
    d = load_data(write(tmp_path, table(t=t)), **SIG)
    assert not d.uniform and d.n == 15


def test_columns_in_any_order_with_spaces_and_comments(tmp_path):
    text = "# measured on the rig\ny2, t , y1,U\n" + "\n".join(f"{3 * k},{k},{2 * k},1" for k in range(10)) + "\n"
    d = load_data(write(tmp_path, text), **SIG)
    assert list(d.outputs["y2"]) == [3.0 * k for k in range(10)]


@pytest.mark.parametrize("text, message", [
    ("t,U,y1\n" + "0,1,2\n" * 12, r"missing column y2 — the model friction_drive expects columns t, U, y1, y2"),
    (table(header="t,U,Y1,y2"), r"missing column y1 .*\(rename 'Y1' -> 'y1'\)"),
    ("t,U,y1,y2,temp\n" + "".join(f"{k},1,2,3,20\n" for k in range(12)),
     r"unexpected column temp — the model friction_drive expects columns t, U, y1, y2"),
    (table(header="time_s,U,y1,y2"), r"no time column \(looked for t or time\)"),
    (table().replace("0.30000000000000004,1.0", "0.3,abc"), r"line 5, column U: 'abc' is not a number"),
    (table().replace("0.30000000000000004,1.0", "0.3,"), r"line 5, column U: empty cell"),
    (table().replace("0.30000000000000004,1.0", "0.3,nan"), r"line 5, column U: nan is not a finite value"),
    (table().replace("0.30000000000000004,1.0", "0.3,inf"), r"line 5, column U: inf is not a finite value"),
    (table(t=[0, 0.1, 0.2, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]),
     r"column t: duplicate time stamp t = 0.2 at lines 4 and 5"),
    (table(t=[0, 0.1, 0.3, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]),
     r"column t: time is not strictly increasing: t = 0.2 at line 5 comes after t = 0.3 — sort the rows"),
    (table(n=4), r"only 4 data rows; a fit needs at least 10"),
    (table() + "1.3,1,2\n", r"line 14: the row has 3 cells but the header has 4 columns"),
    ("", r"the file is empty"),
    ("t,U,U,y1\n", r"column 'U' appears twice"),
    ("0,1,2,3\n" * 12, r"the first row is numeric: the file has no header"),
])
def test_loader_errors_name_file_line_and_column(tmp_path, text, message):
    p = write(tmp_path, text)
    with pytest.raises(DataError, match=message) as info:
        load_data(p, **SIG)
    assert str(info.value).startswith(p)


def test_missing_file(tmp_path):
    with pytest.raises(DataError, match=r"nope.csv: file not found"):
        load_data(tmp_path / "nope.csv", **SIG)


def test_bad_sidecar(tmp_path):
    p = write(tmp_path, table())
    (tmp_path / "d.csv.json").write_text("{not json")
    with pytest.raises(DataError, match=r"d.csv.json: the sidecar is not valid JSON"):
        load_data(p, **SIG)


def test_sidecar_declares_state_columns(tmp_path):
    p = write(tmp_path, table(header="t,U,y1,y2").replace("\n", ",5\n").replace("t,U,y1,y2,5", "t,U,y1,y2,w1"))
    with pytest.raises(DataError, match="unexpected column w1"):
        load_data(p, **SIG)
    (tmp_path / "d.csv.json").write_text(json.dumps({"columns": {"states": ["w1"]}, "jump_times": {"U": [0.6]}}))
    d = load_data(p, **SIG)
    assert list(d.states) == ["w1"] and d.jump_times == {"U": [0.6]}


@pytest.mark.parametrize("arrays, message", [
    ({"t": np.arange(12.0), "U": np.ones(12), "y1": np.ones(11), "y2": np.ones(12)}, r"arrays have different lengths"),
    ({"t": np.arange(12.0), "U": np.ones((12, 2)), "y1": np.ones(12), "y2": np.ones(12)}, r"column U: array has shape"),
    ({"t": np.arange(12.0), "U": np.array(["a"] * 12), "y1": np.ones(12), "y2": np.ones(12)}, r"non-numeric type"),
    ({"t": np.arange(12.0), "U": np.r_[np.ones(11), np.nan], "y1": np.ones(12), "y2": np.ones(12)},
     r"row 12, column U: nan is not a finite value"),
])
def test_npz_errors(tmp_path, arrays, message):
    p = tmp_path / "d.npz"
    np.savez(p, **arrays)
    with pytest.raises(DataError, match=message):
        load_data(p, **SIG)
