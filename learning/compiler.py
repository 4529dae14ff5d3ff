"""ARR bundle AST -> torch functions of signal jets (no sympy anywhere).

Every expression of the bundle is compiled once through
:func:`rpinn.elimination.arr.fold`, the generic evaluator that every backend
shares, into a tree of small Python closures. A compiled expression takes

- ``jets``: mapping ``name -> tensor`` of shape ``(K+1, *batch)`` holding the
  signal (or model unknown) and its time derivatives ``0..K`` in physical time
  units, and
- ``params``: mapping ``name -> scalar tensor`` of the unknown parameters,

and returns a tensor of shape ``batch``. Constants are baked in from the
bundle's ``constants`` (exact rationals of ``num`` nodes become floats of the
requested dtype at call time).

:func:`compile_affine` additionally splits an expression that is affine in the
parameters into ``c(jets) + sum_j A_j(jets) * p_j``; the fit uses it for the
variable-projection step (the optimal parameters of fixed network outputs
solve a small linear least-squares problem).
"""
from __future__ import annotations

from fractions import Fraction
from typing import Callable, Mapping

import torch

from rpinn.elimination.arr import Node, fold, validate_expr
from rpinn.elimination.arr import FormatError

Jets = Mapping[str, torch.Tensor]
Params = Mapping[str, torch.Tensor]
Compiled = Callable[[Jets, Params], torch.Tensor]


def _leaf_checks(constants: Mapping[str, float], where: str):
    def const(name: str):
        if name not in constants:
            raise FormatError(f"constant {name!r} has no value", where=where,
                              fix="add its value to the bundle's constants")
        value = float(constants[name])
        return lambda jets, params: value
    return const


def jet_getter(kind: str, where: str):
    def get(name: str, d: int):
        def leaf(jets, params):
            try:
                series = jets[name]
            except KeyError:
                raise FormatError(f"{kind} {name!r} has no values", where=where,
                                  fix="provide it (check the data columns and the bundle's signals)") from None
            if d >= series.shape[0]:
                raise FormatError(f"{kind} {name!r} needs derivative order {d} but only {series.shape[0] - 1} "
                                  f"was computed", where=where, fix="this is a bug in rpinn; please report it")
            return series[d]
        return leaf
    return get


def validate_at(node: Node, allow_unknowns: bool, where: str) -> None:
    """:func:`~rpinn.elimination.arr.validate_expr`, its error located under ``where`` (e.g. ``"arrs.ARR1"``)."""
    try:
        validate_expr(node, allow_unknowns=allow_unknowns)
    except FormatError as exc:
        exc.where = f"{where}.{exc.where}" if exc.where else where
        exc.args = (exc.one_line(),)
        raise


def compile_expr(node: Node, constants: Mapping[str, float], *, allow_unknowns: bool = False,
                 where: str = "expr") -> Compiled:
    """Compile one AST node into ``f(jets, params) -> tensor``.

    Parameters
    ----------
    node : dict
        An expression of the closed AST vocabulary (``docs/arr-format.md``).
    constants : mapping
        Values of the ``const`` leaves.
    allow_unknowns : bool
        Accept ``var`` nodes (model unknowns; only the model section has them).
    where : str
        Location named in errors (e.g. ``"arrs.ARR1"``).

    Raises
    ------
    FormatError
        On an unknown node (naming it) or a constant without a value.
    """
    validate_at(node, allow_unknowns, where)

    def num(f: Fraction):
        value = float(f)
        return lambda jets, params: value

    def par(name: str):
        def leaf(jets, params):
            try:
                return params[name]
            except KeyError:
                raise FormatError(f"parameter {name!r} has no value", where=where,
                                  fix="list it in the bundle's parameters") from None
        return leaf

    def add(args):
        def f(jets, params):
            out = args[0](jets, params)
            for a in args[1:]:
                out = out + a(jets, params)
            return out
        return f

    def mul(args):
        def f(jets, params):
            out = args[0](jets, params)
            for a in args[1:]:
                out = out * a(jets, params)
            return out
        return f

    def pow_(base, n: int):
        return lambda jets, params: base(jets, params) ** n

    return fold(node, num=num, sig=jet_getter("signal", where), par=par, const=_leaf_checks(constants, where),
                add=add, mul=mul, pow=pow_, var=jet_getter("unknown", where) if allow_unknowns else None)


