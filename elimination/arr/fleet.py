"""Fleets of records: which files a ``--data`` value names, one function run per record on a Dask
cluster (failures isolated in their row, a progress bar over records), and one table writer.

Shared by :mod:`rpinn.elimination.fdi.fleet` (residuals) and :mod:`rpinn.learning.fleet` (fits).
Dask (``distributed``) and pyarrow are imported inside the functions that use them, so importing
the contract stays stdlib + numpy.

The cluster: a library function takes ``client`` (a ``dask.distributed.Client``), or
``scheduler`` (the address of a running scheduler), or neither: then a ``LocalCluster`` sized to
the cores is started for the call and closed after it: one single-threaded worker process per core
(``processes=True``, the default of residuals and fits: numpy's residual evaluation holds the GIL
for part of its time, so threads of one process do not scale), or threads of this process
(``processes=False``: no start-up, no pickling; for small fleets and tests). Worker processes are
started without Dask's ``MALLOC_TRIM_THRESHOLD_`` (see :data:`WORKER_ENV_DROPPED`).
"""
from __future__ import annotations

import contextlib
import csv
import glob
import io
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

from .errors import DataError, RpinnError

#: File suffixes a folder given as ``--data`` is searched for.
RECORD_SUFFIXES = (".csv", ".npz", ".parquet")

#: Variables of Dask's ``distributed.nanny.pre-spawn-environ`` left out of the worker processes that
#: :func:`fleet_client` starts. ``MALLOC_TRIM_THRESHOLD_`` (Dask sets 65536) pins glibc's mmap
#: threshold at its 128 KiB default, so every array of more than 16k doubles is a fresh ``mmap``
#: whose pages are faulted in and zeroed again: the residual evaluation of a 1e5-sample record
#: took 1.7x the CPU time of the same evaluation in the client process (bench/fleet.py).
WORKER_ENV_DROPPED = ("MALLOC_TRIM_THRESHOLD_",)


def is_many(spec: str | os.PathLike) -> bool:
    """True when ``spec`` names several records: a glob pattern or a folder."""
    s = str(spec)
    return glob.has_magic(s) or Path(s).is_dir()


def record_paths(spec: str | os.PathLike) -> list[str]:
    """The records a ``--data`` value names, sorted: a glob pattern, a folder (its CSV/NPZ/Parquet
    files, sidecars ``*.json`` left out) or one file.

    Raises
    ------
    DataError
        Nothing matches.
    """
    s = str(spec)
    if Path(s).is_dir():
        found = sorted(str(p) for p in Path(s).iterdir() if p.is_file() and p.suffix in RECORD_SUFFIXES)
    elif glob.has_magic(s):
        found = sorted(p for p in glob.glob(s) if Path(p).is_file() and not p.endswith(".json"))
    else:
        found = [s] if Path(s).is_file() else []
    if not found:
        raise DataError("no record matches", file=s,
                        fix=f"give a file, a folder of {'/'.join(RECORD_SUFFIXES)} files, or a glob such as "
                            f"'fleet/*.parquet' (quoted, so that the shell does not expand it)")
    return found


def record_name(path: str) -> str:
    """A record's name in tables and file names: its file name without the suffix."""
    name = Path(path).name
    for suffix in RECORD_SUFFIXES:
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


# -- the cluster -----------------------------------------------------------------------------------

@contextlib.contextmanager
def fleet_client(client: Any = None, *, scheduler: str | None = None, processes: bool = False,
                 workers: int | None = None) -> Iterator[Any]:
    """A ``dask.distributed.Client``: ``client`` as given, one connected to ``scheduler``, or a
    ``LocalCluster`` of ``workers`` (default: the cores) closed on exit.

    ``processes=True``: one single-threaded worker process per core (residuals, torch fits), started
    without :data:`WORKER_ENV_DROPPED`; ``processes=False``: one worker per core as threads of this
    process (no start-up, no pickling; the GIL limits the speed-up).
    """
    if client is not None:
        yield client
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise DataError("fleets need dask's distributed scheduler", where="--data",
                        fix="pip install 'dask[array,dataframe]' distributed") from None
    if scheduler:
        try:
            c = Client(scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise DataError(f"cannot connect to the Dask scheduler ({exc})", where=f"--scheduler {scheduler}",
                            fix="start one (dask scheduler; dask worker ADDRESS) or leave --scheduler out") from None
        try:
            yield c
        finally:
            c.close()
        return
    n = int(workers or os.cpu_count() or 1)
    if n < 1:
        raise DataError(f"{n} workers", where="--workers", fix="give at least 1 (default: the cores)")
    import dask
    # a None value is Dask's way of leaving a pre-spawn variable unset
    with dask.config.set({f"distributed.nanny.pre-spawn-environ.{k}": None for k in WORKER_ENV_DROPPED}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=":0",
                               silence_logs=40)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def guarded(fn: Callable, item: Any, *args, **kwargs) -> dict[str, Any]:
    """``{"ok": True, "value": fn(item, …)}``, or ``{"ok": False, "error": one line}``: one record's
    failure is reported in its row and never stops the others."""
    try:
        return {"ok": True, "value": fn(item, *args, **kwargs)}
    except RpinnError as exc:
        return {"ok": False, "error": str(exc).splitlines()[0] if str(exc) else type(exc).__name__}
    except Exception as exc:  # noqa: BLE001 (any failure of one record is that record's row)
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}".splitlines()[0]}


