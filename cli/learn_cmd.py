"""``rpinn learn``: fit the unknown parameters with R-PINNs (or the state-PINN baseline).

The glue between both halves: derive the ARR bundle (sympy side), load or
simulate the data (numpy), and call :func:`rpinn.learning.fit` (torch).
"""
from __future__ import annotations

import json
import sys

import click

from rpinn.elimination.arr import DataError, RpinnError, TrainingError


def _bundle_and_data(system: str, data_path: str | None, seed: int, method: str):
    if system.endswith(".json"):
        from rpinn.elimination.arr import ArrBundle
        try:
            with open(system) as fh:
                bundle = ArrBundle.from_json(fh.read(), file=system)
        except OSError as exc:
            raise DataError(f"cannot read bundle: {exc.strerror}", file=system, fix="check the path") from None
        if data_path is None:
            raise DataError("a bundle file has no model to simulate", file=system,
                            fix="give --data FILE, or pass the YAML model instead of the bundle")
        inputs, outputs, name = bundle.signal_names("input"), bundle.signal_names("output"), bundle.system
        model = None
    else:
        from rpinn.cli.common import load_system
        model = load_system(system)
        from rpinn.elimination.derive import derive
        bundle = derive(model)
        inputs, outputs, name = list(model.inputs), list(model.outputs), model.name
    if data_path is not None:
        from rpinn.elimination.arr import load_data
        data = load_data(data_path, inputs=inputs, outputs=outputs, system=name)
    else:
        from rpinn.elimination.simulation import simulate
        data = simulate(model, seed=seed)
    return bundle, data


def _config_file(path: str) -> dict:
    from dataclasses import fields

    from rpinn.learning import FitConfig
    try:
        with open(path) as fh:
            raw = json.load(fh)
    except OSError as exc:
        raise TrainingError(f"cannot read the configuration: {exc.strerror}", file=path, fix="check the path") from None
    except json.JSONDecodeError as exc:
        raise TrainingError(f"invalid JSON: {exc.msg} at line {exc.lineno}", file=path,
                            fix="write a JSON object of FitConfig fields") from None
    known = {f.name for f in fields(FitConfig)}
    if not isinstance(raw, dict) or set(raw) - known:
        bad = sorted(set(raw) - known) if isinstance(raw, dict) else raw
        raise TrainingError(f"unknown configuration keys {bad}", file=path,
                            fix=f"use fields of FitConfig: {', '.join(sorted(known))}")
    if "hidden" in raw:
        raw["hidden"] = tuple(raw["hidden"])
    return raw


@click.command("learn")
@click.argument("system")
@click.option("--data", "data_path", type=click.Path(dir_okay=False), default=None,
              help="CSV/NPZ data set (default: simulate the model's default data set).")
@click.option("--method", type=click.Choice(["rpinn", "state-pinn"]), default="rpinn", show_default=True,
              help="rpinn: fit the ARRs (states eliminated); state-pinn: the classic PINN baseline with a network for every state.")
@click.option("--arrs", default=None, help="Comma-separated ARR names (default: automatic selection).")
@click.option("--epochs", type=int, default=None, help="Adam epochs of the joint stage.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the network and the simulation.")
@click.option("--device", default="cpu", show_default=True, help="cpu or cuda.")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None, help="Write result.json here.")
@click.option("--plots", type=click.Path(file_okay=False), default=None, help="Write PNG figures to this folder.")
@click.option("--paper", is_flag=True, help="The seed paper's configuration as printed.")
@click.option("--engine", type=click.Choice(["taylor", "autograd"]), default=None, help="Derivative engine.")
@click.option("--dtype", type=click.Choice(["float32", "float64"]), default=None,
              help="Floating-point precision of the networks and residuals (default from the configuration).")
@click.option("--threads", type=int, default=None, help="torch intra-op threads (default 1).")
@click.option("--max-seconds", type=float, default=None, help="Training time budget.")
@click.option("--continuity", type=click.Choice(["none", "values", "structural"]), default=None,
              help="Join neighbouring segments where the signals are continuous (default none; state-pinn "
                   "joins its states for values or structural; docs/learning.md).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="JSON file of FitConfig fields (docs/learning.md); command-line options win.")
def learn(system, data_path, method, arrs, epochs, seed, device, output, plots, paper, engine, dtype, threads,
          max_seconds, continuity, config_path):
    """Learn the unknown parameters of SYSTEM from measured inputs and outputs."""
    from rpinn.learning import FitConfig, fit
    from rpinn.learning import paper as paper_config
    from rpinn.learning.progress import ProgressBar

    opts = _config_file(config_path) if config_path else {}
    opts.update({"method": method, "seed": seed, "device": device})
    if arrs:
        opts["arrs"] = [a.strip() for a in arrs.split(",") if a.strip()]
    for key, val in (("epochs", epochs), ("engine", engine), ("dtype", dtype), ("threads", threads),
                     ("max_seconds", max_seconds), ("continuity", continuity)):
        if val is not None:
            opts[key] = val
    config = (paper_config(**opts) if paper else FitConfig(**opts)).validate()
    bundle, data = _bundle_and_data(system, data_path, seed, method)
    bar = ProgressBar(config.warmup_epochs + config.epochs)
    try:
        result = fit(bundle, data, config, progress=bar)
    except TrainingError as exc:
        bar.close()
        partial = getattr(exc, "result", None)
        if partial is not None and output:
            with open(output, "w") as fh:
                fh.write(partial.to_json())
        raise
    bar.close()
    for w in result.warnings:
        click.echo(f"warning: {w}", err=True)
    click.echo(result.table())
    if output:
        try:
            with open(output, "w") as fh:
                fh.write(result.to_json())
        except OSError as exc:
            raise DataError(f"cannot write the result: {exc.strerror}", file=output, fix="check the path") from None
    if plots:
        from rpinn.learning.plots import write_plots
        for p in write_plots(result, plots):
            click.echo(f"wrote {p}", err=True)
