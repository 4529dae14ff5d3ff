"""Expression nodes of the ARR AST: constructors, validation, folding, text (stdlib only).

This module is the contract between the elimination engine and every consumer
(torch learning backend, numpy residual generators, exporters). It imports
neither sympy nor torch. Format: ``docs/arr-format.md``.

Expression nodes (a closed vocabulary; anything else is a :class:`FormatError`):

- ``{"num": "p/q"}``            exact rational, as a string
- ``{"sig": NAME, "d": K}``     a measured signal (output or input), K-th time derivative
- ``{"par": NAME}``             an unknown parameter
- ``{"const": NAME}``           a known constant (value in the bundle's ``constants``)
- ``{"var": NAME, "d": K}``     an unknown of the model (only in the ``model`` section)
- ``{"op": "add"|"mul", "args": [...]}`` (at least two args)
- ``{"op": "pow", "args": [BASE, {"num": "N"}]}`` integer N >= 2
"""
from __future__ import annotations

from fractions import Fraction
from typing import Any, Callable

from .errors import FormatError

Node = dict[str, Any]


# -- nodes ------------------------------------------------------------------
def num(value: Fraction | int | str) -> Node:
    f = Fraction(value)
    return {"num": str(f.numerator) if f.denominator == 1 else f"{f.numerator}/{f.denominator}"}


def sig(name: str, d: int = 0) -> Node:
    return {"sig": name, "d": int(d)}


def var(name: str, d: int = 0) -> Node:
    return {"var": name, "d": int(d)}


def par(name: str) -> Node:
    return {"par": name}


def const(name: str) -> Node:
    return {"const": name}


def add(*args: Node) -> Node:
    return args[0] if len(args) == 1 else {"op": "add", "args": list(args)}


def mul(*args: Node) -> Node:
    return args[0] if len(args) == 1 else {"op": "mul", "args": list(args)}


def pow_(base: Node, n: int) -> Node:
    return base if n == 1 else {"op": "pow", "args": [base, num(n)]}


def _where(path: str) -> str:
    return f"expr{path}" if path else "expr"


def validate_expr(node: Any, *, allow_unknowns: bool = False, path: str = "") -> None:
    """Raise :class:`FormatError` naming the first bad node."""
    if not isinstance(node, dict):
        raise FormatError(f"node {node!r} is not an object", where=_where(path),
                          fix="every node is a JSON object such as {\"num\": \"1\"}")
    keys = set(node)
    if keys == {"num"}:
        try:
            Fraction(node["num"])
        except (TypeError, ValueError, ZeroDivisionError):
            raise FormatError(f"num node {node['num']!r} is not an exact rational", where=_where(path),
                              fix="write it as a string 'p' or 'p/q'") from None
        if not isinstance(node["num"], str):
            raise FormatError(f"num node {node['num']!r} must be a string", where=_where(path),
                              fix="write it as a string 'p' or 'p/q'")
        return
    if keys in ({"sig", "d"}, {"var", "d"}):
        kind = "sig" if "sig" in keys else "var"
        if kind == "var" and not allow_unknowns:
            raise FormatError(f"unknown variable {node['var']!r} inside an ARR", where=_where(path),
                              fix="ARRs may contain only measured signals, parameters and constants")
        if not isinstance(node[kind], str) or not isinstance(node["d"], int) or isinstance(node["d"], bool) \
                or node["d"] < 0:
            raise FormatError(f"bad {kind} node {node!r}", where=_where(path),
                              fix="write {\"%s\": NAME, \"d\": ORDER} with ORDER >= 0" % kind)
        return
    if keys in ({"par"}, {"const"}):
        if not isinstance(next(iter(node.values())), str):
            raise FormatError(f"bad node {node!r}", where=_where(path), fix="the name must be a string")
        return
    if keys == {"op", "args"}:
        op, args = node["op"], node["args"]
        if op not in ("add", "mul", "pow"):
            raise FormatError(f"unknown operator {op!r}", where=_where(path), fix="use add, mul or pow")
        if not isinstance(args, list) or len(args) < 2 or (op == "pow" and len(args) != 2):
            raise FormatError(f"{op} node needs {'2' if op == 'pow' else 'at least 2'} args", where=_where(path),
                              fix="check the node's args list")
        if op == "pow":
            e = args[1]
            if not (isinstance(e, dict) and set(e) == {"num"} and isinstance(e["num"], str)
                    and e["num"].isdigit() and int(e["num"]) >= 2):
                raise FormatError(f"pow exponent {e!r} is not an integer >= 2", where=_where(path),
                                  fix="exponents are {\"num\": \"N\"} with N >= 2")
        for i, a in enumerate(args):
            validate_expr(a, allow_unknowns=allow_unknowns, path=f"{path}.args[{i}]")
        return
    raise FormatError(f"unknown node {node!r}", where=_where(path),
                      fix="nodes are num, sig, par, const, var or op (add, mul, pow)")


