"""Private test helper: the characteristic function (14) of the paper and its root
near lambda = i/V by Newton's method (until towedwheel.linear is available).

Dimensionless lambda; time scaled by v/(2a): dimensional rate = lambda v/(2a).
The removable singularity at lambda = 0 is not needed here (|lambda| ~ 1/V)."""

import cmath
import math

from towedwheel.params import TowedWheelParams, to_dimensionless


def D14(lam: complex, p: TowedWheelParams) -> complex:
    d = to_dimensionless(p)
    V, L, S, z, B = d.V, d.L, d.Sigma, d.zeta, d.B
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


def root_near_natural(p: TowedWheelParams) -> tuple[float, float]:
    """(growth rate 1/s, frequency Hz) of the root of (14) found from lambda = i/V."""
    d = to_dimensionless(p)
    lam = 1j / d.V
    for _ in range(100):
        h = 1e-7 * max(1.0, abs(lam))
        f = D14(lam, p)
        df = (D14(lam + h, p) - D14(lam - h, p)) / (2 * h)
        step = f / df
        lam -= step
        if abs(step) < 1e-14 * abs(lam):
            break
    assert abs(D14(lam, p)) < 1e-9, "Newton did not converge"
    scale = p.v / (2 * p.a)
    return lam.real * scale, abs(lam.imag) * scale / (2 * math.pi)
