"""An independent implementation of the fast scheme's step rule (twcore.h,
docs/nonlinear_model.md "The step rule") for the tests: numpy eigenvalues of the
rigid-body step's amplification matrix instead of the core's closed 2x2 formula."""

import math

import numpy as np


def amplification(omega: float, c: float, dt: float) -> np.ndarray:
    """The fast scheme's rigid-body step on psi'' = -omega^2 psi - c psi' as a matrix on
    (phi, om), phi the angle the transported deformation q stands for (advanced by
    dt om + dt^2 a0/2, the predictor's mid-step rate), the damping on the predicted rate
    om + dt a0, the rate's corrector the trapezoid."""
    G = np.zeros((2, 2))
    for k, (phi, om) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        a0 = -omega * omega * phi - c * om
        phi1 = phi + dt * om + 0.5 * dt * dt * a0
        a1 = -omega * omega * phi1 - c * (om + dt * a0)
        G[:, k] = (phi1, om + 0.5 * dt * (a0 + a1))
    return G


def stable_dt(omega: float, c: float) -> float:
    """The largest dt with spectral radius <= 1 (bisection on numpy's eigenvalues)."""
    def ok(dt):
        return max(abs(np.linalg.eigvals(amplification(omega, c, dt)))) <= 1 + 1e-12
    lo, hi = 0.0, 4.0 / (omega + c)
    while ok(hi):
        hi *= 2
    for _ in range(70):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def omega_damping(p) -> tuple[float, float]:
    """omega_n of eq. (8) and 2 zeta omega_n of eq. (9)."""
    S = p.a * (p.l ** 2 + p.a ** 2 / 3) + p.sigma * (p.l ** 2 + p.a ** 2 + p.a * p.sigma)
    return math.sqrt(2 * p.k * S / p.J_A), (2 * p.b * S + p.b_t) / p.J_A


def rule_dt(p, opts, v: float, n: int | None = None) -> float:
    """min(dt_max, T_n/120, T_n acc/20, dt_stab/2, cfl g(V) h/v, 2 acc 2a/v), g(V) =
    min(max(1, V/3), 4), on the mesh n (default opts.n; the solver's own when the rule
    chose it): docs/nonlinear_model.md, the step rule and the mesh-and-step rule."""
    n = n or opts.n
    w, c = omega_damping(p)
    T = 2 * math.pi / w
    wmin = 1.000001 / 1e6     # the accuracy's terms yield to the work bound (1e6 steps/s)
    d = min(opts.dt_max, T / 120, max(T * opts.accuracy / 20, wmin), 0.5 * stable_dt(w, c))
    if v > 0:
        V = v / (2 * p.a * w)
        g = min(max(1.0, V / 3.0), 4.0)
        d = min(d, opts.cfl * g * (2 * p.a / (n - 1)) / v,
                max(2 * opts.accuracy * 2 * p.a / v, wmin))
    return d
