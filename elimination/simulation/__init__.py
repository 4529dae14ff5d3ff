"""Simulation of polynomial DAE models: ``simulate(model, ...) -> SimulationResult``.

See ``docs/simulation.md`` for the ``simulation:`` section of a model file.
"""
from .run import SimulationResult, simulate
from .spec import FaultInjection, parse_fault

__all__ = ["simulate", "SimulationResult", "FaultInjection", "parse_fault"]
