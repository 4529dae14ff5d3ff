"""``rpinn learn``: fit the unknown parameters with R-PINNs (or the state-PINN baseline).

A thin layer over :func:`rpinn.learning.fit_model`, which holds the policy
(bundle or derive, data file or simulation, configuration).
"""
from __future__ import annotations

import click

from rpinn.cli import options as O
from rpinn.elimination.arr import TrainingError
from rpinn.elimination.arr.fleet import is_many


@click.command("learn")
@O.system_argument
@click.option("--data", "data_path", default=None,
              help="CSV/NPZ/Parquet data set (default: simulate the model's default data set); a glob or a "
                   "folder: a fleet, one row of estimates per record (-o TABLE, --results DIR).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the network and the simulation.")
@O.output_option("Write result.json here.")
@click.option("--plots", type=click.Path(file_okay=False), default=None, help="Write PNG figures to this folder.")
@click.option("--refine", type=click.Choice(list(O.REFINE_NAMES)), default="output-error", show_default=True,
              help="After the R-PINN, refine by output-error least squares on the model's simulator "
                   "(parameters and initial state; needs the model, not a bundle). result.json keeps both.")
@O.fit_options
@O.no_sidecar_option
@O.no_cache_option
@click.option("--results", "results_dir", type=click.Path(file_okay=False), default=None,
              help="Fleet: write <record>.result.json for every record into this folder.")
@O.fleet_options
def learn(system, data_path, seed, output, plots, refine, no_sidecar, no_cache, results_dir, scheduler, workers,
          **fit_opts):
    """Learn the unknown parameters of SYSTEM from measured inputs and outputs.

    SYSTEM is a YAML model, a bundled name, or an ARR bundle (.json, from
    `rpinn derive --format json`; it needs --data). Parameters that are not
    identifiable are shown as such, with their identifiable combinations.
    """
    from rpinn.learning import fit_model
    from rpinn.learning.plots import write_plots
    from rpinn.learning.progress import ProgressBar

    config = O.fit_config(seed=seed, **fit_opts)
    if data_path and is_many(data_path):
        from rpinn.learning.fleet import fit_fleet
        return O.write_rows(fit_fleet(O.cached_source(O.load_source(system), no_cache), data_path, config, seed=seed, refine=refine,
                                      results_dir=results_dir, scheduler=scheduler, workers=workers), output)
    bar = ProgressBar.for_config(config)
    try:
        source = O.cached_source(O.load_source(system), no_cache)
        result = fit_model(source, O.data_for(source, data_path, no_sidecar), config, seed=seed, progress=bar,
                           refine=refine)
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
