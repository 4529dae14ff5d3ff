"""Fault signature matrix, structural detectability and single-fault isolability.

A fault ``f`` enters one equation additively; a test built from an MSO ``M``
responds to ``f`` iff that equation belongs to ``M`` (structurally). With the
set of all MSOs as tests:

* ``f`` is *detectable* iff some MSO contains its equation (equivalently, the
  equation lies in the over-determined part of the model);
* ``fi`` is *isolable from* ``fj`` iff some MSO responds to ``fi`` but not to
  ``fj``. ``not_isolable[fi]`` lists the faults ``fi`` cannot be isolated from
  (every MSO that responds to ``fi`` responds to them as well).

References
----------
.. [1] E. Frisk, M. Krysander, D. Jung, "A toolbox for analysis and design of
   model based diagnosis systems", IFAC-PapersOnLine 50(1), 2017 (fault
   signature and isolability matrices).
.. [2] M. Krysander, E. Frisk, "Sensor placement for fault diagnosis", IEEE
   Trans. SMC-A 38(6), 2008, Definitions 1–3 (structural detectability and
   isolability).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence


@dataclass(frozen=True)
class FaultAnalysis:
    """Fault signature (fault -> MSO names), detectability and single-fault isolability."""

    signature: dict[str, tuple[str, ...]]
    detectable: tuple[str, ...]
    undetectable: tuple[str, ...]
    not_isolable: dict[str, tuple[str, ...]]

    def isolable_pairs(self) -> list[tuple[str, str]]:
        """Ordered pairs ``(fi, fj)`` with ``fi`` isolable from ``fj``."""
        faults = list(self.signature)
        return [(a, b) for a in self.detectable for b in faults
                if a != b and b not in self.not_isolable[a]]

    def to_dict(self) -> dict:
        return {"signature": {f: list(m) for f, m in self.signature.items()},
                "detectable": list(self.detectable), "undetectable": list(self.undetectable),
                "not_isolable_from": {f: list(v) for f, v in self.not_isolable.items()}}


def fault_analysis(faults: Mapping[str, str], msos: Sequence[tuple[str, Sequence[str]]]) -> FaultAnalysis:
    """``faults``: fault -> equation it enters; ``msos``: ``(name, equations)`` pairs.

    Examples
    --------
    >>> fa = fault_analysis({"f1": "e1", "f2": "e2", "f3": "e3"},
    ...                     [("MSO1", ["e1", "e2"]), ("MSO2", ["e2", "e3"])])
    >>> fa.signature["f2"], fa.not_isolable["f1"], fa.not_isolable["f2"]
    (('MSO1', 'MSO2'), ('f2',), ())
    """
    names = sorted(faults)
    sig = {f: tuple(name for name, eqs in msos if faults[f] in set(eqs)) for f in names}
    detectable = tuple(f for f in names if sig[f])
    undetectable = tuple(f for f in names if not sig[f])
    not_iso: dict[str, tuple[str, ...]] = {}
    for fi in detectable:
        mi = set(sig[fi])
        not_iso[fi] = tuple(fj for fj in names if fj != fi and mi <= set(sig[fj]))
    return FaultAnalysis(sig, detectable, undetectable, not_iso)
