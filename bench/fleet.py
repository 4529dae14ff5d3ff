"""Fleet residuals on Dask: N friction-drive records (a fifth with faults) on 1 vs 2 workers in the same
run, and the peak memory and time of one long record diagnosed out of core by ``rpinn residuals``.

    .venv/bin/python bench/fleet.py                                  # the issue's sizes: 200 x 1e5, one 1e8 record
    .venv/bin/python bench/fleet.py --records 40 --long 10000000     # reduced
    .venv/bin/python bench/fleet.py --long 0                         # the speed-up only
    .venv/bin/python bench/fleet.py --cli --threads                  # also the CLI end to end, and threads

What is measured, and how:

- **records**: ``--distinct`` records (default 20, every fifth with an additive fault f1/f2/f3 from the
  middle on) are simulated at 50 dB, and the fleet's ``--records`` Parquet files (+ sidecars) are
  copies of them in turn (simulating 200 records would take longer than evaluating them; the
  evaluation does not know that two files are equal).
- **speed-up**: for 1 and 2 workers, a local cluster exactly as ``rpinn residuals`` starts it
  (``fleet_client``: one single-threaded worker process per worker), warmed on two records, then
  ``diagnose_fleet`` over all records with ``--calibrate`` one nominal record (calibrated once, on
  the client, inside the timed span). Wall time, and the CPU seconds of the worker processes and of
  this process (the client and scheduler) -- on a machine shared with other work the wall-time
  speed-up says little, the CPU seconds say whether the work itself grew. ``--threads`` adds the
  same for worker threads of this process (``processes=False``).
- **end to end** (``--cli``, off by default to keep the full run under 10 minutes): ``rpinn residuals friction --data 'DIR/*.parquet' --calibrate NOMINAL
  --workers N -o table.parquet`` as a subprocess (derivation from the cache, cluster start-up included).
- **out of core**: a ``--long``-sample record, the nominal record's signals repeated with the time
  running on (a uniform grid; jump times in the sidecar), written by row groups of 2^20 rows (never
  the whole in memory) to ``--tmp``, then ``rpinn residuals friction --data LONG --calibrate NOMINAL
  -o report.json`` as a subprocess: its wall time, the peak of the summed resident memory of its
  process tree (psutil, sampled every 0.1 s) and the largest ``ru_maxrss`` of a child. The file is
  deleted afterwards.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pyarrow as pa
import pyarrow.parquet as pq

ROW_GROUP = 1 << 20
RPINN = str(Path(sys.executable).with_name("rpinn"))


def write(path, t, cols, jumps):
    pq.write_table(pa.table({"t": t, **cols}), path, row_group_size=ROW_GROUP)
    Path(path + ".json").write_text(json.dumps({"jump_times": jumps}))


def make_fleet(folder, n_records, samples, distinct):
    """``n_records`` Parquet records, copies in turn of ``distinct`` simulated ones (every fifth faulty)."""
    from rpinn.elimination import simulation as sim
    from rpinn.systems import load
    model = load("friction")
    dt = 1e-4
    base = []
    for i in range(min(distinct, n_records)):
        faults = [sim.parse_fault(f"f{1 + (i // 5) % 3}=2.0@{0.5 * samples * dt:g}")] if i % 5 == 4 else []
        r = sim.simulate(model, seed=i + 1, snr_db=50.0, t_end=samples * dt, dt=dt, faults=faults)
        path = f"{folder}/base{i:03d}.parquet"
        write(path, r.t, {**r.inputs, **r.outputs}, r.jump_times)
        base.append(path)
    for i in range(n_records):
        src = base[i % len(base)]
        shutil.copyfile(src, f"{folder}/fleet/r{i:03d}.parquet")
        shutil.copyfile(src + ".json", f"{folder}/fleet/r{i:03d}.parquet.json")
    return model, base[0]


def long_record(path, nominal, n):
    """``n`` samples: the nominal record's signals repeated, time running on; row groups of ROW_GROUP rows."""
    d = json.loads(Path(nominal + ".json").read_text())
    tab = pq.read_table(nominal)
    base = {c: tab.column(c).to_numpy() for c in tab.column_names}
    m = len(base["t"])
    dt = float(base["t"][1] - base["t"][0])
    schema = pa.schema([(c, pa.float64()) for c in base])
    jumps = {u: [] for u in d["jump_times"]}
    with pq.ParquetWriter(path, schema) as writer:
        for k in range(0, n, ROW_GROUP):
            idx = np.arange(k, min(k + ROW_GROUP, n))
            cols = {c: (idx * dt if c == "t" else base[c][idx % m]) for c in base}
            writer.write_table(pa.table(cols, schema=schema), row_group_size=ROW_GROUP)
    for start in range(0, n, m):
        for u, times in d["jump_times"].items():
            # the tile's own jumps, and one where the repeated input restarts (unless it is continuous there)
            jumps[u] += [start * dt + x for x in times if start + x / dt < n] + ([start * dt] if start else [])
    Path(path + ".json").write_text(json.dumps({"jump_times": {u: sorted(set(v)) for u, v in jumps.items()}}))


