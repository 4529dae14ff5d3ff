"""YAML model file -> validated :class:`Model`.

The format is documented in ``docs/model-format.md``. Every mistake a user can
make in a model file is reported as a :class:`ModelError` naming the file, the
key or equation, the offending symbol and a fix.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp
import yaml

from .arr import ModelError
from .expressions import Scope, clear_denominators, parse_equation, parse_expression
from .jets import constant, jet, jets_in

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_KEYS = ("name", "description", "source", "states", "algebraic", "inputs", "outputs", "constants",
         "parameters", "equations", "faults", "simulation")
_RESERVED = {"der", "t"}


class _Loader(yaml.SafeLoader):
    """YAML 1.2-style booleans: only true/false are booleans (``on``, ``no``, ``y`` stay names); a key
    given twice in one mapping is an error (naming both lines), never "the last one wins"."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _value in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:  # unhashable: the base class says so
                    continue
                if first is not None:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given on line {first + 1})", key_node.start_mark)
                seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))

DYNAMIC, ALGEBRAIC, OUTPUT = "dynamic", "algebraic", "output"


@dataclass(frozen=True)
class Parameter:
    """An unknown, time-invariant parameter to be learned."""

    name: str
    guess: float | None = None
    bounds: tuple[float | None, float | None] = (None, None)
    true: float | None = None


@dataclass(frozen=True)
class Equation:
    """One model equation, ``lhs = rhs``.

    ``residual`` is the polynomial ``numerator(lhs - rhs)`` in jet symbols,
    parameter and constant symbols (denominators cleared, expanded, exact
    rational coefficients); the equation holds iff ``residual == 0`` wherever
    ``denominator != 0``. ``kind`` is ``dynamic`` (contains a derivative of a
    state), ``algebraic`` or ``output`` (named after its output).
    """

    name: str
    text: str
    kind: str
    lhs: sp.Expr
    rhs: sp.Expr
    residual: sp.Expr
    denominator: sp.Expr
    faults: tuple[str, ...] = ()


