"""Bundled model files. ``resolve('friction')`` -> path of ``friction.yaml``."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from rpinn.elimination.arr import ModelError


def bundled() -> dict[str, Path]:
    """Bundled system names -> file paths, sorted by name."""
    root = resources.files(__name__)
    out = {}
    for entry in root.iterdir():
        if entry.name.endswith(".yaml"):
            out[entry.name[:-5]] = Path(str(entry))
    return dict(sorted(out.items()))


def resolve(system: str | Path) -> Path:
    """A path to a model file, or the name of a bundled system.

    Bundled models are found by their bare name only (``friction``, or ``friction.yaml``); anything
    that names a folder (``./friction.yaml``, ``models/friction.yaml``) is a path, and a path that
    does not exist is an error -- never silently the bundled model of the same name. (The source
    tree's own ``systems/NAME.yaml`` is the bundled file itself.)
    """
    p = Path(system)
    if p.exists():
        return p
    names = bundled()
    text = str(system)
    key = text[:-5] if text.endswith(".yaml") else text
    if text.startswith("systems/") and key[len("systems/"):] in names:
        return names[key[len("systems/"):]]
    if "/" in text or "\\" in text or text.startswith("."):
        raise ModelError("file not found", file=text, fix="check the path, or give a bundled model by its bare "
                         "name (run `rpinn systems` for the list)")
    if key in names:
        return names[key]
    raise ModelError("no such file or bundled system", file=text,
                     fix=f"give a path to a YAML model or one of: {', '.join(names)}")


def load(system: str | Path):
    """Load a model from a path or a bundled name."""
    from rpinn.elimination.model import load_model
    return load_model(resolve(system))
