"""Keep freed memory in the process: no page faults on the next step's buffers (glibc).

Every training step allocates the same series buffers again (tens of MB for
the Taylor pass). glibc's malloc serves blocks above its *mmap threshold* by
fresh ``mmap`` calls and gives free memory at the top of the heap back to the
system past its *trim threshold*; either way the next step writes into pages
the kernel must first fault in and zero. On the friction fit that was about
5800 page faults, a third of the network's time per step (measured with
``getrusage``). :func:`keep_freed_memory` raises both thresholds (``mallopt``),
so freed blocks are reused instead -- the classic cure for this on CPU
(the alternative is preloading jemalloc or tcmalloc). Process-wide and
irreversible; the process keeps up to ``TRIM_BYTES`` of freed memory.
Opt out with the environment variable ``RPINN_KEEP_MEMORY=0``. A no-op where
the C library is not glibc.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os

MMAP_BYTES = 32 << 20
"""Blocks up to this size come from the heap (glibc's largest allowed mmap threshold on 64-bit)."""

TRIM_BYTES = 1 << 30
"""Free memory at the heap's top kept before it is returned to the system."""

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_done = None


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds once per process; ``True`` if they are set."""
    global _done
    if _done is not None:
        return _done
    _done = False
    if os.environ.get("RPINN_KEEP_MEMORY", "1") == "0":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    _done = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_BYTES)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_BYTES))
    return _done
