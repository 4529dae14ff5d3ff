"""The only sympy ⇄ AST code: relations and model equations to bundle nodes, and back.

- :func:`to_node`: an expanded polynomial to its deterministic AST node (terms
  in lex order of :func:`rpinn.elimination.canonical.ordered_symbols`,
  coefficients before signals in each product). :func:`fast_node` is its fast
  path (no ``sympy.Poly``; seconds faster on the 425-term friction ARR),
  tested equal to it in ``tests/elimination/test_bridge.py``.
- :func:`to_sympy`: an AST node back to a sympy expression (``sig``/``var``
  leaves become jet symbols).
- :func:`arr_of`: one relation as a bundle :class:`~rpinn.elimination.arr.Arr`;
  :func:`model_section`, :func:`signal_section`, :func:`parameter_section`:
  the model's equations, signals and parameters as bundle sections.

>>> from rpinn.elimination.jets import constant, jet
>>> from rpinn.systems import load
>>> m = load("friction_linear")
>>> node = to_node(jet("y1", 1) - 2 * jet("U"), m)
>>> to_sympy(node) == jet("y1", 1) - 2 * jet("U") and fast_node(jet("y1", 1) - 2 * jet("U"), m) == node
True
"""
from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import sympy as sp

from . import arr as A
from .arr import EliminationError
from .canonical import ordered_symbols
from .jets import constant, jet, split
from .model import Model

__all__ = ["leaf", "to_node", "fast_node", "to_sympy", "arr_of", "model_section", "signal_section",
           "parameter_section"]


def leaf(s: sp.Symbol, model: Model) -> A.Node:
    """The AST leaf of a symbol: ``par``, ``const``, ``sig`` (known signal jet) or ``var`` (unknown jet)."""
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


def _is_coefficient(n: A.Node) -> bool:
    return "par" in n or "const" in n or "par" in n.get("args", [{}])[0] or "const" in n.get("args", [{}])[0]


def _product(c: sp.Rational, monom, leaves) -> A.Node:
    """One term: ``c * prod(leaves[i] ** monom[i])``, coefficients first ("L*i'", not "i'*L")."""
    factors = [A.pow_(leaves[i], e) for i, e in enumerate(monom) if e]
    factors.sort(key=lambda n: 0 if _is_coefficient(n) else 1)
    if c != 1 or not factors:
        factors.insert(0, A.num(Fraction(int(c.p), int(c.q))))
    return A.mul(*factors)


def to_node(expr: sp.Expr, model: Model) -> A.Node:
    """Deterministic AST of a polynomial (expanded first; terms in lex order of the canonical symbol order)."""
    expr = sp.expand(expr)
    if expr == 0:
        return A.num(0)
    syms = ordered_symbols(expr, model.signals)
    if not syms:
        return A.num(Fraction(str(sp.Rational(expr))))
    poly = sp.Poly(expr, *syms)
    leaves = [leaf(s, model) for s in syms]
    # lex (Poly default); order="lex" breaks on univariate polys (sympy 1.14)
    return A.add(*(_product(sp.Rational(c), monom, leaves) for monom, c in poly.terms()))


def fast_node(expr: sp.Expr, model: Model) -> A.Node:
    """:func:`to_node` of an *expanded* polynomial, read off its monomials without ``sympy.Poly``.

    Falls back to :func:`to_node` for anything that is not an expanded
    polynomial in the model's symbols.
    """
    if expr == 0:
        return A.num(0)
    syms = ordered_symbols(expr, model.signals)
    if not syms:
        return to_node(expr, model)
    idx = {s: i for i, s in enumerate(syms)}
    factor: dict[sp.Expr, tuple[int, int]] = {}  # f -> (variable, exponent), once per distinct factor
    terms: dict[tuple[int, ...], Fraction] = {}
    for term in sp.Add.make_args(expr):
        c, rest = term.as_coeff_Mul()
        monom = [0] * len(syms)
        for f in sp.Mul.make_args(rest):
            if f == 1:
                continue
            got = factor.get(f)
            if got is None:
                b, e = f.as_base_exp()
                if b not in idx or not e.is_Integer or int(e) < 1:
                    return to_node(expr, model)  # not an expanded polynomial: the general path
                got = factor[f] = (idx[b], int(e))
            monom[got[0]] += got[1]
        key = tuple(monom)
        value = Fraction(int(c)) if c.is_Integer else Fraction(int(c.p), int(c.q))
        terms[key] = terms.get(key, 0) + value
    leaves = [leaf(s, model) for s in syms]
    # the power nodes are shared between terms, as the leaves are (the AST is never changed in place)
    powers: dict[tuple[int, int], tuple[bool, A.Node]] = {}

    def power(i, e):
        got = powers.get((i, e))
        if got is None:
            n = A.pow_(leaves[i], e)
            got = powers[(i, e)] = (_is_coefficient(n), n)
        return got

    out = []
    for m in sorted(terms, reverse=True):
        c = terms[m]
        if c == 0:
            continue
        fs = [power(i, e) for i, e in enumerate(m) if e]
        factors = [n for coef, n in fs if coef] + [n for coef, n in fs if not coef]
        if c != 1 or not factors:
            factors.insert(0, {"num": str(c.numerator)} if c.denominator == 1 else A.num(c))
        out.append(A.mul(*factors))
    return A.add(*out) if out else A.num(0)


def to_sympy(node: dict) -> sp.Expr:
    """sympy expression of an AST node (``sig``/``var`` leaves become jet symbols)."""
    return A.fold(node, num=lambda f: sp.Rational(f.numerator, f.denominator), sig=jet, var=jet,
                  par=constant, const=constant, add=lambda a: sp.Add(*a), mul=lambda a: sp.Mul(*a),
                  pow=lambda b, n: b ** n)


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


def arr_of(model: Model, name: str, expr: sp.Expr, equations: Sequence[str], faults: Sequence[str],
           mso: str | None) -> A.Arr:
    """The bundle entry of the expanded relation ``expr`` (validated AST, orders, parameters)."""
    node = fast_node(expr, model)
    A.validate_expr(node)
    return A.Arr(name=name, equations=list(equations), expr=node, orders=A.signal_orders(node),
                 parameters=A.names_of(node, "par"), faults=sorted(faults), mso=mso)


def signal_section(model: Model) -> list[dict[str, str]]:
    """The bundle's ``signals``: outputs, then inputs, in model order."""
    return [{"name": y, "role": "output"} for y in model.outputs] + [{"name": u, "role": "input"} for u in model.inputs]


def parameter_section(model: Model) -> list[dict]:
    """The bundle's ``parameters``: name, guess, bounds and (when known) true value."""
    return [{"name": p.name, "guess": p.guess, "bounds": [p.bounds[0], p.bounds[1]], "true": p.true}
            for p in model.parameters.values()]
