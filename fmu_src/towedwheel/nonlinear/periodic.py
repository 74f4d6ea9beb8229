"""Periodic orbits of the nonlinear towed wheel: shooting and pseudo-arclength continuation.

References: the paper's Fig. 8c (the branch of micro-shimmy orbits of the rig between the
supercritical Hopf point at ~0.75 m/s and the subcritical one at ~0.44 m/s, with a fold
below the island); the model (1)-(3), (5), (18)-(22) as solved by the ``fast`` scheme of
the compiled core (``fmu_src/native``, ``twcore.h``).  Method: single shooting on a Poincare
section with Newton's method and a finite-difference Jacobian, and Keller's
pseudo-arclength continuation (H. B. Keller, "Numerical solution of bifurcation and
nonlinear eigenvalue problems", 1977; e.g. Seydel, "Practical Bifurcation and Stability
Analysis", ch. 7).  Derivation and measured results: docs/bifurcation.md.

Shooting.  The state of the discretised model is x = (psi, psidot, q_0 .. q_{n-1}).  A
periodic orbit is sought at the section psidot = 0 (a turning point of psi): unknowns
z = (psi, q, T), equations G(z) = Phi_T(psi, 0, q) - (psi, 0, q) = 0 (n + 2 equations in
n + 2 unknowns), where Phi_T is m equal steps dt = T/m of the fast scheme with the inputs
(v, w = 0, wdot = 0) held, so that the map is smooth in T.  m is chosen once per solve as
ceil(T / dt_default(v)) (Courant number at most the ``cfl`` setting, as the simulation).
The sliding flags: under the paper's rule the relaxation (20)-(21) starts from scratch
after every step, so Phi_T depends on (psi, psidot, q) alone.  Under the kinetic rule (the
default) the directions S in which the nodes slid in the step before are state too (they
set the friction limit of the next step, tw_relax.c ``slide_limit``): they are discrete, so
they are not unknowns; each period starts from the S that the last base run of Newton's
method ended with (a fixed-point iteration on S beside Newton on the continuous state;
all the difference columns of one Jacobian use the same S).  Phi_T is continuous and
piecewise smooth (a node that starts sliding one step later changes the result by O(dt)
times its jump), which limits Newton's attainable residual to about 1e-10 relative
(measured, docs/bifurcation.md).

The Jacobian is built by two-sided differences, two periods per column (2 (n + 3) periods
per Newton iteration: psi, psidot, q, T; one period at n = 100 costs ~1-4 ms): central
where both sides agree, the smooth side where a stick/slip switch makes the map jump
inside one of the two intervals (a jump of size d would put d/eps into the column and a
spurious Floquet multiplier of order 100 into the spectrum: measured); the psidot
column completes the monodromy matrix dPhi_T/dx, whose eigenvalues are the Floquet
multipliers.  One multiplier belongs to the shift along the orbit (1 for the exact flow,
1 + O(discretisation) here): it is identified by its eigenvector's alignment with the
flow direction at the section and excluded from the stability verdict.

Sign conventions as in ``model`` (Figure 1 of the paper).  The orbit is reported at its
maximum of psi (psidot = 0, psiddot < 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import ShootingError
from ..params import ParameterError, TowedWheelParams
from .options import SolverOptions, check_solver_params, periodic_options

__all__ = ["PeriodicOrbit", "Shooter", "orbit_guess_from_simulation", "find_orbit",
           "ContinuationPoint", "continue_branch", "ShootingError"]


@dataclass
class PeriodicOrbit:
    """A periodic orbit at one parameter point (stable or not)."""
    params: TowedWheelParams
    n: int
    psi0: float                 # rad, psi at the section (psidot = 0)
    q0: np.ndarray              # m, q at the section
    period_s: float
    m: int                      # steps per period
    amplitude_rad: float        # half the peak-to-peak of psi over the period
    mean_slip_power_w: float    # W_slip over one period / T
    frequency_hz: float
    multipliers: np.ndarray     # Floquet multipliers (complex), the trivial one removed
    trivial_multiplier: complex
    stable: bool
    residual: float             # max |G| scaled by the amplitude (psi) and q scale
    iterations: int
    psi_t: np.ndarray | None = field(repr=False, default=None)   # psi at the m + 1 grid points

    @property
    def v(self) -> float:
        return float(self.params.v)

    def as_dict(self) -> dict[str, Any]:
        mu = self.multipliers
        order = np.argsort(-np.abs(mu))
        return {"v": self.v, "l": float(self.params.l), "amplitude_rad": self.amplitude_rad,
                "period_s": self.period_s, "frequency_hz": self.frequency_hz,
                "mean_slip_power_w": self.mean_slip_power_w, "stable": bool(self.stable),
                "multipliers": [[float(z.real), float(z.imag)] for z in mu[order][:6]],
                "max_multiplier_abs": float(np.max(np.abs(mu))) if mu.size else 0.0,
                "trivial_multiplier": [float(self.trivial_multiplier.real),
                                       float(self.trivial_multiplier.imag)],
                "steps_per_period": int(self.m), "n": int(self.n),
                "residual": self.residual, "newton_iterations": self.iterations}


class Shooter:
    """The return map Phi_T of the fast scheme at fixed parameters (one C instance).

    ``period(psi, psidot, q, T, m)`` runs m steps of dt = T/m from the given state with
    v held (w = wdot = 0); returns the final state, the psi samples and W_slip.
    """

    def __init__(self, params: TowedWheelParams,
                 options: SolverOptions | None = None) -> None:
        from .._native import binding  # the compiled core (ImportError if not built)
        options = options or periodic_options()
        if options.scheme != "fast":
            raise ParameterError(f"option 'scheme' = {options.scheme!r}: periodic orbits "
                                 f"are computed on the 'fast' scheme (the compiled core)")
        check_solver_params(params)
        self.params = params
        self.options = options
        self.n = int(options.n)
        self.core = binding.Core(params, self.n, options.sliding_mode)
        # the options' accuracy chooses the step (the rule); no estimator on the map
        self.core.set_accuracy(options.accuracy, False, False, 0.0)
        self.h = 2.0 * params.a / (self.n - 1)
        self._rec = np.zeros((1, 17))
        self.runs = 0
        # sliding directions at the section (kinetic rule, module docstring); None: 0
        self.S: np.ndarray | None = None
        self.S_end = np.zeros(self.n)

    def default_dt(self, v: float) -> float:
        return self.core.default_dt(v, self.options.cfl, self.options.dt_max)

    def steps_for(self, T: float, v: float) -> int:
        """m = ceil(T / dt_default(v)): Courant number at most the cfl setting."""
        if not (math.isfinite(T) and T > 0):
            raise ShootingError(f"period T = {T} s is not positive and finite")
        return max(8, int(math.ceil(T / self.default_dt(v) - 1e-9)))

    def period(self, psi: float, psidot: float, q: np.ndarray, T: float, m: int,
               v: float, record: bool = False
               ) -> tuple[np.ndarray, np.ndarray | None, float]:
        c = self.core
        c.start(0.0, psi, psidot, q, v, 0.0, 0.0, 0.0, T / m)
        if self.S is not None:
            c.S[:] = self.S
        if record:
            if self._rec.shape[0] != m:
                self._rec = np.zeros((m, 17))
            done, _ = c.run(m, 1, self._rec, v, 0.0, 0.0, 0.0)
        else:
            done, _ = c.run(m, m, self._rec[:1], v, 0.0, 0.0, 0.0)
        self.runs += 1
        self.S_end[:] = c.S
        if done != m:
            raise ShootingError(f"non-finite state in the shooting run at v = {v} m/s, "
                                f"T = {T} s")
        return c.y.copy(), (self._rec[:, 0].copy() if record else None), float(c.acc[2])


class ShootingProblem:
    """G(z; p) with z = (psi, q, T) and the parameter p (name ``par``), FD Jacobians."""

    def __init__(self, base: TowedWheelParams, options: SolverOptions,
                 par: str = "v") -> None:
        if par not in base.__dataclass_fields__:
            raise ParameterError(f"parameter {par!r} is not a parameter of the towed wheel: "
                                 f"one of {', '.join(base.__dataclass_fields__)}")
        self.base = base
        self.options = options
        self.par = par
        self.n = int(options.n)
        self._shooters: dict[float, Shooter] = {}
        self.eps = 1e-6          # relative step of the finite differences
        self.one_sided = 0       # columns where a stick/slip switch forced one side

    @property
    def periods_run(self) -> int:
        """Periods integrated by the shooters held now (a work counter)."""
        return sum(s.runs for s in self._shooters.values())

    def shooter(self, p: float) -> Shooter:
        """A C instance for the parameter value p (v is an input: one instance)."""
        key = 0.0 if self.par == "v" else float(p)
        sh = self._shooters.get(key)
        if sh is None:
            if len(self._shooters) > 8:
                self._shooters.clear()
            sh = Shooter(self.params(p), self.options)
            self._shooters[key] = sh
        return sh

    def params(self, p: float) -> TowedWheelParams:
        return self.base.replace(**{self.par: float(p)})

    def v(self, p: float) -> float:
        return float(p) if self.par == "v" else float(self.base.v)

    def residual(self, z: np.ndarray, p: float, m: int) -> np.ndarray:
        n = self.n
        sh = self.shooter(p)
        y, _, _ = sh.period(z[0], 0.0, z[1:n + 1], z[n + 1], m, self.v(p))
        G = np.empty(n + 2)
        G[0] = y[0] - z[0]
        G[1] = y[1]
        G[2:] = y[2:] - z[1:n + 1]
        return G

    def jacobians(self, z: np.ndarray, p: float, m: int, with_p: bool
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
        """G, dG/dz (n+2 x n+2), dG/dp (or None), the monodromy matrix (n+2 x n+2)."""
        n = self.n
        sh = self.shooter(p)
        v = self.v(p)
        psi, q, T = z[0], z[1:n + 1], z[n + 1]
        y0, _, _ = sh.period(psi, 0.0, q, T, m, v)
        S_next = sh.S_end.copy()    # the section's sliding directions for the next iterate
        x0 = np.concatenate([[psi, 0.0], q])
        G = y0 - x0
        amp = max(abs(psi), 1e-6)
        qs = max(float(np.max(np.abs(q))), 1e-9)
        eps_x = np.concatenate([[self.eps * amp, self.eps * amp * 2 * math.pi / T],
                                np.full(n, self.eps * qs)])

        def column(fun: Callable[[float], np.ndarray], eps: float) -> np.ndarray:
            """Two-sided differences: central where the two sides agree; where a
            stick/slip switch lies in one of the two intervals (the map jumps there,
            module docstring) the side of the smaller norm, which is the smooth one."""
            yf, yb = fun(eps), fun(-eps)
            df, db = (yf - y0) / eps, (y0 - yb) / eps
            nf, nb = np.linalg.norm(df / sx), np.linalg.norm(db / sx)
            if np.linalg.norm((df - db) / sx) <= 0.05 * (nf + nb) + 1e-12:
                return np.asarray(0.5 * (df + db))
            self.one_sided += 1
            return np.asarray(df if nf < nb else db)

        sx = np.concatenate([[amp, amp * 2 * math.pi / T], np.full(n, qs)])
        Mono = np.empty((n + 2, n + 2))
        for j in range(n + 2):
            def fun(e: float, j: int = j) -> np.ndarray:
                x = x0.copy()
                x[j] += e
                return sh.period(x[0], x[1], x[2:], T, m, v)[0]
            Mono[:, j] = column(fun, eps_x[j])
        dT = column(lambda e: sh.period(psi, 0.0, q, T + e, m, v)[0], self.eps * T)
        J = np.empty((n + 2, n + 2))
        J[:, 0] = Mono[:, 0]
        J[:, 1:n + 1] = Mono[:, 2:]
        J[0, 0] -= 1.0
        J[np.arange(2, n + 2), np.arange(1, n + 1)] -= 1.0
        J[:, n + 1] = dT
        Gp = None
        if with_p:
            ep = self.eps * max(abs(p), 1e-3)
            Gp = column(lambda e: self.shooter(p + e).period(psi, 0.0, q, T, m,
                                                             self.v(p + e))[0], ep)
        sh.S = S_next
        return G, J, Gp, Mono

    def monodromy(self, z: np.ndarray, p: float, m: int) -> np.ndarray:
        """dPhi_T/dx for the Floquet multipliers, robust to the map's jumps: per column
        four differences (+-eps, +-3 eps); the two that agree best are averaged (a jump
        inside one interval spoils the differences whose interval holds it, and a
        spoiled one disagrees with the rest by jump/eps)."""
        n = self.n
        sh = self.shooter(p)
        v = self.v(p)
        psi, q, T = z[0], z[1:n + 1], z[n + 1]
        x0 = np.concatenate([[psi, 0.0], q])
        y0 = sh.period(psi, 0.0, q, T, m, v)[0]
        amp = max(abs(psi), 1e-6)
        qs = max(float(np.max(np.abs(q))), 1e-9)
        sx = np.concatenate([[amp, amp * 2 * math.pi / T], np.full(n, qs)])
        Mono = np.empty((n + 2, n + 2))
        for j in range(n + 2):
            e = self.eps * sx[j]
            d = []
            for f in (1.0, -1.0, 3.0, -3.0):
                x = x0.copy()
                x[j] += f * e
                d.append((sh.period(x[0], x[1], x[2:], T, m, v)[0] - y0) / (f * e))
            best, pair = math.inf, (0, 1)
            dist: float
            for a in range(4):
                for b in range(a + 1, 4):
                    dist = float(np.linalg.norm((d[a] - d[b]) / sx))
                    if dist < best:
                        best, pair = dist, (a, b)
            Mono[:, j] = 0.5 * (d[pair[0]] + d[pair[1]])
        return Mono

    def scales(self, z: np.ndarray, amp_scale: float) -> np.ndarray:
        """Scale of each unknown for the arclength: psi by ``amp_scale``, q by the
        orbit's q scale times amp_scale / amplitude, T by itself."""
        n = self.n
        amp = max(abs(z[0]), 1e-9)
        qs = max(float(np.max(np.abs(z[1:n + 1]))), 1e-12) * amp_scale / amp
        return np.concatenate([[amp_scale], np.full(n, qs), [z[n + 1]]])


