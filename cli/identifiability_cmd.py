"""``rpinn identifiability``: which parameters the ARRs determine, and the identifiable combinations."""
from __future__ import annotations

import json

import click



def render_text(d: dict) -> str:
    """One line per parameter, then the identifiable combinations."""
    width = max((len(n) for n in d["parameters"]), default=0)
    lines = [f"{n:<{width}}  {v['status']} identifiable (proof: {v['proved']})" if v["status"] != "non" else
             f"{n:<{width}}  not identifiable (proof: {v['proved']})" for n, v in d["parameters"].items()]
    combos = [c["text"] for c in d["combinations"]]
    lines.append("identifiable combinations: " + (", ".join(combos) if combos else "-"))
    lines.append(f"relations: {d['source']}; method: {d['method']}")
    return "\n".join(lines) + "\n"


@click.command()
@click.argument("system")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text: one line per parameter; json: the identifiability section.")
@click.option("--arrs", is_flag=True, help="Use the MSO ARRs instead of the whole model's io-equations.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random points.")
def identifiability(system, fmt, arrs, seed):
    """Structural identifiability of SYSTEM's parameters (globally, locally, non) from its relations."""
    from rpinn.elimination.identifiability import assess
    from rpinn.systems import load
    d = assess(load(system), whole_model=not arrs, seed=seed).to_dict()
    click.echo(json.dumps(d, indent=2) if fmt == "json" else render_text(d), nl=fmt == "json")
