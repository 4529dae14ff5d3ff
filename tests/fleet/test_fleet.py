"""Fleets on a real Dask LocalCluster (two in-process workers): rows equal to the single-record path,
a failing record isolated in its row, chunked evaluation equal to the whole, Parquet and CSV globs."""
from __future__ import annotations

import json

import numpy as np
import pytest

from rpinn.elimination.arr import fleet as F

distributed = pytest.importorskip("distributed")
pa = pytest.importorskip("pyarrow")
import pyarrow.parquet as pq  # noqa: E402


@pytest.fixture(scope="module")
def model():
    from rpinn.systems import load
    return load("friction")


@pytest.fixture(scope="module")
def generator(model):
    from rpinn.elimination.fdi import ResidualGenerator
    return ResidualGenerator(model.derive())


@pytest.fixture(scope="module")
def fleet_dir(tmp_path_factory, model):
    from rpinn.elimination import simulation as sim
    d = tmp_path_factory.mktemp("fleet")
    for i in range(3):
        faults = [sim.parse_fault("f1=2.0@0.5")] if i == 2 else []
        res = sim.simulate(model, seed=i + 1, snr_db=50.0, t_end=0.6, faults=faults)
        res.to_csv(str(d / f"r{i}.csv"))
        data = model.load_data(str(d / f"r{i}.csv"))
        cols = {"t": data.t, **data.inputs, **data.outputs}
        pq.write_table(pa.table(cols), str(d / f"r{i}.parquet"), row_group_size=1000)
        (d / f"r{i}.parquet.json").write_text(json.dumps({"jump_times": data.jump_times}))
    (d / "broken.csv").write_text("t,U\n0,1\n1,2\n")
    return d


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        with distributed.Client(c) as cl:
            yield cl


def test_record_paths(fleet_dir):
    assert [p.rsplit("/", 1)[1] for p in F.record_paths(str(fleet_dir / "*.parquet"))] == \
        ["r0.parquet", "r1.parquet", "r2.parquet"]
    assert len(F.record_paths(str(fleet_dir))) == 7  # the folder: csv + parquet, sidecars left out
    assert F.is_many(str(fleet_dir)) and F.is_many("x/*.csv") and not F.is_many(str(fleet_dir / "r0.csv"))
    with pytest.raises(F.DataError, match="no record matches"):
        F.record_paths(str(fleet_dir / "*.npz"))


def test_parquet_loads_like_csv(fleet_dir, model):
    a, b = model.load_data(str(fleet_dir / "r1.csv")), model.load_data(str(fleet_dir / "r1.parquet"))
    assert np.array_equal(a.t, b.t) and all(np.array_equal(a.outputs[k], b.outputs[k]) for k in a.outputs)
    assert a.jump_times == b.jump_times


@pytest.mark.parametrize("pattern", ["*.csv", "*.parquet"])
def test_rows_equal_single_record_path_and_failure_isolated(fleet_dir, generator, client, pattern):
    from rpinn.elimination.fdi import calibrate_generator, diagnose
    from rpinn.elimination.fdi.fleet import diagnose_fleet, load_record, pinned_for, report_row
    nominal = str(fleet_dir / "r0.csv")
    rows = diagnose_fleet(generator, str(fleet_dir / pattern), nominal, client=client, progress=False)
    # thresholds made once, with the nominal record's windows, and every record evaluated with them
    pinned = pinned_for(generator, load_record(generator, nominal))
    cal = calibrate_generator(pinned, nominal=load_record(generator, nominal))
    by = {r["record"]: r for r in rows}
    for name in ("r0", "r1", "r2"):
        single = report_row(diagnose(pinned, load_record(generator, str(fleet_dir / f"{name}{pattern[1:]}")), cal))
        assert by[name]["status"] == "ok"
        assert {k: by[name][k] for k in single} == single
    assert "f1" in by["r2"]["diagnosis"]
    if pattern == "*.csv":
        assert by["broken"]["status"] == "error" and "missing column" in by["broken"]["error"]


