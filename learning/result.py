"""The outcome of a fit and its JSON form."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np


def rel_error(estimate: float, true: float | None) -> float | None:
    if true is None or not math.isfinite(estimate):
        return None
    return abs(estimate - true) / abs(true) if true != 0 else abs(estimate)


@dataclass
class FitResult:
    """Estimates, truth (when known), timing, per-epoch history and the configuration.

    ``predict(t)`` (when available) evaluates the fitted signals (R-PINN:
    measured signals; state PINN: outputs via the model's output equations) at
    the data's times, as ``{name: ndarray}``.
    """

    method: str
    estimates: dict[str, float]
    true: dict[str, float | None]
    seconds: float
    epochs: int
    history: dict[str, list]
    config: dict[str, Any]
    warnings: list[str] = field(default_factory=list)
    #: what the fit found and did (selected ARRs, scales, segments, windows, jump conditions, ...)
    outcome: dict[str, Any] = field(default_factory=dict)
    fitted: dict[str, np.ndarray] = field(default_factory=dict)
    measured: dict[str, np.ndarray] = field(default_factory=dict)
    t: np.ndarray | None = None
    stopped: str | None = None
    #: which estimates ``estimates`` holds ("rpinn" or "output-error") and why (:mod:`.refinement`)
    reported: str = "rpinn"
    reason: str = ""
    rpinn_estimates: dict[str, float] = field(default_factory=dict)
    refinement: dict[str, Any] | None = None
    std_errors: dict[str, float | None] = field(default_factory=dict)
    covariance: dict[str, dict[str, float]] = field(default_factory=dict)
    covariance_pseudo: dict[str, dict[str, float]] = field(default_factory=dict)
    #: per parameter: True/False/None (unknown), and the status "globally"|"locally"|"non"|"unknown"
    identifiable: dict[str, bool | None] = field(default_factory=dict)
    status: dict[str, str] = field(default_factory=dict)
    identifiability: dict[str, Any] | None = None
    combinations: list[dict[str, Any]] = field(default_factory=list)

    def rel_errors(self) -> dict[str, float | None]:
        return {k: rel_error(v, self.true.get(k)) for k, v in self.estimates.items()}

    def to_dict(self) -> dict[str, Any]:
        errs = self.rel_errors()
        params = {}
        for k, v in self.estimates.items():
            hidden = self.identifiable.get(k) is False
            params[k] = {"estimate": None if hidden else v, "true": self.true.get(k),
                         "rel_error": None if hidden else errs[k], "identifiable": self.identifiable.get(k),
                         "status": self.status.get(k, "unknown"), "std_error": self.std_errors.get(k),
                         "rpinn_estimate": None if hidden else self.rpinn_estimates.get(k, v)}
        return {
            "parameters": params,
            "reported": self.reported,
            "reason": self.reason,
            "identifiable_combinations": self.combinations,
            "warnings": list(self.warnings),
            "refinement": self.refinement,
            "identifiability": self.identifiability,
            "seconds": self.seconds,
            "epochs": self.epochs,
            "history": self.history,
            "config": self.config,
            "outcome": self.outcome,
        }

    def to_json(self) -> str:
        def clean(x):
            if isinstance(x, float) and not math.isfinite(x):
                return None
            if isinstance(x, dict):
                return {k: clean(v) for k, v in x.items()}
            if isinstance(x, (list, tuple)):
                return [clean(v) for v in x]
            if isinstance(x, np.generic):
                return x.item()
            return x
        return json.dumps(clean(self.to_dict()), indent=2, sort_keys=False) + "\n"

    def table(self) -> str:
        """The final table: parameter, estimate, standard error, true value, relative error.

        A parameter that is not identifiable shows "not identifiable" instead of a number; its
        identifiable combinations follow the table.
        """
        rows = [("parameter", "estimate", "std. error", "true", "rel. error")]
        for k, v in self.estimates.items():
            tr, er, se = self.true.get(k), self.rel_errors()[k], self.std_errors.get(k)
            if self.identifiable.get(k) is False:
                rows.append((k, "not identifiable", "-", "-" if tr is None else f"{tr:.6g}", "-"))
                continue
            rows.append((k, f"{v:.6g}", "-" if se is None or not math.isfinite(se) else f"{se:.2g}",
                         "-" if tr is None else f"{tr:.6g}", "-" if er is None else f"{100 * er:.3f} %"))
        w = [max(len(r[i]) for r in rows) for i in range(5)]
        lines = ["  ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r)) for r in rows]
        lines.insert(1, "  ".join("-" * x for x in w))
        for c in self.combinations:
            if c.get("estimate") is not None and any(self.identifiable.get(n) is False for n in c["parameters"]):
                se = c.get("std_error")
                lines.append(f"identifiable: {c['text']} = {c['estimate']:.6g}"
                             + (f" (std. error {se:.2g})" if se is not None else ""))
        lines.append(f"{self.method}: {self.epochs} epochs in {self.seconds:.1f} s"
                     + (f" (stopped: {self.stopped})" if self.stopped else "")
                     + (f"; reported: {self.reported} estimates ({self.reason})" if self.reason else ""))
        return "\n".join(lines)
