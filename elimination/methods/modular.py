"""The modular engine of :mod:`.interpolation`: an io-equation modulo a prime at a parameter point.

For a problem in explicit ODE form with one output (``der(x_i) = f_i(x, u, θ)``
for every state it involves, rational ``f_i``, and one output equation
``y = g(x, u, θ)`` with polynomial ``g``), the output jets are the Lie
derivatives ``y^(k) = N_k / D^(e_k)`` (``D``: the common denominator of the
``f_i``), computed once with symbolic parameters over Z. At a parameter point
``θ0`` and a word-size prime ``p`` the ``n + 1`` equations
``y_k D^(e_k) − N_k = 0`` (``k = 0..n``, ``n`` states) are reduced to
``GF(p)[x, u-jets, y-jets]`` (FLINT's ``nmod_mpoly``) and the ``n`` states are
eliminated by resultants, one state at a time, with the pivot of lowest degree
(then fewest terms) among the equations containing it. After every resultant
only the irreducible factors that vanish at two random points of the model's
variety modulo ``p`` (random states and input jets, output jets by the Lie
derivatives) are kept: a resultant of this kind carries extraneous factors
(the leading coefficients, the denominator ``D``) that do not vanish there;
without this pruning the next resultants are identically zero or huge.

The elimination is planned once (:meth:`LieProjection.analyse`), then replayed at every point:

1. **Order of the states**, at one point modulo a 31-bit prime: at each step every state whose
   step is within 10x of the cheapest by the cost estimate of :mod:`.derivation`
   (``Σ_q len(p)^deg_x q · len(q)^deg_x p``) is eliminated on trial and the one that leaves the
   fewest terms is kept; a trial after the first runs in a forked child stopped at 20x the fastest
   (a state whose resultant explodes). On SIWR a good order costs tens of ms a point (``I, W, R,
   S``), a bad one 7 s (``I, S, W, R``: an intermediate of 79 000 terms).
2. **Prefix over Z**: in that order the states are eliminated with symbolic parameters (the
   factors over Z that vanish at two random points of the variety kept) while every polynomial
   stays within ``PREFIX_TERMS`` and a step's estimate within ``PREFIX_COST``; the next state's
   polynomials are then reduced by primitive pseudo-remainders by its pivot.
3. **Steps at a point**: at the structure point every remaining resultant is factored once and its
   pruning recorded (:class:`_Prune`): where every extraneous factor is free of some variables
   that every wanted factor has, later points divide by a gcd instead of factoring, and then any
   word-size prime will do (:meth:`LieProjection.factor_free`; 62-bit primes).

On SIWR three states go over Z in about a second and a point costs about 16 ms (one resultant of
degrees 3 and 2 in ``S``, a gcd), against 50 ms with every state and every factorisation at each
point.

This is the single-output projection of Dong, Goodbrake, Harrington and
Pogudin (the io-equation is the relation among ``y, …, y^(n)`` expressed by
Lie derivatives); here it is evaluated at specialised parameters only, and
:mod:`.interpolation` recovers the symbolic coefficients. The relation is
returned as a coefficient vector over its support of monomials in the signal
jets, defined up to a scalar (the interpolation normalises it).

References
----------
.. [1] R. Dong, C. Goodbrake, H. A. Harrington, G. Pogudin, "Differential
   elimination for dynamical models via projections with applications to
   structural identifiability", SIAM J. Appl. Algebra Geom. 7 (2023) 194–235.
.. [2] M. Staroswiecki, G. Comtet-Varga, Automatica 37 (2001) 687–699
   (successive derivation: the same relation, reached by resultants).
"""
from __future__ import annotations

import random
import time
from dataclasses import dataclass

import flint
import sympy as sp

from ..arr import BudgetExceededError, EliminationError
from ..jets import constant, jet, split
from ..ring import Ring
from .base import EliminationProblem

__all__ = ["LieProjection", "explicit_form"]


