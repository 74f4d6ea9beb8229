"""Straight-tangent approximation of the stretched string (no delay).

The leading-edge deflection q1 = q(a) obeys the exact stretched-string law (eq. (4)
at x = a with the no-kink condition q'(a) = -q(a)/sigma):

    dq1/dt = -(u/sigma) q1 - (v_y + a r),

and the contact line is approximated by the tangent at the leading edge,
q(x) = q1 (sigma + a - x)/sigma, so q(-a) = q2 = q1 (sigma + 2a)/sigma, with the
exponential tails of eq. (5).  Force and moment are those of a straight contact line
between q1 and q2 (``line_contact_forces``): the same distributed k and b as the string
acting on the approximated shape.  Steady state = the exact string's (C_alpha, C_M,
and the steady damping moment, i.e. eq. (15)).  One state, first order: the
characteristic equation on the caster is a cubic (docs/tyre_models.md).
"""

from __future__ import annotations

import numpy as np

from ..numeric import NumOrArray
from ..params import TowedWheelParams
from ._dimless import consts, mass_part, pa, pm
from .base import Kinematics, Past, Rates, Tyre, TyreOutputs

__all__ = ["StraightTangent", "line_contact_forces", "char_parts"]


def line_contact_forces(p: TowedWheelParams, q1: NumOrArray, q2: NumOrArray,
                        q1dot: NumOrArray, q2dot: NumOrArray,
                        u: NumOrArray) -> tuple[NumOrArray, NumOrArray]:
    """F_y, M_z of a straight contact line q1 (x = a) .. q2 (x = -a) with the tails (5).

    F_y = k (a+sigma)(q1+q2) + b (a+sigma)(q1dot+q2dot)
    M_z = k m_a (q1-q2) + b (m_a (q1dot-q2dot) + u (a+sigma)(q1+q2)),
    m_a = a^2/3 + a sigma + sigma^2; b acts on the material rate dq/dt - u dq/dx of the
    shape (the tails' material rates give the u term).
    """
    a, s = p.a, p.sigma
    c1 = a + s
    ma = a * a / 3.0 + a * s + s * s
    F = p.k * c1 * (q1 + q2) + p.b * c1 * (q1dot + q2dot)
    M = p.k * ma * (q1 - q2) + p.b * (ma * (q1dot - q2dot) + u * c1 * (q1 + q2))
    return F, M


def char_parts(V: float, L: float, S: float, z: float,
               B: float) -> tuple[np.ndarray, np.ndarray]:
    """(p, r): characteristic quasi-polynomial (r = 0) times (Sigma lambda + 2)."""
    k = consts(V, L, S, z, B)
    N, be, c, m = k["N"], k["beta"], k["c"], k["m"]
    d = np.array([2.0, S])
    u1 = np.array([2.0, L - 1.0])              # (Q1/Sigma) (Sigma lambda + 2)
    one_b = np.array([1.0, be])
    lf_m = pa(pm(one_b, u1, [2.0 * c * c * L + 2.0 * m]), pm(u1, [-4.0 * be * c * c]))
    return pa(pm(mass_part(V, k), d), lf_m / N), np.zeros(1)


class StraightTangent(Tyre):
    name = "straight_tangent"
    label = "straight tangent"
    applies_as = "straight-tangent"
    needs_sigma = True
    n_states = 1
    char_parts = staticmethod(char_parts)

    def rates(self, t: float, z: np.ndarray, kin: Kinematics, past: Past = None) -> Rates:
        p = self.wheel
        q1 = z[0]
        q1dot = -(kin.u / p.sigma) * q1 - (kin.v_y + p.a * kin.r)
        f = (p.sigma + 2.0 * p.a) / p.sigma
        F, M = line_contact_forces(p, q1, f * q1, q1dot, f * q1dot, kin.u)
        return np.array([q1dot]), TyreOutputs(F, M, {"q_L": q1, "q_R": f * q1})
