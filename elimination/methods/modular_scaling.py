"""Scaling symmetries of a problem: parameters whose exponents in the relation follow from the others.

A *scaling* multiplies every signal ``s`` by ``λ^(w_s)``, time by ``λ^(-τ)`` (so
the jet ``s^(k)`` by ``λ^(w_s + kτ)``) and every parameter ``θ`` by
``λ^(w_θ)``; it is a symmetry of the problem when every equation's residual is
weighted-homogeneous (all its monomials have one weight; known constants and
numbers weigh 0). The weights form the rational null space of a small integer
matrix (one row per pair of monomials of an equation). A time rescaling, for
instance, is a symmetry of every autonomous model whose rate constants all
have the unit 1/time (SIWR: ``μ, β_I, β_W, α, γ, ξ``).

Under a symmetry the relation is mapped to a relation of the same problem,
so (being unique up to a factor) each of its terms has one weight, and the
normalised coefficients ``g_m`` of :mod:`.interpolation` satisfy, for every
term ``θ^α`` of ``g_m`` and every independent symmetry ``v``:
``Σ_θ w_v(θ) α_θ = w_v(m0) − w_v(m) + E_v`` with a constant ``E_v``. With
``r`` independent symmetries, ``r`` parameters whose weight matrix is
invertible (:func:`fixed_parameters`) can be set to 1 at every interpolation
point and their exponents solved from the others afterwards
(:func:`restore`): ``r`` fewer variables to interpolate. A wrong
reconstruction cannot pass the interpolation's exact check.

References
----------
.. [1] E. Hubert, G. Labahn, "Scaling invariants and symmetry reduction of
   dynamical systems", Found. Comput. Math. 13 (2013) 479–516 (scalings as
   the integer kernel of the exponent matrix).
"""
from __future__ import annotations

from fractions import Fraction
from math import lcm

import sympy as sp

from ..jets import split
from .base import EliminationProblem

__all__ = ["Scalings", "scalings"]


