"""`rpinn derive`: thin CLI over derive()."""
from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from rpinn.cli.main import cli, main
from rpinn.elimination.arr import ArrBundle


def run(*args):
    return CliRunner().invoke(cli, ["derive", *args], catch_exceptions=False)


def test_text_output_is_readable():
    r = run("friction_linear", "--mso", "MSO1")
    assert r.exit_code == 0, r.output
    assert "ARR1  from MSO1" in r.output
    assert "orders:     U: 2, y1: 3" in r.output
    assert "faults:     f1, f2, f3, f4" in r.output
    assert "y1'''" in r.output and "U''" in r.output
    assert "Derivative" not in r.output


def test_json_output_is_the_bundle(tmp_path):
    out = tmp_path / "b.json"
    r = run("two_compartment", "--format", "json", "-o", str(out), "--method", "derivation")
    assert r.exit_code == 0, r.output
    b = ArrBundle.from_json(out.read_text())
    assert b.method == "derivation" and b.arrs[0].orders == {"u": 1, "y": 2}
    assert json.loads(out.read_text())["format"] == "rpinn-arr"


def test_latex_output():
    r = run("two_compartment", "--format", "latex")
    assert r.exit_code == 0
    assert "\\begin{align*}" in r.output and "\\ddot{y}" in r.output and "a_{01}" in r.output


def test_whole_model_and_check():
    r = run("two_compartment", "--whole-model", "--check")
    assert r.exit_code == 0, r.output
    assert "input-output equation of the whole model" in r.output
    assert "check: every ARR vanishes" in r.output


def test_method_choices_come_from_the_registry():
    r = CliRunner().invoke(cli, ["derive", "--help"])
    assert "derivation" in r.output and "groebner" in r.output


@pytest.mark.parametrize("args,needle", [
    (["friction_linear", "--mso", "MSO9"], "no MSO named 'MSO9'"),
    (["friction_linear", "--whole-model", "--method", "derivation"], "cannot eliminate a whole model"),
    (["no_such_system"], "no such file or bundled system"),
])
def test_errors_are_one_line(capsys, args, needle):
    with pytest.raises(SystemExit) as info:
        main(["derive", *args])
    assert info.value.code == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and needle in err and "Traceback" not in err
