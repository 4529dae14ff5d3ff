"""Fault detection and isolation with ARR residuals (numpy and the AST only; no sympy, no torch).

Main entry points (see ``docs/fdi.md``):

- :class:`~rpinn.elimination.fdi.residuals.ResidualGenerator` -- evaluate ARRs on data;
- :func:`~rpinn.elimination.fdi.report.diagnose` -- the whole pipeline on one record (evaluated
  once): thresholds (a fault-free record, records simulated by the model, or the record's first 25 %), alarms, isolation, a report
  that renders itself (``to_text``, ``to_dict``); :func:`~rpinn.elimination.fdi.plots.write_plots` draws it;
- :func:`~rpinn.elimination.fdi.report.calibrate_generator` -- thresholds alone (e.g. for export);
  :func:`~rpinn.elimination.fdi.report.calibrate_from_model` -- from records simulated by the model;
- :func:`~rpinn.elimination.fdi.export.export_python` -- standalone numpy module.
"""
from __future__ import annotations

__all__ = ["ResidualGenerator", "calibrate_generator", "calibrate_from_model", "diagnose", "FdiReport", "write_plots", "export_python",
           "FaultSignature", "isolate"]


def __getattr__(name):  # lazy: importing the package stays cheap
    if name == "ResidualGenerator":
        from .residuals import ResidualGenerator
        return ResidualGenerator
    if name in ("calibrate_generator", "calibrate_from_model", "diagnose", "FdiReport"):
        from . import report
        return getattr(report, name)
    if name == "write_plots":
        from .plots import write_plots
        return write_plots
    if name == "export_python":
        from .export import export_python
        return export_python
    if name in ("FaultSignature", "isolate"):
        from . import isolation
        return getattr(isolation, name)
    raise AttributeError(name)
