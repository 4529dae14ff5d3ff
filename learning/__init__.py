"""rpinn.learning — R-PINNs in torch, compiled from the ARR bundle (never imports sympy).

Entry points: :func:`fit` (``fit(bundle, data, config) -> FitResult``) and :func:`fit_model`
(model or bundle, data or simulation, then the output-error refinement). The names below are
loaded on first use, so that ``rpinn.learning.registry`` (the CLI's choices) costs no torch import.
"""
from importlib import import_module

_EXPORTS = {"FitConfig": ".config", "paper": ".config", "fit": ".fit", "fit_model": ".pipeline",
            "FitResult": ".result"}

__all__ = ["FitConfig", "FitResult", "fit", "fit_model", "paper"]


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