def explicit_form(problem: EliminationProblem, params: list[str], where: str):
    """``(states, output, f, g, order)`` of an explicit single-output ODE problem, or a clear error.

    ``f[x] = (numerator, denominator)`` sympy polynomials (known constants stay symbols), ``g`` the output's right-hand side, ``order`` the output order to use
    (the plan's, else the number of states).
    """
    model = problem.model
    fail = ("the modular engine needs an explicit ODE with one output: der(x) = f(x, u, θ) for every state "
            "and y = g(x, u, θ) with g polynomial")
    fix = "use Interpolation(engine='derivation') (or another --method)"
    f, outs = {}, []
    for name in problem.equations:
        e = model.equation(name)
        lhs, rhs = e.lhs, sp.together(e.rhs)
        jets = [s for s in rhs.free_symbols if s.name not in model.parameters and s.name not in model.constants]
        if any(split(s)[1] > 0 and split(s)[0] not in model.inputs for s in jets):
            raise EliminationError(f"{fail}; equation {name} has a derivative on its right-hand side",
                                   where=where, fix=fix)
        if e.kind == "dynamic" and lhs.is_Symbol and split(lhs)[1] == 1 and split(lhs)[0] in model.states:
            num, den = sp.fraction(sp.cancel(rhs))
            f[split(lhs)[0]] = (num, den)
        elif e.kind == "output" and lhs.is_Symbol and split(lhs) == (name, 0):
            num, den = sp.fraction(sp.cancel(rhs))
            if den.free_symbols:
                raise EliminationError(f"{fail}; output {name} = {e.rhs} is not polynomial", where=where, fix=fix)
            outs.append((name, num / den))
        else:
            raise EliminationError(f"{fail}; equation {name} ({e.text}) is neither", where=where, fix=fix)
    if len(outs) != 1:
        raise EliminationError(f"{fail}; the problem has {len(outs)} output equations", where=where, fix=fix)
    states = sorted(f)
    for name, (num, den) in list(f.items()) + [(outs[0][0], (outs[0][1], sp.Integer(1)))]:
        for s in (num * den).free_symbols:
            if s.name in model.parameters or s.name in model.constants:
                continue
            sig, _k = split(s)
            if sig not in model.inputs and sig not in f:
                raise EliminationError(f"{fail}; {sig} in equation {name} has no der({sig}) = ... in the problem",
                                       where=where, fix=fix)
    y, g = outs[0]
    order = len(states)
    if problem.plan is not None:
        order = problem.plan.signal_orders.get(y, order)
    if order != len(states):
        raise EliminationError(f"{fail}; the output's order {order} differs from the number of states "
                               f"{len(states)}", where=where, fix=fix)
    return states, y, f, g, order


