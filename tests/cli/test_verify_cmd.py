"""`rpinn verify`: exit 0 + "holds", exit 1 + "does not hold" with a witness, one-line errors."""
from __future__ import annotations

import subprocess
import sys

ARR2 = "-b2*y2 - J2*der(y2) + r2*alpha*(r1*(1/Ke)*(U - R*y1 - L*der(y1)) - r2*y2)"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rpinn.cli.main", "verify", *args], capture_output=True,
                          text=True)


def test_holds_exit_0():
    r = run("friction_linear", "--arr", ARR2)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("holds:")
    assert "reduces to zero" in r.stdout


def test_does_not_hold_exit_1_with_witness():
    r = run("friction", "--arr", ARR2)
    assert r.returncode == 1, r.stderr
    assert r.stdout.startswith("does not hold:")
    lines = r.stdout.splitlines()
    w = lines.index(next(line for line in lines if line.strip().startswith("witness")))
    values = dict(line.strip().split(" = ") for line in lines[w + 1:])
    assert {"alpha", "b1", "i", "w1", "w2", "y1", "y2", "U"} <= set(values)
    float(values["alpha"])


def test_unknown_symbol_is_one_line_error():
    r = run("friction", "--arr", "alfa*y1")
    assert r.returncode == 1
    assert r.stdout == ""
    (line,) = r.stderr.strip().splitlines()
    assert line.startswith("error: ") and "--arr" in line and "did you mean 'alpha'" in line


def test_der_of_an_unknown_is_rejected():
    r = run("friction", "--arr", "der(w1)")
    assert r.returncode == 1
    assert "w1 is an unknown" in r.stderr and "measured signals (y1, y2, U)" in r.stderr


def test_missing_arr_is_usage_error():
    r = run("friction")
    assert r.returncode == 2
