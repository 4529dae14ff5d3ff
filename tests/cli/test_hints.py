"""Every command-line option an error message or hint names exists (issue 15)."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import click

ROOT = Path(__file__).resolve().parents[2]
OPTION = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")


def cli_options() -> set[str]:
    from rpinn.cli.main import cli
    ctx = click.Context(cli)
    opts = {"--help"}
    params = list(cli.params)
    for name in cli.list_commands(ctx):
        params += cli.get_command(ctx, name).params
    for p in params:
        opts.update(o for o in [*p.opts, *p.secondary_opts] if o.startswith("--"))
    return opts


def named_options() -> dict[str, set[str]]:
    """Every ``--option`` in a string literal of the library and the CLI -> the files naming it."""
    found: dict[str, set[str]] = {}
    for folder in ("elimination", "learning", "cli", "systems"):
        for f in (ROOT / folder).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Constant) and isinstance(node.value, str):
                    for m in OPTION.findall(node.value):
                        found.setdefault(m, set()).add(str(f.relative_to(ROOT)))
    return found


def test_every_named_option_exists():
    opts = cli_options()
    missing = {o: sorted(files) for o, files in named_options().items() if o not in opts}
    assert not missing, f"messages name options the CLI does not have: {missing}"


def test_the_scan_sees_the_hints():
    named = named_options()
    assert "--no-sidecar" in named and "--calibrate" in named and "--lr" in named
