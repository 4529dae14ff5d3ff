"""FitResult JSON/table, the progress bar (terminal only) and the plots."""
from __future__ import annotations

import io
import json
import math
import os

import numpy as np

from rpinn.learning.plots import write_plots
from rpinn.learning.progress import ProgressBar
from rpinn.learning.result import FitResult, rel_error


def result():
    return FitResult(method="rpinn", estimates={"a": 2.02, "b": 5.0}, true={"a": 2.0, "b": None}, seconds=1.5,
                     epochs=3, history={"epoch": [1, 2, 3], "stage": ["w", "j", "j"], "loss": [1.0, 0.5, float("nan")],
                                        "loss_y": [1.0, 0.4, 0.3], "param_a": [1.0, 1.9, 2.02], "param_b": [5, 5, 5]},
                     config={"seed": 0}, fitted={"y": np.zeros(4)}, measured={"y": np.ones(4)}, t=np.arange(4.0))


def test_json_exact_keys_and_rel_error():
    d = json.loads(result().to_json())
    assert list(d) == ["parameters", "reported", "reason", "identifiable_combinations", "warnings", "refinement",
                       "identifiability", "seconds", "epochs", "history", "config", "outcome"]
    assert math.isclose(d["parameters"]["a"]["rel_error"], 0.01)
    assert d["parameters"]["b"] == {"estimate": 5.0, "true": None, "rel_error": None, "identifiable": None,
                                    "status": "unknown", "std_error": None, "rpinn_estimate": 5.0}
    assert d["history"]["loss"][2] is None                       # NaN is not valid JSON
    assert rel_error(1.0, None) is None and rel_error(0.5, 0.0) == 0.5


def test_table():
    t = result().table()
    assert "1.000 %" in t and "rpinn: 3 epochs in 1.5 s" in t
    assert t.splitlines()[0].split() == ["parameter", "estimate", "std.", "error", "true", "rel.", "error"]


def test_a_non_identifiable_parameter_is_never_shown_as_an_estimate():
    r = result()
    r.identifiable = {"a": True, "b": False}
    r.combinations = [{"text": "a*b", "parameters": ["a", "b"], "estimate": 2.5, "std_error": 0.1}]
    t = r.table()
    assert "not identifiable" in t and "5" not in t.splitlines()[3].split()[1:2]
    assert "identifiable: a*b = 2.5 (std. error 0.1)" in t
    d = r.to_dict()
    assert d["parameters"]["b"]["estimate"] is None and d["parameters"]["b"]["identifiable"] is False


def test_progress_only_when_enabled():
    s = io.StringIO()
    ProgressBar(stream=s)("joint", 1, 0.5, {"loss_y": 0.1}, {"a": 1.0})    # not a terminal: a line every 5 s
    assert s.getvalue() == ""
    s = io.StringIO()
    bar = ProgressBar(10, stream=s, enabled=True, interval=0.0)
    bar("joint", 2, 0.5, {"loss_y": 0.1}, {"a": 1.25})
    bar.close()
    assert "[joint] epoch 2/10" in s.getvalue() and "a=1.25" in s.getvalue() and s.getvalue().endswith("\n")


def test_plots(tmp_path):
    paths = write_plots(result(), str(tmp_path / "p"))
    assert sorted(os.path.basename(p) for p in paths) == ["loss.png", "outputs.png", "param_a.png", "param_b.png"]
    assert all(os.path.getsize(p) > 1000 for p in paths)
