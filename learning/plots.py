"""Figures like the seed paper's (matplotlib, Agg backend): loss (Fig. 2), parameters (Figs. 3-4), outputs (Fig. 5)."""
from __future__ import annotations

import os

import numpy as np


def write_plots(result, directory: str) -> list[str]:
    """Write ``loss.png``, ``param_<name>.png`` per parameter and ``outputs.png``; return the paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(directory, exist_ok=True)
    h = result.history
    paths = []
    epochs = np.asarray(h.get("epoch", []))

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    curves, notes = loss_curves(h, result.config)
    for label, x, y in curves:
        total = label.startswith("total")
        ax.plot(x, _positive(y), color="k" if total else None, lw=1.6 if total else 0.9, label=label)
    ax.set_yscale("log")
    _stages(ax, h, named=True)
    for i, note in enumerate(notes):
        ax.text(0.01, 0.02 + 0.05 * i, note, transform=ax.transAxes, fontsize=7, color="0.3")
    ax.set_xlabel("epoch"); ax.set_ylabel("loss (log scale)"); ax.set_title("Loss per epoch")
    if curves:
        ax.legend(fontsize=7)
    paths.append(_save(fig, directory, "loss.png"))

    for name, est in result.estimates.items():
        fig, ax = plt.subplots(figsize=(6, 4))
        series = h.get("param_" + name, [])
        if len(series):
            ax.plot(epochs[:len(series)], series, label=f"estimate of {name}")
        true = result.true.get(name)
        if true is not None:
            ax.axhline(true, color="k", ls="--", lw=1, label=f"true {name} = {true:g}")
        _stages(ax, h)
        ax.set_xlabel("epoch"); ax.set_ylabel(name); ax.set_title(f"Estimation of {name}"); ax.legend()
        paths.append(_save(fig, directory, f"param_{name}.png"))

    names = list(result.fitted)
    if names and result.t is not None:
        fig, axes = plt.subplots(len(names), 1, figsize=(7, 2.6 * len(names)), sharex=True, squeeze=False)
        for ax, n in zip(axes[:, 0], names):
            ax.plot(result.t, result.measured[n], ".", ms=1.5, alpha=0.5, label=f"measured {n}")
            ax.plot(result.t, result.fitted[n], lw=1.0, label=f"fitted {n}")
            ax.set_ylabel(n); ax.legend(loc="best")
        axes[-1, 0].set_xlabel("t [s]")
        fig.suptitle("Measured vs fitted signals")
        paths.append(_save(fig, directory, "outputs.png"))
    return paths


#: The loss terms a fit records (unweighted), and how the legend names them.
PARTS = {"loss_y": "L_y (data)", "loss_r": "L_r (ARR residuals)", "loss_c": "L_c (joins)"}
#: Which stage kinds (:func:`rpinn.learning.progress.stage_kind`) record each term.
_RECORDED_IN = {"loss_y": ("data", "joint"), "loss_r": ("physics", "joint"), "loss_c": ("joint",)}


def loss_curves(history: dict, config: dict | None = None):
    """The curves of ``loss.png``: ``([(label, epochs, values)], notes)``.

    The total is what the optimiser minimised in each stage: the data term alone in the warm-up, the
    ARR term alone in a physics init, ``w_y·L_y + w_r·L_r (+ w_c·L_c)`` in the joint stages (weights from
    ``config``). Each term is drawn unweighted, at the epochs that recorded it: a term the history holds
    for fewer epochs than it has is placed by its stages' kinds, and is left out with a note when that
    does not account for its length (never drawn against the wrong epochs).
    """
    from .progress import stage_kind

    epochs = np.asarray(history.get("epoch", []), dtype=float)
    if not len(epochs):
        return [], []
    kinds = [stage_kind(s) for s in history.get("stage", [None] * len(epochs))]
    present = [k for k in PARTS if len(history.get(k, ()))]
    w = {k: (config or {}).get(k) for k in ("w_y", "w_r", "w_c")}
    what = []
    if "joint" in kinds:
        terms = [f"{_g(w['w_y'])}·L_y", f"{_g(w['w_r'])}·L_r"] + ([f"{_g(w['w_c'])}·L_c"] if "loss_c" in present else [])
        what.append(" + ".join(terms))
    if "data" in kinds:
        what.append("L_y in the warm-up")
    if "physics" in kinds:
        what.append("L_r in the physics init")
    curves = [("total = " + "; ".join(what) if what else "total loss", epochs,
               np.asarray(history.get("loss", []), dtype=float))]
    notes = []
    for key in present:
        values = np.asarray(history[key], dtype=float)
        if len(values) == len(epochs):
            x = epochs
        else:
            mask = np.array([k in _RECORDED_IN[key] for k in kinds])
            if None in kinds or int(mask.sum()) != len(values):
                notes.append(f"{key}: {len(values)} values for {len(epochs)} epochs, stages unknown: not drawn")
                continue
            x = epochs[mask]
        curves.append((f"{PARTS[key]}, unweighted", x, values))
    return curves, notes


def _g(weight) -> str:
    return "?" if weight is None else f"{float(weight):g}"


def _positive(y):
    """Non-positive values cannot be drawn on a log scale: gaps, not a clipped floor."""
    y = np.asarray(y, dtype=float)
    return np.where(y > 0, y, np.nan)


def _stages(ax, h, named: bool = False):
    stages = h.get("stage", [])
    for i in range(len(stages)):
        if i == 0 or stages[i] != stages[i - 1]:
            if i:
                ax.axvline(h["epoch"][i], color="0.7", lw=0.6)
            if named:
                ax.text(h["epoch"][i], 1.0, " " + stages[i], transform=ax.get_xaxis_transform(), fontsize=6,
                        rotation=90, va="top", ha="left", color="0.4")


def _save(fig, directory, name):
    import matplotlib.pyplot as plt
    path = os.path.join(directory, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
