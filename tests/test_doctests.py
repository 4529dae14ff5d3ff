"""The examples in the docstrings run: every module of the package with a ``>>>`` example is
doctested (examples marked ``# doctest: +SKIP`` are the slow ones, run by the docs' own tests)."""
from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"elimination": "rpinn.elimination", "learning": "rpinn.learning", "cli": "rpinn.cli",
            "systems": "rpinn.systems"}


def modules_with_examples():
    out = []
    for folder, package in PACKAGES.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            if ">>> " not in path.read_text():
                continue
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out.append(".".join([package, *parts]))
    return out


@pytest.mark.parametrize("module", modules_with_examples())
def test_docstring_examples(module):
    mod = importlib.import_module(module)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {module}"
