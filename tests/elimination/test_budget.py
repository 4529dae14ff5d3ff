"""Budgets: time limits, bounded FLINT calls, the one budget-message builder."""
from __future__ import annotations

import time

import pytest
import sympy as sp

from rpinn.elimination.arr import BudgetExceededError, EliminationError
from rpinn.elimination.budget import Budget, Clock, bounded, budget_exceeded, time_limit
from rpinn.elimination.ring import Ring


def test_time_limit_interrupts_python_code():
    clock = Clock(Budget(seconds=0.2), "test")
    t = time.perf_counter()
    with pytest.raises(BudgetExceededError, match="time budget of 0.2 s exceeded during spin"):
        with time_limit(clock, "spin"):
            while True:
                sum(range(1000))
    assert time.perf_counter() - t < 5


def test_bounded_kills_a_long_call():
    clock = Clock(Budget(seconds=0.3), "test")
    ring = Ring([sp.Symbol("x")])

    def forever():
        time.sleep(30)
        return [ring.ctx.from_dict({})]

    t = time.perf_counter()
    with pytest.raises(BudgetExceededError, match="during resultant"):
        bounded(forever, clock, "resultant", ring.ctx)
    assert time.perf_counter() - t < 10


def test_bounded_returns_the_result():
    x, y = sp.symbols("x y")
    ring = Ring([x, y])
    p, q = ring.from_sympy(x**2 - y), ring.from_sympy(x - 3)
    out = bounded(lambda: [p.resultant(q, ring.name(x))], Clock(Budget(), "t"), "resultant", ring.ctx)
    assert ring.to_sympy(out[0]) == 9 - y


def test_bounded_reports_a_failure():
    ring = Ring([sp.Symbol("x")])

    def boom():
        raise RuntimeError("bad")

    with pytest.raises(EliminationError, match="bad"):
        bounded(boom, Clock(Budget(), "t"), "step", ring.ctx)


def test_budget_messages_share_one_builder():
    clock = Clock(Budget(seconds=1, max_order=2, max_terms=10), "ritt on MSO1")
    with pytest.raises(BudgetExceededError, match=r"^ritt on MSO1: expression size budget exceeded: 11 terms > 10 "
                                                  r"during reduction — raise it with --max-terms"):
        clock.check_size(11, "reduction")
    with pytest.raises(BudgetExceededError, match=r"prolongation order budget exceeded: order 3 > 2 during x"):
        clock.check_order(3, "x")
    err = budget_exceeded("order", where="w", detail=": y needed to order 9")
    assert err.what == "prolongation order budget exceeded: y needed to order 9"
    assert err.fix == "raise it with --max-order if the model really needs it"
    err = budget_exceeded("a degree is too large", where="w", fix="try ritt")
    assert (err.what, err.fix) == ("a degree is too large", "try ritt")


def test_budget_is_validated():
    with pytest.raises(ValueError):
        Budget(seconds=-1)
    with pytest.raises(ValueError):
        Budget(max_terms=0)


def test_methods_package_reexports_the_budget():
    from rpinn.elimination import methods
    from rpinn.elimination.methods import base

    assert methods.Budget is Budget and methods.Clock is Clock and base.Budget is Budget
