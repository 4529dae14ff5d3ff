"""After the R-PINN: output-error refinement, identifiability, uncertainty and model-mismatch diagnostics.

The R-PINN needs no initial state and no good guess: it is the robust start.
Its estimates are then refined by output-error least squares on the model's own
simulator (``source.refine(data, start)``, i.e.
:func:`rpinn.elimination.simulation.refine.refine_output_error`: parameters and
initial state, residuals in units of each output's noise level), which gives
the statistical efficiency. ``learning/`` never imports the symbolic engine,
so the model is duck-typed: a bundle alone has no simulator, and the R-PINN
estimates are then reported with a warning.

Which estimates are reported: the refined ones when they explain the data at
least as well as the R-PINN's (the output-error cost at the R-PINN estimates,
with only the initial state fitted, against the refined cost); the result keeps
both and says which and why. Which start: the R-PINN estimates first; when their refinement
stays above the noise, the starts of :func:`candidates` (the same estimates by horizon
continuation, then the model's guesses) until one reaches the noise level, the lowest output error
winning. A *far* R-PINN start (its simulated outputs, with the initial state fitted, miss the data
by more than :data:`FAR` of the outputs' spread) goes to the horizon continuation first. A
*model-mismatch* warning is raised when the reported fit leaves output residuals well above the data's noise level
(:data:`MISMATCH_RMS` noise standard deviations).

Identifiability comes from the bundle (``bundle.identifiability``, computed by
the symbolic side): a parameter that is not identifiable is never reported as
an estimate; its identifiable combinations are, with their values (and standard
errors by the delta method when a covariance is known).
"""
from __future__ import annotations

import math
import time
from fractions import Fraction
from typing import Any, Mapping

from rpinn.elimination.arr import ArrBundle, RpinnError, fold

from .result import FitResult

REFINE_MODES = ("output-error", "none")
"""``--refine`` choices: output-error least squares after the R-PINN (default), or none."""

MISMATCH_RMS = 1.5
"""Output residual RMS, in noise standard deviations, above which the model is suspected not to fit.

A consistent fit gives ``1 ± 1/sqrt(2n)`` (n samples) up to the noise estimate's error (about 10 %,
:func:`rpinn.elimination.simulation.refine.refine_output_error`); 1.5 leaves room for both."""

TOTAL_BUDGET = 2.0
"""All the refinement's solves together stop after this many times its ``seconds`` (each solve
has ``seconds`` at most)."""

BASE_SHARE = 0.1
"""The fit of the initial state alone at the R-PINN estimates (the reference output error) gets this
share of ``seconds``: from a good start it converges in a fraction of a second; from a far one it
is only needed to tell that the start is far."""

FAR = 0.1
"""A start is *far* when, with only its initial state fitted, some output's residual RMS exceeds this
fraction of that output's standard deviation over the record (a response out of phase misses by
about its whole spread, 1.0; 0.1 is 32 noise levels on duffing and two_mass_spring at 50 dB). From a
far start the whole-record fit of an oscillating or slowly integrating response tends to end in a local minimum,
so the horizon continuation is tried first."""

RPINN_START = "the R-PINN estimates"
GUESS_START = "the model's guesses"

__all__ = ["REFINE_MODES", "MISMATCH_RMS", "POOR", "TOTAL_BUDGET", "BASE_SHARE", "FAR", "annotate", "candidates",
           "combine", "data_warnings", "far_start", "refine", "evaluate"]


def evaluate(node: dict, values: Mapping[str, float]) -> float:
    """A parameter expression (``par``/``num`` nodes) at ``values``."""
    return float(fold(node, num=lambda f: float(Fraction(f)), sig=_no_signal, par=lambda n: float(values[n]),
                      const=_no_signal, add=lambda a: math.fsum(a), mul=math.prod, pow=lambda b, e: b ** e))


def _no_signal(*_):
    raise ValueError("a parameter combination holds a signal or constant")


def _fmt_rms(rms: Mapping[str, float]) -> str:
    return ", ".join(f"{k} {v:.3g}" for k, v in rms.items() if v is not None) or "-"


def _worst(rms: Mapping[str, float]) -> float:
    return max((v for v in rms.values() if v is not None and math.isfinite(v)), default=math.inf)


