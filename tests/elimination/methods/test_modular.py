"""The modular engine of interpolation (Lie-derivative projection over GF(p)) and the scaling symmetries."""
from __future__ import annotations

import functools
from pathlib import Path

import pytest

from rpinn.elimination.arr import EliminationError
from rpinn.elimination.methods import Budget, Derivation, EliminationProblem, Interpolation
from rpinn.elimination.methods import interpolation as I
from rpinn.elimination.methods import modular_scaling as S
from rpinn.elimination.methods.modular import LieProjection
from rpinn.elimination.model import load_model
from rpinn.elimination.structural import msos_of
from rpinn.systems import load

#: a rational right-hand side, a known constant, an input and a rational output gain
RATIONAL = """
name: rational_gain
states: [x1, x2]
inputs: [u]
outputs: {y: x1/2}
constants: {c: 3}
parameters: [a, b, k]
equations:
  e1: der(x1) = -a*x1/(k + x1) + c*x2 + u
  e2: der(x2) = -b*x2 + x1
"""


@functools.lru_cache(maxsize=None)
def problem(system, mso="MSO1"):
    model = load_model(RATIONAL) if system == "rational" else load(system)
    m = {m.name: m for m in msos_of(model)}[mso]
    return EliminationProblem(model, m.name, tuple(m.equations), m.plan)


@pytest.mark.parametrize("system", ["two_compartment", "sir_scaled", "enzyme_mm", "rosenzweig_macarthur",
                                    "bergman_minimal", "lorenz", "rational"])
def test_the_modular_engine_gives_the_symbolic_relation(system):
    p = problem(system)
    method = Interpolation(engine="modular")
    got = method.eliminate(p, Budget(seconds=60))
    assert got == Derivation().eliminate(p, Budget(seconds=60))
    assert method.points > 2


def test_the_engine_is_recorded():
    from rpinn.elimination.derive import derive
    bundle = derive(load("two_compartment"), Interpolation(engine="modular"))
    assert bundle.provenance["method"] == "interpolation"
    assert bundle.provenance["options"]["engine"] == "modular"


def test_a_dae_is_refused_with_a_clear_message():
    with pytest.raises(EliminationError, match=r"the modular engine needs an explicit ODE with one output.*"
                       r"engine='derivation'"):
        Interpolation(engine="modular").eliminate(problem("friction", "MSO2"))


def test_the_relation_mod_p_vanishes_on_the_variety():
    p = problem("rosenzweig_macarthur")
    params = sorted(p.model.parameters)
    from rpinn.elimination.budget import Clock
    lie = LieProjection(p, params, Clock(Budget(seconds=10), "test"))
    prime = I.MODULAR_PRIMES[0]
    theta = tuple(range(3, 3 + len(params)))
    rel = lie.relation(theta, prime)
    assert len(rel) > 3
    # at random states (and the output jets they give) the relation is zero mod p; a perturbed one is not
    import flint
    N, D = lie.N, lie.D
    import random
    for seed in range(3):
        rng = random.Random(100 + seed)
        ctx = flint.nmod_mpoly_ctx.get(tuple(f"v{i}" for i in range(lie.nx + lie.nu + lie.nc + lie.np)),
                                       modulus=prime, ordering="lex")
        xs = [rng.randrange(1, prime) for _ in range(lie.nx + lie.nu + lie.nc)]
        full = xs + list(theta)
        d = int(ctx.from_dict({tuple(m): int(c) for m, c in zip(D.monoms(), D.coeffs())})(*full))
        ys = [int(ctx.from_dict({tuple(m): int(c) for m, c in zip(Nk.monoms(), Nk.coeffs())})(*full))
              * pow(d, -ek, prime) % prime for Nk, ek in zip(N, lie.e)]
        ys = [y * pow(lie.gl, -1, prime) % prime for y in ys]  # the Lie derivatives are of gl*y
        vals = ys + xs[lie.nx:]  # y-jets, input jets, constants: the key order of the relation

        def value(r):
            tot = 0
            for expo, c in r.items():
                t = c
                for v, k in zip(vals, expo):
                    t = t * pow(v, k, prime) % prime
                tot += t
            return tot % prime

        assert value(rel) == 0
        wrong = dict(rel)
        first = next(iter(wrong))
        wrong[first] = (wrong[first] + 1) % prime
        assert value(wrong) != 0


def test_scalings_of_siwr_are_time_and_the_output_gain():
    model = load_model(str(__import__("pathlib").Path(__file__).parents[3] / "bench" / "models" / "siwr.yaml"))
    m = msos_of(model)[0]
    p = EliminationProblem(model, m.name, tuple(m.equations), m.plan)
    params = sorted(model.parameters)
    sym = S.scalings(p, params, prefer=I._occurrences(model, p, params))
    assert len(sym.basis) == 2
    assert sorted(params[j] for j in sym.fixed) == ["k", "mu"]
    rates = {"a", "bi", "bw", "gam", "mu", "xi"}
    time = next(v for v in sym.basis if v["mu"] != 0)
    assert {q for q in params if time[q] != 0} == rates and len({time[q] for q in rates}) == 1


def test_a_model_without_symmetry_fixes_nothing():
    p = problem("lorenz")
    assert S.scalings(p, sorted(p.model.parameters)).fixed == []