def tree_cpu(proc):
    total = 0.0
    for p in [proc, *proc.children(recursive=True)]:
        try:
            c = p.cpu_times()
            total += c.user + c.system
        except psutil.Error:
            pass
    return total


def run_sampled(cmd):
    """Run ``cmd``; (wall s, peak summed RSS of its process tree in MB, max child ru_maxrss MB, completed)."""
    peak = [0]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ps = psutil.Process(proc.pid)
    done = threading.Event()

    def sample():
        while not done.is_set():
            rss = 0
            try:
                for p in [ps, *ps.children(recursive=True)]:
                    rss += p.memory_info().rss
            except psutil.Error:
                pass
            peak[0] = max(peak[0], rss)
            done.wait(0.1)
    th = threading.Thread(target=sample, daemon=True)
    th.start()
    out, err = proc.communicate()
    done.set()
    th.join()
    wall = time.perf_counter() - t0
    maxrss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return wall, peak[0] / 2**20, maxrss, subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def speedup(folder, nominal, gen, table, processes=True):
    from rpinn.elimination.arr.fleet import fleet_client
    from rpinn.elimination.fdi.fleet import diagnose_fleet
    me = psutil.Process()
    secs = {}
    kind = "worker process" if processes else "worker thread"
    for workers in (1, 2):
        with fleet_client(workers=workers, processes=processes) as client:
            diagnose_fleet(gen, sorted(glob.glob(f"{folder}/fleet/r*.parquet"))[:2], nominal, client=client,
                           progress=False)  # warm the workers (imports, the scattered generator)
            load0, cpu0 = os.getloadavg()[0], tree_cpu(me)
            own0 = time.process_time()
            t0 = time.perf_counter()
            rows = diagnose_fleet(gen, f"{folder}/fleet/r*.parquet", nominal, client=client, progress=False)
            secs[workers] = wall = time.perf_counter() - t0
            own = time.process_time() - own0
            worker_cpu = tree_cpu(me) - cpu0 - own
            load1 = os.getloadavg()[0]
        ok = sum(r["status"] == "ok" for r in rows)
        found = sum(bool(r.get("diagnosis")) for r in rows)
        errors = sorted({r["error"] for r in rows if r["status"] != "ok"})
        if errors:
            print(f"{kind}s, {workers}: {len(rows) - ok} records failed: {'; '.join(errors[:3])}")
        table.append((f"library, {workers} {kind}{'es' if workers > 1 and processes else 's' if workers > 1 else ''}",
                      f"{wall:.2f}",
                      f"{worker_cpu:.2f}" if processes else "(in client)", f"{own:.2f}", f"{ok}/{len(rows)} ok, {found} diagnosed",
                      f"{load0:.1f}/{load1:.1f}"))
    return secs[1] / secs[2]


