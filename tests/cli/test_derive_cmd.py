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


# -- issue 13: per-MSO failures, budgets on the command line, the cache ---------------------------------

def test_a_failing_mso_is_a_warning_and_the_others_are_written(capsys, tmp_path):
    out = tmp_path / "b.json"
    with pytest.raises(SystemExit) as info:
        main(["derive", "dc_motor", "--method", "groebner", "--max-terms", "5", "--format", "json", "-o", str(out)])
    assert info.value.code == 0
    err = capsys.readouterr().err
    [warning] = [line for line in err.splitlines() if line.startswith("warning:")]
    assert warning.startswith("warning: MSO1 (groebner): expression size budget exceeded") and "--max-terms" in warning
    b = ArrBundle.read(out)
    assert [a.mso for a in b.arrs] == ["MSO2", "MSO3"] and [f["mso"] for f in b.failures] == ["MSO1"]


def test_no_arr_at_all_is_exit_status_1(capsys):
    with pytest.raises(SystemExit) as info:
        main(["derive", "dc_motor", "--method", "groebner", "--max-terms", "2"])
    assert info.value.code == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "no MSO gave an ARR" in err and err.count("\n") == 1


def test_max_order_is_a_budget(capsys):
    with pytest.raises(SystemExit) as info:
        main(["derive", "friction_linear", "--mso", "MSO1", "--max-order", "1"])
    assert info.value.code == 1
    assert "--max-order" in capsys.readouterr().err


@pytest.mark.parametrize("args", [["--max-terms", "0"], ["--max-terms", "x"], ["--max-order", "-1"],
                                  ["--budget-seconds", "0"]])
def test_budget_options_are_validated(args):
    r = run("dc_motor", *args)
    assert r.exit_code == 2 and "Invalid value" in r.output


def test_help_states_the_exit_statuses_and_the_budgets():
    r = CliRunner().invoke(cli, ["derive", "--help"])
    text = " ".join(r.output.split())
    assert "exit status is 0" in text and "exit status is 1" in text
    assert "--max-terms" in text and "--max-order" in text and "--no-cache" in text


def test_the_cache_never_changes_the_output(tmp_path, monkeypatch):
    monkeypatch.setenv("RPINN_CACHE", str(tmp_path / "cache"))
    outs = []
    for extra in ([], [], ["--no-cache"]):
        r = run("two_compartment", "--format", "json", *extra)
        assert r.exit_code == 0, r.output
        outs.append(r.stdout)
    assert outs[0] == outs[1] == outs[2]
    assert len(list((tmp_path / "cache").glob("two_compartment-*.json"))) == 1


# -- --method auto (issue 13): the default, with each ARR's method shown --------------------------

def test_auto_is_the_default_and_each_arr_names_its_method():
    r = run("dc_motor")
    assert r.exit_code == 0, r.output
    assert "(method auto)" in r.output
    assert r.output.count("  method:     ") == 3
    alone = run("dc_motor", "--method", "groebner")
    assert "(method groebner)" in alone.output and "  method:     " not in alone.output


def test_help_lists_auto():
    r = run("--help")
    assert "[auto|derivation|groebner|interpolation|ritt]" in r.output and "default: auto" in r.output


def test_interpolation_with_the_modular_engine_gives_derivations_arr(tmp_path):
    out = tmp_path / "m.json"
    r = run("rosenzweig_macarthur", "--method", "interpolation", "--engine", "modular", "--no-cache",
            "--format", "json", "-o", str(out))
    assert r.exit_code == 0, r.output
    got = ArrBundle.from_json(out.read_text())
    assert got.provenance["options"]["engine"] == "modular"
    ref = tmp_path / "d.json"
    assert run("rosenzweig_macarthur", "--method", "derivation", "--no-cache", "--format", "json",
               "-o", str(ref)).exit_code == 0
    assert [a.expr for a in got.arrs] == [a.expr for a in ArrBundle.from_json(ref.read_text()).arrs]


def test_engine_without_interpolation_is_a_usage_error():
    r = CliRunner().invoke(cli, ["derive", "two_compartment", "--engine", "modular"])
    assert r.exit_code == 2
    assert "--engine modular is an option of --method interpolation" in r.output
