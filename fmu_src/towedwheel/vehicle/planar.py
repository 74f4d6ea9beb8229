"""Nonlinear planar single-track towing vehicle: any heading, drive and brake, standstill.

References: the single-track (bicycle) model with nonlinear axle characteristics
(Mitschke & Wallentowitz, *Dynamik der Kraftfahrzeuge*; Rajamani, *Vehicle Dynamics and
Control*, ch. 2 and 13); the lateral force by Pacejka's Magic Formula (Pacejka, *Tire and
Vehicle Dynamics*, ch. 4), with first-order relaxation of the slip angle (ch. 7), which
keeps the model regular at standstill.

States (SI): ground position X, Y of the centre of mass (CG), heading psi_c (angle of the
car's x axis from the ground X axis, counter-clockwise, any value), forward and lateral
velocity U, V of the CG in the car frame, yaw rate r, and the axles' slip angles
alpha_f, alpha_r (relaxed).

    m (U' - V r) = F_x - F_yf sin(delta) + F_hx
    m (V' + U r) = F_yf cos(delta) + F_yr + F_hy
    I_z r'       = a F_yf cos(delta) - b F_yr - d F_hy,      d = b + d_hitch
    sigma alpha_f' = -v_f - |u_f| alpha_f,  (u_f, v_f) = R(-delta) (U, V + a r)
    sigma alpha_r' = -(V - b r) - |U| alpha_r
    F_y = D sin(C atan(B alpha - E (B alpha - atan(B alpha)))),  D = mu F_z,  B C D = C_alpha

with static axle loads F_zf = m g b/L, F_zr = m g a/L (no load transfer), the drive/brake
force F_x = m a_cmd (a_cmd the drive/brake demand, m/s^2; braking cannot drive the car
backwards: at U = 0 a braking demand holds the car at rest), and (F_hx, F_hy) the
trailer's hitch force on the car in the car frame: TowedWheel's F_hitch_x, F_hitch_y
(force of the king pin on the towed structure, ground frame) reversed and rotated by
-psi_c.  Steady state of the relaxation: alpha_f = delta - atan((V + a r)/U) for small
angles, the kinematic slip; at U = 0 the tyre acts as a lateral spring instead of
dividing by the speed.

The hitch point P lies on the centre line d behind the CG.  Its ground-frame velocity and
acceleration (the outputs for TowedWheel's hitch inputs) are

    v_P = v_G + r R(psi_c) (0, -d)^T ... = v_G + r d (sin psi_c, -cos psi_c),
    a_P = a_G + r' d (sin psi_c, -cos psi_c) + r^2 d (cos psi_c, sin psi_c),

from the state and its derivative at the same instant (a consistent pair).

Low-speed damping (the practice of MF-Tyre/MF-Swift, Pacejka, *Tire and Vehicle
Dynamics*, the low-speed treatment of the transient slip; the VXLOW of tyre property
files): at U = 0 the relaxation reduces to sigma alpha' = -v_slip, so each axle is an
undamped lateral spring of stiffness C_alpha/sigma (160 kN/m front with the defaults),
and after a stop the car sways on it for ever (a 4 cm/s hitch sway measured without
damping); at walking speeds the relaxation's damping, which scales with |U|/sigma, is
still small.  A viscous term on
the axle's lateral slip velocity v_slip (v_f front, V - b r rear), faded out with speed,
removes it:

    F_y = F_MF(alpha) - c_low(U) v_slip,
    c_low(U) = c_vlow (1 + cos(pi |U|/v_low))/2 for |U| < v_low,  0 for |U| >= v_low.

Above v_low the model is exactly the undamped one (results at speed unchanged, bit for
bit); at rest each axle is a Kelvin-Voigt element (spring C_alpha/sigma parallel to
c_vlow), so it still holds a steady side force.  Default c_vlow = 2e4 N s/m: about the
critical damping 2 sqrt(m_axle C_alpha/sigma) of each axle's share of the mass on its
standstill spring (21.9e3 front, 19.9e3 N s/m rear); v_low = 0.1 m/s as the VXLOW of
low-speed tyre property files, below the walking speeds of the scenarios (point M:
0.2978 m/s); the vehicle scenarios set v_low = 1 m/s, so that the damping also acts at
their walking speeds (docs/vehicle_cosim.md: otherwise the trailer's micro-shimmy drives
the barely damped vehicle and the coupled run does not converge in the communication
step).  Range: 0 <= c_vlow <= 1e6 N s/m, and RK4 must resolve the damper
(``h_max c_vlow (1/m_car + max(a_f, b_r)^2/I_z) <= 1.0``, checked at construction).

Time stepping: classical RK4 with the inputs held over the step, sub-steps no longer
than ``h_max``; the clock is ``t = t_base + i dt`` with an integer sub-step counter.  Manoeuvres (``PlanarCarParams.manoeuvre``): 0, steering and drive from
the inputs; 1, a turn: straight at U0 for ``turn_start`` m, then steering ``delta0``
until the heading has turned by ``turn_angle``, then straight, then braking at
``brake_decel`` to a stop after ``brake_start`` s; 2, constant steering ``delta0`` and
drive ``a_cmd0``; 3, the linear TowingCar's double lane change (``bicycle.lane_path``,
quintic transitions by ``lane_offset`` over ``lane_change_length``, held for
``lane_hold_length``, from ``lane_start``) along the CG's path length, steering the
steady-state inverse of the path curvature, ``delta = (L + K U^2) kappa`` with the
linear understeer gradient ``K = (m/L)(b/C_f - a/C_r)`` of the axles' slopes, and the speed
held at U0 by the drive: ``F_x = m_car (k_speed (U0 - U) - V r) + F_yf sin(delta) -
F_hx``, so that ``U' = k_speed (U0 - U)`` (``a_cmd_applied`` = F_x/m_car).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import StepRejected
from ..params import ParameterError
from ..numeric import NumOrArray
from .bicycle import lane_path
from .params import PlanarCarParams, check_vehicle_inputs

__all__ = ["PlanarCar", "OUTPUTS", "UNITS", "magic_formula", "G", "MAX_SUBSTEPS",
           "StepRejected"]

G = 9.81
#: the most RK4 sub-steps of one communication step (tvcore.h: TV_MAX_SUBSTEPS)
MAX_SUBSTEPS = 10_000_000
#: the largest forward speed the sub-step follows (PlanarCar.sub_step_max: the top of the
#: range of U0; tvcore.h: TV_U_RATE_MAX), m/s
U_RATE_MAX = 100.0

OUTPUTS = ("X", "Y", "psi_c", "U", "V", "r", "X_hitch", "Y_hitch", "v_hitch_x", "v_hitch_y", "a_hitch_x",
           "a_hitch_y", "v", "w", "wdot", "delta_applied", "a_cmd_applied", "F_yf", "F_yr",
           "P_hitch", "P_drive")
UNITS = {"X": "m", "Y": "m", "psi_c": "rad", "U": "m/s", "V": "m/s", "r": "rad/s",
         "X_hitch": "m", "Y_hitch": "m",
         "v_hitch_x": "m/s", "v_hitch_y": "m/s", "a_hitch_x": "m/s^2", "a_hitch_y": "m/s^2",
         "v": "m/s", "w": "m/s", "wdot": "m/s^2", "delta_applied": "rad",
         "a_cmd_applied": "m/s^2", "F_yf": "N", "F_yr": "N", "P_hitch": "W", "P_drive": "W"}

_IX, _IY, _IPSI, _IU, _IV, _IR, _IAF, _IAR = range(8)


def magic_formula(alpha: NumOrArray, C_alpha: float, mu: float, F_z: float, C: float,
                  E: float) -> NumOrArray:
    """Pacejka's lateral Magic Formula with peak D = mu F_z and slope B C D = C_alpha.

    Evaluated with the C library's sin and atan (Python's math), as the native car
    (fmu_src/native/tvcore.c) does, so that the two cars agree to the bit on every CPU:
    numpy's arctan (and exp, power, ...) uses its own vector implementation where the
    CPU has AVX-512, which differs from the C library's in the last bit."""
    D = mu * F_z
    B = C_alpha / (C * D)

    def one(a: float) -> float:
        Ba = B * a
        return D * math.sin(C * math.atan(Ba - E * (Ba - math.atan(Ba))))

    if np.ndim(alpha) == 0:
        return one(float(alpha))
    arr = np.asarray(alpha, dtype=float)
    return np.array([one(float(a)) for a in arr.ravel()]).reshape(arr.shape)


