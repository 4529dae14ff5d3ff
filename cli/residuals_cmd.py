"""``rpinn residuals``: ARR residuals on data, alarms and single-fault diagnosis."""
from __future__ import annotations

import json
from pathlib import Path

import click

from rpinn.elimination.arr import DataError, FormatError

#: Fraction of the record used as the fault-free window when no --calibrate file is given.
DEFAULT_FAULT_FREE_FRACTION = 0.25


def split_names(values) -> list[str] | None:
    out = [n.strip() for v in values for n in v.split(",") if n.strip()]
    return out or None


def parse_params(pairs, params_path) -> dict[str, float]:
    """``--params result.json`` then ``--param NAME=VALUE`` (the latter wins)."""
    from rpinn.elimination.fdi.residuals import parameters_from_result
    out = parameters_from_result(params_path) if params_path else {}
    for p in pairs:
        name, eq, value = p.partition("=")
        try:
            if not eq or not name.strip():
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise FormatError(f"cannot read --param {p!r}", where="--param", fix="write NAME=VALUE, e.g. alpha=200") from None
    return out


def get_bundle(model, bundle_path: str | None, method: str | None):
    """The ARR bundle: read from ``--bundle`` or derived from the model."""
    from rpinn.elimination.arr import ArrBundle
    if bundle_path:
        try:
            text = Path(bundle_path).read_text()
        except OSError as exc:
            raise FormatError(f"cannot read the bundle ({exc.strerror or exc})", file=bundle_path,
                              fix="write it with `rpinn derive SYSTEM --format json -o FILE`") from None
        bundle = ArrBundle.from_json(text, file=bundle_path)
        if bundle.system != model.name:
            raise FormatError(f"bundle is for system {bundle.system!r}, the model is {model.name!r}",
                              file=bundle_path, fix="derive the bundle from this model")
        return bundle
    try:
        from rpinn.elimination.derive import derive
    except ImportError:
        raise FormatError("ARR derivation is not available in this installation", where="--bundle",
                          fix="pass --bundle FILE written by `rpinn derive --format json`") from None
    return derive(model, method) if method else derive(model)


def make_generator(model, *, bundle_path, method, arrs, param, params_path, differentiator, window, degree):
    from rpinn.elimination.fdi.differentiators import make_differentiator
    from rpinn.elimination.fdi.residuals import ResidualGenerator
    bundle = get_bundle(model, bundle_path, method)
    opts = {}
    if differentiator == "savgol":
        opts = {"window": window, "degree": degree}
    elif window is not None or degree is not None:
        raise DataError("--window/--degree apply to the savgol differentiator only", where="--differentiator",
                        fix="drop them, or use --differentiator savgol")
    diff = make_differentiator(differentiator, **opts)
    return ResidualGenerator(bundle, parse_params(param, params_path), arrs=split_names(arrs), differentiator=diff)


def load(model, path):
    from rpinn.elimination.arr import load_data
    return load_data(path, inputs=list(model.inputs), outputs=list(model.outputs), system=model.name)


def fault_times(meta) -> list[tuple[str, float]]:
    """Injected faults recorded in a simulation sidecar (for plots), as (name, time)."""
    out = []
    for f in (meta or {}).get("faults", []) or []:
        if isinstance(f, dict) and "time" in f:
            try:
                out.append((str(f.get("name", "fault")), float(f["time"])))
            except (TypeError, ValueError):
                continue
        elif isinstance(f, str) and "@" in f:
            try:
                out.append((f.split("=")[0], float(f.split("@")[1])))
            except ValueError:
                continue
    return out


def fdi_options(fn):
    """Options shared by `residuals` and `export`."""
    from rpinn.elimination.fdi.differentiators import REGISTRY
    opts = [
        click.option("--bundle", "bundle_path", type=click.Path(dir_okay=False), default=None,
                     help="ARR bundle JSON (`rpinn derive --format json`); default: derive from SYSTEM."),
        click.option("--method", default=None, help="Elimination method when deriving (default: rpinn's default)."),
        click.option("--arrs", multiple=True, help="ARRs to use (repeat or comma-separate; default all)."),
        click.option("--param", multiple=True, help="Parameter value NAME=VALUE (repeatable)."),
        click.option("--params", "params_path", type=click.Path(dir_okay=False), default=None,
                     help="Parameter values from a `rpinn learn` result.json (default: the model's true values)."),
        click.option("--differentiator", type=click.Choice(sorted(n for n in REGISTRY if n != "given")),
                     default="savgol", show_default=True, help="How signal derivatives are estimated."),
        click.option("--window", type=int, default=None,
                     help="Savitzky-Golay window in samples (odd; default 4 % of the record)."),
        click.option("--degree", type=int, default=None,
                     help="Savitzky-Golay polynomial degree (default: highest order needed, at least 2)."),
        click.option("--quantile", type=float, default=None, help="Threshold quantile of |residual statistic| on fault-free data (0.999)."),
        click.option("--margin", type=float, default=None, help="Threshold margin factor (2)."),
        click.option("--persistence", type=int, default=None, help="Samples in a row above threshold to alarm (1)."),
    ]
    for o in reversed(opts):
        fn = o(fn)
    return fn


