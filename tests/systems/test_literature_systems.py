"""The bundled literature systems load, cite their source and have the expected structure."""
from __future__ import annotations

import pytest

from rpinn.elimination.structural import analyse
from rpinn.systems import bundled, load

# (name, redundancy, number of MSOs); three-tank: Frisk, Krysander, Jung (2017)
EXPECTED = [("three_tank", 2, 6), ("dc_motor", 2, 3), ("two_compartment", 1, 1)]


@pytest.mark.parametrize("name, phi, n_msos", EXPECTED)
def test_literature_system(name, phi, n_msos):
    assert name in bundled()
    model = load(name)
    assert model.source.strip(), f"{name}.yaml must cite its source"
    report = analyse(model)
    assert report.redundancy == phi and len(report.msos) == n_msos


def test_dc_motor_faults_cover_every_sensor():
    model = load("dc_motor")
    assert set(model.faults.values()) >= {"yi", "yw", "yT", "e1"}


# ----------------------------------------------------------------------------- the learning zoo
# docs/zoo.md; bench/learning_zoo.py fits each of them. Every relation of every method (the golden
# bundles, tests/golden/<system>/<method>.json) must vanish on the model's own noise-free simulated
# trajectory: at sample times t_k the jets of the outputs come from the simulated states through
# the model equations (order by order, 30-digit arithmetic), the input jets from the input signal.
ZOO = ["lotka_volterra", "pk_two_step", "pk_two_smooth", "duffing", "van_der_pol", "fitzhugh_nagumo",
       "sir_scaled", "three_tank_pumps", "kinetics_abc", "two_mass_spring", "rlc_nonlinear",
       "dc_motor", "three_tank", "two_compartment",
       # added 2026-12-22 (session 6): an autonomous limit cycle, a rational rate with a step input, a
       # velocity-only sensor, a chaotic record, a rational functional response, a physiological model
       "brusselator", "chemostat_monod", "mass_spring_damper", "lorenz", "rosenzweig_macarthur", "bergman_minimal"]
# (name, redundancy, number of MSOs) of the zoo's new models
ZOO_STRUCTURE = [("lotka_volterra", 1, 1), ("pk_two_step", 1, 1), ("pk_two_smooth", 1, 1), ("duffing", 1, 1),
                 ("van_der_pol", 1, 1), ("fitzhugh_nagumo", 1, 1), ("sir_scaled", 1, 1),
                 ("three_tank_pumps", 2, 7), ("kinetics_abc", 1, 1), ("two_mass_spring", 1, 1),
                 ("rlc_nonlinear", 1, 1), ("brusselator", 1, 1), ("chemostat_monod", 1, 1),
                 ("mass_spring_damper", 1, 1), ("lorenz", 1, 1), ("rosenzweig_macarthur", 1, 1),
                 ("bergman_minimal", 1, 1)]
DIGITS = 30


@pytest.mark.parametrize("name, phi, n_msos", ZOO_STRUCTURE)
def test_zoo_structure(name, phi, n_msos):
    model = load(name)
    assert model.source.strip() and model.description.strip(), f"{name}.yaml: source and description"
    measured = {str(e).strip() for e in model.outputs.values()}
    assert not set(model.states) <= measured, f"{name}: not every state may be measured"
    report = analyse(model)
    assert report.redundancy == phi and len(report.msos) == n_msos


def _input_jets(spec, t, top):
    """Jets of an input signal at time t (piecewise-constant kinds: zero derivatives)."""
    import sympy as sp
    kind = spec["kind"]
    s = sp.Symbol("t")
    if kind == "sine":
        f = spec["offset"] + spec["amplitude"] * sp.sin(2 * sp.pi * spec["frequency"] * s + spec["phase"])
    elif kind == "chirp":
        k = (spec["f1"] - spec["f0"]) / spec["duration"]
        f = spec["offset"] + spec["amplitude"] * sp.sin(2 * sp.pi * (spec["f0"] * s + k * s * s / 2))
    else:
        return None
    return [sp.N(sp.diff(f, s, j).subs(s, sp.Float(repr(float(t)), DIGITS)), DIGITS) for j in range(top + 1)]


