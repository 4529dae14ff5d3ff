"""Budgets that hold (issue 13 item 4): method attempts run in a child killed at the deadline."""
from __future__ import annotations

import os
import time

import pytest

from helpers import ROOT, load_system

from rpinn.elimination.arr import BudgetExceededError, EliminationError, StructuralError
from rpinn.elimination.budget import Budget
from rpinn.elimination.derive import derive
from rpinn.elimination.runner import Killed, run_killable


def test_the_child_is_killed_at_the_deadline():
    t = time.perf_counter()
    with pytest.raises(Killed):
        run_killable(lambda: time.sleep(30), 0.3, where="test")
    assert time.perf_counter() - t < 2


def test_results_and_errors_come_back():
    assert run_killable(lambda: {"pid": os.getpid()}, 10, where="t")["pid"] != os.getpid()

    def structural():
        raise StructuralError("no plan", file="m.yaml", where="MSO2", fix="raise it with --max-order")

    with pytest.raises(StructuralError) as info:
        run_killable(structural, 10, where="t")
    assert (info.value.file, info.value.where, info.value.what, info.value.fix) == \
        ("m.yaml", "MSO2", "no plan", "raise it with --max-order")

    def bug():
        raise ZeroDivisionError("division by zero")

    with pytest.raises(EliminationError, match="t: ZeroDivisionError: division by zero — this is a bug"):
        run_killable(bug, 10, where="t")


def test_a_dying_child_is_a_clear_error():
    with pytest.raises(EliminationError, match="died without an answer"):
        run_killable(lambda: os._exit(3), 10, where="t")


def test_ritt_without_its_prediction_still_ends_at_the_budget(monkeypatch):
    """Today's ritt polls its clock between FLINT calls and refuses steps it *predicts* too long; with the
    prediction switched off, MSO1 of the HIV model ran 10 s on a 2 s budget (one long FLINT product).
    The child process is now killed at the deadline."""
    import rpinn.elimination.methods.ritt.method as ritt_module
    from rpinn.elimination.model import load_model
    monkeypatch.setattr(ritt_module, "PRODUCTS_PER_SECOND", float("inf"))
    from rpinn.elimination.structural import msos_of
    model = load_model(ROOT / "bench" / "models" / "hiv.yaml")
    msos_of(model)  # warm the structural caches: the budget is the elimination's
    t = time.perf_counter()
    with pytest.raises(BudgetExceededError, match="time budget of 2 s exceeded") as info:
        derive(model, "ritt", mso="MSO1", budget=Budget(seconds=2, max_terms=10**8))
    assert time.perf_counter() - t < 3
    assert "--budget-seconds" in info.value.fix


def test_a_predicted_overrun_says_predicted(monkeypatch):
    import rpinn.elimination.methods.ritt.method as ritt_module
    monkeypatch.setattr(ritt_module, "PRODUCTS_PER_SECOND", 1e-3)
    with pytest.raises(BudgetExceededError, match=r"predicted .* s for the next pseudo-division step .* > the "
                                                  r".* s left of the 5 s time budget \(refused before starting\)"
                       ) as info:
        derive(load_system("friction"), "ritt", mso="MSO1", budget=Budget(seconds=5))
    assert "exceeded" not in info.value.what


def test_no_fork_runs_in_process(monkeypatch):
    monkeypatch.setenv("RPINN_NO_FORK", "1")
    assert run_killable(lambda: os.getpid(), 10, where="t") == os.getpid()
    assert derive(load_system("two_compartment"), "groebner").arrs[0].orders == {"u": 1, "y": 2}


def test_parallel_children_answer_in_order_at_the_same_time():
    from rpinn.elimination.runner import forking, run_parallel
    if not forking():
        pytest.skip("no fork here")
    t = time.perf_counter()
    got = run_parallel([lambda k=k: (k, os.getpid(), time.sleep(0.5)) for k in range(3)], 10, where="t")
    assert [g[0] for g in got] == [0, 1, 2]
    assert len({g[1] for g in got} | {os.getpid()}) == 4  # three children, none of them this process
    assert time.perf_counter() - t < 1.4  # together, not one after another (1.5 s)


def test_parallel_children_are_killed_at_the_deadline_and_errors_come_back():
    from rpinn.elimination.runner import run_parallel
    t = time.perf_counter()
    with pytest.raises(Killed):
        run_parallel([lambda: time.sleep(30), lambda: 1], 0.3, where="t")
    assert time.perf_counter() - t < 2

    def structural():
        raise StructuralError("no plan", file="m.yaml", where="MSO2", fix="raise it")

    with pytest.raises(StructuralError, match="no plan"):
        run_parallel([lambda: 1, structural], 10, where="t")


def test_workers_die_with_a_killed_parent(tmp_path):
    """A method child killed at its deadline takes its parallel workers with it (no orphans left running)."""
    from rpinn.elimination.runner import forking, run_parallel
    if not forking() or not os.path.exists("/proc"):
        pytest.skip("needs fork and /proc")
    pids = tmp_path / "pids"

    def worker():
        with open(pids, "a") as f:
            f.write(f"{os.getpid()}\n")
        time.sleep(30)

    with pytest.raises(Killed):
        run_killable(lambda: run_parallel([worker, worker], 60, where="w"), 1.0, where="t")
    time.sleep(0.5)
    alive = [int(p) for p in pids.read_text().split()]
    assert len(alive) == 2
    for p in alive:
        assert not os.path.exists(f"/proc/{p}") or open(f"/proc/{p}/stat").read().split()[2] == "Z", \
            f"worker {p} still running"
