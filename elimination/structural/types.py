"""Plain data produced by structural analysis and consumed by every elimination method."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class DifferentiationPlan:
    """How an MSO must be prolonged so that its unknowns can be eliminated.

    ``equation_orders[e] = k``: equation ``e`` is used with its derivatives
    ``e, De, …, D^k e``. ``jets[e]`` lists the derivative orders of ``e`` that
    belong to the (algebraically) minimal over-determined prolonged system —
    usually ``0..k``. ``signal_orders``: highest derivative of each known signal
    (output or input) in the resulting ARR; ``unknown_orders``: highest
    derivative of each unknown that appears in the prolonged system.
    ``residual`` names an equation the planner left over as the residual
    equation, when it chose one.
    """

    equation_orders: dict[str, int]
    signal_orders: dict[str, int]
    unknown_orders: dict[str, int] = field(default_factory=dict)
    jets: dict[str, tuple[int, ...]] = field(default_factory=dict)
    residual: str | None = None


@dataclass(frozen=True)
class Mso:
    """A minimal structurally over-determined set of equations, with its plan."""

    name: str
    equations: tuple[str, ...]
    plan: DifferentiationPlan
    parameters: tuple[str, ...] = ()
    faults: tuple[str, ...] = ()
