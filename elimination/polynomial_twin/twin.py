"""Model -> polynomial twin Model (the pass is :mod:`.rules`), and the derived input signals."""
from __future__ import annotations

from typing import Mapping

import numpy as np
import sympy as sp

from ..jets import constant, jet, jets_in
from .rules import TwinPass, convert_equation, is_polynomial, nonzero_condition, text_of


def needs_twin(model) -> bool:
    """Whether a loaded model uses a function or a rational power somewhere."""
    return not all(is_polynomial(e.lhs) and is_polynomial(e.rhs) for e in model.equations)


def polynomialize(model):
    """The polynomial twin of ``model`` (a :class:`~rpinn.elimination.model.Model` whose equations
    may be non-polynomial): same names, faults and simulation section, new variables and their
    defining equations, ``original`` set to ``model`` (which the simulator integrates)."""
    from ..model import ALGEBRAIC, DYNAMIC, OUTPUT, Equation, Model
    tp = TwinPass(model)
    converted = []
    for e in model.equations:
        tp.where = f"equation {e.name}" if e.kind != OUTPUT else f"output {e.name}"
        if is_polynomial(e.lhs) and is_polynomial(e.rhs):
            converted.append((e, e.lhs, e.rhs, e.residual, e.denominator, e.text))
            continue
        L, R, num, den = convert_equation(tp, e.lhs, e.rhs)
        converted.append((e, L, R, num, den, f"{text_of(L)} = {text_of(R)}"))
    new = []
    for name, lhs, rhs in tp.new_equations:
        num, den = convert_equation(tp, lhs, rhs)[2:]
        new.append((name, lhs, rhs, num, den, f"{text_of(lhs)} = {text_of(rhs)}"))
    residuals = [c[3] for c in converted] + [c[3] for c in new]
    unknowns = tuple(model.states) + tuple(model.algebraic) + tuple(tp.new_unknowns)
    differentiated = set()
    for r in residuals:
        differentiated |= {n for n, k in jets_in(r, frozenset(unknowns)).items() if k > 0}
    states = tuple(v for v in unknowns if v in differentiated)
    algebraic = tuple(v for v in unknowns if v not in differentiated)
    state_set = frozenset(states)

    def kind(r, old):
        if old == OUTPUT:
            return OUTPUT
        return DYNAMIC if any(k > 0 for k in jets_in(r, state_set).values()) else ALGEBRAIC

    nonzero = []
    equations = []
    for e, L, R, num, den, text in converted:  # model equations, the new definitions, then the outputs
        if e.kind != OUTPUT:
            equations.append(Equation(e.name, text, kind(num, e.kind), L, R, num, den, e.faults))
    for name, L, R, num, den, text in new:
        equations.append(Equation(name, text, kind(num, ALGEBRAIC), L, R, num, den, ()))
    for e, L, R, num, den, text in converted:
        if e.kind == OUTPUT:
            equations.append(Equation(e.name, text, OUTPUT, L, R, num, den, e.faults))
    for eq in equations:
        cond = nonzero_condition(eq.denominator)
        if cond:
            nonzero.append(f"{cond}  (equation {eq.name})")
    by_name = {q.name: q for q in equations}
    outputs = {y: (model.outputs[y] if is_polynomial(model.equation(y).rhs) else text_of(by_name[y].rhs))
               for y in model.outputs}
    derived = {n: text_of(v) for n, v in tp.derived.items()}
    constants = {**model.constants, **tp.new_constants}
    return Model(name=model.name, states=states, algebraic=algebraic, inputs=tuple(model.inputs) + tuple(derived),
                 outputs=outputs, constants=constants, parameters=dict(model.parameters),
                 equations=tuple(equations), faults=dict(model.faults), description=model.description,
                 source=model.source, simulation=model.simulation, path=model.path, original=model,
                 derived=derived, branches=tuple(f"{c}  ({why})" for c, why in dict.fromkeys(tp.branches)),
                 nonzero=tuple(dict.fromkeys(nonzero)),
                 definitions={n: text_of(v) for n, v in tp.definitions.items()})


def derived_signals(model, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The derived inputs of a twin (``sin(u)`` …) computed from the original inputs' samples."""
    if not getattr(model, "derived", None):
        return {}
    from ..expressions import Scope, parse_expression
    original = model.original
    scope = Scope(signals=frozenset(original.inputs), der_allowed=frozenset(),
                  constants=frozenset(original.constants), functions=True)
    args = [jet(u) for u in original.inputs] + [constant(c) for c in original.constants]
    out = {}
    for name, text in model.derived.items():
        expr = parse_expression(text, scope, where=f"derived input {name}", file=model.path)
        fn = sp.lambdify(args, expr, modules="numpy")
        n = np.asarray(next(iter(inputs.values()))).shape if inputs else ()
        vals = fn(*[np.asarray(inputs[u], dtype=float) for u in original.inputs],
                  *[float(v) for v in original.constants.values()])
        out[name] = np.broadcast_to(np.asarray(vals, dtype=float), n).copy()
    return out
