"""``rpinn learn``'s progress and loss figure, checked on a real (tiny) fit of the first-order lag.

- stderr not a terminal: plain lines (no carriage return) at a fixed interval, never silent;
- the epoch counter of every line is within its total, and the totals are the stages' real lengths;
- ``loss.png`` draws the total the optimiser minimised (``w_y·L_y + w_r·L_r`` in the joint stages,
  ``L_y`` in the warm-up) and each term at the epochs that recorded it, on a log scale.
"""
from __future__ import annotations

import io
import json
import re
from collections import Counter

import numpy as np
import pytest

from helpers import run_cli
from learning_fixtures import lag_bundle, lag_data

CONFIG = {"hidden": [12, 12], "warmup_epochs": 4, "warmup_lbfgs": 50, "epochs": 3, "lbfgs_iters": 100,
          "batch_size": 128, "w_y": 0.7, "w_r": 0.3}
LINE = re.compile(r"^\[(?P<stage>[^\]]+)\] epoch (?P<k>\d+)/(?P<n>\d+), \d+ s: loss=")


@pytest.fixture(params=["rpinn", "state-pinn"])
def learned(request, tmp_path, capsys, monkeypatch):
    import rpinn.learning.plots as plots
    import rpinn.learning.progress as progress
    monkeypatch.setattr(progress, "PLAIN_INTERVAL", 0.0, raising=False)     # a line per epoch instead of one per 5 s
    figures = {}
    save = plots._save

    def keep(fig, directory, name):
        figures[name] = [(ln.get_label(), ln.get_xdata(), ln.get_ydata()) for ln in fig.axes[0].get_lines()
                          if not ln.get_label().startswith("_")], \
            fig.axes[0].get_yscale()
        return save(fig, directory, name)

    monkeypatch.setattr(plots, "_save", keep)
    bundle, csv, cfg, res = tmp_path / "lag.json", tmp_path / "lag.csv", tmp_path / "cfg.json", tmp_path / "r.json"
    bundle.write_text(lag_bundle(with_model=True).to_json())
    d = lag_data()
    np.savetxt(csv, np.column_stack([d.t, d.inputs["u"], d.outputs["y"]]), delimiter=",", header="t,u,y",
               comments="", fmt="%.17g")
    cfg.write_text(json.dumps({**CONFIG, "method": request.param}))
    code, out, err = run_cli(["learn", bundle, "--data", csv, "--config", cfg, "-o", res,
                              "--plots", tmp_path / "figs"], capsys)
    assert code == 0, err
    return json.loads(res.read_text()), err, figures


def test_plain_progress_lines_with_counters_within_their_totals(learned):
    result, err, _ = learned
    assert "\r" not in err
    lines = [m for m in map(LINE.match, err.splitlines()) if m]
    history = result["history"]
    assert len(lines) == result["epochs"] == len(history["epoch"]) > 0    # one line per epoch at interval 0
    per_stage = Counter(history["stage"])
    for m in lines:
        assert 1 <= int(m["k"]) <= int(m["n"]), m.group(0)
    last = {m["stage"]: (int(m["k"]), int(m["n"])) for m in lines}
    assert set(last) == set(per_stage) >= {"warm-up", "warm-up L-BFGS", "joint", "joint L-BFGS"}
    for stage, (k, n) in last.items():
        assert k == per_stage[stage] <= n                 # the counter counts the stage's real epochs
    assert last["joint"][1] == CONFIG["epochs"] and last["warm-up"][1] == CONFIG["warmup_epochs"]
    assert last["joint L-BFGS"][1] == CONFIG["lbfgs_iters"] // 25      # the trainer's 25 iterations per epoch
    assert f"[done] {result['epochs']} training epochs in " in err


def test_loss_figure_draws_the_minimised_total_and_each_term(learned):
    result, _, figures = learned
    lines, scale = figures["loss.png"]
    assert scale == "log"
    curves = {label.split(",")[0].split(" =")[0]: (np.asarray(x), np.asarray(y)) for label, x, y in lines}
    assert set(curves) == {"total", "L_y (data)", "L_r (ARR residuals)"}
    total_label = next(label for label, _, _ in lines if label.startswith("total"))
    assert "0.7·L_y + 0.3·L_r" in total_label and "L_y in the warm-up" in total_label
    h = result["history"]
    epochs, stages = np.asarray(h["epoch"]), h["stage"]
    joint = np.array([s.startswith("joint") for s in stages])
    x_t, total = curves["total"]
    x_y, ly = curves["L_y (data)"]
    x_r, lr = curves["L_r (ARR residuals)"]
    assert np.array_equal(x_t, epochs) and np.array_equal(x_y, epochs)
    assert np.array_equal(x_r, epochs[joint])                         # L_r where it was recorded, not shifted
    assert np.allclose(total[joint], 0.7 * ly[joint] + 0.3 * lr, rtol=1e-9)
    assert np.allclose(total[~joint], ly[~joint], rtol=1e-12)


def test_plain_lines_every_interval_and_a_final_line():
    from rpinn.learning.config import FitConfig
    from rpinn.learning.progress import ProgressBar
    now = [0.0]
    s = io.StringIO()
    bar = ProgressBar.for_config(FitConfig(warmup_epochs=100), stream=s, interval=5.0, clock=lambda: now[0])
    for epoch in range(1, 101):
        now[0] = epoch * 0.5                                # an epoch every half second: a line every 10 epochs
        bar("warm-up", epoch, 1.0 / epoch, {"loss_y": 1.0 / epoch}, {"a": 1.0})
    now[0] = 80.0                                           # what follows the training is not counted
    bar.close()
    lines = s.getvalue().splitlines()
    assert [ln.split(",")[0] for ln in lines[:-1]] == [f"[warm-up] epoch {k}/100" for k in range(10, 101, 10)]
    assert lines[-1] == "[done] 100 training epochs in 50 s" and "\r" not in s.getvalue()
