"""The caster wheel with any reference tyre: time stepping and mode fitting.

Equation of motion (eq. (1) with the tyre's force and moment):

    J_A psi'' = -b_t psi' + M_z - l F_y,

kinematics of the wheel centre (king pin A towed along the ground X axis at speed v):
u = v cos psi, v_y = -v sin psi - l psi', r = psi', y_c = -l sin psi,
ydot_c = -l cos psi psi' (``kinematics``).

Time stepping: classical fixed-step RK4 on (psi, psi', z).  The step is h = tau/n with
tau = 2a/v, so a delay of j steps is exact (an integer step counter); at the RK
half-steps delayed values come from cubic Hermite interpolation of the stored states
and rates (4th-order accurate), history before t = 0 is steady rolling (zero).

Fits: ``fit_mode`` returns the growth rate (1/s) and frequency (Hz) of the dominant
mode of a signal (least-squares linear prediction of order 2, refined by a nonlinear
least-squares fit of A e^{st} cos(w t + phi) + C e^{rho t}, the real mode absorbing the
slowest non-oscillatory transient); ``limit_cycle`` the amplitude,
frequency and mean slip power over the last window; ``settled`` that of a run started
with a kick, with whether the kick decays.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..errors import SolverFailure
from ..params import ParameterError, TowedWheelParams
from ..numeric import NumOrArray
from .base import Kinematics, Tyre, TyreOutputs
from .params import TyreHarnessParams

__all__ = ["simulate", "SimResult", "fit_mode", "limit_cycle", "settled", "kinematics",
           "comm_step", "simulate_fmu"]


def kinematics(X: NumOrArray, p: TowedWheelParams, v: float) -> dict[str, Any]:
    """Tyre inputs from caster states X[..., 0] = psi, X[..., 1] = psi' (vectorised)."""
    X = np.asarray(X, dtype=float)
    psi, om = X[..., 0], X[..., 1]
    sp, cp = np.sin(psi), np.cos(psi)
    return {"u": v * cp, "v_y": -v * sp - p.l * om, "r": om, "psi": psi,
            "y_c": -p.l * sp, "ydot_c": -p.l * cp * om}


class _Past:
    """Delayed states of the caster + tyre, exact at whole steps, Hermite at half steps."""

    def __init__(self, X: np.ndarray, Xd: np.ndarray, steps: int, h: float,
                 p: TowedWheelParams,
                 v: float) -> None:
        self.X, self.Xd, self.steps, self.h, self.p, self.v = X, Xd, steps, h, p, v
        self.n = 0
        self.theta = 0.0

    def _state(self, lags: NumOrArray) -> tuple[np.ndarray, np.ndarray]:
        i0 = self.n - lags
        th = self.theta
        if th == 0.0:
            return self._get(i0)
        if th == 1.0:
            return self._get(i0 + 1)
        x0, d0 = self._get(i0)
        x1, d1 = self._get(i0 + 1)
        h = self.h
        xm = 0.5 * (x0 + x1) + h * (d0 - d1) / 8.0
        dm = 1.5 * (x1 - x0) / h - 0.25 * (d0 + d1)
        return xm, dm

    def _get(self, idx: NumOrArray) -> tuple[np.ndarray, np.ndarray]:
        idx = np.asarray(idx)
        ok = idx >= 0
        j = np.where(ok, idx, 0)
        x = np.where(ok[:, None], self.X[j], 0.0)
        d = np.where(ok[:, None], self.Xd[j], 0.0)
        return x, d

    def kin(self, lags: NumOrArray) -> dict[str, Any]:
        x, d = self._state(lags)
        return kinematics(x, self.p, self.v)

    def z(self, lags: NumOrArray) -> tuple[np.ndarray, np.ndarray]:
        x, d = self._state(lags)
        return x[:, 2:], d[:, 2:]


@dataclass
class SimResult:
    t: np.ndarray
    psi: np.ndarray
    psidot: np.ndarray
    F_y: np.ndarray
    M_z: np.ndarray
    P_slip: np.ndarray
    h: float
    steps_per_delay: int
    info: dict[str, Any] = field(default_factory=dict)


