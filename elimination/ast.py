"""The ARR bundle: a versioned, JSON-serialisable AST (stdlib only).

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

import json
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Callable

from .errors import FormatError

FORMAT = "rpinn-arr"
VERSION = 1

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


# -- bundle -----------------------------------------------------------------
@dataclass
class Arr:
    """One analytical redundancy relation ``expr = 0``."""

    name: str
    equations: list[str]
    expr: Node
    orders: dict[str, int] = field(default_factory=dict)
    parameters: list[str] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)
    mso: str | None = None
    text: str = ""

    def __post_init__(self):
        if not self.orders:
            self.orders = signal_orders(self.expr)
        if not self.parameters:
            self.parameters = names_of(self.expr, "par")
        if not self.text:
            self.text = to_text(self.expr)

    def to_dict(self) -> dict[str, Any]:
        d = {"name": self.name, "equations": list(self.equations), "orders": dict(self.orders),
             "parameters": list(self.parameters), "faults": list(self.faults)}
        if self.mso is not None:
            d["mso"] = self.mso
        d["expr"] = self.expr
        d["text"] = self.text
        return d


@dataclass
class ArrBundle:
    """A set of ARRs for one system, as produced by one method."""

    system: str
    method: str
    signals: list[dict[str, str]]
    parameters: list[dict[str, Any]]
    constants: dict[str, float]
    arrs: list[Arr]
    model: dict[str, Any] | None = None

    def signal_names(self, role: str | None = None) -> list[str]:
        return [s["name"] for s in self.signals if role is None or s["role"] == role]

    def arr(self, name: str) -> Arr:
        for a in self.arrs:
            if a.name == name:
                return a
        raise FormatError(f"no ARR named {name!r}", fix=f"use one of {', '.join(a.name for a in self.arrs)}")

    def to_dict(self) -> dict[str, Any]:
        d = {"format": FORMAT, "version": VERSION, "system": self.system, "method": self.method,
             "signals": self.signals, "parameters": self.parameters, "constants": self.constants,
             "arrs": [a.to_dict() for a in self.arrs]}
        if self.model is not None:
            d["model"] = self.model
        return d

    def to_json(self) -> str:
        """Deterministic JSON (same bundle, same bytes)."""
        return json.dumps(self.to_dict(), indent=2, ensure_ascii=True) + "\n"

    @classmethod
    def from_dict(cls, d: Any) -> "ArrBundle":
        validate_bundle(d)
        arrs = [Arr(name=a["name"], equations=list(a["equations"]), expr=a["expr"], orders=dict(a["orders"]),
                    parameters=list(a["parameters"]), faults=list(a["faults"]), mso=a.get("mso"),
                    text=a.get("text", "")) for a in d["arrs"]]
        return cls(system=d["system"], method=d["method"], signals=list(d["signals"]),
                   parameters=list(d["parameters"]), constants=dict(d["constants"]), arrs=arrs,
                   model=d.get("model"))

    @classmethod
    def from_json(cls, text: str, *, file: str | None = None) -> "ArrBundle":
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FormatError(f"invalid JSON: {exc.msg} at line {exc.lineno}", file=file,
                              fix="write the bundle with `rpinn derive --format json`") from None
        try:
            return cls.from_dict(d)
        except FormatError as exc:
            raise exc.with_file(file) if file else exc


def validate_bundle(d: Any) -> None:
    """Check a decoded bundle against format version 1; raise :class:`FormatError`."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise FormatError("not an rpinn ARR bundle (missing \"format\": \"rpinn-arr\")",
                          fix="write the bundle with `rpinn derive --format json`")
    if d.get("version") != VERSION:
        raise FormatError(f"unsupported bundle version {d.get('version')!r}", fix=f"this rpinn reads version {VERSION}")
    for key, typ in (("system", str), ("method", str), ("signals", list), ("parameters", list),
                     ("constants", dict), ("arrs", list)):
        if not isinstance(d.get(key), typ):
            raise FormatError(f"key {key!r} missing or not a {typ.__name__}", fix="regenerate the bundle")
    signals = {}
    for s in d["signals"]:
        if not isinstance(s, dict) or s.get("role") not in ("output", "input") or not isinstance(s.get("name"), str):
            raise FormatError(f"bad signal entry {s!r}", where="signals", fix="each is {name, role: output|input}")
        signals[s["name"]] = s["role"]
    pars = {p.get("name") for p in d["parameters"] if isinstance(p, dict)}
    consts = d["constants"]
    for a in d["arrs"]:
        if not isinstance(a, dict):
            raise FormatError(f"bad ARR entry {a!r}", where="arrs", fix="regenerate the bundle")
        name = a.get("name", "?")
        for key in ("name", "equations", "orders", "parameters", "faults", "expr"):
            if key not in a:
                raise FormatError(f"ARR {name} has no {key!r}", where=f"arrs.{name}", fix="regenerate the bundle")
        try:
            validate_expr(a["expr"])
        except FormatError as exc:
            exc.where = f"arrs.{name}.{exc.where}"
            exc.args = (exc.one_line(),)
            raise
        for s in signal_orders(a["expr"]):
            if s not in signals:
                raise FormatError(f"ARR {name} uses signal {s!r} not listed in signals", where=f"arrs.{name}",
                                  fix="add it to signals")
        for p in names_of(a["expr"], "par"):
            if p not in pars:
                raise FormatError(f"ARR {name} uses parameter {p!r} not listed in parameters",
                                  where=f"arrs.{name}", fix="add it to parameters")
        for c in names_of(a["expr"], "const"):
            if c not in consts:
                raise FormatError(f"ARR {name} uses constant {c!r} with no value in constants",
                                  where=f"arrs.{name}", fix="add its value to constants")
    model = d.get("model")
    if model is not None:
        if not isinstance(model, dict) or not isinstance(model.get("equations"), list):
            raise FormatError("bad model section", where="model", fix="regenerate the bundle")
        for e in model["equations"]:
            validate_expr(e.get("expr") if isinstance(e, dict) else e, allow_unknowns=True,
                          path=f"model.{e.get('name', '?') if isinstance(e, dict) else '?'}")