def parameter_degree(node: Node) -> int:
    """Total polynomial degree of ``node`` in its ``par`` leaves (0 = none, 1 = affine)."""
    return fold(node, num=lambda f: 0, sig=lambda n, d: 0, par=lambda n: 1, const=lambda n: 0,
                add=max, mul=sum, pow=lambda b, n: b * n, var=lambda n, d: 0)


AffineForm = dict  # {None: c, name: coefficient}, values are floats or tensors


def compile_affine(node: Node, constants: Mapping[str, float], *, allow_unknowns: bool = False,
                   where: str = "expr") -> Callable[[Jets], AffineForm]:
    """Compile an expression affine in the parameters into its coefficients.

    Returns ``g(jets) -> {None: c, p: A_p, ...}`` with ``expr = c + sum_p A_p * p``
    exactly (the coefficients are evaluated without any parameter value).

    Raises
    ------
    FormatError
        If the expression is not affine in the parameters (degree > 1).
    """
    deg = parameter_degree(node)
    if deg > 1:
        raise FormatError(f"expression is of degree {deg} in the parameters, not affine", where=where,
                          fix="use the gradient path for this relation (variable projection needs affine ARRs)")
    validate_expr(node, allow_unknowns=allow_unknowns)
    const_of = _leaf_checks(constants, where)
    get = jet_getter("signal", where)
    get_var = jet_getter("unknown", where)

    def var(name: str, d: int):
        leaf = get_var(name, d)
        return lambda jets: {None: leaf(jets, None)}

    def num(f: Fraction):
        value = float(f)
        return lambda jets: {None: value}

    def sig(name: str, d: int):
        leaf = get(name, d)
        return lambda jets: {None: leaf(jets, None)}

    def const(name: str):
        leaf = const_of(name)
        return lambda jets: {None: leaf(None, None)}

    def par(name: str):
        return lambda jets: {name: 1.0}

    def add(args):
        def f(jets):
            out: dict = {}
            for a in args:
                for k, v in a(jets).items():
                    out[k] = out[k] + v if k in out else v
            return out
        return f

    def _times(x: dict, y: dict) -> dict:
        out: dict = {}
        for kx, vx in x.items():
            for ky, vy in y.items():
                if kx is not None and ky is not None:   # impossible for an affine expression
                    raise FormatError("product of two parameters", where=where, fix="report this as a bug")
                k = kx if kx is not None else ky
                v = vx * vy
                out[k] = out[k] + v if k in out else v
        return out

    def mul(args):
        def f(jets):
            out = args[0](jets)
            for a in args[1:]:
                out = _times(out, a(jets))
            return out
        return f

    def pow_(base, n: int):
        def f(jets):
            b = base(jets)
            out = b
            for _ in range(n - 1):
                out = _times(out, b)
            return out
        return f

    return fold(node, num=num, sig=sig, par=par, const=const, add=add, mul=mul, pow=pow_,
                var=var if allow_unknowns else None)


def term_scale_fn(node: Node, constants: Mapping[str, float], *, where: str = "expr") -> Callable[[Jets, Params], torch.Tensor]:
    """``f(jets, params) -> RMS over the batch of the sum of squared top-level terms``.

    A data-derived size of a relation, in its own units: used to normalise each
    ARR so that no relation dominates the loss by its units.
    """
    terms = node["args"] if node.get("op") == "add" else [node]
    compiled = [compile_expr(t, constants, allow_unknowns=True, where=where) for t in terms]

    def f(jets, params):
        total = 0.0
        for c in compiled:
            v = c(jets, params)
            total = total + (v * v if torch.is_tensor(v) else torch.as_tensor(v * v))
        return torch.sqrt(torch.mean(torch.as_tensor(total)))
    return f
