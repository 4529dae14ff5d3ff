"""THE data-set format: one reader (:func:`load_data`) for every command that takes ``--data``,
one writer (:func:`write_dataset`, used by ``rpinn simulate``).

A data set is a table with a time column ``t`` and one column per measured
signal of the model (its inputs and outputs), matched by name, as CSV (UTF-8,
a byte-order mark allowed; header row, comma separated, ``#`` comment lines
allowed), ``.npz`` (one 1-D array per column) or ``.parquet``. The structure
is checked before the values: a missing, duplicate or unknown column is
reported before any bad cell, and a semicolon- or tab-separated header is
named as such. A JSON sidecar ``<file>.json`` (written by ``rpinn simulate``) is
read when present: its ``jump_times`` and its list of state columns are used.
Sampling need not be uniform.

Every problem is a :class:`~rpinn.elimination.errors.DataError` naming the file,
the line and column, what is wrong and how to fix it. numpy only: learning/ and
the FDI code import this module.
"""
from __future__ import annotations

import csv
import difflib
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import DataError
from .jumps import detect_jumps

TIME_COLUMNS = ("t", "time")


@dataclass
class DataSet:
    """Loaded measurements. ``inputs``/``outputs`` map signal names to arrays aligned with ``t``;
    ``states`` holds extra state columns declared by the sidecar (``rpinn simulate --with-states``)."""

    t: np.ndarray
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    path: str
    meta: dict[str, Any] = field(default_factory=dict)
    jump_times: dict[str, list[float]] = field(default_factory=dict)
    states: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.t.size)

    @property
    def dt(self) -> float:
        """Median sampling interval."""
        return float(np.median(np.diff(self.t)))

    @property
    def uniform(self) -> bool:
        """Whether the sampling interval is constant (to 1e-9 relative)."""
        d = np.diff(self.t)
        return bool(np.all(np.abs(d - d[0]) <= 1e-9 * max(abs(d[0]), abs(self.t[-1]))))

    def signal(self, name: str) -> np.ndarray:
        if name in self.outputs:
            return self.outputs[name]
        if name in self.inputs:
            return self.inputs[name]
        raise KeyError(name)


#: Separators of other CSV dialects, recognised in the header to say what to do.
_FOREIGN_SEPARATORS = {";": "semicolons", "\t": "tabs"}


def read_table(path: str) -> tuple[list[str], dict[str, np.ndarray]]:
    """Read a numeric CSV table: header names -> float arrays (finite values only).

    Raises
    ------
    DataError
        Unreadable file, no header, duplicate column names, a row with the wrong number of
        cells, a non-numeric cell, or NaN/inf — naming the line and the column.
    """
    header, values = _csv_table(path)
    return header, values()


def _read_text(path: str) -> str:
    """The file's text. A UTF-8 byte-order mark (Excel's "CSV UTF-8") is legitimate UTF-8 and is dropped;
    UTF-16 (Excel's "Unicode text") is named, not misread."""
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise DataError("file not found", file=path, fix="check the path") from None
    except OSError as exc:
        raise DataError(f"cannot read the file ({exc.strerror or exc})", file=path,
                        fix="give a CSV text file or a .npz file") from None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise DataError("the file is UTF-16 text", file=path,
                        fix="save it as UTF-8 CSV (comma separated), e.g. Excel's 'CSV UTF-8' format")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(f"the file is not UTF-8 text (byte {exc.start + 1})", file=path,
                        fix="give a UTF-8 CSV text file, a .npz or a .parquet file") from None


