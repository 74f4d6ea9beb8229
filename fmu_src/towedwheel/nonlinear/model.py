"""The nonlinear towed-wheel model: mesh, packed parameters, state and outputs.

References: "Micro-shimmy of towed structures in experimentally uncharted unstable
parameter domain", sections 2 and 4: the IDE-PDE system (1)-(3) with the exponential
tails (5), the critical and sliding force distributions (18)-(19), the stretched-string
relaxation (20), the required force (21) and the slip velocity (22).
Derivations the paper leaves out (tails in closed form, upwinding by the sign of xdot,
sliding boundary conditions, hitch kinematics, energy balance): docs/nonlinear_model.md.

Sign conventions (Figure 1): x forward along the caster from the wheel centre (R at
x = -a, L at x = +a, king pin A at x = l); psi counter-clockwise caster angle; q
lateral deformation along the caster's y axis (e_y = (-sin psi, cos psi) in the ground
frame; the paper's towing direction is ground X).  The tyre's foundation force on the rim is
+(k q + b Dq) e_y per unit length, so its moment about A is -(l - x)(k q + b Dq), eq. (1).

Inputs: the hitch (king pin) velocity (v, w) and acceleration (vdot, wdot) along ground
X and Y, any heading and sign (docs/planar_hitch.md).  The velocity enters the string
kinematics, the acceleration only the inertia moment m l_c (wdot cos psi - vdot sin psi)
about A (the caster's centre of mass l_c behind A).  Simplification (besides the
paper's): inputs are held constant over each step.
"""

from __future__ import annotations

import numpy as np

from ..params import TowedWheelParams
from .options import check_solver_params

# Names of the per-step outputs, in the order of fill_outputs (fmu_src/native/tw_step.c and,
# for the reference scheme, _kernels.py)
OUTPUT_NAMES = (
    "psi",        # rad, caster angle
    "psidot",     # rad/s
    "q_L",        # m, deformation at the leading edge L (x = +a)
    "q_R",        # m, deformation at the trailing edge R (x = -a)
    "F_y",        # N, lateral tyre force on the wheel (caster y axis), tails included
    "M_z",        # N m, aligning moment of the tyre force about the wheel centre
    "F_hitch_x",  # N, force of the king pin on the towed structure, towing direction
    "F_hitch_y",  # N, same, ground lateral direction
    "slide_frac", # 1, fraction of the patch length relaxed by sliding in the step
    "P_tow",      # W, power delivered through the hitch (pin-translating frame)
    "P_visc",     # W, viscous dissipation (b_t, b in patch and tails, sliding jumps)
    "P_slip",     # W, friction (micro-slip) dissipation
    "P_edge",     # W, energy released at the patch edges (imposed tail shapes)
    "P_string",   # W, energy taken up by the string strain during sliding relaxation
    "E_stored",   # J, kinetic + foundation elastic energy (patch and tails)
    "q_absmax",   # m, largest |q| on the patch
    "psiddot",    # rad/s^2
)
UNITS = dict(psi="rad", psidot="rad/s", q_L="m", q_R="m", F_y="N", M_z="N m",
             F_hitch_x="N", F_hitch_y="N", slide_frac="1", P_tow="W", P_visc="W",
             P_slip="W", P_edge="W", P_string="W", E_stored="J", q_absmax="m",
             psiddot="rad/s^2")


def friction_limit(p: TowedWheelParams) -> float:
    """The largest |F_y| the contact patch can hold, mu_s F_z (N), with the relative
    margin 1e-9 of the C monitor's test (twcore.c) for round-off."""
    return p.mu_s * p.F_z * (1.0 + 1e-9)


def friction_exceeded(F_max: float, p: TowedWheelParams) -> bool:
    """Has the largest |F_y| exceeded the friction limit mu_s F_z that the contact patch
    can hold (the static limits (18) over the patch)?  What F_y carries beyond it is the
    tails' damping of eq. (1), which no friction limits (docs/nonlinear_model.md section
    2, "Beyond the friction limit"; the C monitor, twcore.c, warns on the same test)."""
    return F_max > friction_limit(p)


def friction_note(F_max: float, t: float, p: TowedWheelParams) -> str:
    """The warning of ``friction_exceeded`` (the C monitor's text): |F_y| reached F_max by
    t (s)."""
    return (f"the lateral force |F_y| reached {F_max:.4g} N by t = {t:g} s, above the "
            f"friction limit mu_s F_z = {p.mu_s * p.F_z:.4g} N that the contact patch can "
            f"hold: the excess is the damping of the tails in eq. (1), b sigma (w_R + w_L) "
            f"at the edges' rolling rates, which no friction limits (a fast slip with "
            f"strong damping, b = {p.b:g} N s/m^2); the model is outside its range here")


class Mesh:
    """Uniform mesh x_i = -a + i h, i = 0..n-1, trapezoidal weights."""

    def __init__(self, p: TowedWheelParams, n: int) -> None:
        check_solver_params(p)
        self.n = n
        self.x = np.linspace(-p.a, p.a, n)
        self.h = 2.0 * p.a / (n - 1)
        self.W = np.full(n, self.h)
        self.W[0] = self.W[-1] = 0.5 * self.h
        shape = 1.0 - (self.x / p.a) ** 2
        shape[0] = shape[-1] = 0.0
        self.pcr = 0.75 * p.mu_s * p.F_z / p.a * shape   # eq. (18)
        self.pd = 0.75 * p.mu_d * p.F_z / p.a * shape    # eq. (19)
        self.pscale = 0.75 * p.mu_s * p.F_z / p.a
        self.par = np.array([p.l, p.sigma, p.a, p.J_A, p.k, p.b, p.b_t, p.m, p.l_c,
                             self.h], dtype=np.float64)
