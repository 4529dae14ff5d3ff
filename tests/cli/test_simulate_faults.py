"""``rpinn simulate SYSTEM --help`` lists SYSTEM's faults with where they enter and their unit; an
unknown ``--fault`` name is a one-line error listing them."""
from __future__ import annotations

import pytest

from helpers import run_cli

from rpinn.systems import load


def help_of(args, capsys):
    code, out, err = run_cli(["simulate", *args], capsys)
    assert code == 0, err
    return out


@pytest.mark.parametrize("system", ["friction", "three_tank", "duffing"])
def test_help_after_a_system_lists_its_faults(system, capsys):
    model = load(system)
    out = help_of([system, "--help"], capsys)
    assert f"Faults of {model.name} (--fault NAME=SIZE@TIME):" in out
    section = out.split(f"Faults of {model.name}")[1]
    flat = " ".join(section.split())
    equations = {e.name: e for e in model.equations}
    for fault, target in model.faults.items():
        eq = equations[target]
        assert f"{fault} " in flat and f"{eq.text} + {fault};" in flat
        if eq.kind == "output":
            assert f"sensor fault: measured {eq.text} + {fault}; unit: that of {eq.name}" in flat
        else:
            assert f"in {eq.name}: {eq.text} + {fault}; unit: that of " in flat


def test_friction_fault_units_are_named_by_a_term_of_the_equation(capsys):
    flat = " ".join(help_of(["friction", "--seed", "3", "-h"], capsys).split())
    assert "f1 in e1: L*der(i) = U - R*i - Ke*w1 + f1; unit: that of U (as every term of e1)" in flat
    assert "f3 in e3: J2*der(w2) = Ts - b2*w2 + f3; unit: that of Ts" in flat
    assert "f4 sensor fault: measured y1 = i + f4; unit: that of y1" in flat


def test_help_without_a_system_says_how_to_list_faults(capsys):
    flat = " ".join(help_of(["--help"], capsys).split())
    assert "Give SYSTEM before --help to list its faults" in flat and "Faults of" not in flat
    flat = " ".join(help_of(["no_such_model", "--help"], capsys).split())
    assert "cannot list the faults of no_such_model" in flat


def test_unknown_fault_lists_the_model_faults_with_units(capsys):
    code, out, err = run_cli(["simulate", "friction", "--t-end", "0.01", "--fault", "f9=1@0"], capsys)
    assert code == 1 and out == "" and err.count("\n") == 1 and err.startswith("error: ")
    assert "unknown fault 'f9'" in err and "--fault" in err
    for fault in ("f1", "f2", "f3", "f4", "f5"):
        assert f"{fault} (" in err
    assert "unit: that of U" in err and "unit: that of y2" in err
