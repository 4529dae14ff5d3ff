"""``rpinn simulate``: simulate a model and write a CSV data set (+ JSON sidecar).

``rpinn simulate SYSTEM --help`` also lists SYSTEM's faults (the names ``--fault`` takes), each with
where it enters and the quantity whose unit its size has; an unknown ``--fault`` name is an error
that lists them.
"""
from __future__ import annotations

import sys

import click

from rpinn.cli.options import Number, POSITIVE
from rpinn.elimination.arr import RpinnError, SimulationError

_HELP_HINT = "Give SYSTEM before --help to list its faults, e.g. `rpinn simulate friction --help`."


def fault_descriptions(model) -> list[tuple[str, str]]:
    """``[(fault, description)]`` of a model, sorted: where each fault enters (``lhs = rhs + f``, a step
    added to the right-hand side; on an output equation the measured output) and so its unit: that of
    the equation's terms, named by its simplest term, or that of the sensor's output."""
    import sympy as sp

    from rpinn.elimination.jets import text_of

    by_name = {e.name: e for e in model.equations}
    rows = []
    for fault, target in sorted(model.faults.items()):
        eq = by_name[target]
        if eq.kind == "output":
            rows.append((fault, f"sensor fault: measured {eq.text} + {fault}; unit: that of {eq.name}"))
            continue
        terms = [t for t in (*sp.Add.make_args(eq.lhs), *sp.Add.make_args(eq.rhs)) if t.free_symbols]
        simplest = min(terms, key=lambda t: ("'" in str(t), sp.count_ops(t), len(str(t)), str(t)), default=None)
        unit = f"that of {text_of(simplest).lstrip('-')} (as every term of {eq.name})" if simplest is not None else \
            f"that of the terms of {eq.name}"
        rows.append((fault, f"in {eq.name}: {eq.text} + {fault}; unit: {unit}"))
    return rows


def _system_in(command: click.Command, args: list[str]) -> str | None:
    """The SYSTEM argument among raw command-line ``args`` (skipping options and their values)."""
    takes_value = {o for p in command.params if isinstance(p, click.Option) and not p.is_flag for o in p.opts}
    it = iter(args)
    for a in it:
        if a == "--":
            return next(it, None)
        if a.startswith("-"):
            if a in takes_value:
                next(it, None)
            continue
        return a
    return None


class SimulateCommand(click.Command):
    """``simulate`` whose help lists the faults of the SYSTEM given before ``--help``."""

    def parse_args(self, ctx, args):
        ctx.meta["rpinn.simulate.args"] = list(args)
        return super().parse_args(ctx, args)

    def format_epilog(self, ctx, formatter):
        super().format_epilog(ctx, formatter)
        system = _system_in(self, ctx.meta.get("rpinn.simulate.args", []))
        formatter.write_paragraph()
        if system is None:
            formatter.write_text(_HELP_HINT)
            return
        from rpinn.cli.options import load_system
        try:
            model = load_system(system)
            rows = fault_descriptions(model)
        except RpinnError as exc:
            formatter.write_text(f"(cannot list the faults of {system}: {exc.one_line()})")
            return
        with formatter.section(f"Faults of {model.name} (--fault NAME=SIZE@TIME)"):
            if rows:
                formatter.write_dl(rows)
            else:
                formatter.write_text("(none: the model has no faults: section)")


def check_fault_names(model, faults) -> None:
    """A SimulationError listing the model's faults when a ``--fault`` names none of them."""
    for f in faults:
        if f.name not in model.faults:
            listed = "; ".join(f"{name} ({text})" for name, text in fault_descriptions(model)) or "(none)"
            raise SimulationError(f"unknown fault {f.name!r}", file=model.path, where="--fault",
                                  fix=f"the faults of {model.name} are: {listed}")


@click.command(cls=SimulateCommand)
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
              help="Inject a step fault, e.g. f1=0.5@0.5 (repeatable); `rpinn simulate SYSTEM --help` "
                   "lists SYSTEM's faults and their units.")
def simulate(system, output, seed, t_end, dt, solver, snr_db, with_states, faults):
    """Simulate SYSTEM (a YAML path or a bundled name) with the defaults of its simulation: section."""
    from rpinn.cli.options import load_system
    from rpinn.elimination.simulation import parse_fault, simulate as run

    model = load_system(system)
    injections = [parse_fault(f) for f in faults]
    check_fault_names(model, injections)
    result = run(model, seed=seed, t_end=t_end, dt=dt, solver=solver, snr_db=snr_db, faults=injections)
    if output:
        result.to_csv(output, with_states=with_states)
        click.echo(f"wrote {output} ({result.t.size} samples) and {output}.json", err=True)
    else:
        sys.stdout.write(result.to_csv(None, with_states=with_states))