def residual_norm(G: np.ndarray, z: np.ndarray, n: int) -> float:
    """max |G| with psi, psidot (times T/2pi) and q rows scaled by the orbit's size."""
    amp = max(abs(z[0]), 1e-6)
    qs = max(float(np.max(np.abs(z[1:n + 1]))), 1e-9)
    T = z[n + 1]
    return float(max(abs(G[0]) / amp, abs(G[1]) * T / (2 * math.pi) / amp,
                     np.max(np.abs(G[2:])) / qs))


def finish_orbit(prob: ShootingProblem, z: np.ndarray, p: float, m: int,
                 Mono: np.ndarray | None, res: float, its: int) -> PeriodicOrbit:
    """The orbit's record from its solved z: amplitude, slip power, the Floquet
    multipliers of the monodromy matrix computed here at z.  ``Mono`` (Newton's last
    Jacobian, taken at the iterate before z) is not used: the multipliers decide
    stability and must be those of the solved orbit."""
    n = prob.n
    sh = prob.shooter(p)
    v = prob.v(p)
    T = float(z[n + 1])
    _, psi_t, Wsl = sh.period(z[0], 0.0, z[1:n + 1], T, m, v, record=True)
    psi_all = np.concatenate([[z[0]], psi_t])
    amp = 0.5 * (float(np.max(psi_all)) - float(np.min(psi_all)))
    Mono = prob.monodromy(z, p, m)
    mu, vec = np.linalg.eig(Mono)
    # the flow direction at the section: one step of the scheme, (x(dt) - x(0)) / dt
    sh.period(z[0], 0.0, z[1:n + 1], T / m, 1, v)
    f = np.concatenate([[sh.core.y[0] - z[0], sh.core.y[1]], sh.core.y[2:] - z[1:n + 1]])
    sc = np.concatenate([[max(abs(z[0]), 1e-6)] * 2, np.full(n, max(np.max(np.abs(z[1:n + 1])),
                                                                     1e-9))])
    fs = f / sc
    fs /= np.linalg.norm(fs)
    vs = vec / sc[:, None]
    vs /= np.linalg.norm(vs, axis=0)
    align = np.abs(fs @ vs)
    k = int(np.argmax(align))
    triv = complex(mu[k])
    rest = np.delete(mu, k)
    stable = bool(np.max(np.abs(rest)) < 1.0) if rest.size else True
    return PeriodicOrbit(params=prob.params(p), n=n, psi0=float(z[0]),
                         q0=z[1:n + 1].copy(), period_s=T, m=m, amplitude_rad=amp,
                         mean_slip_power_w=Wsl / T, frequency_hz=1.0 / T,
                         multipliers=rest, trivial_multiplier=triv, stable=stable,
                         residual=res, iterations=its, psi_t=psi_all)


