"""Nonlinear towed-wheel solver: stretched-string tyre with partial sliding.

See ``model`` (equations, sign conventions), ``solver`` (the interface: ``base``, the schemes ``fast`` and ``reference``, ``make_solver``),
``simulate`` (convenience driver and summary) and docs/nonlinear_model.md.
"""

from .model import OUTPUT_NAMES, UNITS
from .base import NonlinearSolver
from .fast import FastScheme
from .reference import ReferenceScheme
from .solver import make_solver
from .simulate import SimulationResult, simulate, summarize

__all__ = ["OUTPUT_NAMES", "UNITS", "FastScheme", "NonlinearSolver", "ReferenceScheme",
           "make_solver", "SimulationResult", "simulate", "summarize"]
