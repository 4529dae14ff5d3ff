"""Ben-Or–Tiwari sparse interpolation with early termination, for the modular engine of :mod:`.interpolation`.

Zippel's variable-by-variable interpolation (used with the integer engines)
needs ``Σ_k (d_k + 1) · T_k`` points (``T_k``: the largest skeleton before
variable ``k``); on SIWR that is thousands. With an engine that works modulo
a prime the points may be any residues, and Ben-Or–Tiwari needs about
``2 T`` points for a coefficient of ``T`` terms, whatever the number of
variables:

1. **Kronecker substitution**: with the degree bounds ``d_j`` from the
   coordinate lines, ``θ_j = z^(K_j)``, ``K_1 = 1``, ``K_(j+1) = K_j (d_j + 1)``
   maps the monomials of every normalised coefficient ``g_m`` one-to-one to
   powers ``z^e``, ``e < B = K_(n+1)``.
2. **Points** ``z = ω^i`` (``i = 1, 2, …``; ``ω`` a primitive root mod ``p``):
   the sequence ``a_i = g_m(ω^(i K_1), …)`` is a sum of ``T`` geometric
   sequences ``c_k r_k^i`` with ``r_k = ω^(e_k)``.
3. **Early termination**: at checkpoints (every 25 % more points) the minimal
   generating polynomial ``Λ_m`` of each unfinished sequence is computed
   (Berlekamp–Massey, FLINT's ``fmpz_mod_poly_ctx.minpoly``); a coefficient is
   finished when ``2 deg Λ_m + 4 ≤`` the number of points (Kaltofen–Lee: a
   random ``ω`` makes an early stop wrong only with small probability; the
   exact check of the interpolation catches it).
4. **Exponents and coefficients**: the roots of ``Λ_m`` (distinct, in GF(p)) are ``ω^(e_k)``. With
   ``B`` at most ``CHIRP_LIMIT`` they are found, with their exponents, by one chirp transform
   (:class:`_Chirp`: ``Λ(ω^e)`` for every ``e < B`` as one polynomial product); above it by FLINT's
   root finding and a table of ``ω^e, e < B``. The ``e_k`` are decoded into exponents; the ``c_k``
   solve a transposed Vandermonde system: with ``N = (Λ · Σ_j a_(t−j) z^j) div z^t``,
   ``c_k = N(r_k) / (r_k Λ'(r_k))`` (multipoint evaluation).
5. **Workers**: the minimal polynomials at a checkpoint (when large) and the monomials at the end
   are split over forked processes.

References
----------
.. [1] M. Ben-Or, P. Tiwari, "A deterministic algorithm for sparse multivariate
   polynomial interpolation", STOC 1988, 301–309.
.. [2] E. Kaltofen, W. Lee, "Early termination in sparse interpolation
   algorithms", J. Symbolic Comput. 36 (2003) 365–400.
"""
from __future__ import annotations

import flint
import sympy as sp

from ..arr import EliminationError

__all__ = ["ben_or_tiwari", "MAX_TABLE"]

#: largest Kronecker bound B (the table of ω^e has B entries)
MAX_TABLE = 5_000_000
#: extra points beyond 2 deg Λ before a sequence counts as finished
MARGIN = 4


def _map(fn, items: list, workers: int, clock, stage: str) -> list:
    """``[fn(x) for x in items]``, split over ``workers`` forked processes when there are enough items
    (``fn``'s results must pickle)."""
    if workers < 2 or len(items) < 4 * workers:
        return [fn(x) for x in items]
    from ..runner import Killed, run_parallel
    chunks = [items[k::workers] for k in range(workers)]
    try:
        parts = run_parallel([lambda c=c: [fn(x) for x in c] for c in chunks], clock.remaining(), where=clock.what)
    except Killed:
        raise clock.exceeded(stage) from None
    out: list = [None] * len(items)
    for k, part in enumerate(parts):
        out[k::workers] = part
    return out


