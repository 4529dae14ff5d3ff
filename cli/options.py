"""Shared pieces of the commands: click options, and turning their values into library objects.

Commands import from here and from the library only (never from each other).
Everything raised is an :class:`~rpinn.elimination.arr.RpinnError`, which
``rpinn.cli.main`` prints as one line.
"""
from __future__ import annotations

from pathlib import Path

import click

from rpinn.elimination.arr import DataError, FormatError
from rpinn.elimination.arr.source import ModelProxy

#: the learning side's registry names, as the CLI offers them without importing torch
#: (``tests/cli/test_options.py`` checks them against ``METHODS``, ``ENGINES`` and ``REFINE_MODES``)
METHOD_NAMES = ("rpinn", "state-pinn")
ENGINE_NAMES = ("taylor", "autograd")
REFINE_NAMES = ("output-error", "none")

system_argument = click.argument("system")


class Number(click.ParamType):
    """A float option that must be finite (``inf`` only where ``allow_inf``) and within a range:
    ``nan``, ``-5`` for a duration, ... are refused with click's one-line usage error."""

    name = "float"

    def __init__(self, min: float | None = None, *, min_open: bool = False, max: float | None = None,
                 allow_inf: bool = False):
        self.min, self.min_open, self.max, self.allow_inf = min, min_open, max, allow_inf

    def convert(self, value, param, ctx):
        import math
        if isinstance(value, float):
            x = value
        else:
            try:
                x = float(value)
            except (TypeError, ValueError):
                self.fail(f"{value!r} is not a number", param, ctx)
        if math.isnan(x) or (math.isinf(x) and not self.allow_inf):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        if self.min is not None and (x < self.min or (self.min_open and x == self.min)):
            self.fail(f"{x:g} must be {'>' if self.min_open else '>='} {self.min:g}", param, ctx)
        if self.max is not None and x > self.max:
            self.fail(f"{x:g} must be <= {self.max:g}", param, ctx)
        return x


#: A positive duration (seconds, a time budget, ...).
POSITIVE = Number(0, min_open=True)


def apply(options):
    """A decorator applying a list of click decorators in the order listed (first = first in --help)."""
    def decorate(fn):
        for o in reversed(options):
            fn = o(fn)
        return fn
    return decorate


# -- files --------------------------------------------------------------------------------------

def check_output(ctx, param, value):
    """Click callback: reject an output file whose folder is missing before any work is done."""
    if value:
        folder = Path(value).parent
        if not folder.is_dir():
            raise DataError(f"the folder {str(folder)!r} of {param.opts[-1]} does not exist", file=value,
                            fix=f"create it first (mkdir -p {folder}) or give another path")
    return value


def output_option(help: str, *names: str, required: bool = False):
    """``-o/--output FILE`` (or ``names``), its folder checked before the command runs."""
    names = names or ("-o", "--output")
    return click.option(*names, type=click.Path(dir_okay=False), default=None, required=required,
                        callback=check_output, help=help)


def write_output(text: str, output: str | None, what: str = "the output") -> None:
    """Write ``text`` to the file ``output``, or to stdout when it is None."""
    if not output:
        click.echo(text, nl=not text.endswith("\n"))
        return
    try:
        Path(output).write_text(text)
    except OSError as exc:
        raise DataError(f"cannot write {what} ({exc.strerror or exc})", file=output,
                        fix="give a writable path") from None


def load_system(system: str):
    """A model from a YAML path or a bundled name."""
    from rpinn.systems import load
    return load(system)


def load_source(system: str):
    """An ARR bundle (``*.json``, from ``rpinn derive --format json``) or a model."""
    if system.endswith(".json"):
        from rpinn.elimination.arr import ArrBundle
        return ArrBundle.read(system)
    return load_system(system)


# -- derivation through the cache ------------------------------------------------------------------

no_cache_option = click.option("--no-cache", "no_cache", is_flag=True,
                               help="Derive the ARRs afresh instead of reading the bundle cache ($RPINN_CACHE, "
                                    "default ~/.cache/rpinn); the result is the same.")


def derived(model, method=None, *, no_cache: bool = False, **options):
    """``model.derive(method, **options)`` through the bundle cache (:mod:`rpinn.elimination.cache`)."""
    from rpinn.elimination.cache import derive_cached
    return derive_cached(model, method, cache=not no_cache, **options)


class CachedModel(ModelProxy):
    """A model whose ``derive()`` goes through the bundle cache; everything else is the model's
    (what ``rpinn learn`` hands to :func:`rpinn.learning.fit_model`, which duck-types models)."""

    def __init__(self, model, no_cache: bool = False):
        super().__init__(model)
        self._no_cache = no_cache

    def derive(self, method=None, **options):
        return derived(self._model, method, no_cache=self._no_cache, **options)


