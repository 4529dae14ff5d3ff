"""Structural identifiability of the unknown parameters from the ARRs (or io-equations).

``assess(model)`` takes the relations (the whole model's input–output equations by default,
or a bundle's ARRs), builds the map parameters -> normalised coefficients
(:mod:`.coefficient_map`) and decides, per parameter:

- **local** identifiability from the rank of that map's Jacobian at a random rational point
  (exact arithmetic, ``flint.fmpq_mat``): ``p`` is locally identifiable iff removing its
  column lowers the rank by one;
- **global** identifiability, where it can prove it: ``p`` is solved uniquely (a Möbius,
  i.e. linear-fractional, equation) from one coefficient given parameters already proved, or
  the Gröbner basis of the coefficient fibre at a random point contains ``p - p*``;
- the **identifiable combinations**: monomials from scaling symmetries (the null space of the
  Jacobian on log scale, e.g. ``beta/K``) and the simplified normalised coefficients, a
  greedy transcendence basis of the field they generate (``p1 + p3, p1*p3, p2*p4`` for LLW1987).

Answers hold for generic parameter values and generic inputs (see ``docs/identifiability.md``).
"""
from __future__ import annotations

import copy
import json
import math
import random
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import flint
import sympy as sp
from sympy import QQ

from . import arr as A
from .coefficient_map import Coefficient, Ratio, coefficient_polys, normalised, ratio, tdeg

METHOD = ("rank of the Jacobian of the normalised coefficient map at a random rational point (exact, seed {seed}); "
          "global: unique linear-fractional solve from one coefficient, else the Groebner basis of the fibre at "
          "a random point; combinations: scaling symmetries and a transcendence basis of the coefficient field")


class IdentifiabilityBudget(A.BudgetExceededError):
    """The identifiability analysis ran past its time budget."""


@dataclass
class Identifiability:
    """Per-parameter verdicts and identifiable combinations (``to_dict`` is the bundle's section)."""

    parameters: dict[str, dict[str, Any]]
    combinations: list[dict[str, Any]] = field(default_factory=list)
    method: str = ""
    source: str = "arrs"

    def status(self, name: str) -> str:
        return self.parameters[name]["status"]

    def to_dict(self) -> dict[str, Any]:
        return {"parameters": {k: dict(v) for k, v in self.parameters.items()},
                "combinations": [dict(c) for c in self.combinations], "method": self.method, "source": self.source}


# -- arithmetic ---------------------------------------------------------------
def _grad(r: Ratio, gens, point) -> list:
    n, d = r.num(*point), r.den(*point)
    out = []
    for g in gens:
        dn, dd = r.num.diff(g), r.den.diff(g)
        out.append((dn(*point) * d - n * dd(*point)) / (d * d) if (dn or dd) else QQ(0))
    return out


def _rank(rows: list[list], cols: list[int]) -> int:
    if not rows or not cols:
        return 0
    return flint.fmpq_mat(len(rows), len(cols), [r[c] for r in rows for c in cols]).rank()


def _random_point(rng: random.Random, ratios: list[Ratio], n: int):
    for _ in range(100):
        pt = [QQ(rng.randint(1, 10 ** 6), rng.randint(1, 10 ** 3)) for _ in range(n)]
        if all(r.den(*pt) != 0 for r in ratios):
            return pt
    raise A.EliminationError("no random point avoids the coefficients' poles", where="identifiability",
                             fix="this is a bug in rpinn; please report it")


def _split_linear(p, i: int):
    """``p = a*g_i + b`` (None when p has degree > 1 in g_i)."""
    ring = p.ring
    a, b = {}, {}
    for m, c in p.terms():
        if m[i] > 1:
            return None
        (a if m[i] == 1 else b)[m[:i] + (0,) + m[i + 1:]] = c
    return ring.from_dict(a) if a else ring(0), ring.from_dict(b) if b else ring(0)


def _solvable(r: Ratio, i: int) -> bool:
    """``r = (a g + b)/(c g + d)`` with ``a d - b c != 0``: ``g`` is a rational function of ``r``."""
    sn, sd = _split_linear(r.num, i), _split_linear(r.den, i)
    return sn is not None and sd is not None and bool(sn[0] * sd[1] - sn[1] * sd[0])