def test_a_wrong_weight_is_caught(monkeypatch):
    original = S.Scalings.jet_weight

    def skewed(self, v, sym):  # pretend the output's derivatives weigh one more than they do
        w = original(self, v, sym)
        return w + 1 if sym.name.endswith("'") else w

    monkeypatch.setattr(S.Scalings, "jet_weight", skewed)
    with pytest.raises(EliminationError, match="failed its exact check"):
        Interpolation(engine="modular").eliminate(problem("two_compartment"))


def test_a_budget_failure_says_how_large_the_relation_is():
    from rpinn.elimination.arr import BudgetExceededError
    with pytest.raises(BudgetExceededError, match=r"more than 12 specialised eliminations needed; at a specialised "
                       r"parameter point the relation has \d+ monomials in the signal jets \(total degree \d+\)"):
        Interpolation(engine="modular", max_points=12).eliminate(problem("rosenzweig_macarthur"))


def test_a_first_point_out_of_time_says_so():
    from rpinn.elimination.arr import BudgetExceededError
    with pytest.raises(BudgetExceededError, match="not even the relation at one specialised parameter point"):
        Interpolation(engine="modular").eliminate(problem("rosenzweig_macarthur"), Budget(seconds=1e-9))


# -- the engine's plan: a symbolic prefix over Z, then planned steps at each point -------------------------

SIWR = Path(__file__).resolve().parents[3] / "bench" / "models" / "siwr.yaml"


def siwr_problem():
    model = load_model(SIWR)
    m = msos_of(model)[0]
    return EliminationProblem(model, m.name, tuple(m.equations), m.plan)


def test_siwr_plan_eliminates_three_states_over_z_and_needs_no_factorisation():
    """SIWR (bench/models/siwr.yaml): I, W and R go over Z with symbolic parameters in well under a
    second; the last resultant, at a point, has only extraneous factors free of y''' and y'''' (the
    gcd pruning), so no factorisation is needed and 62-bit primes can be used."""
    from rpinn.elimination.budget import Clock
    from rpinn.elimination.methods.modular import ModularOracle
    params = sorted(load_model(SIWR).parameters)
    oracle = ModularOracle(siwr_problem(), params, Clock(Budget(seconds=60), "t"), 100)
    plan = oracle.engine.plan
    assert plan.done == 3 and len(plan.steps) == 1
    assert [pr.mode for pr in plan.steps[0][3]] == ["gcd"]
    assert oracle.primes == I.PRIMES  # 62-bit


def test_the_planned_steps_give_the_factored_relation_at_every_point():
    """At random points the planned relation equals the one of the old path (every resultant factored,
    the factors that vanish on the model kept), up to a scalar."""
    import random

    from rpinn.elimination.budget import Clock
    p = I.MODULAR_PRIMES[0]
    params = sorted(load_model(SIWR).parameters)
    lie = LieProjection(siwr_problem(), params, Clock(Budget(seconds=60), "t"))
    lie.analyse()
    rng = random.Random(5)
    for _ in range(3):
        theta = tuple(rng.randrange(2, p) for _ in params)
        got = lie.relation(theta, p)
        # the old path: every state at the point, every resultant factored and pruned
        eqs = [lie._specialise(lie._to_mod(q, p), theta) for q in lie.eqs_z]
        pts = lie._variety_points(theta, p, 2, random.Random(9))
        alive = eqs
        for i in lie.plan.order:
            occ = [q for q in alive if int(q.degrees()[i]) > 0]
            piv = min(occ, key=lambda q: (int(q.degrees()[i]), len(q)))
            alive = [q for q in alive if int(q.degrees()[i]) == 0] + \
                [lie._prune(q.resultant(piv, lie.names[i]), pts) for q in occ if q is not piv]
        assert len(alive) == 1
        a, b = lie.nx, lie.nx + lie.nu + lie.nc
        base = b + lie.np
        ref = {tuple(int(v) for v in m[base:]) + tuple(int(v) for v in m[a:b]): int(c)
               for m, c in zip(alive[0].monoms(), alive[0].coeffs())}
        assert set(ref) == set(got)
        k = next(iter(ref))
        scale = got[k] * pow(ref[k], -1, p) % p
        assert all(got[m] == ref[m] * scale % p for m in ref)


def test_parallel_points_give_the_same_relation():
    p = problem("rosenzweig_macarthur")
    one = Interpolation(engine="modular", workers=1).eliminate(p, Budget(seconds=60))
    two = Interpolation(engine="modular", workers=2).eliminate(p, Budget(seconds=60))
    assert one == two == Derivation().eliminate(p, Budget(seconds=60))


def test_the_exact_vanishing_check_catches_one_wrong_coefficient():
    """The integer-arithmetic check of the interpolated table (used instead of sympy on 10^5 terms)."""
    prob = problem("rosenzweig_macarthur")
    method = Interpolation(engine="modular", workers=1)
    captured = {}
    real = I._check

    def spy(poly, oracle, params_, rng, model):
        captured.update(poly=poly, oracle=oracle, params=params_, model=model)
        return real(poly, oracle, params_, rng, model)

    I._check = spy
    try:
        method.eliminate(prob, Budget(seconds=60))
    finally:
        I._check = real
    poly, oracle = captured["poly"], captured["oracle"]
    assert I._vanishes_exactly(poly, oracle, captured["params"], captured["model"], seed=7, points=2) is True
    m = max(poly, key=lambda k: len(poly[k]))
    mu = next(iter(poly[m]))
    bad = {k: dict(v) for k, v in poly.items()}
    bad[m][mu] += 1
    assert I._vanishes_exactly(bad, oracle, captured["params"], captured["model"], seed=7, points=2) is False
