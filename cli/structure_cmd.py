"""``rpinn structure``: DM decomposition, redundancy, MSOs with their orders, fault isolability."""
from __future__ import annotations

import json

import click

from rpinn.cli.options import load_system, write_output


def _jets(orders: dict[str, int]) -> str:
    return ", ".join(f"{k}:{v}" for k, v in orders.items()) or "-"


def render_text(report) -> str:
    """Human-readable report of :class:`~rpinn.elimination.structural.analysis.StructureReport`."""
    dm = report.dm
    lines = [f"system: {report.system}",
             f"equations: {len(report.equations)}   unknowns: {len(report.unknowns)}   "
             f"known signals: {', '.join(report.known_signals) or '-'}", "",
             "Dulmage-Mendelsohn decomposition"]
    for label, eqs, vs in (("over-determined ", dm.over_equations, dm.over_variables),
                           ("just-determined ", dm.just_equations, dm.just_variables),
                           ("under-determined", dm.under_equations, dm.under_variables)):
        lines.append(f"  {label}  equations: {', '.join(eqs) or '-'}")
        lines.append(f"  {' ' * len(label)}  unknowns:  {', '.join(vs) or '-'}")
    lines.append("")
    lines.append(f"structural redundancy: {report.redundancy}")
    if not report.msos:
        lines.append("no redundancy: the model has no over-determined part, so no ARR (and no MSO) exists; "
                     "add sensors (outputs) to obtain redundancy")
        if report.faults is not None:
            lines.append(f"undetectable faults: {', '.join(report.faults.undetectable)}")
        return "\n".join(lines) + "\n"
    lines.append(f"MSO sets: {len(report.msos)}")
    for m in report.msos:
        diffs = {e: k for e, k in m.plan.equation_orders.items() if k}
        lines.append(f"  {m.name}: {{{', '.join(m.equations)}}}")
        lines.append(f"    orders (highest derivative in the ARR): {_jets(m.plan.signal_orders)}")
        lines.append(f"    differentiations: {_jets(diffs)}")
        lines.append(f"    parameters: {', '.join(m.parameters) or '-'}   faults: {', '.join(m.faults) or '-'}")
    if report.faults is not None:
        fa = report.faults
        names = [m.name for m in report.msos]
        faults = list(fa.signature)
        width = max(len(f) for f in faults)
        lines += ["", "fault signature (X: the MSO's residual responds to the fault)",
                  " " * (width + 2) + " ".join(f"{n:>5}" for n in names)]
        for f in faults:
            lines.append(f"  {f:<{width}}" + " ".join(f"{'X' if n in fa.signature[f] else '.':>5}" for n in names))
        lines.append("")
        lines.append(f"detectable faults: {', '.join(fa.detectable) or '-'}")
        if fa.undetectable:
            lines.append(f"undetectable faults: {', '.join(fa.undetectable)}")
        lines.append("single-fault isolability:")
        for f in fa.detectable:
            rest = fa.not_isolable[f]
            lines.append(f"  {f}: " + (f"not isolable from {', '.join(rest)}" if rest else "isolable from every other fault"))
    return "\n".join(lines) + "\n"


@click.command()
@click.argument("system")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text for people, json for programs (the report's to_dict()).")
@click.option("--output", "-o", type=click.Path(dir_okay=False, writable=True), default=None,
              help="Write to this file instead of standard output.")
def structure(system, fmt, output):
    """Structural analysis of SYSTEM (a YAML path or a bundled name).

    Prints the Dulmage-Mendelsohn decomposition, the structural redundancy,
    every MSO set with the highest derivative of each known signal in its ARR,
    the unknown parameters and faults it involves, the fault signature matrix
    and single-fault isolability.
    """
    from rpinn.elimination.structural import analyse
    report = analyse(load_system(system))
    if fmt == "json":
        write_output(json.dumps(report.to_dict(), indent=2) + "\n", output)
    else:
        write_output(render_text(report), output)
