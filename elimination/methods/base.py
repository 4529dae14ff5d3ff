"""The shared contract of the elimination methods.

Every method is a small configured object with one :meth:`eliminate`. All
receive the same :class:`EliminationProblem` (an MSO and its differentiation
plan from structural analysis, or the whole model) and return canonical
polynomials (see :mod:`rpinn.elimination.canonical`) free of unknowns.
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import sympy as sp

from ..arr import BudgetExceededError
from ..model import Model
from ..structural.types import DifferentiationPlan


@dataclass(frozen=True)
class Budget:
    """Limits for one elimination; exceeding one raises :class:`BudgetExceededError`."""

    seconds: float = 60.0
    max_order: int = 8          # highest prolongation order of any equation
    max_terms: int = 50_000     # largest intermediate polynomial (number of terms)


class Clock:
    """Wall-clock budget shared by one run; call :meth:`check` in loops."""

    def __init__(self, budget: Budget, what: str):
        self.budget = budget
        self.what = what
        self.start = time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def check(self, stage: str = "") -> None:
        if self.elapsed() > self.budget.seconds:
            raise BudgetExceededError(
                f"time budget of {self.budget.seconds:g} s exceeded{' during ' + stage if stage else ''}",
                where=self.what, fix="raise it with --budget-seconds, or try another --method")

    def check_terms(self, expr: sp.Expr, stage: str = "") -> None:
        n = len(sp.Add.make_args(expr))
        if n > self.budget.max_terms:
            raise BudgetExceededError(
                f"expression size budget exceeded: {n} terms > {self.budget.max_terms}"
                f"{' during ' + stage if stage else ''}", where=self.what,
                fix="raise the expression budget, or try another --method")

    def check_order(self, order: int, stage: str = "") -> None:
        if order > self.budget.max_order:
            raise BudgetExceededError(
                f"prolongation order budget exceeded: order {order} > {self.budget.max_order}"
                f"{' during ' + stage if stage else ''}", where=self.what,
                fix="raise the order budget if the model really needs it")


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


class EliminationMethod(ABC):
    """Base class of derivation, groebner and ritt."""

    name: ClassVar[str]
    #: can the method solve a whole-model problem (plan is None)?
    whole_model: ClassVar[bool] = False

    @abstractmethod
    def eliminate(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[sp.Expr]:
        """Canonical relations among known signal jets, parameters and constants."""


REGISTRY: dict[str, type[EliminationMethod]] = {}


def register(cls: type[EliminationMethod]) -> type[EliminationMethod]:
    REGISTRY[cls.name] = cls
    return cls
