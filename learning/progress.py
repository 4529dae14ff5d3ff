"""Progress of a fit on stderr: a redrawn one-line bar on a terminal, a plain line every few seconds
otherwise (a pipe, a log file, CI), so that a long ``rpinn learn`` is never silent.

The counter is per training stage (``[joint L-BFGS] epoch 12/60``): each stage's total is the most
epochs the trainer (:class:`rpinn.learning.optim.Trainer`) can record in it for the configuration
(:func:`stage_epochs`), so the counter never exceeds its total; a stage it does not know gets no total.
"""
from __future__ import annotations

import functools
import inspect
import sys
import time

#: Seconds between plain progress lines when the stream is not a terminal.
PLAIN_INTERVAL = 5.0
#: Seconds between redraws of the bar on a terminal.
BAR_INTERVAL = 0.1


@functools.lru_cache(maxsize=None)
def _lbfgs_epochs_per_record() -> int:
    """Iterations per recorded L-BFGS epoch: the trainer's own default, read from its signature."""
    from .optim import Trainer
    return int(inspect.signature(Trainer.lbfgs).parameters["per_epoch"].default)


def stage_epochs(config, stage: str) -> int | None:
    """The most epochs the trainer records in ``stage`` under ``config`` (a FitConfig), None if unknown.

    An Adam stage records at most its epochs; an L-BFGS stage one epoch per ``per_epoch`` iterations
    (at least one). Stages: ``warm-up`` and ``init level k`` (state PINN) are ``warmup_epochs`` of Adam,
    with their ``... L-BFGS`` and ``physics init`` stages ``warmup_lbfgs`` iterations; ``joint`` is
    ``epochs`` of Adam and ``joint L-BFGS`` ``lbfgs_iters`` iterations (the R-PINN's: plus ``lbfgs_extend``).
    """
    def lbfgs(iters: int) -> int:
        return max(1, iters // _lbfgs_epochs_per_record()) if iters > 0 else 0

    if stage == "joint":
        return int(config.epochs)
    if stage == "joint L-BFGS":     # the R-PINN's may be extended while its estimates move (lbfgs_extend)
        extend = getattr(config, "lbfgs_extend", 0) if getattr(config.method, "name", None) == "rpinn" \
            and getattr(config, "extend_tol", 0) > 0 else 0
        return lbfgs(int(config.lbfgs_iters)) + (int(extend) // _lbfgs_epochs_per_record() if config.lbfgs_iters > 0
                                                 else 0)
    if stage == "physics init" or (stage.endswith(" L-BFGS") and _warm(stage[:-len(" L-BFGS")])):
        return lbfgs(int(config.warmup_lbfgs))
    if _warm(stage):
        return int(config.warmup_epochs)
    return None


def _warm(stage: str) -> bool:
    return stage == "warm-up" or stage.startswith("init level ")


def stage_kind(stage: str) -> str | None:
    """What a stage's loss is: ``"data"`` (the data term alone: warm-up and init levels, with their
    L-BFGS), ``"physics"`` (the ARR term alone: the state PINN's physics init), ``"joint"`` (the
    weighted sum of all terms), None for a stage name this module does not know."""
    base = stage[:-len(" L-BFGS")] if stage.endswith(" L-BFGS") else stage
    if _warm(base):
        return "data"
    if stage == "physics init":
        return "physics"
    if base == "joint":
        return "joint"
    return None


class ProgressBar:
    """Callable ``(stage, epoch, loss, parts, estimates)``, the trainer's progress hook.

    Parameters
    ----------
    total : int, optional
        Number of epochs of the whole fit, for the counter of a stage whose total is unknown.
    stream : file, default ``sys.stderr``
    enabled : bool, default True
        False writes nothing.
    interval : float, optional
        Seconds between writes: :data:`BAR_INTERVAL` (a redrawn bar) on a terminal,
        :data:`PLAIN_INTERVAL` (one plain line each) otherwise.
    budget : callable ``stage -> int | None``, optional
        The most epochs of each stage (:func:`stage_epochs`); see :meth:`for_config`.
    clock : callable, default ``time.monotonic``
    """

    def __init__(self, total: int | None = None, *, stream=None, enabled: bool | None = None,
                 interval: float | None = None, budget=None, clock=time.monotonic):
        self.stream = stream or sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty())
        self.enabled = True if enabled is None else enabled
        self.interval = interval if interval is not None else (BAR_INTERVAL if self.tty else PLAIN_INTERVAL)
        self.total = total
        self.budget = budget or (lambda stage: None)
        self.clock = clock
        self._t0 = clock()
        self._last = self._t_epoch = self._t0
        self._drawn = False
        self._stage = None
        self._stage_start = 0
        self._epoch = 0

    @classmethod
    def for_config(cls, config, **kw) -> "ProgressBar":
        """A bar whose stage totals are those of ``config`` (:func:`stage_epochs`)."""
        return cls(budget=lambda stage: stage_epochs(config, stage), **kw)

    def __call__(self, stage, epoch, loss, parts, estimates):
        if stage != self._stage:
            self._stage, self._stage_start = stage, self._epoch
        self._epoch = epoch
        if not self.enabled:
            return
        now = self._t_epoch = self.clock()
        if now - self._last < self.interval:
            return
        self._last = now
        line = self._line(stage, epoch, loss, parts, estimates, now - self._t0)
        if self.tty:
            self.stream.write("\r" + line[:200].ljust(100))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self._drawn = True

    def counter(self, epoch: int) -> str:
        """``k/n`` within the current stage when its total is known; else ``epoch/total`` of the whole fit
        when that is given; a bare count when the total is unknown or would be exceeded."""
        k, n = epoch - self._stage_start, self.budget(self._stage)
        if n is not None and k <= n:
            return f"{k}/{n}"
        if self.total and epoch <= self.total:
            return f"{epoch}/{self.total}"
        return str(k if n is not None else epoch)

    def _line(self, stage, epoch, loss, parts, estimates, seconds) -> str:
        terms = " ".join(f"{k.replace('loss_', 'L')}={v:.3g}" for k, v in parts.items())
        est = " ".join(f"{k}={v:.6g}" for k, v in estimates.items())
        return f"[{stage}] epoch {self.counter(epoch)}, {seconds:.0f} s: loss={loss:.4g} {terms} | {est}"

    def close(self):
        if not (self.enabled and self._drawn):
            return
        if self.tty:
            self.stream.write("\n")
        else:
            # the training's time: what runs after the last epoch (the output-error refinement) is not an epoch
            self.stream.write(f"[done] {self._epoch} training epochs in {self._t_epoch - self._t0:.0f} s\n")
        self.stream.flush()
