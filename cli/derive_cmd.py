"""``rpinn derive``: ARRs of a model (a thin layer over :func:`rpinn.elimination.derive.derive`)."""
from __future__ import annotations

import click

from rpinn.cli.options import POSITIVE, no_cache_option

from rpinn.elimination.methods import REGISTRY, Budget


@click.command()
@click.argument("system")
@click.option("--method", type=click.Choice(["auto", *sorted(REGISTRY)]), default="auto", show_default=True,
              help="Elimination method. auto: per MSO (and for --whole-model) try the methods in turn (all but "
                   "interpolation), in an order chosen from a cost estimate, each with a share of the time "
                   "budget; every ARR says which method gave it. A method name runs that method alone; "
                   "interpolation (per MSO) runs derivation at specialised parameter points and interpolates "
                   "the coefficients.")
@click.option("--engine", type=click.Choice(["derivation", "groebner", "ritt", "modular"]), default=None,
              help="Engine of --method interpolation at each specialised parameter point (default derivation). "
                   "modular: explicit ODEs with one output, modulo primes, Ben-Or-Tiwari interpolation, in "
                   "parallel on the cores (docs/algorithms.md); large io-equations need a raised --max-terms.")
@click.option("--mso", "msos", multiple=True, metavar="NAME",
              help="Only this MSO (repeatable); names as in `rpinn structure`.")
@click.option("--whole-model", is_flag=True, help="Input-output equations of the whole model (no MSO split).")
@click.option("--format", "fmt", type=click.Choice(["text", "summary", "latex", "json"]), default="text",
              show_default=True,
              help="text: readable report; summary: orders and term counts, short relations in full, long ones "
                   "abbreviated; latex: align* blocks; json: the ARR bundle (docs/arr-format.md).")
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True), default=None,
              help="Write to this file instead of stdout.")
@click.option("--budget-seconds", type=POSITIVE, default=60.0, show_default=True,
              help="Time budget per MSO (the whole model is one problem); a method still running at the "
                   "end is stopped.")
@click.option("--max-terms", type=click.IntRange(min=1), default=Budget().max_terms, show_default=True,
              help="Largest intermediate polynomial (terms) per MSO.")
@click.option("--max-order", type=click.IntRange(min=0), default=Budget().max_order, show_default=True,
              help="Highest prolongation (differentiation) order of any equation.")
@click.option("--check", is_flag=True, help="Verify every ARR numerically on random model trajectories.")
@no_cache_option
def derive(system, method, engine, msos, whole_model, fmt, output, budget_seconds, max_terms, max_order, check,
           no_cache):
    """Derive ARRs of SYSTEM by eliminating its unmeasured variables.

    Each MSO is eliminated on its own, with the whole budget. When some MSOs
    fail (no differentiation plan, budget exceeded, method refused) and others
    give an ARR, the ARRs found are written, each failure is one `warning:`
    line on stderr (and in the JSON bundle's `failures`), and the exit status
    is 0. When no ARR is found the exit status is 1 and the error names every
    MSO's failure.

    Every method runs in a child process that is stopped when its time is
    spent, so each MSO ends within --budget-seconds plus a quarter second.
    """
    from rpinn.cli.options import derived, load_system, write_output
    from rpinn.elimination.arr import render

    if engine is not None:
        if method != "interpolation":
            raise click.UsageError(f"--engine {engine} is an option of --method interpolation (got --method {method}); "
                                   f"add --method interpolation, or drop --engine")
        from rpinn.elimination.methods import Interpolation
        # the modular engine is bounded by the time budget (its points cost milliseconds): no point cap
        method = Interpolation(engine=engine, max_points=1_000_000) if engine == "modular" else \
            Interpolation(engine=engine)
    model = load_system(system)
    bundle = derived(model, method, no_cache=no_cache, mso=list(msos) or None, whole_model=whole_model,
                     budget=Budget(seconds=budget_seconds, max_terms=max_terms, max_order=max_order), check=check)
    text = render(bundle, fmt)
    if check and fmt == "text":
        text += f"\ncheck: every ARR vanishes on random trajectories of {model.name} " \
                f"and reacts to each of its parameters\n"
    write_output(text, output)
    for f in bundle.failures:
        click.echo(f"warning: {f['mso']} ({f['method']}): {f['error']}", err=True)
    if output:
        click.echo(f"wrote {len(bundle.arrs)} ARR(s) to {output}", err=True)
