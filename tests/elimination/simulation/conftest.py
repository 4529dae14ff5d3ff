"""Small models shared by the simulation tests (inline YAML, loaded with load_model)."""
from __future__ import annotations

import pytest

BRANCH = """
name: branch
states: [x]
algebraic: [z]
inputs: [u]
outputs: {y: x}
equations:
  e1: der(x) = -x + z + u
  e2: z^2 = x + 1
simulation:
  dt: 0.01
  t_end: 1
  initial: {x: 0, z: -1}
  inputs: {u: 0}
"""



@pytest.fixture
def branch_yaml():
    return BRANCH