class LieProjection:
    """The io-equation of an explicit single-output ODE problem at ``(θ0, p)`` (module docstring).

    Parameters
    ----------
    problem : EliminationProblem
    params : list of str
        The parameters specialised at each point (in the order of ``θ0``).
    clock : Clock
        Polled between resultants.
    """

    def __init__(self, problem: EliminationProblem, params: list[str], clock):
        self.clock, self.params = clock, list(params)
        where = clock.what
        states, y, f, g, order = explicit_form(problem, params, where)
        model = problem.model
        self.states, self.output, self.n = states, y, order
        # the common denominator of the f_i and F_i = f_i * D
        D = sp.Integer(1)
        for _num, den in f.values():
            D = sp.lcm(D, den)
        D = sp.expand(D)
        F = {x: sp.expand(sp.cancel(num * D / den)) for x, (num, den) in f.items()}
        inputs_used = sorted({split(s)[0] for e in list(F.values()) + [g, D] for s in sp.sympify(e).free_symbols
                              if s.name not in model.parameters and split(s)[0] in model.inputs})
        # input jets up to the order the Lie derivatives reach
        top_u = {u: max([split(s)[1] for e in list(F.values()) + [g, D] for s in sp.sympify(e).free_symbols
                         if s.name not in model.parameters and split(s)[0] == u]) for u in inputs_used}
        self.ujets = [jet(u, k) for u in inputs_used for k in range(top_u[u] + order + 1)]
        xs = [jet(x) for x in states]
        psyms = [constant(q) for q in params]
        # known constants stay symbols (as in the other engines' relations): variables of the ring
        self.csyms = sorted({s for e in list(F.values()) + [g, D] for s in sp.sympify(e).free_symbols
                             if s.name in model.constants}, key=lambda s: s.name)
        ring = Ring(xs + self.ujets + self.csyms + psyms)
        self.nx, self.nu, self.nc, self.np = len(xs), len(self.ujets), len(self.csyms), len(psyms)

        def integer_scale(exprs):
            return sp.ilcm(1, *[sp.Rational(c).q for e in exprs for c in sp.Poly(e, *ring.symbols).coeffs()])

        # F_i and D scaled together to integer coefficients (F_i / D unchanged); the output by its own
        # integer gl: the elimination then relates Y = gl*y, undone on the coefficients (relation())
        lcd = integer_scale(list(F.values()) + [D])
        Fp = {x: ring.from_sympy(F[x] * lcd) for x in states}
        Dp = ring.from_sympy(D * lcd)
        g = sp.expand(g)
        gl = integer_scale([g])
        gp = ring.from_sympy(g * gl)
        self.gl = int(gl)
        gens = ring.ctx.gens()

        def delta(h):  # D * d/dt on polynomials in states, input jets, parameters
            out = ring.zero()
            degs = h.degrees()
            for i, x in enumerate(states):
                if degs[i]:
                    out += h.derivative(i) * Fp[x]
            for j, s in enumerate(self.ujets):
                if degs[self.nx + j]:
                    u, k = split(s)
                    nxt = self.nx + self.ujets.index(jet(u, k + 1))
                    out += h.derivative(self.nx + j) * gens[nxt] * Dp
            return out

        # y^(k) * gl = N_k / D^e_k
        N, e = [gp], [0]
        dD = delta(Dp)
        for k in range(order):
            h, ek = N[-1], e[-1]
            if ek == 0:
                N.append(delta(h))
                e.append(1)
            else:
                N.append(Dp * delta(h) - ek * h * dD)
                e.append(ek + 2)
        self.N, self.e, self.D, self.ring = N, e, Dp, ring
        self.ysyms = [jet(y, k) for k in range(order + 1)]
        self.signal_syms = self.ysyms + self.ujets + self.csyms
        self._build_full()
        self.plan: _Plan | None = None

    # -- the full ring: states, input jets, constants, parameters, output jets ---------------------------
    def _build_full(self) -> None:
        nx, nu, nc, npar, n = self.nx, self.nu, self.nc, self.np, self.n
        self.names = (tuple(f"x{i}" for i in range(nx)) + tuple(f"u{j}" for j in range(nu))
                      + tuple(f"c{j}" for j in range(nc)) + tuple(f"t{j}" for j in range(npar))
                      + tuple(f"y{k}" for k in range(n + 1)))
        self.zctx = flint.fmpz_mpoly_ctx.get(self.names, "lex")
        pad = (0,) * (n + 1)

        def lift(q):
            return self.zctx.from_dict({tuple(int(v) for v in m) + pad: int(c) for m, c in zip(q.monoms(), q.coeffs())})

        self.Nz = [lift(q) for q in self.N]
        self.Dz = lift(self.D)
        gens = self.zctx.gens()
        self.eqs_z = [gens[nx + nu + nc + npar + k] * self.Dz ** self.e[k] - self.Nz[k] for k in range(n + 1)]
        self.tnames = self.names[nx + nu + nc: nx + nu + nc + npar]
        self._nmod: dict[int, tuple] = {}

    def _nctx(self, p: int):
        if p not in self._nmod:
            self._nmod[p] = (flint.nmod_mpoly_ctx.get(self.names, modulus=p, ordering="lex"), {})
        return self._nmod[p]

    def _to_mod(self, q, p: int):
        ctx, _cache = self._nctx(p)
        return ctx.from_dict({tuple(int(v) for v in m): int(c) % p for m, c in zip(q.monoms(), q.coeffs())})

    def _variety_points(self, theta, p: int, count: int, rng: random.Random):
        """``count`` random points (all variables) of the model's variety mod p at the parameters ``theta``
        (``None``: random parameters too)."""
        nx, nu, nc, npar = self.nx, self.nu, self.nc, self.np
        _ctx, cache = self._nctx(p)
        if "N" not in cache:
            cache["N"] = ([self._to_mod(q, p) for q in self.Nz], self._to_mod(self.Dz, p))
        Ns, Ds = cache["N"]
        out = []
        while len(out) < count:
            th = list(theta) if theta is not None else [rng.randrange(1, p) for _ in range(npar)]
            full = [rng.randrange(1, p) for _ in range(nx + nu + nc)] + [int(v) % p for v in th] + [0] * (self.n + 1)
            d = int(Ds(*full))
            if not d:
                continue
            dinv = pow(d, -1, p)
            for k, (Nk, ek) in enumerate(zip(Ns, self.e)):
                full[nx + nu + nc + npar + k] = int(Nk(*full)) * pow(dinv, ek, p) % p
            out.append(full)
        return out

    def relation(self, theta: tuple[int, ...], p: int) -> dict[tuple[int, ...], int]:
        """``{exponents of (y-jets, input jets, constants): coefficient mod p}`` of the io-equation at ``θ0``
        (up to a scalar)."""
        if self.plan is None:
            self.analyse()
        return self._evaluate(tuple(int(v) for v in theta), p)

    # -- the plan: the order of the states, a prefix over Z, the steps at each point --------------------
    def analyse(self) -> "_Plan":
        """Choose the order of the states (at one point mod a 31-bit prime), eliminate over Z with symbolic
        parameters while the polynomials stay small (the *prefix*), and decide how each later step's
        resultants are cleared of extraneous factors at a point (the *suffix*)."""
        p0 = STRUCTURE_PRIME
        rng = random.Random(1)
        theta0 = tuple(rng.randrange(2, p0) for _ in range(self.np))
        order = self._schedule_at(theta0, p0)
        alive, done = self._prefix(order)
        self.plan_order_left = order[done:]
        steps = self._suffix_plan(alive, order[done:], theta0, p0)
        self.plan = _Plan(order=order, prefix=alive, done=done, steps=steps)
        return self.plan

    def _schedule_at(self, theta, p):
        """The state order of the lookahead (module docstring) at one point mod p."""
        eqs = [self._specialise(self._to_mod(q, p), theta) for q in self.eqs_z]
        pts = self._variety_points(theta, p, 2, random.Random(2))
        alive, todo, chosen = list(eqs), list(range(self.nx)), []
        while todo:
            self.clock.check("the modular elimination (choosing the order of the states)")
            i, alive = self._lookahead(alive, todo, self.names, pts)
            todo.remove(i)
            chosen.append(i)
        return chosen

    def _specialise(self, q, theta):
        return q.subs({t: int(v) for t, v in zip(self.tnames, theta)}) if self.np else q

    def _small(self, p: int):
        """The context of the steps at a point: the states left, input jets, constants, output jets."""
        _ctx, cache = self._nctx(p)
        if "small" not in cache:
            left = {self.names[i] for i in self.plan_order_left}
            names = tuple(v for v in self.names if v not in self.tnames and (not v.startswith("x") or v in left))
            cache["small"] = (flint.nmod_mpoly_ctx.get(names, modulus=p, ordering="lex"), names)
        return cache["small"]

    def _at(self, q, theta, p):
        """``q`` (mod p, full context) at the parameters ``theta``, in the small context."""
        ctx, _names = self._small(p)
        return self._specialise(q, theta).project_to_context(ctx)

    def _small_points(self, pts, p):
        _ctx, names = self._small(p)
        idx = [self.names.index(v) for v in names]
        return [[pt[j] for j in idx] for pt in pts]

    def _prefix(self, order):
        """Eliminate states in ``order`` over Z (symbolic parameters) while every polynomial has at most
        ``PREFIX_TERMS`` terms and a step's cost estimate stays under ``PREFIX_COST``; then reduce the next
        state's polynomials by pseudo-remainders (primitive parts) within the same limit."""
        rng = random.Random(3)
        pts = self._variety_points(None, CHECK_PRIME, 2, rng)
        alive = list(self.eqs_z)
        done = 0
        for i in order:
            self.clock.check("the modular elimination (symbolic prefix)")
            if self._estimate(alive, i) > PREFIX_COST:
                break
            after = self._step(alive, i, self.names, lambda r: self._prune_z(r, pts),
                               "the modular elimination (symbolic prefix)")
            if after is None:
                break
            alive, done = after, done + 1
        if done < len(order):
            alive = self._reduce_z(alive, order[done], pts)
        return alive, done

    def _vanish_mod(self, f, pts) -> bool:
        fm = self._to_mod(f, CHECK_PRIME)
        return all(int(fm(*pt)) == 0 for pt in pts)

    def _prune_z(self, r, pts):
        """The product of the irreducible factors (over Z) of ``r`` that vanish at both points, or None."""
        if r.is_zero() or len(r) > PREFIX_TERMS:
            return None
        _c, facs = r.factor()
        keep = [f for f, _e in facs if not f.is_constant() and self._vanish_mod(f, pts)]
        return _product(keep) if keep else None

    def _reduce_z(self, alive, i, pts):
        """Replace the polynomials of state ``i`` by primitive pseudo-remainders by the pivot (the lowest degree
        in ``x_i``) as long as they stay within ``PREFIX_TERMS``: the resultants at each point get smaller.
        A content (in the other variables) is divided out only where it does not vanish on the model."""
        alive = list(alive)
        while True:
            occ, _rest, piv = _split(alive, i)
            if len(occ) < 2:
                return alive
            dp = int(alive[piv].degrees()[i])
            target = [k for k in occ if k != piv and int(alive[k].degrees()[i]) >= dp]
            if not target or dp == 0:
                return alive
            changed = False
            for k in target:
                self.clock.check("the modular elimination (pseudo-remainders)")
                red = self._prem(alive[k], alive[piv], i)
                if red is None:
                    continue
                cont = red[0]
                for c in red[1:]:
                    if not c.is_zero():
                        cont = cont.gcd(c)
                if not cont.is_constant() and not self._vanish_mod(cont, pts):
                    red = [c / cont if not c.is_zero() else c for c in red]
                x = self.zctx.gens()[i]
                poly = self.zctx.from_dict({})
                for d, c in enumerate(red):
                    if not c.is_zero():
                        poly += c * x ** d
                poly = poly.primitive()[1]
                if poly.is_zero() or int(poly.degrees()[i]) == 0 or len(poly) > PREFIX_TERMS:
                    continue
                alive[k] = poly
                changed = True
            if not changed:
                return alive

    def _coeffs(self, q, i):
        d: dict[int, dict] = {}
        for m, c in zip(q.monoms(), q.coeffs()):
            m = [int(v) for v in m]
            k, m[i] = m[i], 0
            d.setdefault(k, {})[tuple(m)] = int(c)
        top = max(d)
        return [self.zctx.from_dict(d.get(k, {})) for k in range(top + 1)]

    def _prem(self, q, piv, i):
        """The coefficients (in ``x_i``) of the pseudo-remainder of ``q`` by ``piv``, or None when too large."""
        A, B = self._coeffs(piv, i), self._coeffs(q, i)
        la = A[-1]
        while len(B) >= len(A):
            lb, sh = B[-1], len(B) - len(A)
            nb = [c * la for c in B]
            for j, c in enumerate(A):
                nb[j + sh] -= lb * c
            nb.pop()
            while nb and nb[-1].is_zero():
                nb.pop()
            if sum(len(c) for c in nb) > PREM_TERMS:
                return None
            B = nb
            if not B:
                return None
        return B

    def _suffix_plan(self, alive, order, theta, p):
        """At one point mod p: the pivot of each remaining step, and for each resultant how to drop its
        extraneous factors at later points (``_Prune``)."""
        cur = [self._at(self._to_mod(q, p), theta, p) for q in alive]
        pts = self._small_points(self._variety_points(theta, p, 2, random.Random(4)), p)
        _sctx, snames = self._small(p)
        steps = []
        for i in order:
            self.clock.check("the modular elimination (planning the steps)")
            j = snames.index(self.names[i])
            occ, rest, piv = _split(cur, j)
            prunes, new = [], []
            for k in occ:
                if k == piv:
                    continue
                kept, dropped = self._factors(cur[k].resultant(cur[piv], self.names[i]), pts)
                prunes.append(_Prune.of(kept, dropped, snames))
                new.append(_product(kept))
            steps.append((i, piv, tuple(occ), prunes))
            cur = [cur[k] for k in rest] + new
        if len([q for q in cur if not q.is_zero()]) != 1:
            raise EliminationError(f"the modular elimination left {len(cur)} relations (expected one)",
                                   where=self.clock.what, fix="use Interpolation(engine='derivation')")
        return steps

    def factor_free(self) -> bool:
        """True when no step at a point factorises (any word-size prime will do, not only 31-bit ones)."""
        if self.plan is None:
            self.analyse()
        return all(pr.mode != "factor" for _i, _piv, _occ, prunes in self.plan.steps for pr in prunes)

    def _evaluate(self, theta, p):
        nu, nc = self.nu, self.nc
        _ctx, cache = self._nctx(p)
        if "prefix" not in cache:
            cache["prefix"] = [self._to_mod(q, p) for q in self.plan.prefix]
        cur = [self._at(q, theta, p) for q in cache["prefix"]]
        _sctx, snames = self._small(p)
        rng = random.Random(hash((theta, p)) & 0xFFFFFFFF)
        pts = None
        for i, piv, occ, prunes in self.plan.steps:
            self.clock.check("the modular elimination")
            j = snames.index(self.names[i])
            have, rest, _piv = _split(cur, j)
            if tuple(have) != occ:
                raise EliminationError("a parameter point changed the structure of the modular elimination "
                                       "(a degree dropped)", where=self.clock.what,
                                       fix="try another seed, or Interpolation(engine='derivation')")
            new = []
            for k, pr in zip([k for k in occ if k != piv], prunes):
                r = cur[k].resultant(cur[piv], self.names[i])
                if pr.mode == "factor" and pts is None:
                    pts = self._small_points(self._variety_points(theta, p, 2, rng), p)
                new.append(pr.apply(r, p, rng, pts, self))
            cur = [cur[k] for k in rest] + new
        alive = [q for q in cur if not q.is_zero()]
        if len(alive) != 1:
            raise EliminationError(f"the modular elimination left {len(alive)} relations (expected one)",
                                   where=self.clock.what, fix="use Interpolation(engine='derivation')")
        out = {}
        nl = len(self.plan_order_left)
        for m, c in zip(alive[0].monoms(), alive[0].coeffs()):
            m = [int(v) for v in m]
            ym = m[nl + nu + nc:]
            out[tuple(ym) + tuple(m[nl: nl + nu + nc])] = int(c) * pow(self.gl, sum(ym), p) % p
        return out

    def _step(self, alive, i, names, prune, stage: str = "the modular elimination"):
        """Eliminate state ``i``: resultants with the pivot of lowest degree (then fewest terms), each
        cleared by ``prune`` (None from it: the step fails, None)."""
        occ, rest, piv = _split(alive, i)
        if not occ:
            return alive
        new = []
        for k in occ:
            if k != piv:
                self.clock.check(stage)
                r = prune(alive[k].resultant(alive[piv], names[i]))
                if r is None:
                    return None
                new.append(r)
        return [alive[k] for k in rest] + new

    @staticmethod
    def _estimate(alive, i) -> int:
        """The cost estimate of :mod:`.derivation` for eliminating state ``i`` next."""
        occ, _rest, k0 = _split(alive, i)
        if not occ:
            return 0
        piv = alive[k0]
        dp = int(piv.degrees()[i])
        return sum(len(piv) ** int(alive[k].degrees()[i]) * len(alive[k]) ** dp for k in occ if k != k0)

    def _lookahead(self, alive, todo, names, pts):
        """The next state (first point only): every state whose step's estimate is within 10x of the
        cheapest is eliminated on trial; the one that leaves the fewest terms is kept."""
        est = {i: self._estimate(alive, i) for i in todo}
        low = min(est.values())
        best, fastest = None, None
        for i in sorted(todo, key=lambda i: (est[i], i)):
            if est[i] > 10 * max(low, 1):
                continue
            # the first (cheapest) trial may use the whole budget; a later one is stopped when it takes
            # TRIAL_FACTOR times the fastest so far (a state whose resultant explodes: HIV MSO2, v before x)
            cap = None if fastest is None else max(TRIAL_FLOOR, TRIAL_FACTOR * fastest)
            t0 = time.perf_counter()
            after = self._trial(alive, i, names, pts, cap)
            if after is None:
                continue
            took = time.perf_counter() - t0
            fastest = took if fastest is None else min(fastest, took)
            key = (sum(len(q) for q in after), est[i], i)
            if best is None or key < best[0]:
                best = (key, i, after)
        return best[1], best[2]

    def _trial(self, alive, i, names, pts, cap):
        """:meth:`_step` on trial, in a child process stopped after ``cap`` seconds (None: in this process,
        under the budget); None when it was stopped."""
        from ..runner import Killed, forking, run_killable
        if cap is None or not forking():
            return self._step(alive, i, names, lambda r: self._prune(r, pts))
        ctx = alive[0].context()

        def job():
            return [[(tuple(int(e) for e in m), int(c)) for m, c in zip(q.monoms(), q.coeffs())]
                    for q in self._step(alive, i, names, lambda r: self._prune(r, pts))]

        try:
            out = run_killable(job, min(cap, max(self.clock.remaining(), 0.0)), where=self.clock.what)
        except Killed:
            self.clock.check("the modular elimination (choosing the order of the states)")
            return None
        return [ctx.from_dict(dict(terms)) for terms in out]

    def _factors(self, r, pts):
        """``(kept, dropped)``: the irreducible factors of ``r`` that vanish at both points, and the others."""
        _c, facs = _nonzero(r, self.clock).factor()
        kept = [f for f, _e in facs if not f.is_constant() and all(int(f(*pt)) == 0 for pt in pts)]
        if not kept:
            raise EliminationError("no factor of a resultant vanishes on the model (modular elimination)",
                                   where=self.clock.what, fix="use Interpolation(engine='derivation')")
        return kept, [f for f, _e in facs if not f.is_constant() and f not in kept]

    def _prune(self, r, pts):
        """The product of the irreducible factors of ``r`` that vanish at both points (module docstring)."""
        return _product(self._factors(r, pts)[0])