def test_chunked_equals_whole(fleet_dir, generator, model):
    from rpinn.elimination.fdi.chunked import evaluate_chunked
    data = model.load_data(str(fleet_dir / "r2.csv"))
    whole, parts = generator.evaluate(data), evaluate_chunked(generator, data, parts=10)
    assert parts.noise == whole.noise and parts.jump_times == whole.jump_times
    assert parts.differentiator == whole.differentiator
    for k in whole.names:
        assert np.array_equal(parts.valid[k], whole.valid[k])
        scale = np.abs(whole.values[k]).max()
        np.testing.assert_allclose(parts.values[k], whole.values[k], rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(parts.scale[k], np.broadcast_to(whole.scale[k], whole.t.shape), rtol=1e-10)
        np.testing.assert_allclose(parts.statistic(k), whole.statistic(k), rtol=1e-9, atol=1e-9)


def test_out_of_core_diagnosis_equals_in_memory(fleet_dir, generator, model):
    from rpinn.elimination.fdi import calibrate_generator, diagnose
    from rpinn.elimination.fdi.chunked import ChunkSource, diagnose_chunked
    from rpinn.elimination.fdi.fleet import report_row
    cal = calibrate_generator(generator, nominal=model.load_data(str(fleet_dir / "r0.csv")))
    path = str(fleet_dir / "r2.parquet")
    src = ChunkSource.parquet(path, sorted(generator.orders), chunk=700)
    a = report_row(diagnose_chunked(generator, src, cal))
    b = report_row(diagnose(generator, model.load_data(path), cal))
    assert a["diagnosis"] == b["diagnosis"] and a["alarmed"] == b["alarmed"]
    for k, v in b.items():
        if isinstance(v, float):
            assert a[k] == pytest.approx(v, rel=1e-9), k
        else:
            assert a[k] == v, k


def test_exact_order_statistics(tmp_path):
    from rpinn.elimination.fdi.chunked import Spill, median
    x = np.random.default_rng(0).standard_normal(10_001) ** 3
    s = Spill(str(tmp_path), "x")
    for part in np.array_split(x, 7):
        s.append(part)
    assert median(s.close()) == np.median(x)


def test_fit_fleet(fleet_dir, model, client, tmp_path):
    from dataclasses import replace

    from rpinn.learning import FitConfig
    from rpinn.learning.fleet import fit_fleet
    cfg = replace(FitConfig(), hidden=(8, 8), warmup_epochs=5, warmup_lbfgs=5, epochs=3, lbfgs_iters=5,
                  batch_size=64, max_seconds=5.0)
    rows = fit_fleet(model, [str(fleet_dir / "r0.csv"), str(fleet_dir / "broken.csv")], cfg, refine="none",
                     client=client, results_dir=str(tmp_path), progress=False)
    ok, bad = rows
    assert ok["status"] == "ok" and "alpha.estimate" in ok and "alpha.std_error" in ok and "alpha.identifiable" in ok
    assert (tmp_path / "r0.result.json").exists()
    assert bad["status"] == "error" and "missing column" in bad["error"]


def test_tables_round_trip(tmp_path):
    rows = [{"record": "a", "x": 1.5, "d": ["f1", "f2"]}, {"record": "b", "x": float("nan"), "err": "boom"}]
    F.write_table(rows, tmp_path / "t.parquet")
    back = F.read_table_rows(tmp_path / "t.parquet")
    assert back[0]["d"] == "f1;f2" and back[1]["x"] is None and back[1]["err"] == "boom"
    F.write_table(rows, tmp_path / "t.csv")
    assert F.read_table_rows(tmp_path / "t.csv")[1]["err"] == "boom"


# -- fleet scale (issue 16): calibration of a fleet, the cluster, out of core -----------------------

@pytest.fixture(scope="module")
def early_dir(tmp_path_factory, model):
    """A nominal record and one whose fault f3 starts at 10 % of it (inside a 25 % self-calibration)."""
    from rpinn.elimination import simulation as sim
    d = tmp_path_factory.mktemp("early")
    sim.simulate(model, seed=14, snr_db=50.0, t_end=0.6).to_csv(str(d / "n0.csv"))
    sim.simulate(model, seed=13, snr_db=50.0, t_end=0.6, faults=[sim.parse_fault("f3=2.0@0.06")]).to_csv(
        str(d / "e3.csv"))
    return d


def test_fleet_default_calibration_is_simulated_and_sees_an_early_fault(early_dir, tmp_path, client, capsys):
    from helpers import run_cli
    out = tmp_path / "t.csv"
    code, _, err = run_cli(["residuals", "friction", "--data", early_dir / "*.csv", "-o", out,
                            "--scheduler", client.scheduler.address], capsys)  # the in-process test cluster
    assert code == 0, err
    rows = {r["record"]: r for r in F.read_table_rows(out)}
    assert all("simulated by the model" in r["calibration"] for r in rows.values())
    assert "f3" in rows["e3"]["diagnosis"].split(";")
    assert rows["n0"]["status"] == "ok" and not rows["n0"]["warnings"]


def test_fleet_fault_free_until_is_each_records_window(fleet_dir, generator, client):
    from rpinn.elimination.fdi import diagnose
    from rpinn.elimination.fdi.fleet import diagnose_fleet, load_record, report_row
    paths = [str(fleet_dir / "r0.csv"), str(fleet_dir / "r2.csv")]
    rows = diagnose_fleet(generator, paths, 0.3, client=client, progress=False)
    for path, row in zip(paths, rows):
        single = report_row(diagnose(generator, load_record(generator, path), 0.3))
        assert {k: row[k] for k in single} == single
        assert row["checked_after"] == 0.3 and "t <= 0.3" in row["calibration"]


def test_fleet_rows_say_when_a_record_is_noisier_than_the_calibration(early_dir, tmp_path, generator, model, client):
    from rpinn.elimination import simulation as sim
    from rpinn.elimination.fdi.fleet import diagnose_fleet
    sim.simulate(model, seed=15, snr_db=25.0, t_end=0.6).to_csv(str(tmp_path / "noisy.csv"))
    rows = diagnose_fleet(generator, [str(early_dir / "n0.csv"), str(tmp_path / "noisy.csv")], model=model,
                          client=client, progress=False)
    assert not rows[0]["warnings"]
    assert "the noise on" in rows[1]["warnings"] and "n0.csv" in rows[1]["warnings"]
    rows = diagnose_fleet(generator, [str(early_dir / "n0.csv"), str(tmp_path / "noisy.csv")],
                          str(early_dir / "n0.csv"), client=client, progress=False)  # --calibrate: the same check
    assert not rows[0]["warnings"] and "the noise on" in rows[1]["warnings"]


def test_maps_on_one_client_keep_their_shared_values(client, generator):
    """Two fleets in a row on one client, sharing the same objects: the second's scattered values
    are its own (content-hashed keys were released by the first and its tasks cancelled)."""
    for _ in range(3):
        res = F.map_records(client, _arr_count, [1, 2, 3], progress=False, shared={"generator": generator})
        assert [r.get("value") for r in res] == [len(generator.names) + i for i in (1, 2, 3)], res


def _arr_count(item, generator):
    return len(generator.names) + item


def test_worker_processes_start_without_dask_malloc_trim():
    import os
    with F.fleet_client(workers=1, processes=True) as c:
        env = c.run(lambda: {k: os.environ.get(k) for k in (*F.WORKER_ENV_DROPPED, "OMP_NUM_THREADS")})
    (got,) = env.values()
    assert got == {"MALLOC_TRIM_THRESHOLD_": None, "OMP_NUM_THREADS": "1"}


def test_parquet_blocks_do_not_accumulate(tmp_path):
    """Reading a record by row batches keeps about one batch allocated (Arrow's read-ahead cache kept
    every batch read until the file was closed)."""
    from rpinn.elimination.fdi.chunked import ChunkSource
    n, batch = 640_000, 20_000
    t = np.arange(n) * 1e-3
    pq.write_table(pa.table({"t": t, "a": np.sin(t), "b": np.cos(t)}), str(tmp_path / "r.parquet"),
                   row_group_size=batch)
    src = ChunkSource.parquet(str(tmp_path / "r.parquet"), ["a", "b"], chunk=batch)
    base, peak, seen = pa.total_allocated_bytes(), 0, 0
    for bt, cols in src.blocks():
        seen += len(bt)
        peak = max(peak, pa.total_allocated_bytes() - base)
    assert seen == n
    assert peak < 8 * 3 * 8 * batch, peak  # 8 batches of 3 columns; the whole is 32 batches


def test_cli_one_large_record_out_of_core(fleet_dir, model, generator, monkeypatch, capsys):
    """`rpinn residuals` on one Parquet record over MAX_IN_MEMORY: never loaded whole, thresholds simulated
    by the model at the record's sampling and noise, the report equal to the in-memory one with them."""
    from helpers import run_cli

    import rpinn.cli.options as O
    from rpinn.elimination.fdi import diagnose
    from rpinn.elimination.fdi import fleet as FF
    path = str(fleet_dir / "r2.parquet")
    cal, _, pinned = FF.model_calibration(generator, model, [path])
    expected = diagnose(pinned, model.load_data(path), cal).to_dict()
    monkeypatch.setattr(FF, "MAX_IN_MEMORY", 1000)

    def whole(*a, **k):
        raise AssertionError("the record was loaded whole")
    monkeypatch.setattr(O, "load_data", whole)
    code, out, err = run_cli(["residuals", "friction", "--data", path, "--format", "json"], capsys)
    assert code == 0, err
    got = json.loads(out)
    assert got["diagnosis"] == expected["diagnosis"] and "simulated by the model" in got["calibration"]["source"]
    assert got["calibration"]["rule"] == expected["calibration"]["rule"]
    for name, a in expected["arrs"].items():
        for k, v in a.items():
            assert got["arrs"][name][k] == (pytest.approx(v, rel=1e-9) if isinstance(v, float) else v), (name, k)
    code, _, err = run_cli(["residuals", "friction", "--data", path, "--plots", fleet_dir / "p"], capsys)
    assert code == 1 and "out of core" in err and "--plots" in err


def test_order_statistics_exact_through_refinement_rounds(tmp_path, monkeypatch):
    """Small bins and a small collect limit force several refinement rounds: every order statistic
    (ties, heavy tails, both ends) equals the sorted array's."""
    from rpinn.elimination.fdi import chunked as C
    monkeypatch.setattr(C, "_BINS", 16)
    monkeypatch.setattr(C, "_COLLECT", 40)
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.standard_normal(3000) ** 5, np.full(500, 0.25), rng.integers(-3, 3, 500) * 1e-300])
    rng.shuffle(x)
    s = C.Spill(str(tmp_path), "x")
    for part in np.array_split(x, 9):
        s.append(part)
    s.close()
    ks = [0, 1, 17, 1999, 2000, 2500, 3999 - 1, len(x) - 1]
    got = C.order_statistics(s, ks)
    assert got == {k: float(np.sort(x)[k]) for k in ks}
    assert C.median(s) == np.median(x)
