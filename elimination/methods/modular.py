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

The order of the states is chosen once, at the first point: at each step
every state whose step is within 10x of the cheapest by the cost estimate of
:mod:`.derivation` (``Σ_q len(p)^deg_x q · len(q)^deg_x p``) is eliminated on
trial and the one that leaves the fewest terms is kept; later points replay
the same order. On SIWR a good order costs about 45 ms a point (``I, W, R,
S``), a bad one 7 s (``I, S, W, R``: an intermediate of 79 000 terms).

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
        self._terms = [self._split(q) for q in N + [Dp]]
        self.schedule: list[int] | None = None
        self.rng = random.Random(0)

    def _split(self, q):
        """``[(exponents in states and input jets, integer coefficient, exponents in parameters)]``."""
        out = []
        for m, c in zip(q.monoms(), q.coeffs()):
            m = [int(v) for v in m]
            k = self.nx + self.nu + self.nc
            out.append((tuple(m[:k]), int(c), tuple(m[k:])))
        return out

    def relation(self, theta: tuple[int, ...], p: int) -> dict[tuple[int, ...], int]:
        """``{exponents of (y-jets, input jets, constants): coefficient mod p}`` of the io-equation at ``θ0``
        (up to a scalar)."""
        nx, nu, nc, n = self.nx, self.nu, self.nc, self.n
        names = tuple(f"x{i}" for i in range(nx)) + tuple(f"u{j}" for j in range(nu)) + \
            tuple(f"c{j}" for j in range(nc)) + tuple(f"y{k}" for k in range(n + 1))
        ctx = flint.nmod_mpoly_ctx.get(names, modulus=p, ordering="lex")
        pw = [[pow(v, k, p) for k in range(64)] for v in theta]

        def spec(terms, shift=None):
            d = {}
            for m, c, a in terms:
                v = c % p
                for i, k in enumerate(a):
                    if k:
                        v = v * (pw[i][k] if k < 64 else pow(theta[i], k, p)) % p
                key = m + (0,) * (n + 1)
                d[key] = (d.get(key, 0) + v) % p
            return ctx.from_dict({k: v for k, v in d.items() if v})

        Ns = [spec(t) for t in self._terms[:-1]]
        Ds = spec(self._terms[-1])
        gens = ctx.gens()
        eqs = [gens[nx + nu + nc + k] * Ds ** self.e[k] - Ns[k] for k in range(n + 1)]
        pts = [self._point(Ns, Ds, p) for _ in range(2)]
        order = self.schedule
        chosen = []
        alive = list(eqs)
        todo = list(range(nx))
        while todo:
            self.clock.check("the modular elimination")
            if order is None:
                i, alive = self._lookahead(alive, todo, names, pts)
            else:
                i = order[len(chosen)]
                alive = self._step(alive, i, names, pts)
            todo.remove(i)
            chosen.append(i)
        if self.schedule is None:
            self.schedule = chosen
        alive = [q for q in alive if not q.is_zero()]
        if len(alive) != 1:
            raise EliminationError(f"the modular elimination left {len(alive)} relations (expected one)",
                                   where=self.clock.what, fix="use Interpolation(engine='derivation')")
        out = {}
        for m, c in zip(alive[0].monoms(), alive[0].coeffs()):
            m = [int(v) for v in m]
            ym = m[nx + nu + nc:]
            out[tuple(ym) + tuple(m[nx: nx + nu + nc])] = int(c) * pow(self.gl, sum(ym), p) % p
        return out

    def _point(self, Ns, Ds, p):
        """A random point ``(x, u-jets, y-jets)`` of the variety mod p (``D ≠ 0``)."""
        while True:
            xu = [self.rng.randrange(1, p) for _ in range(self.nx + self.nu + self.nc)]
            full = xu + [0] * (self.n + 1)
            d = int(Ds(*full))
            if d:
                break
        dinv = pow(d, -1, p)
        ys = [int(Nk(*full)) * pow(dinv, ek, p) % p for Nk, ek in zip(Ns, self.e)]
        return xu + ys

    def _step(self, alive, i, names, pts):
        """Eliminate state ``i``: resultants with the pivot of lowest degree (then fewest terms), pruned."""
        occ = [q for q in alive if int(q.degrees()[i]) > 0]
        if not occ:
            return alive
        rest = [q for q in alive if int(q.degrees()[i]) == 0]
        piv = min(occ, key=lambda q: (int(q.degrees()[i]), len(q)))
        new = []
        for q in occ:
            if q is not piv:
                self.clock.check("the modular elimination")
                new.append(self._prune(q.resultant(piv, names[i]), pts))
        return rest + new

    @staticmethod
    def _estimate(alive, i) -> int:
        """The cost estimate of :mod:`.derivation` for eliminating state ``i`` next."""
        occ = [q for q in alive if int(q.degrees()[i]) > 0]
        if not occ:
            return 0
        piv = min(occ, key=lambda q: (int(q.degrees()[i]), len(q)))
        dp = int(piv.degrees()[i])
        return sum(len(piv) ** int(q.degrees()[i]) * len(q) ** dp for q in occ if q is not piv)

    def _lookahead(self, alive, todo, names, pts):
        """The next state (first point only): every state whose step's estimate is within 10x of the
        cheapest is eliminated on trial; the one that leaves the fewest terms is kept."""
        est = {i: self._estimate(alive, i) for i in todo}
        low = min(est.values())
        best = None
        for i in sorted(todo, key=lambda i: (est[i], i)):
            if est[i] > 10 * max(low, 1):
                continue
            after = self._step(alive, i, names, pts)
            key = (sum(len(q) for q in after), est[i], i)
            if best is None or key < best[0]:
                best = (key, i, after)
        return best[1], best[2]

    def _prune(self, r, pts):
        """The product of the irreducible factors of ``r`` that vanish at both points (module docstring)."""
        if r.is_zero():
            raise EliminationError("a resultant of the modular elimination vanished identically",
                                   where=self.clock.what, fix="use Interpolation(engine='derivation')")
        _c, facs = r.factor()
        keep = [f for f, _e in facs if not f.is_constant() and all(int(f(*pt)) == 0 for pt in pts)]
        if not keep:
            raise EliminationError("no factor of a resultant vanishes on the model (modular elimination)",
                                   where=self.clock.what, fix="use Interpolation(engine='derivation')")
        out = keep[0]
        for f in keep[1:]:
            out *= f
        return out


