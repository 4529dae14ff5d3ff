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
4. **Exponents and coefficients**: the roots of ``Λ_m`` (distinct, in GF(p))
   are ``ω^(e_k)``; ``e_k`` is read from a table of ``ω^e, e < B`` and decoded
   into exponents; the ``c_k`` solve a transposed Vandermonde system (in ``O(t^2)``: with
   ``q_k = Λ / (z − r_k)``, ``Σ_j q_k[j] a_(j+1) = c_k r_k Λ'(r_k)``).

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


def ben_or_tiwari(z, size: int):
    """``out[m][exponents] = coefficient`` (mod p) of every normalised coefficient, as ``_Zippel.run``.

    ``z`` is a :class:`~.interpolation._Zippel` whose :meth:`lines` has run (degree bounds ``z.d``,
    normalisation ``z.normalised``); the points are its oracle's calls.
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
    table = {}
    v = 1
    for e in range(B):
        table[v] = e
        v = v * omega % p
    ctx = flint.fmpz_mod_poly_ctx(p)
    seqs: list[list[int]] = [[] for _ in range(size)]
    done: dict[int, object] = {}
    i, check_at = 0, 8
    while len(done) < size:
        z.clock.check("sparse interpolation (Ben-Or–Tiwari)")
        i += 1
        w = pow(omega, i, p)
        theta = tuple(pow(w, K[j], p) for j in range(n))
        g = z.normalised(theta)
        for m in range(size):
            if m not in done:
                seqs[m].append(g[m])
        if i < check_at:
            continue
        check_at = max(check_at + 1, int(check_at * 1.25))
        low = 0  # the most terms an unfinished coefficient has at least
        for m in range(size):
            if m in done:
                continue
            if not any(seqs[m]):
                done[m] = None
                continue
            lam = ctx.minpoly(seqs[m])
            if 2 * lam.degree() + MARGIN <= len(seqs[m]):
                done[m] = lam
            else:
                low = max(low, lam.degree())
        terms = sum(lam.degree() for lam in done.values() if lam is not None)
        z.progress = (f"Ben-Or–Tiwari modulo {p}: {len(done)} of {size} coefficients finished after {i} points "
                      f"({terms} terms)" + (f", an unfinished one has at least {low} terms" if low else ""))
    z.bt_points = i
    out = []
    for m in range(size):
        lam = done[m]
        if lam is None:
            out.append({})
            continue
        out.append(_terms(lam, seqs[m], table, K, z, p))
    return out


def _terms(lam, seq, table, K, z, p) -> dict[tuple[int, ...], int]:
    t = lam.degree()
    roots = [int(r) for r, mult in lam.roots() if mult == 1]
    es = [table.get(r) for r in roots]
    if len(roots) != t or any(e is None for e in es):
        raise EliminationError("Ben-Or–Tiwari found no consistent set of monomials (the degree bounds or the early "
                               "termination were wrong)", where=z.clock.what, fix="try another seed, or "
                               "Interpolation(engine='derivation')")
    # a_i = Σ c_k r_k^i for i = 1..t (a transposed Vandermonde system), solved in O(t^2):
    # with q_k = Λ / (z - r_k), Σ_j q_k[j] a_(j+1) = c_k r_k Λ'(r_k)
    ctx = lam.context() if hasattr(lam, "context") else flint.fmpz_mod_poly_ctx(p)
    rev = ctx([x % p for x in reversed(seq[:t])])  # coefficient j: a_(t-j)
    dlam = lam.derivative()
    out = {}
    for r, e in zip(roots, es):
        q = lam // ctx([-r % p, 1])
        num = int((q * rev)[t - 1])
        den = r * int(dlam(r)) % p
        expo = tuple((e // K[j]) % (z.d[j] + 1) for j in range(z.n))
        out[expo] = num * pow(den, -1, p) % p
    return out
