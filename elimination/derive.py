"""The single entry point of the elimination engine: ``derive(model) -> ArrBundle``.

>>> from rpinn.systems import load
>>> bundle = derive(load("friction_linear"), mso="MSO5")
>>> [(a.name, a.mso, a.orders) for a in bundle.arrs]
[('ARR5', 'MSO5', {'U': 0, 'y1': 1, 'y2': 1})]
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence


from . import arr as A
from .arr import BudgetExceededError, EliminationError, StructuralError
from .bridge import arr_of, model_section, parameter_section, signal_section
from .budget import Budget
from .methods import EliminationMethod, EliminationProblem
from .methods.base import DEFAULT_METHOD, DEFAULT_WHOLE_MODEL, method_named
from .methods.system import relation_size
from .model import Model

__all__ = ["derive", "DEFAULT_METHOD", "DEFAULT_WHOLE_MODEL"]

def derive(model: Model | str | Path, method: str | EliminationMethod | None = None, *,
           mso: str | Sequence[str] | None = None, whole_model: bool = False, budget: Budget = Budget(),
           check: bool = False) -> A.ArrBundle:
    """Eliminate the unknowns of ``model``: one ARR per MSO, or its input–output equations.

    Parameters
    ----------
    model : Model or str or Path
        A loaded model, a model file, or the name of a bundled system.
    method : str or EliminationMethod, optional
        ``"derivation"``, ``"groebner"``, ``"ritt"`` (see ``REGISTRY``) or a
        configured instance. Default: :data:`DEFAULT_METHOD`, or the first
        available of :data:`DEFAULT_WHOLE_MODEL` with ``whole_model``.
    mso : str or list of str, optional
        Only these MSOs (names ``MSO1``, … from structural analysis).
    whole_model : bool
        Input–output equations of the whole model (no MSO split); ARRs are
        named ``ARR1``, … in the method's order (smallest first).
    budget : Budget
        Seconds, prolongation order and expression size, per MSO.
    check : bool
        Verify every ARR numerically (:func:`rpinn.elimination.check.vanishes`)
        and raise :class:`EliminationError` if one does not hold on the model
        or does not react to a parameter it involves.

    Returns
    -------
    ArrBundle
        Deterministic: the same input gives byte-identical ``to_json()``.

    Raises
    ------
    EliminationError
        When no MSO gave an ARR (a :class:`BudgetExceededError` when every MSO ran out of
        budget); the message names every MSO's failure and the options that could help.

    Notes
    -----
    Each MSO is eliminated on its own, with the whole ``budget``: when some MSOs fail
    (budget exceeded, method refused) and others give an ARR, the bundle holds the ARRs
    found and, in ``failures``, one ``{"mso", "method", "error"}`` per MSO that failed.

    When a method returns several generators for one MSO, the smallest
    (lowest total signal order, then highest order, then fewest terms) is the
    MSO's ARR.
    """
    if not isinstance(model, Model):
        from rpinn.systems import load
        model = load(model)
    chosen = method_named(method, whole_model=whole_model)
    arrs: list[A.Arr] = []
    failures: list[dict[str, str]] = []
    errors: list[EliminationError] = []
    if whole_model:
        if mso is not None:
            raise StructuralError("--mso and --whole-model exclude each other", where="derive",
                                  fix="give one of them")
        eqs = tuple(e.name for e in model.equations)
        problem = EliminationProblem(model, "model", eqs, plan=None)
        rels = sorted(chosen.eliminate(problem, budget), key=lambda r: relation_size(r, model))
        faults = sorted(model.faults)
        for k, rel in enumerate(rels, start=1):
            arrs.append(arr_of(model, f"ARR{k}", rel, eqs, faults, None))
    else:
        from .structural import msos_of
        msos = msos_of(model, budget)
        if mso is not None:
            wanted = [mso] if isinstance(mso, str) else list(mso)
            names = [m.name for m in msos]
            bad = [w for w in wanted if w not in names]
            if bad:
                raise StructuralError(f"no MSO named {bad[0]!r}", file=model.path, where="--mso",
                                      fix=f"use one of {', '.join(names)} (see `rpinn structure`)"
                                      if names else "the model has no redundancy")
            msos = [m for m in msos if m.name in wanted]
        if not msos:
            raise StructuralError("the model has no MSO set: no analytical redundancy", file=model.path,
                                  where="structure", fix="measure more outputs, or check the model equations")
        for m in msos:  # each MSO its own job with its own budget: one failure does not hide the others
            problem = EliminationProblem(model, m.name, tuple(m.equations), m.plan)
            try:
                rels = chosen.eliminate(problem, budget)
                if not rels:
                    raise EliminationError(f"{chosen.name} returned no relation", where=m.name,
                                           fix="try another --method")
            except EliminationError as exc:  # BudgetExceededError included
                if model.path and not exc.file:
                    exc.with_file(model.path)
                errors.append(exc)
                failures.append({"mso": m.name, "method": chosen.name, "error": _reason(exc)})
                continue
            rel = min(rels, key=lambda r: relation_size(r, model))
            arrs.append(arr_of(model, "ARR" + m.name[3:] if m.name.startswith("MSO") else f"ARR_{m.name}",
                             rel, m.equations, m.faults, m.name))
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
    fixes = list(dict.fromkeys(e.fix for e in errors if e.fix))
    fixes.append("the whole model (--whole-model) may succeed where its MSOs do not")
    cls = BudgetExceededError if budget_only else EliminationError
    return cls(f"no MSO gave an ARR ({whats})", file=model.path, where=method, fix="; ".join(fixes))
