"""Fleet residuals on Dask: N simulated friction-drive records (a fifth with faults) on 1 vs 2 workers
in the same run, and the peak memory of one long record diagnosed out of core.

    .venv/bin/python bench/fleet.py                       # the issue's sizes: 200 x 1e5, one 1e8 record
    .venv/bin/python bench/fleet.py --records 20 --samples 100000 --long 10000000   # reduced

Records are written as Parquet (+ a sidecar with the jump times). The long record is the nominal
record tiled with its time shifted (uniform grid), written by row groups; its peak memory is the
process's maximum resident set (ru_maxrss) of a child that only diagnoses it.
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


def write(path, t, cols, jumps):
    pq.write_table(pa.table({"t": t, **cols}), path, row_group_size=1 << 20)
    Path(path + ".json").write_text(json.dumps({"jump_times": jumps}))


def make_fleet(folder, n_records, samples):
    from rpinn.elimination import simulation as sim
    from rpinn.systems import load
    model = load("friction")
    dt = 1e-4
    for i in range(n_records):
        faults = [sim.parse_fault(f"f{1 + i % 3}=2.0@{0.5 * samples * dt:g}")] if i % 5 == 4 else []
        r = sim.simulate(model, seed=i + 1, snr_db=50.0, t_end=samples * dt, dt=dt, faults=faults)
        write(f"{folder}/r{i:03d}.parquet", r.t, {**r.inputs, **r.outputs}, r.jump_times)
    return model


def long_record(path, nominal, n):
    d = json.loads(Path(nominal + ".json").read_text())
    tab = pq.read_table(nominal)
    base = {c: tab.column(c).to_numpy() for c in tab.column_names}
    m = len(base["t"])
    dt = float(base["t"][1] - base["t"][0])
    writer, jumps = None, {k: [] for k in d["jump_times"]}
    for k in range(0, n, m):
        size = min(m, n - k)
        t = (np.arange(k, k + size) * dt)
        cols = {c: base[c][:size] for c in base if c != "t"}
        table = pa.table({"t": t, **cols})
        writer = writer or pq.ParquetWriter(path, table.schema)
        writer.write_table(table, row_group_size=1 << 20)
        for u, times in d["jump_times"].items():
            jumps[u] += [k * dt + x for x in times if x < size * dt] + ([k * dt] if k else [])
    writer.close()
    Path(path + ".json").write_text(json.dumps({"jump_times": {u: sorted(set(v)) for u, v in jumps.items()}}))


CHILD = """
import resource, sys, time
from rpinn.systems import load
from rpinn.elimination.fdi import ResidualGenerator, calibrate_generator
from rpinn.elimination.fdi.chunked import diagnose_chunked
from rpinn.elimination.fdi.fleet import load_record
g = ResidualGenerator(load("friction").derive())
cal = calibrate_generator(g, nominal=load_record(g, sys.argv[2]))
t0 = time.perf_counter()
rep = diagnose_chunked(g, sys.argv[1], cal)
print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, rep.diagnosis.diagnosis)
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--records", type=int, default=200)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--long", type=int, default=100_000_000)
    a = ap.parse_args()
    from distributed import Client, LocalCluster

    from rpinn.elimination.fdi import ResidualGenerator
    from rpinn.elimination.fdi.fleet import diagnose_fleet
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        model = make_fleet(folder, a.records, a.samples)
        print(f"{a.records} records x {a.samples} samples simulated in {time.perf_counter() - t0:.1f} s")
        gen = ResidualGenerator(model.derive())
        nominal = f"{folder}/r000.parquet"
        secs = {}
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                              silence_logs=40) as cluster, Client(cluster) as client:
                diagnose_fleet(gen, [nominal], nominal, client=client, progress=False)  # warm the workers
                t0 = time.perf_counter()
                rows = diagnose_fleet(gen, f"{folder}/r*.parquet", nominal, client=client, progress=False)
                secs[workers] = time.perf_counter() - t0
            ok = sum(r["status"] == "ok" for r in rows)
            found = sum(bool(r.get("diagnosis")) for r in rows)
            print(f"{workers} worker(s): {secs[workers]:.2f} s, {ok}/{len(rows)} ok, {found} with a diagnosis")
        print(f"speed-up 2 vs 1 workers: {secs[1] / secs[2]:.2f}x")
        path = f"{folder}/long.parquet"
        long_record(path, nominal, a.long)
        out = subprocess.run([sys.executable, "-c", CHILD, path, nominal], capture_output=True, text=True)
        if out.returncode:
            print(out.stderr[-2000:])
            return
        sec, rss, diag = out.stdout.split(maxsplit=2)
        print(f"out of core: {a.long:.0e} samples in {float(sec):.1f} s, peak RSS {float(rss):.0f} MB, "
              f"diagnosis {diag.strip()}")


if __name__ == "__main__":
    main()
