"""ARR expression (JSON AST) -> a flat, vectorised numpy program.

Each ARR is compiled once: parameters and constants are folded into exact
rational coefficients (rounded to float once, at the end), identical
sub-expressions are shared (common-subexpression elimination keyed on the
structure, with commutative ``add``/``mul`` arguments sorted), powers are
expanded by repeated squaring, and the resulting straight-line program is
emitted as Python source (``numpy.multiply``/``numpy.add`` with ``out=`` into a
few reused work arrays) and evaluated block by block so that the work arrays
stay in cache.

The same emitted source is what :mod:`rpinn.elimination.fdi.export` writes into
a standalone module, so the library and the exported module compute the same
numbers. Model names never become Python identifiers in emitted code: signals
are addressed by position (``_x[3]``) and names appear only in string literals,
so no model variable can shadow ``t``, ``np`` or any internal name (the
Fault Diagnosis Toolbox lets a model variable overwrite its sampling-time
variable).

ARRs are polynomials: no square root is taken, so no branch is ever chosen
silently; a relation obtained by squaring holds on both branches.

Only numpy and :mod:`rpinn.elimination.arr` are used here (no sympy, no torch).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Sequence

import numpy as np

from .. import arr as A
from ..arr import FormatError

Jet = tuple[str, int]

#: Samples per block for blocked evaluation (work arrays of 8 * BLOCK bytes stay in L1/L2).
BLOCK = 4096
#: Sums of at least this many terms are evaluated as one matrix-vector product of their monomials.
DOT_MIN = 8


def _as_fraction(value: float | int | Fraction, what: str) -> Fraction:
    if isinstance(value, Fraction):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise FormatError(f"{what} has non-numeric value {value!r}", fix="give a finite number")
    if not math.isfinite(float(value)):
        raise FormatError(f"{what} is {value!r}", fix="give a finite number")
    return Fraction(value) if isinstance(value, (int, np.integer)) else Fraction(float(value))


def bind_values(node: A.Node, parameters: Mapping[str, float], constants: Mapping[str, float],
                *, where: str = "expr") -> dict[str, Fraction]:
    """Exact values of every ``par``/``const`` leaf of ``node``; a missing one is a FormatError."""
    out: dict[str, Fraction] = {}
    for name in A.names_of(node, "const"):
        if name not in constants:
            raise FormatError(f"constant {name!r} has no value", where=where,
                              fix="add its value to the bundle's constants")
        out[("const", name)] = _as_fraction(constants[name], f"constant {name!r}")
    for name in A.names_of(node, "par"):
        if name not in parameters:
            raise FormatError(f"parameter {name!r} has no value", where=where,
                              fix=f"give it a value (e.g. --param {name}=VALUE, or a `rpinn learn` result.json)")
        out[("par", name)] = _as_fraction(parameters[name], f"parameter {name!r}")
    return out


def exact_value(node: A.Node, point: Mapping[Jet, Fraction | int], parameters: Mapping[str, Fraction | int | float],
                constants: Mapping[str, Fraction | int | float]) -> Fraction:
    """Pure-Python exact evaluation of an AST with :func:`ast.fold` (the reference for tests).

    Floats among ``parameters``/``constants``/``point`` are converted exactly (``Fraction(float)``).
    """
    def fr(v):
        return v if isinstance(v, Fraction) else Fraction(v)

    def mul(args):
        out = Fraction(1)
        for a in args:
            out *= a
        return out

    return A.fold(node, num=lambda q: q, sig=lambda n, d: fr(point[(n, d)]),
                  par=lambda n: fr(parameters[n]), const=lambda n: fr(constants[n]),
                  add=lambda args: sum(args, Fraction(0)), mul=mul, pow=lambda b, n: b ** n)


# -- lowering: AST -> SSA instructions ----------------------------------------------------------
# An operand is ("c", Fraction) for a folded constant or ("v", index) for an SSA value.
# Instructions: ("load", jet_index) | ("mul", a, b) | ("add", a, b) with a, b operands (b may be "c").


@dataclass(frozen=True)
class Program:
    """A straight-line program computing one ARR from its jets.

    ``jets`` lists the inputs in order; ``code`` is a tuple of SSA instructions
    ``(op, a, b)`` where ``op`` is ``load`` (``a`` = jet index), ``mul`` or
    ``add`` and each operand is ``("v", i)`` (an earlier instruction) or
    ``("c", float)``, or ``("dot", monomials, coefficients)`` (the sum of the
    monomials times their coefficients); ``result`` is the operand holding the value.
    """

    jets: tuple[Jet, ...]
    code: tuple[tuple, ...]
    result: tuple

    @property
    def n_ops(self) -> int:
        return sum(len(ins[1]) if ins[0] == "dot" else 1 for ins in self.code if ins[0] != "load")


class _Lowerer:
    def __init__(self):
        self.code: list[tuple] = []
        self.memo: dict[tuple, tuple] = {}
        self.jets: dict[Jet, int] = {}

    def _emit(self, key: tuple, ins: tuple) -> tuple:
        hit = self.memo.get(key)
        if hit is not None:
            return hit
        self.code.append(ins)
        op = ("v", len(self.code) - 1)
        self.memo[key] = op
        return op

    def load(self, name: str, d: int) -> tuple:
        jet = (name, d)
        if jet not in self.jets:
            self.jets[jet] = len(self.jets)
        return self._emit(("load", jet), ("load", self.jets[jet], None))

    def binary(self, op: str, a: tuple, b: tuple) -> tuple:
        if a[0] == "c" and b[0] == "c":
            return ("c", a[1] * b[1] if op == "mul" else a[1] + b[1])
        if a[0] == "c":
            a, b = b, a
        if b[0] == "c":
            if op == "mul" and b[1] == 1 or op == "add" and b[1] == 0:
                return a
            if op == "mul" and b[1] == 0:
                return ("c", Fraction(0))
            return self._emit((op, a, ("c", b[1])), (op, a, ("c", b[1])))
        a, b = sorted((a, b), key=lambda o: o[1])
        return self._emit((op, a, b), (op, a, b))

    def nary(self, op: str, args: list[tuple]) -> tuple:
        consts = [a[1] for a in args if a[0] == "c"]
        regs = sorted((a for a in args if a[0] == "v"), key=lambda o: o[1])
        if op == "mul":
            c = Fraction(1)
            for x in consts:
                c *= x
            if c == 0 or not regs:
                return ("c", c)
        else:
            c = sum(consts, Fraction(0))
            if not regs:
                return ("c", c)
        acc = regs[0]
        for r in regs[1:]:
            acc = self.binary(op, acc, r)
        return self.binary(op, acc, ("c", c))

    def power(self, base: tuple, n: int) -> tuple:
        if base[0] == "c":
            return ("c", base[1] ** n)
        result, sq = None, base
        while n:
            if n & 1:
                result = sq if result is None else self.binary("mul", result, sq)
            n >>= 1
            if n:
                sq = self.binary("mul", sq, sq)
        return result


def lower(node: A.Node, parameters: Mapping[str, float], constants: Mapping[str, float], *,
          where: str = "expr") -> Program:
    """Compile an ARR expression with the given parameter and constant values into a :class:`Program`.

    Raises
    ------
    FormatError
        If the node is malformed or a parameter/constant has no (finite) value.
    """
    A.validate_expr(node)
    values = bind_values(node, parameters, constants, where=where)
    lw = _Lowerer()

    def sub(n):
        return A.fold(n, num=lambda q: ("c", q), sig=lw.load,
                      par=lambda m: ("c", values[("par", m)]), const=lambda m: ("c", values[("const", m)]),
                      add=lambda args: lw.nary("add", args), mul=lambda args: lw.nary("mul", args),
                      pow=lw.power)

    res = None
    if node.get("op") == "add":
        # a sum of terms c_k * m_k: like monomials are merged (their coefficients folded exactly);
        # the monomials are computed with shared prefixes, then one matrix-vector product sums them
        # with their coefficients (or, for a few, scale-and-add)
        coef: dict[tuple, Fraction] = {}
        offset = Fraction(0)
        for term in node["args"]:
            parts = [sub(a) for a in term["args"]] if term.get("op") == "mul" else [sub(term)]
            c = Fraction(1)
            for q in parts:
                if q[0] == "c":
                    c *= q[1]
            regs = [q for q in parts if q[0] == "v"]
            if c == 0:
                continue
            if not regs:
                offset += c
                continue
            mono = lw.nary("mul", regs)
            coef[mono] = coef.get(mono, Fraction(0)) + c
        monos = [m for m, c in coef.items() if c != 0]
        if len(monos) >= DOT_MIN:
            lw.code.append(("dot", tuple(monos), tuple(coef[m] for m in monos)))
            res = ("v", len(lw.code) - 1)
        elif monos:
            res = lw.binary("mul", monos[0], ("c", coef[monos[0]]))
            for m in monos[1:]:
                res = lw.binary("add", res, lw.binary("mul", m, ("c", coef[m])))
        else:
            res = ("c", Fraction(0))
        if offset != 0:
            res = lw.binary("add", res, ("c", offset))
    if res is None:
        res = sub(node)
    # dead-code elimination (a product folded to 0 leaves unused loads) and float rounding
    live = set()
    stack = [res] if res[0] == "v" else []
    while stack:
        i = stack.pop()[1]
        if i in live:
            continue
        live.add(i)
        ins = lw.code[i]
        operands = ins[1] if ins[0] == "dot" else ins[1:]
        for opnd in operands:
            if isinstance(opnd, tuple) and opnd[0] == "v":
                stack.append(opnd)
    renum = {old: new for new, old in enumerate(sorted(live))}
    jets_used = sorted({lw.code[i][1] for i in live if lw.code[i][0] == "load"})
    jet_list = sorted(lw.jets, key=lambda j: lw.jets[j])
    jet_renum = {old: new for new, old in enumerate(jets_used)}

    def opnd(o):
        if o is None:
            return None
        if o[0] == "v":
            return ("v", renum[o[1]])
        return ("c", float(o[1]))

    code = []
    for i in sorted(live):
        op, a, b = lw.code[i]
        if op == "dot":
            code.append(("dot", tuple(opnd(m) for m in a), tuple(float(c) for c in b)))
        else:
            code.append(("load", jet_renum[a], None) if op == "load" else (op, opnd(a), opnd(b)))
    return Program(jets=tuple(jet_list[j] for j in jets_used), code=tuple(code), result=opnd(res))


# -- emission: Program -> Python source ------------------------------------------------------------
def emit(program: Program, fname: str) -> tuple[str, int, tuple[float, ...]]:
    """Python source of ``def fname(_x, _o, _w, _M, _C)`` computing the program block-wise.

    ``_x`` is the sequence of jet arrays (in ``program.jets`` order), ``_o`` the
    output array, ``_w`` a list of work arrays of the same length, ``_M`` a 2-D
    work array with one row per monomial of a ``dot`` instruction and ``_C``
    their coefficients. Returns the source, the number of work arrays and the
    coefficients. Loads read ``_x`` directly (no copy); work arrays are reused
    once their value is dead; monomials are written straight into their row.
    """
    code, res = program.code, program.result
    last_use: dict[int, int] = {}
    rows: dict[int, int] = {}
    coeffs: tuple[float, ...] = ()
    for i, ins in enumerate(code):
        if ins[0] == "dot":
            for j, m in enumerate(ins[1]):
                if m[0] == "v":
                    rows.setdefault(m[1], j)
                    last_use[m[1]] = i
            coeffs = ins[2]
            continue
        for o in ins[1:]:
            if isinstance(o, tuple) and o[0] == "v":
                last_use[o[1]] = i
    loc: dict[int, str] = {}
    free: list[int] = []
    n_work = 0
    lines = [f"def {fname}(_x, _o, _w, _M, _C, _mul=_np.multiply, _add=_np.add, _dot=_np.dot, _copy=_np.copyto):"]
    res_index = res[1] if res[0] == "v" else None
    for i, ins in enumerate(code):
        op = ins[0]
        if op == "load":
            loc[i] = f"_x[{ins[1]}]"
            if i in rows:
                lines.append(f"    _copy(_M[{rows[i]}], {loc[i]})")
            continue
        if op == "dot":
            target = "_o" if i == res_index else None
            if target is None:
                slot, n_work = (free.pop(), n_work) if free else (n_work, n_work + 1)
                target = f"_w[{slot}]"
            loc[i] = target
            lines.append(f"    _dot(_C, _M, out={target})")
            continue
        a, b = ins[1], ins[2]
        args = [loc[o[1]] if o[0] == "v" else repr(o[1]) for o in (a, b)]
        for o in {a, b}:  # free inputs that die here (their slot may be the output); a == b counts once
            if o[0] == "v" and last_use.get(o[1]) == i and loc[o[1]].startswith("_w["):
                free.append(int(loc[o[1]][3:-1]))
        free.sort(reverse=True)  # deterministic slot reuse
        if i == res_index:
            target = "_o"
        elif i in rows:
            target = f"_M[{rows[i]}]"
        else:
            if free:
                slot = free.pop()
            else:
                slot, n_work = n_work, n_work + 1
            target = f"_w[{slot}]"
        loc[i] = target
        lines.append(f"    {'_mul' if op == 'mul' else '_add'}({args[0]}, {args[1]}, out={target})")
    if res[0] == "c":
        lines.append(f"    _o.fill({res[1]!r})")
    elif code[res[1]][0] == "load":
        lines.append(f"    _o[...] = {loc[res[1]]}")
    return "\n".join(lines) + "\n", n_work, coeffs


class CompiledArr:
    """One ARR compiled for fast evaluation: ``compiled(jets) -> residual array``.

    Parameters
    ----------
    name : str
        ARR name (used in error messages only).
    node : dict
        The ARR expression (JSON AST).
    parameters, constants : mapping
        Values of every ``par`` and ``const`` leaf.
    block : int
        Samples per block.
    """

    def __init__(self, name: str, node: A.Node, parameters: Mapping[str, float],
                 constants: Mapping[str, float], *, block: int = BLOCK):
        self.name = name
        self.program = lower(node, parameters, constants, where=f"arrs.{name}")
        self.jets = self.program.jets
        self.block = int(block)
        self.source, self.n_work, self.coefficients = emit(self.program, "_arr")
        self.n_rows = len(self.coefficients)
        self._coef = np.array(self.coefficients, dtype=float)
        namespace: dict = {"_np": np}
        exec(compile(self.source, f"<rpinn ARR {name}>", "exec"), namespace)  # noqa: S102 (generated from a validated AST)
        self._fn = namespace["_arr"]

    def __getstate__(self):
        """Picklable (e.g. shipped to Dask workers): the emitted source travels, the function is rebuilt."""
        state = dict(self.__dict__)
        state.pop("_fn", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        namespace: dict = {"_np": np}
        exec(compile(self.source, f"<rpinn ARR {self.name}>", "exec"), namespace)  # noqa: S102 (our own emitted code)
        self._fn = namespace["_arr"]

    def __call__(self, jets: Mapping[Jet, np.ndarray] | Sequence[np.ndarray], n: int | None = None) -> np.ndarray:
        """Evaluate on jet arrays: a mapping ``(name, order) -> array`` or a sequence in ``self.jets`` order.

        ``n`` (the number of samples) is needed only for an ARR without signals.
        """
        if isinstance(jets, Mapping):
            missing = [j for j in self.jets if j not in jets]
            if missing:
                raise FormatError(f"ARR {self.name} needs {', '.join(A.jet_text(*j) for j in missing)}",
                                  fix="estimate these derivatives before evaluating")
            if n is None and jets:
                n = len(next(iter(jets.values())))
            xs = [np.asarray(jets[j], dtype=float) for j in self.jets]
        else:
            xs = [np.asarray(x, dtype=float) for x in jets]
        if xs:
            n = xs[0].shape[0] if xs[0].ndim == 1 else -1
        if n is None:
            raise FormatError(f"ARR {self.name} has no signals; give the number of samples", fix="pass n=")
        if any(x.shape != (n,) for x in xs):
            raise FormatError(f"ARR {self.name}: jet arrays must be 1-D and of equal length",
                              fix="pass one sample array per jet")
        return blocked(self._fn, self.n_work, self._coef, xs, n, self.block)


def blocked(fn, n_work: int, coef: np.ndarray, xs: Sequence[np.ndarray], n: int, block: int) -> np.ndarray:
    """Run an emitted program block by block (the exported module has a copy of this loop)."""
    out = np.empty(n)
    work = [np.empty(block) for _ in range(n_work)]
    rows = np.empty((len(coef), block))
    for s in range(0, n, block):
        e = min(s + block, n)
        if e - s == block:
            fn([x[s:e] for x in xs], out[s:e], work, rows, coef)
        else:
            m = e - s
            fn([x[s:e] for x in xs], out[s:e], [w[:m] for w in work], np.empty((len(coef), m)), coef)
    return out
