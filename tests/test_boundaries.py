"""Package boundaries: learning/ never imports sympy; the AST module imports neither
sympy nor torch; elimination/ never imports torch; FDI and the data loader need numpy only.

Checked two ways: statically (no import statement of the forbidden package in the
source tree) and dynamically (importing the module in a fresh interpreter leaves
the forbidden package out of sys.modules).
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("folder, forbidden", [
    ("learning", {"sympy"}),
    ("elimination", {"torch"}),
    ("elimination/fdi", {"sympy", "torch"}),
])
def test_static_imports(folder, forbidden):
    offenders = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        bad = imported_roots(path) & forbidden
        if bad:
            offenders.append(f"{path.relative_to(ROOT)} imports {sorted(bad)}")
    assert not offenders, offenders


@pytest.mark.parametrize("path", ["elimination/ast.py", "elimination/errors.py", "elimination/data.py"])
def test_stdlib_or_numpy_only_modules(path):
    p = ROOT / path
    if not p.exists():
        pytest.skip(f"{path} not present")
    assert not imported_roots(p) & {"sympy", "torch"}


def modules_after_import(module: str) -> set[str]:
    code = f"import sys, {module}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    return set(out.split())


@pytest.mark.parametrize("module, forbidden", [
    ("rpinn.learning", "sympy"),
    ("rpinn.elimination.ast", "sympy"),
    ("rpinn.elimination.ast", "torch"),
    ("rpinn.elimination.fdi", "sympy"),
    ("rpinn.elimination.fdi", "torch"),
    ("rpinn.elimination.model", "torch"),
])
def test_runtime_imports(module, forbidden):
    mods = modules_after_import(module)
    assert forbidden not in mods, f"importing {module} pulled in {forbidden}"
