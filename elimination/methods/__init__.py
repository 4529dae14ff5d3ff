"""Elimination methods: one abstract base, one registry (``REGISTRY``).

Importing this package registers every method: ``derivation``, ``groebner``,
``ritt`` (a folder: :mod:`.ritt`) and ``interpolation`` (an engine at specialised
parameter points + sparse interpolation, :mod:`.interpolation`). ``REGISTRY`` (from :mod:`.base`) feeds
the CLI's ``--method`` choices and the tests' parametrisation. ``Budget`` and
``Clock`` are re-exported from :mod:`rpinn.elimination.budget`.
"""
from __future__ import annotations

from ..budget import Budget, Clock
from .base import REGISTRY, EliminationMethod, EliminationProblem, NoOptions, register
from .derivation import Derivation, DerivationOptions
from .groebner import Groebner, GroebnerOptions
from .ritt import Ritt, RittOptions
from .interpolation import Interpolation, InterpolationOptions

__all__ = ["REGISTRY", "Budget", "Clock", "EliminationMethod", "EliminationProblem", "NoOptions", "register",
           "Derivation", "DerivationOptions", "Groebner", "GroebnerOptions", "Ritt", "RittOptions",
           "Interpolation", "InterpolationOptions"]
