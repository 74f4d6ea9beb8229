"""Closed-form estimates of the long-caster (micro-shimmy) island: eqs. (16), (17), (23).

- eq. (16): Sigma = 0, zeta = 0, L -> infinity: Hopf asymptotes V_cr = 1/(2 j pi).
- eq. (17): the relevant island lies near L > 1 + Sigma and 1/(2 pi) <= V <= 1/pi, i.e.
  l > a + sigma and a omega_n/pi <= v <= 2 a omega_n/pi.
- eq. (23): the same in Hz: 2 a f_n <= v <= 4 a f_n.
- the undamped saddle-node line L_SN = -(1/3 + Sigma + Sigma^2)/(1 + Sigma)^2 (eq. (15)
  with zeta = 0; -1/3 at Sigma = 0, the paper's value).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..params import DimensionlessParams, ParameterError, TowedWheelParams, natural_frequency

__all__ = ["vcr_brush", "island_estimate", "island_estimate_eq23",
           "island_estimate_dimensionless", "L_saddle_node_undamped"]


def _checked_Sigma(Sigma: float) -> float:
    """Sigma checked against DimensionlessParams' range (-1 was a ZeroDivisionError in
    L_SN, nan a silent nan): the one range of Sigma, in its field."""
    return float(DimensionlessParams(Sigma=Sigma).Sigma)


def _check_params(p: object) -> None:
    # island_estimate("x") was an AttributeError on 'k'
    if not isinstance(p, TowedWheelParams):
        raise ParameterError(f"{p!r:.60} is not a TowedWheelParams: load_params(path) "
                             f"reads a parameter file")


def vcr_brush(j: int) -> float:
    """Eq. (16): V_cr = 1/(2 j pi), j = 1, 2, 3, ... (Sigma = 0, zeta = 0, L -> inf)."""
    # j = nan returned nan and j = 1.5 a V_cr of no island, silently
    if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or j < 1:
        raise ParameterError(f"j = {j!r:.40} is out of range: the index of the long-caster "
                             f"asymptote of eq. (16) must be an integer in [1, inf)")
    return 1.0 / (2.0 * j * math.pi)


def island_estimate_dimensionless(Sigma: float) -> dict[str, Any]:
    """Eq. (17) in dimensionless form: L > 1 + Sigma, 1/(2 pi) <= V <= 1/pi."""
    Sigma = _checked_Sigma(Sigma)
    return {"L_min": 1.0 + Sigma, "V_lo": 1.0 / (2.0 * math.pi), "V_hi": 1.0 / math.pi}


def island_estimate(p: TowedWheelParams) -> dict[str, Any]:
    """Eq. (17): l > a + sigma and a omega_n/pi <= v <= 2 a omega_n/pi (omega_n at p.l)."""
    _check_params(p)
    wn = natural_frequency(p)
    return {"l_min": p.a + p.sigma, "v_lo": p.a * wn / math.pi, "v_hi": 2 * p.a * wn / math.pi,
            "omega_n": wn}


def island_estimate_eq23(p: TowedWheelParams) -> dict[str, Any]:
    """Eq. (23): l > a + sigma and 2 a f_n <= v <= 4 a f_n, f_n in Hz."""
    _check_params(p)
    fn = natural_frequency(p) / (2.0 * math.pi)
    return {"l_min": p.a + p.sigma, "v_lo": 2 * p.a * fn, "v_hi": 4 * p.a * fn, "f_n": fn}


def L_saddle_node_undamped(Sigma: float) -> float:
    """The undamped saddle-node boundary D(0) = 0 of eq. (15): L_SN(Sigma)."""
    Sigma = _checked_Sigma(Sigma)
    return -(1.0 / 3.0 + Sigma + Sigma * Sigma) / (1.0 + Sigma) ** 2
