"""The ARR bundle: ``Arr``, ``ArrBundle`` and their versioned JSON codec (stdlib only).

This module is the contract between the elimination engine and every consumer
(torch learning backend, numpy residual generators, exporters). It imports
neither sympy nor torch. Format: ``docs/arr-format.md``; nodes: :mod:`.nodes`.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any

from .errors import FormatError
from .nodes import Node, names_of, signal_orders, to_text, validate_expr

FORMAT = "rpinn-arr"
VERSION = 1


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
    #: the method that produced the relation (written by ``--method auto`` only: there the bundle's
    #: methods differ from ARR to ARR), and the attempts that failed before it, ``{method, error}`` each
    method: str | None = None
    attempts: list[dict[str, str]] = field(default_factory=list)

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
        if self.method is not None:
            d["method"] = self.method
            d["attempts"] = [dict(a) for a in self.attempts]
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
    #: what produced the bundle: ``{"method": NAME, "options": {...}}`` (the method's frozen options)
    provenance: dict[str, Any] | None = None
    #: structural identifiability of the parameters (``rpinn.elimination.identifiability``), or
    #: ``{"error": ...}`` when it could not be computed; None when not computed
    identifiability: dict[str, Any] | None = None
    #: the MSOs that gave no ARR: ``{"mso": NAME, "method": NAME, "error": WHY}`` each (empty: none failed)
    failures: list[dict[str, str]] = field(default_factory=list)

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
        if self.provenance is not None:
            d["provenance"] = self.provenance
        if self.model is not None:
            d["model"] = self.model
        if self.identifiability is not None:
            d["identifiability"] = self.identifiability
        if self.failures:
            d["failures"] = [dict(f) for f in self.failures]
        return d

    def to_json(self) -> str:
        """Deterministic JSON (same bundle, same bytes)."""
        return json.dumps(self.to_dict(), indent=2, ensure_ascii=True) + "\n"

    @classmethod
    def from_dict(cls, d: Any) -> "ArrBundle":
        validate_bundle(d)
        arrs = [Arr(name=a["name"], equations=list(a["equations"]), expr=a["expr"], orders=dict(a["orders"]),
                    parameters=list(a["parameters"]), faults=list(a["faults"]), mso=a.get("mso"),
                    text=a.get("text", ""), method=a.get("method"),
                    attempts=[dict(t) for t in a.get("attempts", [])]) for a in d["arrs"]]
        return cls(system=d["system"], method=d["method"], signals=list(d["signals"]),
                   parameters=list(d["parameters"]), constants=dict(d["constants"]), arrs=arrs,
                   model=d.get("model"), provenance=d.get("provenance"), identifiability=d.get("identifiability"),
                   failures=[dict(f) for f in d.get("failures", [])])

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


    @classmethod
    def read(cls, path: str | os.PathLike) -> "ArrBundle":
        """The bundle in a JSON file (written by ``rpinn derive --format json``); errors name the file."""
        path = str(path)
        try:
            with open(path) as fh:
                text = fh.read()
        except OSError as exc:
            raise FormatError(f"cannot read the bundle ({exc.strerror or exc})", file=path,
                              fix="write it with `rpinn derive SYSTEM --format json -o FILE`") from None
        return cls.from_json(text, file=path)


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
        if not (a.get("method") is None or isinstance(a["method"], str)) or not (
                isinstance(a.get("attempts", []), list) and all(
                    isinstance(t, dict) and isinstance(t.get("method"), str) and isinstance(t.get("error"), str)
                    for t in a.get("attempts", []))):
            raise FormatError(f"ARR {name} has a bad method or attempts (want a method name and a list of "
                              "{method, error}, all strings)", where=f"arrs.{name}", fix="regenerate the bundle")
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
    ident = d.get("identifiability")
    if ident is not None:
        if not isinstance(ident, dict) or not ("error" in ident or isinstance(ident.get("parameters"), dict)):
            raise FormatError("bad identifiability section (want {parameters: {...}, combinations: [...]} "
                              "or {error: ...})", where="identifiability", fix="regenerate the bundle")
        for name, v in ident.get("parameters", {}).items():
            if not isinstance(v, dict) or v.get("status") not in ("globally", "locally", "non"):
                raise FormatError(f"bad identifiability status for {name!r}", where=f"identifiability.{name}",
                                  fix="status is globally, locally or non")
    failures = d.get("failures", [])
    if not isinstance(failures, list) or not all(
            isinstance(f, dict) and all(isinstance(f.get(k), str) for k in ("mso", "method", "error"))
            for f in failures):
        raise FormatError("bad failures (want a list of {mso, method, error}, all strings)",
                          where="failures", fix="regenerate the bundle")
    prov = d.get("provenance")
    if prov is not None and (not isinstance(prov, dict) or prov.get("method") != d["method"]
                             or not isinstance(prov.get("options"), dict)):
        raise FormatError("bad provenance (want {method: <the bundle's method>, options: {...}})",
                          where="provenance", fix="regenerate the bundle")
    model = d.get("model")
    if model is not None:
        if not isinstance(model, dict) or not isinstance(model.get("equations"), list):
            raise FormatError("bad model section", where="model", fix="regenerate the bundle")
        cont = model.get("continuity", {})
        if not isinstance(cont, dict) or not all(isinstance(k, str) and isinstance(v, int) and v >= 0
                                                 for k, v in cont.items()):
            raise FormatError("bad continuity counts (want output name -> non-negative integer)",
                              where="model.continuity", fix="regenerate the bundle")
        for e in model["equations"]:
            validate_expr(e.get("expr") if isinstance(e, dict) else e, allow_unknowns=True,
                          path=f"model.{e.get('name', '?') if isinstance(e, dict) else '?'}")
