"""A one-line progress bar on stderr, shown only when stderr is a terminal."""
from __future__ import annotations

import sys
import time


class ProgressBar:
    """Callable ``(stage, epoch, loss, parts, estimates)``; redraws at most 10 times a second.

    Parameters
    ----------
    total : int, optional
        Nominal number of epochs (for the counter).
    stream : file, default ``sys.stderr``
    enabled : bool, optional
        Defaults to ``stream.isatty()``: nothing is written to pipes or files.
    """

    def __init__(self, total: int | None = None, *, stream=None, enabled: bool | None = None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total = total
        self._last = 0.0
        self._drawn = False

    def __call__(self, stage, epoch, loss, parts, estimates):
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1:
            return
        self._last = now
        counter = f"{epoch}/{self.total}" if self.total else str(epoch)
        terms = " ".join(f"{k.replace('loss_', 'L')}={v:.3g}" for k, v in parts.items())
        est = " ".join(f"{k}={v:.6g}" for k, v in estimates.items())
        line = f"[{stage}] epoch {counter} loss={loss:.4g} {terms} | {est}"
        self.stream.write("\r" + line[:200].ljust(100))
        self.stream.flush()
        self._drawn = True

    def close(self):
        if self.enabled and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