def cached_source(source, no_cache: bool = False):
    """``source`` (from :func:`load_source`) with its derivation through the cache: a bundle as it is."""
    from rpinn.elimination.arr import ArrBundle
    return source if isinstance(source, ArrBundle) else CachedModel(source, no_cache)


# -- residuals and export ------------------------------------------------------------------------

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


def bundle_of(model, bundle_path: str | None, method: str | None, no_cache: bool = False):
    """The ARR bundle: read from ``--bundle`` (and checked against the model) or derived from the model."""
    from rpinn.elimination.arr import ArrBundle
    if bundle_path:
        bundle = ArrBundle.read(bundle_path)
        if bundle.system != model.name:
            raise FormatError(f"bundle is for system {bundle.system!r}, the model is {model.name!r}",
                              file=bundle_path, fix="derive the bundle from this model")
        return bundle
    try:
        return derived(model, method, no_cache=no_cache)
    except ImportError:
        raise FormatError("ARR derivation is not available in this installation", where="--bundle",
                          fix="pass --bundle FILE written by `rpinn derive --format json`") from None


def generator(model, *, bundle_path, method, arrs, param, params_path, differentiator, window, degree,
              no_cache=False, **_rule):
    """The residual generator the FDI options describe (the threshold rule options are ignored here)."""
    from rpinn.elimination.fdi.differentiators import make_differentiator
    from rpinn.elimination.fdi.residuals import ResidualGenerator
    bundle = bundle_of(model, bundle_path, method, no_cache)
    opts = {}
    if differentiator == "savgol":
        opts = {"window": window, "degree": degree}
    elif window is not None or degree is not None:
        raise DataError("--window/--degree apply to the savgol differentiator only", where="--differentiator",
                        fix="drop them, or use --differentiator savgol")
    return ResidualGenerator(bundle, parse_params(param, params_path), arrs=split_names(arrs),
                             differentiator=make_differentiator(differentiator, **opts))


def rule(options: dict) -> dict:
    """The threshold rule given on the command line (quantile, margin, persistence; unset ones left out)."""
    return {k: options[k] for k in ("quantile", "margin", "persistence") if options.get(k) is not None}


def fdi_options(fn):
    """Options shared by `residuals` and `export`: the bundle, parameters, differentiator, threshold rule."""
    from rpinn.elimination.fdi.differentiators import REGISTRY
    return apply([
        click.option("--bundle", "bundle_path", type=click.Path(dir_okay=False), default=None,
                     help="ARR bundle JSON (`rpinn derive --format json`); default: derive from SYSTEM."),
        click.option("--method", default=None,
                     help="Elimination method when deriving: auto (the default: every method in turn, "
                          "docs/algorithms.md), derivation, groebner or ritt."),
        no_cache_option,
        click.option("--arrs", multiple=True, help="ARRs to use (repeat or comma-separate; default all)."),
        click.option("--param", multiple=True, help="Parameter value NAME=VALUE (repeatable)."),
        click.option("--params", "params_path", type=click.Path(dir_okay=False), default=None,
                     help="Parameter values from a `rpinn learn` result.json (default: the model's true values)."),
        click.option("--differentiator", type=click.Choice(sorted(n for n in REGISTRY if n != "given")),
                     default="savgol", show_default=True, help="How signal derivatives are estimated."),
        click.option("--window", type=int, default=None,
                     help="Savitzky-Golay window in samples (odd; default from the data: the longest up to 401, 801 "
                          "for third-order ARRs, that masks at most half the record, halved where the fault-free "
                          "data show smoothing bias)."),
        click.option("--degree", type=int, default=None,
                     help="Savitzky-Golay polynomial degree (default: highest order needed, at least 2)."),
        click.option("--quantile", type=Number(0.5, max=1.0), default=None, help="Threshold quantile of |residual statistic| on fault-free data (0.999)."),
        click.option("--margin", type=Number(1.0), default=None, help="Threshold margin factor (2)."),
        click.option("--persistence", type=int, default=None, help="Samples in a row above threshold to alarm (1)."),
    ])(fn)


no_sidecar_option = click.option("--no-sidecar", "no_sidecar", is_flag=True,
                                 help="Ignore the data files' JSON sidecars (FILE.json): jump times are then "
                                      "detected in the inputs.")


