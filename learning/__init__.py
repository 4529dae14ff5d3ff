"""rpinn.learning — R-PINNs in torch, compiled from the ARR bundle (never imports sympy).

Entry points: :func:`fit` (``fit(bundle, data, config) -> FitResult``) and :func:`fit_model`
(model or bundle, data or simulation, then the output-error refinement).
"""
from .config import FitConfig, paper
from .fit import fit
from .pipeline import fit_model
from .result import FitResult

__all__ = ["FitConfig", "FitResult", "fit", "fit_model", "paper"]
