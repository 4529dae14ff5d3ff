"""Structural analysis: bipartite graph, Dulmage–Mendelsohn, MSO sets, differentiation plans, faults.

``from rpinn.elimination.structural import analyse, msos_of, plan_for`` is the
entry point for models; :mod:`.graph`, :mod:`.dm`, :mod:`.mso`, :mod:`.plan`
and :mod:`.faults` work on plain structures (no sympy). The model-level names
are loaded lazily, so that importing :mod:`.types` stays light and free of
import cycles with :mod:`rpinn.elimination.methods`.
"""
from __future__ import annotations

from .types import DifferentiationPlan, Mso

_LAZY = {
    "analyse": "analysis", "msos_of": "analysis", "plan_for": "analysis", "StructureReport": "analysis",
    "differential_structure": "analysis",
    "Structure": "graph", "DifferentialStructure": "graph", "maximum_matching": "graph", "is_matching": "graph",
    "max_matching": "graph", "augment": "graph", "alternating_reach": "graph",
    "DMDecomposition": "dm", "dulmage_mendelsohn": "dm", "redundancy": "dm", "is_so": "dm", "is_pso": "dm",
    "find_msos": "mso", "is_mso": "mso",
    "differentiation_plan": "plan", "is_plan": "plan", "prolonged_structure": "plan",
    "FaultAnalysis": "faults", "fault_analysis": "faults",
}

__all__ = ["DifferentiationPlan", "Mso", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