def _csv_table(path: str):
    """The header of a CSV table, checked, and a function reading its values (rows, then cells).

    The structure (header names, separators) is checked here, before any value, so that a caller can
    check the columns it needs first (:func:`load_data`: a missing column is named before a bad cell)."""
    text = _read_text(path)
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines()) if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise DataError("the file is empty", file=path, fix="write a header row 't,<signals>' and one row per sample")
    numbers = [no for no, _ in lines]
    header = [h.strip() for h in next(csv.reader([lines[0][1]]))]
    for sep, name in _FOREIGN_SEPARATORS.items():
        if any(sep in h for h in header):
            shown = lines[0][1].strip()
            raise DataError(f"the header {shown[:60]!r} is separated by {name}; rpinn reads comma-separated CSV",
                            file=path, where=f"line {numbers[0]}",
                            fix="save the table with ',' between the columns and '.' as the decimal mark "
                                "(in Excel or LibreOffice: CSV with a comma field separator)")
    for j, h in enumerate(header):
        if not h:
            raise DataError(f"column {j + 1} of the header has no name", file=path, where=f"line {numbers[0]}",
                            fix="name every column in the header row")
        if header.index(h) != j:
            raise DataError(f"column {h!r} appears twice in the header", file=path, where=f"line {numbers[0]}",
                            fix="give every column a unique name")
    try:
        float(header[0])
        raise DataError("the first row is numeric: the file has no header", file=path, where=f"line {numbers[0]}",
                        fix="add a header row naming the columns, e.g. t,U,y1,y2")
    except ValueError:
        pass

    def values() -> dict[str, np.ndarray]:
        body = list(csv.reader([ln for _, ln in lines[1:]]))
        for r, row in enumerate(body):
            if len(row) != len(header):
                raise DataError(f"the row has {len(row)} cells but the header has {len(header)} columns",
                                file=path, where=f"line {numbers[r + 1]}",
                                fix="give every row one value per column, separated by commas")
        cols: dict[str, np.ndarray] = {}
        for j, name in enumerate(header):
            cells = [row[j] for row in body]
            try:
                values = np.asarray(cells, dtype=np.float64)
            except ValueError:
                values = None
            if values is None:
                for r, cell in enumerate(cells):
                    try:
                        float(cell)
                    except ValueError:
                        raise DataError(f"{cell.strip()!r} is not a number" if cell.strip() else "empty cell",
                                        file=path, where=f"line {numbers[r + 1]}, column {name}",
                                        fix="write a plain number (e.g. 0.25 or 1e-3) in every cell") from None
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                r = int(bad[0])
                raise DataError(f"{cells[r].strip()} is not a finite value", file=path,
                                where=f"line {numbers[r + 1]}, column {name}",
                                fix="remove or repair the sample (NaN and inf cannot be fitted)")
            cols[name] = values
        cols["__lines__"] = np.asarray(numbers[1:], dtype=np.int64)
        return cols

    return header, values


def _read_npz(path: str) -> tuple[list[str], dict[str, np.ndarray]]:
    header, values = _npz_table(path)
    return header, values()


