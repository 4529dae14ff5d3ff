"""Issue 13: `residuals` on a bundle with a failed MSO; `residuals`/`learn` derive through the cache."""
from __future__ import annotations

import json
import pickle

import pytest
from click.testing import CliRunner

from rpinn.cli import options as O
from rpinn.cli.main import cli
from rpinn.elimination.budget import Budget
from rpinn.elimination.derive import derive
from rpinn.systems import load


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    sim = pytest.importorskip("rpinn.elimination.simulation")
    d = tmp_path_factory.mktemp("partial")
    sim.simulate("dc_motor", seed=1, t_end=2.0).to_csv(str(d / "rec.csv"))
    partial = derive(load("dc_motor"), "groebner", budget=Budget(max_terms=5))  # MSO1 fails
    (d / "partial.json").write_text(partial.to_json())
    return d


def invoke(*args):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_residuals_use_the_arrs_that_were_found(files):
    r = invoke("residuals", "dc_motor", "--data", str(files / "rec.csv"), "--bundle", str(files / "partial.json"),
               "--format", "json")
    assert r.exit_code == 0, r.output
    assert sorted(json.loads(r.stdout)["arrs"]) == ["ARR2", "ARR3"]


def test_residuals_derive_through_the_cache(files, tmp_path, monkeypatch):
    monkeypatch.setenv("RPINN_CACHE", str(tmp_path / "cache"))
    args = ["residuals", "dc_motor", "--data", str(files / "rec.csv"), "--fault-free-until", "0.5"]
    r = invoke(*args, "--no-cache")
    assert r.exit_code == 0, r.output
    assert not (tmp_path / "cache").exists()
    again = invoke(*args)
    assert again.exit_code == 0 and again.stdout == r.stdout
    assert len(list((tmp_path / "cache").glob("dc_motor-*.json"))) == 1


def test_learn_sources_derive_through_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RPINN_CACHE", str(tmp_path / "cache"))
    model = load("dc_motor")
    source = O.cached_source(model)
    assert source.derive().to_json() == derive(model).to_json()
    assert len(list((tmp_path / "cache").glob("*.json"))) == 1
    assert source.name == model.name and source.simulate == model.simulate
    assert pickle.loads(pickle.dumps(source)).derive().to_json() == derive(model).to_json()
    bundle = derive(model)
    assert O.cached_source(bundle) is bundle


def test_learn_and_residuals_have_no_cache():
    for cmd in ("learn", "residuals", "export", "derive"):
        assert "--no-cache" in CliRunner().invoke(cli, [cmd, "--help"]).output
