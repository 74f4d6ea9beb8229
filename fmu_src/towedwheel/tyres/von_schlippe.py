"""von Schlippe-Dietrich: leading- and trailing-point deflections, discrete delay 2a/v.

The leading-edge deflection q1 obeys the exact law of the string,
dq1/dt = -(u/sigma) q1 - (v_y + a r); the trailing point is the tread particle that
touched down at the leading edge tau = 2a/v ago and stuck to the ground since, so (small
angles, ground lateral position of a tread point Y = y_c + x psi + q)

    q2(t) = y_c(t-tau) + a psi(t-tau) + q1(t-tau) - y_c(t) + a psi(t)

(on the caster y_c = -l psi: q2 = (l+a) psi - (l-a) psi(t-tau) + q1(t-tau), eq. (7) at
x = -a).  The contact line is the straight line q1 .. q2, with the exponential tails of
eq. (5); force and moment from ``straight_tangent.line_contact_forces``.  Steady state =
the exact string's.  On the caster its characteristic function is a retarded
quasi-polynomial with the delay 1 (T units), counted with the certified argument
principle of ``towedwheel.linear.roots``.
"""

from __future__ import annotations

import numpy as np

from ._dimless import consts, mass_part, pa, pm
from .base import Kinematics, Past, Rates, Tyre, TyreOutputs
from .straight_tangent import line_contact_forces

__all__ = ["VonSchlippe", "char_parts"]


def char_parts(V: float, L: float, S: float, z: float,
               B: float) -> tuple[np.ndarray, np.ndarray]:
    """(p, r) with (Sigma lambda + 2) x characteristic function = p + r e^-lambda."""
    k = consts(V, L, S, z, B)
    N, be, c, m = k["N"], k["beta"], k["c"], k["m"]
    d = np.array([2.0, S])
    P1 = S * np.array([2.0, L - 1.0])          # Q1 (Sigma lambda + 2)
    P2a = (L + 1.0) * d                         # Q2 (Sigma lambda + 2) = P2a + E P2b
    P2b = pa(P1, -(L - 1.0) * d)
    one_b = np.array([1.0, be])

    def lf_m(Ssum: np.ndarray, Ddiff: np.ndarray) -> np.ndarray:
        return pa(pm(one_b, pa(c * L * Ssum, -m * Ddiff)), -2.0 * be * c * Ssum)

    p = pa(pm(mass_part(V, k), d), lf_m(pa(P1, P2a), pa(P1, -P2a)) / N)
    r = lf_m(P2b, -P2b) / N
    return p, r


class VonSchlippe(Tyre):
    name = "von_schlippe"
    label = applies_as = "von Schlippe-Dietrich"
    needs_sigma = True
    n_states = 1
    delay = "discrete"
    char_parts = staticmethod(char_parts)

    def rates(self, t: float, z: np.ndarray, kin: Kinematics, past: Past = None) -> Rates:
        if past is None:
            raise TypeError(f"the {self.name} model has a delay: rates() needs its history")
        p = self.wheel
        a = p.a
        q1 = z[0]
        q1dot = -(kin.u / p.sigma) * q1 - (kin.v_y + a * kin.r)
        N = past.steps
        dk = past.kin(np.array([N]))
        zz, zd = past.z(np.array([N]))
        q2 = dk["y_c"][0] + a * dk["psi"][0] + zz[0, 0] - kin.y_c + a * kin.psi
        q2dot = dk["ydot_c"][0] + a * dk["r"][0] + zd[0, 0] - kin.ydot_c + a * kin.r
        F, M = line_contact_forces(p, q1, q2, q1dot, q2dot, kin.u)
        return np.array([q1dot]), TyreOutputs(F, M, {"q_L": q1, "q_R": q2})
