"""``rpinn systems``: list the bundled models."""
from __future__ import annotations

import click


@click.command()
def systems():
    """List the bundled systems (usable by name wherever SYSTEM is taken)."""
    from rpinn.systems import bundled, load
    for name in bundled():
        model = load(name)
        first = (model.description.strip().split(".")[0] if model.description else model.name)
        click.echo(f"{name:<20} {first}")
