"""Polynomialisation (seed paper, Remark 1): a model with sqrt, exp, log, sin, cos, tan, tanh,
rational powers, abs and sign -> the equivalent polynomial DAE, its *twin*, which structure and
derive use while the simulator integrates the original (docs/polynomialisation.md)."""
from .rules import is_polynomial
from .twin import derived_signals, needs_twin, polynomialize
from .writer import twin_yaml

__all__ = ["derived_signals", "is_polynomial", "needs_twin", "polynomialize", "twin_yaml"]
