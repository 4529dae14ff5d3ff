"""Training loops shared by the R-PINN and the state PINN.

Adam on mini-batches, then full-batch L-BFGS (strong Wolfe line search);
early stop when the epoch loss plateaus (relative change below ``tol`` for
``patience`` epochs) or, in a stage given ``param_tol``, when the parameter estimates have
converged (:meth:`Trainer.converged_params`); a NaN/inf loss or a loss ``DIVERGE`` times above the best
one of the same stage stops training with a :class:`TrainingError` whose ``result`` attribute is
filled by the caller from the last good state (restored in place).
"""
from __future__ import annotations

import math
import time
from typing import Callable

import torch

from rpinn.elimination.arr import TrainingError

DIVERGE = 1e6


class Trainer:
    """Runs training stages, records history, guards against divergence.

    Parameters
    ----------
    params : list of tensors optimised (network weights and any trainable parameter tensors)
    report : callable returning ``{name: float}`` of current parameter estimates
    history : dict of lists, appended per epoch
    progress : callable ``(stage, epoch, loss, parts, estimates)`` or None
    deadline : ``time.perf_counter()`` value after which stages stop
    project : callable run after every optimiser step (e.g. projection onto bounds)
    """

    def __init__(self, params, report: Callable[[], dict], history: dict, *, progress=None,
                 deadline: float = math.inf, project: Callable[[], None] | None = None):
        self.params = [p for p in params if p.requires_grad]
        self.report = report
        self.history = history
        self.progress = progress
        self.deadline = deadline
        self.project = project or (lambda: None)
        self.epoch = 0
        self.best = math.inf
        self.t0 = time.perf_counter()
        self.stopped = None
        self.converged = None       # "STAGE, epoch N" when a stage stopped on converged parameters
        self.extended = 0           # L-BFGS iterations added because the estimates still moved (lbfgs extend)
        self._snapshot()

    def train_also(self, param) -> None:
        """Train ``param`` from now on too (a variable that was projected when the trainer was built)."""
        param.requires_grad_(True)
        if not any(param is p for p in self.params):
            self.params.append(param)
            self._snapshot()

    # -- state -----------------------------------------------------------------
    def _snapshot(self):
        self._good = [p.detach().clone() for p in self.params]
        self._good_report = self.report()

    def _restore(self):
        with torch.no_grad():
            for p, g in zip(self.params, self._good):
                p.copy_(g)

    def _record(self, stage: str, loss: float, parts: dict):
        if not math.isfinite(loss) or (math.isfinite(self.best) and loss > DIVERGE * max(self.best, 1e-300)):
            self._restore()
            why = "is not finite" if not math.isfinite(loss) else f"grew to {loss:.3g} (best {self.best:.3g})"
            err = TrainingError(f"the loss {why} at epoch {self.epoch + 1} ({stage}); stopped with the last good "
                                f"state {self._fmt(self._good_report)}", where=f"training stage {stage}",
                                fix="lower the learning rate (--lr), use a warm-up, or use float64")
            err.last_good = dict(self._good_report)
            raise err
        self.epoch += 1
        self.best = min(self.best, loss)
        est = self.report()
        h = self.history
        h.setdefault("epoch", []).append(self.epoch)
        h.setdefault("stage", []).append(stage)
        h.setdefault("loss", []).append(loss)
        h.setdefault("seconds", []).append(time.perf_counter() - self.t0)
        for k, v in parts.items():
            h.setdefault(k, []).append(v)
        for k, v in est.items():
            h.setdefault("param_" + k, []).append(v)
        self._snapshot()
        if self.progress:
            self.progress(stage, self.epoch, loss, parts, est)

    @staticmethod
    def _fmt(est: dict) -> str:
        return "(" + ", ".join(f"{k}={v:.6g}" for k, v in est.items()) + ")" if est else "(no parameters)"

    def _plateau(self, losses: list[float], tol: float, patience: int) -> bool:
        if len(losses) <= patience:
            return False
        recent = losses[-(patience + 1):]
        return all(abs(b - a) <= tol * max(abs(a), 1e-300) for a, b in zip(recent[:-1], recent[1:]))

    def converged_params(self, reports: list[dict], tol: float, patience: int,
                         scales: dict | None = None) -> bool:
        """True when over the last ``patience`` epochs (``reports``: the estimates after each epoch)
        every parameter stayed within ``tol`` of its size: ``max - min <= tol * max(|last|, scale)``,
        ``scale`` its guess (so that an estimate near 0 is judged on the parameter's scale). A stage
        with no parameters, or ``tol <= 0``, never converges this way."""
        if tol <= 0 or len(reports) <= patience or not reports[-1]:
            return False
        recent = reports[-(patience + 1):]
        for k, last in recent[-1].items():
            vals = [r.get(k) for r in recent]
            if any(v is None or not math.isfinite(v) for v in vals):
                return False
            size = max(abs(last), abs((scales or {}).get(k) or 0.0))
            if max(vals) - min(vals) > tol * size or size == 0.0:
                return False
        return True

    def _stop_converged(self, stage: str, reports: list[dict], tol: float, patience: int, scales) -> bool:
        if self.converged_params(reports, tol, patience, scales):
            self.converged = f"{stage}, epoch {self.epoch}"
            return True
        return False

    def _out_of_time(self) -> bool:
        if time.perf_counter() > self.deadline:
            self.stopped = "time budget"
            return True
        return False

    # -- stages ----------------------------------------------------------------
    def adam(self, stage: str, batch_loss: Callable[[torch.Generator], tuple], epochs: int, batches: int,
             lr: float, generator: torch.Generator, tol: float, patience: int, params=None,
             param_tol: float = 0.0, scales: dict | None = None):
        """``batch_loss(generator) -> (loss tensor, {part: float})`` on a fresh random mini-batch;
        ``param_tol`` > 0 also stops when the estimates have converged (:meth:`converged_params`,
        ``scales`` their guesses)."""
        if epochs <= 0 or self._out_of_time():
            return
        opt = torch.optim.Adam(params if params is not None else self.params, lr=lr)
        self.best = math.inf          # divergence is judged within a stage (the loss changes meaning between stages)
        losses, reports = [], []
        for _ in range(epochs):
            total, parts_sum = 0.0, {}
            for _ in range(batches):
                opt.zero_grad(set_to_none=True)
                loss, parts = batch_loss(generator)
                if not torch.isfinite(loss):
                    self._record(stage, float("nan"), {})
                loss.backward()
                opt.step()
                self.project()
                total += float(loss.detach())
                for k, v in parts.items():
                    parts_sum[k] = parts_sum.get(k, 0.0) + v
            mean = total / batches
            self._record(stage, mean, {k: v / batches for k, v in parts_sum.items()})
            losses.append(mean)
            reports.append(self.report())
            if (self._plateau(losses, tol, patience) or self._stop_converged(stage, reports, param_tol, patience, scales)
                    or self._out_of_time()):
                break

    def lbfgs(self, stage: str, full_loss: Callable[[], tuple], iters: int, tol: float, patience: int,
              params=None, per_epoch: int = 25, param_tol: float = 0.0, scales: dict | None = None,
              extend: int = 0, extend_tol: float = 0.0):
        """Full-batch L-BFGS; one recorded epoch per ``per_epoch`` iterations (``param_tol``,
        ``scales``: as in :meth:`adam`).

        ``extend`` > 0: when the ``iters`` iterations are spent while some estimate still moves by more
        than ``extend_tol`` of its size over the last ``patience`` epochs (:meth:`converged_params` with
        that looser tolerance), go on for at most ``extend`` more iterations, until the estimates move
        less than that (or another stop). :attr:`extended` counts the iterations added."""
        if iters <= 0 or self._out_of_time():
            return
        opt = torch.optim.LBFGS(params if params is not None else self.params, lr=1.0, max_iter=per_epoch,
                                history_size=50, tolerance_grad=1e-12, tolerance_change=1e-14,
                                line_search_fn="strong_wolfe")
        last = {}
        self.best = math.inf
        seen = [math.inf]                                   # the lowest finite loss of this stage's evaluations

        def closure():
            opt.zero_grad(set_to_none=True)
            loss, parts = full_loss()
            value = float(loss.detach())
            wall = DIVERGE * max(seen[0], 1e-300) if math.isfinite(seen[0]) else math.inf
            if not math.isfinite(value) or value > wall:
                # a line-search trial far uphill (or non-finite): report a finite wall with no gradient, so
                # the strong Wolfe search rejects the step and shrinks it; its cubic interpolation on an
                # infinite or astronomically large value would otherwise give a NaN step length
                last["loss"], last["parts"] = loss, parts
                return torch.tensor(wall if math.isfinite(wall) else value, dtype=torch.float64)
            seen[0] = min(seen[0], value)
            loss.backward()
            last["loss"], last["parts"] = loss, parts
            return loss

        losses, reports = [], []
        base = max(1, iters // per_epoch)
        for k in range(base + (max(0, extend) // per_epoch if extend_tol > 0 else 0)):
            if k >= base:
                if len(reports) <= patience or self.converged_params(reports, extend_tol, patience, scales):
                    break                       # settled to extend_tol (or too short a stage to tell): no more
                self.extended += per_epoch
            opt.step(closure)
            self.project()
            loss, parts = full_loss()
            self._record(stage, float(loss.detach()), parts)
            losses.append(float(loss.detach()))
            reports.append(self.report())
            if (self._plateau(losses, tol, patience) or self._stop_converged(stage, reports, param_tol, patience, scales)
                    or self._out_of_time()):
                break
