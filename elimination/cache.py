"""A disk cache of derived bundles: :func:`derive_cached`, :func:`cache_dir`.

``rpinn derive``, ``learn``, ``residuals`` and ``export`` derive through this
cache (``--no-cache`` bypasses it), so that a model is not re-derived on every
call. An entry is the bundle's ``to_json()`` text, in
``$RPINN_CACHE`` (or ``$XDG_CACHE_HOME/rpinn``, or ``~/.cache/rpinn``), named
``<system>-<key>.json``; the folder is created on demand and may be deleted at
any time.

The key is a SHA-256 of everything the bundle depends on: the model file's
text, the derive options (the method's name and options, ``mso``,
``whole_model``, the budget), the source of the symbolic engine
(``elimination/``, the loader and polynomialisation included) and the versions
of rpinn, sympy and python-flint. So the cache never changes the output: a hit
gives the bytes a derivation would give. Bundles that may depend on the
machine's speed are not stored: those with an MSO that ran out of time (with
``--method auto``: also an ARR given by a later method after an earlier one
ran out of time), or whose identifiability could not be computed. A corrupt, unreadable or
unwritable cache is ignored (derivation as without it).
"""
from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import asdict
from pathlib import Path
from typing import Sequence

from .arr import ArrBundle
from .budget import Budget

__all__ = ["cache_dir", "cache_key", "derive_cached"]

#: bump when the entries' layout changes
LAYOUT = 1
_ENGINE: str | None = None


def cache_dir() -> Path:
    """The cache folder: ``$RPINN_CACHE``, else ``$XDG_CACHE_HOME/rpinn``, else ``~/.cache/rpinn``."""
    if os.environ.get("RPINN_CACHE"):
        return Path(os.environ["RPINN_CACHE"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "rpinn"


def _engine() -> str:
    """A fingerprint of the code and libraries a derivation runs (computed once per process)."""
    global _ENGINE
    if _ENGINE is None:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parent
        for f in sorted(root.rglob("*.py")):
            h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
        for dist in ("rpinn", "sympy", "python-flint"):
            try:
                from importlib.metadata import version
                h.update(f"{dist}={version(dist)}\0".encode())
            except Exception:  # noqa: BLE001 - a missing distribution is part of the fingerprint
                h.update(f"{dist}=?\0".encode())
        _ENGINE = h.hexdigest()
    return _ENGINE


def cache_key(model, method=None, *, mso: str | Sequence[str] | None = None, whole_model: bool = False,
              budget: Budget = Budget()) -> str | None:
    """The cache key of ``derive(model, method, ...)``, or None when the model has no file to hash."""
    from .methods.base import method_named
    path = getattr(model, "path", None)
    if not path:
        return None
    try:
        text = Path(path).read_text()
    except OSError:
        return None
    chosen = method_named(method, whole_model=whole_model)
    msos = None if mso is None else sorted({mso} if isinstance(mso, str) else set(mso))
    options = {"layout": LAYOUT, "engine": _engine(), "model": text, "method": chosen.name,
               "provenance": chosen.provenance(), "mso": msos, "whole_model": bool(whole_model),
               "budget": asdict(budget)}
    return hashlib.sha256(json.dumps(options, sort_keys=True, default=str).encode()).hexdigest()


def _storable(bundle: ArrBundle) -> bool:
    """False for a bundle that may depend on the machine's speed (a time budget ran out)."""
    errors = [f["error"] for f in bundle.failures] + [t["error"] for f in bundle.failures
                                                      for t in f.get("attempts", [])]
    errors += [t["error"] for a in bundle.arrs for t in a.attempts]  # --method auto: a later method won
    if any(re.search(r"time budget|\bseconds?\b|\d s\b", e) for e in errors):
        return False
    return not (isinstance(bundle.identifiability, dict) and "error" in bundle.identifiability)


def derive_cached(model, method=None, *, mso: str | Sequence[str] | None = None, whole_model: bool = False,
                  budget: Budget = Budget(), check: bool = False, cache: bool = True) -> ArrBundle:
    """:func:`rpinn.elimination.derive.derive` through the disk cache (same arguments; ``cache=False``
    bypasses it). ``check=True`` always derives (and checks), then stores the bundle."""
    from .derive import derive
    if not cache:
        return derive(model, method, mso=mso, whole_model=whole_model, budget=budget, check=check)
    if not hasattr(model, "equations"):  # a name or a path
        from rpinn.systems import load
        model = load(model)
    key = cache_key(model, method, mso=mso, whole_model=whole_model, budget=budget)
    if key is None:
        return derive(model, method, mso=mso, whole_model=whole_model, budget=budget, check=check)
    file = cache_dir() / f"{model.name}-{key[:32]}.json"
    if not check:
        try:
            text = file.read_text()
            bundle = ArrBundle.from_json(text)
            if bundle.to_json() == text:
                return bundle
        except Exception:  # noqa: BLE001 - a missing or corrupt entry is a miss
            pass
    bundle = derive(model, method, mso=mso, whole_model=whole_model, budget=budget, check=check)
    if _storable(bundle):
        try:
            file.parent.mkdir(parents=True, exist_ok=True)
            tmp = file.with_name(f".{file.name}.{os.getpid()}.tmp")
            tmp.write_text(bundle.to_json())
            os.replace(tmp, file)
        except OSError:
            pass
    return bundle
