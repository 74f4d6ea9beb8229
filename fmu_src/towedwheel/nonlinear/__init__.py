"""Nonlinear towed-wheel solver: stretched-string tyre with partial sliding.

See ``model`` (equations, sign conventions), ``solver`` (the two schemes),
``simulate`` (convenience driver and summary) and docs/nonlinear_model.md.
"""

from .model import OUTPUT_NAMES, UNITS
from .solver import FastScheme, NonlinearSolver, ReferenceScheme, make_solver
from .simulate import SimulationResult, simulate, summarize

__all__ = ["OUTPUT_NAMES", "UNITS", "FastScheme", "NonlinearSolver", "ReferenceScheme",
           "make_solver", "SimulationResult", "simulate", "summarize"]
