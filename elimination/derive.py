"""The single entry point of the elimination engine: ``derive(model) -> ArrBundle``.

>>> from rpinn.systems import load
>>> bundle = derive(load("friction_linear"), mso="MSO5")
>>> [(a.name, a.mso, a.orders) for a in bundle.arrs]
[('ARR5', 'MSO5', {'U': 0, 'y1': 1, 'y2': 1})]
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import sympy as sp

from . import arr as A
from .arr import EliminationError, StructuralError
from .methods import REGISTRY, Budget, EliminationMethod, EliminationProblem
from .methods._system import relation_size
from .model import Model
from .to_ast import model_section, to_node

#: default per-MSO method: the fastest reliable one on the bundled systems. All three
#: agree on every MSO; ``bench/derive_methods.py`` (all MSOs, best of 3, loaded 2-core
#: machine): groebner fastest on friction_linear, three_tank, two_compartment; on the
#: friction drive derivation 0.78 s, groebner 0.85 s, ritt 0.69 s (docs/algorithms.md)
DEFAULT_METHOD = "groebner"
#: default whole-model method, in order of preference (complete io-equations first)
DEFAULT_WHOLE_MODEL = ("ritt", "groebner")


def method_named(method: str | EliminationMethod | None, *, whole_model: bool = False) -> EliminationMethod:
    """An instance of the named (or default) method; a clear error for unknown names."""
    if isinstance(method, EliminationMethod):
        chosen = method
    else:
        if method is None:
            prefs = DEFAULT_WHOLE_MODEL if whole_model else (DEFAULT_METHOD,)
            names = [n for n in prefs if n in REGISTRY]
            if not whole_model:
                names += sorted(REGISTRY)
            if whole_model:
                names += sorted(n for n, c in REGISTRY.items() if c.whole_model)
            if not names:
                raise EliminationError("no elimination method can solve a whole-model problem",
                                       where="--whole-model", fix="install the ritt method (rpinn >= 0.1)")
            method = names[0]
        if method not in REGISTRY:
            raise EliminationError(f"unknown method {method!r}", where="--method",
                                   fix=f"use one of {', '.join(sorted(REGISTRY))}")
        chosen = REGISTRY[method]()
    if whole_model and not type(chosen).whole_model:
        able = sorted(n for n, c in REGISTRY.items() if c.whole_model)
        raise EliminationError(f"method {chosen.name!r} cannot eliminate a whole model (it needs an MSO's plan)",
                               where="--whole-model", fix=f"use --method {' or '.join(able) or 'ritt'}")
    return chosen


def _signals(model: Model) -> list[dict[str, str]]:
    return [{"name": y, "role": "output"} for y in model.outputs] + [{"name": u, "role": "input"} for u in model.inputs]


def _parameters(model: Model) -> list[dict]:
    return [{"name": p.name, "guess": p.guess, "bounds": [p.bounds[0], p.bounds[1]], "true": p.true}
            for p in model.parameters.values()]


def fast_node(expr: sp.Expr, model: Model) -> A.Node:
    """Same AST as :func:`rpinn.elimination.to_ast.to_node` for an expanded polynomial, without ``sympy.Poly``.

    ``to_node`` builds a ``Poly`` (seconds for the 425-term friction ARR);
    this reads the monomials off the expanded expression directly.
    """
    from fractions import Fraction

    from .canonical import ordered_symbols
    from .to_ast import _leaf

    if expr == 0:
        return A.num(0)
    syms = ordered_symbols(expr, model.signals)
    if not syms:
        return to_node(expr, model)
    idx = {s: i for i, s in enumerate(syms)}
    terms: dict[tuple[int, ...], sp.Rational] = {}
    for term in sp.Add.make_args(expr):
        c, rest = term.as_coeff_Mul()
        monom = [0] * len(syms)
        for f in sp.Mul.make_args(rest):
            if f == 1:
                continue
            b, e = f.as_base_exp()
            if b not in idx or not e.is_Integer or e < 1:
                return to_node(expr, model)  # not an expanded polynomial: the general path
            monom[idx[b]] += int(e)
        key = tuple(monom)
        terms[key] = terms.get(key, 0) + sp.Rational(c)
    leaves = [_leaf(s, model) for s in syms]
    out = []
    for monom in sorted(terms, reverse=True):
        c = terms[monom]
        if c == 0:
            continue
        factors = [A.pow_(leaves[i], e) for i, e in enumerate(monom) if e]
        factors.sort(key=lambda n: 0 if ("par" in n or "const" in n or "par" in n.get("args", [{}])[0]
                                          or "const" in n.get("args", [{}])[0]) else 1)
        if c != 1 or not factors:
            factors.insert(0, A.num(Fraction(int(c.p), int(c.q))))
        out.append(A.mul(*factors))
    return A.add(*out) if out else A.num(0)


def _arr(model: Model, name: str, expr: sp.Expr, equations: Sequence[str], faults: Sequence[str],
         mso: str | None) -> A.Arr:
    node = fast_node(expr, model)
    A.validate_expr(node)
    return A.Arr(name=name, equations=list(equations), expr=node, orders=A.signal_orders(node),
                 parameters=A.names_of(node, "par"), faults=sorted(faults), mso=mso)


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

    Notes
    -----
    When a method returns several generators for one MSO, the smallest
    (lowest total signal order, then highest order, then fewest terms) is the
    MSO's ARR.
    """
    if not isinstance(model, Model):
        from rpinn.systems import load
        model = load(model)
    chosen = method_named(method, whole_model=whole_model)
    arrs: list[A.Arr] = []
    if whole_model:
        if mso is not None:
            raise StructuralError("--mso and --whole-model exclude each other", where="derive",
                                  fix="give one of them")
        eqs = tuple(e.name for e in model.equations)
        problem = EliminationProblem(model, "model", eqs, plan=None)
        rels = sorted(chosen.eliminate(problem, budget), key=lambda r: relation_size(r, model))
        faults = sorted(model.faults)
        for k, rel in enumerate(rels, start=1):
            arrs.append(_arr(model, f"ARR{k}", rel, eqs, faults, None))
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
        for m in msos:
            problem = EliminationProblem(model, m.name, tuple(m.equations), m.plan)
            try:
                rels = chosen.eliminate(problem, budget)
            except EliminationError as exc:
                if model.path and not exc.file:
                    exc.with_file(model.path)
                raise
            if not rels:
                raise EliminationError(f"{chosen.name} returned no relation", where=m.name,
                                       fix="try another --method")
            rel = min(rels, key=lambda r: relation_size(r, model))
            arrs.append(_arr(model, "ARR" + m.name[3:] if m.name.startswith("MSO") else f"ARR_{m.name}",
                             rel, m.equations, m.faults, m.name))
    bundle = A.ArrBundle(system=model.name, method=chosen.name, signals=_signals(model),
                         parameters=_parameters(model), constants={k: float(v) for k, v in model.constants.items()},
                         arrs=arrs, model=model_section(model))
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
