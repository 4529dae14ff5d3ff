"""The same input gives the same bytes, whatever ``PYTHONHASHSEED`` says.

Each command runs in fresh interpreters under several hash seeds (set and
dict iteration order of strings changes with it): ``rpinn derive``'s JSON
bundle, ``rpinn verify``'s witness point (once hash-order dependent through a
networkx matching, issue 12) and the jet sampler
(:func:`rpinn.elimination.sampling.sample_jets`) must be byte-identical.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SEEDS = ("0", "1", "123")
RPINN = [sys.executable, "-m", "rpinn.cli.main"] if not (Path(sys.executable).parent / "rpinn").exists() \
    else [str(Path(sys.executable).parent / "rpinn")]

SAMPLER = """
from rpinn.elimination.sampling import sample_jets
from rpinn.systems import load
for name in ("dc_motor", "friction", "three_tank"):
    model = load(name)
    orders = {s: 2 for s in model.signals}
    vals = sample_jets(model, orders, seed=0)
    print(name, sorted((str(k), str(v)) for k, v in vals.items()))
"""


def run(args: list[str], seed: str) -> bytes:
    env = {**os.environ, "PYTHONHASHSEED": seed}
    out = subprocess.run(args, env=env, capture_output=True, timeout=600)
    assert out.returncode in (0, 1), out.stderr.decode()
    return out.stdout


@pytest.mark.parametrize("args", [
    ["derive", "friction", "--format", "json", "--no-cache"],  # a cache hit would hide a difference
    ["verify", "dc_motor", "--arr", "yT - yi", "--seed", "0"],
], ids=["derive", "verify"])
def test_command_output_is_independent_of_the_hash_seed(args):
    outputs = {seed: run(RPINN + args, seed) for seed in SEEDS}
    assert outputs["0"], "no output"
    assert len(set(outputs.values())) == 1, {k: v[:400] for k, v in outputs.items()}


def test_jet_sampler_is_independent_of_the_hash_seed():
    outputs = {seed: run([sys.executable, "-c", SAMPLER], seed) for seed in SEEDS}
    assert outputs["0"].count(b"\n") == 3
    assert len(set(outputs.values())) == 1
