"""The characteristic function D(lambda) of the linearised towed wheel, eq. (14).

Reference: eqs. (14), (15) of the micro-shimmy paper (the conversion of (14) is intact).
lambda is dimensionless: time is scaled by v/(2a) (T = (v/2a) t), so a dimensional
characteristic exponent is lambda * v/(2a) = lambda * V * omega_n, and a root
lambda = i omega oscillates at omega V f_n Hz.

Removable singularity.  Eq. (14) contains (2/lambda)((L-1+2/lambda) - (L+1+2/lambda)e^-lambda),
which is regular at 0.  We write it as

    g(lambda) = 2 (L+1) phi1(-lambda) - 4 phi2(-lambda),
    phi1(z) = (e^z - 1)/z,   phi2(z) = (e^z - 1 - z)/z^2,

entire functions evaluated by Taylor series near 0, so D is evaluated without
cancellation everywhere and D(0) is eq. (15) (continuous extension).  We never multiply
by lambda^2 to clear denominators when looking for roots of D: that would add a spurious
double root at lambda = 0.  The quasi-polynomial form lambda^2 D(lambda) = p(lambda) +
r(lambda) e^-lambda (``quasi_polynomial``) is used only to build candidate roots and is
always followed by Newton on D itself.

Writing E = e^-lambda, N = L^2 + 1/3 + Sigma (L^2 + 1 + Sigma), N_B = N + B,
A = Sigma((1+L+Sigma) E + (L-1-Sigma)):

    D = V^2 Sigma l^3 + (2V^2 + 2 zeta V Sigma) l^2 + (Sigma + 4 zeta V) l + 2
        - 4 zeta V L (Sigma+1)(Sigma l + 2)/N_B
        - kappa (A + g) - mu (l A - 2((1+L+Sigma) E + (1+Sigma-L))),
    kappa = (L-1-Sigma)/N,   mu = 2 zeta V (L-1-Sigma)/N_B,

which is eq. (14) term by term (docs/linear_analysis.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..numeric import ComplexArray, NumOrArray
from ..params import DimensionlessParams, ParameterError, stiffness_integral_dimless

__all__ = ["Coefficients", "coefficients", "phi", "D", "dD", "D_and_dD",
           "quasi_polynomial", "D0", "D_limit_L_inf"]

_FACT = np.array([math.factorial(j) for j in range(40)], dtype=float)


def phi(z: NumOrArray, kmax: int = 3) -> list[ComplexArray]:
    """phi_1..phi_kmax of ``z`` (phi_k(z) = sum_j z^j/(j+k)!), vectorised, no cancellation.

    For |z| <= 1 a Taylor series gives phi_kmax and the stable upward recurrence
    phi_{k-1} = 1/(k-1)! + z phi_k the others; beyond, phi_k = (phi_{k-1} - 1/(k-1)!)/z
    from phi_0 = e^z.
    """
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) <= 1.0
    out: list[Any] = [None] * kmax
    if small.all():
        acc = np.full(z.shape, 1.0 / _FACT[17 + kmax], dtype=complex)
        for j in range(16, -1, -1):
            acc = acc * z + 1.0 / _FACT[j + kmax]
        out[kmax - 1] = acc
        for k in range(kmax - 1, 0, -1):
            out[k - 1] = 1.0 / _FACT[k] + z * out[k]
        return out
    if not small.any():
        prev = np.exp(z)
        for k in range(1, kmax + 1):
            prev = (prev - 1.0 / _FACT[k - 1]) / z
            out[k - 1] = prev
        return out
    res_s = phi(z[small], kmax)
    res_l = phi(z[~small], kmax)
    for k in range(kmax):
        o = np.empty(z.shape, dtype=complex)
        o[small] = res_s[k]
        o[~small] = res_l[k]
        out[k] = o
    return out


@dataclass(frozen=True)
class Coefficients:
    """Parameter-dependent constants of eq. (14)."""

    V: float
    L: float
    Sigma: float
    zeta: float
    B: float
    N: float
    NB: float
    kappa: float
    mu: float
    d3: float
    d2: float
    d1: float
    d0: float
    s_plus: float   # 1 + L + Sigma
    s_minus: float  # L - 1 - Sigma


def coefficients(p: DimensionlessParams) -> Coefficients:
    if not isinstance(p, DimensionlessParams):
        # n_unstable("x") or a TowedWheelParams was an AttributeError on 'V'
        raise ParameterError(f"{p!r:.60} is not a DimensionlessParams: give "
                             f"DimensionlessParams(V=..., L=..., Sigma=..., zeta=..., B=...) "
                             f"or to_dimensionless(params) of a TowedWheelParams")
    V, L, S, z, B = p.V, p.L, p.Sigma, p.zeta, p.B
    N = stiffness_integral_dimless(L, S)
    NB = N + B
    sm = L - 1.0 - S
    return Coefficients(
        V=V, L=L, Sigma=S, zeta=z, B=B, N=N, NB=NB,
        kappa=sm / N, mu=2.0 * z * V * sm / NB,
        d3=V * V * S,
        d2=2.0 * V * V + 2.0 * z * V * S,
        d1=S + 4.0 * z * V - 4.0 * z * V * L * (S + 1.0) * S / NB,
        d0=2.0 - 8.0 * z * V * L * (S + 1.0) / NB,
        s_plus=1.0 + L + S, s_minus=sm)


def _as_coef(p: Coefficients | DimensionlessParams) -> Coefficients:
    return p if isinstance(p, Coefficients) else coefficients(p)


def D_and_dD(lam: NumOrArray, p: Coefficients | DimensionlessParams,
             derivative: bool = True) -> tuple[NumOrArray, NumOrArray | None]:
    """D(lambda) of eq. (14) and dD/dlambda, vectorised over ``lam``."""
    c = _as_coef(p)
    lam = np.asarray(lam, dtype=complex)
    E = np.exp(-lam)
    p1, p2, p3 = phi(-lam, 3)
    S, L = c.Sigma, c.L
    A = S * (c.s_plus * E + c.s_minus)
    g = 2.0 * (L + 1.0) * p1 - 4.0 * p2
    Dv = (((c.d3 * lam + c.d2) * lam + c.d1) * lam + c.d0
          - c.kappa * (A + g)
          - c.mu * (lam * A - 2.0 * (c.s_plus * E + (1.0 + S - L))))
    if not derivative:
        return Dv, None
    dA = -S * c.s_plus * E
    # phi1' = phi1 - phi2, phi2' = phi2 - 2 phi3; d/dlam phi_k(-lam) = -phi_k'(-lam)
    dg = -2.0 * (L + 1.0) * (p1 - p2) + 4.0 * (p2 - 2.0 * p3)
    dDv = ((3.0 * c.d3 * lam + 2.0 * c.d2) * lam + c.d1
           - c.kappa * (dA + dg)
           - c.mu * (A + lam * dA + 2.0 * c.s_plus * E))
    return Dv, dDv


def D(lam: NumOrArray, p: Coefficients | DimensionlessParams) -> NumOrArray:
    """The characteristic function, eq. (14); D(0) is its continuous extension (15)."""
    return D_and_dD(lam, p, derivative=False)[0]


def dD(lam: NumOrArray, p: Coefficients | DimensionlessParams) -> NumOrArray:
    return D_and_dD(lam, p)[1]


def D0(p: Coefficients | DimensionlessParams) -> float:
    """D(0), eq. (15): the saddle-node (static) stability boundary is D0 = 0."""
    c = _as_coef(p)
    return (2.0 - 2.0 * c.L * c.s_minus * (c.Sigma + 1.0) / c.N
            - 8.0 * c.zeta * c.V * (c.Sigma + 1.0) ** 2 / c.NB)


def quasi_polynomial(p: Coefficients | DimensionlessParams) -> tuple[np.ndarray, np.ndarray]:
    """(p, r), ascending coefficients with lambda^2 D(lambda) = p(lambda) + r(lambda) e^-lambda.

    deg p = 5 (4 when Sigma = 0) exceeds deg r <= 3: a retarded quasi-polynomial with
    the single delay 1.  p(0) + r(0) = 0 and p'(0) + r'(0) - r(0) = 0: the spurious
    double root at 0 that multiplying by lambda^2 creates.
    """
    c = _as_coef(p)
    S, L, k, m = c.Sigma, c.L, c.kappa, c.mu
    pc = np.array([
        -4.0 * k,
        -2.0 * k * (L - 1.0),
        c.d0 - k * S * c.s_minus + 2.0 * m * (1.0 + S - L),
        c.d1 - m * S * c.s_minus,
        c.d2,
        c.d3,
    ])
    rc = np.array([
        4.0 * k,
        2.0 * k * (L + 1.0),
        -k * S * c.s_plus + 2.0 * m * c.s_plus,
        -m * S * c.s_plus,
    ])
    return pc, rc


def D_limit_L_inf(lam: NumOrArray, Sigma: float, V: float, zeta: float = 0.0) -> NumOrArray:
    """lim_{L->inf} D(lambda): the asymptotes of the Hopf boundaries for long casters.

    kappa (A + g) -> (Sigma (1 + E) + 2 phi1(-lambda))/(1 + Sigma) and the damping
    terms -> 2 zeta V (Sigma lambda (E + 1) - 2 (E - 1))/(1 + Sigma); B drops out.
    For Sigma = zeta = 0 its roots on the imaginary axis give eq. (16).
    """
    lam = np.asarray(lam, dtype=complex)
    E = np.exp(-lam)
    p1 = phi(-lam, 1)[0]
    S = Sigma
    return (V * V * S * lam ** 3 + (2 * V * V + 2 * zeta * V * S) * lam ** 2
            + (S + 4 * zeta * V) * lam + 2.0
            - (S * (1.0 + E) + 2.0 * p1) / (1.0 + S)
            - 2.0 * zeta * V * (S * lam * (E + 1.0) - 2.0 * (E - 1.0)) / (1.0 + S))
