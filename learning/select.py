"""Which ARRs of a bundle to learn from.

Default rule: the smallest derivative order ``q`` such that the ARRs whose
highest signal derivative is at most ``q`` involve every parameter that any
ARR of the bundle involves; then every such ARR that involves a parameter
(more relations of the same low order add information at no extra
derivative cost), keeping only those affine in the parameters when they
still cover them (variable projection needs affine ARRs). ``names`` overrides. A parameter that no selected ARR
involves cannot be learned: it is reported in the warnings and kept at its guess.
"""
from __future__ import annotations

from rpinn.elimination.arr import Arr, ArrBundle, names_of, signal_orders
from rpinn.elimination.arr import TrainingError

from .compiler import parameter_degree


def arr_order(arr: Arr) -> int:
    """Highest derivative order of any signal in the ARR."""
    orders = signal_orders(arr.expr)
    return max(orders.values()) if orders else 0


def select_arrs(bundle: ArrBundle, names: list[str] | None = None) -> tuple[list[Arr], list[str]]:
    """Return ``(selected ARRs, warnings)``.

    Raises
    ------
    TrainingError
        If a requested name is not in the bundle, or the bundle has no ARR.
    """
    if not bundle.arrs:
        raise TrainingError(f"the bundle of {bundle.system} has no ARR", where="bundle",
                            fix="the model has no analytical redundancy; add sensors (outputs)")
    by_name = {a.name: a for a in bundle.arrs}
    if names:
        chosen = []
        for n in names:
            if n not in by_name:
                raise TrainingError(f"no ARR named {n!r}", where="--arrs",
                                    fix=f"use names from: {', '.join(by_name)}")
            if by_name[n] not in chosen:
                chosen.append(by_name[n])
    else:
        wanted = set().union(*(names_of(a.expr, "par") for a in bundle.arrs))
        chosen = []
        for q in sorted({arr_order(a) for a in bundle.arrs}):
            low = [a for a in bundle.arrs if arr_order(a) <= q]
            covered = set().union(*(names_of(a.expr, "par") for a in low))
            if covered >= wanted:
                chosen = [a for a in low if names_of(a.expr, "par")] or low[:1]
                affine = [a for a in chosen if parameter_degree(a.expr) <= 1]
                if set().union(*(names_of(a.expr, "par") for a in affine)) >= covered:
                    chosen = affine          # affine ARRs allow variable projection
                break
    warnings = []
    used = set().union(*(names_of(a.expr, "par") for a in chosen))
    for p in bundle.parameters:
        if p["name"] not in used:
            warnings.append(f"parameter {p['name']!r} appears in no selected ARR "
                            f"({', '.join(a.name for a in chosen)}): it cannot be learned and stays at its guess "
                            f"{p.get('guess')}")
    return chosen, warnings
