"""Write the golden ARR files ``tests/golden/<system>/<method>.json`` from the current code.

    .venv/bin/python tests/golden/regenerate.py [SYSTEM ...]      # default: every bundled system

Only when a change of the relations is *meant* (a new system, a new canonical form): the golden
files are what a restructuring must leave identical (``tests/test_golden.py``). One line per ARR,
keys sorted, so that a diff shows which relation changed.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from rpinn.elimination.derive import derive
from rpinn.elimination.methods import REGISTRY
from rpinn.systems import bundled, load

KEYS = ("name", "equations", "orders", "parameters", "faults", "mso", "expr", "text")
HERE = Path(__file__).resolve().parent


def golden_text(system: str, method: str) -> str:
    d = derive(load(system), method=method).to_dict()
    return dump({"system": d["system"], "method": d["method"],
                 "arrs": [{k: a[k] for k in KEYS if k in a} for a in d["arrs"]]})


def dump(doc: dict) -> str:
    head = {k: v for k, v in doc.items() if k != "arrs"}
    lines = [json.dumps(a, sort_keys=True) for a in doc["arrs"]]
    return (json.dumps(head, sort_keys=True)[:-1] + ', "arrs": [\n' + ",\n".join(lines) + "\n]}\n")


def main(systems: list[str]) -> None:
    for system in systems or list(bundled()):
        for method in sorted(m for m in REGISTRY if m != "interpolation"):  # no golden files: tested against its engine
            (HERE / system).mkdir(exist_ok=True)
            (HERE / system / f"{method}.json").write_text(golden_text(system, method))
            print(f"wrote {system}/{method}.json", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
