"""ARRs in a monomial basis: every relation of a loss evaluated by one matrix product.

An ARR of the bundle is a polynomial in the signal jets (and, in the model
section, the unknowns) whose coefficients are polynomials in the parameters.
Expanded once, every relation ``i`` reads

.. math:: r_i = \\sum_{\\pi} \\pi(p)\\, F_{i\\pi}, \\qquad F_{i\\pi} = \\sum_m C_{(i,\\pi), m}\\, m(\\text{jets})

with ``pi`` running over the parameter monomials of relation ``i`` (``1`` and
``p_j`` for an affine relation) and ``m`` over the signal monomials. All the
relations of a loss share one table of monomials, each built from another by
one multiplication (``m = parent * leaf``), done a whole degree at a time (one
gather of the parents, one of the leaves, one product), so a call costs a few
tensor operations per degree plus one matrix product ``C @ M`` -- instead of a tree of
small tensor operations per relation, evaluated twice per step (once for the
variable-projection solve, once for the loss) as the closure compiler
(:mod:`.compiler`) does. The closures stay the reference (and the fallback
when an expansion would exceed :data:`MAX_TERMS` terms or :data:`MAX_WORK` products).

``num`` and ``const`` leaves are folded into the float coefficients.
"""
from __future__ import annotations

from fractions import Fraction
from typing import Mapping

import torch

from rpinn.elimination.arr import Node, fold
from rpinn.elimination.arr import FormatError

from .compiler import jet_getter, validate_at

MAX_TERMS = 20000
"""Most terms an expanded relation may have; beyond it :class:`TooLarge` is raised (callers fall back)."""

MAX_WORK = 2_000_000
"""Most term-by-term products one expansion may take (a few seconds of Python); beyond, :class:`TooLarge`."""

Mono = tuple          # sorted ((leaf, exponent), ...); a leaf is (name, d) or a parameter name
Poly = dict           # {(parameter monomial, signal monomial): float}


class TooLarge(Exception):
    """The expansion of a relation exceeds :data:`MAX_TERMS` terms."""


def _mono_mul(a: Mono, b: Mono) -> Mono:
    if not a:
        return b
    if not b:
        return a
    d = dict(a)
    for k, e in b:
        d[k] = d.get(k, 0) + e
    return tuple(sorted(d.items()))


def _poly_mul(x: Poly, y: Poly, limit: int, work: list) -> Poly:
    work[0] -= len(x) * len(y)
    if work[0] < 0:
        raise TooLarge
    out: Poly = {}
    for (px, mx), cx in x.items():
        for (py, my), cy in y.items():
            k = (_mono_mul(px, py), _mono_mul(mx, my))
            out[k] = out.get(k, 0.0) + cx * cy
        if len(out) > limit:
            raise TooLarge
    return {k: v for k, v in out.items() if v != 0.0}


def expand(node: Node, constants: Mapping[str, float], *, limit: int | None = None, where: str = "expr") -> Poly:
    """The expression as ``{(parameter monomial, signal monomial): coefficient}``.

    Raises
    ------
    FormatError
        On a constant without a value.
    TooLarge
        When an intermediate or the final expansion exceeds ``limit`` terms (default :data:`MAX_TERMS`),
        or the products of terms exceed :data:`MAX_WORK`.
    """
    limit = MAX_TERMS if limit is None else limit
    work = [MAX_WORK]
    def const(name: str) -> Poly:
        if name not in constants:
            raise FormatError(f"constant {name!r} has no value", where=where,
                              fix="add its value to the bundle's constants")
        return {((), ()): float(constants[name])}

    def leaf(name: str, d: int) -> Poly:
        return {((), (((name, d), 1),)): 1.0}

    def add(args) -> Poly:
        out: Poly = {}
        for a in args:
            for k, v in a.items():
                out[k] = out.get(k, 0.0) + v
        if len(out) > limit:
            raise TooLarge
        return {k: v for k, v in out.items() if v != 0.0}

    def mul(args) -> Poly:
        out = args[0]
        for a in args[1:]:
            out = _poly_mul(out, a, limit, work)
        return out

    def pow_(base: Poly, n: int) -> Poly:
        out: Poly = {((), ()): 1.0}
        for _ in range(n):
            out = _poly_mul(out, base, limit, work)
        return out

    return fold(node, num=lambda f: {((), ()): float(Fraction(f))}, sig=leaf, var=leaf,
                par=lambda name: {(((name, 1),), ()): 1.0}, const=const, add=add, mul=mul, pow=pow_)


