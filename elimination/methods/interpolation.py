"""Specialise – eliminate – interpolate: relations with symbolic parameters from numeric ones.

With symbolic parameters the coefficients of an eliminant swell (SIWR, Pharm:
no method finishes in 60 s), while the *same* elimination with the parameters
replaced by integers is cheap. This method runs an existing method (the
``engine``: ``derivation`` by default) on the model specialised at integer
parameter points and recovers the coefficients, as polynomials in the
parameters, by interpolation.

Algorithm
---------
Write the relation as ``R = Σ_m c_m(θ) m`` over the monomials ``m`` of the
signal jets (its *support*). It is unique up to a factor in ``Q(θ)``; the
engine returns, at an integer point ``θ0``, ``λ(θ0) R(θ0)`` for some unknown
``λ(θ0)``.

1. **Support.** The support ``S`` is read from the engine's relation at one
   random point and must be the same at a second one; at a later point a
   monomial may be missing (its coefficient, a polynomial in ``θ``, vanishes
   there), but a new one stops the method with a clear error.
2. **Normalisation.** Along each coordinate line (``θ_i = t``, the other
   parameters at a random anchor) the values are normalised by the
   coefficient of one monomial ``m0`` of ``S``; a random linear combination
   ``t^e Σ r_m c_m / c_m0`` is a polynomial in ``t`` (tested by interpolating
   all points but two and predicting those two, more points added until it
   holds) exactly when ``c_m0`` is ``t^e`` times a factor free of ``t``. The
   candidates ``m0`` that pass on the first line go on to the next, and so
   on; the first survivor (in the support's order), with exponents ``e_i``,
   gives the normalisation
   ``g_m(θ) = c_m(θ) / c_m0(θ) · Π θ_i^e_i``: polynomials in ``θ`` when
   ``c_m0`` is a monomial in the parameters (the case of io-equations whose
   leading coefficient is a monomial; otherwise the method says so and stops).
   A problem without parameters has nothing to interpolate: the engine's
   relation is returned as it is (one engine call).
   The degree of the polynomial along line ``i`` is the degree bound ``d_i``.
3. **Sparse interpolation** (Zippel 1979), one variable at a time, modulo
   word-size primes: the polynomial in the first variable is dense
   (``d_1 + 1`` points of its line); when variable ``k`` is added, the
   skeleton of each coefficient (its monomials in the earlier variables
   found so far) is kept, and for each of ``d_k + 1`` values of ``θ_k`` its
   coefficients are solved from random points of the earlier variables (one
   ``t × t`` system per distinct skeleton of ``t`` monomials, every
   coefficient with that skeleton a right-hand side, on FLINT's
   ``nmod_mat``; ``max t`` engine calls per value), then interpolated densely
   in ``θ_k``. A parameter in which every coefficient is a single monomial on
   its line (a scaling such as ``y = k x``) gets no stage: its exponents are
   read from the line. A term is missed only when its coefficient vanishes at the random
   anchor (probability ``≤ deg / range``): the check below catches it.
4. **Integers.** The same (cached) evaluations are reduced modulo several
   62-bit primes; the coefficients are combined by the Chinese remainder
   theorem and recovered as rationals by rational reconstruction (Wang 1981),
   then cleared to a primitive integer polynomial.
5. **Exact check** (a probabilistic algorithm never returns an unchecked
   relation): the interpolated polynomial, evaluated at a fresh parameter
   point, must be proportional (exactly, over Q) to the engine's relation
   there, and it must vanish exactly at sampled trajectory points of the
   symbolic model (evaluated from the coefficient table in integer
   arithmetic, ``_vanishes_exactly``; :func:`rpinn.elimination.check.vanishes`
   where a sample is not rational). The canonical form is computed on FLINT. On failure more
   primes are used; if that does not help the method fails with a message
   saying which check failed.

Every engine call gets the time left of the problem's budget; the number of
engine calls is bounded by ``max_points`` and the size of the result by the
term budget.

References
----------
.. [1] R. Zippel, "Probabilistic algorithms for sparse polynomials", EUROSAM
   1979, LNCS 72, 216–226 (variable-by-variable sparse interpolation).
.. [2] P. S. Wang, "A p-adic algorithm for univariate partial fractions",
   SYMSAC 1981 (rational reconstruction); J. von zur Gathen, J. Gerhard,
   *Modern Computer Algebra*, ch. 5 (CRT, rational reconstruction).
.. [3] A. Cuyt, W. Lee, "Sparse interpolation of multivariate rational
   functions", Theor. Comput. Sci. 412 (2011) 1445–1456 (the general rational
   case, not implemented: here the normalisation keeps the coefficients
   polynomial).
"""
from __future__ import annotations