def refine(result: FitResult, source: Any, data: Any, *, mode: str = "output-error",
           seconds: float = 30.0, guesses: Mapping[str, float] | None = None) -> FitResult:
    """Refine ``result`` in place by output error on ``source``'s simulator (see the module docstring).

    The refinement from the R-PINN estimates comes first. When it leaves an output residual
    above :data:`MISMATCH_RMS` noise levels (a local minimum of a multimodal cost, or a start
    outside the basin), the other starts of :func:`candidates` are tried in order until one
    explains the data to the noise level; the lowest output error wins and
    ``refinement.started_from`` says which and ``refinement.attempts`` lists what each start
    reached. A far R-PINN start (:func:`far_start`) tries its horizon continuation before its
    whole-record fit (``refinement.far_start``). ``seconds`` (CPU seconds) bounds each solve
    (:data:`BASE_SHARE` of it the reference fit of the initial state alone); all of them together
    stop after :data:`TOTAL_BUDGET` times ``seconds``."""
    result.rpinn_estimates = dict(result.estimates)
    if mode == "none":
        result.reported, result.reason = "rpinn", "refinement switched off (refine = none)"
        return result
    if mode not in REFINE_MODES:
        raise ValueError(f"unknown refinement {mode!r}")
    if not hasattr(source, "refine"):
        result.reported = "rpinn"
        result.reason = "no model to simulate (a bundle alone): the output-error refinement needs the model"
        result.warnings.append("output-error refinement skipped: " + result.reason)
        return result
    start = {k: v for k, v in result.estimates.items() if v is not None and math.isfinite(v)}
    deadline = time.process_time() + TOTAL_BUDGET * seconds     # CPU seconds, as each solve's budget
    tried = []
    try:
        base = source.refine(data, start, free=(), seconds=seconds * BASE_SHARE)
        far = far_start(base, data)
        ref, origin, done = None, None, []
        for label, values, continued in candidates(start, guesses, far=far):
            left = deadline - time.process_time()
            if ref is not None and (_worst(ref.rms) <= MISMATCH_RMS or left <= 0):
                break
            if (values, continued) in done:       # guesses equal to the R-PINN estimates: tried already
                continue
            done.append((values, continued))
            alt = source.refine(data, values, seconds=seconds if ref is None else min(seconds, left),
                                continuation=continued)
            tried.append(_attempt(label, alt))
            if ref is None or (math.isfinite(alt.cost) and (not math.isfinite(ref.cost) or alt.cost < ref.cost)):
                ref, origin = alt, label
    except RpinnError as exc:
        result.reported = "rpinn"
        result.reason = f"the output-error refinement failed ({exc.what})"
        result.warnings.append(result.reason + ": reporting the R-PINN estimates")
        return result
    info = ref.to_dict()
    info["started_from"] = origin
    info["attempts"] = tried
    info["far_start"] = far
    info["rpinn_cost"], info["rpinn_rms"] = _clean(base.cost), {k: _clean(v) for k, v in base.rms.items()}
    result.refinement = info
    better = math.isfinite(ref.cost) and (not math.isfinite(base.cost) or ref.cost <= base.cost)
    if better:
        result.estimates = {k: float(ref.estimates.get(k, v)) for k, v in result.estimates.items()}
        result.std_errors = {k: ref.std_errors.get(k) for k in result.estimates}
        result.covariance = {k: dict(row) for k, row in ref.covariance.items()}
        result.covariance_pseudo = {k: dict(row) for k, row in getattr(ref, "covariance_pseudo", {}).items()}
        result.reported = "output-error"
        result.reason = (f"the refined fit explains the data better: output RMS {_fmt_rms(base.rms)} -> "
                         f"{_fmt_rms(ref.rms)} noise levels" + ("" if ref.success else f" ({ref.message})")
                         + ("" if origin == RPINN_START else f"; refined from {origin}"
                            + (" (the R-PINN estimates were a far start)" if far and origin.startswith(RPINN_START)
                               else " (from the R-PINN estimates it stayed far above the noise)")))
        rms = ref.rms
    else:
        result.reported = "rpinn"
        result.reason = (f"the refinement did not lower the output error ({ref.message}): output RMS "
                         f"{_fmt_rms(base.rms)} at the R-PINN estimates")
        rms = base.rms
    worst = max((v for v in rms.values() if v is not None and math.isfinite(v)), default=None)
    if worst is not None and worst > MISMATCH_RMS:
        bad = ", ".join(f"{k} ({v:.3g} x its noise level)" for k, v in rms.items()
                        if v is not None and math.isfinite(v) and v > MISMATCH_RMS)
        result.warnings.append(f"model mismatch: the fitted model leaves output residuals far above the data's "
                               f"noise: {bad}; check the model's equations against the data")
    for name in ref.at_bounds if better else ():
        result.warnings.append(f"parameter {name} ended at its bound: the data do not pull it inside; check the "
                               f"bound or the excitation of the record")
    return combine(result)


