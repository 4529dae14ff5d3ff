"""How many derivatives of each measured output stay continuous where an input jumps.

Across a jump of an input (or of an unknown signal no equation determines) the
states of a model stay continuous, and so do as many of their derivatives as
the equations put between them and the jump. For the friction drive,
``L i' = U - R i - Ke w1`` makes ``i'`` jump with ``U`` but not ``i``; the
driven wheel's speed ``w2`` is three integrations away from ``U``, so ``w2``,
``w2'`` and ``w2''`` are continuous. The fit uses these counts to join the
networks of neighbouring segments (:mod:`rpinn.learning.fit`); it reads them from the bundle's
``model.continuity`` (written by :func:`rpinn.elimination.to_ast.model_section`).

The count is structural (the generic case, like every structural result of
rpinn): each equation of the bundle's ``model`` section is matched to the
unknown it determines (a dynamic equation to the state whose derivative it
holds, an algebraic one to an algebraic variable), then

``c(v) = n_v + min over the other jets w^(k) in v's equation of (c(w) - k)``

is iterated to its fixed point from ``c = 0`` for inputs and for unknowns no
equation determines (they may jump), ``c = inf`` elsewhere. ``c(v) = 0``
means ``v`` itself may jump. A measured output gets the minimum over its
output equation.
"""
from __future__ import annotations

import math

from ..arr import signal_orders
from .graph import max_matching

SMOOTH = 10 ** 6
"""The count of a signal no jump reaches (continuous to every order)."""


def _match(candidates: dict[str, list[str]]) -> dict[str, str]:
    """Maximum matching equation -> unknown (the structural analysis' matching, on names; deterministic)."""
    eqs = sorted(candidates)
    names = sorted({v for vs in candidates.values() for v in vs})
    index = {v: i for i, v in enumerate(names)}
    m = max_matching([[index[v] for v in candidates[e]] for e in eqs])
    return {eqs[e]: names[v] for e, v in m.items()}


def continuous_orders(model: dict, roles: dict[str, str]) -> dict[str, int]:
    """Number of continuous derivatives (``0`` = the value may jump) of every measured output.

    Parameters
    ----------
    model : dict
        The bundle's ``model`` section (``states``, ``algebraic``, ``equations``
        with ``kind`` and ``expr``; unknowns as ``var`` nodes).
    roles : dict
        Signal name -> ``"input"`` or ``"output"``.

    Returns
    -------
    dict
        Output name -> count, :data:`SMOOTH` when no jump reaches it.
    """
    states = set(model.get("states", ()))
    algebraic = set(model.get("algebraic", ()))
    eqs = [e for e in model.get("equations", ()) if e.get("kind") != "output"]
    jets = {e["name"]: {**{("sig", n): k for n, k in signal_orders(e["expr"], "sig").items()},
                        **{("var", n): k for n, k in signal_orders(e["expr"], "var").items()}} for e in eqs}
    candidates = {}
    for e in eqs:
        var = {n: k for (kind, n), k in jets[e["name"]].items() if kind == "var"}
        if e["kind"] == "dynamic":
            candidates[e["name"]] = sorted(n for n, k in var.items() if n in states and k >= 1)
        else:
            candidates[e["name"]] = sorted(n for n, k in var.items() if n in algebraic)
    defines = _match(candidates)
    inf = math.inf
    c = {("var", v): inf for v in defines.values()}
    for v in sorted(states | algebraic):
        c.setdefault(("var", v), 0)                 # determined by no equation: may jump
    for name, role in roles.items():
        c[("sig", name)] = 0 if role == "input" else inf
    changed = True
    while changed:              # integer values only decrease and stay >= 0: terminates
        changed = False
        for e in sorted(defines):
            v = ("var", defines[e])
            bound = jets[e][v] + min([c.get(w, 0) - k for w, k in jets[e].items() if w != v], default=inf)
            new = max(0, min(c[v], bound))
            if new < c[v]:
                c[v] = new
                changed = True
    out = {}
    for e in model.get("equations", ()):
        sigs = signal_orders(e["expr"], "sig")
        ys = [n for n in sigs if roles.get(n) == "output"]
        if e.get("kind") != "output" or len(ys) != 1:
            continue
        terms = [c.get(("var", n), 0) - k for n, k in signal_orders(e["expr"], "var").items()]
        terms += [c.get(("sig", n), 0) - k for n, k in sigs.items() if n != ys[0]]
        m = min(terms, default=inf)
        out[ys[0]] = SMOOTH if m == inf else max(0, int(m))
    return dict(sorted(out.items()))
