"""Structural identifiability from the ARRs against answers from the literature."""
from __future__ import annotations

import json

import pytest

from rpinn.elimination.arr import ArrBundle, FormatError
from rpinn.elimination.derive import derive
from rpinn.elimination.identifiability import assess
from rpinn.systems import load


def statuses(result) -> dict[str, str]:
    return {n: v["status"] for n, v in result.to_dict()["parameters"].items()}


def texts(result) -> list[str]:
    return [c["text"] for c in result.to_dict()["combinations"]]


def test_sir_scaled_prevalence_only_gamma_and_beta_over_K():
    # SIR observed through y = K*I: gamma and beta/K are identifiable, beta and K are not
    # (Eisenberg, Robertson, Tien, J. Theor. Biol. 324, 2013; Tuncer & Le, Math. Biosci. 299, 2018).
    r = assess(load("sir_scaled"))
    assert statuses(r) == {"beta": "non", "gamma": "globally", "K": "non"}
    combos = r.to_dict()["combinations"]
    assert [c["text"] for c in combos] == ["beta/K"]
    assert combos[0]["parameters"] == ["K", "beta"]
    assert combos[0]["numerator"] == {"par": "beta"} and combos[0]["denominator"] == {"par": "K"}


def test_two_compartment_central_elimination_is_globally_identifiable():
    # y'' + (a01+a21+a12) y' + a01 a12 y = u' + a12 u: the three coefficients give a12, then
    # a01, then a21 uniquely (Bellman & Astrom, Math. Biosci. 7, 1970).
    r = assess(load("two_compartment"))
    assert statuses(r) == {"a01": "globally", "a12": "globally", "a21": "globally"}
    assert texts(r) == []


def test_two_compartment_with_two_leaks_identifies_three_combinations():
    # Elimination from both compartments: only a01 + a21, a02 + a12 and a12*a21 are identifiable
    # (Cobelli & DiStefano, Am. J. Physiol. 239, 1980; Godfrey 1983, Ch. 6).
    r = assess(load("two_compartment_leaks"))
    assert set(statuses(r).values()) == {"non"}
    assert sorted(texts(r)) == ["a01 + a21", "a02 + a12", "a12*a21"]


def test_parameter_in_no_relation_is_not_identifiable():
    # c belongs to a compartment that never reaches the output (Cobelli & DiStefano 1980).
    r = assess(load("cascade_unobserved"))
    d = r.to_dict()["parameters"]
    assert d["c"] == {"status": "non", "proved": "appears in no relation", "in_arrs": []}
    assert d["a"]["status"] == "globally"


def test_llw1987_identifiable_functions():
    # StructuralIdentifiability.jl tutorial "Globally Identifiable Functions":
    # find_identifiable_functions(LLW1987) = p1 + p3, p2*p4, p1*p3; p1, p3 only locally (they can be
    # swapped), p2, p4 not identifiable (Lecourtier, Lamnabhi-Lagarrigue, Walter 1987).
    r = assess(load("llw1987"))
    assert statuses(r) == {"p1": "locally", "p2": "non", "p3": "locally", "p4": "non"}
    assert sorted(texts(r)) == ["p1 + p3", "p1*p3", "p2*p4"]
    assert "not globally" in r.to_dict()["parameters"]["p1"]["proved"]


@pytest.mark.parametrize("whole_model", [True, False])
def test_friction_drive_alpha_and_b1_identifiable(whole_model):
    # The R-PINN paper's friction drive: both unknowns are recovered (Sec. IV of the paper).
    r = assess(load("friction"), whole_model=whole_model)
    assert statuses(r) == {"alpha": "globally", "b1": "globally"}
    assert r.to_dict()["source"] == ("whole-model" if whole_model else "arrs")


def test_deterministic_and_json_serialisable():
    a = assess(load("llw1987"), seed=3).to_dict()
    b = assess(load("llw1987"), seed=3).to_dict()
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_bundle_carries_identifiability_and_round_trips():
    bundle = derive("sir_scaled")
    ident = bundle.identifiability
    assert ident["source"] == "arrs" and ident["parameters"]["gamma"]["status"] == "globally"
    back = ArrBundle.from_json(bundle.to_json())
    assert back.identifiability == ident
    assert derive("sir_scaled", mso=bundle.arrs[0].mso).identifiability is None
    bad = json.loads(bundle.to_json())
    bad["identifiability"]["parameters"]["gamma"]["status"] = "maybe"
    with pytest.raises(FormatError):
        ArrBundle.from_dict(bad)


def test_cli_text_and_json():
    from click.testing import CliRunner

    from rpinn.cli.main import cli
    out = CliRunner().invoke(cli, ["identifiability", "sir_scaled"])
    assert out.exit_code == 0, out.output
    assert "gamma  globally identifiable (proof:" in out.output
    assert "identifiable combinations: beta/K" in out.output
    out = CliRunner().invoke(cli, ["identifiability", "llw1987", "--format", "json"])
    assert out.exit_code == 0, out.output
    assert json.loads(out.output)["parameters"]["p2"]["status"] == "non"


def test_attach_holds_its_budget_even_in_one_long_step(monkeypatch):
    """For a large relation the bundle's identifiability section is computed in a child stopped at its
    budget: one step that
    cannot poll (summing the coefficients of SIWR's 209 349-term io-equation took ten minutes on a
    5 s budget) no longer holds up the derivation."""
    import time

    from rpinn.elimination import identifiability as ident
    from rpinn.elimination.derive import derive
    from rpinn.elimination.runner import forking
    from rpinn.systems import load
    if not forking():
        pytest.skip("no fork here")
    bundle = derive(load("two_compartment"), "derivation")
    monkeypatch.setattr(ident, "assess", lambda *a, **k: time.sleep(30))
    monkeypatch.setattr(ident, "FORK_TERMS", 0)  # as for a large relation
    ident._CACHE.clear()
    t = time.perf_counter()
    got = ident.attach(load("two_compartment"), bundle, budget_seconds=0.5)
    assert time.perf_counter() - t < 3
    assert "exceeded 0.5 s (stopped)" in got["error"]
