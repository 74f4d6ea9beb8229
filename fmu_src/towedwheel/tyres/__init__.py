"""Reference tyre models on the caster wheel: the tyre-model benchmark (issue 6).

One interface (``base.Tyre``: parameters, state and contact data kept apart; plain-float
kinematic inputs u, v_y, r, psi, y_c, ydot_c; outputs F_y, M_z; SI units, signs in
``base``), one module per model, a common caster-wheel simulator (``caster``), linear
stability with the root machinery of the stretched string (``charfun``, ``linear``),
the benchmark: one pipeline (``pipeline``: the rows, the table, the files) with two
back-ends, the reference models evaluated natively (``benchmark``) and any tyre FMU with
the interface in the caster-wheel harness (``harness``, ``benchmark-tyres --fmu``), and
its CLI ``towedwheel benchmark-tyres`` (``cli``); the reference models as the FMU
``TyreModels`` (``fmu_adapter``, ``fmu_variables``).
Parameter mappings and characteristic equations: docs/tyre_models.md.
"""

from .base import Kinematics, Tyre, TyreOutputs
from .brush import Brush, BrushMatched
from .pacejka_relaxation import PacejkaRelaxation
from .straight_tangent import StraightTangent
from .stretched_string import StretchedString, nonlinear_available
from .tmeasy import TMeasy
from .von_schlippe import VonSchlippe

#: benchmark order: the reference first
MODELS = {cls.name: cls for cls in (StretchedString, Brush, BrushMatched, VonSchlippe,
                                     StraightTangent, PacejkaRelaxation, TMeasy)}

__all__ = ["Kinematics", "Tyre", "TyreOutputs", "MODELS", "StretchedString", "Brush",
           "BrushMatched",
           "VonSchlippe", "StraightTangent", "PacejkaRelaxation", "TMeasy",
           "nonlinear_available"]