def orbit_guess_from_simulation(params: TowedWheelParams,
                                options: SolverOptions | None = None,
                                *, psidot0: float = -2.0, t_settle: float = 60.0,
                                psi0: float = 0.0, q0: np.ndarray | None = None,
                                min_amplitude: float = 1e-4
                                ) -> tuple[float, np.ndarray, float]:
    """(psi, q, T) at a maximum of psi after t_settle s of simulation: the start of
    Newton's method on a stable orbit (or near an unstable one, for short t_settle).

    Raises ShootingError if the motion has decayed (no orbit to start from)."""
    from .solver import make_solver
    options = options or periodic_options()
    s = make_solver(params, options, psi0=psi0, psidot0=psidot0, q0=q0)
    nset = int(round(t_settle / s.dt))
    if nset > 0:
        s.run(nset)
    # step until two maxima of psi (psidot from + to -): the later state and the period
    tmax: list[float] = []
    states: list[np.ndarray] = []
    prev = s.y[1]
    t_lim = s.t + 20.0
    while len(tmax) < 3 and s.t < t_lim:
        y_old = s.y.copy()
        s.step()
        if prev > 0.0 >= s.y[1]:
            # linear interpolation of the crossing time in the step
            th = prev / (prev - s.y[1])
            tmax.append(s.t - s.dt + th * s.dt)
            states.append(y_old + th * (s.y - y_old))
        prev = s.y[1]
    if len(tmax) < 3:
        raise ShootingError(f"no oscillation after {t_settle} s at {params.v} m/s: the motion "
                            f"has decayed (psi = {s.y[0]:.3g} rad), no orbit to start from")
    y = states[-1]
    T = tmax[-1] - tmax[-2]
    if abs(y[0]) < min_amplitude:
        raise ShootingError(f"the motion at {params.v} m/s has decayed to {abs(y[0]):.3g} "
                            f"rad (below {min_amplitude:g} rad) after {t_settle:g} s: no "
                            f"orbit to start from (a larger disturbance may reach one)")
    return float(y[0]), y[2:].copy(), float(T)


