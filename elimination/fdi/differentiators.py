"""Swappable estimators of signal derivatives from samples.

An ARR needs ``y1''``, ``U'``, …; measured data give only samples of ``y1`` and
``U``. A :class:`Differentiator` turns samples into jets (value and derivatives
up to a requested order). Every differentiator also says how far around an
input jump its estimates are unreliable (:meth:`Differentiator.radius`), which
is where the residual generator masks the residual instead of alarming.

Implementations (see :data:`REGISTRY`):

- :class:`SavitzkyGolay` (``savgol``): local polynomial least squares. On a
  uniform grid this is the Savitzky–Golay filter (one correlation per order);
  on a non-uniform grid each sample gets its own local fit in its true time
  abscissae (no resampling, so no interpolation error).
- :class:`SmoothingSpline` (``spline``): a quintic smoothing spline per
  segment between input jumps, smoothing factor from a noise estimate.
- :class:`Given` (``given``): derivatives computed elsewhere, e.g. by automatic
  differentiation of a fitted R-PINN surrogate (``rpinn learn``), passed in as
  arrays.

References
----------
A. Savitzky and M. J. E. Golay, Analytical Chemistry 36(8):1627-1639, 1964.
C. H. Reinsch, "Smoothing by spline functions", Numerische Mathematik 10, 1967.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Mapping, Sequence

import numpy as np

from ..arr import DataError
from . import kernels as K

Jet = tuple[str, int]

#: name -> Differentiator subclass (feeds the CLI's ``--differentiator`` choices and contract tests).
REGISTRY: dict[str, type["Differentiator"]] = {}


def register(cls):
    REGISTRY[cls.name] = cls
    return cls


def _check_grid(t: np.ndarray, where: str = "t") -> None:
    if t.ndim != 1 or len(t) < 2:
        raise DataError("time column needs at least 2 samples", where=where, fix="provide a longer record")
    if not np.all(np.isfinite(t)):
        raise DataError("time column has non-finite values", where=where, fix="remove NaN/inf rows")
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise DataError(f"time is not strictly increasing at sample {i + 2} (t = {float(t[i + 1])!r} after "
                        f"{float(t[i])!r})",
                        where=where, fix="sort the rows by time and drop duplicated time stamps")


class Differentiator(ABC):
    """Estimate a signal and its derivatives from samples.

    Subclasses implement :meth:`derivatives`; :meth:`jets` (all signals at
    once) may be overridden to share work between signals on the same grid.
    """

    name: str = "?"

    @abstractmethod
    def derivatives(self, t: np.ndarray, x: np.ndarray, max_order: int,
                    jump_times: Sequence[float] = ()) -> np.ndarray:
        """Array ``(max_order + 1, len(t))``: estimates of ``x, x', …, x^(max_order)`` at ``t``."""

    def jets(self, t: np.ndarray, signals: Mapping[str, np.ndarray], orders: Mapping[str, int],
             jump_times: Sequence[float] = ()) -> dict[Jet, np.ndarray]:
        """Jets ``(name, k) -> array`` for ``k <= orders[name]`` of every signal in ``orders``."""
        out: dict[Jet, np.ndarray] = {}
        for name in sorted(orders):
            d = self.derivatives(t, np.asarray(signals[name], dtype=float), orders[name], jump_times)
            for k in range(orders[name] + 1):
                out[(name, k)] = d[k]
        return out

    @abstractmethod
    def radius(self, t: np.ndarray) -> float:
        """Time distance from an input jump within which estimates are unreliable (masked)."""

    @abstractmethod
    def edge(self, n: int) -> int:
        """Samples at each end of the record whose estimates are unreliable (masked)."""

    def valid(self, t: np.ndarray, jump_times: Sequence[float], orders: Mapping[str, int]) -> np.ndarray:
        """Boolean array, True where the estimates are reliable (away from input jumps and record ends)."""
        return ~(K.jump_mask(t, jump_times, self.radius(t)) | K.edge_mask(len(t), self.edge(len(t))))

    def unit_covariance(self, t: np.ndarray, orders: Mapping[str, int]) -> np.ndarray | None:
        """Covariance of the jet estimates of one signal under unit white noise (``M[k, l]`` for orders
        ``k, l``; per sample on non-uniform grids), or None when the estimator cannot say."""
        return None

    def for_orders(self, orders: Mapping[str, int]) -> "Differentiator":
        """The estimator to use for an ARR needing these orders (default: this one)."""
        return self

    def for_record(self, t: np.ndarray, jump_times: Sequence[float]) -> "Differentiator":
        """The estimator with its record-dependent defaults fixed for this record (default: this one)."""
        return self

    def resolved(self, n: int, orders: Mapping[str, int]) -> dict[str, Any]:
        """Description with defaults resolved for a record of ``n`` samples."""
        return self.describe()

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """Plain-data description (name and options), for reports and exports."""

    def check_orders(self, orders: Mapping[str, int]) -> None:
        """Raise :class:`DataError` if an order cannot be estimated."""