def data_for(source, path: str | None, no_sidecar: bool):
    """What ``--data`` gives a fit: the path itself, or with --no-sidecar the record loaded without its
    sidecar (by the model, or by the contract's reader for a bundle's signals)."""
    if not path or not no_sidecar:
        return path
    if hasattr(source, "load_data"):
        return source.load_data(path, sidecar=False)
    from rpinn.elimination.arr import load_data as read
    return read(path, inputs=source.signal_names("input"), outputs=source.signal_names("output"),
                system=source.system, sidecar=False)


def load_data(model, path: str, no_sidecar: bool = False):
    """A record of ``model`` from ``--data``-like options (the sidecar checked, or ignored with --no-sidecar)."""
    return model.load_data(path, sidecar=not no_sidecar)


calibrate_option = click.option("--calibrate", "nominal_path", type=click.Path(dir_okay=False), default=None,
                                help="Fault-free record for the thresholds (default: nominal records simulated by "
                                     "the model at the sampling and noise level of --data).")


# -- learn -------------------------------------------------------------------------------------

#: FitConfig fields that `learn` sets from options of the same name (unset ones left to the configuration).
FIT_FIELDS = ("method", "arrs", "epochs", "lr", "device", "engine", "dtype", "threads", "max_seconds", "continuity")

fit_options = apply([
    click.option("--method", type=click.Choice(list(METHOD_NAMES)), default="rpinn", show_default=True,
                 help="rpinn: fit the ARRs (states eliminated); state-pinn: the classic PINN baseline with a network for every state."),
    click.option("--arrs", default=None, help="Comma-separated ARR names (default: automatic selection)."),
    click.option("--epochs", type=int, default=None, help="Adam epochs of the joint stage."),
    click.option("--lr", type=POSITIVE, default=None, help="Adam learning rate (default from the configuration)."),
    click.option("--device", default="cpu", show_default=True, help="cpu or cuda."),
    click.option("--paper", is_flag=True, help="The seed paper's configuration as printed."),
    click.option("--engine", type=click.Choice(list(ENGINE_NAMES)), default=None, help="Derivative engine."),
    click.option("--dtype", type=click.Choice(["float32", "float64"]), default=None,
                 help="Floating-point precision of the networks and residuals (default from the configuration)."),
    click.option("--threads", type=int, default=None, help="torch intra-op threads (default 1)."),
    click.option("--max-seconds", type=POSITIVE, default=None, help="Training time budget."),
    click.option("--continuity", type=click.Choice(["none", "values", "structural"]), default=None,
                 help="Join neighbouring segments where the signals are continuous (default none; state-pinn "
                      "joins its states for values or structural; docs/learning.md)."),
    click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
                 help="JSON file of FitConfig fields (docs/learning.md); command-line options win."),
])


def fit_config(*, config_path, paper, seed, **options):
    """The FitConfig: the defaults (or the paper's), then the --config file, then the options given."""
    from dataclasses import replace

    from rpinn.learning import FitConfig
    from rpinn.learning import paper as paper_config
    base = paper_config() if paper else FitConfig()
    try:
        config = FitConfig.from_file(config_path, base=base) if config_path else base
    except (TypeError, ValueError, AttributeError) as exc:
        raise FormatError(f"cannot read the configuration ({exc})", file=config_path,
                          fix="write a JSON object of FitConfig fields with values of their types "
                              "(docs/learning.md)") from None
    arrs = options.get("arrs")
    options["arrs"] = [a.strip() for a in arrs.split(",") if a.strip()] if arrs else None
    given = {k: options[k] for k in FIT_FIELDS if options.get(k) is not None}
    try:
        return replace(config, seed=seed, **given).validate()
    except (TypeError, ValueError) as exc:
        if not config_path:
            raise
        raise FormatError(f"a value of the configuration has the wrong type ({exc})", file=config_path,
                          fix="give numbers for the numeric fields, e.g. \"epochs\": 2000 (docs/learning.md)") from None


# -- fleets (several records: a glob or a folder as --data) ----------------------------------------

fleet_options = apply([
    click.option("--scheduler", default=None, metavar="ADDRESS",
                 help="Dask scheduler to run a fleet on (default: a local cluster sized to the cores)."),
    click.option("--workers", type=int, default=None, help="Workers of the local cluster (default: the cores)."),
])


def write_rows(rows, output: str | None) -> None:
    """A fleet's table: Parquet or CSV by the suffix of ``output`` (CSV on stdout when none)."""
    from rpinn.elimination.arr import fleet
    if output:
        fleet.write_table(rows, output)
        failed = sum(r.get("status") == "error" for r in rows)
        click.echo(f"wrote {output}: {len(rows)} records" + (f", {failed} failed" if failed else ""), err=True)
    else:
        click.echo(fleet.table_csv(rows), nl=False)
