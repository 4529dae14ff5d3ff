"""The bundle cache (issue 13): a hit gives the bytes a derivation gives; any change of input misses."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from rpinn.elimination import cache as C
from rpinn.elimination.budget import Budget
from rpinn.elimination.derive import derive
from rpinn.systems import load

SYSTEMS = Path(__file__).resolve().parents[2] / "systems"


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("RPINN_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def entries(folder):
    return sorted(folder.glob("*.json")) if folder.is_dir() else []


def test_the_folder_is_the_environment_variable_or_the_home_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("RPINN_CACHE", str(tmp_path / "x"))
    assert C.cache_dir() == tmp_path / "x"
    monkeypatch.delenv("RPINN_CACHE")
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    assert C.cache_dir() == Path.home() / ".cache" / "rpinn"


def test_cached_and_uncached_bundles_are_byte_identical(folder):
    model = load("dc_motor")
    fresh = derive(model).to_json()
    first = C.derive_cached(model)
    assert first.to_json() == fresh
    [entry] = entries(folder)
    assert entry.name.startswith("dc_motor-") and entry.read_text() == fresh
    hit = C.derive_cached(model)
    assert hit is not first and hit.to_json() == fresh
    assert C.derive_cached(model, cache=False).to_json() == fresh


def test_a_hit_does_not_derive(folder, monkeypatch):
    model = load("dc_motor")
    C.derive_cached(model)
    import rpinn.elimination.derive as D
    monkeypatch.setattr(D, "derive", lambda *a, **k: pytest.fail("derived despite the cache"))
    assert C.derive_cached(model).arrs


def test_options_are_part_of_the_key(folder):
    model = load("dc_motor")
    keys = {C.cache_key(model), C.cache_key(model, "derivation"), C.cache_key(model, mso="MSO2"),
            C.cache_key(model, budget=Budget(max_terms=5)), C.cache_key(model, whole_model=True)}
    assert len(keys) == 5
    assert C.cache_key(model, mso=["MSO2", "MSO1"]) == C.cache_key(model, mso=["MSO1", "MSO2"])
    partial = C.derive_cached(model, "groebner", budget=Budget(max_terms=5))
    assert partial.failures and C.derive_cached(model, "groebner").failures == []


def test_a_changed_model_file_misses(folder, tmp_path):
    path = tmp_path / "m.yaml"
    shutil.copy(SYSTEMS / "two_compartment.yaml", path)
    before = C.derive_cached(load(str(path)))
    text = path.read_text()
    path.write_text(text + "\n# a comment changes the file\n")
    after = C.derive_cached(load(str(path)))
    assert len(entries(folder)) == 2 and after.to_json() == before.to_json()


def test_a_corrupt_entry_is_a_miss(folder):
    model = load("dc_motor")
    fresh = C.derive_cached(model).to_json()
    [entry] = entries(folder)
    entry.write_text("{not json")
    assert C.derive_cached(model).to_json() == fresh and entry.read_text() == fresh


def test_time_failures_are_not_stored(folder):
    model = load("dc_motor")
    bundle = derive(model, "groebner", budget=Budget(max_terms=5))
    assert C._storable(bundle)
    bundle.failures = [{"mso": "MSO1", "method": "ritt", "error": "time budget of 2 s exceeded during reduction"}]
    assert not C._storable(bundle)


def test_an_auto_arr_found_after_a_timeout_is_not_stored(folder):
    """With --method auto, a later method may give the ARR because an earlier one ran out of time:
    which one depends on the machine's speed."""
    bundle = derive(load("dc_motor"), mso="MSO2")
    assert bundle.method == "auto" and C._storable(bundle)
    bundle.arrs[0].attempts = [{"method": "groebner", "error": "expression size budget exceeded: 9 terms > 5"}]
    assert C._storable(bundle)
    bundle.arrs[0].attempts = [{"method": "groebner", "error": "time budget of 1 s exceeded during Gröbner basis"}]
    assert not C._storable(bundle)


def test_the_suite_has_its_own_cache():
    folder = Path(__import__("os").environ["RPINN_CACHE"])
    assert folder.name.startswith("rpinn-test-cache-") and Path.home() not in folder.parents