@dataclass
class Model:
    """A validated polynomial DAE model."""

    name: str
    states: tuple[str, ...]
    algebraic: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: dict[str, str]
    constants: dict[str, float]
    parameters: dict[str, Parameter]
    equations: tuple[Equation, ...]
    faults: dict[str, str] = field(default_factory=dict)
    description: str = ""
    source: str = ""
    simulation: dict[str, Any] = field(default_factory=dict)
    path: str | None = None
    # a polynomial twin (docs/polynomialisation.md): the non-polynomial model it comes from (which
    # the simulator integrates), derived inputs (name -> expression of the original inputs), the
    # branch and non-zero conditions, and what each new name stands for
    original: "Model | None" = None
    derived: dict[str, str] = field(default_factory=dict)
    branches: tuple[str, ...] = ()
    nonzero: tuple[str, ...] = ()
    definitions: dict[str, str] = field(default_factory=dict)

    # -- roles -----------------------------------------------------------
    @property
    def unknowns(self) -> tuple[str, ...]:
        """Variables to eliminate: states then algebraic variables."""
        return self.states + self.algebraic

    @property
    def known_signals(self) -> tuple[str, ...]:
        """Measured signals: outputs then inputs."""
        return tuple(self.outputs) + self.inputs

    @property
    def signals(self) -> frozenset[str]:
        """Every time-varying name (unknowns and known signals)."""
        return frozenset(self.unknowns + self.known_signals)

    def equation(self, name: str) -> Equation:
        for e in self.equations:
            if e.name == name:
                return e
        raise ModelError(f"no equation named {name!r}", file=self.path,
                         fix=f"use one of {', '.join(e.name for e in self.equations)}")

    def variables_of(self, equation: str) -> dict[str, int]:
        """Highest derivative order of each unknown in an equation."""
        return jets_in(self.equation(equation).residual, frozenset(self.unknowns))

    def known_of(self, equation: str) -> dict[str, int]:
        """Highest derivative order of each known signal in an equation."""
        return jets_in(self.equation(equation).residual, frozenset(self.known_signals))

    def parameters_of(self, equation: str) -> tuple[str, ...]:
        free = {s.name for s in self.equation(equation).residual.free_symbols}
        return tuple(p for p in self.parameters if p in free)

    def faults_of(self, equation: str) -> tuple[str, ...]:
        return tuple(sorted(f for f, e in self.faults.items() if e == equation))

    def constant_values(self) -> dict[sp.Symbol, sp.Rational]:
        """Exact values of the known constants, for substitution."""
        return {constant(k): sp.Rational(str(v)) for k, v in self.constants.items()}

    def true_parameters(self) -> dict[str, float]:
        return {k: p.true for k, p in self.parameters.items() if p.true is not None}

    def scope(self, *, der_allowed: frozenset[str] | None = None) -> Scope:
        return Scope(signals=self.signals,
                     der_allowed=der_allowed if der_allowed is not None else frozenset(self.states),
                     constants=frozenset(self.constants) | frozenset(self.parameters))

    def parse_relation(self, text: str, *, where: str = "relation") -> sp.Expr:
        """Parse a user relation over known signals, parameters and constants.

        ``der()`` may be applied to outputs and inputs; unknowns are rejected.
        Returns the numerator of the expression (``= 0`` form; a relation
        ``a = b`` is read as ``a - b``).
        """
        known = frozenset(self.known_signals)
        scope = Scope(signals=known, der_allowed=known,
                      constants=frozenset(self.constants) | frozenset(self.parameters),
                      der_role="a measured signal (output or input)")
        names = sorted(known | scope.constants)
        suggest = _suggester(names, unknowns=set(self.unknowns))
        if "=" in text:
            lhs, rhs = parse_equation(text, scope, where=where, file=None, suggest=suggest)
            expr = lhs - rhs
        else:
            expr = parse_expression(text, scope, where=where, file=None, suggest=suggest)
        return clear_denominators(expr)[0]

    # -- pipelines (thin; lazy imports keep loading a model cheap) -------------
    def derive(self, method=None, **options):
        """The ARR bundle of this model: :func:`rpinn.elimination.derive.derive` (same arguments)."""
        from .derive import derive
        return derive(self, method, **options)

    def simulate(self, *, seed: int | None = None, **options):
        """A simulated data set: :func:`rpinn.elimination.simulation.simulate` (same arguments)."""
        from .simulation import simulate
        result = simulate(self, seed=seed, **options)
        if self.derived:  # a twin: its derived inputs from the measured and the clean inputs
            from .polynomial_twin import derived_signals
            result.inputs.update(derived_signals(self, result.inputs))
            result.clean.update(derived_signals(self, {u: result.clean[u] for u in self.original.inputs}))
        return result

    def refine(self, data, start, **kw):
        """Output-error refinement of ``start`` on ``data``:
        :func:`rpinn.elimination.simulation.refine.refine_output_error` (same arguments)."""
        from .simulation.refine import refine_output_error
        return refine_output_error(self, data, start, **kw)

    def load_data(self, path: str | Path, *, sidecar: bool = True):
        """A measured record of this model's inputs and outputs (:func:`rpinn.elimination.arr.load_data`;
        ``sidecar=False`` ignores the record's sidecar)."""
        from .arr import load_data, read_table
        if not self.derived:
            return load_data(path, inputs=list(self.inputs), outputs=list(self.outputs), system=self.name,
                             sidecar=sidecar)
        from .polynomial_twin import derived_signals
        present = [] if str(path).endswith(".npz") else [d for d in self.derived if d in read_table(str(path))[0]]
        data = load_data(path, inputs=list(self.original.inputs) + present, outputs=list(self.outputs),
                         system=self.name, sidecar=sidecar)
        data.inputs.update(derived_signals(self, data.inputs))  # derived inputs recomputed from the originals
        return data


def _suggester(names: list[str], unknowns: set[str] | None = None):
    def suggest(name: str) -> str:
        if unknowns and name in unknowns:
            return f" as a measured signal ({name} is an unknown of the model and cannot appear here)"
        close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
        return f" (did you mean {close[0]!r}?)" if close else ""
    return suggest


def _fail(path: str | None, where: str | None, what: str, fix: str):
    raise ModelError(what, file=path, where=where, fix=fix)


def _names(raw: Any, key: str, path: str | None) -> tuple[str, ...]:
    if raw is None:
        return ()
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list):
        _fail(path, key, f"expected a list of names, got {type(raw).__name__}", f"write {key}: [a, b, c]")
    out = []
    for item in raw:
        if not isinstance(item, str) or not _IDENT.match(item):
            _fail(path, key, f"{item!r} is not a valid name", "names start with a letter or _ and contain "
                  "only letters, digits and _")
        out.append(item)
    return tuple(out)