def _split(polys, j: int):
    """``(occ, rest, piv)``: the indices of ``polys`` with and without variable ``j``, and the pivot among
    the first (lowest degree in ``j``, then fewest terms; the first such; None when ``occ`` is empty)."""
    occ = [k for k, q in enumerate(polys) if int(q.degrees()[j]) > 0]
    rest = [k for k, q in enumerate(polys) if int(q.degrees()[j]) == 0]
    piv = min(occ, key=lambda k: (int(polys[k].degrees()[j]), len(polys[k]))) if occ else None
    return occ, rest, piv


def _nonzero(r, clock):
    if r.is_zero():
        raise EliminationError("a resultant of the modular elimination vanished identically",
                               where=clock.what, fix="use Interpolation(engine='derivation')")
    return r


def _product(factors):
    out = factors[0]
    for f in factors[1:]:
        out *= f
    return out


#: a trial elimination after the first is stopped after this many times the fastest one (at least the floor, s)
TRIAL_FACTOR, TRIAL_FLOOR = 20.0, 0.5
#: the prime of the structure point (the state order, the plan of the steps): 31 bits, for ``factor``
STRUCTURE_PRIME = 2147483629
#: the prime at which factors over Z are tested for vanishing on the model (random points)
CHECK_PRIME = 4611686018427387847
#: largest polynomial of the symbolic prefix (terms), and largest cost estimate of one of its steps
PREFIX_TERMS = 4000
PREFIX_COST = 2_000_000
#: largest pseudo-remainder before its content is divided out (terms)
PREM_TERMS = 100_000


