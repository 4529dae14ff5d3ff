"""Learning methods: one abstract base, one registry (``METHODS``), the family pattern of rpinn.

A method is a small object passed in :class:`~rpinn.learning.config.FitConfig`
(``method=RPinn()`` or the registry name ``"rpinn"``); :func:`rpinn.learning.fit.fit`
calls its :meth:`LearningMethod.fit`. The CLI's ``--method`` choices and the tests'
parametrisation read :data:`METHODS`.
"""
from __future__ import annotations

import abc

from rpinn.elimination.arr import TrainingError

__all__ = ["LearningMethod", "RPinn", "StatePinn", "METHODS", "method_named"]


class LearningMethod(abc.ABC):
    """Fits a bundle's parameters to data; ``name`` is its registry key."""

    name: str = "?"

    @abc.abstractmethod
    def fit(self, bundle, data, config, *, progress=None):
        """Return a :class:`~rpinn.learning.result.FitResult`."""

    def __eq__(self, other) -> bool:
        return type(self) is type(other)

    def __hash__(self) -> int:
        return hash(type(self))

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class RPinn(LearningMethod):
    """Redundancy-aware PINN: networks for the measured signals, the ARRs as the physics (:mod:`.fit`)."""

    name = "rpinn"

    def fit(self, bundle, data, config, *, progress=None):
        from .context import torch_context
        from .fit import fit_rpinn
        with torch_context(config) as (device, dtype):
            return fit_rpinn(bundle, data, config, device, dtype, progress)


class StatePinn(LearningMethod):
    """The classic PINN baseline: a network for every state, the model's equations as the physics."""

    name = "state-pinn"

    def fit(self, bundle, data, config, *, progress=None):
        from .state_pinn import fit_state_pinn
        return fit_state_pinn(bundle, data, config, progress=progress)


METHODS: dict[str, type[LearningMethod]] = {m.name: m for m in (RPinn, StatePinn)}


def method_named(method) -> LearningMethod:
    """An instance for a registry name or an instance; a TrainingError naming the choices otherwise."""
    if isinstance(method, LearningMethod):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method]()
    raise TrainingError(f"unknown method {method!r}", where="option method",
                        fix=f"use one of {', '.join(METHODS)}")
