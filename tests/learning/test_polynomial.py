"""The monomial basis of the ARRs, checked against the same independent numpy evaluation as the compiler."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination import arr as A
from rpinn.elimination.arr import FormatError
from rpinn.learning.compiler import parameter_degree
from rpinn.learning.loss import ArrLoss
from rpinn.learning.polynomial import Polynomials, TooLarge, expand

from test_compiler import CONSTS, PARS, SIGS, exprs, numpy_eval, random_point


def _torch(jets, params):
    return ({k: torch.tensor(v, dtype=torch.float64) for k, v in jets.items()},
            {k: torch.tensor(v, dtype=torch.float64) for k, v in params.items()})


@settings(max_examples=60, deadline=None)
@given(st.lists(exprs, min_size=1, max_size=3), st.integers(0, 2**31 - 1))
def test_basis_matches_numpy(relations, seed):
    # several relations share one monomial table; every one must equal its own numpy value
    rng = np.random.default_rng(seed)
    jets, params = random_point(rng)
    poly = Polynomials(relations, CONSTS)
    tj, tp = _torch(jets, params)
    got = poly.residuals(poly.forms(tj), tp)
    for expr, g in zip(relations, got):
        want = np.broadcast_to(numpy_eval(expr, jets, params), (7,))
        np.testing.assert_allclose(g.numpy(), want, rtol=1e-10, atol=1e-10 * max(1.0, np.abs(want).max()))


@settings(max_examples=40, deadline=None)
@given(exprs, st.integers(0, 2**31 - 1))
def test_affine_forms_recombine_exactly(expr, seed):
    rng = np.random.default_rng(seed)
    jets, params = random_point(rng)
    poly = Polynomials([expr], CONSTS)
    F = poly.forms(_torch(jets, params)[0])
    try:
        (form,) = poly.affine(F)
    except FormatError as exc:     # only a relation of degree > 1 (0 * p^2 expands to an affine 0)
        assert "not affine" in str(exc) and parameter_degree(expr) > 1
        return
    total = form.get(None, 0.0) + sum(form.get(p, 0.0) * params[p] for p in PARS)
    want = np.broadcast_to(numpy_eval(expr, jets, params), (7,))
    np.testing.assert_allclose(np.broadcast_to(np.asarray(total, dtype=float), (7,)), want, rtol=1e-10,
                               atol=1e-10 * max(1.0, np.abs(want).max()))


def test_monomials_are_shared_and_each_costs_one_product():
    # y1^2 u appears in both relations: one column; every monomial's parent (one factor less) is in the table
    e1 = A.add(A.mul(A.par("p"), A.pow_(A.sig("y1", 0), 2), A.sig("u", 0)), A.sig("y2", 1))
    e2 = A.add(A.mul(A.num(3), A.pow_(A.sig("y1", 0), 2), A.sig("u", 0)), A.const("k1"))
    poly = Polynomials([e1, e2], CONSTS)
    target = ((("u", 0), 1), (("y1", 0), 2))
    assert poly.monos.count(target) == 1
    for m in poly.monos:
        assert Polynomials._parent(m) in poly.monos
    assert poly.rows == [(0, ()), (0, (("p", 1),)), (1, ())]


def test_expansion_budget():
    big = A.pow_(A.add(*[A.sig(s, d) for s in SIGS for d in range(3)]), 3)     # 9 leaves cubed: 165 terms
    assert len(expand(big, CONSTS)) == 165
    with pytest.raises(TooLarge):
        expand(big, CONSTS, limit=100)


def test_expansion_work_budget(monkeypatch):
    # a product of two sums: 9 x 9 term products; with a budget of 50 it is refused before the work is done
    import rpinn.learning.polynomial as P
    s9 = A.add(*[A.sig(s, d) for s in SIGS for d in range(3)])
    prod = A.mul(s9, A.add(s9, A.num(1)))
    assert len(expand(prod, CONSTS)) == 45 + 9
    monkeypatch.setattr(P, "MAX_WORK", 50)
    with pytest.raises(TooLarge):
        expand(prod, CONSTS)


def test_loss_falls_back_to_the_closures_beyond_the_budget(monkeypatch):
    import rpinn.learning.polynomial as P
    from rpinn.elimination.arr import Arr
    expr = A.add(A.mul(A.par("p"), A.sig("y1", 1)), A.pow_(A.add(A.sig("y1", 0), A.sig("u", 0)), 3))
    arr = Arr(name="R", equations=["e"], expr=expr)
    params = [{"name": "p", "guess": 1.0}]
    monkeypatch.setattr(P, "MAX_TERMS", 3)
    slow = ArrLoss([arr], {}, params, residual="sum_of_squares")
    monkeypatch.undo()
    fast = ArrLoss([arr], {}, params, residual="sum_of_squares")
    assert slow.poly is None and fast.poly is not None
    g = torch.Generator().manual_seed(0)
    jets = {"y1": torch.rand(2, 5, dtype=torch.float64, generator=g), "u": torch.rand(1, 5, dtype=torch.float64,
                                                                                     generator=g)}
    p = {"p": torch.tensor(0.7, dtype=torch.float64)}
    w = torch.full((5,), 0.2, dtype=torch.float64)
    assert torch.allclose(slow.loss(jets, p, w), fast.loss(jets, p, w), rtol=1e-12)
    assert slow.solve(jets, w) == pytest.approx(fast.solve(jets, w), rel=1e-10)


def test_errors_name_the_relation():
    with pytest.raises(FormatError, match="constant 'nope'") as e:
        Polynomials([A.mul(A.const("nope"), A.sig("y1", 0))], CONSTS, wheres=["arrs.R7"])
    assert "arrs.R7" in str(e.value)
    poly = Polynomials([A.mul(A.par("p"), A.sig("zz", 2))], CONSTS, wheres=["arrs.R8"])
    with pytest.raises(FormatError, match="signal 'zz' has no values") as e:
        poly.forms({"y1": torch.zeros(3, 4, dtype=torch.float64)})
    assert "arrs.R8" in str(e.value)
    with pytest.raises(FormatError, match="unknown variable"):
        Polynomials([A.var("x", 0)], CONSTS)


def test_leaves_of_different_batch_shapes_broadcast_like_the_closures():
    from rpinn.learning.compiler import compile_expr
    expr = A.add(A.mul(A.par("p"), A.sig("y1", 1), A.sig("u", 0)), A.mul(A.num(2), A.sig("u", 0)), A.num(1))
    g = torch.Generator().manual_seed(4)
    jets = {"y1": torch.rand(2, 3, 5, dtype=torch.float64, generator=g),     # (K+1, S, B)
            "u": torch.rand(1, 1, 5, dtype=torch.float64, generator=g)}      # one row shared by the segments
    p = {"p": torch.tensor(1.5, dtype=torch.float64)}
    poly = Polynomials([expr], CONSTS)
    (got,) = poly.residuals(poly.forms(jets), p)
    want = compile_expr(expr, CONSTS)(jets, p)
    assert got.shape == (3, 5) and torch.allclose(got, want, rtol=1e-14)


@settings(max_examples=30, deadline=None)
@given(st.lists(exprs, min_size=1, max_size=3), st.integers(0, 2**31 - 1))
def test_gradients_through_the_degree_levels_match_the_closures(relations, seed):
    # the table is built a degree at a time by gathers: the jets' and parameters' gradients
    # must be those of the closure compiler (the reference)
    from rpinn.learning.compiler import compile_expr
    rng = np.random.default_rng(seed)
    jets, params = random_point(rng)
    def leaves():
        tj, tp = _torch(jets, params)
        for v in (*tj.values(), *tp.values()):
            v.requires_grad_(True)
        return tj, tp
    tj, tp = leaves()
    poly = Polynomials(relations, CONSTS)
    def touch(*groups):            # keeps a constant relation differentiable (zero gradients)
        return sum(0.0 * v.sum() for g in groups for v in g.values())
    (sum(r.sum() for r in poly.residuals(poly.forms(tj), tp)) + touch(tj, tp)).backward()
    cj, cp = leaves()
    (sum(torch.as_tensor(compile_expr(e, CONSTS)(cj, cp)).expand(7).sum() for e in relations)
     + touch(cj, cp)).backward()
    for got, want in ((tj, cj), (tp, cp)):
        for k in got:
            g = got[k].grad if got[k].grad is not None else torch.zeros_like(got[k])
            w = want[k].grad if want[k].grad is not None else torch.zeros_like(want[k])
            torch.testing.assert_close(g, w, rtol=1e-9, atol=1e-9 * max(1.0, float(w.abs().max())))


def test_the_table_is_built_one_degree_at_a_time():
    # y1^3 u: degrees 1..4, each level's parents are monomials of the level below
    e = A.add(A.mul(A.pow_(A.sig("y1", 0), 3), A.sig("u", 0)), A.sig("y2", 1))
    poly = Polynomials([e], CONSTS)
    assert len(poly._levels) == 4
    degree = {m: sum(x for _, x in m) for m in poly.monos}
    by_level = [[m for m in poly.monos if degree[m] == d] for d in range(5)]
    for d, (parents, leaf_ids) in enumerate(poly._levels, start=1):
        assert [Polynomials._parent(m) for m in by_level[d]] == [by_level[d - 1][i] for i in parents]
        assert [m[-1][0] for m in by_level[d]] == [poly.leaves[i] for i in leaf_ids]