# Scaled residual accepted once Newton stalls: the map's non-smooth floor.  A node whose
# required force grazes the static limit p_cr on the orbit slides, or does not, by a
# perturbation: the map jumps by that node's slip, so an exact fixed point need not
# exist; Newton then stalls at 1e-6 .. 1e-3 of the orbit's size (measured at the rig,
# largest near the fold), still below the discretisation error (~1e-2).  The residual
# is reported with every orbit.
FLOOR = 2e-3


def _newton(prob: ShootingProblem, z: np.ndarray, p: float, m: int, tol: float, maxit: int,
            arclength: tuple[np.ndarray, float, np.ndarray, float, np.ndarray] | None = None
            ) -> tuple[np.ndarray, float, np.ndarray, float, int]:
    """Newton on G(z; p) = 0 (p fixed), or, with ``arclength`` = (t_z, t_p, X_pred, w),
    on [G; t . W (X - X_pred)] = 0 with (z, p) both unknown.  Returns z, p, Mono, res, its."""
    n = prob.n
    last = math.inf
    best = None
    psi_start = abs(z[0])
    for it in range(1, maxit + 1):
        if abs(z[0]) < 1e-2 * psi_start:
            raise ShootingError(f"Newton on the return map ran to rolling (psi at the "
                                f"section {z[0]:.3g} rad from {psi_start:.3g} rad) at "
                                f"{prob.par} = {p:.6g}: no orbit near the guess")
        G, J, Gp, Mono = prob.jacobians(z, p, m, with_p=arclength is not None)
        res = residual_norm(G, z, n)
        if res < tol:
            return z, p, Mono, res, it - 1
        if best is None or res < best[3]:
            best = (z.copy(), p, Mono, res, it - 1)
        if it > 2 and res > 0.5 * last and best[3] < FLOOR:
            # the residual no longer falls: the non-smooth floor of the map (FLOOR)
            return best
        last = res
        if arclength is None:
            dz = np.linalg.solve(J, -G)
            dp = 0.0
        else:
            tz, tp, Xz, Xp, w = arclength
            A = np.zeros((n + 3, n + 3))
            A[:n + 2, :n + 2] = J
            A[:n + 2, n + 2] = Gp
            A[n + 2, :n + 2] = tz * w[:n + 2] ** 2
            A[n + 2, n + 2] = tp * w[n + 2] ** 2
            rhs = np.concatenate([-G, [-(tz @ ((z - Xz) * w[:n + 2] ** 2)
                                         + tp * (p - Xp) * w[n + 2] ** 2)]])
            d = np.linalg.solve(A, rhs)
            dz, dp = d[:n + 2], d[n + 2]
        # damped step: keep T positive and the step in psi below the amplitude
        lam = 1.0
        if abs(dz[0]) > 0.5 * abs(z[0]):
            lam = 0.5 * abs(z[0]) / abs(dz[0])
        if abs(dz[n + 1]) > 0.2 * z[n + 1]:
            lam = min(lam, 0.2 * z[n + 1] / abs(dz[n + 1]))
        z = z + lam * dz
        p = p + lam * dp
    G = prob.residual(z, p, m)
    res = residual_norm(G, z, n)
    if best is not None and best[3] < FLOOR:
        return best
    raise ShootingError(f"Newton on the return map did not converge at {prob.par} = {p:.6g} "
                        f"in {maxit} iterations (scaled residual {res:.3g}, tolerance {tol:g})")


