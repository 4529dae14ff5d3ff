"""`rpinn residuals` and `rpinn export` end to end on simulated friction-drive records."""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

BUNDLE = str(Path(__file__).resolve().parents[1] / "elimination" / "fdi" / "friction_bundle.json")


def run(*args: str) -> subprocess.CompletedProcess:
    """In a fresh interpreter, through main(): exit codes and the one-line error format."""
    return subprocess.run([sys.executable, "-m", "rpinn.cli.main", *args], capture_output=True, text=True)


class Result:
    def __init__(self, res):
        self.returncode, self.stdout = res.exit_code, res.stdout
        self.stderr = repr(res.exception) if res.exception else ""


def invoke(*args: str) -> Result:
    """In-process (fast) for the successful runs."""
    from click.testing import CliRunner

    from rpinn.cli.main import cli
    return Result(CliRunner().invoke(cli, list(args)))


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    sim = pytest.importorskip("rpinn.elimination.simulation")
    d = tmp_path_factory.mktemp("fdi")
    sim.simulate("friction", seed=1, snr_db=50.0).to_csv(str(d / "nominal.csv"))
    sim.simulate("friction", seed=2, snr_db=50.0, faults=[sim.parse_fault("f1=2.0@0.5")]).to_csv(str(d / "f1.csv"))
    return d


def test_json_report(records):
    r = invoke("residuals", "friction", "--data", str(records / "f1.csv"), "--calibrate", str(records / "nominal.csv"),
            "--bundle", BUNDLE, "--format", "json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert {k: v["alarm"] for k, v in rep["arrs"].items()} == {"ARR1": True, "ARR2": True, "ARR3": False}
    assert rep["diagnosis"] == ["f1"]
    for v in rep["arrs"].values():
        assert isinstance(v["threshold"], float) and v["threshold"] > 0
        assert v["first_alarm"] is None or 0.45 < v["first_alarm"] < 0.7
    assert rep["calibration"]["source"].startswith("fault-free record")
    assert rep["masking"]["jump_source"] == "data"


def test_text_report_and_plots(records, tmp_path):
    r = invoke("residuals", "friction", "--data", str(records / "f1.csv"), "--calibrate", str(records / "nominal.csv"),
            "--bundle", BUNDLE, "--plots", str(tmp_path / "plots"))
    assert r.returncode == 0, r.stderr
    assert "diagnosis: f1" in r.stdout and "ARR3  no" in r.stdout
    pngs = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert pngs == ["ARR1.png", "ARR2.png", "ARR3.png"]
    assert all((tmp_path / "plots" / p).stat().st_size > 10_000 for p in pngs)


def test_default_calibration_is_stated(records):
    r = invoke("residuals", "friction", "--data", str(records / "f1.csv"), "--bundle", BUNDLE, "--arrs", "ARR1,ARR3",
            "--format", "json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert list(rep["arrs"]) == ["ARR1", "ARR3"]
    src = rep["calibration"]["source"]
    assert "simulated by the model" in src and "no sample of the record is used" in src
    assert rep["calibration"]["checked_after"] is None      # the whole record is checked


def test_fault_free_until_window_is_stated(records):
    r = invoke("residuals", "friction", "--data", str(records / "f1.csv"), "--bundle", BUNDLE, "--arrs", "ARR1,ARR3",
               "--fault-free-until", "0.25", "--format", "json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert "declared fault-free" in rep["calibration"]["source"]
    assert rep["calibration"]["checked_after"] == pytest.approx(0.25)


def test_user_errors_are_one_line(records, tmp_path):
    r = run("residuals", "friction", "--data", str(records / "f1.csv"), "--bundle", BUNDLE, "--arrs", "ARR9")
    assert r.returncode == 1
    assert r.stderr.startswith("error: ") and "no ARR named 'ARR9'" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("t,U,y1\n0,1,2\n")
    r = run("residuals", "friction", "--data", str(bad), "--bundle", BUNDLE)
    assert r.returncode == 1 and "missing column y2" in r.stderr
    r = run("residuals", "friction", "--data", str(records / "f1.csv"), "--bundle", BUNDLE, "--param", "alpha")
    assert r.returncode == 1 and "cannot read --param 'alpha'" in r.stderr
    r = run("residuals", "friction_linear", "--data", str(records / "f1.csv"), "--bundle", BUNDLE)
    assert r.returncode == 1 and "bundle is for system 'friction_drive'" in r.stderr


def test_export_module_matches_the_command(records, tmp_path):
    out = tmp_path / "gen.py"
    r = invoke("export", "friction", "--python", str(out), "--bundle", BUNDLE, "--calibrate", str(records / "nominal.csv"))
    assert r.returncode == 0, r.stderr
    assert "with thresholds" in r.stdout
    spec = importlib.util.spec_from_file_location("gen_cli", out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    from rpinn.elimination.arr import load_data
    from rpinn.elimination.arr import ArrBundle
    from rpinn.elimination.fdi import ResidualGenerator, calibrate_generator, diagnose
    load = lambda p: load_data(p, inputs=["U"], outputs=["y1", "y2"])
    ds = load(records / "f1.csv")
    det = mod.detect(ds.t, {**ds.inputs, **ds.outputs}, ds.jump_times["U"])
    # the module is the library with the export's thresholds (the nominal record's alone) ...
    gen = ResidualGenerator(ArrBundle.read(BUNDLE))
    lib = diagnose(gen, ds, calibrate_generator(gen, nominal=load(records / "nominal.csv")))
    for name, a in lib.alarms.items():
        assert det[name]["alarm"] == a.alarm and det[name]["first_alarm"] == a.first_alarm
        assert det[name]["threshold"] == pytest.approx(a.threshold, rel=1e-15)
    # ... and reaches the command's diagnosis (whose thresholds the model's nominal records complete)
    r = invoke("residuals", "friction", "--data", str(records / "f1.csv"), "--calibrate", str(records / "nominal.csv"),
               "--bundle", BUNDLE, "--format", "json")
    rep = json.loads(r.stdout)
    assert "simulated by the model" in rep["calibration"]["source"]
    assert all(rep["arrs"][n]["threshold"] >= a.threshold for n, a in lib.alarms.items())
    assert mod.diagnose([n for n, d in det.items() if d["alarm"]]) == rep["diagnosis"] == ["f1"]
    assert np.isfinite(list(mod.PARAMETERS.values())).all()


def test_learned_parameters_are_used(records, tmp_path):
    res = tmp_path / "result.json"
    res.write_text(json.dumps({"parameters": {"alpha": {"estimate": 199.0, "true": 200.0},
                                              "b1": {"estimate": 0.0101, "true": 0.01}}}))
    r = invoke("residuals", "friction", "--data", str(records / "f1.csv"), "--calibrate", str(records / "nominal.csv"),
               "--bundle", BUNDLE, "--params", str(res), "--param", "b1=0.0102", "--format", "json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["parameters"] == {"alpha": 199.0, "b1": 0.0102}  # --param overrides the result file
    assert rep["diagnosis"] == ["f1"]
