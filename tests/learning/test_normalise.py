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