import random
from dataclasses import dataclass, replace
from fractions import Fraction
from math import gcd, isqrt, lcm

import flint
import sympy as sp

from ..arr import BudgetExceededError, EliminationError
from ..budget import Budget, Clock, budget_exceeded
from ..jets import constant
from .base import REGISTRY, EliminationMethod, EliminationProblem, register
from .modular_scaling import scalings
from .modular_sparse import ben_or_tiwari

__all__ = ["Interpolation", "InterpolationOptions", "PRIMES", "rational_reconstruction"]


def _primes(count: int, bits: int = 62) -> tuple[int, ...]:
    """The ``count`` largest primes below ``2**bits``, largest first."""
    out, p = [], (1 << bits)
    while len(out) < count:
        p = int(sp.prevprime(p))
        out.append(p)
    return tuple(out)


#: the word-size primes of the modular computations, largest first
PRIMES = _primes(8)


#: the primes of the modular engine (:mod:`.modular`): below 2^31, because python-flint 0.9's
#: ``nmod_mpoly.factor`` fails (OverflowError while sorting the factors) on larger coefficients
MODULAR_PRIMES = _primes(16, bits=31)
#: parameter values are drawn from this range (integers: the engine works over Z)
LOW, HIGH = 2, 1000
#: most points on one coordinate line (degree + normalising exponent + 3)
LINE_POINTS = 80
#: numbers of points above 8 at which a line is tested (each test costs O(points^3); about 15 % apart)
TESTED_AT = frozenset(int(8 * 1.15 ** k) + 1 for k in range(1, 30))