class Polynomials:
    """Several relations over one shared table of signal monomials.

    Parameters
    ----------
    exprs : AST expressions (one per relation)
    constants : values of the ``const`` leaves
    allow_unknowns : accept ``var`` leaves (the model section)
    wheres : location of each relation, named in errors (e.g. ``"arrs.ARR1"``)

    Raises
    ------
    FormatError
        As :func:`~rpinn.learning.compiler.compile_expr` does.
    TooLarge
        When a relation's expansion exceeds :data:`MAX_TERMS` terms.
    """

    def __init__(self, exprs: list[Node], constants: Mapping[str, float], *, allow_unknowns: bool = False,
                 wheres: list[str] | None = None, limit: int | None = None):
        wheres = wheres or [f"expr{i}" for i in range(len(exprs))]
        polys = []
        for e, w in zip(exprs, wheres):
            validate_at(e, allow_unknowns, w)
            polys.append(expand(e, constants, limit=limit, where=w))
        # rows: (relation, parameter monomial); columns: signal monomials, closed under "drop one factor"
        self.rows = [(i, pm) for i, p in enumerate(polys) for pm in sorted({pm for pm, _ in p})]
        row_of = {r: k for k, r in enumerate(self.rows)}
        monos = {m for p in polys for _, m in p}
        stack = list(monos)
        while stack:
            m = stack.pop()
            parent = self._parent(m)
            if m and parent not in monos:
                monos.add(parent)
                stack.append(parent)
        self.monos = sorted(monos, key=lambda m: (sum(e for _, e in m), m))
        col_of = {m: k for k, m in enumerate(self.monos)}
        self.coef = [[0.0] * len(self.monos) for _ in self.rows]
        for i, p in enumerate(polys):
            for (pm, m), c in p.items():
                self.coef[row_of[(i, pm)]][col_of[m]] += c
        self.leaves = sorted({leaf for m in self.monos for leaf, _ in m})
        where_of = {}
        for p, w in zip(polys, wheres):
            for _, m in p:
                for leaf, _ in m:
                    where_of.setdefault(leaf, w)
        self._get = {leaf: jet_getter("signal", where_of.get(leaf, wheres[0] if wheres else "expr"))(*leaf)
                     for leaf in self.leaves}
        self.n = len(exprs)
        self._c = {}
        # the table by degree: level d's monomials are level (d-1)'s rows times one leaf each
        leaf_of = {leaf: k for k, leaf in enumerate(self.leaves)}
        pos = {}                                       # monomial -> (degree, index within its level)
        self._levels = []                              # [(parent indices, leaf indices)] for d = 1, 2, ...
        for m in self.monos:
            d = sum(e for _, e in m)
            if d == 0:
                pos[m] = (0, 0)
                continue
            while len(self._levels) < d:
                self._levels.append(([], []))
            parents, leaves = self._levels[d - 1]
            pos[m] = (d, len(parents))
            parents.append(pos[self._parent(m)][1])
            leaves.append(leaf_of[m[-1][0]])
        self._has_one = bool(self.monos) and not self.monos[0]
        self._idx = {}

    @staticmethod
    def _parent(m: Mono) -> Mono:
        """``m`` with one factor of its last leaf removed (``m = parent * leaf``)."""
        if not m:
            return m
        *head, (leaf, e) = m
        return tuple(head) + (((leaf, e - 1),) if e > 1 else ())

    def _indices(self, device) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """Per degree the parent and leaf index tensors on ``device`` (cached)."""
        if device not in self._idx:
            self._idx[device] = [(torch.tensor(p, dtype=torch.long, device=device),
                                  torch.tensor(l, dtype=torch.long, device=device)) for p, l in self._levels]
        return self._idx[device]

    def matrix(self, like: torch.Tensor) -> torch.Tensor:
        """The coefficient matrix ``C`` (rows x monomials) in the dtype and device of ``like`` (cached)."""
        key = (like.dtype, like.device)
        if key not in self._c:
            self._c[key] = torch.tensor(self.coef, dtype=like.dtype, device=like.device)
        return self._c[key]

    def forms(self, jets) -> torch.Tensor:
        """``F`` of shape ``(len(rows), *batch)``: the coefficient of every parameter monomial of every relation."""
        vals = {leaf: self._get[leaf](jets, None) for leaf in self.leaves}
        ref = next(iter(vals.values())) if vals else next(iter(jets.values()))[0]
        shape = torch.broadcast_shapes(*(v.shape for v in vals.values())) if vals else ref.shape
        if not self.monos:                             # every relation is identically zero
            return torch.zeros((len(self.rows), *shape), dtype=ref.dtype, device=ref.device)
        N = 1
        for n in shape:
            N *= n
        V = (torch.stack([vals[leaf].expand(shape) for leaf in self.leaves]).reshape(len(self.leaves), -1)
             if self.leaves else None)
        level = torch.ones((1, N), dtype=ref.dtype, device=ref.device)
        out = [level] if self._has_one else []
        for parents, leaves in self._indices(ref.device):
            level = level.index_select(0, parents) * V.index_select(0, leaves)
            out.append(level)
        M = torch.cat(out) if len(out) > 1 else out[0]
        return (self.matrix(ref) @ M).reshape(len(self.rows), *shape)

    def residuals(self, F: torch.Tensor, params: Mapping[str, torch.Tensor]) -> list[torch.Tensor]:
        """Every relation's value from its forms and the parameter values."""
        out = [None] * self.n
        for k, (i, pm) in enumerate(self.rows):
            term = F[k]
            for name, e in pm:
                try:
                    v = params[name]
                except KeyError:
                    raise FormatError(f"parameter {name!r} has no value", where=f"relation {i}",
                                      fix="list it in the bundle's parameters") from None
                term = term * (v ** e if e > 1 else v)
            out[i] = term if out[i] is None else out[i] + term
        zero = torch.zeros(F.shape[1:], dtype=F.dtype, device=F.device)
        return [r if r is not None else zero for r in out]

    def affine(self, F: torch.Tensor) -> list[dict]:
        """Per relation ``{None: c, name: A_name}`` (``expr = c + sum A p``); needs degree <= 1 in the parameters."""
        out = [dict() for _ in range(self.n)]
        for k, (i, pm) in enumerate(self.rows):
            if len(pm) > 1 or (pm and pm[0][1] > 1):
                raise FormatError("relation is not affine in the parameters", where=f"relation {i}",
                                  fix="use the gradient path (no variable projection)")
            out[i][pm[0][0] if pm else None] = F[k]
        return out
