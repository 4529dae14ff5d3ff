"""Jump conditions: what an ARR says *across* an input step, where one network per segment sees nothing.

Cutting the record at the input jumps (one network per segment) throws away the
terms that only act at the jumps: in the two-compartment PK relation
``b u' + b k12 u - y'' - (k01 + k12 + k21) y' - k01 k12 y = 0`` the input's
derivative ``u'`` is zero inside every segment, so the segments alone give
``b k12``, ``k01 k12`` and ``k01 + k12 + k21`` — three combinations of four
parameters. At a step, ``u'`` is a Dirac impulse ``Δu δ(t - t_j)`` and the
relation holds in the sense of distributions: integrated over a vanishing
interval around the jump, the bounded terms drop out and the impulses must
balance, ``b Δu - [y'] = 0`` (``[y']`` the jump of ``y'``), which is where ``b``
shows (issue 11).

In general, with ``c(x)`` the number of derivatives of signal ``x`` that stay
continuous across an input jump (``c = 0`` for the input itself; the outputs'
counts come from the model's structure, written into the bundle by
:func:`rpinn.elimination.structural.continuity.continuous_orders`), the
derivative ``x^(c+1)`` carries the impulse ``[x^(c)] δ``. A monomial of the
relation contributes to the integral

* ``[x^(c)] · Π(other factors at t_j)`` when it holds exactly one impulse factor
  (to the first power) and its other factors are continuous there;
* nothing when it holds no impulse (a bounded term);

and the condition is *undefined* (skipped, with the relation's other jumps) when a
monomial multiplies an impulse by another discontinuity, holds two impulses, or
a derivative of an impulse. The jets at the jump come from the networks of both
segments (left and right limits at the midpoint between the samples around the
jump; continuous factors take their mean). Each condition, divided by the
relation's normaliser and scale and by a time scale (the mean segment length:
``∫ r dt / T``), joins the relation's least squares with the same total weight as
its collocation points.
"""
from __future__ import annotations

import torch

SMOOTH = 10 ** 6


class JumpConditions:
    """The integrated relations across the input jumps of a layout.

    Parameters
    ----------
    layout : Layout
    fitted : list of str
        Network outputs, in order (measured outputs and inputs).
    poly : :class:`~rpinn.learning.polynomial.Polynomials` of the selected relations
    counts : dict
        Signal -> continuous derivatives across an input jump (inputs 0; outputs from the bundle).
    """

    def __init__(self, layout, fitted, poly, counts: dict[str, int]):
        self.layout, self.fitted, self.poly = layout, list(fitted), poly
        smooth = layout.series.smooth_boundary()
        self.bounds = [b for b, sm in enumerate(smooth) if not sm]          # boundary b: segments b | b+1
        self.index = {n: j for j, n in enumerate(self.fitted)}
        self.counts = {n: int(counts.get(n, SMOOTH)) for n in self.fitted}
        self.terms, self.valid = self._plan()
        self.active = bool(self.bounds) and bool(self.valid.any()) if self.bounds else False
        if not self.active:
            return
        lay = layout
        last = torch.stack([lay.t[s, int(lay.lengths[s]) - 1] for s in range(lay.S - 1)])
        mid = 0.5 * (last + lay.t[1:, 0])
        self.t = torch.stack([torch.cat([lay.centres[:1], mid]), torch.cat([mid, lay.centres[-1:]])], dim=1)
        self.order = max((leaf[1] for m in poly.monos for leaf, _ in m), default=0)
        span = float(lay.series.t[-1] - lay.series.t[0])
        self.tau = span / lay.S
        self.weight = 1.0 / len(self.bounds)

    def _plan(self):
        """Per monomial: ``None`` (bounded), ``("impulse", leaf, others)`` or ``"undefined"``; and the
        validity of every relation's condition (a relation with an undefined monomial is skipped)."""
        terms = []
        for m in self.poly.monos:
            impulse, others, bad = [], [], False
            for leaf, e in m:
                name, d = leaf
                c = self.counts.get(name, SMOOTH)
                if d <= c:                           # continuous (d < c) or discontinuous but bounded (d == c)
                    others.append((leaf, e))
                elif d == c + 1 and e == 1:          # carries the impulse [x^(c)] delta
                    impulse.append(leaf)
                else:                                # a squared impulse or a derivative of one
                    bad = True
            discontinuous = any(leaf[1] >= self.counts.get(leaf[0], SMOOTH) for leaf, _ in others)
            if bad or len(impulse) > 1 or (impulse and discontinuous):
                terms.append("undefined")
            elif impulse:
                terms.append(("impulse", impulse[0], others))
            else:
                terms.append(None)
        rows = self.poly.rows
        valid = torch.ones(self.poly.n, dtype=torch.bool)
        for k, (i, _) in enumerate(rows):
            for col, t in enumerate(terms):
                if t == "undefined" and self.poly.coef[k][col] != 0.0:
                    valid[i] = False
        return terms, valid

    def forms(self, net, engine) -> torch.Tensor:
        """``(len(poly.rows), n_jumps)``: every relation's parameter-monomial coefficients integrated
        across every jump (zero for the relations whose condition is undefined)."""
        return self.forms_at(net.jets(self.t, None, self.order, engine))

    def forms_at(self, d: torch.Tensor) -> torch.Tensor:
        """:meth:`forms` from the jets ``d`` ``(>= order+1, S, 2, n_out)`` of the networks at :attr:`t` (e.g.
        evaluated with the other points of a packed batch, :meth:`~rpinn.learning.layout.Layout.packed`)."""
        b = self._bounds_index(d.device)
        left = d[:, :-1, 1, :][:, b]                          # (order+1, n_jumps, n_out): limits at each jump
        right = d[:, 1:, 0, :][:, b]
        cols = []
        for t in self.terms:
            if t is None or t == "undefined":
                cols.append(None)
                continue
            _, (name, dd), others = t
            j = self.index[name]
            v = right[dd - 1, :, j] - left[dd - 1, :, j]
            for (n, k), e in others:
                x = 0.5 * (left[k, :, self.index[n]] + right[k, :, self.index[n]])
                v = v * (x ** e if e > 1 else x)
            cols.append(v)
        zero = d.new_zeros(len(self.bounds))
        M = torch.stack([c if c is not None else zero for c in cols])          # (monos, n_jumps)
        C = self.poly.matrix(M)
        F = C @ M
        if getattr(self, "_mask", None) is None or self._mask.dtype != F.dtype or self._mask.device != F.device:
            rows = [i for i, _ in self.poly.rows]
            self._mask = (self.valid[rows].to(F.dtype) / self.tau).to(F.device).unsqueeze(-1)
        return F * self._mask

    def _bounds_index(self, device) -> torch.Tensor:
        if getattr(self, "_bidx", None) is None or self._bidx.device != device:
            self._bidx = torch.as_tensor(self.bounds, dtype=torch.long, device=device)
        return self._bidx

    def weights(self, like: torch.Tensor) -> torch.Tensor:
        """Weight of every jump condition (they sum to 1 per relation, as the collocation weights do)."""
        return torch.full((len(self.bounds),), self.weight, dtype=like.dtype, device=like.device)
