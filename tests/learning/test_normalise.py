"""Normalised relations and the reduced solve (learning/normalise.py).

FitzHugh–Nagumo with only v measured (FitzHugh 1961; the parameter-estimation benchmark of
Ramsay, Hooker, Campbell & Cao, JRSS-B 69, 2007, with a = b = 0.2, c = 3): its
input-output relation (our elimination of w)
``3c y'' + 3c² y² y' + 3b y' - 3c² y' + bc y³ - 3bc y + 3c y - 3ac = 0``
has a parameter in every term, so ``b = c = 0`` zeroes it: an un-normalised
least-squares fit slides there (issue 11). Divided by the coefficient of ``y''``
it cannot.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.integrate import solve_ivp

from rpinn.elimination import arr as A
from rpinn.learning.normalise import Normaliser, reduced_solve
from rpinn.learning.polynomial import Polynomials

TRUE = {"a": 0.2, "b": 0.2, "c": 3.0}
BOUNDS = {"a": (-10.0, 10.0), "b": (-10.0, 10.0), "c": (0.0, 100.0)}


def fhn_arr():
    y, y1, y2 = A.sig("y", 0), A.sig("y", 1), A.sig("y", 2)
    a, b, c, n = A.par("a"), A.par("b"), A.par("c"), A.num
    return A.add(A.mul(n(3), c, y2), A.mul(n(3), A.pow_(c, 2), A.pow_(y, 2), y1), A.mul(n(3), b, y1),
                 A.mul(n(-3), A.pow_(c, 2), y1), A.mul(b, c, A.pow_(y, 3)), A.mul(n(-3), b, c, y),
                 A.mul(n(3), c, y), A.mul(n(-3), a, c))


def fhn_jets():
    a, b, c = TRUE["a"], TRUE["b"], TRUE["c"]
    f = lambda t, s: [c * (s[0] - s[0] ** 3 / 3 + s[1]), -(s[0] - a + b * s[1]) / c]
    t = np.linspace(0, 20, 801)
    s = solve_ivp(f, (0, 20), [-1.0, 1.0], t_eval=t, rtol=1e-12, atol=1e-12).y
    v, w = s
    dv = c * (v - v ** 3 / 3 + w)
    dw = -(v - a + b * w) / c
    d2v = c * (dv - v ** 2 * dv + dw)
    return {"y": torch.tensor(np.stack([v, dv, d2v]))}


def test_the_normaliser_is_the_leading_single_parameter_coefficient():
    n = Normaliser(fhn_arr(), {})
    assert not n.trivial and n.coef == {(("c", 1),): 3.0}
    assert n.monomial == ((("y", 2), 1),) and "y''" in n.text


def test_a_parameter_free_coefficient_keeps_the_relation():
    e = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.par("b"), A.sig("u", 0)))
    n = Normaliser(e, {})
    assert n.trivial and n.value({"a": 5.0, "b": 2.0}) == 1.0


@pytest.mark.parametrize("factor", [0.5, 1.5])
def test_reduced_solve_recovers_fhn_from_half_off_guesses(factor):
    e = fhn_arr()
    poly = Polynomials([e], {})
    jets = fhn_jets()
    F = poly.forms(jets)
    w = torch.full(F.shape[1:], 1.0 / F.shape[1], dtype=torch.float64)
    start = {k: v * factor for k, v in TRUE.items()}
    p = reduced_solve(poly, [Normaliser(e, {})], [1.0], F, w, start, BOUNDS, ["a", "b", "c"])
    for k, v in TRUE.items():
        assert abs(p[k] - v) < 1e-5 * max(1.0, abs(v)), (k, p[k])


def test_without_the_normaliser_the_fit_collapses():
    """The guard is what prevents the collapse: with a unit normaliser the same solve goes to b = c = 0."""
    e = fhn_arr()
    poly = Polynomials([e], {})
    F = poly.forms(fhn_jets())
    w = torch.full(F.shape[1:], 1.0 / F.shape[1], dtype=torch.float64)
    unit = Normaliser(A.add(A.sig("y", 0), A.num(1)), {})       # a trivial (constant) normaliser
    start = {k: v * 0.5 for k, v in TRUE.items()}
    p = reduced_solve(poly, [unit], [1.0], F, w, start, BOUNDS, ["a", "b", "c"])
    assert abs(p["c"]) < 1e-3 or abs(p["b"]) < 1e-3


def small_free_term(noise=0.02):
    """``v - a y' - a b y = 0`` on ``y' = -b y + v/a`` (a = 100, b = 3, y(0) = 1, v = sin t), with
    noise on ``y'``: the two parameter terms are of size ~3 and nearly cancel, the parameter-free
    term ``v`` is ~1/300 of them (as the input terms of three_tank_torricelli's relation)."""
    a0, b0 = 100.0, 3.0
    t = np.linspace(0, 3, 601)
    forced = lambda t: (np.sin(t) * b0 - np.cos(t)) / (a0 * (1 + b0 ** 2))
    y = (1 - forced(0)) * np.exp(-b0 * t) + forced(t)
    dy = -b0 * y + np.sin(t) / a0
    rng = np.random.default_rng(0)
    jets = {"y": torch.tensor(np.stack([y, dy + noise * rng.standard_normal(t.size)])),
            "v": torch.tensor(np.sin(t))[None]}
    e = A.add(A.sig("v", 0), A.mul(A.num(-1), A.par("a"), A.sig("y", 1)),
              A.mul(A.num(-1), A.par("a"), A.par("b"), A.sig("y", 0)))
    return e, jets, {"a": a0, "b": b0}


@pytest.mark.parametrize("factor", [0.5, 1.5])
def test_a_free_coefficient_small_on_the_data_is_replaced_by_the_largest_term(factor):
    """With the parameter-free normaliser (the data-free choice) the solve slides towards a = 0
    (the noise of the large terms outweighs the small free one); re-chosen on the data (the largest
    one-monomial term) it recovers a and b."""
    e, jets, true = small_free_term()
    poly = Polynomials([e], {})
    F = poly.forms(jets)
    w = torch.full(F.shape[1:], 1.0 / F.shape[1], dtype=torch.float64)
    bounds = {"a": (0.0, 1e4), "b": (0.0, 1e3)}
    start = {k: v * factor for k, v in true.items()}
    n = Normaliser(e, {})
    assert n.trivial                                               # the data-free rank: coefficient of v
    old = reduced_solve(poly, [n], [1.0], F, w, start, bounds, ["a", "b"])
    assert old["a"] < 0.2 * true["a"]
    assert n.choose_on(jets, start) and not n.trivial and n.monomial != ((("v", 0), 1),)
    new = reduced_solve(poly, [n], [1.0], F, w, start, bounds, ["a", "b"])
    assert abs(new["a"] / true["a"] - 1) < 0.2 and abs(new["b"] / true["b"] - 1) < 0.01


def test_a_free_coefficient_that_is_the_largest_term_is_kept():
    """``y' + a y - b u`` keeps its parameter-free normaliser where ``y'`` is its largest term, and
    takes ``a`` (of ``y``) where ``a y`` is."""
    e = A.add(A.sig("y", 1), A.mul(A.par("a"), A.sig("y", 0)), A.mul(A.num(-1), A.par("b"), A.sig("u", 0)))
    t = torch.linspace(0, 1, 101, dtype=torch.float64)
    jets = {"y": torch.stack([torch.sin(t), 10 * torch.cos(t)]), "u": torch.sin(t)[None]}
    n = Normaliser(e, {})
    assert not n.choose_on(jets, {"a": 1.0, "b": 1.0}) and n.trivial
    assert n.choose_on(jets, {"a": 100.0, "b": 1.0}) and n.coef == {(("a", 1),): 1.0}


def test_only_a_collapsed_relation_is_renormalised():
    """``ArrLoss.rechoose_collapsed``: on exact jets the residual at the true parameters is zero, far
    below the relation's parameter-free part ``v``, and the data-free normaliser stays; with the noisy
    jets at the collapsed start of the data-free solve (a = 10) the residual is as large as ``v``
    (the parameters explain nothing of it) and the relation is divided by the coefficient of its
    largest term instead (variable projection is then off: the relation is not affine any more)."""
    from rpinn.learning.loss import ArrLoss
    arr = lambda e: A.Arr(name="ARR1", equations=["e1"], expr=e)
    e, exact, true = small_free_term(noise=0.0)
    params = [{"name": n, "guess": v * 1.5, "bounds": [0, None]} for n, v in true.items()]
    loss = ArrLoss([arr(e)], {}, params, residual="sum_of_squares")
    assert loss.rechoose_collapsed(exact, true) == [] and loss.normalisers[0].trivial
    e, noisy, _ = small_free_term()
    loss = ArrLoss([arr(e)], {}, params, residual="sum_of_squares")
    assert loss.rechoose_collapsed(noisy, {"a": 10.0, "b": 3.05}) == ["ARR1"]
    assert not loss.normalisers[0].trivial and not loss.affine and loss.rechosen == ["ARR1"]
