"""Shared eliminant clean-up (:mod:`rpinn.elimination.methods.factors`): the content over the parameters."""
from __future__ import annotations

import sympy as sp

from rpinn.elimination.methods.factors import without_coefficient_content
from rpinn.elimination.ring import Ring

x, y, k1, k3, k4, k5 = sp.symbols("x y k1 k3 k4 k5")
RING = Ring([x, y, k1, k3, k4, k5])
JETS = {0, 1}


def test_the_content_in_the_parameters_is_divided_out():
    core = x * y * k1 + k3 * y**2 - x + 7
    poly = RING.from_sympy(sp.expand(k3**3 * (k4 + k5) ** 2 * (k1 + k3) * core))
    out = without_coefficient_content(RING, poly, JETS)
    assert sp.expand(RING.to_sympy(out) - core) == 0


def test_a_polynomial_without_content_is_unchanged_and_jets_are_never_divided_out():
    poly = RING.from_sympy(sp.expand((x + k1) * (x * y - k4) * (y + k5)))
    assert without_coefficient_content(RING, poly, JETS) == poly
    only_params = RING.from_sympy(sp.expand((k4 + k5) ** 2 * k1))
    assert without_coefficient_content(RING, only_params, JETS) == only_params



def test_derivation_takes_the_cheaper_of_two_linear_pivots_before_the_causal_order():
    # p is linear in v and in x, both with a leading coefficient that depends on jets; q is cubic
    # in v but linear in x: eliminating x first forms len(p)*len(q) products, v first len(p)^3*len(q)
    from rpinn.elimination.methods.derivation import Derivation

    v, xx, s = sp.symbols("v xx s")
    ring = Ring([v, xx, s])
    p = ring.from_sympy((xx + s) * v + xx * s + 1)
    q = ring.from_sympy(v**3 + s * xx + s**2)
    rank = {(0, "v"): 0, (0, "xx"): 1, (1, "v"): 2, (1, "xx"): 3}   # the causal order prefers v
    chosen, pivot = Derivation._choose(ring, [p, q], {0, 1}, [v, xx], rank, {0, 1, 2})
    assert (chosen, pivot) == (xx, 0)


def test_the_pruner_drops_powers_of_a_jet_that_is_non_zero_on_the_trajectories():
    # two eliminants sharing x5^2 have an identically zero resultant in x5 (the CRN's MSO2)
    from rpinn.elimination.budget import Clock
    from rpinn.elimination.methods import Budget, EliminationProblem
    from rpinn.elimination.methods.derivation import Pruner
    from rpinn.elimination.methods.system import prolonged_system
    from rpinn.elimination.structural import msos_of
    from tests.helpers import load_bench_or_bundled

    model = load_bench_or_bundled("crn")
    mso = {m.name: m for m in msos_of(model)}["MSO4"]
    problem = EliminationProblem(model, mso.name, tuple(mso.equations), mso.plan)
    clock = Clock(Budget(seconds=30), "test")
    system = prolonged_system(problem, clock)
    ring = Ring(system.unknown_jets + system.known_jets + system.coefficients)
    jets = {ring.index[s] for s in system.unknown_jets + system.known_jets}
    pruner = Pruner(ring, model, system, jets, clock)
    u, y = system.unknown_jets[0], system.known_jets[0]
    core = ring.from_sympy(sp.expand(u * y + 3 * y**2 - u))
    q = ring.from_sympy(sp.expand(u**2 * y**3 * ring.to_sympy(core)))
    assert pruner.monomial_part(q) == core
    assert pruner.monomial_part(core) == core