class ModularOracle:
    """:class:`LieProjection` as the oracle of :mod:`.interpolation`: vectors mod p over one support (cached).

    The same contract as the interpolation's integer oracle: the support is read at the first
    point, must be the same at the second, and may lose (never gain) a monomial later.
    """

    def __init__(self, problem: EliminationProblem, params: list[str], clock, max_points: int, primes):
        self.engine = LieProjection(problem, params, clock)
        self.params, self.clock, self.max_points, self.primes = list(params), clock, max_points, tuple(primes)
        self.base = list(self.engine.signal_syms)
        self.cache: dict[tuple[tuple[int, ...], int], list[int]] = {}
        self.support: list[tuple[int, ...]] | None = None

    def mod(self, theta: tuple[int, ...], p: int) -> list[int]:
        """The io-equation's coefficient vector at ``theta`` modulo ``p`` (up to a scalar)."""
        from ..budget import budget_exceeded
        key = (tuple(int(v) for v in theta), p)
        if key in self.cache:
            return self.cache[key]
        if len(self.cache) >= self.max_points:
            raise budget_exceeded(f"more than {self.max_points} specialised eliminations needed",
                                  where=self.clock.what, fix="raise Interpolation(max_points=...), or try another "
                                  "--method")
        try:
            self.clock.check("a specialised modular elimination")
            rel = self.engine.relation(key[0], p)
        except BudgetExceededError as exc:
            if self.support is not None:
                raise
            raise BudgetExceededError(f"{exc.what}; not even the relation at one specialised parameter point "
                                      "(modulo a prime) was found: it is out of reach at any parameter values",
                                      file=exc.file, where=exc.where, fix=exc.fix) from None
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