def _odd_window(window: int, degree: int, what: str = "window") -> int:
    if not isinstance(window, (int, np.integer)) or isinstance(window, bool) or window < 3 or window % 2 == 0:
        raise DataError(f"Savitzky-Golay {what} {window!r} must be an odd integer >= 3",
                        fix="give an odd number of samples, e.g. 201")
    if window <= degree:
        raise DataError(f"Savitzky-Golay window {window} must exceed the polynomial degree {degree}",
                        fix=f"use a window of at least {degree + 2 if degree % 2 else degree + 1} samples")
    return int(window)


@register
class SavitzkyGolay(Differentiator):
    """Local polynomial least-squares derivatives (Savitzky–Golay on uniform grids).

    Parameters
    ----------
    window : int or None
        Odd number of samples in each local fit. Larger windows average more
        noise away but smooth the signal more (the bias grows like the window
        to the power ``degree + 1 - order``); the masked zone around each input
        jump is half a window on each side. None: from the data
        (:func:`kernels.default_window`): the longest window up to
        ``kernels.window_cap(order)`` (401 samples for derivative orders up to 2,
        doubled per further order) that masks at most half of the record around
        input jumps and at its edges (shorter holds are masked whole), at least
        ``degree + 3`` -- a starting point; set it from the signals' bandwidth
        when you know it.
    degree : int or None
        Degree of the local polynomials; at least the highest derivative order
        an ARR needs. None: that order, but at least 2 (lowest noise; for the
        centre estimate degrees 2k and 2k+1 coincide).

    Notes
    -----
    Uniform grids (relative spread of the sampling interval below
    ``kernels.UNIFORM_RTOL``) use fixed correlation weights; other grids fit
    each sample's window in its own abscissae (no resampling), with the same
    result on a uniform grid up to rounding. The first and last half-window use
    the first and last full window evaluated off centre, and are masked.
    """

    name = "savgol"

    def __init__(self, window: int | None = None, degree: int | None = None, *, order: int | None = None):
        if degree is not None and (not isinstance(degree, (int, np.integer)) or isinstance(degree, bool)
                                   or degree < 1):
            raise DataError(f"Savitzky-Golay degree {degree!r} must be an integer >= 1", fix="e.g. degree 2")
        self.degree = None if degree is None else int(degree)
        self.window = None if window is None else _odd_window(window, self.degree or 2)
        #: highest derivative order of the ARRs this estimator serves (sets the default window's cap)
        self.order = None if order is None else int(order)
        #: True when ``window`` was chosen from the data (``for_record``), not given: ``report.diagnose``
        #: may then shorten it where the nominal statistic shows smoothing bias (``report.BIAS_MEDIAN``)
        self.auto = False

    def for_orders(self, orders):
        """The estimator of the ARRs needing ``orders``: with the default degree, the lowest-noise degree
        for their own highest order; with the default window, a cap for that order (``kernels.window_cap``)."""
        top = max(orders.values(), default=0)
        if self.degree is not None and (self.window is not None or self.order == top):
            return self
        return SavitzkyGolay(self.window, self.effective_degree(orders), order=top)

    def effective_degree(self, orders: Mapping[str, int]) -> int:
        return self.degree if self.degree is not None else max(2, max(orders.values(), default=0))

    def effective_window(self, n: int, orders: Mapping[str, int] | None = None,
                         t: np.ndarray | None = None, jump_times: Sequence[float] = ()) -> int:
        if self.window is not None:
            return self.window
        deg = self.effective_degree(orders or {})
        order = self.order if self.order is not None else (max(orders.values(), default=0) if orders else None)
        return K.default_window(np.arange(n, dtype=float) if t is None else t, jump_times, deg, order)

    def for_record(self, t, jump_times):
        """This estimator with the window chosen for this record (:func:`kernels.default_window`)."""
        if self.window is not None or self.degree is None:
            return self
        out = SavitzkyGolay(self.effective_window(len(t), None, np.asarray(t, dtype=float), jump_times),
                            self.degree, order=self.order)
        out.auto = True
        return out

    def check_orders(self, orders: Mapping[str, int]) -> None:
        worst = max(orders.values(), default=0)
        if self.degree is not None and worst > self.degree:
            name = max(orders, key=orders.get)
            raise DataError(f"derivative order {worst} of {name} exceeds the Savitzky-Golay degree {self.degree}",
                            fix=f"use degree >= {worst}")
        if self.window is not None and self.window <= self.effective_degree(orders):
            raise DataError(f"Savitzky-Golay window {self.window} must exceed the degree "
                            f"{self.effective_degree(orders)}", fix="use a longer window")

    def derivatives(self, t, x, max_order, jump_times=()):
        jets = self.jets(t, {"x": x}, {"x": max_order}, jump_times)
        return np.array([jets[("x", k)] for k in range(max_order + 1)])

    def jets(self, t, signals, orders, jump_times=()):
        t = np.asarray(t, dtype=float)
        _check_grid(t)
        self.check_orders(orders)
        window = self.effective_window(len(t), orders, t, jump_times)
        if len(t) < window:
            raise DataError(f"record has {len(t)} samples, fewer than the window of {window}",
                            fix="use a smaller window or a longer record")
        return K.savgol_jets(t, {n: np.asarray(signals[n], dtype=float) for n in orders}, dict(orders),
                             window, self.effective_degree(orders))

    def radius(self, t):
        t = np.asarray(t, dtype=float)
        return float((self.effective_window(len(t)) // 2 + 1) * np.max(np.diff(t)))

    def edge(self, n):
        return self.effective_window(n)

    def valid(self, t, jump_times, orders):
        t = np.asarray(t, dtype=float)
        return K.savgol_valid(t, jump_times, self.effective_window(len(t), orders, t, jump_times))

    def describe(self):
        return {"name": self.name, "window": self.window, "degree": self.degree}

    def unit_covariance(self, t, orders):
        t = np.asarray(t, dtype=float)
        top = max(orders.values(), default=0)
        return K.savgol_unit_covariance(t, self.effective_window(len(t), orders), self.effective_degree(orders), top)

    def resolved(self, n: int, orders: Mapping[str, int]) -> dict[str, Any]:
        """The window and degree actually used on a record of ``n`` samples."""
        return {"name": self.name, "window": self.effective_window(n, orders),
                "degree": self.effective_degree(orders)}


noise_sigma = K.noise_sigma


@register
class SmoothingSpline(Differentiator):
    """Least-squares spline per segment between input jumps, differentiated analytically.

    Parameters
    ----------
    degree : int
        Spline degree (3 or 5; derivatives up to ``degree - 1`` are usable).
    knot_spacing : int or None
        Samples between interior knots (uniform in index). None: ``n // 100``
        for a record of ``n`` samples, at least ``2 * degree`` -- the spline's
        smoothing length, playing the role of the Savitzky–Golay window.
    smoothing : float or None
        If given, FITPACK chooses the knots itself so that the residual sum of
        squares of each segment is at most ``smoothing * n_segment * sigma**2``
        (``sigma`` from :func:`kernels.noise_sigma`; 1 is Reinsch's rule);
        ``knot_spacing`` is then ignored.
    radius_samples : int or None
        Samples masked on each side of a jump and at each record end (spline
        ends are poorly determined). None: one knot spacing.
    """

    name = "spline"

    def __init__(self, degree: int = 5, knot_spacing: int | None = None, smoothing: float | None = None,
                 radius_samples: int | None = None):
        if degree not in (3, 5):
            raise DataError(f"spline degree {degree!r} must be 3 or 5", fix="use 5 for second derivatives")
        if smoothing is not None and not (np.isfinite(smoothing) and smoothing >= 0):
            raise DataError(f"spline smoothing {smoothing!r} must be a finite number >= 0", fix="or leave it unset")
        if knot_spacing is not None and (int(knot_spacing) < 1):
            raise DataError(f"knot spacing {knot_spacing!r} must be >= 1 sample", fix="e.g. 100")
        self.degree = int(degree)
        self.knot_spacing = None if knot_spacing is None else int(knot_spacing)
        self.smoothing = smoothing
        self.radius_samples = None if radius_samples is None else int(radius_samples)

    def check_orders(self, orders):
        worst = max(orders.values(), default=0)
        if worst >= self.degree:
            name = max(orders, key=orders.get)
            raise DataError(f"derivative order {worst} of {name} needs a spline of degree > {worst}",
                            fix="use degree 5 (orders up to 4)")

    def spacing(self, n: int) -> int:
        return self.knot_spacing if self.knot_spacing is not None else max(n // 50, 2 * self.degree)

    def derivatives(self, t, x, max_order, jump_times=()):
        from scipy.interpolate import LSQUnivariateSpline, UnivariateSpline
        t = np.asarray(t, dtype=float)
        x = np.asarray(x, dtype=float)
        _check_grid(t)
        self.check_orders({"signal": max_order})
        cuts = [0] + [int(np.searchsorted(t, tj)) for tj in sorted(jump_times) if t[0] < tj < t[-1]] + [len(t)]
        out = np.full((max_order + 1, len(t)), np.nan)
        step = self.spacing(len(t))
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b - a <= 2 * (self.degree + 1):
                continue  # too short to fit: left NaN (masked)
            ts, xs = t[a:b], x[a:b]
            if self.smoothing is not None:
                spl = UnivariateSpline(ts, xs, k=self.degree, s=self.smoothing * (b - a) * noise_sigma(xs, ts) ** 2)
            else:
                knots = ts[step:len(ts) - step:step]
                spl = LSQUnivariateSpline(ts, xs, knots, k=self.degree)
            for k in range(max_order + 1):
                out[k, a:b] = spl.derivative(k)(ts) if k else spl(ts)
        return out

    def _radius_samples(self, n: int) -> int:
        return self.radius_samples if self.radius_samples is not None else self.spacing(n)

    def radius(self, t):
        t = np.asarray(t, dtype=float)
        return float(self._radius_samples(len(t)) * np.max(np.diff(t)))

    def edge(self, n):
        return self._radius_samples(n)

    def describe(self):
        return {"name": self.name, "degree": self.degree, "knot_spacing": self.knot_spacing,
                "smoothing": self.smoothing, "radius_samples": self.radius_samples}

    def resolved(self, n, orders):
        d = self.describe()
        d["knot_spacing"] = None if self.smoothing is not None else self.spacing(n)
        d["radius_samples"] = self._radius_samples(n)
        return d


@register
class Given(Differentiator):
    """Derivatives computed elsewhere (e.g. autograd of a fitted R-PINN surrogate from ``rpinn learn``).

    Parameters
    ----------
    jets : mapping
        ``(name, order) -> array`` on the data's time grid.
    radius_time : float
        Masked time distance around input jumps (0: trust the given values).
    """

    name = "given"

    def __init__(self, jets: Mapping[Jet, np.ndarray] | None = None, radius_time: float = 0.0, edge_samples: int = 0):
        self._jets = {k: np.asarray(v, dtype=float) for k, v in (jets or {}).items()}
        self.radius_time = float(radius_time)
        self.edge_samples = int(edge_samples)

    def derivatives(self, t, x, max_order, jump_times=()):
        raise DataError("the 'given' differentiator needs signal names", fix="call jets() instead")

    def jets(self, t, signals, orders, jump_times=()):
        out = {}
        for name in sorted(orders):
            for k in range(orders[name] + 1):
                if (name, k) not in self._jets:
                    if k == 0 and name in signals:
                        out[(name, 0)] = np.asarray(signals[name], dtype=float)
                        continue
                    raise DataError(f"no estimate of {name}{chr(39) * k if k <= 3 else f'^({k})'} was given",
                                    fix="pass every jet the ARRs need, or use savgol/spline")
                v = self._jets[(name, k)]
                if v.shape != np.shape(t):
                    raise DataError(f"given jet ({name}, {k}) has shape {v.shape}, data have {np.shape(t)}",
                                    fix="evaluate the surrogate on the data's time grid")
                out[(name, k)] = v
        return out

    def radius(self, t):
        return self.radius_time

    def edge(self, n):
        return self.edge_samples

    def describe(self):
        return {"name": self.name, "radius_time": self.radius_time}


def make_differentiator(spec: str | Differentiator | None = None, **options) -> Differentiator:
    """A differentiator by name (``savgol``, ``spline``) with options, or pass one through."""
    if spec is None:
        spec = "savgol"
    if isinstance(spec, Differentiator):
        return spec
    if spec not in REGISTRY:
        raise DataError(f"unknown differentiator {spec!r}", fix=f"use one of {', '.join(sorted(REGISTRY))}")
    try:
        return REGISTRY[spec](**options)
    except TypeError as exc:
        raise DataError(f"bad options for differentiator {spec!r}: {exc}", fix="see its docstring") from None
