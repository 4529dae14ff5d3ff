"""AST -> torch compiler, checked against an independent numpy evaluation of the same AST."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination import arr as A
from rpinn.elimination.arr import fold
from rpinn.elimination.arr import FormatError
from rpinn.learning.compiler import compile_affine, compile_expr, parameter_degree, term_scale_fn

CONSTS = {"k1": 0.5, "k2": -1.25}
SIGS = ["y1", "y2", "u"]
PARS = ["p", "q"]

leaves = st.one_of(
    st.builds(lambda a, b: A.num(Fraction(a, b)), st.integers(-5, 5), st.integers(1, 4)),
    st.builds(A.sig, st.sampled_from(SIGS), st.integers(0, 3)),
    st.builds(A.par, st.sampled_from(PARS)),
    st.builds(A.const, st.sampled_from(sorted(CONSTS))),
)
exprs = st.recursive(leaves, lambda kids: st.one_of(
    st.builds(lambda xs: A.add(*xs), st.lists(kids, min_size=2, max_size=3)),
    st.builds(lambda xs: A.mul(*xs), st.lists(kids, min_size=2, max_size=3)),
    st.builds(A.pow_, kids, st.integers(2, 3))), max_leaves=12)


def numpy_eval(node, jets, params):
    return fold(node, num=lambda f: float(f), sig=lambda n, d: jets[n][d], par=lambda n: params[n],
                const=lambda n: CONSTS[n], add=lambda xs: sum(xs[1:], xs[0]),
                mul=lambda xs: np.prod(np.broadcast_arrays(*xs), axis=0), pow=lambda b, n: b ** n)


def random_point(rng, n=7):
    jets = {s: rng.uniform(-1.5, 1.5, size=(4, n)) for s in SIGS}
    params = {p: rng.uniform(-2, 2) for p in PARS}
    return jets, params


@settings(max_examples=60, deadline=None)
@given(exprs, st.integers(0, 2**31 - 1))
def test_compiled_matches_numpy(expr, seed):
    rng = np.random.default_rng(seed)
    jets, params = random_point(rng)
    want = np.broadcast_to(numpy_eval(expr, jets, params), (7,))
    f = compile_expr(expr, CONSTS)
    got = f({k: torch.tensor(v) for k, v in jets.items()}, {k: torch.tensor(v, dtype=torch.float64) for k, v in params.items()})
    got = np.broadcast_to(np.asarray(got, dtype=float), (7,))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(exprs, st.integers(0, 2**31 - 1))
def test_affine_split_is_exact(expr, seed):
    if parameter_degree(expr) > 1:
        with pytest.raises(FormatError, match="not affine"):
            compile_affine(expr, CONSTS)
        return
    rng = np.random.default_rng(seed)
    jets, params = random_point(rng)
    tj = {k: torch.tensor(v, dtype=torch.float64) for k, v in jets.items()}
    form = compile_affine(expr, CONSTS)(tj)
    total = form.get(None, 0.0) + sum(form.get(p, 0.0) * params[p] for p in PARS)
    want = np.broadcast_to(numpy_eval(expr, jets, params), (7,))
    np.testing.assert_allclose(np.broadcast_to(np.asarray(total, dtype=float), (7,)), want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_dtype_is_kept(dtype):
    expr = A.add(A.mul(A.const("k1"), A.sig("y1", 2)), A.mul(A.par("p"), A.pow_(A.sig("u", 0), 2)), A.num("1/3"))
    f = compile_expr(expr, CONSTS)
    y = torch.tensor([[1.0, 2.0], [0.0, 0.0], [3.0, -1.0]], dtype=dtype)
    u = torch.tensor([[2.0, 1.0]], dtype=dtype)
    out = f({"y1": y, "u": u}, {"p": torch.tensor(2.0, dtype=dtype)})
    assert out.dtype == dtype
    np.testing.assert_allclose(out.numpy(), [0.5 * 3 + 2 * 4 + 1 / 3, 0.5 * -1 + 2 * 1 + 1 / 3], rtol=1e-6)


def test_unknown_node_is_named():
    with pytest.raises(FormatError, match="bogus"):
        compile_expr({"op": "add", "args": [{"bogus": 1}, A.num(1)]}, {}, where="arrs.ARR7")
    with pytest.raises(FormatError, match="arrs.ARR7"):
        compile_expr({"op": "sin", "args": [A.num(1), A.num(2)]}, {}, where="arrs.ARR7")


def test_var_node_rejected_in_arr_but_allowed_in_model():
    with pytest.raises(FormatError, match="unknown variable 'x'"):
        compile_expr(A.var("x", 1), {})
    f = compile_expr(A.var("x", 1), {}, allow_unknowns=True)
    assert float(f({"x": torch.tensor([[1.0], [4.0]])}, {})[0]) == 4.0


def test_missing_constant_and_signal_are_errors():
    with pytest.raises(FormatError, match="constant 'zz' has no value"):
        compile_expr(A.const("zz"), {})
    f = compile_expr(A.sig("y9", 0), {})
    with pytest.raises(FormatError, match="signal 'y9' has no values"):
        f({}, {})


def test_parameter_degree():
    assert parameter_degree(A.mul(A.par("p"), A.sig("u", 0))) == 1
    assert parameter_degree(A.mul(A.par("p"), A.par("q"))) == 2
    assert parameter_degree(A.pow_(A.add(A.par("p"), A.num(1)), 3)) == 3
    assert parameter_degree(A.sig("u", 0)) == 0


def test_term_scale_is_rms_of_terms():
    expr = A.add(A.mul(A.num(3), A.sig("u", 0)), A.mul(A.num(-4), A.sig("u", 0)))
    f = term_scale_fn(expr, {})
    u = torch.tensor([[1.0, 2.0]], dtype=torch.float64)
    # terms 3u and -4u: sum of squares 25u^2, mean over points 25*2.5, sqrt
    assert abs(float(f({"u": u}, {})) - np.sqrt(25 * 2.5)) < 1e-12
