"""Shared CLI helpers."""
from __future__ import annotations

import click


def load_system(system: str):
    """Load a model from a path or bundled name (errors are RpinnError)."""
    from rpinn.systems import load
    return load(system)


def write_output(text: str, output: str | None) -> None:
    """Write to a file or stdout."""
    if output:
        with open(output, "w") as fh:
            fh.write(text)
    else:
        click.echo(text, nl=not text.endswith("\n"))
