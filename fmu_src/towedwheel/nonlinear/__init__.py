"""Nonlinear towed-wheel solver: stretched-string tyre with partial sliding.

See ``model`` (equations, sign conventions), ``solver`` (the interface: ``base``, the schemes ``fast`` and ``reference``, ``make_solver``),
``simulate`` (convenience driver and summary) and docs/nonlinear_model.md.
"""

from .base import NonlinearSolver
from .fast import FastScheme
from .model import OUTPUT_NAMES, UNITS
from .reference import ReferenceScheme
from .simulate import SimulationResult, simulate, summarize
from .solver import make_solver

__all__ = ["OUTPUT_NAMES", "UNITS", "FastScheme", "NonlinearSolver", "ReferenceScheme",
           "make_solver", "SimulationResult", "simulate", "summarize"]
