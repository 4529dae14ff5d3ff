"""A model with one method replaced: the duck-typed *source* that ``rpinn.learning`` takes (stdlib only).

``learning/`` never imports the symbolic engine; it calls a source's ``derive()``,
``simulate(...)``, ``load_data(...)`` and ``refine(...)``. :class:`ModelProxy` forwards every
attribute to the wrapped model, so a subclass overrides only what it changes (a derivation through
the bundle cache, a bundle derived once on a client); it pickles as its parts, so it can travel
to Dask workers.
"""
from __future__ import annotations

from typing import Any

__all__ = ["ModelProxy"]


class ModelProxy:
    """Every attribute that a subclass does not define is the wrapped model's."""

    def __init__(self, model: Any):
        self._model = model

    def __getattr__(self, name):
        return getattr(self.__dict__["_model"], name)

    def __getstate__(self):
        return self.__dict__

    def __setstate__(self, state):
        self.__dict__.update(state)
