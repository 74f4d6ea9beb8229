"""An independent implementation of the fast scheme's step rule (twcore.h,
docs/nonlinear_model.md "The step rule") for the tests: numpy eigenvalues of the
rigid-body step's amplification matrix instead of the core's closed 2x2 formula."""

import math

import numpy as np

from towedwheel.params import natural_frequency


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


def rule_terms(p, opts, v: float, n: int | None = None) -> dict[str, float]:
    """The terms of the step rule (``rule_dt`` is their least), by name: dt_max, the
    caster's period T_n/120, the accuracy's period term T_n acc/30, half the rigid-body
    step's stability bound, and with v > 0 the transport's Courant term cfl g(V) h/v
    (``courant`` where g(V) = min(max(1, V/3), 4) is below its cap, ``courant_capped``
    at the cap 4) and the accuracy's transit term 2 acc 2a/v; on the mesh n (default
    opts.n; the solver's own when the rule chose it): docs/nonlinear_model.md, the step
    rule and the mesh-and-step rule."""
    n = n or opts.n
    w, c = omega_damping(p)
    T = 2 * math.pi / w
    wmin = 1.000001 / 1e6     # the accuracy's terms yield to the work bound (1e6 steps/s)
    t = {"dt_max": opts.dt_max, "period": T / 120,
         "accuracy_period": max(T * opts.accuracy / 30, wmin),
         "stability": 0.5 * stable_dt(w, c)}
    if v > 0:
        V = v / (2 * p.a * w)
        g = min(max(1.0, V / 3.0), 4.0)
        t["courant_capped" if V / 3.0 >= 4.0 else "courant"] = (
            opts.cfl * g * (2 * p.a / (n - 1)) / v)
        t["accuracy_transit"] = max(2 * opts.accuracy * 2 * p.a / v, wmin)
    return t


def rule_dt(p, opts, v: float, n: int | None = None) -> float:
    """min(dt_max, T_n/120, T_n acc/30, dt_stab/2, cfl g(V) h/v, 2 acc 2a/v), g(V) =
    min(max(1, V/3), 4): the least of ``rule_terms``."""
    return min(rule_terms(p, opts, v, n).values())


def rule_n(p, speed, acc=0.02):
    """docs/nonlinear_model.md: n - 1 = max(48 (0.02/min(acc, 0.02)) clamp(2/V, 1, 2),
    min(1, V/4)/theta), odd, in [49, 2001] (the mesh term never coarser than at the
    default accuracy)."""
    wn = natural_frequency(p)
    V = speed / (2 * p.a * wn)
    am = min(acc, 0.02)
    m = 48 * (0.02 / am) * min(max(2 / V, 1), 2) if V > 0 else 96 * (0.02 / am)
    if V > 0:
        dt = min(2 * math.pi / wn * acc / 30, 2 * acc * 2 * p.a / speed)
        m = max(m, min(1, V / 4) / (speed * dt / (2 * p.a)))
    k = math.ceil(min(max(m, 20), 2000))
    k += k % 2
    return min(k, 2000) + 1
