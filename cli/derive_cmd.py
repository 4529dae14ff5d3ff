"""``rpinn derive``: ARRs of a model (a thin layer over :func:`rpinn.elimination.derive.derive`)."""
from __future__ import annotations

import click

from rpinn.cli.options import POSITIVE

from rpinn.elimination.methods import REGISTRY


@click.command()
@click.argument("system")
@click.option("--method", type=click.Choice(sorted(REGISTRY)), default=None,
              help="Elimination method (default: the fastest reliable one).")
@click.option("--mso", "msos", multiple=True, metavar="NAME",
              help="Only this MSO (repeatable); names as in `rpinn structure`.")
@click.option("--whole-model", is_flag=True, help="Input-output equations of the whole model (no MSO split).")
@click.option("--format", "fmt", type=click.Choice(["text", "latex", "json"]), default="text", show_default=True,
              help="text: readable report; latex: align* blocks; json: the ARR bundle (docs/arr-format.md).")
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True), default=None,
              help="Write to this file instead of stdout.")
@click.option("--budget-seconds", type=POSITIVE, default=60.0, show_default=True,
              help="Time budget per MSO.")
@click.option("--check", is_flag=True, help="Verify every ARR numerically on random model trajectories.")
def derive(system, method, msos, whole_model, fmt, output, budget_seconds, check):
    """Derive ARRs of SYSTEM by eliminating its unmeasured variables."""
    from rpinn.cli.options import load_system, write_output
    from rpinn.elimination.derive import derive as run
    from rpinn.elimination.methods import Budget
    from rpinn.elimination.arr import render

    model = load_system(system)
    bundle = run(model, method, mso=list(msos) or None, whole_model=whole_model,
                 budget=Budget(seconds=budget_seconds), check=check)
    text = render(bundle, fmt)
    if check and fmt == "text":
        text += f"\ncheck: every ARR vanishes on random trajectories of {model.name} " \
                f"and reacts to each of its parameters\n"
    write_output(text, output)
    if output:
        click.echo(f"wrote {len(bundle.arrs)} ARR(s) to {output}", err=True)