def candidates(start: Mapping[str, float], guesses: Mapping[str, float] | None,
               far: bool = False) -> list[tuple[str, dict, bool]]:
    """The starts of the refinement, in the order tried: (label, parameter values, horizon continuation).

    The R-PINN estimates on the whole record first; then the same estimates by horizon continuation
    (growing prefixes of the record, :func:`rpinn.elimination.simulation.refine.refine_output_error`
    with ``continuation=True``: the standard globalisation of an output-error fit whose cost is
    multimodal over a long record); then the model's ``guesses`` by horizon continuation and on the
    whole record (an R-PINN start far off, e.g. from a relation of high order whose derivatives the
    networks give poorly). A ``far`` R-PINN start (:func:`far_start`) swaps its first two: the
    horizon continuation first."""
    out = [(RPINN_START, dict(start), False), (RPINN_START + ", by horizon continuation", dict(start), True)]
    if far:
        out.reverse()
    if guesses:
        out += [(GUESS_START + ", by horizon continuation", dict(guesses), True), (GUESS_START, dict(guesses), False)]
    return out


def far_start(base: Any, data: Any) -> bool:
    """Whether the fit of the initial state alone (``base``, at the R-PINN estimates) leaves some
    output's residual RMS above :data:`FAR` of that output's standard deviation in ``data`` (rms in
    noise units times the noise level: ``base.rms`` and ``base.noise``). A start that cannot be
    simulated is far; without noise levels or data nothing is said (False)."""
    noise = getattr(base, "noise", None) or {}
    outputs = getattr(data, "outputs", None) or {}
    if not math.isfinite(getattr(base, "cost", math.nan)):
        return True
    for y, r in (getattr(base, "rms", None) or {}).items():
        if y not in noise or y not in outputs or r is None:
            continue
        if not math.isfinite(r):
            return True
        v = [float(x) for x in outputs[y] if math.isfinite(float(x))]
        if len(v) < 2:
            continue
        mean = math.fsum(v) / len(v)
        spread = math.sqrt(math.fsum((x - mean) ** 2 for x in v) / len(v))
        if spread > 0 and r * noise[y] > FAR * spread:
            return True
    return False


def _attempt(label: str, ref: Any) -> dict:
    return {"start": label, "cost": _clean(ref.cost), "rms": {k: _clean(v) for k, v in ref.rms.items()},
            "estimates": {k: _clean(v) for k, v in ref.estimates.items()}, "seconds": _clean(getattr(ref, "seconds", math.nan))}


POOR = 0.5
"""Relative standard error above which an estimate is reported as poorly determined by the data."""


