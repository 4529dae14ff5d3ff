"""Normalised relations and the reduced parameter solve: no fit can slide to a trivial zero.

An ARR is unique only up to a factor, and so is its least-squares fit: when
every term of a relation carries a parameter (FitzHugh–Nagumo's
``3c y'' + 3c² y² y' + 3b y' - ... - 3ac``), the parameters that zero every
coefficient (``b = c = 0``) zero the residual too, and a least-squares fit
slides there as soon as the derivatives carry a little error. We fix the
factor: each relation is divided by the coefficient of one of its signal
monomials, the *normaliser* ``θ(p)``, so that this monomial's coefficient is 1:

.. math:: \\tilde r(p) = r(p) / \\theta(p), \\qquad
          \\tilde r = m^* + \\sum_{m \\ne m^*} \\frac{\\theta_m(p)}{\\theta(p)}\\, m

and the trivial point is no longer a zero (``θ → 0`` makes ``r̃`` blow up).
The normaliser is chosen from the relation's expansion in the monomial basis
(:mod:`.polynomial`): a parameter-free coefficient when there is one (the
relation is then unchanged up to a constant), else a coefficient that is one
parameter monomial (``3c`` above), else the shortest coefficient polynomial;
among equals, the monomial of the highest derivative order (the relation's
leader, as in Ritt's ranking), then the first in sorted order. That choice
knows no data, and a coefficient fixed to 1 holds off the trivial point only if
its term is not small *on the data*: where the parameter-free terms are tiny
(three_tank_torricelli's relation, whose free terms carry the slow input's
``u1''``, are 10^-4 of its largest term), scaling every parameter down still
sends the residual towards zero. So a relation whose start on the warm-up
surrogate has *collapsed* (its residual as large as its parameter-free part:
:meth:`rpinn.learning.loss.ArrLoss.rechoose_collapsed`) gets a normaliser
chosen on the data (:meth:`Normaliser.choose_on`): the coefficient of the
relation's largest term at the guesses among those whose coefficient is one
monomial (a constant or a parameter product: non-zero wherever the parameters
are, so no barrier inside the parameter space), ties by the rank above.

The *reduced solve* finds the parameters that minimise the normalised
``MSE_r`` for a fixed network (the warm-up surrogate): with the forms ``F`` of
the monomial basis (``r_i = Σ_π π(p) F_iπ``) and the weighted Gram matrices
``H_i = F_i W F_iᵀ``, ``|r̃_i|² = π(p)ᵀ H_i π(p) / θ_i(p)²`` costs nothing to
evaluate, and :func:`scipy.optimize.least_squares` minimises it over ``p``
within the bounds from a few starts. For relations affine in ``p`` with
parameter-free normalisers this is ordinary variable projection; otherwise
it gives the joint stage a data-driven start instead of the guess.

References
----------
Golub, G. H., Pereyra, V. (1973). The differentiation of pseudo-inverses and nonlinear
least squares problems whose variables separate. SIAM J. Numer. Anal. 10(2), 413-432.
Ljung, L. (1999). System Identification, 2nd ed., Sec. 7.3 (equation-error methods and
their normalisation).
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import torch

from rpinn.elimination.arr import Node, jet_text

from .polynomial import expand

Mono = tuple


def _order(m: Mono) -> tuple:
    """Ranking key of a signal monomial: highest derivative order first, then total degree."""
    top = max((leaf[1] for leaf, _ in m), default=-1)
    return (-top, -sum(e for _, e in m))


def _mono_text(m: Mono) -> str:
    if not m:
        return "1"
    return "*".join(jet_text(leaf[0], leaf[1]) + (f"**{e}" if e > 1 else "") for leaf, e in m)


def _coef_text(poly: dict) -> str:
    out = []
    for pm, c in sorted(poly.items()):
        mono = "*".join(n + (f"**{e}" if e > 1 else "") for n, e in pm)
        out.append(f"{c:g}" + (f"*{mono}" if mono else ""))
    return " + ".join(out) or "0"


def _rank(item) -> tuple:
    """Data-free preference of a normaliser ``(monomial, coefficient)``: a parameter-free coefficient,
    then one parameter monomial, then the shortest polynomial; then the highest derivative order."""
    m, p = item
    free = len(p) == 1 and next(iter(p)) == ()
    return (0 if free else 1 if len(p) == 1 else 2, len(p), _order(m), m)


class Normaliser:
    """The coefficient ``θ(p)`` one relation is divided by (see the module docstring).

    Attributes
    ----------
    coef : dict
        ``{parameter monomial: float}``, the normalising coefficient polynomial.
    monomial : tuple
        The signal monomial whose coefficient it is.
    trivial : bool
        True when ``θ`` is a nonzero constant (the relation keeps its form).
    text : str
        E.g. ``"coefficient of y'' (3*c)"``.
    """

    def __init__(self, expr: Node, constants: Mapping[str, float], *, where: str = "expr"):
        by_mono: dict = {}
        for (pm, m), c in expand(expr, constants, where=where).items():
            coef = by_mono.setdefault(m, {})
            coef[pm] = coef.get(pm, 0.0) + c
        by_mono = {m: {pm: c for pm, c in p.items() if c != 0.0} for m, p in by_mono.items()}
        #: ``{signal monomial: {parameter monomial: float}}``, the relation's expansion
        self.expansion = {m: p for m, p in by_mono.items() if p}
        if not self.expansion:
            self._set((), {(): 1.0})
        else:
            self._set(*min(self.expansion.items(), key=_rank))

    def _set(self, monomial, coef) -> None:
        self.monomial, self.coef = monomial, coef
        self.trivial = set(self.coef) == {()}
        self.parameters = sorted({n for pm in self.coef for n, _ in pm})
        self.text = f"coefficient of {_mono_text(self.monomial)} ({_coef_text(self.coef)})"

    def term_sizes(self, jets, params: Mapping[str, float]) -> dict:
        """RMS over the batch of every term ``θ_m(p)·m(jets)`` of the relation, ``{monomial: float}``."""
        values: dict = {}

        def mono(m):
            if m not in values:
                v = torch.ones(())
                for (name, d), e in m:
                    series = jets[name][d]
                    v = v * (series ** e if e > 1 else series)
                values[m] = v
            return values[m]
        with torch.no_grad():
            out = {}
            for m, coef in self.expansion.items():
                c = sum(v * math.prod(float(params[n]) ** e for n, e in pm) for pm, v in coef.items())
                out[m] = float(torch.sqrt(torch.mean((c * mono(m)) ** 2))) if m else abs(c)
        return out

    def choose_on(self, jets, params: Mapping[str, float]) -> bool:
        """Re-choose ``θ`` on data: the coefficient of the relation's *largest* term on ``jets`` at
        ``params`` among those whose coefficient is one monomial (a constant or a parameter product,
        non-zero wherever the parameters are), ties by the data-free rank. A normaliser whose term is
        small on the data does not hold off the trivial point: on three_tank_torricelli the
        parameter-free terms (in ``u1''``) are 10^-4 of the largest and every parameter scaled by 1/10
        lowered the relation's mean square by 10^10. Returns whether ``θ`` changed."""
        single = {m: p for m, p in self.expansion.items() if len(p) == 1}
        if not single:
            return False
        size = self.term_sizes(jets, params)
        best = min(single.items(), key=lambda item: (-size[item[0]], _rank(item)))
        if best[0] == self.monomial or not math.isfinite(size[best[0]]) or size[best[0]] <= 0.0:
            return False
        self._set(*best)
        return True

    def value(self, params: Mapping[str, torch.Tensor | float]):
        """``θ(p)`` for tensors or floats."""
        total = 0.0
        for pm, c in self.coef.items():
            term = c
            for n, e in pm:
                term = term * (params[n] ** e if e > 1 else params[n])
            total = total + term
        return total