def ben_or_tiwari(z, size: int, workers: int = 1):
    """``out[m][exponents] = coefficient`` (mod p) of every normalised coefficient, as ``_Zippel.run``.

    ``z`` is a :class:`~.interpolation._Zippel` whose :meth:`lines` has run (degree bounds ``z.d``,
    normalisation ``z.normalised``); the points are its oracle's calls. The minimal polynomials at the
    checkpoints and the monomials at the end are computed in ``workers`` processes (when large).
    """
    p, n = z.p, z.n
    K = [1]
    for dj in z.d:
        K.append(K[-1] * (dj + 1))
    B = K[-1]
    if B >= min(MAX_TABLE, p - 1):
        raise EliminationError(f"the Kronecker bound {B} of the degree bounds {z.d} is too large for Ben-Or–Tiwari "
                               f"modulo {p}", where=z.clock.what, fix="use Interpolation(engine='derivation')")
    omega = int(sp.primitive_root(p))
    ctx = flint.fmpz_mod_poly_ctx(p)
    seqs: list[list[int]] = [[] for _ in range(size)]
    done: dict[int, object] = {}
    i, check_at = 0, 8
    last_batch = 0

    def point(i):
        w = pow(omega, i, p)
        return tuple(pow(w, K[j], p) for j in range(n))

    while len(done) < size:
        z.clock.check("sparse interpolation (Ben-Or–Tiwari)")
        i += 1
        if hasattr(z, "prefetch") and (i == 1 or i == last_batch + 1):
            upto = max(check_at, i)
            z.prefetch(point(j) for j in range(i, upto + 1))
            last_batch = upto
        theta = point(i)
        g = z.normalised(theta)
        for m in range(size):
            if m not in done:
                seqs[m].append(g[m])
        if i < check_at:
            continue
        check_at = max(check_at + 1, int(check_at * 1.25))
        low = 0  # the most terms an unfinished coefficient has at least
        todo = []
        for m in range(size):
            if m in done:
                continue
            if not any(seqs[m]):
                done[m] = None
                continue
            todo.append(m)
        par = workers if len(todo) * i >= 200_000 else 1
        lams = _map(lambda m: [int(c) for c in ctx.minpoly(seqs[m]).coeffs()], todo, par, z.clock,
                    "sparse interpolation (Berlekamp–Massey)")
        for m, coeffs in zip(todo, lams):
            lam = ctx(coeffs)
            if 2 * lam.degree() + MARGIN <= len(seqs[m]):
                done[m] = lam
            else:
                low = max(low, lam.degree())
        terms = sum(lam.degree() for lam in done.values() if lam is not None)
        z.progress = (f"Ben-Or–Tiwari modulo {p}: {len(done)} of {size} coefficients finished after {i} points "
                      f"({terms} terms)" + (f", an unfinished one has at least {low} terms" if low else ""))
    z.bt_points = i
    z.clock.check("sparse interpolation (the monomials)")
    chirp, table = None, {}
    if B <= CHIRP_LIMIT:
        chirp = _Chirp(omega, B, max((lam.degree() for lam in done.values() if lam is not None), default=0), ctx)
    else:  # FLINT's roots, and a table of ω^e to read the exponents
        v = 1
        for e in range(B):
            table[v] = e
            v = v * omega % p
    def monomials(m):
        lam = done[m]
        return {} if lam is None else _terms(lam, seqs[m], table, K, z, p, chirp)

    return _map(monomials, list(range(size)), workers, z.clock, "sparse interpolation (the monomials)")


#: largest Kronecker bound at which the roots are found by one chirp transform (else FLINT's root finding)
CHIRP_LIMIT = 400_000


class _Chirp:
    """``Λ(ω^e)`` for every ``e < B`` in one polynomial product (Bluestein's chirp transform).

    With ``e j = C(e+j, 2) − C(e, 2) − C(j, 2)``, ``Λ(ω^e) = ω^(−C(e,2)) Σ_j λ_j ω^(−C(j,2)) ω^(C(e+j,2))``:
    the correlation of ``λ_j ω^(−C(j,2))`` with the chirp ``ω^(C(k,2))``. The roots of a ``Λ`` whose roots
    are all ``ω^e`` with ``e < B`` are then read off, with their exponents, in ``O(B log B)`` instead of
    a root finding of degree ``t`` (which dominates on large coefficients: about 1 s at 2 000 terms).
    """

    def __init__(self, omega: int, B: int, tmax: int, ctx):
        p = ctx.modulus()
        self.B, self.ctx, self.p, self.omega = B, ctx, int(p), omega
        n = B + tmax + 1
        chirp, w, c = [], 1, 1  # c = ω^C(k,2), w = ω^k
        for _k in range(n):
            chirp.append(c)
            c = c * w % self.p
            w = w * omega % self.p
        self.b = ctx(chirp)
        inv = pow(omega, -1, self.p)
        self.inv_chirp, c, w = [], 1, 1
        for _j in range(tmax + 1):
            self.inv_chirp.append(c)
            c = c * w % self.p
            w = w * inv % self.p

    def zeros(self, lam) -> list[int]:
        """The exponents ``e < B`` with ``Λ(ω^e) = 0``."""
        t = lam.degree()
        lc = [int(c) for c in lam.coeffs()]
        a_rev = self.ctx([lc[t - j] * self.inv_chirp[t - j] % self.p for j in range(t + 1)])
        vals = (a_rev * self.b).coeffs()[t: t + self.B]
        out, e = [], -1
        while True:  # list.index compares in C: much faster than a Python loop over B values
            try:
                e = vals.index(0, e + 1)
            except ValueError:
                break
            out.append(e)
        out.extend(range(len(vals), self.B))  # trailing zero coefficients are not stored
        return out


def _terms(lam, seq, table, K, z, p, chirp=None) -> dict[tuple[int, ...], int]:
    t = lam.degree()
    if chirp is not None:
        es = chirp.zeros(lam)
        roots = [pow(chirp.omega, e, p) for e in es]
    else:
        roots = [int(r) for r, mult in lam.roots() if mult == 1]
        es = [table.get(r) for r in roots]
    if len(roots) != t or any(e is None for e in es):
        raise EliminationError("Ben-Or–Tiwari found no consistent set of monomials (the degree bounds or the early "
                               "termination were wrong)", where=z.clock.what, fix="try another seed, or "
                               "Interpolation(engine='derivation')")
    # a_i = Σ c_k r_k^i for i = 1..t (a transposed Vandermonde system): with
    # N = (Λ · Σ_j a_(t-j) z^j) div z^t, N(r_k) = c_k r_k Λ'(r_k) (Σ_i a_i z^-i = Σ_k c_k r_k / (z - r_k))
    ctx = lam.context() if hasattr(lam, "context") else flint.fmpz_mod_poly_ctx(p)
    rev = ctx([x % p for x in reversed(seq[:t])])  # coefficient j: a_(t-j)
    N = (lam * rev).right_shift(t)
    dlam = lam.derivative()
    nv = N.multipoint_evaluate(roots)
    dv = dlam.multipoint_evaluate(roots)
    out = {}
    for r, e, num, d in zip(roots, es, nv, dv):
        den = r * int(d) % p
        expo = tuple((e // K[j]) % (z.d[j] + 1) for j in range(z.n))
        out[expo] = int(num) * pow(den, -1, p) % p
    return out
