"""Adapter to this project's exact stretched-string model (the reference of the benchmark).

- Linear stability: eq. (14) through ``towedwheel.linear`` (certified root counts,
  rightmost roots, D-subdivision) behind the interface of ``charfun``.
- Linear simulation (for the growth-rate check of the benchmark): the travelling-wave
  solution (7) of the linearised string, evaluated on nodes x_j = a - j 2a/n whose delays
  tau_j = j tau/n are whole numbers of simulator steps; a tread particle keeps the ground
  position Y = y_c + a psi + q1 it had when it touched down at the leading edge, so

      q(x_j, t) = y_c(t-tau_j) + a psi(t-tau_j) + q1(t-tau_j) - y_c(t) - x_j psi(t),
      dq1/dt = -(u/sigma) q1 - (v_y + a r)        (no kink at L; q1 = 0 for sigma = 0).

  Force and moment: Simpson's rule over the patch for k q, the exact material rate
  Dq/Dt = -(v_y + x r) of the sticking patch for b, and the tails of eq. (5) with their
  material rates (leading tail: -(v_y + a r) e^{-(x-a)/sigma}; trailing tail:
  (dq2/dt - u q2/sigma) e^{(x+a)/sigma}).
- Nonlinear simulation (with and without sliding): ``towedwheel.nonlinear``, imported
  lazily; ``nonlinear_available()`` says whether it exists in this installation.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from typing import Any

import numpy as np

from ..params import DimensionlessParams, TowedWheelParams
from .base import Kinematics, Past, Rates, Tyre, TyreOutputs
from .charfun import Characteristic, StringCharacteristic

__all__ = ["StretchedString", "nonlinear_available", "simulate_nonlinear", "simpson_weights"]


def simpson_weights(n: int) -> np.ndarray:
    """Composite Simpson weights for n + 1 nodes (n even), unit spacing."""
    if n % 2:
        raise ValueError("Simpson's rule needs an even number of intervals")
    w = np.ones(n + 1)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    return w / 3.0


class StretchedString(Tyre):
    name = "stretched_string"
    label = "stretched string (exact)"
    applies_as = "stretched-string"
    n_states = 1
    delay = "distributed"

    def __init__(self, wheel: TowedWheelParams, extra: Any = None) -> None:
        super().__init__(wheel, extra)
        self._w = None   # Simpson weights over the patch, made for the run's history

    def rates(self, t: float, z: np.ndarray, kin: Kinematics, past: Past = None) -> Rates:
        if past is None:
            raise TypeError(f"the {self.name} model has a delay: rates() needs its history")
        p = self.wheel
        a, s, k, b = p.a, p.sigma, p.k, p.b
        n = past.steps
        if self._w is None or self._w.size != n + 1:
            self._w = simpson_weights(n) * (2.0 * a / n)
            self._x = a - np.arange(n + 1) * (2.0 * a / n)
        x, w = self._x, self._w
        q1 = z[0] if s > 0 else 0.0
        q1dot = (-(kin.u / s) * q1 - (kin.v_y + a * kin.r)) if s > 0 else 0.0
        lags = np.arange(1, n + 1)
        dk = past.kin(lags)
        zz, zd = past.z(lags)
        Y = np.empty(n + 1)
        Y[0] = kin.y_c + a * kin.psi + q1
        Y[1:] = dk["y_c"] + a * dk["psi"] + (zz[:, 0] if s > 0 else 0.0)
        q = Y - kin.y_c - x * kin.psi
        q2 = q[-1]
        q2dot = (dk["ydot_c"][-1] + a * dk["r"][-1] + (zd[-1, 0] if s > 0 else 0.0)
                 - kin.ydot_c + a * kin.r)
        ts = a * s + s * s
        # the quadrature sums correctly rounded (math.fsum), not w @ q: BLAS's dot product
        # sums in an order of its kernel for the CPU (AVX-512 on some machines), so the
        # model's outputs would differ in the last bits from one machine to another
        Fk = k * (math.fsum(w * q) + s * q1 + s * q2)
        Mk = k * (math.fsum(w * (x * q)) + ts * q1 - ts * q2)
        lead = -(kin.v_y + a * kin.r)
        rear = s * q2dot - kin.u * q2
        Fb = b * (-2.0 * a * kin.v_y + s * lead + rear)
        Mb = b * (-(2.0 * a ** 3 / 3.0) * kin.r + (a + s) * s * lead - (a + s) * rear)
        return np.array([q1dot]), TyreOutputs(Fk + Fb, Mk + Mb, {"q_L": q1, "q_R": q2})

    def characteristic(self, d: DimensionlessParams) -> Characteristic:
        return StringCharacteristic(d)


# -- nonlinear solver (towedwheel.nonlinear, merged separately) ---------------------------

def nonlinear_available() -> bool:
    """True if ``towedwheel.nonlinear`` (the nonlinear stretched-string solver) is installed."""
    try:
        return importlib.util.find_spec("towedwheel.nonlinear") is not None
    except (ImportError, ValueError):
        return False


def simulate_nonlinear(p: TowedWheelParams, sliding: bool, t_end: float = 60.0,
                       psidot0: float = -2.0) -> dict[str, Any]:
    """Amplitude, frequency and slip power of the nonlinear string (paper, section 4).

    Returns {'available': False, 'reason': ...} when the solver is not installed.
    """
    if not nonlinear_available():
        return {"available": False, "reason": "towedwheel.nonlinear is not installed"}
    nl = importlib.import_module("towedwheel.nonlinear")
    # the options' home, imported by name: a getattr fallback to None once ran the run
    # "without sliding" at the default options (with sliding) after SolverOptions moved
    # out of towedwheel.params (issue 19), and the row printed it twice (probe24e)
    opts = importlib.import_module("towedwheel.nonlinear.options").SolverOptions(
        sliding=sliding)
    res = nl.simulate(p, opts, t_end=t_end, initial={"psidot0": psidot0})
    sm = res.summary
    return {"available": True, "amplitude_rad": sm.get("amplitude_rad"),
            "frequency_hz": sm.get("frequency_hz"),
            "mean_slip_power_w": sm.get("mean_slip_power_w"), "t_end_s": t_end,
            "wall_s": sm.get("wall_s")}
