"""User mistakes give one clear error, never a traceback (issue 15)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rpinn.cli.main import cli
from rpinn.elimination.arr import RpinnError

BUNDLE = str(Path(__file__).resolve().parents[1] / "elimination" / "fdi" / "friction_bundle.json")


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def project_error(r, match: str):
    assert r.exit_code == 1 and isinstance(r.exception, RpinnError), repr(r.exception)
    assert match in str(r.exception) and "\n" not in str(r.exception)


@pytest.mark.parametrize("args", [
    ["derive", "friction", "--budget-seconds", "-5"],
    ["derive", "friction", "--budget-seconds", "nan"],
    ["verify", "friction", "--arr", "y1", "--budget-seconds", "nan"],
    ["learn", "friction", "--max-seconds", "nan"],
    ["learn", "friction", "--lr", "-1"],
    ["simulate", "friction", "--t-end", "inf"],
    ["simulate", "friction", "--dt", "0"],
    ["residuals", "friction", "--data", "x.csv", "--quantile", "2"],
    ["residuals", "friction", "--data", "x.csv", "--margin", "nan"],
])
def test_option_values_are_checked(args):
    r = invoke(*args)
    assert r.exit_code == 2 and "Invalid value" in r.output


def test_a_fault_before_the_record_is_refused(tmp_path):
    project_error(invoke("simulate", "friction", "--fault", "f1=1@-1", "-o", tmp_path / "x.csv"), "before the record")


def test_verify_respects_the_order_budget():
    project_error(invoke("verify", "friction", "--arr", "der(y1, 100)"), "order budget exceeded")


def test_a_string_in_a_config_number(tmp_path):
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps({"epochs": "abc"}))
    project_error(invoke("learn", "friction", "--config", cfg), "c.json")


def constant_record(path, n):
    """A friction-drive record of ``n`` samples at 10 kHz with U = 1, y1 = 2, y2 = 3 throughout."""
    t = np.arange(n) * 1e-4
    path.write_text("\n".join(["t,U,y1,y2"] + [f"{x!r},1.0,2.0,3.0" for x in t.tolist()]) + "\n")


def test_huge_values_in_a_csv(tmp_path):
    t = np.arange(2000) * 1e-4
    rows = ["t,U,y1,y2"] + [f"{x!r},{1e200 * (1 + x)!r},{2e200!r},{3e200!r}" for x in t.tolist()]
    (tmp_path / "big.csv").write_text("\n".join(rows) + "\n")
    project_error(invoke("residuals", "friction", "--data", tmp_path / "big.csv", "--bundle", BUNDLE,
                         "--fault-free-until", "0.1"), "overflow")


def test_a_malformed_sidecar(tmp_path):
    constant_record(tmp_path / "d.csv", 2000)
    (tmp_path / "d.csv.json").write_text(json.dumps({"jump_times": {"U": ["soon"]}}))
    project_error(invoke("residuals", "friction", "--data", tmp_path / "d.csv", "--bundle", BUNDLE,
                         "--fault-free-until", "0.1"), "d.csv.json")


def test_inconsistent_noise_free_data_alarm(tmp_path):
    constant_record(tmp_path / "c.csv", 3000)
    r = invoke("residuals", "friction", "--data", tmp_path / "c.csv", "--bundle", BUNDLE, "--format", "json")
    assert r.exit_code == 0, repr(r.exception)
    rep = json.loads(r.output)
    assert any(a["alarm"] for a in rep["arrs"].values()) and rep["noise"]["floored"] == ["U", "y1", "y2"]
