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
    """A path to a model file, or the name of a bundled system."""
    p = Path(system)
    if p.exists():
        return p
    names = bundled()
    key = str(system)
    if key.endswith(".yaml"):
        key = Path(key).name[:-5]
        if str(system).startswith("systems/") and key in names:
            return names[key]
        if p.parent != Path(".") :
            raise ModelError("file not found", file=str(system), fix="check the path, or run `rpinn systems` "
                             "for the bundled models")
    if key in names:
        return names[key]
    raise ModelError("no such file or bundled system", file=str(system),
                     fix=f"give a path to a YAML model or one of: {', '.join(names)}")


def load(system: str | Path):
    """Load a model from a path or a bundled name."""
    from rpinn.elimination.model import load_model
    return load_model(resolve(system))