def _npz_table(path: str):
    """The column names of a .npz file and a function checking and returning its arrays."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise DataError("file not found", file=path, fix="check the path") from None
    except (OSError, ValueError) as exc:
        raise DataError(f"cannot read the .npz file ({exc})", file=path, fix="write it with numpy.savez") from None

    def values() -> dict[str, np.ndarray]:
        lengths = set()
        cols: dict[str, np.ndarray] = {}
        for name, a in arrays.items():
            if a.ndim != 1:
                raise DataError(f"array has shape {a.shape}, expected one dimension", file=path,
                                where=f"column {name}", fix="store one 1-D array per signal")
            if not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
                raise DataError(f"array has non-numeric type {a.dtype}", file=path, where=f"column {name}",
                                fix="store real floating-point numbers")
            a = a.astype(np.float64)
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                raise DataError(f"{a[bad[0]]} is not a finite value", file=path,
                                where=f"row {bad[0] + 1}, column {name}",
                                fix="remove or repair the sample (NaN and inf cannot be fitted)")
            lengths.add(a.size)
            cols[name] = a
        if len(lengths) > 1:
            sizes = ", ".join(f"{k}: {v.size}" for k, v in cols.items())
            raise DataError(f"arrays have different lengths ({sizes})", file=path,
                            fix="store one value per sample in every array")
        n = lengths.pop() if lengths else 0
        cols["__lines__"] = np.arange(1, n + 1)
        return cols

    return list(arrays), values


def _read_parquet(path: str) -> tuple[list[str], dict[str, np.ndarray]]:
    """A Parquet table (the large-data format; pyarrow imported here only) -> header, float columns."""
    header, values = _parquet_table(path)
    return header, values()


def _parquet_table(path: str):
    """The column names of a Parquet table and a function checking and returning its columns as floats."""
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise DataError("reading Parquet needs pyarrow", file=path, fix="pip install pyarrow, or give CSV/.npz") from None
    try:
        table = pq.read_table(path)
    except FileNotFoundError:
        raise DataError("file not found", file=path, fix="check the path") from None
    except Exception as exc:  # pyarrow's ArrowInvalid, OSError, ...
        raise DataError(f"cannot read the Parquet file ({exc})", file=path, fix="write it with pyarrow") from None
    header = list(table.column_names)

    def values() -> dict[str, np.ndarray]:
        cols: dict[str, np.ndarray] = {}
        for name in header:
            column = table.column(name)
            try:
                a = column.to_numpy().astype(np.float64)
            except (TypeError, ValueError):
                raise DataError(f"column has non-numeric type {column.type}", file=path, where=f"column {name}",
                                fix="store real floating-point numbers") from None
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                raise DataError(f"{a[bad[0]]} is not a finite value", file=path,
                                where=f"row {bad[0] + 1}, column {name}",
                                fix="remove or repair the sample (NaN and inf cannot be fitted)")
            cols[name] = a
        cols["__lines__"] = np.arange(1, table.num_rows + 1)
        return cols

    return header, values


#: The fix every sidecar mismatch names.
SIDECAR_FIX = ("the sidecar belongs to another record: regenerate both with `rpinn simulate -o FILE`, delete the "
               "sidecar, or pass --no-sidecar to ignore it")


def content_hash(data: bytes) -> str:
    """The content hash a sidecar records for its table (``sha256:<hex>`` of the file's bytes)."""
    return "sha256:" + hashlib.sha256(data).hexdigest()


def _sidecar(path: str) -> dict[str, Any]:
    side = Path(path + ".json")
    if not side.exists():
        return {}
    try:
        meta = json.loads(side.read_text())
    except (OSError, ValueError, RecursionError) as exc:
        raise DataError(f"the sidecar is not valid JSON ({str(exc)[:200]})", file=str(side),
                        fix="repair or delete the sidecar (it is optional), or pass --no-sidecar") from None
    if not isinstance(meta, dict):
        raise DataError("the sidecar is not a JSON object", file=str(side),
                        fix="repair or delete the sidecar, or pass --no-sidecar")
    return meta


def _check_columns(meta: dict[str, Any], path: str) -> None:
    cols = meta.get("columns")
    if cols is not None and (not isinstance(cols, dict) or not isinstance(cols.get("states") or [], list)
                             or not all(isinstance(x, str) for x in (cols.get("states") or []))):
        raise DataError("'columns' is not an object with a list of state names", file=path + ".json",
                        fix=SIDECAR_FIX)


def _check_sidecar(meta: dict[str, Any], path: str, t: np.ndarray, inputs: Sequence[str],
                   system: str | None) -> dict[str, list[float]]:
    """Check a sidecar against its record; return its jump times ``{input: [times]}`` (validated)."""
    side = path + ".json"

    def bad(what: str) -> DataError:
        return DataError(what, file=side, fix=SIDECAR_FIX)

    name = meta.get("system")
    if system is not None and name is not None and name != system:
        raise bad(f"the sidecar is for system {name!r}, the model is {system!r}")
    record = meta.get("record")
    if record is not None:
        if not isinstance(record, dict):
            raise bad("'record' is not an object")
        rows = record.get("rows")
        if rows is not None and (isinstance(rows, bool) or not isinstance(rows, int) or rows != t.size):
            raise bad(f"the sidecar describes {rows!r} rows, the record has {t.size}")
        digest = record.get("hash")
        if digest is not None:
            try:
                actual = content_hash(Path(path).read_bytes())
            except OSError as exc:
                raise DataError(f"cannot read the file ({exc})", file=path, fix="check the path") from None
            if digest != actual:
                raise bad("the record's content hash differs from the sidecar's (the file was edited or the "
                          "sidecar is another record's)")
    raw = meta.get("jump_times")
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise bad("'jump_times' is not an object {input: [times]}")
    t0, t1 = float(t[0]), float(t[-1])
    out: dict[str, list[float]] = {}
    for u, times in raw.items():
        if not isinstance(times, list):
            raise bad(f"jump_times.{u} is not a list of times")
        vals = []
        for x in times:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise bad(f"jump_times.{u} has a non-finite or non-numeric time {x!r}")
            if not t0 <= x <= t1:
                raise bad(f"jump_times.{u} has the time {x!r}, outside the record [{t0:g}, {t1:g}]")
            vals.append(float(x))
        if u in inputs:
            out[u] = sorted(vals)
    return out


def load_data(path: str | Path, *, inputs: Sequence[str], outputs: Sequence[str], min_rows: int = 10,
              system: str | None = None, sidecar: bool = True) -> DataSet:
    """Load a data set for a model with the given input and output names.

    Parameters
    ----------
    path : CSV file, ``.npz`` or ``.parquet`` (pyarrow); a sidecar ``<path>.json`` is read when present.
    inputs, outputs : the model's input and output names; one column each is required.
    min_rows : fewest samples a fit can use.
    system : the model's name, for messages (and checked against the sidecar's).
    sidecar : read the sidecar (default); False ignores it (jump times are then detected).

    The sidecar is checked, never trusted blindly: its system name, row count and content hash
    (written by :func:`write_dataset`) must match the record, its jump times must be finite and
    inside the record; a mismatch is a DataError naming the sidecar and the fix.

    Raises
    ------
    DataError
        Missing or unexpected columns (naming the expected ones), non-numeric cells, NaN or
        inf, time not strictly increasing or duplicated, or fewer than ``min_rows`` rows.
    """
    path = str(path)
    # structure before values: the header is checked against the model before any cell is read
    header, values = (_npz_table(path) if path.endswith(".npz") else _parquet_table(path)
                      if path.endswith(".parquet") else _csv_table(path))
    meta = _sidecar(path) if sidecar else {}
    _check_columns(meta, path)
    who = f"the model {system}" if system else "the model"
    tname = next((c for c in TIME_COLUMNS if c in header), None)
    expected = ["t", *inputs, *outputs]
    if tname is None:
        raise DataError(f"no time column (looked for {' or '.join(TIME_COLUMNS)})", file=path,
                        fix=f"{who} expects columns {', '.join(expected)}; name the time column 't'")
    missing = [s for s in (*inputs, *outputs) if s not in header]
    if missing:
        hints = []
        others = [h for h in header if h not in expected]
        for s in missing:
            close = [h for h in others if h.lower() == s.lower()] or difflib.get_close_matches(s, others, n=1)
            if close:
                hints.append(f"{close[0]!r} -> {s!r}")
        rename = f" (rename {', '.join(hints)})" if hints else ""
        raise DataError(f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)}", file=path,
                        fix=f"{who} expects columns {', '.join(expected)}{rename}; found {', '.join(header)}")
    declared = set(((meta.get("columns") or {}).get("states")) or [])
    extra = [h for h in header if h != tname and h not in inputs and h not in outputs and h not in declared]
    if extra:
        raise DataError(f"unexpected column{'s' if len(extra) > 1 else ''} {', '.join(extra)}", file=path,
                        fix=f"{who} expects columns {', '.join(expected)}; remove the other columns or rename "
                            f"them to signals of the model")
    cols = values()
    lines = cols.pop("__lines__")
    t = cols[tname]
    n = t.size
    if n < min_rows:
        raise DataError(f"only {n} data row{'s' if n != 1 else ''}; a fit needs at least {min_rows}", file=path,
                        fix="give more samples")
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        k = int(bad[0])
        unit = "lines" if not path.endswith((".npz", ".parquet")) else "rows"
        if d[k] == 0:
            raise DataError(f"duplicate time stamp t = {float(t[k])!r} at {unit} {lines[k]} and {lines[k + 1]}",
                            file=path, where=f"column {tname}",
                            fix="remove the repeated sample (each time stamp must appear once)")
        raise DataError(f"time is not strictly increasing: t = {float(t[k + 1])!r} at {unit[:-1]} {lines[k + 1]} "
                        f"comes after t = {float(t[k])!r}", file=path, where=f"column {tname}",
                        fix="sort the rows by time")
    ins = {s: cols[s] for s in inputs}
    outs = {s: cols[s] for s in outputs}
    states = {s: cols[s] for s in header if s in declared}
    side_jumps = _check_sidecar(meta, path, t, inputs, system) if meta else {}
    jumps = {}
    for s in inputs:
        if s in side_jumps:
            jumps[s] = side_jumps[s]
        else:
            jumps[s] = detect_jumps(t, ins[s])
    return DataSet(t, ins, outs, path, meta, jumps, states)