def _number(value: Any, path: str | None, where: str, allow_none: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            value = float(str(value))
        except (TypeError, ValueError):
            _fail(path, where, f"{value!r} is not a number", "write a plain number such as 0.01 or 2e-3")
    if not math.isfinite(float(value)):
        _fail(path, where, f"{value!r} is not finite", "write a finite number")
    return float(value)


def _parameters(raw: Any, path: str | None) -> dict[str, Parameter]:
    if raw is None:
        return {}
    if isinstance(raw, list):
        return {n: Parameter(n) for n in _names(raw, "parameters", path)}
    if not isinstance(raw, dict):
        _fail(path, "parameters", "expected a list of names or a mapping", "see docs/model-format.md")
    out: dict[str, Parameter] = {}
    for name, spec in raw.items():
        _names([name], "parameters", path)
        where = f"parameters.{name}"
        if spec is None or isinstance(spec, (int, float)) and not isinstance(spec, bool):
            out[name] = Parameter(name, guess=_number(spec, path, where, allow_none=True))
            continue
        if not isinstance(spec, dict):
            _fail(path, where, f"expected a mapping {{guess, bounds, true}}, got {spec!r}",
                  "write e.g. {guess: 1.0, bounds: [0, null], true: 2.0}")
        spec = {("true" if k is True else k): v for k, v in spec.items()}
        extra = sorted(str(k) for k in set(spec) - {"guess", "bounds", "true"})
        if extra:
            _fail(path, where, f"unknown key {extra[0]!r}", "allowed keys are guess, bounds, true")
        guess = _number(spec.get("guess"), path, where + ".guess", allow_none=True)
        true = _number(spec.get("true"), path, where + ".true", allow_none=True)
        bounds_raw = spec.get("bounds", [None, None])
        if not isinstance(bounds_raw, list) or len(bounds_raw) != 2:
            _fail(path, where + ".bounds", f"{bounds_raw!r} is not a pair", "write bounds: [low, high] "
                  "with null for no bound")
        lo = _number(bounds_raw[0], path, where + ".bounds", allow_none=True)
        hi = _number(bounds_raw[1], path, where + ".bounds", allow_none=True)
        if lo is not None and hi is not None and lo > hi:
            _fail(path, where + ".bounds", f"lower bound {lo} is above upper bound {hi}", "swap them")
        for label, v in (("guess", guess), ("true", true)):
            if v is not None and ((lo is not None and v < lo) or (hi is not None and v > hi)):
                _fail(path, f"{where}.{label}", f"{label} {v} is outside its bounds [{lo}, {hi}]",
                      f"move the {label} inside the bounds or widen them")
        out[name] = Parameter(name, guess, (lo, hi), true)
    return out


def load_model(source: str | Path | dict, *, path: str | None = None) -> Model:
    """Load and validate a model from a YAML file path, YAML text or a mapping."""
    if isinstance(source, dict):
        raw = source
    else:
        p = Path(source) if not (isinstance(source, str) and "\n" in source) else None
        if p is not None:
            path = path or str(source)
            try:
                text = p.read_text()
            except FileNotFoundError:
                _fail(path, None, "file not found", "check the path, or run `rpinn systems` for bundled models")
            except OSError as exc:
                _fail(path, None, f"cannot read the file ({exc.strerror})", "check the path and permissions")
            except (ValueError, UnicodeDecodeError) as exc:  # a NUL in the path, a binary file
                _fail(path, None, f"cannot read the file ({exc})", "give the path of a YAML text file")
        else:
            text = str(source)
        try:
            raw = yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            if problem.startswith("duplicate key"):
                _fail(path, where, problem, "give every key once: remove or rename one of them")
            _fail(path, where, f"YAML syntax error: {problem}", "fix the YAML syntax at that position "
                  "(indentation, a missing ':' or an unclosed bracket)")
        except RecursionError:
            _fail(path, None, "the YAML is nested too deeply", "a model file needs only a few levels of nesting")
        except Exception as exc:  # noqa: BLE001 - PyYAML's constructors raise plain ValueError/IndexError (``!!int``)
            _fail(path, None, f"cannot read the YAML ({type(exc).__name__}: {str(exc)[:120]})",
                  "remove explicit tags (!!int, !!float, ...) and write plain values")
    try:
        return _build(raw, path)
    except RecursionError:
        _fail(path, None, "the model is nested too deeply to process", "simplify its expressions")


def _build(raw: Any, path: str | None) -> Model:
    if raw is None:
        _fail(path, None, "the model file is empty", "see docs/model-format.md for the keys a model needs")
    if not isinstance(raw, dict):
        _fail(path, None, f"the model must be a mapping of keys, got {type(raw).__name__}",
              "start the file with 'name: ...' and the other keys of docs/model-format.md")
    for key in raw:
        if key not in _KEYS:
            close = difflib.get_close_matches(str(key), _KEYS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            _fail(path, str(key), f"unknown key {key!r}{hint}", f"allowed keys: {', '.join(_KEYS)}")
    name = raw.get("name")
    if not isinstance(name, str) or not name.strip():
        _fail(path, "name", "the model has no name", "add 'name: my_system' at the top")

    states = _names(raw.get("states"), "states", path)
    algebraic = _names(raw.get("algebraic"), "algebraic", path)
    inputs = _names(raw.get("inputs"), "inputs", path)
    outputs_raw = raw.get("outputs") or {}
    if not isinstance(outputs_raw, dict):
        _fail(path, "outputs", "expected a mapping output -> expression", "write outputs: {y1: x1}")
    outputs = {str(k): str(v) for k, v in outputs_raw.items()}
    _names(list(outputs), "outputs", path)
    constants_raw = raw.get("constants") or {}
    if not isinstance(constants_raw, dict):
        _fail(path, "constants", "expected a mapping name -> value", "write constants: {R: 0.08}")
    _names(list(constants_raw), "constants", path)
    constants = {k: _number(v, path, f"constants.{k}") for k, v in constants_raw.items()}
    parameters = _parameters(raw.get("parameters"), path)

    # every name in exactly one role
    roles: dict[str, str] = {}
    for role, names in (("states", states), ("algebraic", algebraic), ("inputs", inputs),
                        ("outputs", tuple(outputs)), ("constants", tuple(constants)),
                        ("parameters", tuple(parameters))):
        for n in names:
            if n in _RESERVED:
                _fail(path, role, f"{n!r} is a reserved name", f"rename {n}")
            if n in roles:
                what = (f"{n!r} is declared twice in {role}" if roles[n] == role
                        else f"{n!r} is declared both in {roles[n]} and in {role}")
                _fail(path, role, what, f"give {n} a single role and a single declaration")
            roles[n] = role

    eq_raw = raw.get("equations")
    if eq_raw is None or (isinstance(eq_raw, (list, dict)) and not eq_raw):
        _fail(path, "equations", "the model has no equations", "add an 'equations:' list or mapping")
    if isinstance(eq_raw, list):
        items = [(f"e{i + 1}", t) for i, t in enumerate(eq_raw)]
    elif isinstance(eq_raw, dict):
        items = [(str(k), v) for k, v in eq_raw.items()]
    else:
        _fail(path, "equations", "expected a list or a mapping of equations", "see docs/model-format.md")
    for ename, _ in items:
        if not _IDENT.match(ename):
            _fail(path, f"equations.{ename}", f"{ename!r} is not a valid equation name", "use e1, e2, …")
        if ename in outputs:
            _fail(path, f"equations.{ename}", f"equation name {ename!r} is the name of an output",
                  "output equations are named after their output; rename this equation")
        if ename in roles:
            _fail(path, f"equations.{ename}", f"equation name {ename!r} is also a variable name",
                  "rename the equation")

    all_names = sorted(roles)
    suggest = _suggester(all_names)
    signals = frozenset(states + algebraic + inputs + tuple(outputs))
    consts = frozenset(constants) | frozenset(parameters)
    scope = Scope(signals=signals, der_allowed=frozenset(states), constants=consts, functions=True)

    equations: list[Equation] = []
    state_set = frozenset(states)
    for ename, text in items:
        if not isinstance(text, (str, int, float)):
            _fail(path, f"equation {ename}", f"expected an equation string, got {type(text).__name__}",
                  "write it as 'lhs = rhs' in quotes if it contains ':'")
        where = f"equation {ename}"
        lhs, rhs = parse_equation(str(text), scope, where=where, file=path, suggest=suggest)
        _check_no_outputs(lhs - rhs, outputs, path, where)
        _check_divisors(lhs - rhs, constants, path, where, text)
        num, den = clear_denominators(lhs - rhs)
        if num == 0:
            _fail(path, where, f"{text!r} is identically true", "remove it or fix the equation")
        if not num.free_symbols - {constant(k) for k in constants}:
            value = num.subs({constant(k): sp.Rational(str(v)) for k, v in constants.items()})
            if value == 0:
                _fail(path, where, f"{text!r} is identically true (it has no unknown)", "remove it")
            _fail(path, where, f"{text!r} is false: it has no unknown and its sides differ",
                  "fix the equation (or the constants' values)")
        kind = DYNAMIC if any(k > 0 for n, k in jets_in(num, state_set).items()) else ALGEBRAIC
        equations.append(Equation(ename, str(text), kind, lhs, rhs, num, den))

    out_scope = Scope(signals=frozenset(states + algebraic + inputs), der_allowed=frozenset(),
                      constants=consts, der_role="allowed in an output (outputs are algebraic)", functions=True)
    for yname, text in outputs.items():
        where = f"output {yname}"
        if yname in {e.name for e in equations}:
            _fail(path, where, f"output {yname!r} has the name of an equation", "rename one of them")
        rhs = parse_expression(text, out_scope, where=where, file=path, suggest=suggest)
        _check_divisors(rhs, constants, path, where, text)
        num, den = clear_denominators(jet(yname) - rhs)
        equations.append(Equation(yname, f"{yname} = {text}", OUTPUT, jet(yname), rhs, num, den))

    # every state has a derivative equation
    for s in states:
        if not any(jets_in(e.residual, {s}).get(s, 0) > 0 for e in equations):
            _fail(path, f"state {s}", f"state {s!r} has no equation with der({s})",
                  f"add an equation for der({s}), or move {s} to 'algebraic' if it is not dynamic")
    used = set().union(*(e.residual.free_symbols for e in equations))
    used_names = {jets_split_name(s) for s in used}
    for v in algebraic:
        if v not in used_names:
            _fail(path, f"algebraic {v}", f"algebraic variable {v!r} appears in no equation",
                  f"remove {v} or add its equation")

    faults_raw = raw.get("faults") or {}
    if not isinstance(faults_raw, dict):
        _fail(path, "faults", "expected a mapping fault -> equation", "write faults: {f1: e1}")
    eq_names = [e.name for e in equations]
    faults: dict[str, str] = {}
    for f, target in faults_raw.items():
        f = str(f)
        if not _IDENT.match(f) or f in roles or f in eq_names:
            _fail(path, f"faults.{f}", f"fault name {f!r} is invalid or already used", "rename the fault")
        if target not in eq_names:
            close = difflib.get_close_matches(str(target), eq_names, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            _fail(path, f"faults.{f}", f"fault {f} enters equation {target!r}, which does not exist{hint}",
                  f"use one of {', '.join(eq_names)}")
        faults[f] = str(target)
    equations = [Equation(e.name, e.text, e.kind, e.lhs, e.rhs, e.residual, e.denominator,
                          tuple(sorted(f for f, t in faults.items() if t == e.name))) for e in equations]

    sim = raw.get("simulation") or {}
    if not isinstance(sim, dict):
        _fail(path, "simulation", "expected a mapping", "see docs/model-format.md")
    model = Model(name=name.strip(), states=states, algebraic=algebraic, inputs=inputs, outputs=outputs,
                  constants=constants, parameters=parameters, equations=tuple(equations), faults=faults,
                  description=str(raw.get("description") or ""), source=str(raw.get("source") or ""),
                  simulation=sim, path=path)
    from .polynomial_twin import needs_twin, polynomialize  # sqrt, exp, sin, ...: the polynomial twin
    return polynomialize(model) if needs_twin(model) else model


def _check_divisors(expr: sp.Expr, constants: dict[str, float], path: str | None, where: str, text: Any) -> None:
    """A division by zero (a literal 0, or a constant whose value makes a divisor zero) is an error:
    clearing the denominator would silently turn the equation into another one."""
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        _fail(path, where, f"{text!r} divides by zero", "fix the divisor")
    values = {constant(k): sp.Rational(str(v)) for k, v in constants.items()}
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Pow) and node.exp.is_negative:
            base = node.base
            if base.free_symbols and base.free_symbols <= set(values) and sp.simplify(base.subs(values)) == 0:
                names = ", ".join(sorted(str(s) for s in base.free_symbols))
                _fail(path, where, f"{text!r} divides by {base}, which is zero with the constants' values "
                      f"({names})", "fix the divisor or the constants' values")


def jets_split_name(symbol: sp.Symbol) -> str:
    from .jets import split
    try:
        return split(symbol)[0]
    except ValueError:
        return symbol.name


def _check_no_outputs(expr: sp.Expr, outputs: dict[str, str], path: str | None, where: str):
    names = {jets_split_name(s) for s in expr.free_symbols}
    for y in outputs:
        if y in names:
            _fail(path, where, f"output {y!r} is used inside a model equation",
                  f"model equations relate states, algebraic variables and inputs; use the expression "
                  f"{outputs[y]!r} instead of {y}")
