"""``rpinn learn``: bundle + CSV path (fast), errors as one line, result.json and plots."""
from __future__ import annotations

import importlib.util
import json
import os
import sys

import numpy as np
import pytest

from helpers import run_cli

from learning_fixtures import TRUE_A, lag_bundle, lag_data


@pytest.fixture
def files(tmp_path):
    b = tmp_path / "lag.json"
    b.write_text(lag_bundle().to_json())
    d = lag_data()
    csv = tmp_path / "lag.csv"
    rows = np.column_stack([d.t, d.inputs["u"], d.outputs["y"]])
    np.savetxt(csv, rows, delimiter=",", header="t,u,y", comments="", fmt="%.17g")
    return b, csv


run = run_cli


def test_learn_bundle_and_csv(files, tmp_path, capsys):
    b, csv = files
    res, plots = tmp_path / "result.json", tmp_path / "figs"
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"hidden": [16, 16], "warmup_epochs": 20, "warmup_lbfgs": 100, "lbfgs_iters": 200,
                               "batch_size": 128}))
    code, out, err = run(["learn", str(b), "--data", str(csv), "--epochs", "5", "-o", str(res),
                          "--plots", str(plots), "--config", str(cfg)], capsys)
    assert code == 0, err
    assert "parameter" in out and "rel. error" in out
    d = json.loads(res.read_text())
    assert set(d) == {"parameters", "seconds", "epochs", "history", "config", "outcome", "reported", "reason", "warnings",
                      "identifiable_combinations", "refinement", "identifiability"}
    assert set(d["parameters"]["a"]) >= {"estimate", "identifiable", "status", "std_error", "rpinn_estimate"}
    assert abs(d["parameters"]["a"]["estimate"] - TRUE_A) / TRUE_A < 2e-2
    assert d["parameters"]["a"]["true"] == TRUE_A
    assert d["config"]["epochs"] == 5
    assert sorted(os.listdir(plots)) == ["loss.png", "outputs.png", "param_a.png", "param_b.png"]
    assert "\r" not in err                                   # no progress bar when stderr is not a terminal


def test_learn_errors_are_one_line(files, tmp_path, capsys):
    b, csv = files
    code, out, err = run(["learn", str(b)], capsys)
    assert code == 1 and err.startswith("error: ") and "--data" in err
    code, out, err = run(["learn", str(b), "--data", str(csv), "--arrs", "NOPE"], capsys)
    assert code == 1 and "no ARR named 'NOPE'" in err and "Traceback" not in err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,u\n0,1\n")
    code, out, err = run(["learn", str(b), "--data", str(bad)], capsys)
    assert code == 1 and "missing column" in err
    code, out, err = run(["learn", str(b), "--data", str(csv), "--device", "cuda:x9"], capsys)
    assert code == 1 and err.startswith("error: ")
    cfg = tmp_path / "cfg.json"
    cfg.write_text('{"hiden": [3]}')
    code, out, err = run(["learn", str(b), "--data", str(csv), "--config", str(cfg)], capsys)
    assert code == 1 and "unknown configuration keys ['hiden']" in err


@pytest.mark.skipif(importlib.util.find_spec("rpinn.elimination.derive") is None, reason="derive() not available")
def test_learn_friction_demo_smoke(tmp_path, capsys):
    res = tmp_path / "r.json"
    code, out, err = run(["learn", "friction", "--epochs", "1", "--max-seconds", "3", "-o", str(res)], capsys)
    assert code == 0, err
    d = json.loads(res.read_text())
    assert set(d["parameters"]) == {"alpha", "b1"} and d["parameters"]["alpha"]["true"] == 200.0
