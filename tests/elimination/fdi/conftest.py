"""Shared fixtures of the FDI tests.

``friction_bundle.json`` holds the friction drive's three ARRs derived by hand
(successive substitution, as in the R-PINN paper, Sect. IV):

- ARR1 (e1, e2, e4, e6, y1, y2): w1 = (U - R y1 - L y1')/Ke from (27) substituted in (28);
- ARR2 (e1, e3, e5, e6, y1, y2): the same w1 substituted in (29) with Fc from (31);
- ARR3 (e2, e3, e4, e5, e6, y1, y2): Fc = (J2 y2' + b2 y2)/r2 from (29); with
  s = r1 w1 - r2 w2, (28) gives J1 s' + b1 s = G (known), (31) gives s^2 = Fc/alpha;
  eliminating s (multiply by 2 s, use 2 s s' = Fc'/alpha) gives
  (J1 Fc' + 2 b1 Fc)^2 = 4 alpha Fc G^2 -- a squared relation, valid on both
  branches of s (no square root is chosen).

The fault signature follows from the equation sets (f1..f3 in e1..e3; f4, f5 on
the sensor equations y1, y2).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rpinn.elimination.arr import ArrBundle

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="session")
def friction_bundle() -> ArrBundle:
    return ArrBundle.from_json((HERE / "friction_bundle.json").read_text())


def as_columns(sim) -> dict:
    """A SimulationResult as the mapping ResidualGenerator.evaluate accepts."""
    return {"t": sim.t, "jump_times": sorted(x for v in sim.jump_times.values() for x in v),
            **sim.inputs, **sim.outputs}


@pytest.fixture(scope="session")
def simulate_friction():
    sim = pytest.importorskip("rpinn.elimination.simulation")
    cache = {}

    def run(seed=0, snr_db=50.0, fault=None):
        key = (seed, snr_db, fault)
        if key not in cache:
            faults = [sim.parse_fault(fault)] if fault else []
            cache[key] = sim.simulate("friction", seed=seed, snr_db=snr_db, faults=faults)
        return cache[key]
    return run


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(12345)
