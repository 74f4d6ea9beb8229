"""Steady towing on a circle at low speed (issue 13, item 2; docs/planar_hitch.md).

The king pin moves on a circle of radius R at U = 0.05 m/s (hitch velocity
U (cos Omega t, sin Omega t), Omega = U/R, and its lateral acceleration).  The caster
settles at the angle psi_rel = -arcsin((l/R) l/(l + t_p)) from the hitch velocity, the
rigid value arcsin(l/R) corrected by the string's pneumatic trail t_p = C_M/C_alpha
(12 % at Table 1).  Both components of the hitch acceleration U Omega (-sin, cos) are
given (a consistent pair with the velocity).
"""

import math

import pytest
from towedwheel.nonlinear import simulate
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import TowedWheelParams

U = 0.05


def settled_relative_angle(p, R, sliding):
    """psi - Omega t at the end of a run of 0.6 R/U, at most 60 s: the angle has settled
    long before (the transient's time scale is the wheel's, not the circle's): at R = 20 m
    the relative error against the theory is 1.978e-5 without sliding and -0.3212 % with
    it after 60 s, the same to 1e-8 after 120 s and 240 s (= 0.6 R/U, measured)."""
    Om = U / R
    inputs = {"v": lambda t: U * math.cos(Om * t), "w": lambda t: U * math.sin(Om * t),
              "wdot": lambda t: U * Om * math.cos(Om * t),
              "vdot": lambda t: -U * Om * math.sin(Om * t)}
    r = simulate(p, SolverOptions(sliding=sliding), t_end=min(0.6 * R / U, 60.0),
                 inputs=inputs, initial={"psi0": 0.0, "psidot0": 0.0})
    return float(r["psi"][-1] - Om * r.time[-1])


@pytest.mark.parametrize("R", [2.0, 5.0, 20.0])
def test_steady_caster_angle_on_a_circle(R):
    p = TowedWheelParams(v=U, b_t=0.0)
    a, s, l = p.a, p.sigma, p.l
    t_p = a * (a * a / 3 + a * s + s * s) / (a + s) ** 2
    theory = -math.asin(l / R * l / (l + t_p))
    rigid = -math.asin(l / R)
    # without sliding: measured 4e-5 (R = 2 m) and 7e-4 (5 m, 20 m) relative; band 2e-3
    assert settled_relative_angle(p, R, False) == pytest.approx(theory, rel=2e-3)
    # with sliding the patch edges slide (p_cr = 0 there): measured 1.2 % (R = 2 m)
    assert settled_relative_angle(p, R, True) == pytest.approx(theory, rel=0.015)
    assert abs(theory / rigid - 1) > 0.1          # the correction is not a rounding
