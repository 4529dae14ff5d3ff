"""``rpinn export``: write a standalone numpy-only residual-generator module."""
from __future__ import annotations

from pathlib import Path

import click

from rpinn.cli.residuals_cmd import fdi_options, load, make_generator, rule_kwargs
from rpinn.elimination.arr import DataError


@click.command()
@click.argument("system")
@click.option("--python", "python_path", required=True, type=click.Path(dir_okay=False),
              help="Python file to write (numpy is its only dependency).")
@click.option("--calibrate", "nominal_path", type=click.Path(dir_okay=False), default=None,
              help="Fault-free record: include thresholds, so the module's detect() works.")
@fdi_options
def export(system, python_path, nominal_path, bundle_path, method, arrs, param, params_path, differentiator,
           window, degree, quantile, margin, persistence):
    """Write the ARR residual generator of SYSTEM as a standalone Python module.

    The module gives the same numbers as `rpinn residuals` (it contains the same
    derivative estimation and the same compiled ARR programs); parameter values
    are folded in at export time.
    """
    from rpinn.cli.common import load_system
    from rpinn.elimination.fdi.export import export_python
    from rpinn.elimination.fdi.report import calibrate_generator
    model = load_system(system)
    gen = make_generator(model, bundle_path=bundle_path, method=method, arrs=arrs, param=param,
                         params_path=params_path, differentiator=differentiator, window=window, degree=degree)
    cal = None
    if nominal_path:
        cal = calibrate_generator(gen, nominal=load(model, nominal_path), source=f"fault-free record {nominal_path}",
                                  **rule_kwargs(quantile, margin, persistence))
    source = export_python(gen, cal)
    try:
        Path(python_path).write_text(source)
    except OSError as exc:
        raise DataError(f"cannot write the module ({exc.strerror or exc})", file=python_path,
                        fix="give a writable path") from None
    click.echo(f"wrote {python_path}: {len(gen.names)} ARRs ({', '.join(gen.names)})"
               + (", with thresholds" if cal else ", without thresholds (pass --calibrate NOMINAL.csv)"))
