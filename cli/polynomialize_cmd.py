"""``rpinn polynomialize``: the polynomial twin of a model with sqrt, exp, sin, ... as YAML."""
from __future__ import annotations

import click

from rpinn.cli.options import load_system, output_option, write_output


@click.command()
@click.argument("system")
@output_option("Write the YAML to this file instead of standard output.")
def polynomialize(system, output):
    """Print the polynomial twin of SYSTEM (a YAML path or a bundled name): one new variable per
    non-polynomial subterm with its defining equations, the branch and non-zero conditions as
    comments (docs/polynomialisation.md). rpinn reads the result back; structure, derive, learn,
    residuals and simulate also take the original model directly."""
    from rpinn.elimination.polynomial_twin import twin_yaml

    write_output(twin_yaml(load_system(system)), output, "the polynomial model")
