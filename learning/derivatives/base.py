"""The derivative-engine interface and its registry."""
from __future__ import annotations

import abc

import torch

from rpinn.elimination.arr import TrainingError

ENGINES: dict[str, type["DerivativeEngine"]] = {}


def register(cls):
    ENGINES[cls.name] = cls
    return cls


class DerivativeEngine(abc.ABC):
    """Outputs of a network and their derivatives with respect to one input column.

    Subclasses implement :meth:`derivatives` for a
    :class:`~rpinn.learning.network.BatchedMLP` (a stack of ``S`` independent
    MLPs evaluated together); every other input column is held constant.
    """

    name: str = "?"

    def __eq__(self, other) -> bool:          # engines are stateless: one of a kind is as good as another
        return type(self) is type(other)

    def __hash__(self) -> int:
        return hash(type(self))

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    @abc.abstractmethod
    def derivatives(self, net, x: torch.Tensor, time_col: int, order: int) -> torch.Tensor:
        """Return ``D`` of shape ``(order+1, S, M, n_out)`` with ``D[k] = d^k net(x) / dx[..., time_col]^k``.

        Parameters
        ----------
        net : BatchedMLP
        x : tensor ``(S, M, n_in)``
        time_col : int
            The input column that derivatives are taken with respect to.
        order : int
            Highest derivative order ``q >= 0``.
        """


def get_engine(name: str) -> DerivativeEngine:
    try:
        return ENGINES[name]()
    except KeyError:
        raise TrainingError(f"unknown derivative engine {name!r}", where="config.engine",
                            fix=f"use one of {', '.join(sorted(ENGINES))}") from None
