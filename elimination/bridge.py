"""sympy polynomial -> AST node (the only bridge from sympy to the bundle)."""
from __future__ import annotations

from fractions import Fraction

import sympy as sp

from . import arr as A
from .canonical import ordered_symbols
from .arr import EliminationError
from .jets import split
from .model import Model


def _leaf(s: sp.Symbol, model: Model) -> A.Node:
    if s.name in model.parameters:
        return A.par(s.name)
    if s.name in model.constants:
        return A.const(s.name)
    name, k = split(s)
    if name in model.known_signals:
        return A.sig(name, k)
    if name in model.unknowns:
        return A.var(name, k)
    raise EliminationError(f"symbol {s.name!r} has no role in model {model.name}", where="AST conversion",
                           fix="this is a bug in rpinn; please report it")


def to_node(expr: sp.Expr, model: Model) -> A.Node:
    """Deterministic AST of an expanded polynomial (terms in lex order of the canonical symbol order)."""
    expr = sp.expand(expr)
    if expr == 0:
        return A.num(0)
    syms = ordered_symbols(expr, model.signals)
    if not syms:
        return A.num(Fraction(str(sp.Rational(expr))))
    poly = sp.Poly(expr, *syms)
    terms = []
    for monom, coeff in poly.terms():  # lex (Poly default); order="lex" breaks on univariate polys (sympy 1.14)
        c = sp.Rational(coeff)
        factors = []
        for s, e in zip(syms, monom):
            if e:
                factors.append(A.pow_(_leaf(s, model), e))
        # coefficients (parameters, constants) before signals: "L*i'", not "i'*L"
        factors.sort(key=lambda n: 0 if ("par" in n or "const" in n or "par" in n.get("args", [{}])[0]
                                          or "const" in n.get("args", [{}])[0]) else 1)
        if c != 1 or not factors:
            factors.insert(0, A.num(Fraction(int(c.p), int(c.q))))
        terms.append(A.mul(*factors))
    return A.add(*terms)


def model_section(model: Model) -> dict:
    """The model's equations as AST (for backends that need them, e.g. the state PINN)."""
    from .structural.continuity import continuous_orders
    section = {
        "states": list(model.states), "algebraic": list(model.algebraic),
        "equations": [{"name": e.name, "kind": e.kind, "faults": list(e.faults), "expr": to_node(e.residual, model)}
                      for e in model.equations],
    }
    roles = {**{u: "input" for u in model.inputs}, **{y: "output" for y in model.outputs}}
    section["continuity"] = continuous_orders(section, roles)
    return section
