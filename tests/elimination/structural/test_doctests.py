"""The examples in the structural modules' docstrings run and give what they show."""
from __future__ import annotations

import doctest
import importlib

import pytest


@pytest.mark.parametrize("module", ["dm", "mso", "faults"])
def test_docstring_examples(module):
    mod = importlib.import_module(f"rpinn.elimination.structural.{module}")
    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0