@dataclass(frozen=True)
class _Plan:
    order: list
    prefix: list
    done: int
    steps: list


@dataclass(frozen=True)
class _Prune:
    """How a resultant at a point is cleared of the factors that do not vanish on the model.

    ``none``: it has none (at the structure point); ``gcd``: every extraneous factor is free of the
    variables ``probe`` and every wanted factor has one of them, so the extraneous part is the gcd of
    the resultant at two random values of ``probe`` (no factorisation: any prime); ``factor``: the
    irreducible factors are tested at two points of the model, as at the structure point.
    """

    mode: str
    probe: tuple = ()

    @staticmethod
    def of(kept, dropped, names) -> "_Prune":
        if not dropped:
            return _Prune("none")

        def used(f):
            return {names[j] for j, d in enumerate(f.degrees()) if int(d) > 0}

        extra = set().union(*(used(f) for f in dropped))
        probe = set().union(*(used(f) for f in kept)) - extra
        if probe and all(used(f) & probe for f in kept):
            return _Prune("gcd", tuple(sorted(probe)))
        return _Prune("factor")

    def apply(self, r, p, rng, pts, engine):
        _nonzero(r, engine.clock)
        if self.mode == "none":
            return r
        if self.mode == "gcd":
            a = r.subs({v: rng.randrange(1, p) for v in self.probe})
            b = r.subs({v: rng.randrange(1, p) for v in self.probe})
            g = a.gcd(b)
            return r if g.is_constant() else r / g
        return engine._prune(r, pts)


