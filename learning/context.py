"""Deterministic torch settings for one fit: seed, threads, dtype, device."""
from __future__ import annotations

import contextlib

import torch

from rpinn.elimination.arr import TrainingError

from .memory import keep_freed_memory


@contextlib.contextmanager
def torch_context(config):
    """Set the intra-op thread count (restored afterwards), check the device, keep freed memory.

    Small MLPs on CPU are latency bound: with a busy second core, two intra-op
    threads were measured up to 77x slower than one, so the default is 1.
    Freed buffers stay in the process (:func:`~.memory.keep_freed_memory`).
    """
    if str(config.device).startswith("cuda") and not torch.cuda.is_available():
        raise TrainingError("CUDA was requested but torch sees no GPU", where="option --device",
                            fix="use --device cpu, or install a CUDA build of torch")
    keep_freed_memory()
    old = torch.get_num_threads()
    if config.threads:
        torch.set_num_threads(int(config.threads))
    try:
        yield torch.device(config.device), (torch.float64 if config.dtype == "float64" else torch.float32)
    finally:
        torch.set_num_threads(old)


def generator(seed: int, device="cpu") -> torch.Generator:
    """A CPU generator (sampling is done on CPU then moved, so CPU and CUDA runs draw the same batches)."""
    return torch.Generator().manual_seed(int(seed))
