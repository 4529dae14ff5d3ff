"""The R-PINN loss ``w_y * MSE_y + w_r * MSE_r`` (seed paper, eqs. 13-15), and variable projection.

``MSE_y`` compares the surrogate with the measured signals in standardised
units. ``MSE_r`` is, by default, the *sum of squares* of the ARRs, each divided
by a data-derived scale (the RMS size of its terms on the warm-up fit), so no
relation dominates by its units and no relation can cancel another: the paper's
*square of the sum* ``||ARR1 + ARR2||^2`` is zero whenever ``ARR1 = -ARR2``, so
it constrains one combination only (offered as ``residual="square_of_sum"``).

Variable projection: when every selected ARR is affine in the parameters,
``r_k = c_k + sum_j A_kj p_j``, the parameters minimising ``MSE_r`` for the
current network solve a small weighted linear least-squares problem. We solve
it (columns scaled by the guesses, float64) at every step and use the solution
as a constant in the loss: by the envelope theorem (Golub & Pereyra, *SIAM J.
Numer. Anal.* 10, 1973; Kaufman's simplification) the gradient with respect to
the network is then the gradient of the reduced problem. Solutions outside the
bounds are clipped onto them.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from rpinn.elimination.arr import Arr, signal_orders

from .compiler import compile_affine, compile_expr, parameter_degree, term_scale_fn
from .normalise import Normaliser, reduced_solve
from .polynomial import Polynomials, TooLarge


#: a relation whose residual RMS exceeds this fraction of its parameter-free part's has collapsed
#: (:meth:`ArrLoss.rechoose_collapsed`): a consistent fit leaves a residual far below that part
COLLAPSED = 0.5


class ArrLoss:
    """Compiled residuals of the selected ARRs, their scales, and the parameter solve.

    Parameters
    ----------
    arrs : selected :class:`~rpinn.elimination.arr.Arr`
    constants : bundle constants
    parameters : bundle parameter entries ``{name, guess, bounds, ...}``
    residual : ``"sum_of_squares"`` or ``"square_of_sum"``
    """

    def __init__(self, arrs: list[Arr], constants: dict, parameters: list[dict], *, residual: str,
                 allow_unknowns: bool = False):
        self.arrs = arrs
        self.residual = residual
        self.fns = [compile_expr(a.expr, constants, allow_unknowns=allow_unknowns, where=f"arrs.{a.name}")
                    for a in arrs]
        self.scale_fns = [term_scale_fn(a.expr, constants, where=f"arrs.{a.name}") for a in arrs]
        self.normalisers = []
        for a in arrs:
            try:
                self.normalisers.append(Normaliser(a.expr, constants, where=f"arrs.{a.name}"))
            except TooLarge:
                self.normalisers.append(None)             # too large to expand: the relation as it is
        #: some relation is divided by a parameter-dependent coefficient (no trivial zero)
        self.normalised = any(n is not None and not n.trivial for n in self.normalisers)
        self.affine = all(parameter_degree(a.expr) <= 1 for a in arrs) and not self.normalised
        self.affine_fns = [compile_affine(a.expr, constants, allow_unknowns=allow_unknowns,
                                          where=f"arrs.{a.name}") for a in arrs] \
            if self.affine else None
        try:    # the monomial basis: one matrix product per evaluation (the closures are the fallback)
            self.poly = Polynomials([a.expr for a in arrs], constants, allow_unknowns=allow_unknowns,
                                    wheres=[f"arrs.{a.name}" for a in arrs])
        except TooLarge:
            self.poly = None
        self.names = [p["name"] for p in parameters]
        self.guess = {p["name"]: float(p["guess"]) if p.get("guess") is not None else 1.0 for p in parameters}
        self.bounds = {}
        for p in parameters:
            lo, hi = (list(p.get("bounds") or [None, None]) + [None, None])[:2]
            self.bounds[p["name"]] = (-math.inf if lo is None else float(lo), math.inf if hi is None else float(hi))
        self.used = sorted(set().union(*(a.parameters or [] for a in arrs)) & set(self.names))
        self.scales = [1.0] * len(arrs)
        #: relations whose normaliser was re-chosen on data (:meth:`rechoose_collapsed`)
        self.rechosen: list[str] = []
        orders: dict[str, int] = {}
        for a in arrs:
            for k, v in signal_orders(a.expr).items():
                orders[k] = max(orders.get(k, 0), v)
        self.orders = orders

    @property
    def max_order(self) -> int:
        return max(self.orders.values(), default=0)

    def _theta(self, i: int, params):
        """The normaliser of relation ``i`` at ``params`` (1 when it is trivial or absent)."""
        n = self.normalisers[i]
        return 1.0 if n is None or n.trivial else n.value(params)

    def rechoose_collapsed(self, jets, params) -> list[str]:
        """Re-choose the normaliser of every relation that has *collapsed* at ``params``.

        A relation divided by a parameter-free coefficient (the data-free choice) has collapsed when
        its residual on ``jets`` is as large as its parameter-free part (RMS over the batch, ratio
        above :data:`COLLAPSED`): the parameters explain nothing of the part that was to hold off
        the trivial point, because that part is small on the data (below what the jets' errors make
        of the other terms). Such a relation is divided by the coefficient of its largest
        one-monomial term instead (:meth:`Normaliser.choose_on`, at the guesses). Updates
        :attr:`normalised` and :attr:`affine`; returns the names of the relations whose normaliser
        changed."""
        if self.poly is None:
            return []
        with torch.no_grad():
            p = {n: torch.as_tensor(float(v)) for n, v in params.items()}
            F = self.poly.forms(jets)
            raw = self.poly.residuals(F, p)
            free = self.poly.residuals(F, {n: torch.zeros(()) for n in params})
        changed = []
        for a, n, r, r0 in zip(self.arrs, self.normalisers, raw, free):
            if n is None or not n.trivial:
                continue
            rms, rms0 = (float(torch.sqrt(torch.mean(v ** 2))) for v in (r, r0))
            if rms > COLLAPSED * rms0 and n.choose_on(jets, self.guess):
                changed.append(a.name)
        self.normalised = any(n is not None and not n.trivial for n in self.normalisers)
        self.affine = self.affine and not self.normalised
        self.rechosen += changed
        return changed

    def set_scales(self, jets, params) -> None:
        """Data-derived scale of every ARR (floored to avoid division by zero)."""
        with torch.no_grad():
            s = [float(f(jets, params) / abs(float(self._theta(i, params))))
                 for i, f in enumerate(self.scale_fns)]
        self.scales = [v if math.isfinite(v) and v > 0 else 1.0 for v in s]

    def set_residual_scales(self, jets, params, target: float = 1.0) -> None:
        """Rescale every ARR so that its mean square on the given jets is ``target / len(arrs)``."""
        with torch.no_grad():
            rms = [float(torch.sqrt(torch.mean((f(jets, params) / self._theta(i, params)) ** 2)))
                   for i, f in enumerate(self.fns)]
        k = math.sqrt(max(target, 1e-300) / len(self.fns))
        self.scales = [r / k if math.isfinite(r) and r > 0 else s for r, s in zip(rms, self.scales)]

    def forms(self, jets):
        """The relations' coefficient forms on these jets (monomial basis), to share between
        :meth:`solve` and :meth:`loss` within one step; ``None`` without a basis."""
        return self.poly.forms(jets) if self.poly is not None else None

    def residuals(self, jets, params, forms=None) -> list[torch.Tensor]:
        """Scaled residual of every ARR, same shape as the jets' batch."""
        if self.poly is not None:
            F = forms if forms is not None else self.poly.forms(jets)
            raw = self.poly.residuals(F, params)
        else:
            raw = [f(jets, params) for f in self.fns]
        return self._normalised(raw, params)

    def loss(self, jets, params, weights: torch.Tensor, forms=None, jumps=None) -> torch.Tensor:
        """Weighted ``MSE_r`` (weights sum to 1 over the collocation points); ``jumps``: optional
        ``(forms, weights)`` of the jump conditions (:mod:`.jump_conditions`), added with their weights."""
        rs = self.residuals(jets, params, forms)
        if self.residual == "square_of_sum":
            total = rs[0]
            for r in rs[1:]:
                total = total + r
            return (weights * total * total).sum()
        total = sum((weights * r * r).sum() for r in rs)
        if jumps is not None:
            FJ, wJ = jumps
            total = total + sum((wJ * r * r).sum() for r in self._normalised(self.poly.residuals(FJ, params), params))
        return total

    def _normalised(self, raw, params):
        """Raw relation values divided by their normalisers and scales."""
        if not self.normalised:
            return [r / s for r, s in zip(raw, self.scales)]
        return [r / (self._theta(i, params) * s) for i, (r, s) in enumerate(zip(raw, self.scales))]

    def reduce(self, jets, weights: torch.Tensor, start: dict[str, float], jumps=None) -> dict[str, float] | None:
        """Parameters minimising the normalised ``MSE_r`` for these jets, from ``start``
        (:func:`~rpinn.learning.normalise.reduced_solve`); ``None`` without a monomial basis
        or on non-finite jets."""
        if self.poly is None or any(n is None for n in self.normalisers):
            return None
        if self.residual == "square_of_sum" and len(self.arrs) > 1:
            return None                       # the paper's summed residual has no per-relation Gram matrix
        return reduced_solve(self.poly, self.normalisers, self.scales, self.poly.forms(jets), weights,
                             start, self.bounds, self.used, jumps=jumps)

    def solve(self, jets, weights: torch.Tensor, forms=None, jumps=None) -> dict[str, float]:
        """Variable projection: least-squares parameters for the current jets (needs ``affine``);
        ``jumps``: optional ``(forms, weights)`` of the jump conditions, extra rows of each relation."""
        if not self.used:
            return {n: self.guess[n] for n in self.names}
        with torch.no_grad():
            cols = {n: [] for n in self.used}
            rhs, parts = [], []
            if self.poly is not None:
                affine = self.poly.affine((forms if forms is not None else self.poly.forms(jets)).detach())
            else:
                affine = [f(jets) for f in self.affine_fns]
            blocks = [(affine, weights)]
            if jumps is not None and self.poly is not None and self.residual != "square_of_sum":
                FJ, wJ = jumps
                blocks.append((self.poly.affine(FJ.detach()), wJ))
            for aff, w in blocks:
                parts += self._affine_parts(aff, w)
            if self.residual == "square_of_sum":
                c = sum(p[0] for p in parts)
                a = {n: sum(p[1][n] for p in parts) for n in self.used}
                parts = [(c, a)]
            for c, a in parts:
                rhs.append(-c)
                for n in self.used:
                    cols[n].append(a[n])
            A = torch.stack([torch.cat(cols[n]) for n in self.used], dim=1)
            b = torch.cat(rhs)
            mu = _least_squares(A, b)
        if mu is None:
            # non-finite jets (a diverged network): the loss is not finite either, and the trainer stops
            return {n: (math.nan if n in self.used else self.guess[n]) for n in self.names}
        out = {n: self.guess[n] for n in self.names}
        for n, m in zip(self.used, mu):
            lo, hi = self.bounds[n]
            out[n] = min(max(m * abs(self.guess[n] or 1.0), lo), hi)
        return out

    def _affine_parts(self, affine, w: torch.Tensor):
        """``(c, {name: A})`` of every relation: scaled by its ARR scale (and the guesses), flattened
        and multiplied by the square roots of the row weights ``w`` (the batch shape of the forms)."""
        sw = torch.sqrt(w).reshape(-1).double()
        parts = []
        for form, scale in zip(affine, self.scales):
            c = torch.as_tensor(form.get(None, 0.0), dtype=torch.float64, device=w.device).expand_as(w).reshape(-1)
            a = {n: torch.as_tensor(form.get(n, 0.0), dtype=torch.float64, device=w.device).expand_as(w).reshape(-1)
                 * abs(self.guess[n] or 1.0) for n in self.used}
            parts.append((c.double() / scale * sw, {n: v.double() / scale * sw for n, v in a.items()}))
        return parts