def cli_runs(folder, nominal, table):
    secs = {}
    for workers in (1, 2):
        load0 = os.getloadavg()[0]
        wall, _, _, out = run_sampled([RPINN, "residuals", "friction", "--data", f"{folder}/fleet/r*.parquet",
                                       "--calibrate", nominal, "--workers", str(workers),
                                       "-o", f"{folder}/table{workers}.parquet"])
        if out.returncode:
            print(out.stderr[-2000:])
            return None
        secs[workers] = wall
        rows = pq.read_table(f"{folder}/table{workers}.parquet").to_pylist()
        ok = sum(r["status"] == "ok" for r in rows)
        table.append((f"rpinn residuals, {workers} worker{'s' if workers > 1 else ''}", f"{wall:.2f}", "-", "-",
                      f"{ok}/{len(rows)} ok", f"{load0:.1f}/{os.getloadavg()[0]:.1f}"))
    return secs[1] / secs[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=200)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--distinct", type=int, default=20, help="simulated records the fleet's files copy in turn")
    ap.add_argument("--long", type=int, default=100_000_000, help="samples of the out-of-core record (0: skip)")
    ap.add_argument("--cli", action=argparse.BooleanOptionalAction, default=False,
                    help="also time `rpinn residuals` end to end on 1 and 2 workers (about 1.5 min more)")
    ap.add_argument("--threads", action="store_true",
                    help="also time worker threads of this process (processes=False) on 1 and 2 workers")
    ap.add_argument("--tmp", default=None, help="folder for the records (default: the system's temporary folder)")
    a = ap.parse_args()
    from rpinn.elimination.fdi import ResidualGenerator
    print(f"machine: {os.cpu_count()} cores, load average {' '.join(f'{x:.1f}' for x in os.getloadavg())} "
          "(timings on a shared machine are inflated; compare CPU seconds)")
    with tempfile.TemporaryDirectory(dir=a.tmp) as folder:
        Path(folder, "fleet").mkdir()
        t0 = time.perf_counter()
        model, nominal = make_fleet(folder, a.records, a.samples, a.distinct)
        print(f"{a.records} records x {a.samples} samples ({min(a.distinct, a.records)} simulated, the rest copies) "
              f"written in {time.perf_counter() - t0:.1f} s")
        gen = ResidualGenerator(model.derive())
        table = []
        lib = speedup(folder, nominal, gen, table)
        threads = speedup(folder, nominal, gen, table, processes=False) if a.threads else None
        cli = cli_runs(folder, nominal, table) if a.cli else None
        head = ("run", "wall s", "worker CPU s", "client CPU s", "rows", "load before/after")
        widths = [max(len(str(r[i])) for r in [head, *table]) for i in range(len(head))]
        print("\n" + "  ".join(h.ljust(w) for h, w in zip(head, widths)))
        for r in table:
            print("  ".join(str(c).ljust(w) for c, w in zip(r, widths)))
        print(f"\nspeed-up 2 vs 1 workers (wall): library {lib:.2f}x" + (f", rpinn residuals {cli:.2f}x" if cli else "")
              + (f", threads {threads:.2f}x" if threads else "") + "  (aim: >= 1.8x on 2 idle cores)")
        if a.long:
            path = f"{folder}/long.parquet"
            t0 = time.perf_counter()
            long_record(path, nominal, a.long)
            size = os.path.getsize(path) / 2**30
            from rpinn.elimination.fdi.fleet import MAX_IN_MEMORY
            how = "out of core" if a.long > MAX_IN_MEMORY else f"in memory (not over MAX_IN_MEMORY = {MAX_IN_MEMORY:.0e})"
            print(f"\nlong record, {how}: {a.long:.3g} samples written in {time.perf_counter() - t0:.1f} s "
                  f"({size:.2f} GiB)")
            wall, peak, maxrss, out = run_sampled([RPINN, "residuals", "friction", "--data", path, "--calibrate",
                                                   nominal, "--format", "json", "-o", f"{folder}/long.json"])
            os.remove(path)
            if out.returncode:
                print(out.stderr[-2000:])
                return
            rep = json.loads(Path(f"{folder}/long.json").read_text())
            print(f"rpinn residuals on it: {wall:.1f} s, peak RSS of the process tree {peak:.0f} MB "
                  f"(largest child ru_maxrss {maxrss:.0f} MB; aim <= 1024 MB), diagnosis {rep['diagnosis'] or 'none'}")


if __name__ == "__main__":
    main()
