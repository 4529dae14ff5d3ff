"""The prolonged system of a problem (per plan), and the order of relations."""
from __future__ import annotations

from rpinn.elimination.budget import Budget, Clock
from rpinn.elimination.methods import EliminationProblem
from rpinn.elimination.methods.system import prolonged_system
from rpinn.elimination.structural import msos_of
from rpinn.systems import load


def test_prolonged_system_follows_the_plan():
    model = load("friction")
    mso = {m.name: m for m in msos_of(model)}["MSO3"]
    sy = prolonged_system(EliminationProblem(model, "MSO3", mso.equations, mso.plan), Clock(Budget(), "t"))
    assert sorted(sy.labels) == sorted((e, k) for e, ks in mso.plan.jets.items() for k in ks)
    assert len(sy.polys) == len(sy.unknown_jets) + 1      # an MSO: one more equation than unknown jets
    assert {s.name for s in sy.known_jets} == {"U", "U'", "y1", "y1'", "y1''", "y2", "y2'"}