def _least_squares(A: torch.Tensor, b: torch.Tensor):
    """``argmin |A x - b|`` (columns scaled to unit norm) as a list, or ``None`` if ``A`` or ``b`` is not finite.

    Few columns and many rows: the normal equations of the scaled columns, solved through their
    eigendecomposition and refined once on the residual, cost a few small products. When they are
    ill-conditioned (condition number of the scaled ``A`` above 1e6, where squaring it would cost
    accuracy) LAPACK's SVD-based least squares on ``A`` itself decides instead.
    """
    if not (bool(torch.isfinite(A).all()) and bool(torch.isfinite(b).all())):
        return None
    norms = torch.sqrt((A * A).sum(0)).clamp_min(1e-300)
    An = A / norms
    G = An.T @ An
    ev, V = torch.linalg.eigh(G)
    if float(ev[0]) > 1e-12 * float(ev[-1]):
        x = V @ ((V.T @ (An.T @ b)) / ev)
        x = x + V @ ((V.T @ (An.T @ (b - An @ x))) / ev)     # one step of refinement on the residual
    else:
        An_np, b_np = An.cpu().numpy(), b.cpu().numpy()
        x = torch.as_tensor(np.linalg.lstsq(An_np, b_np, rcond=None)[0])
    return (x.cpu() / norms.cpu()).tolist()
