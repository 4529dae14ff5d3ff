"""``rpinn residuals``: alarms and single-fault diagnosis of a record (:func:`rpinn.elimination.fdi.diagnose`)."""
from __future__ import annotations

import json

import click

from rpinn.cli import options as O
from rpinn.elimination.arr import DataError


@click.command()
@O.system_argument
@click.option("--data", "data_path", required=True, type=click.Path(dir_okay=False), help="Record to diagnose (CSV/.npz).")
@O.calibrate_option
@click.option("--fault-free-until", type=float, default=None,
              help="Calibrate on the data up to this time instead (declared fault-free).")
@O.fdi_options
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="Report as a text table or as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False), default=None,
              help="Write one PNG per ARR (normalised residual, threshold, masked zones, fault time).")
@O.output_option("Write the report here.")
def residuals(system, data_path, nominal_path, fault_free_until, fmt, plots_dir, output, **fdi):
    """Evaluate the ARRs of SYSTEM on --data: alarms (and when), and the single-fault diagnosis.

    Thresholds are calibrated on fault-free data: --calibrate NOMINAL.csv, or an
    initial window of --data declared fault-free (--fault-free-until T; default
    the first 25 % of the record). The report says which was used.
    """
    from rpinn.elimination.fdi import diagnose, plots
    if nominal_path and fault_free_until is not None:
        raise DataError("give either --calibrate or --fault-free-until, not both", where="--calibrate",
                        fix="drop one of them")
    model = O.load_system(system)
    gen = O.generator(model, **fdi)
    data = model.load_data(data_path)
    report = diagnose(gen, data, model.load_data(nominal_path) if nominal_path else fault_free_until, **O.rule(fdi))
    if plots_dir:
        plots.write_plots(report, plots_dir, plots.fault_times(data.meta))
    O.write_output(json.dumps(report.to_dict(), indent=2) + "\n" if fmt == "json" else report.to_text(), output,
                   "the report")
