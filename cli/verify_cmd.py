"""``rpinn verify SYSTEM --arr EXPR``: is a relation a consequence of the model?"""
from __future__ import annotations

import sys

import click

from rpinn.cli.options import POSITIVE


@click.command()
@click.argument("system")
@click.option("--arr", "relation", required=True,
              help="The relation, in the model's expression syntax: y1, der(y1), der(y1, 2), parameters "
                   "and constants by name; 'a = b' means a - b = 0.")
@click.option("--budget-seconds", type=POSITIVE, default=60.0, show_default=True,
              help="Time budget of the characteristic set of the whole model.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the numeric sample points.")
@click.option("--points", type=click.IntRange(1, 50), default=3, show_default=True,
              help="Number of numeric sample points.")
def verify(system, relation, budget_seconds, seed, points):
    """Decide whether a relation among measured signals holds on every trajectory of SYSTEM.

    Exit 0 and print "holds" when it is a consequence of the model; exit 1 and
    print "does not hold" with a witness point (parameters, states and
    signal jets on a model trajectory where the relation is non-zero) when it
    is not. The decision is exact (reduction by the characteristic set of the
    whole model), cross-checked numerically.
    """
    from rpinn.cli.options import load_system
    from rpinn.elimination.methods.base import Budget
    from rpinn.elimination.verify import verify as run

    model = load_system(system)
    verdict = run(model, relation, budget=Budget(seconds=budget_seconds), seed=seed, points=points)
    click.echo(verdict.to_text(relation, model.name), nl=False)
    if not verdict.holds:
        sys.exit(1)
