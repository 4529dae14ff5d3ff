"""Single-fault isolation with the fault signature matrix.

The *fault signature matrix* has one row per ARR and one column per fault; an
entry is 1 when the fault enters one of the ARR's equations (``Arr.faults``,
from structural analysis). Under the single-fault assumption:

- a fault *explains* an alarm pattern when its column equals the pattern
  (alarmed ARRs are exactly those sensitive to it: column matching, i.e.
  non-alarmed ARRs exonerate the faults they are sensitive to);
- a fault is *consistent* with the pattern when every alarmed ARR is
  sensitive to it (no exoneration: a weak fault may leave a sensitive ARR
  below its threshold).

The diagnosis is the set of explaining faults; when no column matches the
pattern (e.g. one ARR missed a small fault) it falls back to the consistent
faults and says so. Before that fallback, the ARRs that did not alarm but
*react* (given by the caller: :func:`reacting`, a persistent shift of the
normalised residual after the first alarm, well above its fault-free level)
are added to the pattern: the faults whose column equals, or else contains,
alarmed + reacting ARRs are the diagnosis when they narrow the consistent set. Faults with equal columns cannot be told apart by these
ARRs; that is reported for every fault of the diagnosis, never hidden.

References
----------
M. Blanke, M. Kinnaert, J. Lunze, M. Staroswiecki, *Diagnosis and Fault-Tolerant
Control*, 3rd ed., Springer 2016, Sect. 6.4 (structured residuals, fault signatures).
M. Krysander, J. Åslund, E. Frisk, "A structural algorithm for finding testable
sub-models and multiple fault isolability analysis", DX 2010.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

from ..arr import ArrBundle


@dataclass(frozen=True)
class FaultSignature:
    """Fault signature matrix restricted to the evaluated ARRs.

    Attributes
    ----------
    arrs : tuple of str
        Row names (ARRs, in evaluation order).
    faults : tuple of str
        Column names (sorted).
    sensitive : dict
        Fault -> frozenset of ARRs sensitive to it.
    """

    arrs: tuple[str, ...]
    faults: tuple[str, ...]
    sensitive: Mapping[str, frozenset[str]]

    @classmethod
    def from_bundle(cls, bundle: ArrBundle, arrs: Sequence[str] | None = None,
                    faults: Iterable[str] = ()) -> "FaultSignature":
        """Signature of ``arrs`` (default all); ``faults`` adds faults known to the model (e.g. undetectable ones)."""
        rows = list(arrs) if arrs is not None else [a.name for a in bundle.arrs]
        all_faults = set(faults)
        if bundle.model:
            for e in bundle.model.get("equations", []):
                all_faults.update(e.get("faults", []))
        sens: dict[str, set[str]] = {}
        for a in bundle.arrs:
            all_faults.update(a.faults)
            if a.name in rows:
                for f in a.faults:
                    sens.setdefault(f, set()).add(a.name)
        cols = tuple(sorted(all_faults))
        return cls(arrs=tuple(rows), faults=cols, sensitive={f: frozenset(sens.get(f, ())) for f in cols})

    def matrix(self) -> list[list[int]]:
        """0/1 rows (ARRs) by columns (faults)."""
        return [[int(r in self.sensitive[f]) for f in self.faults] for r in self.arrs]

    def undetectable(self) -> list[str]:
        """Faults no evaluated ARR is sensitive to."""
        return [f for f in self.faults if not self.sensitive[f]]

    def isolable(self, f: str, g: str) -> bool:
        """True if some ARR is sensitive to ``f`` but not to ``g`` (``f`` isolable from ``g``)."""
        return bool(self.sensitive[f] - self.sensitive[g])

    def not_isolable_from(self, f: str) -> list[str]:
        """Faults with exactly ``f``'s signature (indistinguishable from ``f`` with these ARRs)."""
        return [g for g in self.faults if g != f and self.sensitive[g] == self.sensitive[f]]

    def table(self) -> str:
        """Plain-text signature matrix."""
        w = max([len(r) for r in self.arrs] + [4])
        head = " " * w + "  " + "  ".join(f"{f:>3}" for f in self.faults)
        rows = [f"{r:<{w}}  " + "  ".join(f"{'X' if r in self.sensitive[f] else '.':>{max(3, len(f))}}"
                                          for f in self.faults) for r in self.arrs]
        return "\n".join([head] + rows)


