"""``rpinn simulate``: stdout/file output, sidecar, options, one-line errors."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
from click.testing import CliRunner

from rpinn.cli.main import cli, main


def invoke(*args):
    return CliRunner().invoke(cli, ["simulate", *args], catch_exceptions=False)


def test_stdout_csv_with_paper_defaults():
    res = invoke("friction", "--t-end", "0.01")
    assert res.exit_code == 0
    lines = res.stdout.splitlines()
    assert lines[0] == "t,U,y1,y2" and len(lines) == 101
    assert lines[-1].startswith("0.0099,")


def test_file_sidecar_states_and_fault(tmp_path):
    out = tmp_path / "data.csv"
    res = invoke("friction", "-o", str(out), "--seed", "4", "--t-end", "0.2", "--dt", "1e-3", "--snr-db", "40",
                 "--with-states", "--fault", "f1=0.5@0.1", "--fault", "f5=1@0.15")
    assert res.exit_code == 0, res.output
    assert out.read_text().splitlines()[0] == "t,U,y1,y2,i,w1,w2,TL,Ts,Fc"
    meta = json.loads((tmp_path / "data.csv.json").read_text())
    assert meta["seed"] == 4 and meta["dt"] == 1e-3 and meta["n_points"] == 200
    assert meta["snr_db"] == {"U": 40.0, "y1": 40.0, "y2": 40.0}
    assert [f["name"] for f in meta["faults"]] == ["f1", "f5"]
    assert "wrote" in res.stderr


def test_scipy_solver_option(tmp_path):
    res = invoke("friction", "--t-end", "0.01", "--solver", "scipy", "--snr-db", "inf")
    rk4 = invoke("friction", "--t-end", "0.01", "--snr-db", "inf")
    assert res.exit_code == 0
    a, b = res.stdout.splitlines(), rk4.stdout.splitlines()
    assert a[:2] == b[:2] and a[1].endswith(",0.0,0.0")              # same input, zero initial state
    last_a, last_b = (list(map(float, x.split(","))) for x in (a[-1], b[-1]))
    assert last_a == pytest.approx(last_b, rel=1e-8) and last_a != last_b


def test_same_seed_same_bytes():
    a = invoke("friction", "--t-end", "0.05", "--seed", "9").stdout
    b = invoke("friction", "--t-end", "0.05", "--seed", "9").stdout
    assert a == b and a != invoke("friction", "--t-end", "0.05", "--seed", "10").stdout


@pytest.mark.parametrize("args, message", [
    (["--fault", "f9=1@0.5"], "--fault: unknown fault 'f9' — the faults of friction_drive are: f1 (in e1: "),
    (["--fault", "f1=oops"], "cannot read the fault 'f1=oops'"),
    (["--t-end", "0.00015"], "not a whole number of steps"),
])
def test_errors_are_one_line_exit_1(capsys, args, message):
    with pytest.raises(SystemExit) as info:
        main(["simulate", "friction", *args])
    assert info.value.code == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_divergence_message_from_the_shell(tmp_path):
    model = tmp_path / "explode.yaml"
    model.write_text("name: explode\nstates: [x]\ninputs: [u]\noutputs: {y: x}\nequations:\n  e1: der(x) = x^2 + u\n"
                     "simulation: {dt: 0.001, t_end: 2, initial: {x: 1}, inputs: {u: 0}}\n")
    r = subprocess.run([sys.executable, "-m", "rpinn.cli.main", "simulate", str(model), "-o", str(tmp_path / "d.csv")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "the simulation diverged at t = " in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "d.csv").exists()


def test_output_does_not_depend_on_the_hash_seed():
    """Set iteration order changes with PYTHONHASHSEED; the matching and block order must not."""
    import os
    outs = []
    for hs in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hs}
        r = subprocess.run([sys.executable, "-m", "rpinn.cli.main", "simulate", "friction", "--t-end", "0.02",
                            "--with-states"], capture_output=True, text=True, env=env)
        assert r.returncode == 0, r.stderr
        outs.append(r.stdout)
    assert outs[0] == outs[1]
