"""``rpinn structure``: text and JSON output, no-redundancy models, user errors."""
from __future__ import annotations

import json
import subprocess
import sys

from click.testing import CliRunner

from rpinn.cli.structure_cmd import structure


def test_text_report_for_friction():
    res = CliRunner().invoke(structure, ["friction"])
    assert res.exit_code == 0, res.output
    out = res.output
    assert "structural redundancy: 2" in out and "MSO sets: 6" in out
    assert "MSO2: {e1, e2, e3, e4, e5, e6, y2}" in out
    assert "orders (highest derivative in the ARR): U:0, y2:3" in out
    assert "fault signature" in out and "f1: isolable from every other fault" in out
    assert "over-determined   equations: e1, e2, e3, e4, e5, e6, y1, y2" in out


def test_json_report(tmp_path):
    target = tmp_path / "s.json"
    res = CliRunner().invoke(structure, ["three_tank", "--format", "json", "-o", str(target)])
    assert res.exit_code == 0, res.output
    d = json.loads(target.read_text())
    assert d["system"] == "three_tank" and d["redundancy"] == 2 and len(d["msos"]) == 6
    assert {"name", "equations", "orders", "parameters", "faults"} <= set(d["msos"][0])
    assert d["isolability"]["fV2"] == ["fT3", "fV3"]


def test_dc_motor_isolability_text():
    res = CliRunner().invoke(structure, ["dc_motor"])
    assert res.exit_code == 0
    assert "fR: not isolable from fi" in res.output
    assert "just-determined   equations: e2, e4" in res.output


def test_no_redundancy_is_said_plainly(tmp_path):
    p = tmp_path / "plain.yaml"
    p.write_text("name: plain\nstates: [x]\nalgebraic: [z]\ninputs: [u]\noutputs: {y: x + z}\n"
                 "equations:\n  e1: der(x) = u*z\nfaults: {f1: e1}\n")
    res = CliRunner().invoke(structure, [str(p)])
    assert res.exit_code == 0
    assert "structural redundancy: 0" in res.output and "no redundancy" in res.output
    assert "undetectable faults: f1" in res.output
    d = json.loads(CliRunner().invoke(structure, [str(p), "--format", "json"]).output)
    assert d["redundancy"] == 0 and d["msos"] == [] and d["undetectable"] == ["f1"]


def test_bad_system_is_one_line_error():
    r = subprocess.run([sys.executable, "-m", "rpinn.cli.main", "structure", "no_such_system"],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert r.stderr.startswith("error: no_such_system") and "Traceback" not in r.stderr