def _trajectory_point(model, run, k, top):
    """Parameters, constants and every jet up to ``top`` at sample ``k`` of a simulated run."""
    import sympy as sp

    from rpinn.elimination.jets import constant, jet, prolong

    F = lambda v: sp.Float(repr(float(v)), DIGITS)  # noqa: E731
    vals = {constant(c): F(v) for c, v in model.constants.items()}
    vals.update({constant(p): F(v) for p, v in run.meta["parameters"].items()})
    vals.update({jet(s, 0): F(run.clean[s][k]) for s in model.states})
    free = [z for z in model.algebraic if z in run.meta["inputs"]]   # given as signals (e.g. a load)
    for u in tuple(model.inputs) + tuple(free):
        jets = _input_jets(run.meta["inputs"][u], run.t[k], top + 1)
        jets = jets or [F(run.clean[u][k])] + [sp.Integer(0)] * (top + 1)
        vals.update({jet(u, j): v for j, v in enumerate(jets)})
    determined = [z for z in model.algebraic if z not in free]
    ders = {e.name: prolong(e.residual, model.signals, top) for e in model.equations}
    for level in range(top + 1):
        unknowns = ([jet(s, level + 1) for s in model.states] + [jet(z, level) for z in determined]
                    + [jet(y, level) for y in model.outputs])
        eqs = [sp.expand(ders[e.name][level].xreplace(vals)) for e in model.equations]
        A, b = sp.linear_eq_to_matrix(eqs, unknowns)   # the model's trajectory jets: one linear solve
        sol = A.LUsolve(b)
        vals.update({u: sp.N(v, DIGITS) for u, v in zip(unknowns, sol)})
    return vals


def _helper_symbols(model, vals):
    """Jet and constant values keyed by the symbols of ``helpers.ast_to_sympy``."""
    import sympy as sp

    from rpinn.elimination.jets import split
    out = {}
    for sym, v in vals.items():
        name, k = split(sym)
        if name in model.parameters:
            out[sp.Symbol(f"par_{name}")] = v
        elif name in model.constants:
            out[sp.Symbol(f"const_{name}")] = v
        else:
            out[sp.Symbol(f"{name}_{k}")] = v
    return out


@pytest.mark.parametrize("name", ZOO)
def test_zoo_arrs_vanish_on_the_simulated_trajectory(name):
    import sympy as sp

    from helpers import ALL_METHODS, ast_to_sympy, golden
    from rpinn.elimination.jets import jet
    from rpinn.elimination.simulation import simulate

    model = load(name)
    run = simulate(model, snr_db=None)
    arrs = [(m, a) for m in ALL_METHODS for a in golden(name, m)["arrs"]]
    exprs = [(m, a["name"], sp.expand(ast_to_sympy(a["expr"]))) for m, a in arrs]
    top = max(max(a.get("orders", {}).values(), default=0) for _, a in arrs)
    n = len(run.t)
    for k in (n // 3, (2 * n) // 3):
        point = _trajectory_point(model, run, k, top)
        for y in model.outputs:   # the jets start on the simulated outputs
            assert abs(float(point[jet(y, 0)]) - run.clean[y][k]) <= 1e-9 * (1 + abs(run.clean[y][k]))
        vals = _helper_symbols(model, point)
        for method, arr, expr in exprs:
            terms = [t.xreplace(vals) for t in sp.Add.make_args(expr)]
            scale = sum(abs(t) for t in terms)
            assert scale > 0
            assert abs(sp.Add(*terms)) / scale < 1e-12, f"{name}/{method}/{arr} at t = {run.t[k]}"
        # the check can fail: one parameter 1 % off leaves a residual far above rounding
        for method, arr, expr in exprs[:1]:
            p = sorted(str(s)[4:] for s in expr.free_symbols if str(s).startswith("par_"))[0]
            moved = dict(vals)
            moved[sp.Symbol(f"par_{p}")] = vals[sp.Symbol(f"par_{p}")] * sp.Float("1.01", DIGITS)
            terms = [t.xreplace(moved) for t in sp.Add.make_args(expr)]
            assert abs(sp.Add(*terms)) / sum(abs(t) for t in terms) > 1e-8, f"{name}/{arr}: insensitive to {p}"
