"""Shared test helpers: the method registry, the bundled systems, comparison up to a constant.

``pyproject.toml`` puts ``tests/`` on pytest's path, so every test module can
``from helpers import ALL_METHODS, load_system, assert_equal_up_to_constant``.
Tests read model files from ``systems/`` only (no inline copies, no other folder).
"""
from __future__ import annotations

import functools
import importlib.util
import json
import sys
from pathlib import Path

import sympy as sp

from rpinn.elimination.methods import REGISTRY
from rpinn.systems import bundled, load

ROOT = Path(__file__).resolve().parents[1]

#: a one-state model as text, the base that hostile-input tests mutate (line numbers matter to them:
#: ``constants`` is line 5, ``equations`` line 7, ``e1`` line 8)
TOY_MODEL_TEXT = """name: toy
states: [x]
inputs: [u]
outputs: {y: x}
constants: {c: 2}
parameters: [a]
equations:
  e1: der(x) = -a*x + u
"""
GOLDEN = ROOT / "tests" / "golden"
#: the methods with golden files (``interpolation``, opt-in, is tested against its engine instead)
ALL_METHODS = tuple(m for m in sorted(REGISTRY) if m != "interpolation")
ALL_SYSTEMS = tuple(bundled())


@functools.lru_cache(maxsize=None)
def load_system(name: str):
    """A bundled model (cached: models are immutable)."""
    return load(name)


def load_bench_or_bundled(name: str):
    """``bench/models/NAME.yaml`` when it exists, else the bundled system NAME."""
    from rpinn.elimination.model import load_model

    path = ROOT / "bench" / "models" / f"{name}.yaml"
    return load_model(path) if path.exists() else load_system(name)


def da_oracle_module():
    """``bench/da_oracle.py`` as a module (DifferentialAlgebra as a test oracle; one copy per run)."""
    name = "rpinn_bench_da_oracle"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / "da_oracle.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def ast_to_sympy(node) -> sp.Expr:
    """A test-side reading of an AST node as a sympy expression (jets as symbols ``name_d``)."""
    if "num" in node:
        return sp.Rational(node["num"])
    if "sig" in node:
        return sp.Symbol(f"{node['sig']}_{node['d']}")
    if "var" in node:
        return sp.Symbol(f"var_{node['var']}_{node['d']}")
    if "par" in node:
        return sp.Symbol(f"par_{node['par']}")
    if "const" in node:
        return sp.Symbol(f"const_{node['const']}")
    args = [ast_to_sympy(a) for a in node["args"]]
    if node["op"] == "add":
        return sp.Add(*args)
    if node["op"] == "mul":
        return sp.Mul(*args)
    return args[0] ** args[1]


def assert_equal_up_to_constant(a, b, *, what: str = "") -> None:
    """Assert that two polynomials (sympy or AST nodes) agree up to a nonzero rational factor.

    An eliminant is unique only up to scaling (as StructuralIdentifiability.jl compares
    its io-equations), so this is the comparison for golden relations.
    """
    a = ast_to_sympy(a) if isinstance(a, dict) else sp.sympify(a)
    b = ast_to_sympy(b) if isinstance(b, dict) else sp.sympify(b)
    gens = sorted(a.free_symbols | b.free_symbols, key=str)
    pa, pb = sp.Poly(sp.expand(a), *gens), sp.Poly(sp.expand(b), *gens)
    ta, tb = pa.terms(), pb.terms()
    assert ta and tb and [m for m, _ in ta] == [m for m, _ in tb], f"{what}: different monomials"
    ratio = sp.Rational(ta[0][1]) / sp.Rational(tb[0][1])
    assert ratio != 0 and all(sp.Rational(ca) == ratio * sp.Rational(cb) for (_, ca), (_, cb) in zip(ta, tb)), \
        f"{what}: not proportional"


def golden(system: str, method: str) -> dict:
    """The golden ARRs of ``system`` by ``method`` (``tests/golden/<system>/<method>.json``)."""
    return json.loads((GOLDEN / system / f"{method}.json").read_text())


def run_cli(argv, capsys):
    """Run ``rpinn ARGV`` in-process: ``(exit code, stdout, stderr)``."""
    import pytest
    from rpinn.cli.main import main
    with pytest.raises(SystemExit) as info:
        main([str(a) for a in argv])
    out = capsys.readouterr()
    return info.value.code, out.out, out.err