def reduced_solve(poly, normalisers: list[Normaliser], scales: list[float], F: torch.Tensor,
                  weights: torch.Tensor, start: Mapping[str, float], bounds: Mapping[str, tuple],
                  used: list[str], *, factors=(1.0, 0.5, 2.0), jumps=None) -> dict[str, float] | None:
    """Parameters minimising the normalised ``MSE_r`` on fixed forms ``F`` (see the module docstring).

    Parameters
    ----------
    poly : :class:`~rpinn.learning.polynomial.Polynomials` of the relations
    normalisers, scales : per relation
    F : the forms ``poly.forms(jets)`` on the collocation points
    weights : collocation weights (same batch shape as ``F[0]``)
    start : parameter values to start from (the guesses); each start is scaled by ``factors``
    bounds : ``{name: (lo, hi)}``
    used : the parameters the relations involve (the others keep their start values)
    jumps : optional ``(forms, weights)`` of the jump conditions (:mod:`.jump_conditions`), whose
        Gram matrices add to the relations'

    Returns
    -------
    dict or None
        ``{name: value}`` for every parameter of ``start``; ``None`` when the forms are not finite.
    """
    if not used:
        return dict(start)
    from scipy.optimize import least_squares     # here: importing rpinn.learning stays free of scipy.optimize
    with torch.no_grad():
        Fw = F.detach().reshape(F.shape[0], -1).double()
        w = weights.detach().reshape(-1).double()
        if jumps is not None:
            Fw = torch.cat([Fw, jumps[0].detach().reshape(F.shape[0], -1).double()], dim=1)
            w = torch.cat([w, jumps[1].detach().reshape(-1).double()])
        if not bool(torch.isfinite(Fw).all()):
            return None
        blocks = []
        for i in range(poly.n):
            rows = [k for k, (j, _) in enumerate(poly.rows) if j == i]
            Fi = Fw[rows]
            H = (Fi * w) @ Fi.T
            ev, V = torch.linalg.eigh(H)
            ev = ev.clamp_min(0.0)
            L = (V * torch.sqrt(ev)).T.numpy()                    # H = Lᵀ L
            blocks.append((L, [poly.rows[k][1] for k in rows]))
    index = {n: j for j, n in enumerate(used)}
    lo = np.array([bounds[n][0] for n in used], dtype=float)
    hi = np.array([bounds[n][1] for n in used], dtype=float)
    typical = np.array([abs(start[n]) or 1.0 for n in used], dtype=float)

    def residual(x):
        p = {**start, **{n: x[index[n]] for n in used}}
        out = []
        for (L, pms), norm, s in zip(blocks, normalisers, scales):
            pi = np.array([math.prod(p[n] ** e for n, e in pm) for pm in pms])
            theta = norm.value(p)
            if not np.isfinite(theta) or abs(theta) < 1e-300:
                out.append(np.full(L.shape[0], 1e150))
                continue
            out.append(L @ pi / (theta * s))
        r = np.concatenate(out)
        return np.where(np.isfinite(r), r, 1e150)

    best = None
    for f in factors:
        x0 = np.array([start[n] * f for n in used], dtype=float)
        x0 = np.where(x0 == 0.0, 1e-3 * typical, x0)
        span = np.where(np.isfinite(hi - lo), hi - lo, typical)
        x0 = np.clip(x0, lo + 1e-9 * span, hi - 1e-9 * span)
        try:
            sol = least_squares(residual, x0, bounds=(lo, hi), x_scale=typical, method="trf",
                                xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200 * (len(used) + 1))
        except (ValueError, FloatingPointError):
            continue
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:
        return None
    return {**start, **{n: float(best.x[index[n]]) for n in used}}
