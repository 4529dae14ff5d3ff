"""Method options: frozen dataclasses validated at construction; the bundle records the provenance."""
from __future__ import annotations

import dataclasses
import json

import pytest

from rpinn.elimination.arr import ArrBundle, FormatError
from rpinn.elimination.derive import derive
from rpinn.elimination.methods import REGISTRY, Groebner, GroebnerOptions, Ritt

from helpers import ALL_METHODS


@pytest.mark.parametrize("name", ALL_METHODS)
def test_options_are_frozen_and_recorded(name):
    method = REGISTRY[name]()
    assert dataclasses.is_dataclass(method.options)
    fields = dataclasses.fields(method.options)
    if fields:
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(method.options, fields[0].name, None)
    prov = method.provenance()
    assert prov["method"] == name and prov["options"] == dataclasses.asdict(method.options)
    json.dumps(prov)


def test_options_are_validated_at_construction():
    with pytest.raises(ValueError):
        Groebner(coefficients="ring")
    with pytest.raises(ValueError):
        GroebnerOptions(complete="yes")
    with pytest.raises(ValueError):
        Ritt(factor=1)
    assert Groebner(complete=True).options == Groebner(GroebnerOptions(complete=True)).options
    assert Groebner("field").coefficients == "field"


def test_bundle_records_method_and_options():
    bundle = derive("friction_linear", Groebner(complete=True), mso="MSO5")
    d = json.loads(bundle.to_json())
    assert d["provenance"] == {"method": "groebner",
                               "options": {"coefficients": "variables", "complete": True, "saturate": True}}
    back = ArrBundle.from_json(bundle.to_json())
    assert back.provenance == d["provenance"] and back.to_json() == bundle.to_json()
    d["provenance"]["method"] = "ritt"
    with pytest.raises(FormatError, match="provenance"):
        ArrBundle.from_dict(d)
