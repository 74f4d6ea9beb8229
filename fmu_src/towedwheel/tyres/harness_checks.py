"""The tyre-FMU harness's checks of a tyre before and while it is benchmarked (probe23b):
F_y's sign in steady cornering (``sign_check``) and the linear range of the growth-rate
runs (``LinearRange``); the harness's error (``HarnessError``).  Used by
``towedwheel.tyres.harness`` (docs/tyre_models.md, "The sign and linearity checks")."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..params import ParameterError, TowedWheelParams
from .base import KIN_FIELDS
from .caster import kinematics, simulate_fmu
from .params import TyreHarnessParams

__all__ = ["HarnessError", "LinearRange", "sign_check", "LINEARITY_KICK_SCALE",
           "LINEARITY_TOL", "LINEAR_RANGE_MARGIN", "SIGN_CHECK_PSI", "SIGN_CHECK_LENGTHS"]

INTERFACE_INPUTS = KIN_FIELDS

#: the linearity check of the growth-rate runs (probe23b): a second run from psidot0
#: scaled by LINEARITY_KICK_SCALE must give psi scaled by it, over the fit window, to
#: LINEARITY_TOL of the amplitude there (a linear system scales exactly).  Below
#: LINEAR_PSI_MAX an amplitude cannot tell a small limit cycle from linear growth: the
#: tyre F_y = -C v_y/u, M_z = D 0.01 tanh(r/0.01) (C = 100 N, D = 40 N m s: linear growth
#: +5.9 1/s at Table 1) reaches |psi| 6e-3 rad in 1.5 s, settles at 1.9e-2 rad, and was
#: fitted as growth +0.0006 1/s (probe22d).  Measured at the defaults: the TyreModels
#: FMU's seven models at Table 1 and 2 deviate by 1e-14 to 1.1e-5 (TMeasy's curvature),
#: the saturating tyre by 9.5; a check of the fitted envelope's rate over the window
#: stays silent on it (the window is past the saturation) and varies by up to 7.6e-2
#: 1/s on linear models (docs/testing.md).
LINEARITY_KICK_SCALE = 0.1
LINEARITY_TOL = 1e-3
#: a run whose largest |psi| and |psidot| are within this factor of those of runs already
#: shown linear at the parameter set is not checked again (the cost: about one extra
#: run per set when the growth runs stay near the kick's amplitude)
LINEAR_RANGE_MARGIN = 2.0

#: the sign check (probe23b): the tyre in steady cornering at psi = SIGN_CHECK_PSI rad
#: (u = v cos psi, v_y = -v sin psi, r = 0, y_c = -l sin psi, ydot_c = 0: slip angle
#: alpha = -v_y/u = tan psi > 0) rolled over SIGN_CHECK_LENGTHS (a + sigma) of the set,
#: so that a tyre with relaxation length sigma has built up its force, must give F_y >= 0
SIGN_CHECK_PSI = 1e-3
SIGN_CHECK_LENGTHS = 5.0


class HarnessError(RuntimeError):
    """The tyre FMU refused a step or does not have the interface, or failed the sign or
    linearity check."""


class LinearRange:
    """The amplitudes (largest |psi| rad, |psidot| rad/s of a growth-rate run) up to which
    the tyre has been shown to respond linearly at one parameter set, and what showing
    it cost (``check``; module constants LINEARITY_*)."""

    def __init__(self) -> None:
        self.psi = self.rate = 0.0
        #: the row's record (its harness block): extra runs, their wall time, the
        #: largest deviation found
        self.summary: dict[str, Any] = {
            "kick_scale": LINEARITY_KICK_SCALE, "tolerance": LINEARITY_TOL,
            "margin": LINEAR_RANGE_MARGIN, "runs": 0, "wall_s": 0.0,
            "largest_deviation": 0.0}

    def check(self, tyre: Any, p: TowedWheelParams, hp: TyreHarnessParams,
              r: dict[str, Any]) -> None:
        """A HarnessError unless the run ``r`` (from psidot0) is in the linear range: a
        second run from LINEARITY_KICK_SCALE psidot0 must scale to it, unless ``r``'s
        amplitudes are within LINEAR_RANGE_MARGIN of those already shown linear."""
        amp = float(np.max(np.abs(r["psi"]))), float(np.max(np.abs(r["psidot"])))
        m = LINEAR_RANGE_MARGIN
        if amp[0] <= m * self.psi and amp[1] <= m * self.rate:
            return
        k = LINEARITY_KICK_SCALE
        r2 = simulate_fmu(tyre, p, hp.t_end, psidot0=k * hp.psidot0, hp=hp)
        sel = r["t"] >= 0.5 * r["t"][-1]          # the fit's window (fit_mode, _real_mode)
        ref = r["psi"][sel]
        scale = float(np.max(np.abs(ref))) or 1.0
        dev = float(np.max(np.abs(r2["psi"][sel] / k - ref))) / scale
        s = self.summary
        s["runs"] += 1
        s["wall_s"] += float(r2["wall_s"])
        s["largest_deviation"] = max(s["largest_deviation"], dev)
        if not dev <= LINEARITY_TOL:
            # the fit would give the rate of whatever the tyre's nonlinearity left (a
            # limit cycle: ~0), not the linearisation's; refused, not written
            raise HarnessError(
                f"at l = {p.l:g} m, v = {p.v:g} m/s: the growth-rate run is not in the "
                f"tyre's linear range: a run from psidot0 = {k * hp.psidot0:g} rad/s does "
                f"not scale to that from {hp.psidot0:g} rad/s (psi / {k:g} differs by "
                f"{dev:.3g} of its amplitude {scale:.3g} rad over the fit window "
                f"t >= {0.5 * hp.t_end:g} s, a linear tyre by < {LINEARITY_TOL:g}; the run "
                f"reached |psi| {amp[0]:.3g} rad, |psidot| {amp[1]:.3g} rad/s): the tyre "
                f"saturates (e.g. into a limit cycle) and the fitted rate would not be the "
                f"linear growth rate; lower --setting psidot0 or t_end so that the run "
                f"stays in its linear range")
        self.psi, self.rate = max(self.psi, amp[0]), max(self.rate, amp[1])


def sign_check(tyre: Any, p: TowedWheelParams, hp: TyreHarnessParams) -> float:
    """F_y (N) of the tyre in steady cornering at a small positive slip angle (module
    constants SIGN_CHECK_*), or a HarnessError if it is negative: the interface's
    convention is F_y = C_alpha alpha > 0 for alpha = -v_y/u > 0 (docs/tyre_models.md).
    Before probe23b a tyre of the opposite sign ran a whole growth run, in which the
    caster flipped round, before it was refused."""
    # the step 2a/(v n_comm) without the cap h_max (which keeps the oscillation's
    # splitting error small; a steady run has none): a whole number of steps per delay,
    # the lag unit of delay models such as the TyreModels FMU's (its n_delay)
    if not p.v > 0.0:
        raise ParameterError(f"parameter 'v' = {p.v:g}: the harness needs a towing speed > 0")
    h = 2.0 * p.a / (p.v * hp.n_comm)
    dist = SIGN_CHECK_LENGTHS * (p.a + p.sigma)
    n = max(1, int(math.ceil(dist / p.v / h - 1e-9)))
    kin = _kin_of(SIGN_CHECK_PSI, p)
    tyre.open(p)
    try:
        for i in range(n):
            tyre.step(i * h, h, kin)
        F = float(tyre.outputs(kin)[0])
    finally:
        tyre.close()
    if F < 0.0:
        # (+ 0.0: ydot_c = -l cos psi * 0 is -0.0, printed "-0")
        ins = ", ".join(f"{name} = {c + 0.0:.4g}" for name, c in zip(INTERFACE_INPUTS, kin))
        raise HarnessError(
            f"the tyre FMU's F_y has the opposite sign to the interface's convention "
            f"(steady cornering at slip angle alpha = -v_y/u > 0 gives F_y = C_alpha alpha "
            f"> 0; docs/tyre_models.md): at alpha = {-kin[1] / kin[0]:.3g} rad ({ins}) it "
            f"gives F_y = {F:.4g} N after rolling {n * h * p.v:.3g} m at v = {p.v:g} m/s")
    return F


def _kin_of(psi: float, p: TowedWheelParams) -> list[float]:
    """The caster's kinematics at heading psi and psidot = 0 (steady cornering), in
    INTERFACE_INPUTS order."""
    k = kinematics(np.array([psi, 0.0]), p, p.v)
    return [float(k[name]) for name in INTERFACE_INPUTS]
