"""Structural analysis of a :class:`~rpinn.elimination.model.Model`: the one front end.

``analyse(model)`` gives the DM decomposition, the structural redundancy, every
MSO with its differentiation plan, and (when the model declares faults) the
fault signature, detectability and single-fault isolability. ``msos_of`` and
``plan_for`` are what the elimination methods use.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from ..arr import RpinnError, StructuralError
from ..jets import split
from .dm import DMDecomposition, dulmage_mendelsohn, over_determined
from .faults import FaultAnalysis, fault_analysis
from .graph import DifferentialStructure, adjacency
from .mso import find_msos
from .plan import differentiation_plan
from .types import DifferentiationPlan, Mso


def differential_structure(model) -> DifferentialStructure:
    """Lowest and highest derivative order of every unknown / known signal in every equation."""
    unknowns = set(model.unknowns)
    known = set(model.known_signals)
    u_orders: dict[str, dict[str, tuple[int, int]]] = {}
    k_orders: dict[str, dict[str, tuple[int, int]]] = {}
    sticky: dict[str, frozenset[str]] = {}
    for eq in model.equations:
        uo: dict[str, list[int]] = {}
        ko: dict[str, list[int]] = {}
        for sym in eq.residual.free_symbols:
            try:
                name, k = split(sym)
            except ValueError:
                continue
            target = uo if name in unknowns else ko if name in known else None
            if target is not None:
                target.setdefault(name, []).append(k)
        u_orders[eq.name] = {x: (min(uo[x]), max(uo[x])) for x in model.unknowns if x in uo}
        k_orders[eq.name] = {y: (min(ko[y]), max(ko[y])) for y in model.known_signals if y in ko}
        sticky[eq.name] = _sticky(eq.residual, set(uo), unknowns | known)
    return DifferentialStructure(tuple(e.name for e in model.equations), tuple(model.unknowns),
                                 u_orders, k_orders, sticky)


def _sticky(residual, present: set[str], signals: set[str]) -> frozenset[str]:
    """Unknowns of ``residual`` whose jets occur other than as ``constant * x^(j)``.

    For those the derivative keeps lower jets (product rule); for the others
    ``D`` only shifts the orders.
    """
    out: set[str] = set()
    for term in residual.as_ordered_terms():
        jets = []
        for sym, power in term.as_powers_dict().items():
            if getattr(sym, "is_Symbol", False):
                try:
                    name, _k = split(sym)
                except ValueError:
                    continue
                if name in signals:
                    jets.append((name, power))
        touched = {n for n, _p in jets if n in present}
        if touched and (len(jets) > 1 or jets[0][1] != 1):
            out |= touched
    return frozenset(out)


def _budget(budget):
    if budget is None:
        from ..methods.base import Budget
        budget = Budget()
    return budget


def _with_file(exc: RpinnError, model) -> RpinnError:
    return exc.with_file(model.path) if model.path else exc


def plan_for(model, equations: Sequence[str], budget=None) -> DifferentiationPlan:
    """The least differentiation plan of an over-determined equation set with redundancy one.

    ``equations`` must be structurally over-determined with redundancy 1; its
    over-determined part is then an MSO set, and the plan covers exactly the
    equations of that MSO. ``budget`` (a
    :class:`~rpinn.elimination.methods.base.Budget`) bounds the prolongation
    order and the search time.

    Raises
    ------
    StructuralError
        Unknown equation names, a set that is not over-determined, or redundancy above one.
    BudgetExceededError
        The plan needs more than ``budget.max_order`` derivatives of an equation.
    """
    budget = _budget(budget)
    ds = differential_structure(model)
    names = list(dict.fromkeys(equations))
    bad = [e for e in names if e not in ds.equations]
    if bad:
        raise StructuralError(f"no equation named {bad[0]!r}", file=model.path, where="equation set",
                              fix=f"use equations of the model: {', '.join(ds.equations)}")
    structure = ds.structure()
    idx = structure.indices(names)
    over_e, over_v = over_determined(adjacency(structure.incidence), idx)
    label = "{" + ", ".join(structure.names(idx)) + "}"
    if not over_e:
        raise StructuralError(f"the equations {label} are not structurally over-determined (no redundancy)",
                              file=model.path, where="equation set",
                              fix="add equations (e.g. more measured outputs) until the set is over-determined")
    phi = len(over_e) - len(over_v)
    if phi != 1:
        raise StructuralError(f"the equations {label} have structural redundancy {phi}, not 1",
                              file=model.path, where="equation set",
                              fix="pass a single MSO set (see `rpinn structure`)")
    try:
        return differentiation_plan(ds, structure.names(over_e), max_order=budget.max_order,
                                    seconds=budget.seconds)
    except RpinnError as exc:
        raise _with_file(exc, model)


def msos_of(model, budget=None, *, failures: list | None = None) -> list[Mso]:
    """Every MSO set of the model, named ``MSO1``, ``MSO2``, … with its plan.

    MSOs are ordered by their equations' positions in the model (lexicographic
    on the sorted positions). ``parameters`` lists the unknown parameters and
    ``faults`` the faults that enter the MSO's equations.

    ``failures``: when a list is given, an MSO whose differentiation plan
    cannot be found (no plan within ``budget.max_order``, or the search ran out
    of time) is left out of the result and ``(name, equations, error)`` is
    appended to ``failures`` instead (the error names the MSO); the other MSOs
    keep their names. Without it (the default) that error is raised.
    """
    budget = _budget(budget)
    ds = differential_structure(model)
    structure = ds.structure()
    try:
        sets = find_msos(structure, seconds=budget.seconds)
    except RpinnError as exc:
        raise _with_file(exc, model)
    out = []
    for i, eqs in enumerate(sets, start=1):
        try:
            plan = differentiation_plan(ds, eqs, max_order=budget.max_order, seconds=budget.seconds)
        except RpinnError as exc:
            exc.where = f"MSO{i} {{{', '.join(eqs)}}}"
            exc.args = (exc.one_line(),)
            if failures is None:
                raise _with_file(exc, model)
            failures.append((f"MSO{i}", tuple(eqs), _with_file(exc, model)))
            continue
        params = {p for e in eqs for p in model.parameters_of(e)}
        faults = {f for e in eqs for f in model.faults_of(e)}
        out.append(Mso(name=f"MSO{i}", equations=tuple(eqs), plan=plan,
                       parameters=tuple(p for p in model.parameters if p in params),
                       faults=tuple(sorted(faults))))
    return out


@dataclass(frozen=True)
class StructureReport:
    """Everything :func:`analyse` finds; :meth:`to_dict` is the ``rpinn structure --format json`` document."""

    system: str
    equations: tuple[str, ...]
    unknowns: tuple[str, ...]
    known_signals: tuple[str, ...]
    dm: DMDecomposition
    redundancy: int
    msos: tuple[Mso, ...]
    faults: FaultAnalysis | None = None
    #: MSOs for which no differentiation plan was found: ``(name, equations, reason)`` each
    unplanned: tuple[tuple[str, tuple[str, ...], str], ...] = ()

    @property
    def fault_signature(self) -> dict[str, list[str]]:
        """fault -> names of the MSOs it enters (empty without faults)."""
        return {f: list(m) for f, m in self.faults.signature.items()} if self.faults else {}

    @property
    def detectable(self) -> tuple[str, ...]:
        return self.faults.detectable if self.faults else ()

    @property
    def isolability(self) -> dict[str, list[str]]:
        """Single-fault isolability: detectable fault -> the faults it cannot be isolated from."""
        return {f: list(v) for f, v in self.faults.not_isolable.items()} if self.faults else {}

    def to_text(self) -> str:
        """The ``rpinn structure`` text: DM parts, redundancy, MSOs with their orders, fault isolability."""
        report = self
        dm = report.dm
        lines = [f"system: {report.system}",
                 f"equations: {len(report.equations)}   unknowns: {len(report.unknowns)}   "
                 f"known signals: {', '.join(report.known_signals) or '-'}", "",
                 "Dulmage-Mendelsohn decomposition"]
        for label, eqs, vs in (("over-determined ", dm.over_equations, dm.over_variables),
                               ("just-determined ", dm.just_equations, dm.just_variables),
                               ("under-determined", dm.under_equations, dm.under_variables)):
            lines.append(f"  {label}  equations: {', '.join(eqs) or '-'}")
            lines.append(f"  {' ' * len(label)}  unknowns:  {', '.join(vs) or '-'}")
        lines.append("")
        lines.append(f"structural redundancy: {report.redundancy}")
        if not report.msos:
            lines.append("no redundancy: the model has no over-determined part, so no ARR (and no MSO) exists; "
                         "add sensors (outputs) to obtain redundancy")
            if report.faults is not None:
                lines.append(f"undetectable faults: {', '.join(report.faults.undetectable)}")
            return "\n".join(lines) + "\n"
        lines.append(f"MSO sets: {len(report.msos) + len(report.unplanned)}")
        for name, eqs, reason in report.unplanned:
            lines.append(f"  {name}: {{{', '.join(eqs)}}}")
            lines.append(f"    {reason}")
        for m in report.msos:
            diffs = {e: k for e, k in m.plan.equation_orders.items() if k}
            lines.append(f"  {m.name}: {{{', '.join(m.equations)}}}")
            lines.append(f"    orders (highest derivative in the ARR): {_orders_text(m.plan.signal_orders)}")
            lines.append(f"    differentiations: {_orders_text(diffs)}")
            lines.append(f"    parameters: {', '.join(m.parameters) or '-'}   faults: {', '.join(m.faults) or '-'}")
        if report.faults is not None:
            fa = report.faults
            names = [m.name for m in report.msos]
            faults = list(fa.signature)
            width = max(len(f) for f in faults)
            lines += ["", "fault signature (X: the MSO's residual responds to the fault)",
                      " " * (width + 2) + " ".join(f"{n:>5}" for n in names)]
            for f in faults:
                lines.append(f"  {f:<{width}}" + " ".join(f"{'X' if n in fa.signature[f] else '.':>5}" for n in names))
            lines.append("")
            lines.append(f"detectable faults: {', '.join(fa.detectable) or '-'}")
            if fa.undetectable:
                lines.append(f"undetectable faults: {', '.join(fa.undetectable)}")
            lines.append("single-fault isolability:")
            for f in fa.detectable:
                rest = fa.not_isolable[f]
                lines.append(f"  {f}: " + (f"not isolable from {', '.join(rest)}" if rest else "isolable from every other fault"))
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "system": self.system,
            "redundancy": self.redundancy,
            "dm": self.dm.to_dict(),
            "msos": [{
                "name": m.name,
                "equations": list(m.equations),
                "orders": dict(m.plan.signal_orders),
                "differentiations": dict(m.plan.equation_orders),
                "jets": {e: list(k) for e, k in m.plan.jets.items()},
                "unknown_orders": dict(m.plan.unknown_orders),
                "parameters": list(m.parameters),
                "faults": list(m.faults),
            } for m in self.msos],
        }
        if self.unplanned:
            out["unplanned"] = [{"name": n, "equations": list(e), "error": r} for n, e, r in self.unplanned]
        if self.faults is not None:
            out["fault_signature"] = self.fault_signature
            out["detectable"] = list(self.faults.detectable)
            out["undetectable"] = list(self.faults.undetectable)
            out["isolability"] = self.isolability
        return out


def _orders_text(orders: dict[str, int]) -> str:
    return ", ".join(f"{k}:{v}" for k, v in orders.items()) or "-"


def analyse(model, budget=None) -> StructureReport:
    """Structural analysis of ``model``: DM decomposition, redundancy, MSOs with plans, faults.

    A model without redundancy gives a report with ``redundancy == 0`` and no
    MSOs (not an error); :func:`plan_for` and the elimination are what refuse it.
    An MSO without a differentiation plan (none within ``budget.max_order``) is
    listed in ``unplanned`` with the reason, and still counts in the fault
    signature (which depends on its equations only).
    """
    ds = differential_structure(model)
    structure = ds.structure()
    dm = dulmage_mendelsohn(structure)
    failed: list = []
    msos = tuple(msos_of(model, budget, failures=failed)) if dm.over_equations else ()
    unplanned = tuple((n, e, f"{x.what} — {x.fix}" if x.fix else x.what) for n, e, x in failed)
    faults = None
    if model.faults:
        sets = sorted([(m.name, m.equations) for m in msos] + [(n, e) for n, e, _r in unplanned],
                      key=lambda p: int(p[0][3:]))
        faults = fault_analysis(model.faults, sets)
    return StructureReport(system=model.name, equations=ds.equations, unknowns=ds.unknowns,
                           known_signals=tuple(model.known_signals), dm=dm, redundancy=dm.redundancy,
                           msos=msos, faults=faults, unplanned=unplanned)