# -- writer: CSV + JSON sidecar (read back by load_data) ------------------------
def columns(result, with_states: bool) -> list[str]:
    names = ["t", *result.inputs, *result.outputs]
    if with_states:
        names += [s for s in result.states if s not in names]
    return names


def csv_text(result, with_states: bool = False) -> str:
    names = columns(result, with_states)
    arrays = [result.t, *result.inputs.values(), *result.outputs.values()]
    if with_states:
        arrays += [result.clean[s] for s in names[1 + len(result.inputs) + len(result.outputs):]]
    cols = [(a + 0.0).tolist() for a in arrays]  # + 0.0 writes -0.0 as 0.0
    rows = [",".join(names)]
    rows += [",".join(map(repr, row)) for row in zip(*cols)]
    return "\n".join(rows) + "\n"


def sidecar(result, with_states: bool = False, text: str | None = None) -> dict:
    """The sidecar of a simulation result; with the CSV ``text``, also its row count and content hash."""
    names = columns(result, with_states)
    meta = dict(result.meta)
    if text is not None:
        meta["record"] = {"rows": int(len(result.t)), "hash": content_hash(text.encode())}
    meta["columns"] = {"time": "t", "inputs": list(result.inputs), "outputs": list(result.outputs),
                       "states": names[1 + len(result.inputs) + len(result.outputs):]}
    return meta


def write_dataset(result, path: str, with_states: bool = False) -> str:
    """Write ``path`` and ``path + '.json'``; return the CSV text."""
    text = csv_text(result, with_states)
    side = json.dumps(sidecar(result, with_states, text), indent=2, sort_keys=True) + "\n"
    try:
        Path(path).write_bytes(text.encode())
        Path(path + ".json").write_text(side)
    except OSError as exc:
        raise DataError(f"cannot write the file ({exc.strerror})", file=path,
                        fix="check that the folder exists and is writable") from None
    return text


__all__ = ["DataSet", "load_data", "read_table", "write_dataset", "csv_text", "sidecar", "content_hash",
           "TIME_COLUMNS"]
