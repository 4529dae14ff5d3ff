"""Freed memory is reused, not faulted in again (learning/memory.py)."""
from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

# in a fresh interpreter (the test process's heap history would blur the count): 24 buffers of 4 MB,
# written and freed; after two rounds, print the median page faults of five more
PROBE = """
import resource, torch
from rpinn.learning.memory import keep_freed_memory
on = keep_freed_memory()
assert keep_freed_memory() == on                      # idempotent
def one_round():
    bufs = [torch.empty(1 << 19, dtype=torch.float64) for _ in range(24)]
    for b in bufs:
        b.fill_(1.0)
    del bufs
one_round()
one_round()
counts = []
for _ in range(5):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    one_round()
    counts.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
print(on, sorted(counts)[2])
"""


def _probe(keep: str):
    env = {**os.environ, "RPINN_KEEP_MEMORY": keep}
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    on, faults = out.stdout.split()
    return on == "True", float(faults)


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc mallopt")
def test_reallocated_buffers_do_not_fault_pages_in_again():
    # with glibc's defaults the probe faults all 24 x 1024 pages in again in most runs (its dynamic
    # thresholds sometimes absorb the pattern: about 1 run in 4 shows no faults) -- the probe must see
    # that at least once in six runs (all six miss about once in 4000), and never with the setting (two
    # runs; a no-op setting would pass both with a chance of about 1 in 16)
    offs = []
    for _ in range(6):
        off, faults = _probe("0")                     # the opt-out
        assert not off
        offs.append(faults)
        if faults > 20000:
            break
    assert max(offs) > 20000
    for _ in range(2):
        on, faults = _probe("1")
        assert on and faults < 1000
