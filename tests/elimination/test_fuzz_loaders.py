"""Fuzzing (hypothesis): every loader either loads or raises an RpinnError -- never another exception
(issue 15). Kept small: modest max_examples, no deadline."""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from helpers import TOY_MODEL_TEXT, load_system
from rpinn.elimination.arr import RpinnError, load_data
from rpinn.elimination.budget import Budget
from rpinn.elimination.expressions import Scope, parse_equation, parse_expression
from rpinn.elimination.model import load_model

#: RPINN_FUZZ_EXAMPLES=2000 for a long hunt; the suite's default keeps these tests at a few seconds.
EXAMPLES = int(os.environ.get("RPINN_FUZZ_EXAMPLES", "100"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                       HealthCheck.too_slow])

BASE = TOY_MODEL_TEXT
TOKENS = ["x", "u", "y", "a", "c", "z", "der", "(", ")", ",", "+", "-", "*", "/", "^", "**", "=", " ", "0", "1",
          "2.5", "1e400", "sqrt", "exp", "e1", ":", "\n", "  ", "[", "]", "{", "}", "'", "#", "&a", "*a", "!!int",
          "<<", "\t", "\x00", "é", "nan", "inf"]
exprs = st.lists(st.sampled_from(TOKENS), max_size=30).map("".join)


def loads_or_rpinn_error(fn, *args, **kw):
    try:
        fn(*args, **kw)
    except RpinnError:
        pass


@FUZZ
@given(st.text(max_size=200))
def test_yaml_loader_on_any_text(text):
    loads_or_rpinn_error(load_model, text + "\n", path="fuzz.yaml")


@FUZZ
@given(st.text(max_size=60))
def test_yaml_loader_on_any_path(text):
    loads_or_rpinn_error(load_model, text.replace("\n", ""))


@FUZZ
@given(st.sampled_from(["  e1: ", "  e2: ", "outputs: {y: ", "constants: {c: ", "parameters: ["]), exprs)
def test_yaml_loader_on_mutated_models(where, text):
    body = BASE.replace("constants: {c: 2}", "constants: {c: 2}" if not where.startswith("constants") else "")
    body = body.replace("outputs: {y: x}", "" if where.startswith("outputs") else "outputs: {y: x}")
    body = body.replace("parameters: [a]", "" if where.startswith("parameters") else "parameters: [a]")
    closing = {"o": "}", "c": "}", "p": "]"}.get(where[0], "")
    loads_or_rpinn_error(load_model, body + where + text + closing + "\n", path="fuzz.yaml")


SCOPE = Scope(signals=frozenset({"x", "u", "y"}), der_allowed=frozenset({"x"}), constants=frozenset({"a", "c"}),
              functions=True)


@FUZZ
@given(exprs)
def test_expression_parser(text):
    loads_or_rpinn_error(parse_expression, text, SCOPE, where="fuzz")
    loads_or_rpinn_error(parse_equation, text, SCOPE, where="fuzz")


CELLS = ["t", "U", "y1", "y2", "time", ",", ";", "\n", "#", " ", "0", "1", "0.1", "-1", "1e308", "1e-320", "nan",
         "inf", "x", '"', "\ufeff", "\r\n"]
SIG = dict(inputs=["U"], outputs=["y1", "y2"], system="friction_drive", min_rows=2)


@FUZZ
@given(st.lists(st.sampled_from(CELLS), max_size=80).map("".join))
def test_csv_loader(tmp_path, text):
    p = tmp_path / "f.csv"
    p.write_text(text)
    loads_or_rpinn_error(load_data, p, **SIG)


def _good_csv(p, n=20):
    t = np.arange(n) * 0.01
    p.write_text("t,U,y1,y2\n" + "".join(f"{x!r},{1.0 + (x > 0.1)},{2 * x!r},{3 * x!r}\n" for x in t.tolist()))


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.sampled_from(["U", "states", "rows", "hash", "system", "x"]) | st.text(max_size=5), inner, max_size=4),
    max_leaves=12)
sidecars = st.dictionaries(st.sampled_from(["jump_times", "columns", "record", "system", "seed", "meta"]),
                           json_values, max_size=4)


@FUZZ
@given(sidecars | json_values)
def test_sidecar_reader(tmp_path, meta):
    p = tmp_path / "f.csv"
    _good_csv(p)
    (tmp_path / "f.csv.json").write_text(json.dumps(meta, allow_nan=True))
    loads_or_rpinn_error(load_data, p, **SIG)


@FUZZ
@given(st.binary(max_size=60))
def test_sidecar_reader_on_bytes(tmp_path, raw):
    p = tmp_path / "f.csv"
    _good_csv(p)
    (tmp_path / "f.csv.json").write_bytes(raw)
    loads_or_rpinn_error(load_data, p, **SIG)


@pytest.fixture(scope="module")
def motor():
    return load_system("dc_motor")


RELATION = ["yi", "yw", "yT", "V", "der(yi)", "der(yw, 2)", "der(", ")", ",", " 9", "+", "-", "*", "/", "^", "=",
            "2", "0", "q", "x", "(", "sqrt(", "99", "der(V, 40)"]


@settings(max_examples=max(30, EXAMPLES // 3), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(RELATION), max_size=8).map("".join))
def test_verify_relation(motor, text):
    from rpinn.elimination.verify import verify
    loads_or_rpinn_error(verify, motor, text, budget=Budget(seconds=5), points=1)


def test_the_fuzzers_reach_successful_loads(tmp_path):
    assert load_model(BASE, path="fuzz.yaml").name == "toy"
    p = tmp_path / "f.csv"
    _good_csv(p)
    assert load_data(p, **SIG).n == 20 and math.isfinite(float(load_data(p, **SIG).t[-1]))
