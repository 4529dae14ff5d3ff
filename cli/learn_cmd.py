"""``rpinn learn``: fit the unknown parameters with R-PINNs (or the state-PINN baseline).

A thin layer over :func:`rpinn.learning.fit_model`, which holds the policy
(bundle or derive, data file or simulation, configuration).
"""
from __future__ import annotations

import click

from rpinn.cli import options as O
from rpinn.elimination.arr import TrainingError


@click.command("learn")
@O.system_argument
@click.option("--data", "data_path", type=click.Path(dir_okay=False), default=None,
              help="CSV/NPZ data set (default: simulate the model's default data set).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the network and the simulation.")
@O.output_option("Write result.json here.")
@click.option("--plots", type=click.Path(file_okay=False), default=None, help="Write PNG figures to this folder.")
@click.option("--refine", type=click.Choice(["output-error", "none"]), default="output-error", show_default=True,
              help="After the R-PINN, refine by output-error least squares on the model's simulator "
                   "(parameters and initial state; needs the model, not a bundle). result.json keeps both.")
@O.fit_options
def learn(system, data_path, seed, output, plots, refine, **fit_opts):
    """Learn the unknown parameters of SYSTEM from measured inputs and outputs.

    SYSTEM is a YAML model, a bundled name, or an ARR bundle (.json, from
    `rpinn derive --format json`; it needs --data). Parameters that are not
    identifiable are shown as such, with their identifiable combinations.
    """
    from rpinn.learning import fit_model
    from rpinn.learning.plots import write_plots
    from rpinn.learning.progress import ProgressBar

    config = O.fit_config(seed=seed, **fit_opts)
    bar = ProgressBar(config.warmup_epochs + config.epochs)
    try:
        result = fit_model(O.load_source(system), data_path, config, seed=seed, progress=bar, refine=refine)
    except TrainingError as exc:
        if getattr(exc, "result", None) is not None and output:
            O.write_output(exc.result.to_json(), output, "the partial result")
        raise
    finally:
        bar.close()
    for w in result.warnings:
        click.echo(f"warning: {w}", err=True)
    click.echo(result.table())
    if output:
        O.write_output(result.to_json(), output, "the result")
    for p in write_plots(result, plots) if plots else ():
        click.echo(f"wrote {p}", err=True)
