"""Shared options (``rpinn.cli.options``): output folders checked before any work; commands import no command."""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from helpers import run_cli

from learning_fixtures import lag_bundle, lag_data

CLI = Path(__file__).resolve().parents[2] / "cli"
BUNDLE = str(Path(__file__).resolve().parents[1] / "elimination" / "fdi" / "friction_bundle.json")


run = run_cli


def test_learn_output_in_a_missing_folder_is_refused_before_the_fit(tmp_path, capsys, monkeypatch):
    import rpinn.learning.pipeline as pipeline

    def no_fit(*a, **k):
        raise AssertionError("the fit ran")
    monkeypatch.setattr(pipeline, "fit", no_fit)
    b = tmp_path / "lag.json"
    b.write_text(lag_bundle().to_json())
    d = lag_data()
    csv = tmp_path / "lag.csv"
    np.savetxt(csv, np.column_stack([d.t, d.inputs["u"], d.outputs["y"]]), delimiter=",", header="t,u,y",
               comments="", fmt="%.17g")
    target = tmp_path / "missing" / "result.json"
    code, out, err = run(["learn", str(b), "--data", str(csv), "-o", str(target)], capsys)
    assert code == 1 and len(err.strip().splitlines()) == 1
    assert err.startswith(f"error: {target}: the folder") and "does not exist" in err and "mkdir -p" in err


@pytest.mark.parametrize("argv", [["residuals", "friction", "--data", "x.csv", "--bundle", BUNDLE, "-o"],
                                  ["export", "friction", "--bundle", BUNDLE, "--python"]])
def test_fdi_outputs_in_a_missing_folder_are_refused(argv, tmp_path, capsys):
    target = tmp_path / "missing" / "out"
    code, out, err = run([*argv, str(target)], capsys)
    assert code == 1 and "does not exist" in err and "mkdir -p" in err


def test_commands_import_no_other_command():
    for path in sorted(CLI.glob("*_cmd.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("rpinn.cli"):
                assert node.module in ("rpinn.cli", "rpinn.cli.options"), f"{path.name} imports {node.module}"
                assert node.module != "rpinn.cli" or [a.name for a in node.names] == ["options"]
