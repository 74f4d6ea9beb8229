"""Linear single-track (bicycle) car towing the caster wheel at a hitch behind it.

References: the classical linear single-track model (e.g. Mitschke & Wallentowitz;
Rajamani, *Vehicle Dynamics and Control*, ch. 2).

State (small heading angles, linearised): lateral velocity of the centre of mass in the
car frame v_y, yaw rate r, heading psi_c, lateral position Y of the centre of mass; the
forward speed U is held by the car's drive, X = U t.

    m (v_y' + U r) = F_yf + F_yr + F_hy
    I_z r'         = a F_yf - b F_yr - d F_hy,           d = b + d_hitch
    F_yf = C_f (delta - (v_y + a r)/U),  F_yr = C_r (-(v_y - b r)/U)
    psi_c' = r,  Y' = U psi_c + v_y

F_hy is the lateral force of the trailer on the car in the car frame: the trailer's
``F_hitch_x, F_hitch_y`` (force of the king pin on the towed structure, ground frame)
reversed and rotated by psi_c. The longitudinal force is taken by the drive (it enters
only the drive power).

Sign conventions: ground X forward, Y to the left, psi_c counter-clockwise, delta
positive to the left: the same ground frame as TowedWheel's inputs (v = hitch velocity
along X, w along Y, wdot = dw/dt). The towed wheel keeps X as its towing direction, so
the coupling is valid for small heading angles of the car (a lane change, not a turn);
the hitch outputs are linearised like the model (v = U, w = dY_hitch/dt, wdot = dw/dt
exactly, so that w and wdot are consistent).

Time stepping: the model is linear time-invariant with inputs held over a step, so each
step is exact: s(t+h) = Phi(h) s(t) + Gamma(h) u with Phi, Gamma from one matrix
exponential (cached per h). No stiffness limit at the low speeds of the rig.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import expm

from ..errors import StepRejected
from ..params import ParameterError
from ..numeric import NumOrArray
from .params import CarParams, PlanarCarParams, check_vehicle_inputs

__all__ = ["BicycleCar", "lane_path", "OUTPUTS", "UNITS", "steady_state_cornering"]

OUTPUTS = ("v", "w", "wdot", "X", "Y", "psi_c", "r", "v_y", "delta_applied", "Y_hitch", "P_hitch",
           "P_drive", "a_y")
UNITS = {"v": "m/s", "w": "m/s", "wdot": "m/s^2", "X": "m", "Y": "m", "psi_c": "rad",
         "r": "rad/s", "v_y": "m/s", "delta_applied": "rad", "Y_hitch": "m", "P_hitch": "W",
         "P_drive": "W", "a_y": "m/s^2"}


def lane_path(X: NumOrArray, c: CarParams | PlanarCarParams
              ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
    """ISO-style double lane change: (Y, dY/dX, d2Y/dX2) of the reference path at X.

    Quintic transitions up by lane_offset over lane_change_length, a straight section
    of lane_hold_length, and the same back.
    """
    X = np.asarray(X, dtype=float)
    Lc, Lh, x0, A = c.lane_change_length, c.lane_hold_length, c.lane_start, c.lane_offset

    def q(s: NumOrArray) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
        s = np.clip(s, 0.0, 1.0)
        return (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4),
                (60 * s - 180 * s ** 2 + 120 * s ** 3))

    s1 = (X - x0) / Lc
    s2 = (X - x0 - Lc - Lh) / Lc
    y1, d1, dd1 = q(s1)
    y2, d2, dd2 = q(s2)
    in1 = (s1 > 0) & (s1 < 1)
    in2 = (s2 > 0) & (s2 < 1)
    Y = A * (y1 - y2)
    dY = A / Lc * (np.where(in1, d1, 0.0) - np.where(in2, d2, 0.0))
    ddY = A / Lc ** 2 * (np.where(in1, dd1, 0.0) - np.where(in2, dd2, 0.0))
    return Y, dY, ddY


def steady_state_cornering(c: CarParams, delta: float) -> dict[str, Any]:
    """Closed form of the linear model's steady cornering (no trailer force).

    r = U delta/(L + K U^2) with the understeer gradient K = (m/L)(b/C_f - a/C_r);
    v_y = b r - m U^2 a r/(L C_r).
    """
    L = c.a_f + c.b_r
    K = c.m_car / L * (c.b_r / c.C_f - c.a_f / c.C_r)
    r = c.U * delta / (L + K * c.U ** 2)
    vy = c.b_r * r - c.m_car * c.U ** 2 * c.a_f * r / (L * c.C_r)
    return {"r": r, "v_y": vy, "a_y": c.U * r, "K_us": K}


class BicycleCar:
    """The car, stepped with held inputs (delta, trailer force); exact LTI steps."""

    def __init__(self, c: CarParams, t0: float = 0.0) -> None:
        self.c = c
        m, I, a, b, Cf, Cr, U = c.m_car, c.I_z, c.a_f, c.b_r, c.C_f, c.C_r, c.U
        d = b + c.d_hitch
        self.d = d
        # s = [v_y, r, psi_c, Y];  u = [delta, F_hy (car frame, on the car)]
        self.A = np.array([
            [-(Cf + Cr) / (m * U), (b * Cr - a * Cf) / (m * U) - U, 0.0, 0.0],
            [(b * Cr - a * Cf) / (I * U), -(a * a * Cf + b * b * Cr) / (I * U), 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [1.0, 0.0, U, 0.0]])
        self.B = np.array([[Cf / m, 1.0 / m], [a * Cf / I, -d / I], [0.0, 0.0], [0.0, 0.0]])
        self.s = np.zeros(4)
        self.t = float(t0)
        self.t0 = float(t0)
        self.X = 0.0
        self._cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.u = np.zeros(2)
        self.delta = self.steering(self.t, 0.0)
        self.W_hitch = 0.0
        self.out = self._outputs(0.0, 0.0)

    def steering(self, t: float, delta_in: float) -> float:
        c = self.c
        if c.manoeuvre == 0:
            return float(delta_in)
        if c.manoeuvre == 2:
            return c.delta0
        X = c.U * (t - self.t0)
        _, dY, ddY = lane_path(X, c)
        kappa = float(ddY) / (1.0 + float(dY) ** 2) ** 1.5
        L = c.a_f + c.b_r
        K = c.m_car / L * (c.b_r / c.C_f - c.a_f / c.C_r)
        return float((L + K * c.U ** 2) * kappa)  # steady-state inverse of the path curvature

    def _phi(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        if h not in self._cache:
            n = 4
            M = np.zeros((n + 2, n + 2))
            M[:n, :n] = self.A * h
            M[:n, n:] = self.B * h
            E = expm(M)
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[h] = (E[:n, :n], E[:n, n:])
        return self._cache[h]

    def _force_car_frame(self, F_hx: float, F_hy: float) -> float:
        """Lateral force on the car in its frame from the trailer's hitch force outputs."""
        ps = self.s[2]
        return -(-math.sin(ps) * F_hx + math.cos(ps) * F_hy)

    def step(self, h: float, delta_in: float = 0.0, F_hx: float = 0.0,
             F_hy: float = 0.0) -> None:
        check_vehicle_inputs(delta=delta_in, F_hitch_x=F_hx, F_hitch_y=F_hy)
        if not (math.isfinite(h) and h > 0):
            raise ParameterError(f"communication step h = {h} must be finite and > 0")
        before = self.get_state()   # restored if the step runs away
        self.delta = self.steering(self.t, delta_in)
        self.u = np.array([self.delta, self._force_car_frame(F_hx, F_hy)])
        P_before = self.out["P_hitch"]
        with np.errstate(all="ignore"):
            Phi, Gam = self._phi(h)
            self.s = Phi @ self.s + Gam @ self.u
            self.t += h
            self.X = self.c.U * (self.t - self.t0)
            self.out = self._outputs(F_hx, F_hy)
            self.W_hitch += 0.5 * h * (P_before + self.out["P_hitch"])
        flat = [*self.s, self.t, self.X, self.W_hitch, *self.out.values()]
        if not all(math.isfinite(float(x)) for x in flat):
            # before: h = 1e300 (or a huge hitch force) answered OK with NaN outputs
            self.set_state(before)
            raise StepRejected(
                f"non-finite car state after the step h = {h:g} s (inputs delta = "
                f"{delta_in:g}, F_hitch_x = {F_hx:g}, F_hitch_y = {F_hy:g}): the step is "
                f"not taken, the state before it is kept")

    def _outputs(self, F_hx: float, F_hy: float) -> dict[str, Any]:
        c = self.c
        vy, r, ps, Y = self.s
        sdot = self.A @ self.s + self.B @ self.u
        U, d = c.U, self.d
        # hitch point kinematics, linearised like the model (small heading angles):
        # Y_hitch = Y - d psi_c, so w = dY_hitch/dt = U psi_c + v_y - d r and wdot = dw/dt
        # exactly (a consistent pair keeps the trailer's energy balance exact); v = U
        v = U
        w = U * ps + vy - d * r
        wdot = U * r + sdot[0] - d * sdot[1]
        P_hitch = F_hx * v + F_hy * w  # power the car delivers to the trailer at the hitch
        return {"v": v, "w": w, "wdot": wdot, "X": self.X, "Y": Y, "psi_c": ps, "r": r,
                "v_y": vy, "delta_applied": self.delta, "Y_hitch": Y - d * ps, "P_hitch": P_hitch,
                "P_drive": F_hx * U, "a_y": sdot[0] + U * r}

    def get_state(self) -> dict[str, Any]:
        return {"s": [float(x) for x in self.s], "t": self.t, "t0": self.t0, "X": self.X,
                "u": [float(x) for x in self.u], "delta": self.delta, "W_hitch": self.W_hitch,
                "out": {k: float(v) for k, v in self.out.items()}}

    def set_state(self, st: dict[str, Any]) -> None:
        self.s = np.array(st["s"], dtype=float)
        self.t, self.t0, self.X = float(st["t"]), float(st["t0"]), float(st["X"])
        self.u = np.array(st["u"], dtype=float)
        self.delta = float(st["delta"])
        self.W_hitch = float(st["W_hitch"])
        self.out = dict(st["out"])
