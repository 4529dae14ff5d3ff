"""Fits over a fleet of records on Dask: :func:`fit_fleet`, one row of estimates per record.

The symbolic side is done once on the client (a model is derived here; its bundle travels with
the model, so workers never derive); each record is fitted by :func:`rpinn.learning.fit_model`
in a worker process of its own, single-threaded (``FitConfig.threads``, default 1). A record that
fails is reported in its row; the others go on. Each row carries the estimate, standard error,
identifiability and status of every parameter (``FitResult.to_dict()``), and the full result
JSON comes back for one ``result.json`` per record.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from rpinn.elimination.arr import ArrBundle
from rpinn.elimination.arr import fleet as F
from rpinn.elimination.arr.source import ModelProxy


class Derived(ModelProxy):
    """A model whose bundle is already derived (``derive()`` returns it): what travels to workers."""

    def __init__(self, model: Any, bundle: ArrBundle):
        super().__init__(model)
        self._bundle = bundle

    def derive(self, *args, **kwargs) -> ArrBundle:
        return self._bundle


def fit_row(result_dict: dict[str, Any]) -> dict[str, Any]:
    """Flat columns of a ``FitResult.to_dict()``: ``P.estimate``, ``P.std_error``, ``P.identifiable``, …"""
    row: dict[str, Any] = {"reported": result_dict.get("reported"), "seconds": result_dict.get("seconds")}
    for name, p in (result_dict.get("parameters") or {}).items():
        for key in ("estimate", "std_error", "identifiable", "status", "rel_error", "true", "rpinn_estimate"):
            row[f"{name}.{key}"] = p.get(key)
    combos = result_dict.get("identifiable_combinations")
    row["identifiable_combinations"] = None if not combos else "; ".join(map(str, combos))
    row["warnings"] = "; ".join(result_dict.get("warnings") or []) or None
    return row


def fit_record(path: str, source: Any, config: Any, *, seed: int = 0, refine: str = "output-error") -> dict[str, Any]:
    """Fit one record (runs on a worker): its row and its result JSON."""
    import torch

    from .pipeline import fit_model
    torch.set_num_threads(max(1, int(getattr(config, "threads", 1) or 1)))
    result = fit_model(source, path, config, seed=seed, refine=refine)
    return {"row": fit_row(result.to_dict()), "json": result.to_json()}


def fit_fleet(source: Any, records: str | Sequence[str], config: Any = None, *, seed: int = 0,
              refine: str = "output-error", results_dir: str | None = None, client: Any = None,
              scheduler: str | None = None, workers: int | None = None, processes: bool = True,
              progress: bool | None = None) -> list[dict[str, Any]]:
    """One row per record: ``record``, ``status`` (``ok``/``error``), ``error``, then the estimates.

    Parameters
    ----------
    source : ArrBundle or model
        A model is derived once here (its bundle shipped with it).
    records : glob, folder, file or list of paths
    config : FitConfig, optional
        The same for every record (default ``FitConfig(seed=seed)``).
    results_dir : folder, optional
        Write ``<record>.result.json`` there for every record that was fitted.
    client, scheduler, workers, processes
        A ``dask.distributed.Client``; else a scheduler address; else a local cluster of
        ``workers`` single-threaded processes (``processes=False``: threads of this process).
    """
    from .config import FitConfig
    paths = F.record_paths(records) if isinstance(records, str) else [str(p) for p in records]
    config = (config or FitConfig(seed=seed)).validate()
    shipped = source if isinstance(source, ArrBundle) else Derived(source, source.derive())
    if results_dir:
        Path(results_dir).mkdir(parents=True, exist_ok=True)
    with F.fleet_client(client, scheduler=scheduler, workers=workers, processes=processes) as c:
        results = F.map_records(c, fit_record, paths, progress=progress, shared={"source": shipped},
                                config=config, seed=seed, refine=refine)
    rows = []
    for path, res in zip(paths, results):
        name = F.record_name(path)
        row = {"record": name, "path": path, "status": "ok" if res["ok"] else "error",
               "error": None if res["ok"] else res["error"]}
        if res["ok"]:
            row.update(res["value"]["row"])
            if results_dir:
                out = Path(results_dir) / f"{name}.result.json"
                out.write_text(res["value"]["json"])
                row["result"] = str(out)
        rows.append(row)
    return rows


__all__ = ["fit_fleet", "fit_record", "fit_row", "Derived"]