def simulate(tyre: Tyre, p: TowedWheelParams, t_end: float, *, psi0: float = 0.0,
             psidot0: float = -2.0, steps_per_delay: int = 40,
             record_every: int = 1) -> SimResult:
    """Integrate the caster wheel with ``tyre`` from steady rolling plus (psi0, psidot0).

    ``p`` gives the wheel (v, l, J_A, b_t); the step is h = (2a/v)/steps_per_delay
    (even, so that Simpson's rule of the exact string applies).
    """
    v = p.v
    if steps_per_delay % 2:
        steps_per_delay += 1
    tau = 2.0 * p.a / v
    h = tau / steps_per_delay
    nsteps = int(math.ceil(t_end / h))
    nz = tyre.n_states
    nX = 2 + nz
    X = np.zeros((nsteps + 1, nX))
    Xd = np.zeros((nsteps + 1, nX))
    X[0, 0], X[0, 1] = psi0, psidot0
    X[0, 2:] = tyre.initial_state()
    past = _Past(X, Xd, steps_per_delay, h, p, v)
    J, bt, l = p.J_A, p.b_t, p.l
    nrec = nsteps // record_every + 1
    rec = np.zeros((nrec, 5))
    ri = 0

    def f(t: float, x: np.ndarray, theta: float) -> tuple[np.ndarray, TyreOutputs]:
        past.theta = theta
        k = kinematics(x, p, v)
        kin = Kinematics(float(k["u"]), float(k["v_y"]), float(k["r"]), float(k["psi"]),
                         float(k["y_c"]), float(k["ydot_c"]))
        zdot, out = tyre.rates(t, x[2:], kin, past)
        dx = np.empty(nX)
        dx[0] = x[1]
        dx[1] = (-bt * x[1] + out.M_z - l * out.F_y) / J
        dx[2:] = zdot
        return dx, out

    for n in range(nsteps):
        past.n = n
        t = n * h
        x = X[n]
        k1, out = f(t, x, 0.0)
        Xd[n] = k1
        if n % record_every == 0:
            rec[ri] = (t, x[0], out.F_y, out.M_z, out.contact.get("P_slip", 0.0))
            ri += 1
        k2, _ = f(t + 0.5 * h, x + 0.5 * h * k1, 0.5)
        k3, _ = f(t + 0.5 * h, x + 0.5 * h * k2, 0.5)
        k4, _ = f(t + h, x + h * k3, 1.0)
        X[n + 1] = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(X[n + 1])):
            raise SolverFailure(f"simulation of {tyre.name} diverged at t = {t:g} s")
    rec = rec[:ri]
    idx = np.arange(0, nsteps, record_every)[:ri]
    return SimResult(t=rec[:, 0], psi=rec[:, 1], psidot=X[idx, 1], F_y=rec[:, 2],
                     M_z=rec[:, 3], P_slip=rec[:, 4], h=h, steps_per_delay=steps_per_delay)


