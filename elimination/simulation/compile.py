"""Model -> one compiled Python/numpy right-hand side (sympy only at compile time).

At every evaluation of the right-hand side the simulator knows the state vector
(each state ``s`` and its derivatives below the highest order ``n_s`` it has in
the model), the inputs and the faults; it must find the algebraic variables and
the highest state derivatives. These are matched to the model's dynamic and
algebraic equations (a maximum bipartite matching, deterministic), the matched
equations are put in causal order (strongly connected components of the
dependency graph, topologically sorted: a block-lower-triangular form), and each
block is solved

* ``explicit``: one equation linear in its one unknown, ``v = -g/m``;
* ``linear``: several equations jointly linear in their unknowns (``numpy.linalg.solve``);
* ``newton``: nonlinear algebraic equations, Newton's method from the previous value.
  At the first sample a scalar polynomial block takes the real root nearest the declared
  initial value, or the only real root; with several real roots and no declared value the
  simulation stops and names them (no root is ever picked silently).

The known constants are folded into the expressions as exact rationals (parameters stay
arguments, so one compilation serves any parameter values). The blocks are printed as
straight-line Python over floats (:mod:`.codegen`) and ``exec``-compiled once
into ``stage`` (one evaluation, for adaptive solvers and initialisation) and
``integrate`` (the whole fixed-step RK4 loop with the right-hand side inlined four
times per step, so the time loop runs no function calls and no sympy).

References
----------
Pantelides, C. C. (1988). The consistent initialization of differential-algebraic
systems. SIAM J. Sci. Stat. Comput. 9(2), 213-231 (matching and block ordering).
Duff, I. S., Reid, J. K. (1978). An implementation of Tarjan's algorithm for the
block triangularization of a matrix. ACM TOMS 4(2), 137-147.

Notes
-----
The matching is the engine's one deterministic maximum matching
(:func:`rpinn.elimination.structural.graph.max_matching`) rather than
``networkx.bipartite.hopcroft_karp_matching``, whose result depends on set iteration order
(and so on ``PYTHONHASHSEED``): a different matching of the same model would change the
rounding of the generated code and break byte-identical output across runs. The tests check
the result with ``networkx.is_perfect_matching``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import networkx as nx
import numpy as np
import sympy as sp

from ..arr import SimulationError
from ..jets import constant, jet, jets_in
from ..structural.graph import max_matching
from .codegen import explicit, integrate_source, linear, newton_n, newton_scalar, p as _p, stage_source


class NumericFailure(Exception):
    """Raised inside compiled code (Newton or a linear solve failed); carries a description."""


@dataclass(frozen=True)
class Block:
    """Equations solved together for their unknowns, in causal order."""

    equations: tuple[str, ...]
    variables: tuple[str, ...]
    method: str


@dataclass
class CompiledSystem:
    """A model compiled for simulation (see the module docstring)."""

    model_name: str
    states: tuple[str, ...]
    orders: dict[str, int]
    ode: tuple[tuple[str, int], ...]
    algebraic: tuple[str, ...]
    inputs: tuple[str, ...]
    faults: tuple[str, ...]
    sensor_faults: dict[str, tuple[str, ...]]
    parameters: tuple[str, ...]
    blocks: tuple[Block, ...]
    source: str
    stage: Callable[..., Any]
    integrate: Callable[..., Any]
    outputs: Callable[..., Any]
    newton_blocks: dict[int, Block] = field(default_factory=dict)

    def ode_label(self, k: int) -> str:
        s, j = self.ode[k]
        return s if j == 0 else (f"der({s})" if j == 1 else f"der({s},{j})")


def _der_label(s: str, k: int) -> str:
    return f"der({s})" if k == 1 else f"der({s},{k})"


def _fingerprint(model) -> tuple:
    return (model.name, model.states, model.algebraic, model.inputs, tuple(model.outputs.items()),
            tuple(sorted(model.constants.items())), tuple(model.parameters),
            tuple((e.name, e.text) for e in model.equations), tuple(sorted(model.faults.items())))


_CACHE: dict[tuple, CompiledSystem] = {}
_CACHE_SIZE = 64


def compile_model(model, driven: tuple[str, ...] = ()) -> CompiledSystem:
    """Compile ``model`` (cached on its content).

    ``driven`` names algebraic variables that are given as signals (like inputs) instead of
    being solved for, e.g. an unknown disturbance that no equation determines.
    """
    key = (_fingerprint(model), tuple(driven))
    if key in _CACHE:
        _CACHE[key] = _CACHE.pop(key)  # most recently used last
    else:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _compile(model, tuple(driven))
    return _CACHE[key]


def equation_matching(eqs: list[str], cands: dict[str, list]) -> dict[str, object]:
    """Deterministic maximum bipartite matching, eq -> variable.

    The engine's one matching (:func:`rpinn.elimination.structural.graph.max_matching`);
    candidates are tried in the given order (explicitly solvable first).
    """
    variables = list(dict.fromkeys(v for e in eqs for v in cands[e]))
    vid = {v: i for i, v in enumerate(variables)}
    m = max_matching([[vid[v] for v in cands[e]] for e in eqs])
    return {eqs[e]: variables[v] for e, v in sorted(m.items())}


def _compile(model, driven: tuple[str, ...] = ()) -> CompiledSystem:
    where = model.path
    states = model.states
    alg = tuple(z for z in model.algebraic if z not in driven)
    signal_names = tuple(model.inputs) + tuple(driven)
    dae = [e for e in model.equations if e.kind != "output"]
    orders = {s: max(jets_in(e.residual, {s}).get(s, 0) for e in dae) for s in states}
    sub: dict[sp.Symbol, sp.Symbol] = {}
    ode: list[tuple[str, int]] = []
    labels: dict[sp.Symbol, str] = {}
    for s in states:
        for j in range(orders[s]):
            sub[jet(s, j)] = sp.Symbol(f"x_{s}_{j}")
            ode.append((s, j))
        sub[jet(s, orders[s])] = d = sp.Symbol(f"d_{s}")
        labels[d] = _der_label(s, orders[s])
    for z in alg:
        sub[jet(z)] = v = sp.Symbol(f"z_{z}")
        labels[v] = z
    for u in signal_names:
        sub[jet(u)] = sp.Symbol(f"u_{u}")
    for c in model.constants:
        sub[constant(c)] = sp.Symbol(f"c_{c}")
    for p in model.parameters:
        sub[constant(p)] = sp.Symbol(f"p_{p}")
    fault_sym = {f: sp.Symbol(f"f_{f}") for f in sorted(model.faults)}
    eq_faults = tuple(f for f in sorted(model.faults) if model.equation(model.faults[f]).kind != "output")
    sensor = {y: tuple(f for f in sorted(model.faults) if model.faults[f] == y) for y in model.outputs}

    exact = model.constant_values()
    unknowns = [sub[jet(s, orders[s])] for s in states] + [sub[jet(z)] for z in alg]
    index = {v: i for i, v in enumerate(unknowns)}
    residual: dict[str, sp.Expr] = {}
    degree: dict[str, dict[sp.Symbol, int]] = {}
    for e in dae:
        r = e.residual
        for f in e.faults:
            r = r - fault_sym[f] * e.denominator
        for s in r.free_symbols:
            if s not in sub and s not in fault_sym.values():
                name = s.name
                raise SimulationError(f"equation {e.name} uses {name}, which the simulator cannot provide",
                                      file=where, where=f"equation {e.name}",
                                      fix="equations may use states and their derivatives, algebraic "
                                          "variables, inputs, constants and parameters")
        r = sp.expand(r.xreplace(exact).xreplace(sub))  # known constants folded in exactly
        residual[e.name] = r
        present = sorted((v for v in r.free_symbols if v in index), key=index.get)
        degree[e.name] = {v: _degree(r, v) for v in present}
        for v, k in degree[e.name].items():
            if v.name.startswith("d_") and (k > 1 or k == NONPOLY):
                raise SimulationError(f"equation {e.name} is not linear in {labels[v]} (degree {k})",
                                      file=where, where=f"equation {e.name}",
                                      fix="the simulator needs every dynamic equation linear in the highest "
                                          "derivatives; rewrite it in the form m*der(x) = f")
    if len(dae) != len(unknowns):
        raise SimulationError(f"the model has {len(dae)} dynamic and algebraic equations for {len(unknowns)} "
                              f"unknowns ({', '.join(labels[v] for v in unknowns)})", file=where,
                              where="equations", fix="a simulatable model has one equation per state derivative "
                              "and per algebraic variable" + (
                                  "; give the algebraic variables that no equation determines (e.g. an unknown "
                                  "disturbance) as signals in simulation.inputs" if len(dae) < len(unknowns) else ""))
    eq_names = [e.name for e in dae]
    match, members_in_order = _causal_order(eq_names, degree, index, labels, unknowns, where)
    blocks, body_init, body_loop, newton_blocks = _solve_blocks(members_in_order, match, residual, degree,
                                                                 labels, where)

    xs = [f"x_{s}_{j}" for s, j in ode]
    derivs = [f"x_{s}_{j + 1}" if j + 1 < orders[s] else f"d_{s}" for s, j in ode]
    zs = [f"z_{z}" for z in alg]
    us = [f"u_{u}" for u in signal_names]
    fs = [f"f_{f}" for f in eq_faults]
    ps = [f"p_{p}" for p in model.parameters]
    src = stage_source(xs, us, fs, ps, zs, derivs, body_init, body_loop)
    src += "\n\n" + integrate_source(xs, us, fs, ps, zs, derivs, body_loop)
    namespace = _namespace(model, newton_blocks)
    exec(compile(src, f"<rpinn simulation of {model.name}>", "exec"), namespace)  # noqa: S102 - generated here
    outputs = _outputs(model, sensor)
    return CompiledSystem(model.name, states, orders, tuple(ode), alg, signal_names, eq_faults, sensor,
                          tuple(model.parameters), tuple(blocks), src, namespace["stage"], namespace["integrate"],
                          outputs, newton_blocks)


NONPOLY = -1  # the degree of a variable inside a function or a fractional power (a non-polynomial model)


def _degree(r: sp.Expr, v: sp.Symbol) -> int:
    """Degree of ``r`` in ``v``, or :data:`NONPOLY` where ``v`` is inside sqrt, exp, ... (Newton)."""
    try:
        return sp.degree(r, v)
    except sp.PolynomialError:
        return NONPOLY


def _causal_order(eq_names, degree, index, labels, unknowns, where):
    """Match equations to unknowns, then order the strongly connected blocks causally.

    Returns the matching (equation -> unknown) and the blocks as lists of equation names.
    """
    cands = {e: sorted(degree[e], key=lambda v: (degree[e][v] != 1, index[v])) for e in eq_names}
    match = equation_matching(eq_names, cands)
    if len(match) < len(eq_names):
        free_e = [e for e in eq_names if e not in match]
        free_v = [labels[v] for v in unknowns if v not in match.values()]
        raise SimulationError(f"the equations are structurally singular: {', '.join(free_v)} cannot be "
                              f"determined, while {', '.join(free_e)} over-determine the others",
                              file=where, where=f"equation {free_e[0]}",
                              fix="each state derivative and algebraic variable needs its own equation "
                                  "(a high-index DAE, e.g. an algebraic constraint between states, is not supported)")
    owner = {v: e for e, v in match.items()}
    g = nx.DiGraph()
    g.add_nodes_from(eq_names)
    for e in eq_names:
        for v in degree[e]:
            if owner[v] != e:
                g.add_edge(owner[v], e)
    cond = nx.condensation(g)
    pos = {e: i for i, e in enumerate(eq_names)}
    order = list(nx.lexicographical_topological_sort(
        cond, key=lambda c: min(pos[e] for e in cond.nodes[c]["members"])))
    return match, [sorted(cond.nodes[c]["members"], key=pos.get) for c in order]


def _solve_blocks(members_in_order, match, residual, degree, labels, where):
    """Classify each block (explicit, linear, newton) and print its code.

    Returns the blocks, the code lines for the first evaluation (root choice at t = 0) and for
    every later evaluation, and the Newton blocks by index.
    """
    blocks: list[Block] = []
    body_loop: list[str] = []
    body_init: list[str] = []
    newton_blocks: dict[int, Block] = {}
    for members in members_in_order:
        vars_ = [match[e] for e in members]
        rs = [residual[e] for e in members]
        bi = len(blocks)
        label_vars = tuple(labels[v] for v in vars_)
        if len(members) == 1:
            v, r = vars_[0], rs[0]
            if degree[members[0]][v] == 1:
                m, g0 = sp.Poly(r, v).all_coeffs()
                blocks.append(Block(tuple(members), label_vars, "explicit"))
                line = explicit(v, m, g0)
                body_loop.append(line)
                body_init.append(line)
                continue
            blk = Block(tuple(members), label_vars, "newton")
            blocks.append(blk)
            newton_blocks[bi] = blk
            newton = newton_scalar(bi, v, r)
            body_loop.extend(newton)
            if degree[members[0]][v] == NONPOLY:  # Newton from the declared initial value
                body_init.append(f"_require({bi}, ({v},))")
                body_init.extend(newton)
                continue
            coeffs = sp.Poly(r, v).all_coeffs()
            body_init.append(f"{v} = _pick({bi}, ({', '.join(_p(k) for k in coeffs)},), {v}, log)")
            body_init.extend(newton)
            continue
        nonpoly = any(degree[e].get(v) == NONPOLY for e in members for v in vars_)
        poly_deg = 2 if nonpoly else max(sp.Poly(r, *vars_).total_degree() for r in rs)
        if poly_deg <= 1:
            blocks.append(Block(tuple(members), label_vars, "linear"))
            lines = linear(bi, vars_, rs)
            body_loop.extend(lines)
            body_init.extend(lines)
            continue
        ders = [labels[v] for v in vars_ if v.name.startswith("d_")]
        if ders:
            raise SimulationError(f"equations {', '.join(members)} couple {', '.join(ders)} nonlinearly with "
                                  f"algebraic variables", file=where, where=f"equation {members[0]}",
                                  fix="the simulator needs the highest derivatives to enter linearly")
        blk = Block(tuple(members), label_vars, "newton")
        blocks.append(blk)
        newton_blocks[bi] = blk
        lines = newton_n(bi, vars_, rs)
        body_loop.extend(lines)
        body_init.append(f"_require({bi}, ({', '.join(map(str, vars_))},))")
        body_init.extend(lines)
    return blocks, body_init, body_loop, newton_blocks


def _namespace(model, newton_blocks: dict[int, Block]) -> dict[str, Any]:
    def nf(bi: int, why: str) -> NumericFailure:
        blk = newton_blocks.get(bi)
        what = (f"Newton's method for {', '.join(blk.variables)} (equations {', '.join(blk.equations)}) failed: "
                f"{why}") if blk else f"solving block {bi} failed: {why}"
        return NumericFailure(what)

    def solve(bi: int, a, b):
        try:
            x = np.linalg.solve(np.asarray(a, dtype=float), -np.asarray(b, dtype=float))
        except np.linalg.LinAlgError:
            raise NumericFailure(f"the linear equations of block {bi} became singular") from None
        return [float(v) for v in x]

    def pick(bi: int, coeffs, guess: float, log) -> float:
        blk = newton_blocks[bi]
        c = np.asarray(coeffs, dtype=float)
        nz = np.flatnonzero(c != 0)
        if not np.all(np.isfinite(c)) or nz.size == 0:
            raise SimulationError(f"equation {blk.equations[0]} has no defined root for {blk.variables[0]} at t = 0",
                                  file=model.path, where=f"equation {blk.equations[0]}",
                                  fix="check the initial values of the states")
        roots = np.roots(c[nz[0]:])
        scale = max(1.0, float(np.max(np.abs(roots)))) if roots.size else 1.0
        real = sorted(float(r.real) for r in roots if abs(r.imag) <= 1e-9 * scale)
        var, eq = blk.variables[0], blk.equations[0]
        if not real:
            raise SimulationError(f"no real solution for {var} at t = 0 (roots "
                                  f"{', '.join(f'{r:.6g}' for r in roots)})", file=model.path, where=f"equation {eq}",
                                  fix="check the initial states and inputs: the model is outside its valid region")
        if guess == guess:  # declared initial value (not NaN)
            chosen = min(real, key=lambda r: (abs(r - guess), r))
            reason = f"nearest to the declared initial value {guess!r}"
        elif len(real) == 1:
            chosen, reason = real[0], "the only real root"
        else:
            raise SimulationError(f"{len(real)} real solutions for {var} at t = 0: "
                                  f"{', '.join(f'{r:.6g}' for r in real)}", file=model.path, where=f"equation {eq}",
                                  fix=f"choose one by declaring simulation.initial.{var} (the simulator follows the "
                                      f"root nearest to it, then the previous value)")
        if log is not None:
            log.append({"variable": var, "equation": eq, "roots": real, "chosen": chosen, "reason": reason})
        return chosen

    def require(bi: int, values) -> None:
        blk = newton_blocks[bi]
        missing = [v for v, x in zip(blk.variables, values) if x != x]
        if missing:
            raise SimulationError(f"equations {', '.join(blk.equations)} are nonlinear in {', '.join(blk.variables)} "
                                  f"jointly and need a starting point", file=model.path,
                                  where=f"equation {blk.equations[0]}",
                                  fix=f"declare simulation.initial values for {', '.join(missing)}")

    return {"_NF": nf, "_NumericFailure": NumericFailure, "_solve": solve, "_pick": pick, "_require": require,
            "math": math, "__builtins__": __builtins__}  # math: sqrt, exp, ... of a non-polynomial model


def _outputs(model, sensor):
    args = ([sp.Symbol(f"x_{s}_0") for s in model.states] + [sp.Symbol(f"z_{z}") for z in model.algebraic]
            + [sp.Symbol(f"u_{u}") for u in model.inputs] + [sp.Symbol(f"c_{c}") for c in model.constants]
            + [sp.Symbol(f"p_{p}") for p in model.parameters])
    zero_order = dict(zip([jet(s) for s in model.states] + [jet(z) for z in model.algebraic]
                          + [jet(u) for u in model.inputs] + [constant(c) for c in model.constants]
                          + [constant(p) for p in model.parameters], args))
    exprs = []
    for y in model.outputs:
        eq = model.equation(y)
        e = sp.sympify(eq.rhs).xreplace(zero_order)
        exprs.append(e)
    fn = sp.lambdify(args, exprs, modules="numpy")
    names = tuple(model.outputs)
    constants = [float(v) for v in model.constants.values()]

    def outputs(states: dict, algebraic: dict, inputs: dict, params: dict, faults: dict) -> dict:
        n = next(iter(states.values())).shape
        vals = fn(*[states[s] for s in model.states], *[algebraic[z] for z in model.algebraic],
                  *[inputs[u] for u in model.inputs], *constants, *[params[p] for p in model.parameters])
        out = {}
        for y, v in zip(names, vals):
            v = np.broadcast_to(np.asarray(v, dtype=float), n).copy()
            for f in sensor[y]:
                if f in faults:
                    v = v + faults[f]
            out[y] = v
        return out

    return outputs
