"""The ``rpinn`` command line: a thin layer over the library.

Each command lives in its own module of :mod:`rpinn.cli` and is imported only
when used, so ``rpinn --help`` stays fast. User errors (:class:`RpinnError`)
become one line ``error: <file>: <where>: <what> — <fix>`` on stderr and exit
code 1; ``--debug`` shows the traceback instead.
"""
from __future__ import annotations

import importlib
import importlib.util
import sys

import click

from rpinn.elimination.arr import RpinnError

# command name -> (module, attribute, one-line help)
COMMANDS = {
    "systems": ("rpinn.cli.systems_cmd", "systems", "List the bundled systems."),
    "structure": ("rpinn.cli.structure_cmd", "structure", "Structural analysis: redundancy, MSOs, orders, isolability."),
    "derive": ("rpinn.cli.derive_cmd", "derive", "Derive ARRs by eliminating the unmeasured variables."),
    "verify": ("rpinn.cli.verify_cmd", "verify", "Decide whether a relation is a consequence of the model."),
    "simulate": ("rpinn.cli.simulate_cmd", "simulate", "Simulate a model and write a CSV data set."),
    "learn": ("rpinn.cli.learn_cmd", "learn", "Fit the unknown parameters with R-PINNs (or a state PINN)."),
    "residuals": ("rpinn.cli.residuals_cmd", "residuals", "Evaluate ARR residuals on data: alarms and diagnosis."),
    "export": ("rpinn.cli.export_cmd", "export", "Export a standalone numpy residual generator."),
    "polynomialize": ("rpinn.cli.polynomialize_cmd", "polynomialize",
                      "The polynomial twin of a model with sqrt, exp, sin, ... (YAML)."),
    "identifiability": ("rpinn.cli.identifiability_cmd", "identifiability",
                        "Structural identifiability of the parameters and identifiable combinations."),
}


class LazyGroup(click.Group):
    def list_commands(self, ctx):
        lazy = [name for name, (mod, _a, _h) in COMMANDS.items() if importlib.util.find_spec(mod) is not None]
        return lazy + sorted(set(self.commands) - set(lazy))

    def get_command(self, ctx, name):
        if name in self.commands:
            return self.commands[name]
        if name not in COMMANDS:
            return None
        mod, attr, _help = COMMANDS[name]
        if importlib.util.find_spec(mod) is None:
            return None
        return getattr(importlib.import_module(mod), attr)

    def format_commands(self, ctx, formatter):
        rows = [(name, COMMANDS[name][2] if name in COMMANDS else self.commands[name].get_short_help_str())
                for name in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--debug", is_flag=True, help="Show full tracebacks for errors.")
@click.version_option(package_name="rpinn")
@click.pass_context
def cli(ctx, debug):
    """rpinn: ARRs from polynomial DAE models, and R-PINN parameter learning.

    SYSTEM arguments take a path to a YAML model or the name of a bundled
    system (see `rpinn systems`).
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def main(argv=None):
    args = list(argv if argv is not None else sys.argv[1:])
    debug = "--debug" in args
    if debug:  # accepted anywhere on the line, not only before the command
        args = ["--debug"] + [a for a in args if a != "--debug"]
    try:
        cli.main(args=args, standalone_mode=False, prog_name="rpinn")
    except RpinnError as exc:
        if debug:
            raise
        click.echo(f"error: {exc.one_line()}", err=True)
        sys.exit(1)
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        sys.exit(1)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        sys.exit(130)
    sys.exit(0)


if __name__ == "__main__":
    main()
