"""Time-derivative engines for networks of one time input: one interface, two methods.

- :class:`~rpinn.learning.derivatives.taylor.TaylorEngine` propagates truncated
  Taylor series through the network (all orders in one forward pass);
- :class:`~rpinn.learning.derivatives.autograd.AutogradEngine` nests
  ``torch.autograd.grad`` (the textbook PINN way).
"""
from .base import ENGINES, DerivativeEngine, get_engine
from .autograd import AutogradEngine
from .taylor import TaylorEngine

__all__ = ["ENGINES", "DerivativeEngine", "get_engine", "AutogradEngine", "TaylorEngine"]
