"""Valid-region conditions of a model (``simulation.valid_region``), checked on the trajectory.

A condition is an inequality ``lhs >= rhs`` (or ``<=``, ``>``, ``<``) over states,
algebraic variables, inputs, constants and parameters, e.g. the friction drive's
``r1*w1 - r2*w2 >= 0`` (its squared contact law holds only for non-negative slip).
A simulated trajectory that leaves the region stops with a :class:`SimulationError`
instead of producing data from a model used outside its validity.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp

from ..arr import SimulationError
from ..expressions import Scope, parse_expression
from ..jets import constant, jet

_OPS = (">=", "<=", ">", "<")


@dataclass
class Condition:
    text: str
    where: str
    margin: Callable[..., np.ndarray]  # >= 0 inside the region
    expr_text: str


def compile_conditions(model, texts: tuple[str, ...]) -> list[Condition]:
    scope = Scope(signals=frozenset(model.unknowns + model.inputs), der_allowed=frozenset(),
                  constants=frozenset(model.constants) | frozenset(model.parameters),
                  der_role="allowed in a valid-region condition")
    names = list(model.states + model.algebraic + model.inputs)
    args = [jet(n) for n in names] + [constant(c) for c in model.constants] + [constant(p) for p in model.parameters]
    out = []
    for i, text in enumerate(texts):
        where = f"simulation.valid_region[{i}]"
        op = next((o for o in _OPS if o in text), None)
        if op is None:
            raise SimulationError(f"{text!r} is not an inequality", file=model.path, where=where,
                                  fix="write e.g. 'r1*w1 - r2*w2 >= 0'")
        lhs_t, rhs_t = text.split(op, 1)
        lhs = parse_expression(lhs_t, scope, where=where, file=model.path)
        rhs = parse_expression(rhs_t, scope, where=where, file=model.path)
        margin = sp.expand(lhs - rhs if op in (">=", ">") else rhs - lhs)
        fn = sp.lambdify(args, margin, modules="numpy")
        out.append(Condition(text.strip(), where, fn, lhs_t.strip() if rhs == 0 else str(margin)))
    return out


def check_region(model, conditions: list[Condition], t: np.ndarray, values: dict[str, np.ndarray],
                 params: dict[str, float]) -> None:
    """Raise :class:`SimulationError` at the first sample outside a condition."""
    args = ([values[n] for n in model.states + model.algebraic + model.inputs]
            + [float(v) for v in model.constants.values()] + [params[p] for p in model.parameters])
    for c in conditions:
        m = np.broadcast_to(np.asarray(c.margin(*args), dtype=float), t.shape)
        tol = 1e-9 * max(1.0, float(np.max(np.abs(m))))
        bad = np.flatnonzero(m < -tol)
        if bad.size:
            k = int(bad[0])
            state = ", ".join(f"{s} = {values[s][k]:.6g}" for s in model.states)
            raise SimulationError(f"the trajectory leaves the model's valid region ({c.text}) at t = {t[k]:.6g} s "
                                  f"(margin {m[k]:.3g}; {state})", file=model.path, where=c.where,
                                  fix="the model is not valid there (see its description): choose an input or "
                                      "initial state that keeps it inside the region")
