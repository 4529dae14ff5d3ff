"""Single-fault isolation with the fault signature matrix (friction drive: Blanke et al. style table)."""
from __future__ import annotations

import itertools

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rpinn.elimination import arr as A
from rpinn.elimination.arr import Arr, ArrBundle
from rpinn.elimination.fdi.isolation import FaultSignature, isolate


@pytest.fixture
def signature(friction_bundle):
    return FaultSignature.from_bundle(friction_bundle)


def test_friction_signature_matrix(signature):
    assert signature.faults == ("f1", "f2", "f3", "f4", "f5")
    assert signature.matrix() == [[1, 1, 0, 1, 1],   # ARR1: e1, e2, y1, y2
                                  [1, 0, 1, 1, 1],   # ARR2: e1, e3, y1, y2
                                  [0, 1, 1, 1, 1]]   # ARR3: e2, e3, y1, y2
    assert signature.isolable("f1", "f2") and not signature.isolable("f4", "f5")
    assert signature.not_isolable_from("f4") == ["f5"]
    assert "ARR1" in signature.table() and "f5" in signature.table()


@pytest.mark.parametrize("alarmed, diagnosis, exact", [
    ({"ARR1", "ARR2"}, ["f1"], True),
    ({"ARR1", "ARR3"}, ["f2"], True),
    ({"ARR2", "ARR3"}, ["f3"], True),
    ({"ARR1", "ARR2", "ARR3"}, ["f4", "f5"], True),
    ({"ARR1"}, ["f1", "f2", "f4", "f5"], False),   # no column equals {ARR1}: consistent faults
    (set(), [], True),
])
def test_isolation_of_alarm_patterns(signature, alarmed, diagnosis, exact):
    d = isolate({a: a in alarmed for a in signature.arrs}, signature)
    assert d.diagnosis == diagnosis and d.exact == exact
    if diagnosis == ["f4", "f5"]:
        assert d.not_isolable == {"f4": ["f5"], "f5": ["f4"]}
        assert "f4 cannot be isolated from f5" in d.note


def test_subset_of_arrs_changes_isolability(friction_bundle):
    sig = FaultSignature.from_bundle(friction_bundle, ["ARR1", "ARR2"])
    # with ARR3 left out, f4 and f5 and (f1 vs f4) look alike
    d = isolate({"ARR1": True, "ARR2": True}, sig)
    assert d.diagnosis == ["f1", "f4", "f5"]
    assert d.not_isolable["f1"] == ["f4", "f5"]
    assert isolate({"ARR1": True, "ARR2": False}, sig).diagnosis == ["f2"]
    assert sig.undetectable() == []
    assert FaultSignature.from_bundle(friction_bundle, ["ARR1"]).undetectable() == ["f3"]


def test_no_single_fault_explains_the_alarms():
    e = A.sig("y", 0)
    b = ArrBundle(system="s", method="m", signals=[{"name": "y", "role": "output"}], parameters=[], constants={},
                  arrs=[Arr(name="R1", equations=["a"], expr=e, faults=["fa"]),
                        Arr(name="R2", equations=["b"], expr=e, faults=["fb"])])
    d = isolate({"R1": True, "R2": True}, FaultSignature.from_bundle(b))
    assert d.diagnosis == [] and "several faults" in d.note


@given(st.data())
def test_every_fault_is_in_the_diagnosis_of_its_own_signature(data):
    """Property: for any signature matrix, the pattern a fault produces diagnoses that fault."""
    n_arrs = data.draw(st.integers(1, 4))
    faults = [f"f{i}" for i in range(data.draw(st.integers(1, 5)))]
    arrs = [Arr(name=f"R{j}", equations=["e"], expr=A.sig("y", 0),
                faults=sorted(data.draw(st.sets(st.sampled_from(faults))))) for j in range(n_arrs)]
    b = ArrBundle(system="s", method="m", signals=[{"name": "y", "role": "output"}], parameters=[], constants={},
                  arrs=arrs)
    sig = FaultSignature.from_bundle(b, faults=faults)
    for f in faults:
        d = isolate({a: a in sig.sensitive[f] for a in sig.arrs}, sig)
        if sig.sensitive[f]:
            assert f in d.diagnosis and d.exact
            assert set(d.not_isolable.get(f, [])) == {g for g in faults if g != f and sig.sensitive[g] == sig.sensitive[f]}
        else:
            assert d.diagnosis == [] and f in d.note


def test_a_reacting_arr_narrows_an_inexact_pattern(signature):
    """{ARR1} alone alarms (no column equals it: f1, f2, f4, f5 are consistent). ARR2 did not alarm but
    reacts: {ARR1, ARR2} is f1's column. An exact match is never changed by reactions."""
    alarms = {"ARR1": True, "ARR2": False, "ARR3": False}
    d = isolate(alarms, signature, react=["ARR2"])
    assert d.diagnosis == ["f1"] and not d.exact and d.reacting == ["ARR2"]
    assert d.consistent == ["f1", "f2", "f4", "f5"] and "react (ARR2" in d.note
    # ARR2 and ARR3 react: contained in the columns of f4 and f5 only
    assert isolate(alarms, signature, react=["ARR2", "ARR3"]).diagnosis == ["f4", "f5"]
    exact = isolate({"ARR1": True, "ARR2": True, "ARR3": False}, signature, react=["ARR3"])
    assert exact.diagnosis == ["f1"] and exact.exact and exact.reacting == []


def test_reacting_is_a_persistent_shift_not_a_peak():
    import numpy as np

    from rpinn.elimination.fdi.isolation import reacting

    rng = np.random.default_rng(0)
    n = 2000
    t = np.arange(n) * 0.01
    noise = {k: rng.standard_normal(n) for k in ("shift", "peak", "quiet")}
    z = {"shift": noise["shift"] + np.where(t >= 10, 3.0, 0.0),            # 3 sigma from t = 10 on
         "peak": noise["peak"] + np.where((t >= 10) & (t < 10.2), 50.0, 0.0),  # a 20-sample spike
         "quiet": noise["quiet"]}
    valid = {k: np.ones(n, dtype=bool) for k in z}
    med = {k: 0.674 for k in z}                                             # median |N(0, 1)|
    assert reacting(z, valid, t, 10.0, med) == ["shift"]
    assert reacting(z, valid, t, None, med) == []
    assert reacting(z, {k: t < 10.3 for k in z}, t, 10.0, med) == []       # too few samples after
