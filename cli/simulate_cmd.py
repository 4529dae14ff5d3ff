"""``rpinn simulate``: simulate a model and write a CSV data set (+ JSON sidecar)."""
from __future__ import annotations

import sys

import click

from rpinn.cli.options import Number, POSITIVE


@click.command()
@click.argument("system")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="CSV file to write (and FILE.json beside it); default: CSV to stdout, no sidecar.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Random seed (inputs and noise).")
@click.option("--t-end", type=POSITIVE, default=None, help="Record length in seconds (samples t = 0 .. t_end - dt).")
@click.option("--dt", type=POSITIVE, default=None, help="Step and sampling interval in seconds.")
@click.option("--solver", type=click.Choice(["rk4", "scipy"]), default=None,
              help="Fixed-step RK4 (the paper's) or scipy's adaptive solve_ivp.")
@click.option("--snr-db", type=Number(allow_inf=True), default=None,
              help="Signal-to-noise ratio in dB on every measured output and input (inf: no noise).")
@click.option("--with-states", is_flag=True, help="Also write the clean states and algebraic variables.")
@click.option("--fault", "faults", multiple=True, metavar="NAME=SIZE@TIME",
              help="Inject a step fault, e.g. f1=0.5@0.5 (repeatable).")
def simulate(system, output, seed, t_end, dt, solver, snr_db, with_states, faults):
    """Simulate SYSTEM (a YAML path or a bundled name) with the defaults of its simulation: section."""
    from rpinn.cli.options import load_system
    from rpinn.elimination.simulation import parse_fault, simulate as run

    model = load_system(system)
    result = run(model, seed=seed, t_end=t_end, dt=dt, solver=solver, snr_db=snr_db,
                 faults=[parse_fault(f) for f in faults])
    if output:
        result.to_csv(output, with_states=with_states)
        click.echo(f"wrote {output} ({result.t.size} samples) and {output}.json", err=True)
    else:
        sys.stdout.write(result.to_csv(None, with_states=with_states))