def fold(node: Node, *, num: Callable[[Fraction], Any], sig: Callable[[str, int], Any],
         par: Callable[[str], Any], const: Callable[[str], Any],
         add: Callable[[list], Any], mul: Callable[[list], Any], pow: Callable[[Any, int], Any],
         var: Callable[[str, int], Any] | None = None) -> Any:
    """Evaluate a node bottom-up with the given constructors (used by every backend)."""
    def go(n: Node) -> Any:
        if "num" in n:
            return num(Fraction(n["num"]))
        if "sig" in n:
            return sig(n["sig"], n["d"])
        if "var" in n:
            if var is None:
                raise FormatError(f"unknown variable {n['var']!r} inside an ARR", where="expr",
                                  fix="ARRs may contain only measured signals, parameters and constants")
            return var(n["var"], n["d"])
        if "par" in n:
            return par(n["par"])
        if "const" in n:
            return const(n["const"])
        op = n.get("op")
        if op == "add":
            return add([go(a) for a in n["args"]])
        if op == "mul":
            return mul([go(a) for a in n["args"]])
        if op == "pow":
            return pow(go(n["args"][0]), int(n["args"][1]["num"]))
        raise FormatError(f"unknown node {n!r}", where="expr", fix="nodes are num, sig, par, const, var or op")
    return go(node)


def signal_orders(node: Node, kind: str = "sig") -> dict[str, int]:
    """Highest derivative order of each signal (or unknown, kind='var') in a node."""
    out: dict[str, int] = {}

    def go(n: Node):
        if kind in n:
            out[n[kind]] = max(out.get(n[kind], -1), n["d"])
        for a in n.get("args", ()):
            go(a)
    go(node)
    return dict(sorted(out.items()))


def names_of(node: Node, kind: str) -> list[str]:
    """Sorted names of ``par`` or ``const`` leaves."""
    out: set[str] = set()

    def go(n: Node):
        if kind in n:
            out.add(n[kind])
        for a in n.get("args", ()):
            go(a)
    go(node)
    return sorted(out)


def jet_text(name: str, d: int) -> str:
    return name + "'" * d if d <= 3 else f"{name}^({d})"


def to_text(node: Node) -> str:
    """Readable infix text (``y1''``, not ``Derivative(y1(t), (t, 2))``)."""
    def go(n: Node, prec: int) -> str:
        if "num" in n:
            s = n["num"]
            return f"({s})" if (("/" in s or s.startswith("-")) and prec > 1) else s
        if "sig" in n or "var" in n:
            return jet_text(n.get("sig", n.get("var")), n["d"])
        if "par" in n or "const" in n:
            return n.get("par", n.get("const"))
        op, args = n["op"], n["args"]
        if op == "add":
            parts = [go(args[0], 1)]
            for a in args[1:]:
                t = go(a, 1)
                parts.append(f"- {t[1:]}" if t.startswith("-") else f"+ {t}")
            s = " ".join(parts)
            return f"({s})" if prec > 1 else s
        if op == "mul":
            if "num" in args[0] and args[0]["num"] == "-1":
                return "-" + "*".join(go(a, 2) for a in args[1:])
            if "num" in args[0] and args[0]["num"].startswith("-"):
                return "-" + "*".join([go(num(args[0]["num"][1:]), 2)] + [go(a, 2) for a in args[1:]])
            return "*".join(go(a, 2) for a in args)
        base = go(args[0], 3)
        return f"{base}**{args[1]['num']}"
    return go(node, 0)
