"""Shared plumbing of the methods: prolongation per plan, time limits, bounded FLINT calls, sizes."""
from __future__ import annotations

import time

import flint
import pytest
import sympy as sp

from rpinn.elimination.arr import BudgetExceededError, EliminationError
from rpinn.elimination.jets import jet
from rpinn.elimination.methods import Budget, Clock, EliminationProblem
from rpinn.elimination.methods._ring import Ring, primitive, to_canonical
from rpinn.elimination.methods._system import bounded, prolonged_system, time_limit
from rpinn.elimination.canonical import canonical
from rpinn.elimination.structural import msos_of
from rpinn.systems import load


def test_prolonged_system_follows_the_plan():
    model = load("friction")
    mso = {m.name: m for m in msos_of(model)}["MSO3"]
    sy = prolonged_system(EliminationProblem(model, "MSO3", mso.equations, mso.plan), Clock(Budget(), "t"))
    assert sorted(sy.labels) == sorted((e, k) for e, ks in mso.plan.jets.items() for k in ks)
    assert len(sy.polys) == len(sy.unknown_jets) + 1      # an MSO: one more equation than unknown jets
    assert {s.name for s in sy.known_jets} == {"U", "U'", "y1", "y1'", "y1''", "y2", "y2'"}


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


def test_ring_round_trip_and_canonical():
    y0, y1, a = jet("y", 0), jet("y", 1), sp.Symbol("a")
    ring = Ring([y1, y0, a])
    e = sp.expand(-sp.Rational(3, 2) * (y1 + a * y0 - 4))
    p = ring.from_sympy(e)
    assert isinstance(p, flint.fmpz_mpoly)
    assert sp.expand(ring.to_sympy(p) - 2 * e) == 0          # denominators cleared
    assert to_canonical(ring, primitive(p), {"y"}) == canonical(e, {"y"})
