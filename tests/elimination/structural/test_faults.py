"""Fault signature, detectability and single-fault isolability."""
from __future__ import annotations

from rpinn.elimination.structural.faults import fault_analysis


def test_signature_and_isolability():
    fa = fault_analysis({"f1": "e1", "f2": "e2", "f3": "e3", "f4": "e9"},
                        [("MSO1", ["e1", "e2"]), ("MSO2", ["e2", "e3"])])
    assert fa.signature == {"f1": ("MSO1",), "f2": ("MSO1", "MSO2"), "f3": ("MSO2",), "f4": ()}
    assert fa.detectable == ("f1", "f2", "f3") and fa.undetectable == ("f4",)
    # f1 is seen only by MSO1, which also sees f2: f1 cannot be told apart from f2
    assert fa.not_isolable == {"f1": ("f2",), "f2": (), "f3": ("f2",)}
    assert ("f2", "f1") in fa.isolable_pairs() and ("f1", "f2") not in fa.isolable_pairs()
    assert ("f1", "f4") in fa.isolable_pairs()      # an undetectable fault never masks another
    d = fa.to_dict()
    assert d["not_isolable_from"]["f3"] == ["f2"] and d["undetectable"] == ["f4"]


def test_two_faults_in_one_equation_are_never_isolable():
    fa = fault_analysis({"fa": "e1", "fb": "e1"}, [("MSO1", ["e1", "e2"])])
    assert fa.not_isolable == {"fa": ("fb",), "fb": ("fa",)}
