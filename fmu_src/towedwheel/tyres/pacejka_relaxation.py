"""Pacejka's single-contact-point model with first-order relaxation (creep force).

One contact point under the wheel centre with lateral deflection y (tread relative to
rim, along +y); the point sticks unless it creeps, so

    dy/dt = -(u/sigma_alpha) y - v_y,           sigma_alpha = a + sigma,
    F_y = c_y y + d_y dy/dt,   M_z = -t_p F_y,

c_y = 2 k (a + sigma) (lateral stiffness of the string under a uniform deflection),
d_y = 2 b (a + sigma), C_alpha = c_y sigma_alpha = 2 k (a + sigma)^2 and
t_p = C_M/C_alpha: steady state = the string's when b = 0 (with b > 0 the string's
steady damping moment is absent).  The transient slip angle is alpha' = y/sigma_alpha.
Characteristic equation on the caster: a cubic.
"""

from __future__ import annotations

import numpy as np

from ._dimless import consts, trail_point_parts
from .base import Kinematics, Past, Rates, Tyre, TyreOutputs

__all__ = ["PacejkaRelaxation", "char_parts"]


def char_parts(V: float, L: float, S: float, z: float,
               B: float) -> tuple[np.ndarray, np.ndarray]:
    """(p, 0): characteristic polynomial times ((1 + Sigma) lambda + 2)."""
    k = consts(V, L, S, z, B)
    return trail_point_parts(V, L, k, np.array([2.0, k["c"]]), k["t"])


class PacejkaRelaxation(Tyre):
    name = "pacejka_relaxation"
    label = applies_as = "Pacejka relaxation"
    n_states = 1
    char_parts = staticmethod(char_parts)

    def rates(self, t: float, z: np.ndarray, kin: Kinematics, past: Past = None) -> Rates:
        c = self.const
        y = z[0]
        ydot = -(kin.u / c["sigma_alpha"]) * y - kin.v_y
        F = c["c_y"] * y + c["d_y"] * ydot
        return np.array([ydot]), TyreOutputs(F, -c["t_p"] * F,
                                             {"y": y, "alpha_transient": y / c["sigma_alpha"]})