def rule_kwargs(quantile, margin, persistence) -> dict:
    return {k: v for k, v in (("quantile", quantile), ("margin", margin), ("persistence", persistence))
            if v is not None}


@click.command()
@click.argument("system")
@click.option("--data", "data_path", required=True, type=click.Path(dir_okay=False), help="Record to diagnose (CSV/.npz).")
@click.option("--calibrate", "nominal_path", type=click.Path(dir_okay=False), default=None,
              help="Fault-free record for the thresholds (default: the first 25 % of --data, declared fault-free).")
@click.option("--fault-free-until", type=float, default=None,
              help="Calibrate on the data up to this time instead (declared fault-free).")
@fdi_options
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="Report as a text table or as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False), default=None,
              help="Write one PNG per ARR (normalised residual, threshold, masked zones, fault time).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None, help="Write the report here.")
def residuals(system, data_path, nominal_path, fault_free_until, bundle_path, method, arrs, param, params_path,
              differentiator, window, degree, quantile, margin, persistence, fmt, plots_dir, output):
    """Evaluate the ARRs of SYSTEM on --data: alarms (and when), and the single-fault diagnosis.

    Thresholds are calibrated on fault-free data: --calibrate NOMINAL.csv, or an
    initial window of --data declared fault-free (--fault-free-until T; default
    the first 25 % of the record). The report says which was used.
    """
    from rpinn.cli.common import load_system, write_output
    from rpinn.elimination.fdi.report import calibrate_generator, diagnose
    model = load_system(system)
    gen = make_generator(model, bundle_path=bundle_path, method=method, arrs=arrs, param=param,
                         params_path=params_path, differentiator=differentiator, window=window, degree=degree)
    data = load(model, data_path)
    rule = rule_kwargs(quantile, margin, persistence)
    after = None
    if nominal_path and fault_free_until is not None:
        raise DataError("give either --calibrate or --fault-free-until, not both", where="--calibrate",
                        fix="drop one of them")
    if nominal_path:
        cal = calibrate_generator(gen, nominal=load(model, nominal_path), source=f"fault-free record {nominal_path}",
                                  **rule)
    else:
        t0, t1 = float(data.t[0]), float(data.t[-1])
        explicit = fault_free_until is not None
        until = fault_free_until if explicit else t0 + DEFAULT_FAULT_FREE_FRACTION * (t1 - t0)
        source = (f"initial window t <= {until:g} of {data_path}, declared fault-free"
                  + ("" if explicit else " (no --calibrate given: default first 25 % of the record; "
                     "pass --calibrate NOMINAL.csv to calibrate on a separate fault-free record)"))
        cal = calibrate_generator(gen, data=data, fault_free_until=until, source=source, **rule)
        after = until
    report = diagnose(gen, data, cal, after=after)
    if plots_dir:
        write_plots(report, plots_dir, fault_times(data.meta))
    if fmt == "json":
        write_output(json.dumps(report.to_dict(), indent=2) + "\n", output)
    else:
        write_output(report.to_text(), output)


def write_plots(report, plots_dir: str, faults: list[tuple[str, float]]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from rpinn.elimination.fdi.report import normalised
    out = Path(plots_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DataError(f"cannot create the plot folder ({exc.strerror or exc})", file=plots_dir,
                        fix="give a writable folder") from None
    t = report.residuals.t
    for name, alarm in report.alarms.items():
        fig, ax = plt.subplots(figsize=(8, 3.2))
        r = normalised(report, name)
        ax.plot(t, r, lw=0.8, label=f"|{name}| / threshold")
        ax.axhline(1.0, color="r", lw=1, label="threshold")
        masked = ~report.residuals.valid[name]
        if masked.any():
            ax.fill_between(t, 0, 1, where=masked, transform=ax.get_xaxis_transform(), color="0.85",
                            label="masked", step="mid")
        for fname, ft in faults:
            ax.axvline(ft, color="k", ls="--", lw=1, label=f"{fname} injected")
        if alarm.first_alarm is not None:
            ax.axvline(alarm.first_alarm, color="r", ls=":", lw=1, label="first alarm")
        if report.checked_after is not None:
            ax.axvspan(t[0], report.checked_after, color="g", alpha=0.08, label="calibration window")
        finite = r[np.isfinite(r)]
        if finite.size and np.max(finite) > 0:
            ax.set_yscale("log")
            ax.set_ylim(max(np.min(finite[finite > 0], initial=1e-3), 1e-4), max(10.0, 2 * np.max(finite)))
        ax.set_xlabel("t")
        ax.set_title(f"{name}: {'ALARM at t = %g' % alarm.first_alarm if alarm.alarm else 'no alarm'}")
        ax.legend(loc="upper left", fontsize=7)
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)
