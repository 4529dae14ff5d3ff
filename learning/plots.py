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

    fig, ax = plt.subplots(figsize=(6, 4))
    if len(epochs):
        ax.semilogy(epochs, np.maximum(np.asarray(h["loss"], float), 1e-300), label="total loss")
        for key in ("loss_y", "loss_r"):
            if key in h and len(h[key]) == len(epochs):
                ax.semilogy(epochs, np.maximum(np.asarray(h[key], float), 1e-300), lw=0.8, label=key)
    _stages(ax, h)
    ax.set_xlabel("epoch"); ax.set_ylabel("loss"); ax.set_title("Total loss per epoch"); ax.legend()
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


def _stages(ax, h):
    stages = h.get("stage", [])
    for i in range(1, len(stages)):
        if stages[i] != stages[i - 1]:
            ax.axvline(h["epoch"][i], color="0.7", lw=0.6)


def _save(fig, directory, name):
    import matplotlib.pyplot as plt
    path = os.path.join(directory, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
