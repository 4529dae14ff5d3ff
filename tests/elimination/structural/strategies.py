"""Hypothesis strategies and brute-force references shared by the structural tests."""
from __future__ import annotations

from itertools import combinations

from hypothesis import strategies as st

from rpinn.elimination.structural.graph import DifferentialStructure, Structure


@st.composite
def structures(draw, max_equations: int = 8, max_variables: int = 6):
    """Random bipartite structures (equations may have no unknowns, like sensor-only relations)."""
    n = draw(st.integers(1, max_equations))
    m = draw(st.integers(1, max_variables))
    variables = [f"x{j}" for j in range(m)]
    rows = {}
    for i in range(n):
        rows[f"e{i}"] = draw(st.sets(st.sampled_from(variables), max_size=min(3, m)))
    return Structure.from_mapping(rows, variables=variables)


def brute_force_msos(s: Structure) -> list[tuple[str, ...]]:
    """Inclusion-minimal equation sets T with |T| > |var(T)| (Hall's theorem, no matching used)."""
    n = len(s.equations)
    surplus = []
    for r in range(1, n + 1):
        for t in combinations(range(n), r):
            if len(t) > len(s.variables_of(t)):
                surplus.append(frozenset(t))
    minimal = [t for t in surplus if not any(u < t for u in surplus)]
    return sorted(s.names(t) for t in minimal)


@st.composite
def differential_structures(draw, max_equations: int = 5, max_unknowns: int = 3, max_order: int = 1):
    """Random differential structures: per equation and unknown an order range (m, s)."""
    n = draw(st.integers(2, max_equations))
    k = draw(st.integers(1, max_unknowns))
    unknowns = tuple(f"x{j}" for j in range(k))
    eqs = tuple(f"e{i}" for i in range(n))
    uo, ko = {}, {}
    for e in eqs:
        xs = draw(st.sets(st.sampled_from(unknowns), max_size=min(3, k)))
        row = {}
        for x in sorted(xs):
            lo = draw(st.integers(0, max_order))
            hi = draw(st.integers(lo, max_order))
            row[x] = (lo, hi)
        uo[e] = row
        ko[e] = {"y": (0, draw(st.integers(0, max_order)))}
    sticky = {e: frozenset(x for x in uo[e] if draw(st.booleans())) for e in eqs}
    return DifferentialStructure(eqs, unknowns, uo, ko, sticky)


@st.composite
def dae_structures(draw, max_states: int = 3, max_algebraic: int = 1, max_sensors: int = 2):
    """State-space-like structures: one der() equation per state, algebraic links, sensors.

    These give non-trivial differentiation plans (most random structures are algebraic).
    """
    ns = draw(st.integers(1, max_states))
    na = draw(st.integers(0, max_algebraic))
    states = [f"x{j}" for j in range(ns)]
    alg = [f"z{j}" for j in range(na)]
    unknowns = tuple(states + alg)
    uo, ko = {}, {}
    for j, x in enumerate(states):
        others = draw(st.sets(st.sampled_from(list(unknowns)), max_size=2))
        row = {v: (0, 0) for v in others}
        row[x] = (0, 1) if draw(st.booleans()) else (1, 1)
        uo[f"d{j}"] = row
        ko[f"d{j}"] = {"u": (0, 0)} if draw(st.booleans()) else {}
    for j, z in enumerate(alg):
        others = draw(st.sets(st.sampled_from(states), min_size=1, max_size=2))
        uo[f"a{j}"] = {z: (0, 0), **{v: (0, 0) for v in others}}
        ko[f"a{j}"] = {}
    ny = draw(st.integers(1, max_sensors))
    for j in range(ny):
        x = draw(st.sampled_from(list(unknowns)))
        uo[f"y{j}"] = {x: (0, 0)}
        ko[f"y{j}"] = {f"y{j}": (0, 0)}
    nonlinear = draw(st.sets(st.sampled_from(sorted(uo)), max_size=2))
    sticky = {e: frozenset(uo[e]) for e in nonlinear if len(uo[e]) > 1}
    return DifferentialStructure(tuple(uo), unknowns, uo, ko, sticky)