# -- nodes and text -------------------------------------------------------------
def _node(p, names: list[str]) -> A.Node:
    terms = []
    for m, c in sorted(p.terms(), reverse=True):
        f = [A.pow_(A.par(names[k]), e) for k, e in enumerate(m) if e]
        if c != 1 or not f:
            f.insert(0, A.num(f"{int(c.numerator)}/{int(c.denominator)}" if c.denominator != 1 else int(c.numerator)))
        terms.append(A.mul(*f))
    return A.add(*terms) if terms else A.num(0)


def _combination(r: Ratio, names: list[str], gens) -> dict[str, Any]:
    return {"text": sp.sstr(r.expr()), "parameters": sorted(names[i] for i in r.variables(gens)),
            "numerator": _node(r.num, names), "denominator": _node(r.den, names)}


# -- the pieces -----------------------------------------------------------------
def _relations(model, bundle, whole_model: bool):
    if bundle is not None:
        return bundle, ("whole-model" if bundle.arrs and all(a.mso is None for a in bundle.arrs) else "arrs")
    from .derive import derive
    if whole_model:
        try:
            return derive(model, whole_model=True), "whole-model"
        except A.RpinnError:
            pass
    return derive(model), "arrs"


def _simplify(r: Ratio, base: list, gens, glob: set[int]) -> Ratio | None:
    """A simpler generator of the same field extension over the proved-global parameters."""
    num, den = r.num, r.den
    if den.is_ground:
        num = num - num.ring(dict(num.terms()).get((0,) * len(gens), 0))
        for _ in range(50):  # reduce by the selected generators and their pairwise products
            best = None
            for h in base:
                for m, c in h.terms():
                    fc = dict(num.terms()).get(m)
                    if fc:
                        cand = num - h * (fc / c)
                        if len(cand.terms()) < len(num.terms()) and not cand.is_ground:
                            best = cand if best is None or len(cand.terms()) < len(best.terms()) else best
            if best is None:
                break
            num = best - best.ring(dict(best.terms()).get((0,) * len(gens), 0))
        if num.is_ground:
            return None
        if len(num.terms()) == 1:  # a monomial: drop the proved-global factors
            (m, _c), = num.terms()
            m = tuple(0 if i in glob else e for i, e in enumerate(m))
            if not any(m):
                return None
            num = num.ring({m: 1})
        if num.LC < 0 or len(num.terms()) > 1:
            num = num.quo_ground(num.LC)
        return Ratio(num, den.ring(1))
    if len(num.terms()) == 1 and len(den.terms()) == 1:
        e = [a - b for a, b in zip(num.monoms()[0], den.monoms()[0])]
        e = _orient([0 if i in glob else x for i, x in enumerate(e)])
        return _monomial_ratio(num.ring, e) if any(e) else None
    return ratio(num.quo_ground(num.LC), den)


