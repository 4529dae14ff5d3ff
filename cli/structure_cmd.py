"""``rpinn structure``: DM decomposition, redundancy, MSOs with their orders, fault isolability."""
from __future__ import annotations

import json

import click

from rpinn.cli.options import load_system, write_output


@click.command()
@click.argument("system")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text for people, json for programs (the report's to_dict()).")
@click.option("--output", "-o", type=click.Path(dir_okay=False, writable=True), default=None,
              help="Write to this file instead of standard output.")
def structure(system, fmt, output):
    """Structural analysis of SYSTEM (a YAML path or a bundled name).

    Prints the Dulmage-Mendelsohn decomposition, the structural redundancy,
    every MSO set with the highest derivative of each known signal in its ARR,
    the unknown parameters and faults it involves, the fault signature matrix
    and single-fault isolability.
    """
    from rpinn.elimination.structural import analyse
    report = analyse(load_system(system))
    if fmt == "json":
        write_output(json.dumps(report.to_dict(), indent=2) + "\n", output)
    else:
        write_output(report.to_text(), output)
