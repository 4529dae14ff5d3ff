"""Input–output equations of an rpinn Model by DifferentialAlgebra (Boulier's BLAD), as an oracle.

Used only by tests and benchmarks, never by the engine. The ranking is the one
the Ritt method uses: unknowns >> outputs >> inputs >> parameters and constants,
orderly inside each block, parameters and constants as a base-field extension;
``singsol='none'`` keeps only the general component (the default splitting can
run for minutes on small models).

Every name is renamed (``v0``, ``p0``, …) before it reaches DifferentialAlgebra
and back afterwards: DifferentialAlgebra round-trips expressions through text
and sympy, where model names such as ``S``, ``I``, ``N``, ``E``, ``beta`` or
``gamma`` would turn into sympy objects.
"""
from __future__ import annotations

import sympy as sp

from rpinn.elimination.jets import constant, jet, split


def available() -> bool:
    try:
        import DifferentialAlgebra  # noqa: F401
    except ImportError:
        return False
    return True


def io_equations(model, *, equations=None, timeout: int = 0) -> list[sp.Expr]:
    """DifferentialAlgebra's input–output equations (expressions in rpinn jet symbols): those of its first chain.

    ``equations``: names of the equations to use (default: all). ``timeout``
    in seconds (0: none); a timeout raises DifferentialAlgebra's own error.
    """
    chains = io_chains(model, equations=equations, timeout=timeout)
    return chains[0] if chains else []


def io_chains(model, *, equations=None, timeout: int = 0) -> list[list[sp.Expr]]:
    """The input–output equations of every regular chain DifferentialAlgebra returns, in its order.

    With ``singsol='none'`` the first chain is usually the general component,
    but not always (on ``pendulum_friction`` it lies on ``cos = 0``; the second
    one is the general component): callers that need the general component
    check which chain's relations vanish on the model's trajectories.
    """
    import DifferentialAlgebra as DA

    eqs = [model.equation(n) for n in (equations or [e.name for e in model.equations])]
    t = sp.Symbol("t_da")
    present = set()
    free = set()
    for e in eqs:
        for s in e.residual.free_symbols:
            if s.name in model.parameters or s.name in model.constants:
                free.add(s.name)
            else:
                present.add(split(s)[0])
    unknowns = [u for u in model.unknowns if u in present]
    outputs = [y for y in model.outputs if y in present]
    inputs = [u for u in model.inputs if u in present]
    coeffs = [p for p in model.parameters if p in free] + [c for c in model.constants if c in free]
    fun = {n: sp.Function(f"v{i}") for i, n in enumerate(unknowns + outputs + inputs)}
    par = {n: sp.Symbol(f"p{i}") for i, n in enumerate(coeffs)}

    def to_da(expr):
        rep = {}
        for s in expr.free_symbols:
            if s.name in par:
                rep[s] = par[s.name]
            else:
                name, k = split(s)
                f = fun[name](t)
                rep[s] = sp.Derivative(f, (t, k)) if k else f
        return expr.xreplace(rep)

    blocks = [[fun[n] for n in unknowns], [fun[n] for n in outputs], [fun[n] for n in inputs],
              [par[n] for n in coeffs]]
    blocks = [b for b in blocks if b]
    ring = DA.DifferentialRing(derivations=[t], blocks=blocks, parameters=[par[n] for n in coeffs])
    kwargs = {"singsol": "none", "timeout": timeout}
    if coeffs:
        kwargs["basefield"] = DA.BaseFieldExtension(generators=[par[n] for n in coeffs])
    chains = ring.RosenfeldGroebner([to_da(e.residual) for e in eqs], **kwargs)
    back_fun = {f"v{i}": n for i, n in enumerate(unknowns + outputs + inputs)}
    back_par = {f"p{i}": n for i, n in enumerate(coeffs)}
    unknown_set = set(unknowns)

    def io_of(chain):
        out = []
        for rel in chain.equations(solved=False):
            rep = {}
            for d in rel.atoms(sp.Derivative):
                rep[d] = jet(back_fun[d.expr.func.__name__], sum(c for _v, c in d.variable_count))
            rel = rel.xreplace(rep)
            rep = {}
            for f in rel.atoms(sp.core.function.AppliedUndef):
                rep[f] = jet(back_fun[f.func.__name__], 0)
            for s in rel.free_symbols:
                if s.name in back_par:
                    rep[s] = constant(back_par[s.name])
            rel = sp.expand(rel.xreplace(rep))
            names = {split(s)[0] for s in rel.free_symbols if s.name not in model.parameters
                     and s.name not in model.constants}
            if names & unknown_set:
                continue
            out.append(rel)
        return out

    return [io_of(c) for c in chains]
