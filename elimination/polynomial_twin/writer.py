"""The twin as YAML text that :func:`rpinn.elimination.model.load_model` reads back."""
from __future__ import annotations

import yaml


def twin_yaml(twin) -> str:
    """YAML of a polynomial twin (or of a polynomial model, unchanged in content)."""
    params = {}
    for name, p in twin.parameters.items():
        spec = {}
        if p.guess is not None:
            spec["guess"] = p.guess
        if p.bounds != (None, None):
            spec["bounds"] = list(p.bounds)
        if p.true is not None:
            spec["true"] = p.true
        params[name] = spec or None
    doc = {"name": twin.name}
    if twin.description:
        doc["description"] = twin.description
    if twin.source:
        doc["source"] = twin.source
    doc.update({"states": list(twin.states), "algebraic": list(twin.algebraic), "inputs": list(twin.inputs),
                "outputs": dict(twin.outputs), "constants": dict(twin.constants), "parameters": params,
                "equations": {e.name: e.text for e in twin.equations if e.kind != "output"}})
    if twin.faults:
        doc["faults"] = dict(twin.faults)
    sim = dict(twin.simulation or {})
    branches = [b.split("  (", 1)[0] for b in getattr(twin, "branches", ())]
    if branches:
        sim["valid_region"] = list(dict.fromkeys(list(sim.get("valid_region") or []) + branches))
    if sim:
        doc["simulation"] = sim
    head = []
    if getattr(twin, "original", None) is not None:
        head.append(f"# Polynomial twin of {twin.name} (rpinn polynomialize): for structure and derive. Simulate")
        head.append("# the original model: this twin's new variables are not determined by initial values.")
        for n, d in twin.definitions.items():
            role = "derived input" if n in twin.derived else ("constant" if n in twin.constants else "variable")
            head.append(f"#   {n} = {d}   ({role})")
        for b in twin.branches:
            head.append(f"# branch: {b}")
        for z in twin.nonzero:
            head.append(f"# non-zero: {z}")
        if twin.derived:
            head.append("# derived inputs are computed from the original inputs: give them as data columns")
    body = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=110, default_flow_style=False)
    return "\n".join(head + [body]) if head else body
