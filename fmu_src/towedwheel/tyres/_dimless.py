"""Dimensionless building blocks shared by the models' characteristic functions.

lambda: characteristic exponent in the time T = (v/2a) t; lengths in units of a.
N = L^2 + 1/3 + Sigma (L^2 + 1 + Sigma) (eq. (12)), N_B = N + B,
beta = (b/k)(v/2a) = 2 zeta V N / N_B (tyre damping over stiffness per unit lambda),
c = 1 + Sigma (sigma_alpha/a), m = 1/3 + Sigma + Sigma^2 (C_M/(2 k a^3)),
t = m/c^2 (t_p/a).  The caster equation J_A psi'' + b_t psi' + l F_y - M_z = 0 divided by
k a^3 N is

    2 V^2 lambda^2 + (2 B beta/N) lambda + (L Fh - Mh)/N = 0,

Fh = F_y/(k a^2), Mh = M_z/(k a^3) per unit psi; at lambda = 0 this is eq. (15) for
every model that reproduces the string's steady state (docs/tyre_models.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.polynomial import polynomial as P

from ..params import stiffness_integral_dimless

__all__ = ["consts", "mass_part", "trail_point_parts", "pm", "pa"]


def consts(V: float, L: float, S: float, z: float, B: float) -> dict[str, float]:
    N = stiffness_integral_dimless(L, S)
    NB = N + B
    beta = 2.0 * z * V * N / NB
    c = 1.0 + S
    m = 1.0 / 3.0 + S + S * S
    return {"B": B, "N": N, "NB": NB, "beta": beta, "c": c, "m": m, "t": m / (c * c)}


def mass_part(V: float, k: dict[str, float]) -> np.ndarray:
    """2 V^2 lambda^2 + (2 B beta / N) lambda, ascending coefficients."""
    return np.array([0.0, 2.0 * k["B"] * k["beta"] / k["N"], 2.0 * V * V])


def trail_point_parts(V: float, L: float, k: dict[str, float], d: np.ndarray, t: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """(p, 0): the caster equation of a single contact point with a relaxed deflection y
    and the moment of a trail, M_z = -t F_y (t in units of a), times d(lambda).

    On the caster the deflection obeys d(lambda) y = c (2 + L lambda) a psi (Pacejka
    relaxation: d = 2 + c lambda; TMeasy linearised: d = 2 + (c + 2 beta) lambda), and
    F_y = c_y y + d_y dy/dt = 2 k a c (1 + beta lambda) y, so
    Fh d = 2 c (1 + beta lambda) c (2 + L lambda), L Fh - Mh = (L + t) Fh and
    p = mass_part d + (L + t) Fh d/N.
    """
    c = k["c"]
    Fh = pm([2.0 * c], [1.0, k["beta"]], c * np.array([2.0, L]))
    return pa(pm(mass_part(V, k), d), (L + t) * Fh / k["N"]), np.zeros(1)


def pm(*ps: Any) -> np.ndarray:
    out = np.array([1.0])
    for q in ps:
        out = P.polymul(out, np.atleast_1d(np.asarray(q, dtype=float)))
    return out


def pa(*ps: Any) -> np.ndarray:
    out = np.array([0.0])
    for q in ps:
        out = P.polyadd(out, np.atleast_1d(np.asarray(q, dtype=float)))
    return out
