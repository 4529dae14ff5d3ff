"""The single entry point of the elimination engine: ``derive(model) -> ArrBundle``.

>>> from rpinn.systems import load
>>> bundle = derive(load("friction_linear"), mso="MSO5")
>>> [(a.name, a.mso, a.orders) for a in bundle.arrs]
[('ARR5', 'MSO5', {'U': 0, 'y1': 1, 'y2': 1})]
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Sequence


from . import arr as A
from .arr import BudgetExceededError, EliminationError, StructuralError
from .bridge import arr_of, model_section, parameter_section, signal_section
from .budget import Budget, budget_exceeded
from .methods import EliminationMethod, EliminationProblem
from .methods.base import DEFAULT_METHOD, DEFAULT_WHOLE_MODEL, method_named
from .methods.portfolio import Portfolio, shares
from .methods.system import relation_size
from .model import Model
from .ring import pack, unpack
from .runner import Killed, run_killable

__all__ = ["derive", "DEFAULT_METHOD", "DEFAULT_WHOLE_MODEL"]

#: seconds a method attempt may run past its share before its process is killed (its own polling
#: normally stops it first, with a message naming the step); a problem never runs past its budget + GRACE
GRACE = 0.25


def derive(model: Model | str | Path, method: str | EliminationMethod | Portfolio | None = None, *,
           mso: str | Sequence[str] | None = None, whole_model: bool = False, budget: Budget = Budget(),
           check: bool = False) -> A.ArrBundle:
    """Eliminate the unknowns of ``model``: one ARR per MSO, or its input–output equations.

    Parameters
    ----------
    model : Model or str or Path
        A loaded model, a model file, or the name of a bundled system.
    method : str or EliminationMethod or Portfolio, optional
        ``"auto"`` (the default, :data:`DEFAULT_METHOD`: the portfolio of
        :mod:`rpinn.elimination.methods.portfolio`), or one method alone:
        ``"derivation"``, ``"groebner"``, ``"ritt"`` (see ``REGISTRY``) or a
        configured instance.
    mso : str or list of str, optional
        Only these MSOs (names ``MSO1``, … from structural analysis).
    whole_model : bool
        Input–output equations of the whole model (no MSO split); ARRs are
        named ``ARR1``, … in the method's order (smallest first).
    budget : Budget
        Seconds, prolongation order and expression size, per MSO (the whole
        model is one problem). With ``auto`` the methods share the seconds.
    check : bool
        Verify every ARR numerically (:func:`rpinn.elimination.check.vanishes`)
        and raise :class:`EliminationError` if one does not hold on the model
        or does not react to a parameter it involves.

    Returns
    -------
    ArrBundle
        Deterministic: the same input gives byte-identical ``to_json()``
        (unless a time budget ran out: then which method gave an ARR, and the
        messages, may depend on the machine's speed).

    Raises
    ------
    EliminationError
        When no MSO gave an ARR (a :class:`BudgetExceededError` when every MSO ran out of
        budget); the message names every MSO's failure and the options that could help.

    Notes
    -----
    Each MSO is eliminated on its own, with the whole ``budget``: when some MSOs fail
    (no differentiation plan, budget exceeded, method refused) and others give an ARR, the
    bundle holds the ARRs found and, in ``failures``, one ``{"mso", "method", "error"}`` per
    MSO that failed.

    Every method attempt runs in a forked child process that is killed when its seconds
    are spent (:func:`rpinn.elimination.runner.run_killable`), so a problem ends within
    ``budget.seconds + GRACE`` whatever the method does.

    With ``auto``, the ARR of each MSO comes from the first method of the portfolio's order
    that succeeds; the ARR records it (``Arr.method``) and the failed attempts before it
    (``Arr.attempts``).

    When a method returns several generators for one MSO, the smallest
    (lowest total signal order, then highest order, then fewest terms) is the
    MSO's ARR.
    """
    if not isinstance(model, Model):
        from rpinn.systems import load
        model = load(model)
    chosen = method_named(method, whole_model=whole_model)
    arrs: list[A.Arr] = []
    failures: list[dict] = []
    errors: list[EliminationError] = []
    if whole_model:
        if mso is not None:
            raise StructuralError("--mso and --whole-model exclude each other", where="derive",
                                  fix="give one of them")
        eqs = tuple(e.name for e in model.equations)
        problem = EliminationProblem(model, "model", eqs, plan=None)
        rels, used, attempts = _solve(problem, chosen, budget)
        rels = sorted(rels, key=lambda r: relation_size(r, model))
        faults = sorted(model.faults)
        for k, rel in enumerate(rels, start=1):
            arrs.append(_provenance(arr_of(model, f"ARR{k}", rel, eqs, faults, None), chosen, used, attempts))
    else:
        from .structural import msos_of
        unplanned: list = []
        msos = msos_of(model, budget, failures=unplanned)
        names = sorted([m.name for m in msos] + [n for n, _e, _x in unplanned], key=lambda n: int(n[3:]))
        wanted = names
        if mso is not None:
            wanted = [mso] if isinstance(mso, str) else list(mso)
            bad = [w for w in wanted if w not in names]
            if bad:
                raise StructuralError(f"no MSO named {bad[0]!r}", file=model.path, where="--mso",
                                      fix=f"use one of {', '.join(names)} (see `rpinn structure`)"
                                      if names else "the model has no redundancy")
            msos = [m for m in msos if m.name in wanted]
        if not names:
            raise StructuralError("the model has no MSO set: no analytical redundancy", file=model.path,
                                  where="structure", fix="measure more outputs, or check the model equations")
        jobs = {m.name: m for m in msos}
        plan_errors = {n: exc for n, _e, exc in unplanned if n in wanted}
        for name in sorted(set(jobs) | set(plan_errors), key=lambda n: int(n[3:])):
            if name in plan_errors:  # structural analysis found the MSO but no differentiation plan
                exc = plan_errors[name]
                errors.append(exc)
                failures.append({"mso": name, "method": "structure", "error": _reason(exc)})
                continue
            m = jobs[name]
            problem = EliminationProblem(model, m.name, tuple(m.equations), m.plan)
            try:  # each MSO its own job with its own budget: one failure does not hide the others
                rels, used, attempts = _solve(problem, chosen, budget)
            except EliminationError as exc:  # BudgetExceededError included
                if model.path and not exc.file:
                    exc.with_file(model.path)
                errors.append(exc)
                failure = {"mso": m.name, "method": chosen.name, "error": _reason(exc)}
                if isinstance(chosen, Portfolio):
                    failure["attempts"] = getattr(exc, "attempts", [])
                failures.append(failure)
                continue
            rel = min(rels, key=lambda r: relation_size(r, model))
            arr = arr_of(model, "ARR" + m.name[3:] if m.name.startswith("MSO") else f"ARR_{m.name}",
                         rel, m.equations, m.faults, m.name)
            arrs.append(_provenance(arr, chosen, used, attempts))
        if not arrs:
            raise _nothing_found(model, chosen.name, failures, errors)
    bundle = A.ArrBundle(system=model.name, method=chosen.name, signals=signal_section(model),
                         parameters=parameter_section(model), constants={k: float(v) for k, v in model.constants.items()},
                         arrs=arrs, model=model_section(model), provenance=chosen.provenance(),
                         failures=failures)
    if mso is None and not whole_model:  # never fails the derivation: {"error": ...} instead
        from .identifiability import attach
        bundle.identifiability = attach(model, bundle)
    if check:
        from .check import check_bundle
        for name, res in check_bundle(model, bundle).items():
            if not res.ok:
                bad = "does not vanish on the model" if not res.holds else \
                    "does not react to " + ", ".join(p for p, s in res.sensitive.items() if not s)
                raise EliminationError(f"{name} {bad} (numeric check)", file=model.path,
                                       where=f"{chosen.name} result",
                                       fix="this is a bug in rpinn; please report it with the model")
    return bundle


def _provenance(arr: A.Arr, chosen, used: str, attempts: list[dict[str, str]]) -> A.Arr:
    """With the portfolio, the ARR says which method produced it and which attempts failed before."""
    if isinstance(chosen, Portfolio):
        arr.method = used
        arr.attempts = [dict(a) for a in attempts]
    return arr


def _attempt(method: EliminationMethod, problem: EliminationProblem, budget: Budget, deadline: float):
    """``method.eliminate(problem, budget)`` in a child process killed ``GRACE`` s after its seconds
    (never later than ``deadline + GRACE``, ``deadline`` on the ``perf_counter`` clock)."""
    where = f"{method.name} on {problem.name}"
    allowed = min(budget.seconds, max(deadline - time.perf_counter(), 0.0)) + GRACE
    try:
        # packed in the child: a large sympy sum pickles back slowly (its constructors run again)
        rels = [unpack(r) for r in run_killable(lambda: [pack(r) for r in method.eliminate(problem, budget)],
                                                allowed, where=where)]
    except Killed:
        raise budget_exceeded("seconds", budget.seconds, where=where,
                              detail=" (the computation was stopped at the deadline)") from None
    if not rels:
        raise EliminationError(f"{method.name} returned no relation", where=problem.name,
                               fix="try another --method")
    return rels


def _solve(problem: EliminationProblem, chosen, budget: Budget):
    """``(relations, method name, failed attempts)`` of one problem: one method, or the portfolio's
    methods in turn, each with its share of the seconds. Raises the method's error (one method) or
    an :class:`EliminationError` naming every attempt (portfolio; ``.attempts`` lists them)."""
    start = time.perf_counter()
    deadline = start + budget.seconds
    if not isinstance(chosen, Portfolio):
        return _attempt(chosen, problem, budget, deadline), chosen.name, []
    order = chosen.order(problem, budget)
    attempts: list[dict[str, str]] = []
    errors: list[EliminationError] = []
    for i, (method, _cost) in enumerate(order):
        left = deadline - time.perf_counter()
        if left <= 0:
            exc = budget_exceeded("seconds", budget.seconds, where=f"{method.name} on {problem.name}",
                                  detail=": nothing left for this method (the earlier ones used it)")
        else:
            share = replace(budget, seconds=float(f"{shares(left, len(order), i):.2g}"))  # as the messages say
            try:
                return _attempt(method, problem, share, deadline), method.name, attempts
            except EliminationError as err:
                exc = err
        errors.append(exc)
        attempts.append({"method": method.name, "error": _reason(exc)})
    budget_only = all(isinstance(e, BudgetExceededError) for e in errors)
    # every method was tried: "try another --method" no longer helps, raising what ran out may
    fixes = [e.fix.replace(", or try another --method", "") for e in errors
             if e.fix and e.fix != "try another --method"]
    if problem.plan is not None:
        fixes.append("the whole model (--whole-model) may succeed where its MSOs do not")
    cls = BudgetExceededError if budget_only else EliminationError
    err = cls("no method of the portfolio succeeded (" + "; ".join(f"{a['method']}: {e.what}"
                                                                 for a, e in zip(attempts, errors)) + ")",
              where=f"auto on {problem.name}", fix="; ".join(dict.fromkeys(fixes)) or None)
    err.attempts = attempts
    raise err


def _reason(exc: EliminationError) -> str:
    """Why an MSO failed, in one line, without the file and the place (the failure names them)."""
    return f"{exc.what} — {exc.fix}" if exc.fix else exc.what


def _nothing_found(model: Model, method: str, failures: list[dict[str, str]],
                   errors: list[EliminationError]) -> EliminationError:
    """The error of a derivation in which no MSO gave an ARR: every MSO's failure, and what could help."""
    if len(errors) == 1:
        return errors[0]
    budget_only = all(isinstance(e, BudgetExceededError) for e in errors)
    whats = "; ".join(f"{f['mso']}: {e.what}" for f, e in zip(failures, errors))
    hint = "the whole model (--whole-model) may succeed where its MSOs do not"
    fixes = [f.replace("; " + hint, "").replace(hint, "") for f in (e.fix for e in errors if e.fix)]
    fixes = list(dict.fromkeys(f for f in fixes if f)) + [hint]
    cls = BudgetExceededError if budget_only else EliminationError
    return cls(f"no MSO gave an ARR ({whats})", file=model.path, where=method, fix="; ".join(fixes))
