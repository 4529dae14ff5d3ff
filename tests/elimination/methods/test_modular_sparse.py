"""Ben-Or–Tiwari's root step by one chirp transform (modular_sparse._Chirp)."""
from __future__ import annotations

import flint
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination.methods import interpolation as I
from rpinn.elimination.methods import modular_sparse as MS

P = I.PRIMES[0]
OMEGA = 3  # any unit: the transform does not need a primitive root, only distinct powers below B


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=20, max_value=3000).flatmap(
    lambda B: st.tuples(st.just(B), st.sets(st.integers(min_value=0, max_value=B - 1), min_size=1, max_size=60))))
def test_the_chirp_finds_exactly_the_exponents_of_the_roots(case):
    B, exps = case
    ctx = flint.fmpz_mod_poly_ctx(P)
    lam = ctx([1])
    for e in exps:
        lam = lam * ctx([-pow(OMEGA, e, P) % P, 1])
    chirp = MS._Chirp(OMEGA, B, lam.degree(), ctx)
    assert chirp.zeros(lam) == sorted(exps)
    # FLINT's root finding agrees
    assert sorted(int(r) for r, _m in lam.roots()) == sorted(pow(OMEGA, e, P) for e in exps)


def test_root_finding_and_the_chirp_give_the_same_relation(monkeypatch):
    """Above CHIRP_LIMIT the roots come from FLINT's root finding and a table of ω^e: the same relation."""
    from rpinn.elimination.methods import Budget, EliminationProblem, Interpolation
    from rpinn.elimination.structural import msos_of
    from rpinn.systems import load
    model = load("rosenzweig_macarthur")
    m = msos_of(model)[0]
    problem = EliminationProblem(model, m.name, tuple(m.equations), m.plan)
    chirp = Interpolation(engine="modular").eliminate(problem, Budget(seconds=60))
    monkeypatch.setattr(MS, "CHIRP_LIMIT", 0)
    roots = Interpolation(engine="modular").eliminate(problem, Budget(seconds=60))
    assert roots == chirp
