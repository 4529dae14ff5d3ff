"""Package boundaries: learning/ never imports sympy; the contract (elimination/arr/) imports
neither sympy nor torch; elimination/ never imports torch; FDI needs numpy only; learning/ and
elimination/fdi/ take nothing from rpinn.elimination but the contract package.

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


#: Third-party packages a contract module may import *inside a function* (never at module level):
#: Parquet in the data-set reader, and the Dask scheduler and Parquet tables of the fleet helpers.
CONTRACT_LAZY = {"dataset.py": {"pyarrow"}, "fleet.py": {"pyarrow", "distributed", "dask"}}


def module_level_roots(path: Path) -> set[str]:
    """Roots imported outside any function body."""
    tree = ast.parse(path.read_text(), filename=str(path))
    roots, stack = set(), list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
        stack.extend(ast.iter_child_nodes(node))
    return roots


def test_contract_is_stdlib_and_numpy_only():
    allowed = set(sys.stdlib_module_names) | {"numpy", "__future__"}
    offenders = []
    for path in sorted((ROOT / "elimination" / "arr").rglob("*.py")):
        bad = module_level_roots(path) - allowed
        bad |= imported_roots(path) - allowed - CONTRACT_LAZY.get(path.name, set())
        if bad:
            offenders.append(f"{path.relative_to(ROOT)} imports {sorted(bad)}")
    assert not offenders, offenders


def elimination_modules_imported(path: Path) -> set[str]:
    """Absolute ``rpinn.elimination.X`` modules (and relative ones resolved) that ``path`` imports."""
    tree = ast.parse(path.read_text(), filename=str(path))
    rel = path.relative_to(ROOT).with_suffix("").parts
    package = ["rpinn", *rel[:-1]]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names = [mod] + [f"{mod}.{a.name}" for a in node.names if not node.module]
        else:
            continue
        for n in names:
            if n.startswith("rpinn.elimination."):
                found.add(".".join(n.split(".")[:3]))
    return found


@pytest.mark.parametrize("folder, allowed", [
    ("learning", {"rpinn.elimination.arr"}),
    ("elimination/fdi", {"rpinn.elimination.arr", "rpinn.elimination.fdi"}),
])
def test_consumers_import_only_the_contract(folder, allowed):
    offenders = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        bad = elimination_modules_imported(path) - allowed
        if bad:
            offenders.append(f"{path.relative_to(ROOT)} imports {sorted(bad)}")
    assert not offenders, offenders


def modules_after_import(module: str) -> set[str]:
    code = f"import sys, {module}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    return set(out.split())


@pytest.mark.parametrize("module, forbidden", [
    ("rpinn.learning", "sympy"),
    ("rpinn.elimination.arr", "sympy"),
    ("rpinn.elimination.arr", "torch"),
    ("rpinn.elimination.arr", "networkx"),
    ("rpinn.elimination.arr", "pyarrow"),
    ("rpinn.elimination.arr", "distributed"),
    ("rpinn.elimination.fdi", "distributed"),
    ("rpinn.elimination.fdi", "sympy"),
    ("rpinn.elimination.fdi", "torch"),
    ("rpinn.elimination.model", "torch"),
])
def test_runtime_imports(module, forbidden):
    mods = modules_after_import(module)
    assert forbidden not in mods, f"importing {module} pulled in {forbidden}"
