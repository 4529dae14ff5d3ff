"""Settings of the whole suite.

The bundle cache (``rpinn.elimination.cache``) is pointed at a fresh temporary
folder for the session (before collection, so subprocesses inherit it), so that
the suite never writes to the home folder and never reads entries left by
another run or by the user.
"""
from __future__ import annotations

import os
import shutil
import tempfile

_SAVED: dict[str, str | None] = {}


def pytest_configure(config):
    _SAVED["RPINN_CACHE"] = os.environ.get("RPINN_CACHE")
    _SAVED["folder"] = tempfile.mkdtemp(prefix="rpinn-test-cache-")
    os.environ["RPINN_CACHE"] = _SAVED["folder"]


def pytest_unconfigure(config):
    shutil.rmtree(_SAVED.pop("folder", "") or "/nonexistent", ignore_errors=True)
    old = _SAVED.pop("RPINN_CACHE", None)
    if old is None:
        os.environ.pop("RPINN_CACHE", None)
    else:
        os.environ["RPINN_CACHE"] = old