@dataclass
class Diagnosis:
    """Outcome of single-fault isolation."""

    alarmed: list[str]
    diagnosis: list[str]
    consistent: list[str]
    exact: bool
    not_isolable: dict[str, list[str]] = field(default_factory=dict)
    note: str = ""
    #: ARRs that did not alarm but reacted (used only when no column matched the alarms)
    reacting: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"alarmed": self.alarmed, "diagnosis": self.diagnosis, "consistent": self.consistent,
                "exact_match": self.exact, "not_isolable": self.not_isolable, "note": self.note,
                "reacting": self.reacting}


#: A non-alarmed ARR *reacts* when the median of its |r / sigma_r| after the first alarm exceeds this
#: many times its fault-free median (``Threshold.scale`` / 1.4826): a persistent shift, not a peak.
REACT_RATIO = 3.0
#: Fewest valid samples after the first alarm for the median.
REACT_MIN_SAMPLES = 50


def reacting(statistics: Mapping[str, Any], valid: Mapping[str, Any], t: Any, first_alarm: float | None,
             fault_free_median: Mapping[str, float]) -> list[str]:
    """ARRs whose median ``|z|`` over the valid samples after ``first_alarm`` exceeds :data:`REACT_RATIO`
    times their fault-free median (ARRs without enough samples or without a positive median are left out)."""
    import numpy as np

    if first_alarm is None:
        return []
    after = np.asarray(t) >= first_alarm
    out = []
    for name, z in statistics.items():
        base = float(fault_free_median.get(name, 0.0))
        sel = np.asarray(valid[name]) & after
        if base > 0 and np.count_nonzero(sel) >= REACT_MIN_SAMPLES:
            if float(np.median(np.abs(np.asarray(z)[sel]))) > REACT_RATIO * base:
                out.append(name)
    return out


def isolate(alarms: Mapping[str, bool], signature: FaultSignature, react: Iterable[str] = ()) -> Diagnosis:
    """Single-fault diagnosis of an alarm pattern (ARR name -> alarmed?); ``react``: non-alarmed ARRs
    that reacted (:func:`reacting`), used only when no column equals the alarm pattern."""
    alarmed = [a for a in signature.arrs if alarms.get(a, False)]
    pattern = frozenset(alarmed)
    if not alarmed:
        return Diagnosis(alarmed=[], diagnosis=[], consistent=[], exact=True,
                         note="no ARR alarms: no fault detected"
                         + (f" (undetectable with these ARRs: {', '.join(signature.undetectable())})"
                            if signature.undetectable() else ""))
    exact = [f for f in signature.faults if signature.sensitive[f] == pattern]
    consistent = [f for f in signature.faults if pattern <= signature.sensitive[f]]
    react_used: list[str] = []
    weak = [a for a in signature.arrs if a in set(react) and a not in pattern]
    if not exact and consistent and weak:
        wider = pattern | frozenset(weak)
        exact2 = [f for f in signature.faults if signature.sensitive[f] == wider]
        cons2 = [f for f in signature.faults if wider <= signature.sensitive[f]]
        narrowed = exact2 or cons2
        if narrowed and len(narrowed) < len(consistent):
            react_used = weak
    if exact:
        diag, note = exact, "the alarm pattern matches these faults' signatures"
    elif react_used:
        diag = narrowed
        note = ("no fault signature equals the alarm pattern; with the ARRs that did not alarm but react ("
                + ", ".join(react_used) + f": median |r / sigma_r| after the first alarm above {REACT_RATIO:g} x its "
                "fault-free median) the pattern " + ("matches" if exact2 else "is contained in")
                + " these faults' signatures; consistent with the alarms alone: " + ", ".join(consistent))
    elif consistent:
        diag = consistent
        note = ("no fault signature equals the alarm pattern; listing the faults every alarmed ARR is "
                "sensitive to (a non-alarmed ARR may have missed a small fault)")
    else:
        diag = []
        note = "no single fault is consistent with the alarms: several faults, or a model/parameter error"
    not_iso = {f: signature.not_isolable_from(f) for f in diag if signature.not_isolable_from(f)}
    if not_iso:
        note += "; " + "; ".join(f"{f} cannot be isolated from {', '.join(g)}" for f, g in not_iso.items())
    return Diagnosis(alarmed=alarmed, diagnosis=diag, consistent=consistent, exact=bool(exact),
                     not_isolable=not_iso, note=note, reacting=react_used)