class PlanarCar:
    """The vehicle of the module docstring; ``step(h, delta, a_cmd, F_hitch_x, F_hitch_y)``."""

    def __init__(self, c: PlanarCarParams, t0: float = 0.0) -> None:
        self.c = c
        L = c.a_f + c.b_r
        # the damper's decay rate times the sub-step: RK4 is stable to 2.78, accurate to ~1
        stiff = c.h_max * c.c_vlow * (1.0 / c.m_car + max(c.a_f, c.b_r) ** 2 / c.I_z)
        if stiff > 1.0:
            raise ParameterError(
                f"c_vlow = {c.c_vlow:g} N s/m is too stiff for h_max = {c.h_max:g} s: "
                f"h_max c_vlow (1/m_car + max(a_f, b_r)^2/I_z) = {stiff:.3g} must be <= 1 "
                f"(lower c_vlow or h_max)")
        self.Fzf = c.m_car * G * c.b_r / L
        self.Fzr = c.m_car * G * c.a_f / L
        self.s = np.zeros(8)
        self.s[_IX], self.s[_IY], self.s[_IPSI], self.s[_IU] = c.X0, c.Y0, c.psi_c0, c.U0
        self.t0 = float(t0)
        self.k = 0                 # communication steps taken
        # the clock t = t_base + i dt with an integer sub-step counter i (rebased when
        # the sub-step dt changes): no accumulated round-off, and the native car
        # (native/tvcore.c) keeps the same clock
        self.t_base, self.i, self.dt = float(t0), 0, 0.0
        self.t = float(t0)
        self.turned = 0.0          # heading turned so far in manoeuvre 1 (rad)
        self.phase = 0             # manoeuvre 1: 0 straight, 1 turning, 2 straight, 3 brake
        self.dist = 0.0            # path length of the CG (m)
        self.out: dict[str, float] = {}
        self._update_outputs(0.0, 0.0, 0.0, 0.0)

    # -- the model ------------------------------------------------------------------
    def _controls(self, delta_in: float, a_in: float) -> tuple[float, float]:
        c = self.c
        if c.manoeuvre == 0:
            return delta_in, a_in
        if c.manoeuvre == 2:
            return c.delta0, c.a_cmd0
        if c.manoeuvre == 3:
            # the double lane change of the linear TowingCar (bicycle.lane_path) along the
            # CG's path length; steering: the steady-state inverse of the path curvature
            # with the linear understeer gradient; drive: the speed hold
            _, dY, ddY = lane_path(self.dist, c)
            kappa = float(ddY) / (1.0 + float(dY) ** 2) ** 1.5
            L = c.a_f + c.b_r
            K = c.m_car / L * (c.b_r / c.C_f - c.a_f / c.C_r)
            U = self.s[_IU]
            return (L + K * U * U) * kappa, 0.0    # the drive: in rates (speed hold)
        # manoeuvre 1: turn by turn_angle, then brake to a stop
        if self.phase == 0:
            return 0.0, 0.0
        if self.phase == 1:
            return c.delta0, 0.0
        if self.phase == 2:
            return 0.0, 0.0
        return 0.0, -c.brake_decel

    def _advance_phase(self) -> None:
        c = self.c
        if c.manoeuvre != 1:
            return
        if self.phase == 0 and self.dist >= c.turn_start:
            self.phase = 1
        if self.phase == 1 and abs(self.turned) >= abs(c.turn_angle):
            self.phase = 2
        if self.phase == 2 and self.t - self.t0 >= c.brake_start:
            self.phase = 3

    def low_speed_damping(self, U: float) -> float:
        """c_vlow (1 + cos(pi |U|/v_low))/2 below v_low, 0 above (N s/m)."""
        c = self.c
        if c.c_vlow == 0.0 or abs(U) >= c.v_low:
            return 0.0
        return 0.5 * c.c_vlow * (1.0 + math.cos(math.pi * abs(U) / c.v_low))

    def sub_step_max(self) -> float:
        """The largest RK4 sub-step of the next doStep: h_max, or 1/lambda where the slip
        angles' relaxation rate lambda = |U|/sigma_alpha (|U| at the doStep's start, taken
        at most U_RATE_MAX: the speeds of the declared range of U0; a state running away
        is not chased, it is refused as non-finite) exceeds 1/h_max.  h lambda <= 1 keeps
        RK4 accurate on that mode and stable (its limit on the real axis is 2.79) if the
        speed grows within the doStep by up to 2.7 times.  At the defaults it never binds
        (1/lambda = 5 ms at 100 m/s).  Before the twenty-first session the sub-step was
        h_max alone: sigma_alpha = 8 mm at 30 m/s ran 0.5 s of growing slip angles with
        fmi2OK, then discarded every step as non-finite.  (The low-speed damping's rate
        is checked against h_max at construction.)  tvcore.c: the same operations."""
        c = self.c
        lam = min(abs(self.s[_IU]), U_RATE_MAX) / c.sigma_alpha
        return c.h_max if lam * c.h_max <= 1.0 else 1.0 / lam

    def rates(self, s: np.ndarray, delta: float, a_cmd: float, Fhx_g: float,
              Fhy_g: float) -> tuple[np.ndarray, dict[str, float]]:
        """ds/dt and the forces, inputs held (hitch forces: TowedWheel's, ground frame)."""
        c = self.c
        psi, U, V, r, af, ar = s[_IPSI], s[_IU], s[_IV], s[_IR], s[_IAF], s[_IAR]
        if a_cmd <= 0.0 and U < 0.0:
            U = 0.0                # an RK stage past the stop: braking does not reverse
        cp, sp = math.cos(psi), math.sin(psi)
        cd, sd = math.cos(delta), math.sin(delta)
        # the trailer's force on the car, in the car frame
        Fhx = -(cp * Fhx_g + sp * Fhy_g)
        Fhy = -(-sp * Fhx_g + cp * Fhy_g)
        uf = U * cd + (V + c.a_f * r) * sd
        vf = -U * sd + (V + c.a_f * r) * cd
        vr = V - c.b_r * r
        # low-speed damping of the slip velocity (module docstring): the relaxed axle is
        # an undamped spring C/sigma at U = 0
        cl = self.low_speed_damping(U)
        Fyf = float(magic_formula(af, c.C_f, c.mu, self.Fzf, c.mf_C, c.mf_E)) - cl * vf
        Fyr = float(magic_formula(ar, c.C_r, c.mu, self.Fzr, c.mf_C, c.mf_E)) - cl * vr
        if c.manoeuvre == 3:
            # speed hold: the drive cancels the other longitudinal forces and the
            # centripetal term, and pulls U to U0 at the rate k_speed
            Fx = c.m_car * (c.k_speed * (c.U0 - U) - V * r) + Fyf * sd - Fhx
        else:
            Fx = c.m_car * a_cmd
        d = c.b_r + c.d_hitch
        FX = Fx - Fyf * sd + Fhx
        dU = FX / c.m_car + V * r
        if U <= 0.0 and a_cmd <= 0.0 and dU <= 0.0:
            dU = 0.0               # braking holds the car at rest; it does not reverse
        dV = (Fyf * cd + Fyr + Fhy) / c.m_car - U * r
        dr = (c.a_f * Fyf * cd - c.b_r * Fyr - d * Fhy) / c.I_z
        daf = (-vf - abs(uf) * af) / c.sigma_alpha
        dar = (-vr - abs(U) * ar) / c.sigma_alpha
        dX = U * cp - V * sp
        dY = U * sp + V * cp
        ds = np.array([dX, dY, r, dU, dV, dr, daf, dar])
        return ds, {"F_yf": Fyf, "F_yr": Fyr, "F_x": Fx}

    def step(self, h: float, delta: float = 0.0, a_cmd: float = 0.0, F_hitch_x: float = 0.0,
             F_hitch_y: float = 0.0) -> None:
        """Advance by h (s) with the inputs held (RK4, sub-steps <= h_max)."""
        check_vehicle_inputs(delta=delta, a_cmd=a_cmd, F_hitch_x=F_hitch_x, F_hitch_y=F_hitch_y)
        if not math.isfinite(h):
            raise ParameterError(f"input 'h' = {h} is not finite")
        if not h > 0.0:
            raise ParameterError(f"communication step h = {h} must be > 0")
        hs = self.sub_step_max()
        ms = math.ceil(h / hs - 1e-9)
        if ms > MAX_SUBSTEPS:      # before: h = 1e300 looped for ever
            raise StepRejected(
                f"communication step h = {h:g} s needs {ms:.3g} sub-steps of at most "
                + (f"h_max = {hs:g} s" if hs == self.c.h_max else
                   f"sigma_alpha/|U| = {hs:g} s (below h_max = {self.c.h_max:g} s)")
                + f": at most {MAX_SUBSTEPS:.0e} in one doStep, h in "
                f"(0, {MAX_SUBSTEPS * hs:g}] s; take shorter communication steps")
        m = max(1, int(ms))
        before = self.get_state()  # restored if the step runs away
        dt = h / m
        if dt != self.dt:          # a new sub-step: rebase the clock
            self.t_base, self.i, self.dt = self.t_base + self.i * self.dt, 0, dt
        with np.errstate(all="ignore"):      # a runaway is refused below, not warned
            self._sub_steps(m, dt, delta, a_cmd, F_hitch_x, F_hitch_y, before)

    def _sub_steps(self, m: int, dt: float, delta: float, a_cmd: float, F_hitch_x: float,
                   F_hitch_y: float, before: dict[str, Any]) -> None:
        for _ in range(m):
            self._advance_phase()
            dl, ac = self._controls(delta, a_cmd)
            s0 = self.s
            k1, _ = self.rates(s0, dl, ac, F_hitch_x, F_hitch_y)
            k2, _ = self.rates(s0 + 0.5 * dt * k1, dl, ac, F_hitch_x, F_hitch_y)
            k3, _ = self.rates(s0 + 0.5 * dt * k2, dl, ac, F_hitch_x, F_hitch_y)
            k4, _ = self.rates(s0 + dt * k3, dl, ac, F_hitch_x, F_hitch_y)
            s1 = s0 + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            if s1[_IU] < 0.0 and ac <= 0.0:
                s1[_IU] = 0.0      # the stop: no reverse by braking
            self.turned += s1[_IPSI] - s0[_IPSI]
            # sqrt(dx^2 + dy^2), not math.hypot: the C library's hypot and Python's differ
            # in the last bit, sqrt is exactly rounded in both
            dx, dy = s1[_IX] - s0[_IX], s1[_IY] - s0[_IY]
            self.dist += math.sqrt(dx * dx + dy * dy)
            self.s = s1
            self.i += 1
            self.t = self.t_base + self.i * self.dt
        self.k += 1
        self._update_outputs(dl, ac, F_hitch_x, F_hitch_y)
        flat = [*self.s, self.t_base, self.dt, self.turned, self.dist, *self.out.values()]
        if not all(math.isfinite(x) for x in flat):
            # a runaway (a hitch force far beyond the tyres' grip, ...): before, the
            # outputs turned NaN with the step answered OK
            tf = self.t
            self.set_state(before)
            raise StepRejected(
                f"non-finite vehicle state at t = {tf:g} s (inputs delta = {delta:g}, "
                f"a_cmd = {a_cmd:g}, F_hitch_x = {F_hitch_x:g}, F_hitch_y = {F_hitch_y:g}): "
                f"the step is not taken, the state before it is kept")

    def _update_outputs(self, delta: float, a_cmd: float, Fhx_g: float,
                        Fhy_g: float) -> None:
        c = self.c
        s = self.s
        ds, f = self.rates(s, delta, a_cmd, Fhx_g, Fhy_g)
        psi, U, V, r = s[_IPSI], s[_IU], s[_IV], s[_IR]
        cp, sp = math.cos(psi), math.sin(psi)
        d = c.b_r + c.d_hitch
        vx = U * cp - V * sp + r * d * sp
        vy = U * sp + V * cp - r * d * cp
        # CG acceleration in the ground frame: d/dt of (U cp - V sp, U sp + V cp)
        agx = ds[_IU] * cp - ds[_IV] * sp - r * (U * sp + V * cp)
        agy = ds[_IU] * sp + ds[_IV] * cp + r * (U * cp - V * sp)
        ax = agx + ds[_IR] * d * sp + r * r * d * cp
        ay = agy - ds[_IR] * d * cp + r * r * d * sp
        self.out = {"X": s[_IX], "Y": s[_IY], "psi_c": psi, "U": U, "V": V, "r": r,
                    "X_hitch": s[_IX] - d * cp, "Y_hitch": s[_IY] - d * sp,
                    "v_hitch_x": vx, "v_hitch_y": vy, "a_hitch_x": ax, "a_hitch_y": ay,
                    "v": vx, "w": vy, "wdot": ay, "delta_applied": delta,
                    "a_cmd_applied": f["F_x"] / c.m_car, "F_yf": f["F_yf"], "F_yr": f["F_yr"],
                    # the trailer's force on the car is -F_hitch: the car does work
                    # F_hitch . v_P on the trailer
                    "P_hitch": Fhx_g * vx + Fhy_g * vy,
                    "P_drive": f["F_x"] * U}
        self.out = {k: float(v) for k, v in self.out.items()}

    # -- state ----------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        return {"s": [float(x) for x in self.s], "t": self.t, "t0": self.t0, "k": self.k,
                "t_base": self.t_base, "i": self.i, "dt": self.dt,
                "turned": self.turned, "phase": self.phase, "dist": self.dist,
                "out": dict(self.out)}

    def set_state(self, st: dict[str, Any]) -> None:
        self.s = np.array(st["s"], dtype=float)
        self.t, self.t0, self.k = float(st["t"]), float(st["t0"]), int(st["k"])
        self.t_base, self.i, self.dt = float(st["t_base"]), int(st["i"]), float(st["dt"])
        self.turned, self.phase, self.dist = float(st["turned"]), int(st["phase"]), float(st["dist"])
        self.out = dict(st["out"])
