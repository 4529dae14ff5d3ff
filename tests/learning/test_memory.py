"""Freed memory is reused, not faulted in again (learning/memory.py)."""
from __future__ import annotations

import platform
import resource

import pytest
import torch

from rpinn.learning.memory import keep_freed_memory


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc mallopt")
def test_reallocated_buffers_do_not_fault_pages_in_again():
    assert keep_freed_memory()
    assert keep_freed_memory()                    # idempotent

    def one_round():
        # 24 buffers of 4 MB, written and freed: by default glibc maps each afresh (above its mmap threshold)
        # or trims the freed heap top, and the next round faults every page in again (about 24k faults)
        bufs = [torch.empty(1 << 19, dtype=torch.float64) for _ in range(24)]
        for b in bufs:
            b.fill_(1.0)
        del bufs
    one_round()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(3):
        one_round()
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 3
    assert faults < 2000                          # 24 x 1024 pages would fault without the setting
