"""TMeasy lateral first-order dynamics (Rill) with its steady-state force curve.

Rill's first-order tyre dynamics: the tread base deflects by y (along +y) against the
carcass stiffness c_y and damping d_y, and the force it transmits equals the steady-state
force of the slip of the contact point, whose lateral velocity is v_y + dy/dt:

    c_y y + d_y dy/dt = F^S(s),   s = -(v_y + dy/dt)/v*,   v* = |u| + v_N,

solved for dy/dt with Rill's secant linearisation f = F^S(s_k)/s_k at the kinematic slip
s_k = -v_y/v*:

    dy/dt = -(v* c_y y + f v_y)/(v* d_y + f),    F_y = c_y y + d_y dy/dt,
    M_z = -n(s) F_y.

Steady-state curve (Rill): F^S(s) = dF0 s/(1 + S(S + dF0 s_M/F_M - 2)), S = s/s_M, up to
the maximum F_M at s_M; a cubic blend F_M - (F_M - F_S) S'^2 (3 - 2 S') to F_S at s_S;
F_S beyond; odd in s.  Pneumatic trail n(s) = n_0 (1 - |s|/s_0), 0 beyond s_0 (Rill's
negative overshoot omitted).  Left out: TMeasy's bore torque (the turning resistance of
the patch against the yaw rate r), its longitudinal and combined slip, and camber; the
caster benchmark needs the lateral force and the aligning torque only, and a bore
torque would add damping of psi that the other models do not have.  Mapping: dF0 = C_alpha = 2 k (a + sigma)^2,
c_y = 2 k (a + sigma) (relaxation length dF0/c_y = a + sigma), d_y = 2 b (a + sigma),
F_M = mu_s F_z, F_S = mu_d F_z, s_M, s_S, n_0, s_0 from ``TyreModelParams``.  Linearised
(f = dF0, v_N = 0) the characteristic equation on the caster is a cubic; it equals the
Pacejka relaxation model's for b = 0.  Slip power: P = -F_y (v_y + dy/dt) >= 0.
"""

from __future__ import annotations

import numpy as np

from ..numeric import NumOrArray
from ..params import DimensionlessParams, TowedWheelParams
from ._dimless import consts, trail_point_parts
from .base import Kinematics, Past, Rates, Tyre, TyreOutputs
from .charfun import Characteristic, QuasiPolynomial
from .params import TyreModelParams

__all__ = ["TMeasy", "char_parts", "steady_force"]


def steady_force(s: NumOrArray, dF0: float, sM: float, FM: float, sS: float,
                 FS: float) -> NumOrArray:
    """Rill's steady-state force curve F^S(s), vectorised, odd in s."""
    s = np.asarray(s, dtype=float)
    x = np.abs(s)
    out = np.empty_like(x)
    m1 = x <= sM
    S = x[m1] / sM
    out[m1] = dF0 * x[m1] / (1.0 + S * (S + dF0 * sM / FM - 2.0))
    m2 = (x > sM) & (x < sS)
    S2 = (x[m2] - sM) / (sS - sM)
    out[m2] = FM - (FM - FS) * S2 * S2 * (3.0 - 2.0 * S2)
    out[x >= sS] = FS
    return np.sign(s) * out


def char_parts(V: float, L: float, S: float, z: float, B: float, n0_rel: float = 1.0
               ) -> tuple[np.ndarray, np.ndarray]:
    """(p, 0): linearised characteristic polynomial times (2 + (1 + Sigma + 2 beta) lambda)."""
    k = consts(V, L, S, z, B)
    return trail_point_parts(V, L, k, np.array([2.0, k["c"] + 2.0 * k["beta"]]),
                             k["t"] * n0_rel)


class TMeasy(Tyre):
    name = "tmeasy"
    label = "TMeasy (Rill)"
    applies_as = "TMeasy"
    n_states = 1
    nonlinear = True

    def __init__(self, wheel: TowedWheelParams,
                 extra: TyreModelParams | None = None) -> None:
        extra = extra if extra is not None else TyreModelParams()
        super().__init__(wheel, extra)
        c = self.const
        self.dF0 = c["C_alpha"]
        self.FM = wheel.mu_s * wheel.F_z
        self.FS = wheel.mu_d * wheel.F_z
        self.sM = extra.tm_sM_rel * 3.0 * wheel.mu_s * wheel.F_z / self.dF0
        self.sS = extra.tm_sS_rel * self.sM
        self.n0 = extra.tm_n0_rel * c["t_p"]
        self.s0 = extra.tm_s0_rel * self.sS
        self.vN = extra.tm_v_N

    def force_curve(self, s: NumOrArray) -> NumOrArray:
        return steady_force(s, self.dF0, self.sM, self.FM, self.sS, self.FS)

    def trail(self, s: NumOrArray) -> NumOrArray:
        x = np.abs(np.asarray(s, dtype=float))
        return np.where(x < self.s0, self.n0 * (1.0 - x / self.s0), 0.0)

    def rates(self, t: float, z: np.ndarray, kin: Kinematics, past: Past = None) -> Rates:
        c = self.const
        y = z[0]
        vs = abs(kin.u) + self.vN
        sk = -kin.v_y / vs
        if abs(sk) < 1e-9 * max(self.sM, 1e-300):
            f = self.dF0
        else:
            f = float(self.force_curve(sk)) / sk
        ydot = -(vs * c["c_y"] * y + f * kin.v_y) / (vs * c["d_y"] + f)
        F = c["c_y"] * y + c["d_y"] * ydot
        v_slip = kin.v_y + ydot
        s = -v_slip / vs
        M = -float(self.trail(s)) * F
        return np.array([ydot]), TyreOutputs(F, M, {"y": y, "slip": s, "P_slip": -F * v_slip})

    def characteristic(self, d: DimensionlessParams) -> Characteristic:
        return QuasiPolynomial(*char_parts(d.V, d.L, d.Sigma, d.zeta, d.B,
                                           self.extra.tm_n0_rel))