class Progress:
    """A one-line progress bar over records on stderr (``records 12/200, 1 failed, 3.4 s``); shown
    only when stderr is a terminal unless ``enabled``."""

    def __init__(self, total: int, *, enabled: bool | None = None, stream=None, what: str = "records"):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else bool(enabled)
        self.total, self.done, self.failed, self.what = total, 0, 0, what
        self.start = time.perf_counter()

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        if self.enabled:
            width = 30
            k = int(width * self.done / max(self.total, 1))
            fail = f", {self.failed} failed" if self.failed else ""
            self.stream.write(f"\r[{'#' * k}{'.' * (width - k)}] {self.what} {self.done}/{self.total}{fail}, "
                              f"{time.perf_counter() - self.start:.1f} s")
            self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def map_records(client: Any, fn: Callable, items: Sequence[Any], *args, progress: bool | None = None,
                shared: dict[str, Any] | None = None, **kwargs) -> list[dict[str, Any]]:
    """``guarded(fn, item, *args, **shared, **kwargs)`` for every item on ``client``'s workers, in
    the items' order. ``shared`` values (e.g. a residual generator) are scattered once to every
    worker instead of travelling with each task."""
    from distributed import as_completed

    shared = dict(shared or {})
    if shared:
        # hash=False: keys of this call only (content-hashed keys are shared with an earlier call on the
        # same client, whose release of them then cancels this call's tasks: 'lost dependencies')
        handles = client.scatter(list(shared.values()), broadcast=True, hash=False)
        shared = dict(zip(shared, handles))
    futures = [client.submit(guarded, fn, item, *args, pure=False, **shared, **kwargs) for item in items]
    index = {f.key: i for i, f in enumerate(futures)}
    out: list[dict[str, Any] | None] = [None] * len(items)
    bar = Progress(len(items), enabled=progress)
    try:
        for fut in as_completed(futures):
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 (a worker lost: that record's row says so)
                res = {"ok": False, "error": f"{type(exc).__name__}: {exc}".splitlines()[0]}
            out[index[fut.key]] = res
            bar.update(res["ok"])
    finally:
        bar.close()
    return out  # type: ignore[return-value]


# -- tables ----------------------------------------------------------------------------------------

def _cell(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (list, tuple)):
        return ";".join(str(x) for x in v)
    if hasattr(v, "item"):  # numpy scalars
        return v.item()
    return v


def table_columns(rows: Iterable[dict[str, Any]]) -> list[str]:
    """Column names in first-seen order over all rows."""
    cols: dict[str, None] = {}
    for r in rows:
        cols.update(dict.fromkeys(r))
    return list(cols)


def table_csv(rows: Sequence[dict[str, Any]]) -> str:
    """CSV text of flat rows (lists joined with ``;``, missing and non-finite cells empty)."""
    cols = table_columns(rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow(["" if _cell(r.get(c)) is None else _cell(r.get(c)) for c in cols])
    return buf.getvalue()


def write_table(rows: Sequence[dict[str, Any]], path: str | os.PathLike) -> None:
    """Write flat rows to ``path``: Parquet (pyarrow) when it ends in ``.parquet``, CSV otherwise."""
    path = str(path)
    try:
        if path.endswith(".parquet"):
            import pyarrow as pa
            import pyarrow.parquet as pq
            cols = table_columns(rows)
            data = {c: [_cell(r.get(c)) for r in rows] for c in cols}
            pq.write_table(pa.table(data), path)
        else:
            Path(path).write_text(table_csv(rows))
    except OSError as exc:
        raise DataError(f"cannot write the table ({exc.strerror or exc})", file=path,
                        fix="check that the folder exists and is writable") from None


def read_table_rows(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Rows of a table written by :func:`write_table` (Parquet or CSV; CSV cells as strings)."""
    path = str(path)
    if path.endswith(".parquet"):
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pylist()
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


__all__ = ["RECORD_SUFFIXES", "WORKER_ENV_DROPPED", "is_many", "record_paths", "record_name", "fleet_client", "guarded", "Progress",
           "map_records", "table_columns", "table_csv", "write_table", "read_table_rows"]
