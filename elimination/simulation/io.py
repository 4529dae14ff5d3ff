"""CSV + JSON sidecar writer for simulated data (read back by :func:`rpinn.elimination.data.load_data`).

Numbers are written with Python's shortest round-trip ``repr``, the sidecar with sorted
keys: the same seed gives byte-identical files.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import DataError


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


def sidecar(result, with_states: bool = False) -> dict:
    names = columns(result, with_states)
    meta = dict(result.meta)
    meta["columns"] = {"time": "t", "inputs": list(result.inputs), "outputs": list(result.outputs),
                       "states": names[1 + len(result.inputs) + len(result.outputs):]}
    return meta


def write(result, path: str, with_states: bool = False) -> str:
    """Write ``path`` and ``path + '.json'``; return the CSV text."""
    text = csv_text(result, with_states)
    side = json.dumps(sidecar(result, with_states), indent=2, sort_keys=True) + "\n"
    try:
        Path(path).write_text(text)
        Path(path + ".json").write_text(side)
    except OSError as exc:
        raise DataError(f"cannot write the file ({exc.strerror})", file=path,
                        fix="check that the folder exists and is writable") from None
    return text
