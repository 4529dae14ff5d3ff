"""Numerical kernels of the residual generator (numpy only, no package imports).

This module is deliberately self-contained: :mod:`rpinn.elimination.fdi.export`
copies its source verbatim into every exported residual-generator module, so
the library and the exported module run the *same* code and give the same
numbers. Keep it free of imports other than numpy and of references to the rest
of rpinn.

Contents
--------
- local polynomial (Savitzky–Golay) derivative estimation on uniform and
  non-uniform time grids;
- masks around input jumps and record edges;
- alarm logic (threshold with persistence, first alarm time).

References
----------
A. Savitzky and M. J. E. Golay, "Smoothing and differentiation of data by
simplified least squares procedures", Analytical Chemistry 36(8), 1964.
W. S. Cleveland and S. J. Devlin, "Locally weighted regression", JASA 83, 1988
(local polynomial fits on arbitrary abscissae).
"""
import math

import numpy as np

#: Relative spread of the sampling interval below which a grid counts as uniform.
UNIFORM_RTOL = 1e-6


def is_uniform(t, rtol=UNIFORM_RTOL):
    """True if ``t`` is (numerically) equally spaced."""
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (len(t) - 1)
    return bool(np.max(np.abs(dt - h)) <= rtol * abs(h))


def _derivative_weights(pinv, degree, order, x0):
    """Weights giving the ``order``-th derivative at abscissa ``x0`` of the fitted polynomial."""
    w = np.zeros(pinv.shape[1])
    for p in range(order, degree + 1):
        w = w + pinv[p] * (math.factorial(p) / math.factorial(p - order)) * x0 ** (p - order)
    return w


def savgol_uniform(x, h, window, degree, max_order):
    """Savitzky–Golay estimates of ``x`` and its derivatives up to ``max_order`` on a uniform grid.

    The polynomial of ``degree`` fitted by least squares to the ``window``
    samples centred on each point is differentiated at that point; the first and
    last ``window // 2`` points use the first/last full window evaluated off
    centre. Returns an array of shape ``(max_order + 1, len(x))``.
    """
    n = len(x)
    m = window // 2
    u = np.arange(-m, m + 1, dtype=float)
    vander = u[:, None] ** np.arange(degree + 1)[None, :]
    pinv = np.linalg.pinv(vander)
    out = np.empty((max_order + 1, n))
    for k in range(max_order + 1):
        scale = 1.0 / h ** k
        centre = _derivative_weights(pinv, degree, k, 0.0) * scale
        out[k, m:n - m] = np.correlate(x, centre, mode="valid")
        head = np.array([_derivative_weights(pinv, degree, k, float(i - m)) for i in range(m)]) * scale
        tail = np.array([_derivative_weights(pinv, degree, k, float(i + 1)) for i in range(m)]) * scale
        if m:
            out[k, :m] = head @ x[:window]
            out[k, n - m:] = tail @ x[n - window:]
    return out


def local_poly_design(t, window, degree, max_order, chunk=8192):
    """Per-sample derivative weights of local polynomial fits on an arbitrary grid.

    For each sample ``i`` the ``window`` nearest samples by index (the window
    is shifted inwards at the record edges) are fitted by a polynomial of
    ``degree`` in the scaled abscissa ``(t_j - t_i) / s_i`` (``s_i`` half the
    window's span), which is differentiated at ``t_i``. Returns ``(starts,
    weights)``, ``starts[i]`` the first index of sample ``i``'s window and
    ``weights[k, i, :]`` the weights of the ``k``-th derivative.
    """
    n = len(t)
    m = window // 2
    starts = np.clip(np.arange(n) - m, 0, n - window)
    weights = np.empty((max_order + 1, n, window))
    powers = np.arange(degree + 1)
    for s in range(0, n, chunk):
        e = min(s + chunk, n)
        idx = starts[s:e, None] + np.arange(window)[None, :]
        tw = t[idx]
        half = 0.5 * (tw[:, -1] - tw[:, 0])
        u = (tw - t[s:e, None]) / half[:, None]
        vander = u[:, :, None] ** powers[None, None, :]
        pinv = np.linalg.pinv(vander)  # (chunk, degree + 1, window)
        for k in range(max_order + 1):
            weights[k, s:e] = pinv[:, k, :] * (math.factorial(k) / half[:, None] ** k)
    return starts, weights


