"""Elimination methods: one abstract base, one registry (``REGISTRY``).

Importing this package registers every method: ``derivation``, ``groebner``
and, when present, ``ritt``. ``REGISTRY`` (from :mod:`.base`) feeds the CLI's
``--method`` choices and the tests' parametrisation.
"""
from __future__ import annotations

import importlib

from .base import REGISTRY, Budget, Clock, EliminationMethod, EliminationProblem, register

for _name in ("derivation", "groebner", "ritt"):
    try:
        importlib.import_module(f"{__name__}.{_name}")
    except ModuleNotFoundError as _exc:  # a method module not written yet (ritt lands separately)
        if _exc.name != f"{__name__}.{_name}":
            raise

__all__ = ["REGISTRY", "Budget", "Clock", "EliminationMethod", "EliminationProblem", "register"]