def find_orbit(params: TowedWheelParams, options: SolverOptions | None = None, *,
               guess: tuple[float, np.ndarray, float] | None = None, tol: float = 1e-9,
               maxit: int = 12, **sim: Any) -> PeriodicOrbit:
    """The periodic orbit at ``params`` by shooting from ``guess`` = (psi, q, T), or from
    a simulation (``orbit_guess_from_simulation(**sim)``) if no guess is given."""
    options = options or periodic_options()
    prob = ShootingProblem(params, options, "v")
    if guess is None:
        guess = orbit_guess_from_simulation(params, options, **sim)
    psi, q, T = guess
    z = np.concatenate([[psi], np.asarray(q, dtype=float), [T]])
    v = float(params.v)
    m = prob.shooter(v).steps_for(T, v)
    z, _, Mono, res, its = _newton(prob, z, v, m, tol, maxit)
    return finish_orbit(prob, z, v, m, Mono, res, its)


@dataclass
class ContinuationPoint:
    orbit: PeriodicOrbit
    p: float                    # the continuation parameter's value
    tangent_p: float            # d p / d s (scaled) at the point


def continue_branch(start: PeriodicOrbit, *, parameter: str = "v", p_min: float = -math.inf,
                    p_max: float = math.inf, direction: float = -1.0, ds: float = 0.05,
                    ds_min: float = 1e-3, ds_max: float = 0.3, max_points: int = 60,
                    stop_amplitude: float = 0.0, tol: float = 1e-8, maxit: int = 10,
                    p_scale: float | None = None, amp_scale: float = 5e-3, options: SolverOptions | None = None,
                    callback: Callable[[ContinuationPoint], None] | None = None
                    ) -> list[ContinuationPoint]:
    """Pseudo-arclength continuation of the orbit ``start`` in ``parameter``.

    Unknowns X = (psi, q, T, p), scaled by ``amp_scale`` (rad; q by the start orbit's
    ratio of q to psi), the period and ``p_scale`` (default 0.1 m/s for v, 10 % of the
    value otherwise).  Secant
    predictor (tangent from the null vector of [dG/dz dG/dp] at the first point),
    Newton corrector on the arclength condition, step halving on failure and growth by
    1.5 after a fast convergence.  ``direction`` is the initial sign of dp/ds.  Stops
    when p leaves [p_min, p_max], the amplitude falls below ``stop_amplitude`` or psi at
    the section changes sign (the branch reaches a Hopf point), ``ds`` falls below
    ``ds_min``, or after ``max_points``.
    """
    options = options or periodic_options(start.n)
    prob = ShootingProblem(start.params, options, parameter)
    n = prob.n
    p0 = float(getattr(start.params, parameter))
    if p_scale is None:
        p_scale = 0.1 if parameter == "v" else 0.1 * max(abs(p0), 1e-3)
    z = np.concatenate([[start.psi0], start.q0, [start.period_s]])
    w = 1.0 / np.concatenate([prob.scales(z, amp_scale), [p_scale]])
    w[1:n + 1] /= math.sqrt(n)       # q has n components: weigh it as one quantity
    # tangent at the start: null vector of [J, Gp]
    m = start.m
    G, J, Gp, _ = prob.jacobians(z, p0, m, with_p=True)
    assert Gp is not None      # with_p=True
    A = np.hstack([J, Gp[:, None]]) / w[None, :]
    _, _, Vt = np.linalg.svd(A)
    t = Vt[-1] / w                  # back to unscaled coordinates
    t /= np.linalg.norm(t * w)
    if t[-1] * direction < 0:
        t = -t
    pts = [ContinuationPoint(start, p0, float(t[-1] * w[-1]))]
    X = np.concatenate([z, [p0]])
    while len(pts) < max_points:
        Xp = X + ds * t
        zp, pp = Xp[:n + 2], Xp[n + 2]
        if not (math.isfinite(pp)) or zp[n + 1] <= 0:
            ds *= 0.5
            if ds < ds_min:
                break
            continue
        m = prob.shooter(pp).steps_for(zp[n + 1], prob.v(pp))
        try:
            zn, pn, Mono, res, its = _newton(prob, zp.copy(), pp, m, tol, maxit,
                                             arclength=(t[:n + 2], t[n + 2], zp, pp, w))
        except (ShootingError, np.linalg.LinAlgError, ParameterError):
            ds *= 0.5
            if ds < ds_min:
                break
            continue
        if zn[0] * X[0] <= 0.0:
            # psi at the section changed sign: the step went through the Hopf point
            # (A = 0) onto the mirror image of the same branch (psi -> -psi, half a period
            # later); the branch ends here
            break
        Xn = np.concatenate([zn, [pn]])
        tn = (Xn - X)
        tn /= np.linalg.norm(tn * w)
        if tn @ (t * w * w) < 0:     # keep the orientation
            tn = -tn
        orbit = finish_orbit(prob, zn, pn, m, Mono, res, its)
        pts.append(ContinuationPoint(orbit, float(pn), float(tn[-1] * w[-1])))
        if callback is not None:
            callback(pts[-1])
        X, t = Xn, tn
        if its <= 3:
            ds = min(ds * 1.5, ds_max)
        if not (p_min <= pn <= p_max) or orbit.amplitude_rad < stop_amplitude:
            break
    return pts