class Scalings:
    """The parameter part of a problem's scaling symmetries (a basis), and what it fixes.

    Attributes
    ----------
    params : list of str
        The problem's parameters.
    fixed : list of int
        Indices (into ``params``) of the parameters set to 1 during interpolation.
    """

    def __init__(self, params: list[str], basis: list[dict[str, Fraction]], signals: list[str], prefer=None):
        self.params, self.basis, self.signals = list(params), basis, signals
        self.fixed = sorted(self._choose(prefer or params))

    def _choose(self, prefer) -> list[int]:
        """Greedy: parameters (in the order ``prefer``) whose weight columns stay independent."""
        chosen: list[int] = []
        for j in [self.params.index(q) for q in prefer]:
            cols = chosen + [j]
            M = sp.Matrix([[v[self.params[c]] for c in cols] for v in self.basis])
            if M.rank() == len(cols):
                chosen.append(j)
            if len(chosen) == len(self.basis):
                break
        return chosen

    def jet_weight(self, v: dict, sym: sp.Symbol) -> Fraction:
        name, k = split(sym)
        if name not in self.signals:  # a known constant in the relation
            return Fraction(0)
        return v[name] + k * v["time"]

    def restore(self, poly: dict[int, dict[tuple[int, ...], int]], support, base, m0: int):
        """Put the exponents of the fixed parameters into ``poly`` (keys: exponents of the free ones).

        Returns the polynomial with exponents over all parameters, or a string saying why the
        weights do not give integer exponents.
        """
        free = [i for i in range(len(self.params)) if i not in self.fixed]
        rows = self._rows()
        A = sp.Matrix([[sp.Rational(v[self.params[j]].numerator, v[self.params[j]].denominator) for j in self.fixed]
                       for v in rows])
        Ainv = [[Fraction(int(sp.fraction(x)[0]), int(sp.fraction(x)[1])) for x in row] for row in A.inv().tolist()]
        wfree = [[v[self.params[i]] for i in free] for v in rows]

        def wt(v, m):
            return sum((k * self.jet_weight(v, s) for s, k in zip(base, support[m]) if k), Fraction(0))

        w0 = [wt(v, m0) for v in rows]
        # beta = Ainv (w0 - w(m) - wfree alpha) is affine in alpha: beta = b_m - G alpha; all of it times a
        # common denominator L, so the 10^5 terms of a large relation cost integer operations only
        nr, nf = len(rows), len(self.fixed)
        G = [[sum((Ainv[j][r] * wfree[r][i] for r in range(nr)), Fraction(0)) for i in range(len(free))]
             for j in range(nf)]
        bm = {}
        for m in poly:
            wm = [wt(v, m) for v in rows]
            bm[m] = [sum((Ainv[j][r] * (w0[r] - wm[r]) for r in range(nr)), Fraction(0)) for j in range(nf)]
        L = lcm(1, *[x.denominator for row in G for x in row], *[x.denominator for b in bm.values() for x in b])
        Gi = [[int(x * L) for x in row] for row in G]
        raw: dict[int, dict[tuple[int, ...], tuple]] = {}
        for m, terms in poly.items():
            b = [int(x * L) for x in bm[m]]
            for alpha, c in terms.items():
                raw.setdefault(m, {})[alpha] = ([b[j] - sum(g * a for g, a in zip(Gi[j], alpha)) for j in range(nf)], c)
        if not raw:
            return poly
        lows = [min(b[j] for d in raw.values() for b, _c in d.values()) for j in range(nf)]
        out: dict[int, dict[tuple[int, ...], int]] = {}
        for m, d in raw.items():
            for alpha, (beta, c) in d.items():
                full = [0] * len(self.params)
                for i, a in zip(free, alpha):
                    full[i] = a
                for j, (b, lo) in enumerate(zip(beta, lows)):
                    e, r = divmod(b - lo, L)
                    if r:
                        return (f"the scaling symmetry gives the exponent {Fraction(b - lo, L)} of "
                                f"{self.params[self.fixed[j]]}, not an integer")
                    full[self.fixed[j]] = e
                key = tuple(full)
                out.setdefault(m, {})[key] = out.get(m, {}).get(key, 0) + c
        return out

    def _rows(self) -> list[dict]:
        """``len(fixed)`` basis vectors whose parameter weights on the fixed parameters are independent."""
        rows: list[dict] = []
        for v in self.basis:
            M = sp.Matrix([[u[self.params[j]] for j in self.fixed] for u in rows + [v]])
            if M.rank() == len(rows) + 1:
                rows.append(v)
            if len(rows) == len(self.fixed):
                break
        return rows


def scalings(problem: EliminationProblem, params: list[str], prefer=None) -> Scalings:
    """The scaling symmetries of the problem's equations (module docstring), parameter part."""
    model = problem.model
    consts = model.constant_values()
    signals = sorted(set(model.states) | set(model.algebraic) | set(model.inputs) | set(model.outputs))
    unknowns = signals + ["time"] + list(params)
    col = {u: i for i, u in enumerate(unknowns)}
    rows = []
    for name in problem.equations:
        expr = sp.expand(model.equation(name).residual.subs(consts))
        mono_rows = []
        for term in sp.Add.make_args(expr):
            row = [0] * len(unknowns)
            for s, k in term.as_powers_dict().items():
                if not s.is_Symbol or s.name in model.constants:  # known constants weigh 0
                    continue
                if s.name in params:
                    row[col[s.name]] += int(k)
                else:
                    sig, order = split(s)
                    row[col[sig]] += int(k)
                    row[col["time"]] += int(k) * order
            mono_rows.append(row)
        for r in mono_rows[1:]:
            rows.append([a - b for a, b in zip(r, mono_rows[0])])
    M = sp.Matrix(rows) if rows else sp.zeros(1, len(unknowns))
    basis = []
    for vec in M.nullspace():
        if any(vec[col[q]] != 0 for q in params):
            basis.append({u: Fraction(int(sp.fraction(vec[i])[0]), int(sp.fraction(vec[i])[1]))
                          for u, i in col.items()})
    # keep an independent set of parameter parts
    out: list[dict] = []
    for v in basis:
        M2 = sp.Matrix([[u[q] for q in params] for u in out + [v]])
        if M2.rank() == len(out) + 1:
            out.append(v)
    return Scalings(params, out, signals, prefer)