def _symmetries(rows_at, names, gens, points) -> list[tuple[int, ...]]:
    """Integer exponent vectors ``e`` of the monomial invariants of the scaling symmetries (if any)."""
    spaces = []
    for rows, pt in zip(rows_at, points):
        M = sp.Matrix([[sp.Rational(int(r[j].numerator), int(r[j].denominator)) * sp.Rational(
            int(pt[j].numerator), int(pt[j].denominator)) for j in range(len(gens))] for r in rows])
        M = M.rref()[0]
        M = M[:M.rank(), :] if M.rank() else sp.zeros(1, len(gens))
        spaces.append(sp.Matrix.hstack(*M.nullspace()).T if M.nullspace() else None)
    if spaces[0] is None or any(s is None or s.rref()[0] != spaces[0].rref()[0] for s in spaces):
        return []
    inv = spaces[0].nullspace()
    out = []
    for v in inv:
        den = math.lcm(*[int(sp.Rational(x).q) for x in v])
        e = [int(x * den) for x in v]
        g = math.gcd(*e) or 1
        e = [x // g for x in e]
        out.append(tuple(_orient(e)))
    return out


class _Fibre:
    """The Gröbner basis of the coefficient fibre through a random point (saturated by the poles)."""

    def __init__(self, coeffs: list[Coefficient], names: list[str], point, deadline: float):
        self.syms = [sp.Symbol(n) for n in names]
        self.point = {s: sp.Rational(int(v.numerator), int(v.denominator)) for s, v in zip(self.syms, point)}
        self.coeffs, self.deadline, self._G, self.tried = coeffs, deadline, None, False

    def basis(self):
        if self.tried:
            return self._G
        self.tried = True
        if len(self.coeffs) > 40 or len(self.syms) > 8 or time.monotonic() > self.deadline:
            return None
        t = sp.Symbol("_t_sat")
        eqs, dens = [], sp.Integer(1)
        for c in self.coeffs:
            num, den = c.value.num.as_expr(*self.syms), c.value.den.as_expr(*self.syms)
            v = num.subs(self.point) / den.subs(self.point)
            eqs.append(sp.expand(num - v * den))
            if not c.value.den.is_ground:
                dens *= den
        gs = list(self.syms) + ([t] if dens != 1 else [])
        if dens != 1:
            eqs.append(sp.expand(1 - t * dens))
        self._G = sp.groebner(eqs, *gs, order="grevlex", domain=QQ)
        return self._G

    def pins(self, expr: sp.Expr) -> bool | None:
        """True when ``expr`` takes one value on the fibre (a global function); None: not decided."""
        G = self.basis()
        if G is None:
            return None
        num, den = sp.fraction(sp.together(expr))
        target = sp.expand(num - (num.subs(self.point) / den.subs(self.point)) * den)
        return any(G.contains(sp.expand(target ** k)) for k in (1, 2, 3))


def _orient(e: list[int]) -> list[int]:
    """Sign of a monomial exponent vector: more positive than negative, ties: first nonzero positive."""
    nz = [x for x in e if x]
    if nz and (sum(e) < 0 or (sum(e) == 0 and nz[0] < 0)):
        return [-x for x in e]
    return e


def _monomial_ratio(ring, e) -> Ratio:
    return Ratio(ring({tuple(max(x, 0) for x in e): 1}), ring({tuple(max(-x, 0) for x in e): 1}))


# -- entry point ----------------------------------------------------------------
def assess(model, bundle: A.ArrBundle | None = None, *, whole_model: bool = True, seed: int = 0,
           budget_seconds: float = 30.0) -> Identifiability:
    """Structural identifiability of ``model``'s parameters from its relations.

    Relations: ``bundle``'s ARRs when given, else ``derive(model, whole_model=whole_model)``
    (falling back to the MSO ARRs if the whole model cannot be eliminated). Deterministic for
    a given ``seed``. Raises :class:`IdentifiabilityBudget` past ``budget_seconds``.
    """
    if not hasattr(model, "parameters") or isinstance(model, (str, Path)):
        from rpinn.systems import load
        model = load(model)
    start = time.monotonic()
    deadline = start + budget_seconds
    bundle, source = _relations(model, bundle, whole_model)
    names = list(model.parameters)
    method = METHOD.format(seed=seed)
    if not names:
        return Identifiability({}, [], method, source)
    ring, *gens = sp.ring([sp.Symbol(n) for n in names], QQ)
    in_arrs = {n: [a.name for a in bundle.arrs if n in a.parameters] for n in names}
    coeffs: list[Coefficient] = []
    seen = set()
    for a in bundle.arrs:
        _pivot, cs = normalised(a.name, coefficient_polys(a.expr, ring, names, bundle.constants), gens)
        for c in cs:
            if c.value.key() not in seen:
                seen.add(c.value.key())
                coeffs.append(c)
        if time.monotonic() > deadline:
            raise IdentifiabilityBudget(f"identifiability exceeded {budget_seconds:g} s",
                                        where="identifiability", fix="raise budget_seconds")
    rng = random.Random(seed)
    ratios = [c.value for c in coeffs]
    points = [_random_point(rng, ratios, len(gens)) for _ in range(2)]
    rows_at = [[_grad(r, gens, pt) for r in ratios] for pt in points]
    allc = list(range(len(gens)))
    ranks = [_rank(rows, allc) for rows in rows_at]
    k = 0 if ranks[0] >= ranks[1] else 1
    rows, point, rank = rows_at[k], points[k], ranks[k]
    local = {i: bool(in_arrs[names[i]]) and rank == _rank(rows, [j for j in allc if j != i]) + 1 for i in allc}
    # global: unique linear-fractional solves, iterated over the proved parameters
    proved: dict[int, str] = {}
    changed = True
    while changed:
        changed = False
        for c in coeffs:
            vs = set(c.value.variables(gens))
            free = [i for i in vs if i not in proved]
            if len(free) == 1 and local[free[0]] and _solvable(c.value, free[0]):
                i = free[0]
                given = sorted(names[j] for j in vs if j != i)
                proved[i] = (f"coefficient of {c.monomial} in {c.relation}" +
                             (f", solved given {', '.join(given)}" if given else " is linear in it"))
                changed = True
    params: dict[str, dict[str, Any]] = {}
    fibre = _Fibre(coeffs, names, point, deadline)
    for i, n in enumerate(names):
        if not in_arrs[n]:
            st, how = "non", "appears in no relation"
        elif not local[i]:
            st, how = "non", f"not even locally: the Jacobian rank ({rank}) is the same without its column"
        elif i in proved:
            st, how = "globally", proved[i]
        else:
            try:
                g = fibre.pins(sp.Symbol(n))
            except Exception:  # noqa: BLE001 - the global test is optional
                g = None
            if g:
                st, how = "globally", "Groebner basis of the coefficient fibre at a random point fixes it"
            elif g is False:
                st, how = "locally", ("Jacobian rank drops without its column; not globally: several values on the "
                                      "coefficient fibre (Groebner)")
            else:
                st, how = "locally", "Jacobian rank drops without its column; global not tested"
        params[n] = {"status": st, "proved": how, "in_arrs": in_arrs[n]}
    glob = {i for i, n in enumerate(names) if params[n]["status"] == "globally"}
    # combinations: greedy transcendence basis over the proved-global parameters
    cands: list[Ratio] = []
    for e in _symmetries(rows_at, names, gens, points) if 0 < rank < len(gens) else []:
        e = _orient([0 if i in glob else x for i, x in enumerate(e)])
        if not any(e):
            continue
        m = _monomial_ratio(ring, e)
        try:  # a monomial invariant of the scalings is only local: keep it if it is global
            ok = fibre.pins(m.expr())
        except Exception:  # noqa: BLE001
            ok = None
        if ok:
            cands.append(m)
    cands += [c.value for c in coeffs]
    base_polys = [gens[i] for i in sorted(glob)]
    base_rows = [[QQ(1) if j == i else QQ(0) for j in allc] for i in sorted(glob)]
    chosen: list[Ratio] = []
    order = sorted(cands, key=lambda r: (len(r.variables(gens)), tdeg(r.num) + tdeg(r.den),
                                         len(r.num.terms()) + len(r.den.terms()), r.key()))
    cur = _rank(base_rows, allc)
    for r in order:
        if cur >= rank or time.monotonic() > deadline:
            break
        polys = base_polys + [c.num for c in chosen if c.den.is_ground]
        s = _simplify(r, polys + [a * b for k, a in enumerate(polys) for b in polys[k:]], gens, glob)
        if s is None or s.key() in {c.key() for c in chosen}:
            continue
        g = _grad(s, gens, point)
        new = _rank(base_rows + [g], allc)
        if new > cur:
            chosen.append(s)
            base_rows.append(g)
            cur = new
    combos = [_combination(r, names, gens) for r in chosen
              if any(i not in glob for i in r.variables(gens))]
    return Identifiability(params, combos, method, source)


_CACHE: dict[str, dict[str, Any]] = {}
#: relations of more terms than this (in all) are assessed in a child process killed at the budget
FORK_TERMS = 5000


def attach(model, bundle: A.ArrBundle, *, budget_seconds: float = 5.0) -> dict[str, Any]:
    """The bundle's ``identifiability`` section: ``assess(...).to_dict()`` or ``{"error": ...}``.

    Cached on the relations, constants and parameter names (derive runs often in tests).
    """
    key = json.dumps([list(model.parameters), bundle.constants, [(a.name, a.mso, a.expr) for a in bundle.arrs]],
                     sort_keys=True)
    if key not in _CACHE:
        from .runner import Killed, run_killable

        def job():
            return assess(model, bundle, whole_model=False, budget_seconds=budget_seconds).to_dict()

        terms = sum(len(a.expr["args"]) if a.expr.get("op") == "add" else 1 for a in bundle.arrs)
        try:  # large relations in a child killed at the budget: one long step cannot poll (10 min on SIWR);
            # small ones (milliseconds; the fork costs about 0.1 s) here, under the polled budget
            _CACHE[key] = run_killable(job, budget_seconds + 1.0, where="identifiability") \
                if terms > FORK_TERMS else job()
        except Killed:
            _CACHE[key] = {"error": f"IdentifiabilityBudget: identifiability: identifiability exceeded "
                                    f"{budget_seconds:g} s (stopped) — raise budget_seconds"}
        except Exception as exc:  # noqa: BLE001 - identifiability never fails a derivation
            _CACHE[key] = {"error": f"{type(exc).__name__}: {exc}"}
        if len(_CACHE) > 256:
            _CACHE.pop(next(iter(_CACHE)))
    return copy.deepcopy(_CACHE[key])