def fit_mode(t: np.ndarray, y: np.ndarray, t_start: float | None = None) -> dict[str, Any]:
    """Growth rate (1/s) and frequency (Hz) of the dominant oscillatory mode of y(t).

    Uses the samples with t >= t_start (default: the second half).
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t_start is None:
        t_start = t[0] + 0.5 * (t[-1] - t[0])
    sel = t >= t_start
    t, y = t[sel], y[sel]
    # rough frequency from zero crossings -> decimate to ~24 samples per period
    zc = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    if zc.size < 4:
        raise ValueError("fewer than two periods in the fitting window")
    period = 2.0 * (t[zc[-1]] - t[zc[0]]) / (zc.size - 1)
    dt = t[1] - t[0]
    step = max(1, int(period / dt / 24))
    ys = y[::step]
    A = np.column_stack([ys[1:-1], ys[:-2]])
    c1, c0 = np.linalg.lstsq(A, ys[2:], rcond=None)[0]
    zr = np.roots([1.0, -c1, -c0])
    zr = zr[np.argmax(np.abs(zr.imag))]
    s0 = np.log(complex(zr)) / (step * dt)
    sig0, w0 = s0.real, abs(s0.imag)
    tt = t - t[0]
    scale = np.max(np.abs(y)) or 1.0

    def res(q: np.ndarray) -> np.ndarray:
        # the dominant oscillatory mode plus one real (slower-decaying) mode
        sig, w, a, b, rho, c = q
        return np.asarray(np.exp(sig * tt) * (a * np.cos(w * tt) + b * np.sin(w * tt))
                + c * np.exp(rho * tt) - y / scale)

    a0 = y[0] / scale
    with np.errstate(over="ignore", invalid="ignore"):
        sol = least_squares(res, [sig0, w0, a0, 0.0, 2.0 * sig0 - abs(w0) * 0.1, 0.0],
                            x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    sig, w = sol.x[0], abs(sol.x[1])
    rms = math.sqrt(np.mean(sol.fun ** 2)) / (math.sqrt(np.mean((y / scale) ** 2)) or 1.0)
    return {"growth_rate": float(sig), "frequency_hz": float(w / (2 * math.pi)),
            "relative_rms_residual": float(rms)}


def limit_cycle(r: SimResult | SimpleNamespace, window: float) -> dict[str, Any]:
    """Amplitude (rad), frequency (Hz) and mean slip power (W) over the last ``window`` s."""
    sel = r.t >= r.t[-1] - window
    psi = r.psi[sel]
    t = r.t[sel]
    amp = 0.5 * (psi.max() - psi.min())
    y = psi - psi.mean()
    zc = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    f = (0.5 * (zc.size - 1) / (t[zc[-1]] - t[zc[0]])) if zc.size >= 3 else None
    out = {"amplitude_rad": float(amp), "frequency_hz": f,
           "mean_slip_power_w": float(np.mean(r.P_slip[sel])), "window_s": float(window)}
    if f is None:
        # not a silent gap: say why there is no frequency
        out["frequency_note"] = (f"no frequency: {zc.size} crossings of the mean in the "
                                 f"last {window:g} s (fewer than one period)")
    return out


def settled(r: SimResult | SimpleNamespace, t_end: float) -> dict[str, Any]:
    """``limit_cycle`` over the last w = min(5 s, t_end/4) of a run of ``t_end`` s from a
    kick, with its initial amplitude (largest |psi| over the first w) and whether it
    decays (the final amplitude below 1e-3 of the initial one)."""
    w = min(5.0, 0.25 * t_end)
    lc = limit_cycle(r, window=w)
    first = float(np.abs(r.psi[r.t <= w]).max())
    lc.update(initial_amplitude_rad=first, decays=bool(lc["amplitude_rad"] < 1e-3 * first))
    return lc


# -- the caster wheel with a tyre FMU (the benchmark's FMU back-end, harness.py) ------

def _kin(x: np.ndarray, p: TowedWheelParams) -> list[float]:
    psi, om = float(x[0]), float(x[1])
    sp, cp = math.sin(psi), math.cos(psi)
    return [p.v * cp, -p.v * sp - p.l * om, om, psi, -p.l * sp, -p.l * cp * om]


#: the most communication steps of one harness run (each keeps a row of 6 doubles:
#: 480 MB), as the scenarios' MAX_COMM_POINTS
MAX_HARNESS_STEPS = 10_000_000


def comm_step(p: TowedWheelParams, hp: TyreHarnessParams) -> tuple[float, int]:
    """(h, steps per delay 2a/v) of the harness at the wheel ``p``."""
    tau = 2.0 * p.a / p.v
    m = max(1, math.ceil(tau / hp.n_comm / hp.h_max - 1e-12))
    return tau / (hp.n_comm * m), int(hp.n_comm * m)


def simulate_fmu(tyre: Any, p: TowedWheelParams, t_end: float, *, psi0: float = 0.0,
                 psidot0: float = 1e-5, hp: TyreHarnessParams | None = None) -> dict[str, Any]:
    """The caster wheel with a tyre FMU (``tyre``: ``harness.FmuTyre``, with ``open``,
    ``outputs``, ``step``, ``close``) from (psi0, psidot0).

    The caster wheel is integrated here, not in the FMU:

        J_A psi'' = -b_t psi' + M_z - l F_y,
        u = v cos psi, v_y = -v sin psi - l psi', r = psi', y_c = -l sin psi,
        ydot_c = -l cos psi psi'          (as ``towedwheel.tyres.caster``),

    with the fixed communication step h = (2a/v)/(n_comm m), m the smallest integer with
    h <= h_max (``TyreHarnessParams``).  One step [t_n, t_n + h], tyre outputs y = (F_y,
    M_z) read with direct feedthrough (inputs set, outputs got, no time advance):

    1. predictor: the caster over the step by RK4 with y extrapolated linearly from
       y_{n-1}, y_n -> x*;
    2. the tyre: inputs = kinematics of (x_n + x*)/2 (the step's midpoint), doStep(t_n, h);
    3. y* = outputs at the kinematics of x* (feedthrough, the tyre at t_n + h);
    4. corrector: the caster over the step by RK4 with y linear between y_n and y* -> x_{n+1};
       y_{n+1} = outputs at the kinematics of x_{n+1}.

    Splitting error: second order in h (midpoint inputs over the step, trapezoidal
    coupling of the outputs; local error O(h^3)), no iterations and no roll-back needed.
    For an oscillation s = sigma + i omega a second-order explicit predictor-corrector
    changes the growth rate by about omega^4 h^3/8 (Heun's amplification
    |1 + i omega h - (omega h)^2/2|); at the rig's shimmy (omega = 24 rad/s, v = 0.6 m/s,
    2a/v = 0.13 s, n_comm = 40, h = 3.3 ms) that is 1.5e-3 1/s.  Measured against the
    native simulations: ``tests/test_tyre_fmu.py`` and docs/tyre_models.md.
    """
    hp = hp or TyreHarnessParams()
    if not p.v > 0.0:
        raise ParameterError(f"parameter 'v' = {p.v:g}: the harness needs a towing speed > 0")
    h, n_delay = comm_step(p, hp)
    nsteps = int(math.ceil(t_end / h - 1e-9))
    if nsteps > MAX_HARNESS_STEPS:
        # h_max = 1e-300 asked for 1e303 rows: numpy's "Maximum allowed dimension
        # exceeded" escaped as a traceback
        raise ParameterError(
            f"settings 'h_max' = {hp.h_max:g} s and a run of {t_end:g} s are out of range "
            f"together: the communication step h = {h:.3g} s at v = {p.v:g} m/s gives "
            f"{nsteps:.3g} steps, at most {MAX_HARNESS_STEPS:.0e} (a row each): raise h_max "
            f"(or lower n_comm), or shorten the run")
    J, bt, l = p.J_A, p.b_t, p.l
    rec = np.zeros((nsteps + 1, 6))
    x = np.array([psi0, psidot0])

    def rk4(x: np.ndarray, y0: np.ndarray,
            dy: np.ndarray) -> np.ndarray:   # caster over one step, forcing y0 + (s/h) dy
        def f(x: np.ndarray, th: float) -> np.ndarray:
            F = y0[0] + th * dy[0]
            M = y0[1] + th * dy[1]
            return np.array([x[1], (-bt * x[1] + M - l * F) / J])
        k1 = f(x, 0.0)
        k2 = f(x + 0.5 * h * k1, 0.5)
        k3 = f(x + 0.5 * h * k2, 0.5)
        k4 = f(x + h * k3, 1.0)
        return np.asarray(x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))

    t0 = time.perf_counter()
    tyre.open(p)
    try:
        y = np.asarray(tyre.outputs(_kin(x, p)))
        y_prev = y.copy()
        P = y[2] if y.size > 2 else 0.0
        rec[0] = (0.0, x[0], x[1], y[0], y[1], P)
        for n in range(nsteps):
            t = n * h
            xp = rk4(x, y[:2], (y - y_prev)[:2])                    # 1. predictor
            tyre.step(t, h, _kin(0.5 * (x + xp), p))                # 2. tyre, midpoint inputs
            ys = np.asarray(tyre.outputs(_kin(xp, p)))              # 3. feedthrough at x*
            x = rk4(x, y[:2], (ys - y)[:2])                         # 4. corrector
            y_prev = y
            y = np.asarray(tyre.outputs(_kin(x, p)))
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
                raise SolverFailure(f"caster run with the tyre FMU diverged at t = "
                                         f"{t + h:g} s")
            rec[n + 1] = ((n + 1) * h, x[0], x[1], y[0], y[1], y[2] if y.size > 2 else 0.0)
    finally:
        tyre.close()
    return {"t": rec[:, 0], "psi": rec[:, 1], "psidot": rec[:, 2], "F_y": rec[:, 3],
            "M_z": rec[:, 4], "P_slip": rec[:, 5], "h": h, "steps_per_delay": n_delay,
            "wall_s": time.perf_counter() - t0}