def data_warnings(result: FitResult, bundle: ArrBundle) -> FitResult:
    """Warnings when the record cannot determine what it is asked (in place): outputs without
    excitation, estimates stuck at a bound, standard errors of the order of the estimate."""
    for name, y in (result.measured or {}).items():
        y = [float(v) for v in y]
        if y and max(y) - min(y) <= 1e-12 * max(1.0, max(abs(v) for v in y)):
            result.warnings.append(f"signal {name} is constant over the record: it carries no excitation, "
                                   "and nothing can be identified from it")
    bounds = {p["name"]: (list(p.get("bounds") or [None, None]) + [None, None])[:2] for p in bundle.parameters}
    for name, v in result.estimates.items():
        if result.identifiable.get(name) is False or v is None or not math.isfinite(v):
            continue
        lo, hi = bounds.get(name, (None, None))
        if any(b is not None and abs(v - b) <= 1e-9 * max(1.0, abs(b)) for b in (lo, hi)):
            if not any(w.startswith(f"parameter {name} ended at its bound") for w in result.warnings):
                result.warnings.append(f"parameter {name} ended at its bound {v:g}: the data do not pull it inside; "
                                       "check the bound or the excitation of the record")
        se = result.std_errors.get(name)
        if se is not None and math.isfinite(se) and abs(v) > 0 and se > POOR * abs(v):
            result.warnings.append(f"parameter {name} is poorly determined by these data (standard error "
                                   f"{100 * se / abs(v):.0f} % of the estimate): a longer or richer record is needed")
        elif se is not None and not math.isfinite(se):
            result.warnings.append(f"parameter {name} is not determined by these data (infinite standard error)")
    return result


def _clean(v):
    return v if v is None or math.isfinite(v) else None


def annotate(result: FitResult, bundle: ArrBundle) -> FitResult:
    """Identifiability of every parameter and the identifiable combinations' values, in place."""
    ident = getattr(bundle, "identifiability", None) or {}
    statuses = ident.get("parameters") if isinstance(ident.get("parameters"), dict) else {}
    in_arrs = set().union(*(set(a.parameters) for a in bundle.arrs)) if bundle.arrs else set()
    result.identifiability = ident or None
    for name in result.estimates:
        st = (statuses.get(name) or {}).get("status")
        if st is not None:
            result.identifiable[name] = st in ("globally", "locally")
            result.status[name] = st
        elif name not in in_arrs:
            result.identifiable[name] = False
            result.status[name] = "non"
        else:
            result.identifiable[name] = None
            result.status[name] = "unknown"
    if ident.get("error"):
        result.warnings.append(f"identifiability was not assessed ({ident['error']})")
    combine(result)
    in_combos = result.combinations
    for name, ok in result.identifiable.items():
        if ok is False:
            mine = [c["text"] for c in in_combos if name in c["parameters"]]     # values: table and JSON
            why = "it is in no selected ARR" if name not in in_arrs else "the outputs do not determine it"
            result.warnings.append(f"parameter {name} is not identifiable ({why}): no estimate is reported"
                                   + (f"; identifiable: {', '.join(mine)}" if mine else ""))
    return result


def combine(result: FitResult) -> FitResult:
    """The identifiable combinations (``result.identifiability``) at the current estimates, in place."""
    ident = result.identifiability or {}
    combos = []
    for c in ident.get("combinations") or []:
        try:
            value = evaluate(c["numerator"], result.estimates) / evaluate(c["denominator"], result.estimates)
        except (KeyError, ValueError, ZeroDivisionError, TypeError, OverflowError):
            value = None
        combos.append({"text": c.get("text", ""), "parameters": list(c.get("parameters", [])), "estimate": value,
                       "std_error": _delta_std(c, result)})
    result.combinations = combos
    return result


def _delta_std(combo: dict, result: FitResult) -> float | None:
    """Standard error of a combination by the delta method (central differences), or None."""
    cov = result.covariance_pseudo or result.covariance     # the pseudo-inverse is right for estimable functions
    if not cov:
        return None
    names = [n for n in combo.get("parameters", []) if n in cov]
    if len(names) != len(combo.get("parameters", [])):
        return None
    f = lambda v: evaluate(combo["numerator"], v) / evaluate(combo["denominator"], v)
    try:
        grad = {}
        for n in names:
            h = 1e-6 * max(abs(result.estimates[n]), 1e-12)
            up, dn = dict(result.estimates), dict(result.estimates)
            up[n] += h
            dn[n] -= h
            grad[n] = (f(up) - f(dn)) / (2 * h)
        var = sum(grad[a] * grad[b] * (cov[a].get(b) if cov[a].get(b) is not None else math.inf)
                  for a in names for b in names)
    except (KeyError, ValueError, ZeroDivisionError, TypeError, OverflowError):
        return None
    return math.sqrt(var) if math.isfinite(var) and var >= 0 else None
