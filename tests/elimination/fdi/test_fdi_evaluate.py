"""AST -> numpy program: exactness against Fraction evaluation, CSE, blocking, errors."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpinn.elimination import arr as A
from rpinn.elimination.arr import FormatError
from rpinn.elimination.fdi.evaluate import DOT_MIN, CompiledArr, emit, exact_value, lower

SIGNALS = [("y", 0), ("y", 1), ("y", 2), ("u", 0), ("u", 1)]
PARS = {"a": 0.7, "b": -1.3}
CONSTS = {"c": 2.5, "k": 1e-3}

leaves = st.one_of(
    st.fractions(min_value=-5, max_value=5, max_denominator=7).map(A.num),
    st.sampled_from(SIGNALS).map(lambda j: A.sig(*j)),
    st.sampled_from(sorted(PARS)).map(A.par),
    st.sampled_from(sorted(CONSTS)).map(A.const),
)
exprs = st.recursive(
    leaves,
    lambda kids: st.one_of(
        st.lists(kids, min_size=2, max_size=4).map(lambda xs: A.add(*xs)),
        st.lists(kids, min_size=2, max_size=3).map(lambda xs: A.mul(*xs)),
        st.tuples(kids, st.integers(2, 4)).map(lambda p: A.pow_(*p)),
    ),
    max_leaves=14,
)


def abs_value(node, point):
    """Exact evaluation of the expression with every number replaced by its absolute value
    (bounds the magnitude of intermediate sums, for the float error bound)."""
    def mul(args):
        out = Fraction(1)
        for a in args:
            out *= a
        return out
    return A.fold(node, num=abs, sig=lambda n, d: abs(point[(n, d)]), par=lambda n: abs(Fraction(PARS[n])),
                  const=lambda n: abs(Fraction(CONSTS[n])), add=lambda a: sum(a, Fraction(0)), mul=mul,
                  pow=lambda b, n: b ** n)


@settings(max_examples=150, deadline=None)
@given(expr=exprs, seed=st.integers(0, 2 ** 32 - 1))
def test_numpy_equals_exact_fraction_evaluation(expr, seed):
    comp = CompiledArr("R", expr, PARS, CONSTS, block=3)  # tiny blocks: exercise the block loop
    rng = np.random.default_rng(seed)
    n = 7
    jets = {j: rng.uniform(-2, 2, n) for j in SIGNALS}
    got = comp(jets, n=n)
    eps = np.finfo(float).eps
    for i in range(n):
        point = {j: Fraction(float(jets[j][i])) for j in SIGNALS}
        exact = exact_value(expr, point, PARS, CONSTS)
        bound = 64 * eps * float(abs_value(expr, point)) + 1e-300
        assert abs(got[i] - float(exact)) <= bound, (A.to_text(expr), got[i], float(exact))


terms = st.lists(st.tuples(st.fractions(min_value=-5, max_value=5, max_denominator=7).filter(lambda q: q != 0),
                           st.lists(st.sampled_from(SIGNALS), min_size=0, max_size=3)), min_size=24, max_size=40)


@settings(max_examples=40, deadline=None)
@given(poly=terms, seed=st.integers(0, 2 ** 32 - 1))
def test_large_sums_use_one_matrix_vector_product_and_stay_exact(poly, seed):
    """Sums of >= DOT_MIN terms go through the monomial rows + dot path; same bound as above."""
    expr = A.add(*[A.mul(A.num(c), A.par("a"), *[A.sig(*j) for j in js]) if js else A.num(c) for c, js in poly])
    comp = CompiledArr("R", expr, PARS, CONSTS, block=5)
    summed: dict = {}
    for c, js in poly:
        if js:
            summed[tuple(sorted(js))] = summed.get(tuple(sorted(js)), 0) + c
    uses_dot = any(ins[0] == "dot" for ins in comp.program.code)
    assert uses_dot == (sum(1 for c in summed.values() if c != 0) >= DOT_MIN)
    rng = np.random.default_rng(seed)
    n = 13
    jets = {j: rng.uniform(-2, 2, n) for j in SIGNALS}
    got = comp(jets, n=n)
    eps = np.finfo(float).eps
    for i in range(n):
        point = {j: Fraction(float(jets[j][i])) for j in SIGNALS}
        exact = exact_value(expr, point, PARS, CONSTS)
        bound = 64 * len(poly) * eps * float(abs_value(expr, point)) + 1e-300
        assert abs(got[i] - float(exact)) <= bound


def test_reference_values_by_hand():
    # 3*y'^2*u - a*c + y''  at y'=2, u=-1, y''=0.5, a=0.7, c=2.5 -> -12 - 1.75 + 0.5 = -13.25
    e = A.add(A.mul(A.num(3), A.pow_(A.sig("y", 1), 2), A.sig("u", 0)),
              A.mul(A.num(-1), A.par("a"), A.const("c")), A.sig("y", 2))
    comp = CompiledArr("R", e, PARS, CONSTS)
    r = comp({("y", 1): np.array([2.0]), ("u", 0): np.array([-1.0]), ("y", 2): np.array([0.5])})
    assert r[0] == pytest.approx(-13.25, rel=1e-15)
    assert set(comp.jets) == {("y", 1), ("u", 0), ("y", 2)}


def test_common_subexpressions_are_computed_once():
    sq = A.pow_(A.add(A.sig("y", 0), A.sig("u", 0)), 2)
    e = A.add(A.mul(A.num(2), sq), A.mul(A.num(3), sq), A.mul(A.sig("u", 0), A.sig("y", 0)),
              A.mul(A.sig("y", 0), A.sig("u", 0)))
    prog = lower(e, {}, {})
    # like terms merged: 5*(y+u)^2 + 2*y*u -> y+u, square, y*u, two scalings, one addition (6 operations;
    # without CSE and merging 11)
    assert prog.n_ops == 6
    comp = CompiledArr("R", e, {}, {})
    y, u = np.array([1.0, 2.0]), np.array([3.0, -1.0])
    np.testing.assert_allclose(comp({("y", 0): y, ("u", 0): u}), 5 * (y + u) ** 2 + 2 * u * y)


def test_block_size_does_not_change_numbers(rng):
    e = A.add(A.mul(A.par("a"), A.pow_(A.sig("y", 1), 3)), A.mul(A.sig("u", 0), A.sig("y", 2)), A.const("k"))
    jets = {j: rng.normal(size=1000) for j in [("y", 1), ("u", 0), ("y", 2)]}
    ref = CompiledArr("R", e, PARS, CONSTS, block=10 ** 6)(jets)
    for block in (1, 7, 256, 999):
        assert np.array_equal(CompiledArr("R", e, PARS, CONSTS, block=block)(jets), ref)


def test_constant_and_single_signal_arrs():
    assert np.array_equal(CompiledArr("R", A.num("3/4"), {}, {})({}, n=3), np.full(3, 0.75))
    y = np.array([1.0, -2.0])
    assert np.array_equal(CompiledArr("R", A.sig("y", 0), {}, {})({("y", 0): y}), y)
    # a product folded to zero drops its loads
    zero = A.add(A.mul(A.num(0), A.sig("u", 0)), A.sig("y", 0))
    assert CompiledArr("R", zero, {}, {}).jets == (("y", 0),)


def test_coefficients_are_folded_exactly_then_rounded_once():
    # 0.1 * 3 * (1/3) == 0.1 exactly when folded as rationals (float folding gives 0.10000000000000002)
    e = A.mul(A.const("c"), A.num(3), A.num("1/3"), A.sig("y", 0))
    comp = CompiledArr("R", e, {}, {"c": 0.1})
    assert comp({("y", 0): np.array([1.0])})[0] == 0.1


def test_emitted_code_uses_positions_not_names():
    e = A.add(A.mul(A.sig("np", 1), A.sig("t", 0)), A.sig("_o", 0))
    src, _, _ = emit(lower(e, {}, {}), "_f")
    # the same structure with other names gives the same source: names never reach the code
    other = A.add(A.mul(A.sig("alpha", 1), A.sig("beta", 0)), A.sig("gamma", 0))
    assert emit(lower(other, {}, {}), "_f")[0] == src
    comp = CompiledArr("R", e, {}, {})
    r = comp({("np", 1): np.array([2.0]), ("t", 0): np.array([3.0]), ("_o", 0): np.array([1.0])})
    assert r[0] == 7.0


def test_missing_values_and_jets_are_errors():
    e = A.mul(A.par("theta"), A.sig("y", 0))
    with pytest.raises(FormatError, match="parameter 'theta' has no value"):
        CompiledArr("ARR7", e, {}, {})
    with pytest.raises(FormatError, match="constant 'g' has no value"):
        CompiledArr("ARR7", A.const("g"), {}, {})
    with pytest.raises(FormatError, match="not-a-number|non-numeric"):
        CompiledArr("ARR7", e, {"theta": "abc"}, {})
    with pytest.raises(FormatError, match="inf"):
        CompiledArr("ARR7", e, {"theta": float("inf")}, {})
    comp = CompiledArr("ARR7", e, {"theta": 1.0}, {})
    with pytest.raises(FormatError, match="ARR7 needs y"):
        comp({("u", 0): np.zeros(3)})
    with pytest.raises(FormatError):
        CompiledArr("ARR7", {"op": "div", "args": [A.num(1), A.num(2)]}, {}, {})


def degree(node) -> int:
    if "sig" in node:
        return 1
    if "op" not in node:
        return 0
    if node["op"] == "add":
        return max(degree(a) for a in node["args"])
    if node["op"] == "mul":
        return sum(degree(a) for a in node["args"])
    return degree(node["args"][0]) * int(node["args"][1]["num"])


@settings(max_examples=60, deadline=None)
@given(expr=exprs, seed=st.integers(0, 2 ** 32 - 1), jet=st.sampled_from(SIGNALS))
def test_partial_derivative_is_exact(expr, seed, jet):
    """d expr / d jet from the AST equals the derivative of the exact interpolating polynomial
    through deg + 1 exact values of expr along that jet (exact for polynomials)."""
    from hypothesis import assume

    from rpinn.elimination.fdi.sensitivity import partial
    deg = degree(expr)
    assume(deg <= 12)
    rng = np.random.default_rng(seed)
    point = {j: Fraction(int(rng.integers(-20, 21)), 7) for j in SIGNALS}
    d = partial(expr, jet)
    got = exact_value(d, point, PARS, CONSTS) if d is not None else Fraction(0)
    x0 = point[jet]
    nodes = [x0 + k for k in range(deg + 1)]
    vals = [exact_value(expr, {**point, jet: x}, PARS, CONSTS) for x in nodes]
    want = Fraction(0)
    for k, xk in enumerate(nodes):  # L_k'(x0) by the product rule
        den = Fraction(1)
        for j, xj in enumerate(nodes):
            if j != k:
                den *= xk - xj
        num = Fraction(0)
        for i in range(len(nodes)):
            if i == k:
                continue
            prod = Fraction(1)
            for j, xj in enumerate(nodes):
                if j not in (k, i):
                    prod *= x0 - xj
            num += prod
        want += vals[k] * num / den
    assert got == want
