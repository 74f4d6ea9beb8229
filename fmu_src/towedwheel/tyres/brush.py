"""The delayed brush model: the exact stretched string with zero relaxation length.

Sigma = 0 (the model of ref. [22] of the paper): bristles of stiffness k_b and damping
b_b per unit length on the patch [-a, a] only, leading-edge deflection 0, each bristle
tip keeping its ground position while it sticks (a distributed delay 0 .. 2a/v).  With
sigma = 0 the string's exponential tails have zero length and carry no stiffness; the
simulation keeps the string's trailing-edge term of the release (the b sigma tail
rate, which vanishes with sigma), so nothing of a carcass remains.

Two mappings of the same wheel (J_A, b_t, a, l, v):

- ``brush``: the bristles of the string, k_b = k, b_b = b.  Its cornering stiffness is
  C_alpha = 2 k a^2, a fraction a^2/(a + sigma)^2 of the string's (5.4 % at Table 1),
  and its natural frequency (eq. (8) with sigma = 0), V and zeta differ from the
  string's;
- ``brush_matched``: k_b = kappa k, b_b = kappa b with kappa = (1 + Sigma)^2, so that
  C_alpha = 2 k_b a^2 = 2 k (a + sigma)^2 is the string's (and the bristles' damping
  time b/k is kept).

At a point (V, L, Sigma, zeta, B) of the string's chart the brush sees (``brush_point``)

    V_b = V sqrt(N/(kappa N_b)),   zeta_b = zeta (kappa N_b + B)/(N + B) sqrt(N/(kappa N_b)),
    B_b = B/kappa,   N_b = L^2 + 1/3,   kappa = 1 or (1 + Sigma)^2.

Linear stability: eq. (14) at Sigma = 0 (``towedwheel.linear``); simulation: the
string's linear simulation with sigma = 0 and k_b, b_b.
"""

from __future__ import annotations

import math
from typing import Any

from ..params import DimensionlessParams, TowedWheelParams, stiffness_integral_dimless
from .charfun import Characteristic, StringCharacteristic
from .stretched_string import StretchedString

__all__ = ["Brush", "BrushMatched", "brush_point", "brush_point_raw", "matched_kappa"]


def matched_kappa(Sigma: float) -> float:
    """kappa = (1 + Sigma)^2: bristle stiffness of the C_alpha-matched brush over k."""
    return (1.0 + Sigma) ** 2


def brush_point(d: DimensionlessParams, kappa: float = 1.0) -> DimensionlessParams:
    """The brush's own dimensionless parameters at the string's point ``d``."""
    return DimensionlessParams(**brush_point_raw(d.V, d.L, d.Sigma, d.zeta, d.B, kappa))


def brush_point_raw(V: float, L: float, S: float, z: float, B: float,
                    kappa: float = 1.0) -> dict[str, Any]:
    N = stiffness_integral_dimless(L, S)
    Nb = kappa * (L * L + 1.0 / 3.0)
    r = math.sqrt(N / Nb)
    return {"V": V * r, "L": L, "Sigma": 0.0, "zeta": z * (Nb + B) / (N + B) * r,
            "B": B / kappa}


class Brush(StretchedString):
    name = "brush"
    label = "brush (Sigma = 0, delayed; k_b = k)"
    applies_as = "brush"

    def __init__(self, wheel: TowedWheelParams, extra: Any = None) -> None:
        # the check (v > 0) runs on the bristles' wheel, which keeps the towing speed
        kappa = self.kappa(wheel.sigma / wheel.a)
        super().__init__(wheel.replace(sigma=0.0, k=kappa * wheel.k, b=kappa * wheel.b),
                         extra)
        self.const = dict(self.const)

    @staticmethod
    def kappa(Sigma: float) -> float:
        return 1.0

    def characteristic(self, d: DimensionlessParams) -> Characteristic:
        return StringCharacteristic(brush_point(d, self.kappa(d.Sigma)))


class BrushMatched(Brush):
    name = "brush_matched"
    label = "brush (Sigma = 0, delayed; C_alpha matched)"
    applies_as = "brush_matched"

    @staticmethod
    def kappa(Sigma: float) -> float:
        return matched_kappa(Sigma)
