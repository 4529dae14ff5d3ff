"""The unknown parameters during a fit, shared by the R-PINN and the state PINN.

Two regimes:

- *learned*: one guess-scaled torch variable per parameter (value = p * |guess|,
  so alpha ≈ 200 and b1 ≈ 0.01 are both O(1) for the optimiser), projected into
  the bounds after each step;
- *variable projection*: when the residuals are affine in the parameters, their
  values are re-solved by least squares (``values`` is assigned by the caller)
  and the torch variable is frozen.
"""
from __future__ import annotations

import torch


class FittedParameters:
    """Current parameter values, as tensors for the loss and as floats for reports."""

    def __init__(self, names, guess: dict, bounds: dict, *, projected: bool, dtype, device):
        self.names = list(names)
        self.bounds = bounds
        self.projected = projected
        self.dtype, self.device = dtype, device
        self.scale = {n: abs(guess[n]) or 1.0 for n in self.names}
        self.variable = torch.nn.Parameter(
            torch.tensor([guess[n] / self.scale[n] for n in self.names], dtype=dtype, device=device),
            requires_grad=not projected)
        #: least-squares values under variable projection (assigned by the caller)
        self.values = dict(guess)

    def current(self) -> dict[str, torch.Tensor]:
        if self.projected:
            return {n: torch.as_tensor(self.values[n], dtype=self.dtype, device=self.device) for n in self.names}
        return {n: self.variable[i] * self.scale[n] for i, n in enumerate(self.names)}

    def report(self) -> dict[str, float]:
        if self.projected:
            return {n: float(self.values[n]) for n in self.names}
        return {n: float(self.variable[i].detach()) * self.scale[n] for i, n in enumerate(self.names)}

    def assign(self, values: dict[str, float]) -> None:
        """Set the current values (the learned variables, or the projected values)."""
        if self.projected:
            self.values.update(values)
            return
        with torch.no_grad():
            for i, n in enumerate(self.names):
                if n in values and values[n] is not None:
                    self.variable[i] = float(values[n]) / self.scale[n]
        self.project()

    def project(self) -> None:
        """Clamp the learned variables into their bounds (no-op under variable projection)."""
        if self.projected:
            return
        with torch.no_grad():
            for i, n in enumerate(self.names):
                lo, hi = self.bounds[n]
                self.variable[i].clamp_(lo / self.scale[n], hi / self.scale[n])