def local_poly_apply(x, starts, weights):
    """Apply :func:`local_poly_design` weights to a signal: shape ``(max_order + 1, len(x))``."""
    window = weights.shape[2]
    idx = starts[:, None] + np.arange(window)[None, :]
    xw = x[idx]
    return np.einsum("kiw,iw->ki", weights, xw)


def jump_mask(t, jump_times, radius):
    """Boolean mask, True within ``radius`` (time units) of any jump time."""
    mask = np.zeros(len(t), dtype=bool)
    for tj in jump_times:
        lo = np.searchsorted(t, tj - radius, side="left")
        hi = np.searchsorted(t, tj + radius, side="right")
        mask[lo:hi] = True
    return mask


def edge_mask(n, width):
    """Boolean mask, True on the first and last ``width`` samples."""
    mask = np.zeros(n, dtype=bool)
    if width > 0:
        mask[:width] = True
        mask[max(n - width, 0):] = True
    return mask


def exceedances(r, valid, threshold, persistence):
    """Boolean array, True where ``|r| > threshold`` has held for ``persistence`` valid samples in a row.

    Masked samples (``valid`` False) never alarm and reset the run.
    """
    over = (np.abs(r) > threshold) & valid
    if persistence <= 1:
        return over
    # length of the current run of True values ending at each index
    idx = np.arange(len(over))
    last_false = np.maximum.accumulate(np.where(~over, idx, -1))
    run = idx - last_false
    return run >= persistence


def first_alarm(t, r, valid, threshold, persistence):
    """Time of the first alarm (the sample completing the persistence run), or None."""
    hits = np.flatnonzero(exceedances(r, valid, threshold, persistence))
    return float(t[hits[0]]) if len(hits) else None


def detect_jumps(t, u, k=8.0):
    """Times of steps in a sampled input: ``|Δu| > k · σ(Δu)`` (σ robust, from the MAD), runs merged.

    On a noise-free piecewise-constant input every nonzero increment is a jump.
    Returns the midpoints between the samples on either side of each jump.
    """
    u = np.asarray(u, dtype=float)
    d = np.diff(u)
    if len(d) == 0:
        return []
    sigma = 1.482602218505602 * np.median(np.abs(d - np.median(d)))
    floor = 1e-12 * (1.0 + np.max(np.abs(u)))
    hit = np.abs(d - np.median(d)) > max(k * sigma, floor)
    jumps = []
    i, n = 0, len(d)
    while i < n:
        if hit[i]:
            j = i
            while j + 1 < n and hit[j + 1]:
                j += 1
            jumps.append(0.5 * (float(t[i]) + float(t[j + 1])))
            i = j + 1
        else:
            i += 1
    return jumps


def savgol_jets(t, signals, orders, window, degree):
    """Jets ``(name, k) -> array`` of every signal in ``orders`` by local polynomial fits.

    Uniform grids use :func:`savgol_uniform`; other grids share one
    :func:`local_poly_design` between all signals.
    """
    out = {}
    names = sorted(orders)
    if not names:
        return out
    top = max(orders[n] for n in names)
    if is_uniform(t):
        h = (t[-1] - t[0]) / (len(t) - 1)
        for name in names:
            d = savgol_uniform(signals[name], h, window, degree, orders[name])
            for k in range(orders[name] + 1):
                out[(name, k)] = d[k]
        return out
    starts, weights = local_poly_design(t, window, degree, top)
    for name in names:
        d = local_poly_apply(signals[name], starts, weights[: orders[name] + 1])
        for k in range(orders[name] + 1):
            out[(name, k)] = d[k]
    return out


def savgol_valid(t, jump_times, window):
    """True where local fits of ``window`` samples see neither an input jump nor a record edge."""
    m = window // 2
    radius = (m + 1) * float(np.max(np.diff(t)))
    return ~(jump_mask(t, jump_times, radius) | edge_mask(len(t), m))
