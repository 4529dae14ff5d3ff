"""Sidecars are checked against their record, never trusted blindly (issue 15)."""
from __future__ import annotations

import json
import shutil

import pytest

from rpinn.elimination.arr import DataError, load_data

SIG = dict(inputs=["U"], outputs=["y1", "y2"], system="friction_drive")


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    from rpinn.elimination.simulation import simulate
    d = tmp_path_factory.mktemp("side")
    simulate("friction", seed=1, t_end=0.2).to_csv(d / "a.csv")
    simulate("friction", seed=2, t_end=0.2).to_csv(d / "b.csv")
    return d


def copy(records, tmp_path, name="a.csv"):
    shutil.copy(records / name, tmp_path / "r.csv")
    shutil.copy(records / (name + ".json"), tmp_path / "r.csv.json")
    return tmp_path / "r.csv"


def edit(path, **changes):
    side = path.parent / (path.name + ".json")
    meta = json.loads(side.read_text())
    meta.update(changes)
    side.write_text(json.dumps(meta))


def test_the_writer_records_system_rows_and_hash(records):
    meta = json.loads((records / "a.csv.json").read_text())
    assert meta["system"] == "friction_drive"
    assert meta["record"]["rows"] == 2000 and meta["record"]["hash"].startswith("sha256:")
    d = load_data(records / "a.csv", **SIG)
    assert d.jump_times["U"] == meta["jump_times"]["U"]


def test_another_records_sidecar_is_an_error(records, tmp_path):
    shutil.copy(records / "a.csv", tmp_path / "r.csv")
    shutil.copy(records / "b.csv.json", tmp_path / "r.csv.json")
    with pytest.raises(DataError, match=r"r\.csv\.json: .*content hash differs.*--no-sidecar"):
        load_data(tmp_path / "r.csv", **SIG)
    d = load_data(tmp_path / "r.csv", **SIG, sidecar=False)          # --no-sidecar: ignored, jumps detected
    assert d.meta == {} and d.jump_times["U"]


def test_an_edited_record_is_an_error(records, tmp_path):
    p = copy(records, tmp_path)
    p.write_text(p.read_text().replace("\n0.0001,", "\n0.0001,1", 1))
    with pytest.raises(DataError, match="content hash differs"):
        load_data(p, **SIG)


@pytest.mark.parametrize("changes, message", [
    ({"system": "pendulum"}, r"sidecar is for system 'pendulum', the model is 'friction_drive'"),
    ({"record": {"rows": 17}}, r"describes 17 rows, the record has 2000"),
    ({"record": "x"}, r"'record' is not an object"),
    ({"jump_times": {"U": [float("nan")]}}, r"non-finite or non-numeric time"),
    ({"jump_times": {"U": ["0.1"]}}, r"non-finite or non-numeric time"),
    ({"jump_times": {"U": [5.0]}}, r"outside the record"),
    ({"jump_times": {"U": 0.1}}, r"jump_times.U is not a list"),
    ({"jump_times": [0.1]}, r"'jump_times' is not an object"),
    ({"columns": {"states": "w1"}}, r"'columns' is not an object with a list"),
    ({"columns": 3}, r"'columns' is not an object"),
])
def test_malformed_sidecars_are_data_errors(records, tmp_path, changes, message):
    p = copy(records, tmp_path)
    edit(p, **changes)
    with pytest.raises(DataError, match=message) as exc:
        load_data(p, **SIG)
    assert "r.csv.json" in str(exc.value) and "--no-sidecar" in str(exc.value)


def test_residuals_no_sidecar_option(records, tmp_path):
    from click.testing import CliRunner

    from rpinn.cli.main import cli
    shutil.copy(records / "a.csv", tmp_path / "r.csv")
    shutil.copy(records / "b.csv.json", tmp_path / "r.csv.json")
    bundle = str(__import__("pathlib").Path(__file__).resolve().parents[1] / "fdi" / "friction_bundle.json")
    args = ["residuals", "friction", "--data", str(tmp_path / "r.csv"), "--bundle", bundle, "--fault-free-until", "0.1"]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 1 and "content hash differs" in str(r.exception)
    r = CliRunner().invoke(cli, args + ["--no-sidecar"])
    assert r.exit_code == 0, r.output
    assert "diagnosis:" in r.output


def test_learn_no_sidecar_loads_without_it(records, tmp_path):
    from click.testing import CliRunner

    from helpers import load_system
    from rpinn.cli import options as O
    from rpinn.cli.main import cli
    shutil.copy(records / "a.csv", tmp_path / "r.csv")
    shutil.copy(records / "b.csv.json", tmp_path / "r.csv.json")
    model = load_system("friction")
    assert O.data_for(model, str(tmp_path / "r.csv"), False) == str(tmp_path / "r.csv")   # read (and checked) later
    d = O.data_for(model, str(tmp_path / "r.csv"), True)
    assert d.meta == {} and d.n == 2000
    assert "--no-sidecar" in CliRunner().invoke(cli, ["learn", "--help"]).output
