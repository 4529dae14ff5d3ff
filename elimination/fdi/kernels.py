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


def _poly_derivative(coef, order, u):
    """``order``-th derivative at abscissae ``u`` of the polynomial ``sum_p coef[p] u^p``."""
    out = np.zeros(len(u))
    for p in range(order, len(coef)):
        out = out + coef[p] * (math.factorial(p) / math.factorial(p - order)) * u ** (p - order)
    return out


#: Longest default Savitzky-Golay window (samples) for ARRs of derivative order 2 or less: 40 ms at the
#: friction drive's 10 kHz. Each further derivative order doubles it (``window_cap``): the noise of a
#: k-th derivative estimate falls like ``window^-(k + 1/2)``, so a third-order ARR on a 401-sample
#: window is about 4 times noisier, relative to what a persistent fault adds to it, than on 801.
MAX_WINDOW = 401
#: The default window masks at most this fraction of the record (input jumps and record edges):
#: holds shorter than the window are masked whole, the rest of the record stays usable (on a short
#: record the edge masks alone, three windows, keep the window below a sixth of it).
MAX_MASKED = 0.5


def window_cap(order):
    """``MAX_WINDOW`` for derivative orders up to 2, doubled for each order above (odd)."""
    return MAX_WINDOW if order is None or order <= 2 else 2 ** (int(order) - 2) * (MAX_WINDOW - 1) + 1


