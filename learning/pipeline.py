"""One call from a model (or a bundle) to fitted parameters: :func:`fit_model`.

The policy that sits between the two halves of rpinn: where the ARRs come from
(a bundle as given, or ``source.derive()``), where the data come from (a data set
as given, a file read for the source's signals, or ``source.simulate(seed=...)``),
and the configuration (a :class:`FitConfig`, a JSON file of its fields, or the
defaults). Then :func:`rpinn.learning.fit.fit` does the work.

``learning/`` never imports the symbolic engine, so a model is duck-typed: any
object with ``derive() -> ArrBundle``, ``simulate(seed=...) -> data set`` and
``load_data(path) -> DataSet`` (:class:`rpinn.elimination.model.Model` has them).
"""
from __future__ import annotations

import os
from typing import Any

from rpinn.elimination.arr import ArrBundle, DataError, TrainingError, load_data

from .config import FitConfig
from .fit import fit
from .refinement import REFINE_MODES, data_warnings
from .refinement import refine as refine_result
from .result import FitResult

__all__ = ["fit_model"]


def fit_model(source: Any, data: Any = None, config: FitConfig | str | os.PathLike | None = None, *,
              seed: int = 0, progress=None, refine: str = "output-error",
              refine_seconds: float = 30.0) -> FitResult:
    """Fit the unknown parameters of ``source`` to ``data``.

    Parameters
    ----------
    source : ArrBundle or model
        A bundle is used as it is; a model (duck-typed, see the module docstring) is
        derived with its default method.
    data : DataSet-like, path or None
        A data set is used as it is; a path (CSV or ``.npz``) is read for the source's
        inputs and outputs; ``None`` simulates the model's default data set with ``seed``
        (a bundle has no model to simulate: then ``data`` is required).
    config : FitConfig, path or None
        A configuration, a JSON file of :class:`FitConfig` fields
        (:meth:`FitConfig.from_file`), or ``None`` for ``FitConfig(seed=seed)``. It is validated.
    seed : int
        Seed of the simulated data (and of the networks when ``config`` is None).
    progress : callable, optional
        Passed to :func:`~rpinn.learning.fit.fit`.
    refine : ``"output-error"`` (default) or ``"none"``
        After the R-PINN, refine its estimates by output-error least squares on the model's
        simulator (:func:`rpinn.learning.refinement.refine`; needs a model, not a bundle alone).
        The result keeps both sets of estimates and says which it reports and why.
    refine_seconds : float
        CPU-time budget of each output-error solve of the refinement (all of them together: twice
        that, :data:`rpinn.learning.refinement.TOTAL_BUDGET`).

    Raises
    ------
    DataError
        No data for a bundle, or a data file that does not fit the source's signals.
    TrainingError
        A bad configuration, or a fit that cannot proceed.

    Examples
    --------
    >>> from rpinn.systems import load                          # doctest: +SKIP
    >>> result = fit_model(load("friction"), seed=0)            # doctest: +SKIP
    >>> print(result.table())                                   # doctest: +SKIP
    """
    if config is None:
        config = FitConfig(seed=seed)
    elif not isinstance(config, FitConfig):
        config = FitConfig.from_file(config)
    config = config.validate()
    if refine not in REFINE_MODES:
        raise TrainingError(f"unknown refinement {refine!r}", where="option refine",
                            fix=f"use one of {', '.join(REFINE_MODES)}")
    bundle = source if isinstance(source, ArrBundle) else source.derive()
    data = _data(source, bundle, data, seed)
    result = fit(bundle, data, config, progress=progress)
    guesses = {p["name"]: float(p["guess"]) for p in bundle.parameters if p.get("guess") is not None}
    refine_result(result, source, data, mode=refine, seconds=refine_seconds, guesses=guesses)
    return data_warnings(result, bundle)


def _data(source: Any, bundle: ArrBundle, data: Any, seed: int):
    if isinstance(data, (str, os.PathLike)):
        if hasattr(source, "load_data"):
            return source.load_data(data)
        return load_data(data, inputs=bundle.signal_names("input"), outputs=bundle.signal_names("output"),
                         system=bundle.system)
    if data is not None:
        return data
    if not hasattr(source, "simulate"):
        raise DataError(f"the bundle of {bundle.system!r} has no model to simulate", where="data",
                        fix="give --data FILE, or pass the YAML model instead of the bundle")
    return source.simulate(seed=seed)
