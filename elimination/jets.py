"""Jet symbols: the one place that creates sympy symbols for x, x', x'', ….

A *jet* is a time-varying variable together with a derivative order. Every
jet ``(name, k)`` maps to exactly one sympy ``Symbol`` whose printed name is the
readable form (``y1``, ``y1'``, ``y1''``, ``y1'''``, ``y1^(4)``, …). Because
model identifiers can never contain ``'`` or ``^``, jet symbols never collide
with parameter or constant symbols, which are plain ``Symbol(name)``.

Time derivatives of polynomials in jets are taken with :func:`total_derivative`
(parameters and constants are time-invariant).
"""
from __future__ import annotations

import re
from functools import lru_cache

import sympy as sp

_JET_NAME = re.compile(r"^(?P<name>[A-Za-z_][A-Za-z0-9_]*)(?P<ticks>'*)(\^\((?P<k>\d+)\))?$")


def jet_name(name: str, order: int) -> str:
    """Readable name of the ``order``-th derivative of ``name``."""
    if order < 0:
        raise ValueError(f"negative derivative order {order} of {name}")
    if order <= 3:
        return name + "'" * order
    return f"{name}^({order})"


@lru_cache(maxsize=None)
def jet(name: str, order: int = 0) -> sp.Symbol:
    """The sympy symbol of ``d^order name / dt^order``."""
    return sp.Symbol(jet_name(name, order))


@lru_cache(maxsize=None)
def constant(name: str) -> sp.Symbol:
    """The sympy symbol of a parameter or known constant."""
    return sp.Symbol(name)


def split(symbol: sp.Symbol) -> tuple[str, int]:
    """``jet(name, k) -> (name, k)``; plain names give order 0."""
    m = _JET_NAME.match(symbol.name)
    if m is None:
        raise ValueError(f"{symbol.name!r} is not a jet symbol")
    if m.group("k") is not None:
        return m.group("name"), int(m.group("k"))
    return m.group("name"), len(m.group("ticks"))


def text_of(expr: sp.Expr) -> str:
    """``expr`` in the model-file syntax (jets as ``der(x)``, ``der(x, k)``)."""
    repl = {}
    for s in expr.free_symbols:
        name, k = split(s)
        if k:
            repl[s] = sp.Symbol(f"der({name})" if k == 1 else f"der({name}, {k})")
    return re.sub(r"\bAbs\(", "abs(", sp.sstr(expr.xreplace(repl), order="lex"))


def jets_in(expr: sp.Expr, signals: frozenset[str] | set[str]) -> dict[str, int]:
    """Highest order of each time-varying variable (from ``signals``) in ``expr``."""
    orders: dict[str, int] = {}
    for s in expr.free_symbols:
        name, k = split(s)
        if name in signals:
            orders[name] = max(orders.get(name, -1), k)
    return dict(sorted(orders.items()))


def total_derivative(expr: sp.Expr, signals: frozenset[str] | set[str]) -> sp.Expr:
    """d/dt of a polynomial in jets; names not in ``signals`` are constants."""
    out = sp.Integer(0)
    for s in sorted(expr.free_symbols, key=lambda x: x.name):
        name, k = split(s)
        if name in signals:
            out += sp.diff(expr, s) * jet(name, k + 1)
    return sp.expand(out)


def prolong(expr: sp.Expr, signals: frozenset[str] | set[str], times: int) -> list[sp.Expr]:
    """``[expr, D expr, …, D^times expr]``."""
    out = [expr]
    for _ in range(times):
        out.append(total_derivative(out[-1], signals))
    return out
