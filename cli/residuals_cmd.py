"""``rpinn residuals``: alarms and single-fault diagnosis of a record (:func:`rpinn.elimination.fdi.diagnose`)."""
from __future__ import annotations

import json

import click

from rpinn.cli import options as O
from rpinn.elimination.arr import DataError
from rpinn.elimination.arr.fleet import is_many


@click.command()
@O.system_argument
@click.option("--data", "data_path", required=True,
              help="Record to diagnose (CSV/.npz/.parquet); a glob or a folder: a fleet, one row per record.")
@O.calibrate_option
@O.no_sidecar_option
@click.option("--fault-free-until", type=O.Number(), default=None,
              help="Calibrate on the data up to this time instead (declared fault-free).")
@O.fdi_options
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="Report as a text table or as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False), default=None,
              help="Write one PNG per ARR (normalised residual, threshold, masked zones, fault time).")
@O.output_option("Write the report here (a fleet's table: .parquet or .csv).")
@O.fleet_options
def residuals(system, data_path, nominal_path, fault_free_until, fmt, plots_dir, output, scheduler, workers, no_sidecar,
              **fdi):
    """Evaluate the ARRs of SYSTEM on --data: alarms (and when), and the single-fault diagnosis.

    Thresholds are calibrated on fault-free data: --calibrate NOMINAL.csv (for one
    record, each ARR's threshold raised to that of the model's nominal records
    where higher: one record shows only its own input steps), an initial window of --data
    declared fault-free (--fault-free-until T), or by default nominal records
    simulated by the model at the sampling and noise level of --data (no sample
    of --data is used). The report says which.

    A glob or a folder as --data is a fleet: one row per record (-o .parquet or
    .csv), thresholds made once (without --calibrate: simulated at the first
    record's sampling and noise level; rows of records that differ say so).
    A Parquet record of more than 5e6 samples is diagnosed out of core.
    """
    from rpinn.elimination.fdi import diagnose, plots
    if nominal_path and fault_free_until is not None:
        raise DataError("give either --calibrate or --fault-free-until, not both", where="--calibrate",
                        fix="drop one of them")
    model = O.load_system(system)
    gen = O.generator(model, **fdi)
    if is_many(data_path) or (nominal_path and is_many(nominal_path)):
        from rpinn.elimination.fdi.fleet import diagnose_fleet
        return O.write_rows(diagnose_fleet(gen, data_path, nominal_path or fault_free_until, model=model,
                                           scheduler=scheduler, workers=workers, **O.rule(fdi)), output)
    from rpinn.elimination.fdi.fleet import diagnose_large, is_out_of_core
    if is_out_of_core(data_path):  # one record larger than memory: chunked, no residual sample kept
        if plots_dir:
            raise DataError("--plots needs the residuals in memory; this record is diagnosed out of core",
                            file=data_path, where="--plots", fix="drop --plots")
        report = diagnose_large(gen, data_path, nominal_path or fault_free_until, model=model, **O.rule(fdi))
    else:
        data = O.load_data(model, data_path, no_sidecar)
        report = diagnose(gen, data, O.load_data(model, nominal_path, no_sidecar) if nominal_path else fault_free_until,
                          model=model if fault_free_until is None else None, **O.rule(fdi))
        if plots_dir:
            plots.write_plots(report, plots_dir, plots.fault_times(data.meta))
    O.write_output(json.dumps(report.to_dict(), indent=2) + "\n" if fmt == "json" else report.to_text(), output,
                   "the report")