def rational_reconstruction(a: int, m: int) -> Fraction | None:
    """The fraction ``n/d ≡ a (mod m)`` with ``|n|, d < sqrt(m/2)``, or None (half extended Euclid)."""
    bound = isqrt(m // 2)
    r0, r1, s0, s1 = m, a % m, 0, 1
    while r1 > bound:
        q = r0 // r1
        r0, r1, s0, s1 = r1, r0 - q * r1, s1, s0 - q * s1
    if s1 == 0 or abs(s1) > bound or gcd(r1, abs(s1)) != 1:
        return None
    return Fraction(r1, s1)


def _crt(residues: list[int], primes: tuple[int, ...]) -> tuple[int, int]:
    x, m = 0, 1
    for r, p in zip(residues, primes):
        t = ((r - x) * pow(m, -1, p)) % p
        x, m = x + m * t, m * p
    return x, m


def _vandermonde_inverse(nodes: list[int], p: int) -> flint.nmod_mat:
    n = len(nodes)
    V = flint.nmod_mat(n, n, [pow(t, k, p) for t in nodes for k in range(n)], p)
    return V.inv()


def _poly_test(ts: list[int], hs: list[int], p: int) -> int | None:
    """Degree of the polynomial through all but the last two points when it also fits those two, else None."""
    n = len(ts) - 2
    coef = list(hs[:n])  # Newton divided differences
    for j in range(1, n):
        for i in range(n - 1, j - 1, -1):
            coef[i] = (coef[i] - coef[i - 1]) * pow(ts[i] - ts[i - j], -1, p) % p
    for t in ts[n:]:
        v = 0
        for i in range(n - 1, -1, -1):
            v = (v * (t - ts[i]) + coef[i]) % p
        if v != hs[ts.index(t)] % p:
            return None
    # degree of the Newton form: the highest non-zero divided difference
    deg = max((i for i, c in enumerate(coef) if c), default=0)
    return deg


@dataclass(frozen=True)
class InterpolationOptions:
    """Options of :class:`Interpolation`.

    Parameters
    ----------
    engine : str
        The registered method run at each specialised point (``derivation``,
        ``groebner``, ``ritt``), or ``modular``: :class:`~.modular.LieProjection`, the io-equation of an explicit
        single-output ODE problem modulo 31-bit primes (with Ben-Or–Tiwari interpolation,
        :mod:`.modular_sparse`, instead of Zippel's).
    primes : int
        Primes used at first (more are added when the check fails: up to 8 62-bit primes, two at
        a time, for the integer engines; up to 15 31-bit primes, one at a time, for ``modular``);
        0: 2 for the integer engines, 1 for ``modular``.
    symmetries : bool
        Fix parameters by scaling symmetries (:mod:`.modular_scaling`) and restore their exponents
        from the weights.
    seed : int
        Seed of the random parameter points.
    max_points : int
        Most engine calls (specialised eliminations) per problem.
    workers : int
        Processes that compute the points of the ``modular`` engine in parallel (forked; 0: one per
        CPU core this process may use; 1: in this process).
    """

    engine: str = "derivation"
    seed: int = 0
    max_points: int = 4000
    primes: int = 0
    symmetries: bool = True
    workers: int = 0

    def __post_init__(self):
        if self.engine != MODULAR and (self.engine == "interpolation" or self.engine not in REGISTRY):
            able = sorted([n for n in REGISTRY if n != "interpolation"] + [MODULAR])
            raise ValueError(f"Interpolation.engine must be one of {', '.join(able)}, got {self.engine!r}")
        if self.workers < 0:
            raise ValueError(f"Interpolation.workers must be >= 0, got {self.workers!r}")
        if self.max_points < 4 or not 0 <= self.primes <= len(PRIMES):
            raise ValueError(f"Interpolation needs max_points >= 4 and 0 <= primes <= {len(PRIMES)}, got "
                             f"{self.max_points!r}, {self.primes!r}")


#: the engine name of :class:`~.modular.LieProjection` (not a registered method: it works modulo a prime)
MODULAR = "modular"


class _Oracle:
    """The engine's relation at integer parameter points, as coefficient vectors over one support (cached)."""

    def __init__(self, problem: EliminationProblem, params: list[str], engine: EliminationMethod,
                 budget: Budget, clock: Clock, max_points: int):
        self.problem, self.params, self.engine = problem, params, engine
        self.budget, self.clock, self.max_points = budget, clock, max_points
        self.cache: dict[tuple[int, ...], list[int]] = {}
        self.base: list[sp.Symbol] | None = None
        self.support: list[tuple[int, ...]] | None = None

    def specialised(self, theta: tuple[int, ...]) -> EliminationProblem:
        model = self.problem.model
        vals = {constant(p): sp.Integer(v) for p, v in zip(self.params, theta)}
        eqs = tuple(replace(e, lhs=e.lhs.subs(vals), rhs=e.rhs.subs(vals), residual=sp.expand(e.residual.subs(vals)),
                            denominator=e.denominator.subs(vals)) for e in model.equations)
        spec = replace(model, equations=eqs, parameters={k: v for k, v in model.parameters.items()
                                                         if k not in self.params})
        return replace(self.problem, model=spec)

    def relation(self, theta: tuple[int, ...]) -> sp.Expr:
        self.clock.check("a specialised elimination")
        if len(self.cache) >= self.max_points:
            raise budget_exceeded(f"more than {self.max_points} specialised eliminations needed",
                                  where=self.clock.what, fix="raise Interpolation(max_points=...), or try another "
                                  "--method")
        left = self.clock.remaining()
        sub = Budget(seconds=max(left, 0.0), max_order=self.budget.max_order, max_terms=self.budget.max_terms)
        try:
            rels = self.engine.eliminate(self.specialised(theta), sub)
        except EliminationError as exc:  # the engine's own message, placed under this method
            raise type(exc)(exc.what, file=exc.file, where=f"{self.clock.what} (its engine {exc.where}, "
                            f"specialised point {len(self.cache) + 1})", fix=exc.fix) from None
        return rels[0]

    def __call__(self, theta: tuple[int, ...]) -> list[int]:
        theta = tuple(int(v) for v in theta)
        if theta in self.cache:
            return self.cache[theta]
        rel = self.relation(theta)
        if self.base is None:
            self.base = sorted(rel.free_symbols, key=lambda s: s.name)
        syms = sorted(rel.free_symbols, key=lambda s: s.name)
        if not set(syms) <= set(self.base):
            raise self.unstable(theta, f"its symbols {', '.join(map(str, syms))} differ from "
                                f"{', '.join(map(str, self.base))}")
        slot = {s: i for i, s in enumerate(self.base)}
        terms = {}
        for term, c in sp.expand(rel).as_coefficients_dict().items():
            e = [0] * len(slot)
            for s, k in term.as_powers_dict().items():
                if s != 1:
                    e[slot[s]] += int(k)
            terms[tuple(e)] = terms.get(tuple(e), 0) + int(c)
        if self.support is None:
            self.support = sorted(terms, reverse=True)
        extra = set(terms) - set(self.support)
        if extra or (len(self.cache) == 1 and len(terms) != len(self.support)):
            # the second point must give the same support; later ones may miss a monomial whose
            # coefficient vanishes there (a zero of a polynomial in θ), never add one
            raise self.unstable(theta, f"it has {len(terms)} monomials against {len(self.support)}"
                                + (f", {len(extra)} new" if extra else ""))
        vec = [int(terms.get(m, 0)) for m in self.support]
        self.cache[theta] = vec
        return vec

    def mod(self, theta: tuple[int, ...], p: int) -> list[int]:
        """The coefficient vector at ``theta`` modulo ``p``."""
        return [c % p for c in self(theta)]

    def fresh(self, theta: tuple[int, ...]) -> tuple[list[int], int | None]:
        """The vector for the check at a fresh point, and its modulus (None: exact integers)."""
        return self(theta), None

    def unstable(self, theta, what: str) -> EliminationError:
        point = ", ".join(f"{p}={v}" for p, v in zip(self.params, theta))
        return EliminationError(f"the relation's support is not the same at every parameter point: at {point} {what}",
                                where=self.clock.what, fix="the specialised relations are not one generic "
                                "relation (a parameter point hit a special case); try another seed or --method")


@register
class Interpolation(EliminationMethod):
    """An engine at specialised integer parameter points + Zippel sparse interpolation of the coefficients."""

    name = "interpolation"
    whole_model = False
    Options = InterpolationOptions

    def eliminate(self, problem: EliminationProblem, budget: Budget = Budget()) -> list[sp.Expr]:
        where = f"{self.name} on {problem.name}"
        clock = Clock(budget, where)
        model = problem.model
        used = set().union(*(model.equation(e).residual.free_symbols for e in problem.equations))
        params = sorted(p for p in model.parameters if constant(p) in used)
        engine = REGISTRY[self.engine]() if self.engine != MODULAR else None
        self.points, self.progress = 0, ""
        if not params and engine is not None:  # nothing to interpolate: the one "specialisation" is the problem
            self.points = 1
            return engine.eliminate(problem, budget)
        if self.engine == MODULAR:
            from .modular import ModularOracle
            all_primes = MODULAR_PRIMES
            from ..runner import cores
            oracle = ModularOracle(problem, params, clock, self.max_points, None,
                                   workers=self.workers or cores())
            all_primes = oracle.primes
        else:
            all_primes = PRIMES
            oracle = _Oracle(problem, params, engine, budget, clock, self.max_points)
        rng = random.Random(self.seed)
        first = tuple(rng.randint(LOW, HIGH) for _ in params)
        second = tuple(rng.randint(LOW, HIGH) for _ in params)
        oracle(first)
        oracle(second)  # the support must be stable (the oracle raises otherwise)
        try:
            return self._interpolate(problem, params, oracle, all_primes, rng, clock, where)
        except BudgetExceededError as exc:  # say how large the relation is, and how far the interpolation got
            size = len(oracle.support)
            degree = max(sum(m) for m in oracle.support)
            got = self.progress
            self.points = len(oracle.cache)
            raise BudgetExceededError(f"{exc.what}; at a specialised parameter point the relation has {size} "
                                      f"monomials in the signal jets (total degree {degree})"
                                      + (f"; {got}" if got else ""), file=exc.file, where=exc.where,
                                      fix=exc.fix) from None

    def _interpolate(self, problem, params, oracle, all_primes, rng, clock, where):
        model = problem.model
        failure = ""
        sym = scalings(problem, params, prefer=_occurrences(model, problem, params)) if self.symmetries else None
        fixed = sym.fixed if sym is not None else []
        self.fixed = [params[j] for j in fixed]
        reduced = _Reduced(oracle, len(params), fixed) if fixed else oracle
        free = [q for j, q in enumerate(params) if j not in fixed]
        # the integer engines: 2, 4, ... 62-bit primes (Zippel); the modular engine: 1, 2, ... 31-bit primes
        # (Ben-Or–Tiwari, each prime costs a full run), its last prime kept for the check at a fresh point
        if self.engine == MODULAR:
            counts = range(self.primes or 1, len(all_primes))
        else:
            counts = range(self.primes or 2, len(all_primes) + 1, 2)
        runs, per_prime = [], []
        for count in counts:
            primes = all_primes[:count]
            for p in primes[len(runs):]:
                z = _Zippel(reduced, free, p, self.seed, clock)
                if self.engine == MODULAR:
                    z.lines()
                    try:
                        per_prime.append(ben_or_tiwari(z, len(oracle.support), getattr(oracle, "workers", 1)))
                    finally:
                        self.progress = getattr(z, "progress", "")
                else:
                    per_prime.append(z.run())
                runs.append(z)
            if len({z.m0 for z in runs}) > 1:
                failure = "the normalising monomial differs between primes"
                continue
            poly = _combine(per_prime, primes, where)
            if poly is None:
                failure = f"rational reconstruction failed with {count} primes"
                continue
            if fixed:
                poly = sym.restore(poly, oracle.support, oracle.base, runs[0].m0)
                if isinstance(poly, str):
                    failure = poly
                    break
            clock.check_size(sum(len(v) for v in poly.values()), "interpolation")
            failure = _check(poly, oracle, params, rng, model)
            if not failure:
                self.points = len(oracle.cache)
                return [_canonical(poly, oracle, params, model)]
            clock.check("the check of the interpolated relation")
        raise EliminationError(f"the interpolated relation failed its exact check ({failure})", where=where,
                               fix=f"try another seed, or --method {self.engine} with symbolic parameters")


class _Reduced:
    """The oracle with the parameters ``fixed`` (indices) set to 1: the interpolation sees the others only."""

    def __init__(self, oracle, n: int, fixed: list[int]):
        self.oracle, self.n, self.fixed = oracle, n, set(fixed)

    def full(self, theta) -> tuple[int, ...]:
        it = iter(theta)
        return tuple(1 if j in self.fixed else int(next(it)) for j in range(self.n))

    def mod(self, theta, p: int) -> list[int]:
        return self.oracle.mod(self.full(theta), p)

    def prefetch(self, thetas, p: int) -> None:
        if hasattr(self.oracle, "prefetch"):
            self.oracle.prefetch([self.full(t) for t in thetas], p)

    @property
    def support(self):
        return self.oracle.support

    @property
    def base(self):
        return self.oracle.base


def _occurrences(model, problem, params) -> list[str]:
    """The parameters by decreasing number of terms they occur in (the first are fixed by a symmetry)."""
    count = {q: 0 for q in params}
    for name in problem.equations:
        for term in sp.Add.make_args(sp.expand(model.equation(name).residual)):
            for q in params:
                if term.has(constant(q)):
                    count[q] += 1
    return sorted(params, key=lambda q: (-count[q], q))


class _Zippel:
    """Sparse interpolation of the normalised coefficient vector modulo one prime (module docstring, 2–3)."""

    def __init__(self, oracle: _Oracle, params: list[str], p: int, seed: int, clock: Clock):
        self.oracle, self.params, self.p, self.clock = oracle, params, p, clock
        self.seed = seed
        self.rng = random.Random(seed + 1)
        self.n = len(params)

    def draw(self, avoid=()) -> int:
        while True:
            v = self.rng.randint(LOW, HIGH)
            if v not in avoid:
                return v

    def values(self, theta) -> list[int]:
        return self.oracle.mod(theta, self.p)

    def prefetch(self, thetas) -> None:
        """Let the oracle compute these points at once (in parallel where it can)."""
        if hasattr(self.oracle, "prefetch"):
            self.oracle.prefetch(list(thetas), self.p)

    def normalised(self, theta) -> list[int]:
        """``g_m(θ) = c_m / c_m0 · Π θ_i^e_i`` mod p."""
        p, vec = self.p, self.values(theta)
        c0 = vec[self.m0]
        if c0 == 0:
            raise EliminationError("the normalising coefficient vanishes modulo a prime at a parameter point",
                                   where=self.clock.what, fix="try another seed")
        scale = pow(c0, -1, p)
        for v, e in zip(theta, self.e):
            scale = scale * pow(v, e, p) % p
        return [c * scale % p for c in vec]

    def lines(self) -> None:
        """Normalising monomial ``m0``, exponents ``e_i`` and degrees ``d_i`` from the coordinate lines."""
        p, n = self.p, self.n
        self.anchor = tuple(self.draw() for _ in range(n))
        size = len(self.oracle.support)
        mix = random.Random(self.seed + 2)  # its own generator: the points do not depend on p
        r = [mix.randrange(1, p) for _ in range(size)]
        self.line_points: list[list[int]] = []
        self.m0, self.e, self.d = None, [0] * n, [0] * n
        self.found: dict[int, dict[int, tuple[int, int]]] = {}
        candidates = list(range(size))
        for i in range(n):
            ts: list[int] = []
            passing: dict[int, tuple[int, int]] = {}
            while not passing:
                self.clock.check("the degrees along a coordinate line")
                ts.append(self.draw(avoid=set(ts) | {0}))
                if len(ts) < 3 or (len(ts) > 8 and len(ts) not in TESTED_AT):
                    continue
                self.prefetch(self.anchor[:i] + (t,) + self.anchor[i + 1:] for t in ts)
                vecs = [self.values(self.anchor[:i] + (t,) + self.anchor[i + 1:]) for t in ts]
                mixed = [sum(a * b for a, b in zip(r, v)) % p for v in vecs]
                for m0 in candidates:
                    if any(v[m0] == 0 for v in vecs):
                        continue
                    comb = [c * pow(v[m0], -1, p) % p for c, v in zip(mixed, vecs)]
                    for e in range(len(ts) - 2):
                        deg = _poly_test(ts, [c * pow(t, e, p) % p for c, t in zip(comb, ts)], p)
                        if deg is not None:
                            passing[m0] = (e, deg)
                            break
                if not passing and len(ts) > LINE_POINTS:
                    mono = (f"the coefficient of {self.monomial_text(candidates[0])} is" if len(candidates) == 1
                            else f"none of the {len(candidates)} coefficients left is")
                    raise EliminationError(
                        f"{mono} a monomial in {self.params[i]} (after {len(ts)} points on its line), "
                        "which the normalisation needs", where=self.clock.what,
                        fix="this model needs rational-function interpolation, which is not implemented; "
                        "try another --method")
            # the candidates that passed on this line (all of them at this number of points) go on
            candidates = [m0 for m0 in candidates if m0 in passing]
            self.line_points.append(ts)
            for m0 in candidates:
                self.found.setdefault(m0, {})[i] = passing[m0]
        self.m0 = candidates[0]
        for i in range(n):
            self.e[i], self.d[i] = self.found[self.m0][i]

    def monomial_text(self, m: int) -> str:
        expo = self.oracle.support[m]
        return str(sp.Mul(*(s ** k for s, k in zip(self.oracle.base, expo)))) or "1"

    def along(self, i: int, size: int) -> flint.nmod_mat:
        """Dense coefficients (rows: powers of ``θ_i``) of every ``g_m`` on the coordinate line of ``θ_i``."""
        nodes = self.line_points[i][: self.d[i] + 1]
        G = flint.nmod_mat(len(nodes), size, [x for t in nodes for x in
                                              self.normalised(self.anchor[:i] + (t,) + self.anchor[i + 1:])], self.p)
        return _vandermonde_inverse(nodes, self.p) * G

    def run(self) -> list[dict[tuple[int, ...], int]]:
        """``out[m][exponents of θ] = coefficient`` (mod p), for every monomial of the support."""
        self.lines()
        p, n = self.p, self.n
        size = len(self.oracle.support)
        # a parameter in which every coefficient is one monomial (a scaling such as y = k*x) needs no
        # stage: its exponent in each coefficient is read from its line, the others are taken at its anchor
        single: dict[int, list[int]] = {}
        lines = {}
        for i in range(n):
            C = lines[i] = self.along(i, size)
            nonzero = [[a for a in range(C.nrows()) if int(C[a, m])] for m in range(size)]
            if all(len(z) == 1 for z in nonzero):
                single[i] = [z[0] for z in nonzero]
        order = sorted((i for i in range(n) if i not in single), key=lambda i: (-self.d[i], i))
        self.order, self.single = order, sorted(single)
        skel: dict[int, dict[tuple[int, ...], int]] = {m: {} for m in range(size)}
        if order:  # stage 1: dense in the first variable, from its line
            C = lines[order[0]]
            for a in range(C.nrows()):
                for m in range(size):
                    c = int(C[a, m])
                    if c:
                        skel[m][(a,)] = c
        else:
            g = self.normalised(self.anchor)
            skel = {m: {(): g[m]} for m in range(size) if g[m]} | {m: {} for m in range(size) if not g[m]}
        for k in range(1, len(order)):
            self.clock.check("sparse interpolation")
            skel = self.stage(skel, order[k], order[:k], size)
        # exponents back in the parameters' order; the single-monomial parameters' factors divided out
        out = []
        for m in range(size):
            undo = 1
            for i, a in single.items():
                undo = undo * pow(self.anchor[i], -a[m], p) % p
            terms = {}
            for mu, c in skel[m].items():
                full = [0] * n
                for v, e in zip(order, mu):
                    full[v] = e
                for i, a in single.items():
                    full[i] = a[m]
                terms[tuple(full)] = c * undo % p
            out.append(terms)
        return out

    def stage(self, skel, vk: int, prev: list[int], size: int):
        """Add variable ``vk`` to the skeleton in the variables ``prev`` (Zippel's step, module docstring 3).

        Coefficients with the same skeleton share one system; a skeleton of ``t`` monomials uses the first
        ``t`` of ``T = max t`` random points, so each value of ``θ_vk`` costs ``T`` engine calls.
        """
        p = self.p
        groups: dict[tuple, list[int]] = {}
        for m in range(size):
            if skel[m]:
                groups.setdefault(tuple(sorted(skel[m])), []).append(m)
        T = max(len(g) for g in groups)
        for _attempt in range(3):
            pts = [tuple(self.draw() for _ in prev) for _ in range(T)]
            inverses = {}
            for sup in groups:
                A = flint.nmod_mat(len(sup), len(sup), [_mono(pt, mu, p) for pt in pts[:len(sup)] for mu in sup], p)
                if A.rank() < len(sup):
                    break
                inverses[sup] = A.inv()
            else:
                break
        else:
            raise EliminationError("singular interpolation system at random points", where=self.clock.what,
                                   fix="try another seed")
        taus: list[int] = []
        while len(taus) < self.d[vk] + 1:
            taus.append(self.draw(avoid=set(taus)))
        solved = {sup: [] for sup in groups}  # per τ: the coefficients of sup, row u, column j (= groups[sup][j])
        for tau in taus:
            vals = []
            for pt in pts:
                theta = list(self.anchor)
                for v, x in zip(prev, pt):
                    theta[v] = x
                theta[vk] = tau
                vals.append(self.normalised(tuple(theta)))
            for sup, ms in groups.items():
                B = flint.nmod_mat(len(sup), len(ms), [vals[s][m] for s in range(len(sup)) for m in ms], p)
                solved[sup].append(inverses[sup] * B)
        Ti = _vandermonde_inverse(taus, p)
        new: dict[int, dict[tuple[int, ...], int]] = {m: {} for m in range(size)}
        for sup, ms in groups.items():
            t, w = len(sup), len(ms)
            stacked = flint.nmod_mat(len(taus), t * w, [int(X[u, j]) for X in solved[sup] for u in range(t)
                                                        for j in range(w)], p)
            D = Ti * stacked
            for a in range(len(taus)):
                for u, mu in enumerate(sup):
                    for j, m in enumerate(ms):
                        c = int(D[a, u * w + j])
                        if c:
                            new[m][mu + (a,)] = c
        return new

def _mono(pt, mu, p) -> int:
    v = 1
    for x, k in zip(pt, mu):
        if k:
            v = v * pow(x, k, p) % p
    return v


def _combine(per_prime, primes, where) -> dict[int, dict[tuple[int, ...], int]] | None:
    """CRT and rational reconstruction of the coefficients; a primitive integer polynomial, or None."""
    size = len(per_prime[0])
    fracs: dict[int, dict[tuple[int, ...], Fraction]] = {}
    for m in range(size):
        keys = sorted(set().union(*(pp[m].keys() for pp in per_prime)))
        for mu in keys:
            x, M = _crt([pp[m].get(mu, 0) for pp in per_prime], primes)
            q = rational_reconstruction(x, M)
            if q is None:
                return None
            if q:
                fracs.setdefault(m, {})[mu] = q
    den = lcm(*(q.denominator for d in fracs.values() for q in d.values())) if fracs else 1
    ints = {m: {mu: int(q * den) for mu, q in d.items()} for m, d in fracs.items()}
    g = 0
    for d in ints.values():
        for c in d.values():
            g = gcd(g, c)
    g = g or 1
    return {m: {mu: c // g for mu, c in d.items()} for m, d in ints.items()}


def _expression(poly, oracle: _Oracle, params: list[str]) -> sp.Expr:
    syms = [constant(q) for q in params]
    terms = []
    for m, d in sorted(poly.items()):
        mono = sp.Mul(*(s ** k for s, k in zip(oracle.base, oracle.support[m])))
        coeff = sp.Add(*(c * sp.Mul(*(s ** k for s, k in zip(syms, mu))) for mu, c in sorted(d.items())))
        terms.append(coeff * mono)
    return sp.Add(*terms)


def _canonical(poly, oracle: _Oracle, params: list[str], model) -> sp.Expr:
    """:func:`~rpinn.elimination.canonical.canonical` of the interpolated relation, computed on FLINT.

    The content over the parameters (the gcd of the coefficients of the jet monomials) is divided out
    first, so :func:`~rpinn.elimination.canonical.canonical_of` applies; only the result becomes sympy.
    """
    from ..canonical import canonical_of
    from ..ring import Ring
    syms = list(oracle.base) + [constant(q) for q in params]
    ring = Ring(syms)
    nb = len(oracle.base)
    coeffs = {}
    for m, d in poly.items():
        coeffs[m] = ring.ctx.from_dict({(0,) * nb + tuple(mu): int(c) for mu, c in d.items()})
    content = None
    for c in coeffs.values():
        content = c if content is None else content.gcd(c)
        if content.is_constant():
            break
    full = {}
    for m, c in coeffs.items():
        if content is not None and not content.is_constant():
            c = c / content
        for mono, v in zip(c.monoms(), c.coeffs()):
            full[tuple(oracle.support[m]) + tuple(int(x) for x in mono[nb:])] = int(v)
    return canonical_of(ring, ring.ctx.from_dict(full), model.signals)


def _value(poly_m: dict, theta) -> int:
    v = 0
    for mu, c in poly_m.items():
        t = c
        for x, k in zip(theta, mu):
            if k:
                t *= x ** k
        v += t
    return v


def _vanishes_exactly(poly, oracle: _Oracle, params, model, seed: int, points: int) -> bool | None:
    """Does the relation vanish exactly at ``points`` sampled trajectory points (jets of the model at
    random exact rational states and parameters, :func:`~rpinn.elimination.sampling.sample_jets`)?

    The relation is evaluated from its coefficient table in integer arithmetic (every parameter's
    denominator raised to its degree bound), not through sympy: the same decision as
    :func:`rpinn.elimination.check.vanishes` (exact zero), in seconds on 10^5 terms. ``None`` when a sample
    is not rational (a numerically solved algebraic equation): then the sympy check decides.
    """
    from fractions import Fraction

    from ..jets import jets_in
    from ..sampling import sample_jets
    probe = sp.Add(*oracle.base) if oracle.base else sp.Integer(0)
    orders = jets_in(probe, frozenset(model.signals))
    syms = [constant(q) for q in params]
    top = [max((mu[j] for d in poly.values() for mu in d), default=0) for j in range(len(params))]
    for i in range(points):
        vals = sample_jets(model, orders, seed + i)
        need = list(oracle.base) + syms
        if not all(getattr(vals.get(s), "is_Rational", False) for s in need):
            return None
        th = [Fraction(int(vals[s].p), int(vals[s].q)) for s in syms]
        tables = [[f.numerator ** k * f.denominator ** (top[j] - k) for k in range(top[j] + 1)]
                  for j, f in enumerate(th)]
        total = Fraction(0)
        for m, d in poly.items():
            c = 0
            for mu, a in d.items():
                t = a
                for j, k in enumerate(mu):
                    t *= tables[j][k]
                c += t
            if not c:
                continue
            mono = Fraction(1)
            for s, k in zip(oracle.base, oracle.support[m]):
                if k:
                    mono *= Fraction(int(vals[s].p), int(vals[s].q)) ** k
            total += c * mono
        if total != 0:
            return False
    return True


def _check(poly, oracle: _Oracle, params, rng: random.Random, model) -> str:
    """The exact checks of the module docstring (5); the failure, or ``""``."""
    if len(poly) != len(oracle.support):
        return f"{len(oracle.support) - len(poly)} monomials of the support got no coefficient"
    theta = tuple(rng.randint(LOW, HIGH) for _ in params)
    while theta in oracle.cache:
        theta = tuple(rng.randint(LOW, HIGH) for _ in params)
    fresh, modulus = oracle.fresh(theta)
    ours = [_value(poly.get(m, {}), theta) for m in range(len(oracle.support))]
    if modulus is not None:
        ours = [v % modulus for v in ours]
    m0 = next(i for i, c in enumerate(fresh) if c)
    if any((a * fresh[m0] - b * ours[m0]) % (modulus or 0) if modulus else a * fresh[m0] != b * ours[m0]
           for a, b in zip(ours, fresh)):
        return "at a fresh parameter point it is not proportional to the engine's relation there"
    holds = _vanishes_exactly(poly, oracle, params, model, seed=7, points=2)
    if holds is None:
        from ..check import vanishes
        holds = vanishes(model, _expression(poly, oracle, params), seed=7, points=2).holds
    if not holds:
        return "it does not vanish on sampled trajectories of the model"
    return ""
