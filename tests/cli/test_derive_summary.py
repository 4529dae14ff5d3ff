"""``rpinn derive --format summary`` (what ``make demo`` prints): per ARR its orders and term count,
short relations in full, long ones abbreviated with their size; the demo's output stays readable."""
from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

from helpers import run_cli

from rpinn.elimination import arr as A
from rpinn.elimination.arr.render import SUMMARY_FULL_CHARS, render_summary

ROOT = Path(__file__).resolve().parents[2]


def big_bundle(n_terms=60):
    """One ARR of ``n_terms`` terms (y' + a*y*u^k ...), one of three."""
    big = A.add(*[A.mul(A.num(str(k + 1)), A.par("a"), A.sig("y", 1), A.pow_(A.sig("u", 0), k + 1))
                  for k in range(n_terms)])
    small = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.sig("u", 0)))
    return A.ArrBundle(system="toy", method="hand", signals=[{"name": "y", "role": "output"},
                                                              {"name": "u", "role": "input"}],
                       parameters=[{"name": "a", "guess": 1.0}], constants={},
                       arrs=[A.Arr(name="ARR1", equations=["e1"], expr=big, mso="MSO1"),
                             A.Arr(name="ARR2", equations=["e2"], expr=small, mso="MSO2")])


def test_small_relations_in_full_large_ones_abbreviated_with_their_size():
    b = big_bundle()
    text = render_summary(b)
    big, small = b.arrs
    assert len(big.text) > SUMMARY_FULL_CHARS >= len(small.text)
    assert f"0 = {small.text}\n" in text
    assert big.text not in text
    first = re.search(r"ARR1 from MSO1: orders ([^;]+); 60 terms;", text)
    assert first and first.group(1) == "u: 0, y: 1"
    shown = re.search(r"0 = (.*) \+ \.\.\.  \((\d+) more terms; ([\d,]+) characters in all", text)
    assert shown and big.text.startswith(shown.group(1))
    assert int(shown.group(2)) + shown.group(1).count(" + ") + 1 == 60
    assert int(shown.group(3).replace(",", "")) == len(big.text)


def test_friction_summary_names_every_arr_with_its_orders_and_terms(tmp_path, capsys):
    code, out, err = run_cli(["derive", "friction", "--format", "json", "-o", tmp_path / "b.json"], capsys)
    assert code == 0, err
    bundle = json.loads((tmp_path / "b.json").read_text())
    code, out, err = run_cli(["derive", "friction", "--format", "summary"], capsys)
    assert code == 0, err
    assert len(out) < 4000                                   # --format text is about 34 KB
    for a in bundle["arrs"]:
        n = a["expr"]["args"].__len__() if a["expr"].get("op") == "add" else 1
        orders = ", ".join(f"{k}: {v}" for k, v in a["orders"].items())
        assert f"{a['name']} from {a['mso']}: orders {orders}; {n} terms;" in out
        assert (f"0 = {a['text']}\n" in out) == (len(a["text"]) <= SUMMARY_FULL_CHARS)


def test_make_demo_prints_a_readable_derivation(capsys):
    recipe, lines = False, []
    for line in (ROOT / "Makefile").read_text().splitlines():
        if line.startswith("demo:"):
            recipe = True
        elif recipe and line.startswith("\t"):
            lines.append(line.strip())
        elif recipe:
            break
    derive = [shlex.split(ln)[1:] for ln in lines if re.match(r"\S*rpinn derive ", ln)]
    assert len(derive) == 1
    code, out, err = run_cli(derive[0], capsys)
    assert code == 0, err
    assert len(out) < 4000 and "ARR1" in out and "terms" in out
