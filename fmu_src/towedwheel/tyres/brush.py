"""The delayed brush model: the exact stretched string with zero relaxation length.

Sigma = 0 (the model of ref. [22] of the paper): bristles of stiffness k and damping b
per unit length on the patch [-a, a] only, no carcass tails, leading-edge deflection 0,
each bristle tip keeping its ground position while it sticks (a distributed delay
0 .. 2a/v).  Same wheel (J_A, b_t, k, b, a, l, v), sigma set to 0; so its natural
frequency (eq. (8) with sigma = 0), V and zeta differ from the string's: at a point
(V, L, Sigma, zeta, B) of the string's chart the brush sees

    V_b = V sqrt(N/N_b),   zeta_b = zeta (N_b + B)/(N + B) sqrt(N/N_b),   N_b = L^2 + 1/3

(``brush_point``).  Linear stability: eq. (14) at Sigma = 0 (``towedwheel.linear``);
simulation: the string's linear simulation with sigma = 0.
"""

from __future__ import annotations

import math

from ..params import DimensionlessParams, TowedWheelParams, check_tyre_model_inputs
from .charfun import StringCharacteristic
from .stretched_string import StretchedString

__all__ = ["Brush", "brush_point"]


def brush_point(d: DimensionlessParams) -> DimensionlessParams:
    """The brush's own dimensionless parameters at the string's point ``d``."""
    return DimensionlessParams(**brush_point_raw(d.V, d.L, d.Sigma, d.zeta, d.B))


def brush_point_raw(V, L, S, z, B) -> dict:
    N = L * L + 1.0 / 3.0 + S * (L * L + 1.0 + S)
    Nb = L * L + 1.0 / 3.0
    r = math.sqrt(N / Nb)
    return {"V": V * r, "L": L, "Sigma": 0.0, "zeta": z * (Nb + B) / (N + B) * r, "B": B}


class Brush(StretchedString):
    name = "brush"
    label = "brush (Sigma = 0, delayed)"

    def __init__(self, wheel: TowedWheelParams, extra=None):
        check_tyre_model_inputs(wheel, "brush", needs_sigma=False)
        super().__init__(wheel.replace(sigma=0.0), extra)
        self.const = dict(self.const)

    def characteristic(self, d: DimensionlessParams):
        return StringCharacteristic(brush_point(d))