def _out_of_reach(exc: BudgetExceededError) -> BudgetExceededError:
    return BudgetExceededError(f"{exc.what}; not even the relation at one specialised parameter point "
                               "(modulo a prime) was found: it is out of reach at any parameter values",
                               file=exc.file, where=exc.where, fix=exc.fix)


class ModularOracle:
    """:class:`LieProjection` as the oracle of :mod:`.interpolation`: vectors mod p over one support (cached).

    The same contract as the interpolation's integer oracle: the support is read at the first
    point, must be the same at the second, and may lose (never gain) a monomial later.
    """

    def __init__(self, problem: EliminationProblem, params: list[str], clock, max_points: int, primes=None,
                 workers: int = 1):
        self.engine = LieProjection(problem, params, clock)
        try:
            self.engine.analyse()
        except BudgetExceededError as exc:
            raise _out_of_reach(exc) from None
        if primes is None:
            from .interpolation import MODULAR_PRIMES, PRIMES
            primes = PRIMES if self.engine.factor_free() else MODULAR_PRIMES
        self.params, self.clock, self.max_points, self.primes = list(params), clock, max_points, tuple(primes)
        self.workers = max(1, int(workers))
        self.base = list(self.engine.signal_syms)
        self.cache: dict[tuple[tuple[int, ...], int], list[int]] = {}
        self.support: list[tuple[int, ...]] | None = None

    def _room(self, extra: int = 1) -> None:
        from ..budget import budget_exceeded
        if len(self.cache) + extra > self.max_points:
            raise budget_exceeded(f"more than {self.max_points} specialised eliminations needed",
                                  where=self.clock.what, fix="raise Interpolation(max_points=...), or try another "
                                  "--method")

    def mod(self, theta: tuple[int, ...], p: int) -> list[int]:
        """The io-equation's coefficient vector at ``theta`` modulo ``p`` (up to a scalar)."""
        key = (tuple(int(v) for v in theta), p)
        if key in self.cache:
            return self.cache[key]
        self._room()
        try:
            self.clock.check("a specialised modular elimination")
            rel = self.engine.relation(key[0], p)
        except BudgetExceededError as exc:
            if self.support is not None:
                raise
            raise _out_of_reach(exc) from None
        return self._store(key, rel)

    def prefetch(self, thetas, p: int) -> None:
        """Compute the vectors at ``thetas`` (mod p) not cached yet, split over ``workers`` forked processes."""
        from ..runner import Killed, run_parallel
        keys = []
        for theta in thetas:
            key = (tuple(int(v) for v in theta), p)
            if key not in self.cache and key not in keys:
                keys.append(key)
        if self.workers < 2 or len(keys) < 2 * self.workers or self.support is None:
            return  # computed one at a time by mod()
        self._room(len(keys))
        self.clock.check("a specialised modular elimination")
        engine = self.engine
        chunks = [keys[k::self.workers] for k in range(self.workers)]

        def job(chunk):
            return lambda: [engine.relation(key[0], key[1]) for key in chunk]

        try:
            results = run_parallel([job(c) for c in chunks if c], self.clock.remaining(), where=self.clock.what)
        except Killed:
            raise self.clock.exceeded("the specialised modular eliminations (parallel)") from None
        for chunk, rels in zip([c for c in chunks if c], results):
            for key, rel in zip(chunk, rels):
                self._store(key, rel)

    def _store(self, key, rel) -> list[int]:
        if self.support is None:
            self.support = sorted(rel, reverse=True)
        extra = set(rel) - set(self.support)
        if extra or (len(self.cache) == 1 and len(rel) != len(self.support)):
            point = ", ".join(f"{q}={v}" for q, v in zip(self.params, key[0]))
            raise EliminationError(
                f"the relation's support is not the same at every parameter point: at {point} it has {len(rel)} "
                f"monomials against {len(self.support)}" + (f", {len(extra)} new" if extra else ""),
                where=self.clock.what, fix="a parameter point hit a special case; try another seed or --method")
        vec = [rel.get(m, 0) for m in self.support]
        self.cache[key] = vec
        return vec

    def __call__(self, theta: tuple[int, ...]) -> list[int]:
        return self.mod(theta, self.primes[0])

    def fresh(self, theta: tuple[int, ...]) -> tuple[list[int], int]:
        """The vector for the check at a fresh point, modulo the last prime (not one the interpolation used)."""
        return self.mod(theta, self.primes[-1]), self.primes[-1]
