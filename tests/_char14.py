"""Private test helper: the characteristic function (14) of the paper and its root
near lambda = i/V by Newton's method (until towedwheel.linear is available).

Dimensionless lambda; time scaled by v/(2a): dimensional rate = lambda v/(2a).
The removable singularity at lambda = 0 is not needed here (|lambda| ~ 1/V)."""

import cmath
import math

from towedwheel.params import TowedWheelParams, to_dimensionless


def D14_dimensionless(lam: complex, V, L, S, z, B) -> complex:
    """Eq. (14) in the dimensionless parameters V, L, Sigma, zeta, B."""
    N = L * L + 1.0 / 3.0 + S * (L * L + 1.0 + S)
    e = cmath.exp(-lam)
    t1 = V ** 2 * S * lam ** 3 + (2 * V ** 2 + 2 * z * V * S) * lam ** 2 + (S + 4 * z * V) * lam
    t2 = -4 * z * V * L * (S + 1) * (S * lam + 2) / (N + B) + 2
    t3 = -(L - 1 - S) / N * (S * (e - 1 + L * (e + 1) + S * (e - 1))
                             + 2 / lam * ((L - 1 + 2 / lam) - (L + 1 + 2 / lam) * e))
    t4 = -2 * z * V * (L - 1 - S) / (N + B) * (
        S * lam * (e - 1 + L * (e + 1) + S * (e - 1))
        - 2 * (e + 1 + L * (e - 1) + S * (e + 1)))
    return t1 + t2 + t3 + t4


def D14(lam: complex, p: TowedWheelParams) -> complex:
    d = to_dimensionless(p)
    return D14_dimensionless(lam, d.V, d.L, d.Sigma, d.zeta, d.B)


def D14_dimensionless_root(V, L, S, z, B, lam0: complex) -> complex:
    """The root of (14) that Newton's method (central-difference derivative) reaches
    from lam0; asserts convergence (|D| < 1e-9)."""
    lam = complex(lam0)
    f = lambda x: D14_dimensionless(x, V, L, S, z, B)
    for _ in range(100):
        h = 1e-7 * max(1.0, abs(lam))
        step = f(lam) / ((f(lam + h) - f(lam - h)) / (2 * h))
        lam -= step
        if abs(step) < 1e-14 * abs(lam):
            break
    assert abs(f(lam)) < 1e-9, "Newton did not converge"
    return lam


def root_near_natural(p: TowedWheelParams) -> tuple[float, float]:
    """(growth rate 1/s, frequency Hz) of the root of (14) found from lambda = i/V."""
    d = to_dimensionless(p)
    lam = D14_dimensionless_root(d.V, d.L, d.Sigma, d.zeta, d.B, 1j / d.V)
    scale = p.v / (2 * p.a)
    return lam.real * scale, abs(lam.imag) * scale / (2 * math.pi)
