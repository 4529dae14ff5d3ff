"""The bundled literature systems load, cite their source and have the expected structure."""
from __future__ import annotations

import pytest

from rpinn.elimination.structural import analyse
from rpinn.systems import bundled, load

# (name, redundancy, number of MSOs); three-tank: Frisk, Krysander, Jung (2017)
EXPECTED = [("three_tank", 2, 6), ("dc_motor", 2, 3), ("two_compartment", 1, 1)]


@pytest.mark.parametrize("name, phi, n_msos", EXPECTED)
def test_literature_system(name, phi, n_msos):
    assert name in bundled()
    model = load(name)
    assert model.source.strip(), f"{name}.yaml must cite its source"
    report = analyse(model)
    assert report.redundancy == phi and len(report.msos) == n_msos


def test_dc_motor_faults_cover_every_sensor():
    model = load("dc_motor")
    assert set(model.faults.values()) >= {"yi", "yw", "yT", "e1"}
