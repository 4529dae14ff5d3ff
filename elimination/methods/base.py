"""The shared contract of the elimination methods.

Every method is a small configured object with one :meth:`eliminate`. All
receive the same :class:`EliminationProblem` (an MSO and its differentiation
plan from structural analysis, or the whole model) and return canonical
polynomials (see :mod:`rpinn.elimination.canonical`) free of unknowns.

A method's options are a frozen dataclass (its ``Options``), validated when
constructed; ``Groebner(complete=True)`` and
``Groebner(Groebner.Options(complete=True))`` are the same method, and
:meth:`EliminationMethod.provenance` (the method and its options) goes into
the bundle. :class:`Budget` and :class:`Clock` live in
:mod:`rpinn.elimination.budget` and are re-exported here.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import sympy as sp

from ..arr import EliminationError
from ..budget import Budget, Clock
from ..model import Model
from ..structural.types import DifferentiationPlan

__all__ = ["Budget", "Clock", "EliminationProblem", "EliminationMethod", "NoOptions", "REGISTRY", "register",
           "method_named", "DEFAULT_METHOD", "DEFAULT_WHOLE_MODEL"]


@dataclass(frozen=True)
class EliminationProblem:
    """What a method must solve: eliminate the model's unknowns from ``equations``.

    ``plan`` is the structural differentiation plan of the MSO, or ``None`` for
    a whole-model (input–output equations) problem.
    """

    model: Model
    name: str
    equations: tuple[str, ...]
    plan: DifferentiationPlan | None = None


@dataclass(frozen=True)
class NoOptions:
    """Options of a method that has none."""


class EliminationMethod(ABC):
    """Base class of derivation, groebner and ritt.

    Parameters
    ----------
    *args, **kwargs
        The fields of the method's ``Options`` (or one ``Options`` instance).

    Attributes
    ----------
    options
        The frozen, validated options; each field is also readable as an
        attribute of the method (``Groebner().complete``).
    """

    name: ClassVar[str]
    #: can the method solve a whole-model problem (plan is None)?
    whole_model: ClassVar[bool] = False
    #: the frozen options dataclass of the method (validated in its ``__post_init__``)
    Options: ClassVar[type] = NoOptions

    def __init__(self, *args, **kwargs):
        if len(args) == 1 and not kwargs and isinstance(args[0], self.Options):
            self.options = args[0]
        else:
            self.options = self.Options(*args, **kwargs)

    def __getattr__(self, attr: str):
        options = self.__dict__.get("options")
        if options is not None and attr in {f.name for f in fields(options)}:
            return getattr(options, attr)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {attr!r}")

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in asdict(self.options).items())
        return f"{type(self).__name__}({args})"

    def provenance(self) -> dict:
        """``{"method": name, "options": {...}}``: what produced a bundle (JSON-ready, sorted keys)."""
        return {"method": self.name, "options": dict(sorted(asdict(self.options).items()))}

    @abstractmethod
    def eliminate(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[sp.Expr]:
        """Canonical relations among known signal jets, parameters and constants."""


REGISTRY: dict[str, type[EliminationMethod]] = {}


def register(cls: type[EliminationMethod]) -> type[EliminationMethod]:
    """Class decorator: add ``cls`` to :data:`REGISTRY` under its ``name``."""
    REGISTRY[cls.name] = cls
    return cls


#: default method: the portfolio of every registered method (:mod:`.portfolio`), per MSO and for
#: the whole model. ``--method NAME`` runs one method alone.
DEFAULT_METHOD = "auto"
#: the whole-model order of the portfolio: methods that return complete io-equations first
DEFAULT_WHOLE_MODEL = ("ritt", "groebner")


def method_named(method, *, whole_model: bool = False):
    """An instance of the named method, or the portfolio for ``"auto"`` and None; a clear error for
    unknown names. Returns an :class:`EliminationMethod` or a :class:`~.portfolio.Portfolio`."""
    from .portfolio import AUTO, Portfolio
    if isinstance(method, (EliminationMethod, Portfolio)):
        chosen = method
    else:
        if method is None:
            method = DEFAULT_METHOD
        if method == AUTO:
            return Portfolio()
        if method not in REGISTRY:
            raise EliminationError(f"unknown method {method!r}", where="--method",
                                   fix=f"use one of {', '.join([AUTO] + sorted(REGISTRY))}")
        chosen = REGISTRY[method]()
    if whole_model and not type(chosen).whole_model:
        able = sorted(n for n, c in REGISTRY.items() if c.whole_model)
        raise EliminationError(f"method {chosen.name!r} cannot eliminate a whole model (it needs an MSO's plan)",
                               where="--whole-model", fix=f"use --method {' or '.join([AUTO] + able)}")
    return chosen
