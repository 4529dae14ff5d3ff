"""``rpinn export``: write a standalone numpy-only residual-generator module."""
from __future__ import annotations

import click

from rpinn.cli import options as O


@click.command()
@O.system_argument
@O.output_option("Python file to write (numpy is its only dependency).", "--python", "python_path",
                  required=True)
@click.option("--calibrate", "nominal_path", type=click.Path(dir_okay=False), default=None,
              help="Fault-free record: include thresholds, so the module's detect() works.")
@O.no_sidecar_option
@O.fdi_options
def export(system, python_path, nominal_path, no_sidecar, **fdi):
    """Write the ARR residual generator of SYSTEM as a standalone Python module.

    The module gives the same numbers as `rpinn residuals` (it contains the same
    derivative estimation and the same compiled ARR programs); parameter values
    are folded in at export time.
    """
    from rpinn.elimination.fdi import calibrate_generator, export_python
    model = O.load_system(system)
    gen = O.generator(model, **fdi)
    cal = calibrate_generator(gen, nominal=O.load_data(model, nominal_path, no_sidecar), **O.rule(fdi)) if nominal_path else None
    O.write_output(export_python(gen, cal), python_path, "the module")
    click.echo(f"wrote {python_path}: {len(gen.names)} ARRs ({', '.join(gen.names)})"
               + (", with thresholds" if cal else ", without thresholds (pass --calibrate NOMINAL.csv)"))