def masked_fraction(t, jump_times, window):
    """Fraction of the samples of ``t`` that :func:`savgol_valid` masks for ``window`` (without the
    non-finite estimates), from the jump intervals alone: O(jumps), never an O(samples) mask."""
    t = np.asarray(t, dtype=float)
    n = len(t)
    if n == 0:
        return 1.0
    step = float(np.max(np.diff(t))) if n > 1 else 0.0
    radius = (window // 2 + 1) * step
    jumps = np.asarray(sorted(float(j) for j in jump_times), dtype=float)
    spans = [(0, min(n, max(START_WINDOWS * window, window))), (max(n - window, 0), n)]
    if len(jumps):
        lo = np.searchsorted(t, jumps - radius, side="left")
        hi = np.searchsorted(t, jumps + radius, side="right")
        spans.extend(zip(lo.tolist(), hi.tolist()))
    spans.sort()
    covered, end = 0, 0
    for a, b in spans:
        a = max(a, end)
        if b > a:
            covered += b - a
            end = b
    return covered / n


def default_window(t, jump_times, degree, order=None):
    """The default Savitzky-Golay window (odd, in samples) for a record ``t`` with input jumps.

    The longest odd window up to ``window_cap(order)`` (``order`` the highest derivative the ARRs
    need; None: ``degree``) that masks at most ``MAX_MASKED`` of the record
    (:func:`masked_fraction`: half a window plus one sample around each input jump,
    ``START_WINDOWS`` windows at the start, one at the end), and at least ``degree + 3`` (rounded
    up to odd). Holds shorter than the window are masked whole instead of shortening it everywhere. It depends on the sampling and on the input's holds, never on the record's length alone:
    a 10 s and a 100 s record of the same process get the same window.
    """
    t = np.asarray(t, dtype=float)
    n = len(t)
    low = degree + 3 + degree % 2
    cap = min(window_cap(degree if order is None else order), n)
    if cap % 2 == 0:
        cap -= 1
    if cap <= low:
        return low
    jumps = sorted({float(j) for j in jump_times if t[0] < j < t[-1]})
    if masked_fraction(t, jumps, cap) <= MAX_MASKED:
        return cap
    lo, hi = (low - 1) // 2, cap // 2      # odd windows 2k + 1: the masked fraction grows with k
    if masked_fraction(t, jumps, 2 * lo + 1) > MAX_MASKED:
        return low
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if masked_fraction(t, jumps, 2 * mid + 1) <= MAX_MASKED:
            lo = mid
        else:
            hi = mid
    return 2 * lo + 1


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
    # the edge estimates: the first/last full window's fitted coefficients (degree + 1 numbers each),
    # then the polynomial differentiated at every off-centre abscissa -- O(window * degree) memory,
    # never a (window/2 x window) weight matrix
    head_coef = pinv @ x[:window] if m else None
    tail_coef = pinv @ x[n - window:] if m else None
    for k in range(max_order + 1):
        scale = 1.0 / h ** k
        centre = _derivative_weights(pinv, degree, k, 0.0) * scale
        out[k, m:n - m] = np.correlate(x, centre, mode="valid")
        if m:
            out[k, :m] = _poly_derivative(head_coef, k, np.arange(-m, 0, dtype=float)) * scale
            out[k, n - m:] = _poly_derivative(tail_coef, k, np.arange(1, m + 1, dtype=float)) * scale
    return out


def _local_fits(t, window, degree, max_order, chunk):
    """Yield ``(start, stop, idx, weights, cov)`` for chunks of samples of a local polynomial fit.

    For each sample ``i`` the ``window`` nearest samples by index (the window
    is shifted inwards at the record edges) are fitted by least squares with a
    polynomial of ``degree`` in the scaled abscissa ``u = (t_j - t_i) / s_i``
    (``s_i`` half the window's span), solved by the normal equations
    ``G a = Xᵀ x`` (well conditioned: ``|u| <= 2``). ``weights[c, k, :]`` give the
    ``k``-th derivative at ``t_i`` as a weighted sum of the window's samples,
    ``cov[c, k, l] = k! l! (G⁻¹)_{kl} / s_i^(k+l)`` their covariance for unit white noise.
    """
    n = len(t)
    m = window // 2
    fact = np.array([math.factorial(k) for k in range(max_order + 1)], dtype=float)
    for s in range(0, n, chunk):
        e = min(s + chunk, n)
        starts = np.clip(np.arange(s, e) - m, 0, n - window)
        idx = starts[:, None] + np.arange(window)[None, :]
        tw = t[idx]
        half = 0.5 * (tw[:, -1] - tw[:, 0])
        u = (tw - t[s:e, None]) / half[:, None]
        vt = np.empty((e - s, degree + 1, window))                # Vandermonde, transposed: (c, P+1, W)
        vt[:, 0, :] = 1.0
        for p in range(1, degree + 1):
            vt[:, p, :] = vt[:, p - 1, :] * u
        gram = vt @ np.transpose(vt, (0, 2, 1))
        ginv = np.linalg.inv(gram)                                 # (c, P+1, P+1)
        coef = ginv[:, : max_order + 1, :] @ vt                    # rows 0..K of G⁻¹Xᵀ: (c, K+1, W)
        scale = fact[None, :] / half[:, None] ** np.arange(max_order + 1)[None, :]  # (c, K+1)
        weights = coef * scale[:, :, None]                         # (c, K+1, W)
        cov = ginv[:, : max_order + 1, : max_order + 1] * scale[:, :, None] * scale[:, None, :]
        yield s, e, idx, weights, cov


def local_poly_jets(t, signals, orders, window, degree, chunk=2048):
    """Jets of several signals on an arbitrary grid by local polynomial fits, and the per-sample
    unit-noise covariance ``(n, K+1, K+1)`` of the estimates (``K`` the highest order)."""
    names = sorted(orders)
    top = max(orders[x] for x in names)
    n = len(t)
    out = {(x, k): np.empty(n) for x in names for k in range(orders[x] + 1)}
    cov = np.empty((n, top + 1, top + 1))
    for s, e, idx, weights, c in _local_fits(t, window, degree, top, chunk):
        cov[s:e] = c
        for x in names:
            est = (weights[:, : orders[x] + 1, :] @ signals[x][idx][:, :, None])[:, :, 0]  # (c, k+1)
            for k in range(orders[x] + 1):
                out[(x, k)][s:e] = est[:, k]
    return out, cov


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


def savgol_jets(t, signals, orders, window, degree):
    """Jets ``(name, k) -> array`` of every signal in ``orders`` by local polynomial fits.

    Uniform grids use :func:`savgol_uniform`; other grids share one
    :func:`local_poly_jets` pass between all signals.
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
    jets, _ = local_poly_jets(t, signals, orders, window, degree)
    return jets


#: Windows masked at the start of a record (the switch-on transient, whose smoothing bias the noise
#: model does not cover); one window at its end.
START_WINDOWS = 2


def savgol_valid(t, jump_times, window):
    """True where local fits of ``window`` samples see no input jump, not within ``START_WINDOWS``
    windows of the record's start and one window of its end (the off-centre fits of the first and last half-window are noisier than the
    normalisation assumes, and a record often starts in a switch-on transient whose smoothing bias
    the noise model does not cover)."""
    m = window // 2
    radius = (m + 1) * float(np.max(np.diff(t)))
    mask = jump_mask(t, jump_times, radius) | edge_mask(len(t), window)
    mask[:START_WINDOWS * window] = True
    return ~mask


#: Noise levels are never taken below this fraction of the signal's peak magnitude (about 120 dB, the
#: resolution of a 20-bit converter): on noise-free data the normalised residual stays in units of this
#: floor instead of silently falling back to raw units.
NOISE_FLOOR = 1e-6


def noise_level(x, t=None):
    """``(sigma, floored)``: :func:`noise_sigma` of ``x``, but at least ``NOISE_FLOOR x max|x|``
    (``NOISE_FLOOR`` itself for an all-zero signal); ``floored`` tells whether the floor was used."""
    x = np.asarray(x, dtype=float)
    sigma = noise_sigma(x, t)
    peak = float(np.max(np.abs(x))) if len(x) else 0.0
    floor = NOISE_FLOOR * (peak if peak > 0 else 1.0)
    return (sigma, False) if sigma >= floor else (floor, True)


def noise_sigma(x, t=None):
    """Robust white-noise standard deviation of a sampled smooth signal.

    Uniform grid (or ``t`` None): from third differences, which cancel
    quadratics (MAD; the variance of a 3rd difference is 20 σ²). Non-uniform
    grid: from the residual at the middle of a least-squares quadratic through
    each 5 consecutive samples in their true abscissae, divided by its standard
    deviation factor ``sqrt(1 - H_cc)`` (``H`` the hat matrix), then MAD.
    """
    x = np.asarray(x, dtype=float)
    if len(x) < 5:
        return 0.0
    mad = 1.482602218505602
    if t is None or is_uniform(np.asarray(t, dtype=float)):
        d = np.diff(x, 3)
        return float(mad * np.median(np.abs(d - np.median(d))) / np.sqrt(20.0))
    t = np.asarray(t, dtype=float)
    idx = np.arange(len(x) - 4)[:, None] + np.arange(5)[None, :]
    tw = t[idx]
    u = (tw - tw[:, 2:3]) / (0.5 * (tw[:, 4:5] - tw[:, 0:1]))
    vt = np.stack([np.ones_like(u), u, u * u], axis=1)            # (c, 3, 5)
    ginv = np.linalg.inv(vt @ np.transpose(vt, (0, 2, 1)))
    hat = vt[:, :, 2:3].transpose(0, 2, 1) @ ginv @ vt      # centre row of H = v_cᵀ G⁻¹ Vᵀ: (c, 1, 5)
    hat = hat[:, 0, :]
    e = x[idx[:, 2]] - np.sum(hat * x[idx], axis=1)
    e = e / np.sqrt(np.maximum(1.0 - hat[:, 2], 1e-12))
    return float(mad * np.median(np.abs(e - np.median(e))))


def savgol_unit_covariance(t, window, degree, max_order):
    """Covariance of the centre estimates ``x, x', …`` for unit white noise: ``M[k, l] = Σ_j w_k[j] w_l[j]``.

    Shape ``(max_order + 1, max_order + 1)`` on a uniform grid, ``(n, max_order + 1, max_order + 1)`` otherwise.
    """
    if is_uniform(t):
        h = (t[-1] - t[0]) / (len(t) - 1)
        m = window // 2
        u = np.arange(-m, m + 1, dtype=float)
        pinv = np.linalg.pinv(u[:, None] ** np.arange(degree + 1)[None, :])
        w = np.array([_derivative_weights(pinv, degree, k, 0.0) / h ** k for k in range(max_order + 1)])
        return w @ w.T
    _, cov = local_poly_jets(t, {"x": np.zeros(len(t))}, {"x": max_order}, window, degree)
    return cov


def residual_scale(partials, sigmas, covariances):
    """First-order noise standard deviation of a residual: ``sqrt(Σ_x σ_x² g_xᵀ M_x g_x)``.

    ``partials`` maps ``(signal, order)`` to the residual's partial derivative
    (an array) with respect to that jet, ``sigmas`` a signal to its noise
    standard deviation, ``covariances`` a signal to its unit-noise estimate
    covariance (from :func:`savgol_unit_covariance`). Noise of different
    signals is taken as independent.
    """
    s2 = 0.0
    for name in sorted({j[0] for j in partials}):
        ks = sorted(k for (n, k) in partials if n == name)
        cov = covariances[name]
        var = np.float64(sigmas[name]) ** 2
        for a in ks:
            for b in ks:
                s2 = s2 + var * partials[(name, a)] * partials[(name, b)] * cov[..., a, b]
    return np.sqrt(s2) * np.ones(1)


def normalise(r, scale, valid, floor_ratio=0.25):
    """``r / max(scale, floor)``; ``floor`` is ``floor_ratio`` times the median valid scale (1 if that is 0)."""
    scale = np.broadcast_to(scale, r.shape)
    ok = valid & np.isfinite(scale)
    med = float(np.median(scale[ok])) if np.any(ok) else 0.0
    floor = floor_ratio * med if med > 0 else 1.0
    return r / np.maximum(np.where(np.isfinite(scale), scale, floor), floor)
