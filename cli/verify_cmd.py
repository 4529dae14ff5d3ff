"""``rpinn verify SYSTEM --arr EXPR``: is a relation a consequence of the model?"""
from __future__ import annotations

import sys

import click

from rpinn.cli.options import POSITIVE


def _fmt(x: float) -> str:
    return f"{x:.10g}"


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
    n_io = len(verdict.io_equations)
    if verdict.holds:
        click.echo(f"holds: {relation} on every trajectory of {model.name}")
        click.echo(f"  relation: {verdict.relation} = 0")
        click.echo(f"  exact: reduces to zero modulo the characteristic set of the whole model "
                   f"({n_io} input-output equation{'s' if n_io != 1 else ''})")
        if verdict.residuals:
            click.echo(f"  numeric: vanishes at {len(verdict.residuals)} sampled trajectory points "
                       f"(largest relative residual {max(verdict.residuals):.1e})")
        for note in verdict.notes:
            click.echo(f"  note: {note}")
        return
    n_terms = len(verdict.remainder.as_ordered_terms())
    click.echo(f"does not hold: {relation} is not a consequence of {model.name}")
    click.echo(f"  relation: {verdict.relation} = 0")
    click.echo(f"  exact: non-zero remainder ({n_terms} term{'s' if n_terms != 1 else ''}) modulo the "
               f"characteristic set of the whole model ({n_io} input-output equation{'s' if n_io != 1 else ''})")
    click.echo("  numeric: relative residuals " + ", ".join(f"{r:.3g}" for r in verdict.residuals))
    click.echo(f"  witness (a point of a model trajectory; the relation is {_fmt(verdict.witness_value)} there):")
    for name, value in verdict.witness.items():
        click.echo(f"    {name} = {_fmt(value)}")
    sys.exit(1)
