"""Partial derivatives of ARR expressions with respect to their jets (AST -> AST).

Used for the first-order noise propagation that normalises residuals
(:class:`~rpinn.elimination.fdi.residuals.ResidualGenerator`): the residual's
sensitivity to the estimation error of each jet. Jets (``y1``, ``y1'``, …) are
treated as independent variables. stdlib + :mod:`rpinn.elimination.arr` only.
"""
from __future__ import annotations

from .. import arr as A

Jet = tuple[str, int]


def partial(node: A.Node, jet: Jet) -> A.Node | None:
    """The AST of ``∂ node / ∂ jet`` (jets are independent variables), or None when it is identically 0."""
    if "sig" in node:
        return A.num(1) if (node["sig"], node["d"]) == tuple(jet) else None
    op = node.get("op")
    if op is None:
        return None
    args = node["args"]
    if op == "add":
        terms = [d for d in (partial(a, jet) for a in args) if d is not None]
        return A.add(*terms) if terms else None
    if op == "mul":
        terms = []
        for i, a in enumerate(args):
            d = partial(a, jet)
            if d is not None:
                terms.append(_product(list(args[:i]) + [d] + list(args[i + 1:])))
        return A.add(*terms) if terms else None
    base, n = args[0], int(args[1]["num"])
    d = partial(base, jet)
    if d is None:
        return None
    return _product([A.num(n), A.pow_(base, n - 1), d])


def _product(factors: list[A.Node]) -> A.Node:
    """A flat product (nested products spliced in, factors 1 dropped), so that a sum of such terms
    keeps one coefficient per monomial (what the evaluator's matrix-vector path merges)."""
    flat: list[A.Node] = []
    for f in factors:
        if f.get("op") == "mul":
            flat.extend(f["args"])
        elif f != {"num": "1"}:
            flat.append(f)
    return A.mul(*flat) if flat else A.num(1)
