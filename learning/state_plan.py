"""Consistent initialisation of a state PINN: which equation gives which unknown, in which order.

A state PINN has a network for every unknown of the model, measured or not. Started from
random networks, the unmeasured unknowns are at arbitrary magnitudes, the equation residuals
are dominated by them, and the fit can slide into the trivial branch where the unmeasured
terms shrink together with the parameters that multiply them (on the friction drive the
projected ``alpha`` collapsed towards 0). We start instead from an estimate that satisfies as
many equations as possible exactly, computed from the measured data alone, the way one would
by hand:

* an equation in which one unknown ``v`` is still undetermined, appears **at order 0** and
  **affinely** (degree 1), and every other unknown it involves is already determined, gives
  ``v = -c / a`` pointwise (``c``, ``a``: the equation at ``v = 0`` and the coefficient of ``v``);
* a determined unknown is fitted by its network (a regression on those pointwise values), so
  its time derivatives become available to the next *level*; within a level, unknowns used
  only at order 0 are chained pointwise without a fit.

Level 0 is usually the output equations (``y - x = 0`` gives ``x = y``: the data warm-up);
on the friction drive level 1 then gives ``w1`` from ``e1`` (``i, i', U``), ``Ts`` from ``e3``
(``w2, w2'``), ``Fc`` from ``e5`` and ``TL`` from ``e4``, leaving ``e2`` and ``e6`` (the
redundancy) to determine ``b1`` and ``alpha``. Parameter-free equations are used wherever
they reach (even at a later level); an equation with parameters (solved at the guesses, so
its parameters' least-squares estimate would start at the guess) is used only when nothing
else makes progress, one at a time. Among candidates we prefer output equations, then fewer
unknowns, then the model's order of equations and unknowns (deterministic).
Unknowns that no such chain reaches (one that appears only nonlinearly, e.g. ``y = x^2``,
whose root we never pick silently) stay *undetermined* and are found by a physics fit.

This is the numerical counterpart of matching each unknown to an equation and ordering the
equations causally (Pantelides 1988; Blanke et al., *Diagnosis and Fault-Tolerant Control*,
2016, ch. 5 on matchings in structural analysis), restricted to matchings that can be
evaluated without solving nonlinear equations. Stdlib only.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from rpinn.elimination.arr import Node, fold, names_of, signal_orders


def degree_in(node: Node, name: str) -> int:
    """Total polynomial degree of ``node`` in the unknown ``name`` (all derivative orders together)."""
    return fold(node, num=lambda f: 0, sig=lambda n, d: 0, par=lambda n: 0, const=lambda n: 0,
                add=max, mul=sum, pow=lambda b, n: b * n, var=lambda n, d: 1 if n == name else 0)


@dataclass(frozen=True)
class Step:
    """Unknown ``unknown`` solved pointwise from equation ``equation`` (parameters at their guesses)."""

    unknown: str
    equation: str
    uses_parameters: bool


@dataclass
class InitPlan:
    """Levels of pointwise solves; each level ends with a regression fit of its unknowns."""

    levels: list[list[Step]] = field(default_factory=list)
    undetermined: list[str] = field(default_factory=list)

    @property
    def used_equations(self) -> list[str]:
        return [s.equation for lvl in self.levels for s in lvl]

    def to_dict(self) -> dict:
        return {"levels": [[{"unknown": s.unknown, "equation": s.equation} for s in lvl] for lvl in self.levels],
                "undetermined": list(self.undetermined)}


def plan_initialisation(equations: list[dict], unknowns: list[str]) -> InitPlan:
    """Greedy causal ordering of pointwise-solvable equations.

    Parameters
    ----------
    equations : list of ``{"name", "kind", "expr"}`` (the bundle's model section)
    unknowns : states and algebraic variables, in the model's order

    Returns
    -------
    InitPlan
        ``levels[k]``: the steps solved from the networks fitted at levels ``< k`` (and, at
        order 0, from unknowns solved earlier in the same level); ``undetermined``: the rest.
    """
    order = {u: i for i, u in enumerate(unknowns)}
    info = []
    for i, e in enumerate(equations):
        vars_ = {n: k for n, k in signal_orders(e["expr"], "var").items() if n in order}
        info.append((i, e, vars_, bool(names_of(e["expr"], "par"))))
    fitted: set[str] = set()
    used: set[str] = set()
    plan = InitPlan()
    while True:
        # parameter-free steps first; a step that needs parameters (solved at their guesses) only when
        # no parameter-free step is possible at all, so exact relations are used wherever they reach
        level = _level(info, order, fitted, used, allow_parameters=False) or \
            _level(info, order, fitted, used, allow_parameters=True)
        if not level:
            break
        plan.levels.append(level)
        fitted |= {s.unknown for s in level}
    plan.undetermined = [u for u in unknowns if u not in fitted]
    return plan


def _level(info, order, fitted, used, *, allow_parameters):
    """One level of greedy steps (``used`` is updated in place when the level is kept)."""
    level: list[Step] = []
    pointwise: set[str] = set()
    taken: set[str] = set()
    while True:
        cands = []
        for i, e, vars_, has_par in info:
            if e["name"] in used or e["name"] in taken or (has_par and not allow_parameters):
                continue
            for v in vars_:
                if v in fitted or v in pointwise or vars_[v] != 0 or degree_in(e["expr"], v) != 1:
                    continue
                others = [u for u in vars_ if u != v]
                if all(u in fitted or (u in pointwise and vars_[u] == 0) for u in others):
                    cands.append(((has_par, e.get("kind") != "output", len(vars_), i, order[v]), v, e, has_par))
        if not cands:
            break
        _, v, e, has_par = min(cands, key=lambda c: c[0])
        level.append(Step(v, e["name"], has_par))
        pointwise.add(v)
        taken.add(e["name"])
        if has_par:        # one parameter step at a time: what it gives may open parameter-free steps
            break
    used |= taken
    return level
