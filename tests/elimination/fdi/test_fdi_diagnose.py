"""``diagnose(generator, record, calibration=...)``: the whole FDI pipeline, the record evaluated once.

Its results equal the former multi-call path (``calibrate_generator`` then ``diagnose`` with the
ready thresholds), for a separate nominal record, an explicit window and the default 25 % window.
"""
from __future__ import annotations

import pytest

from rpinn.elimination import fdi
from rpinn.elimination.arr import DataError
from rpinn.elimination.fdi.report import DEFAULT_FAULT_FREE_FRACTION, calibrate_generator
from rpinn.elimination.fdi.residuals import ResidualGenerator
from rpinn.elimination.fdi.thresholds import Calibration

from conftest import as_columns


class Counting(ResidualGenerator):
    """A generator that counts its evaluations (with those of its copies fixed for a record, ``for_record``).

    Evaluations of copies restricted to one group of ARRs at another window (the transient zones'
    comparison window, ``fdi.transients``) are counted apart, in ``comparisons``."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.counter = [0]
        self.compared = [0]

    @property
    def comparisons(self):
        return self.compared[0]

    @property
    def calls(self):
        return self.counter[0]

    @calls.setter
    def calls(self, value):
        self.counter[0] = value

    def evaluate(self, data, **kw):
        if len(self.arrs) < len(self.bundle.arrs) and len(self.groups) == 1:
            self.compared[0] += 1
        else:
            self.counter[0] += 1
        return super().evaluate(data, **kw)


@pytest.fixture
def gen(friction_bundle):
    return Counting(friction_bundle)


@pytest.fixture(scope="module")
def records(simulate_friction):
    return as_columns(simulate_friction(seed=1)), as_columns(simulate_friction(seed=2, fault="f3=5.0@0.5"))


def old_path(gen, record, *, nominal=None, until=None, source=None, **rule):
    """What `rpinn residuals` did before diagnose held the pipeline (two evaluations of the record)."""
    if nominal is not None:
        cal = calibrate_generator(gen, nominal=nominal, source=source, **rule)
        return fdi.report.diagnose(gen, record, cal)
    cal = calibrate_generator(gen, data=record, fault_free_until=until, source=source, **rule)
    return fdi.report.diagnose(gen, record, cal, after=until)


def test_nominal_record_equals_the_old_path_and_evaluates_each_record_once(gen, records):
    nominal, record = records
    new = fdi.diagnose(gen, record, calibration=nominal, margin=3.0)
    assert gen.calls == 2                                     # the nominal record, then the record
    assert gen.comparisons <= len(gen.groups)                 # the transient zones' check, one per group at most
    assert new.to_dict() == old_path(gen, record, nominal=nominal, margin=3.0).to_dict()
    assert new.calibration.source == "fault-free record (in memory)"
    assert new.diagnosis.diagnosis == ["f3"]


def test_explicit_window_equals_the_old_path_and_evaluates_once(gen, records):
    _, record = records
    new = fdi.diagnose(gen, record, calibration=0.3)
    assert gen.calls == 1
    assert new.to_dict() == old_path(gen, record, until=0.3).to_dict()
    assert new.checked_after == 0.3 and "initial window t <= 0.3 of the data itself" in new.calibration.source
    assert new.diagnosis.diagnosis == ["f3"]


def test_default_window_is_the_first_quarter(gen, records):
    _, record = records
    new = fdi.diagnose(gen, record)
    assert gen.calls == 1
    t0, t1 = float(record["t"][0]), float(record["t"][-1])
    until = t0 + DEFAULT_FAULT_FREE_FRACTION * (t1 - t0)
    assert new.checked_after == pytest.approx(until)
    assert "no --calibrate given: default first 25 % of the record" in new.calibration.source
    assert new.to_dict() == old_path(gen, record, until=until, source=new.calibration.source).to_dict()


def test_ready_thresholds_are_used_as_they_are(gen, records):
    nominal, record = records
    cal = calibrate_generator(gen, nominal=nominal)
    gen.calls = 0
    new = fdi.diagnose(gen, record, cal)
    assert gen.calls == 1 and new.calibration is cal and new.checked_after is None
    round_trip = fdi.diagnose(gen, record, Calibration.from_dict(cal.to_dict()))
    assert round_trip.to_dict() == new.to_dict()
    with pytest.raises(DataError, match="threshold rule"):
        fdi.diagnose(gen, record, cal, quantile=0.99)


def test_window_outside_the_record_is_a_data_error(gen, records):
    _, record = records
    with pytest.raises(DataError, match="outside the record") as info:
        fdi.diagnose(gen, record, calibration=5.0)
    assert "--fault-free-until" in info.value.one_line()


def test_report_renders_and_plots(gen, records, tmp_path):
    pytest.importorskip("matplotlib")
    _, record = records
    rep = fdi.diagnose(gen, record, calibration=0.3)
    assert rep.to_text().splitlines()[0].startswith("calibration: initial window")
    paths = fdi.write_plots(rep, str(tmp_path / "plots"), [("f3", 0.5)])
    assert [p.name for p in paths] == ["ARR1.png", "ARR2.png", "ARR3.png"]
