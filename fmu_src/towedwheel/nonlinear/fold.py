"""The fold of periodic orbits and the end of the unstable branch, at a prescribed
amplitude (issue 22).

References: the paper's Fig. 8c (rig of Table 2, l = 0.3 m: the branch of micro-shimmy
orbits turns at a fold below the linear island of eq. (14) and ends, unstable, at the
subcritical Hopf point); the model (1)-(3), (5), (18)-(22) as solved by the fast scheme;
the shooting of ``periodic`` (z = (psi, q, T) at the section psidot = 0,
G(z; v) = Phi_T(psi, 0, q) - (psi, 0, q)).  Derivation and results: docs/bifurcation.md.

**Amplitude as the parameter of the branch.**  At the fold the branch turns in v: dv/ds
= 0, dG/dz is singular, and one Floquet multiplier besides the shift's passes through
+1 (below 1 on the stable side, above on the unstable side).  psi at the section (the
maximum of psi, i.e. the amplitude) keeps growing through the fold, so fixing it,
psi = psi_0, and solving G(psi_0, q, T; v) = 0 for (q, T, v) is a square system whose
Jacobian [dG/dq, dG/dT, dG/dv] stays regular there (it is the arclength system of
``periodic`` with the arclength row replaced by psi = psi_0).  The same holds on the
unstable branch down to vanishing amplitude, where geometric steps in psi_0 reach the
Hopf point that fixed arclength steps jump over.  It fails only where the amplitude
itself turns (its maximum on the stable branch, far from the fold).

**The fold fit** (one, used everywhere): v at ``points`` amplitudes spread evenly over
psi* (1 +- ``window``) around the turning point, all with the same number of steps per
period m (so that the discrete map does not change between them), and the vertex of the
least-squares parabola v(psi_0) through them (``fold_fit``).  The map is only piecewise
smooth (a node switching between sticking and sliding moves v by a small jump), so
v(psi_0) scatters about a smooth curve; the fit averages the scatter and reports it
(``fit_rms``, ``fit_stderr``).  The vertex value is insensitive to the parabola's
misfit in psi (a cubic term shifts the vertex in psi, which changes v only at second
order).

**Chord iterations.**  Newton's Jacobian costs 2 (n + 3) periods; the solves at the
neighbouring amplitudes of one fit (and the steps of the branch end) reuse it, with
one period per iteration, and rebuild it only when the residual stops falling fast.

**Mesh limit** (``extrapolate_in_mesh``): the fold at several n, h = 2a/(n - 1), fitted
by f = f_inf + C h^p with the observed order p.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..errors import SolverFailure
from ..params import ParameterError, TowedWheelParams
from ..fields import Range, check_integer, param, validate
from .options import SolverOptions, periodic_options
from .periodic import FLOOR, ShootingError, finish_orbit, ShootingProblem, residual_norm

__all__ = ["FoldOptions", "fold_fit", "AmplitudeSolver", "locate_fold", "branch_to_end",
           "remesh", "fold_in_mesh", "extrapolate_in_mesh", "MeshConvergenceError",
           "fold_from_branch", "fold_by_bisection"]


@dataclass(frozen=True)
class FoldOptions:
    """How the fold and the branch end are located (module docstring)."""

    window: float = param("1", "half width of the fold fit's amplitude window, relative "
                          "to the amplitude at the fold", Range(0.01, 0.5), 0.12)
    points: float = param("1", "amplitudes of the fold fit", Range(3, 41), 11)
    tol: float = param("1", "scaled residual at which a solve has converged",
                       Range(1e-14, 1e-3), 1e-9)
    maxit: float = param("1", "chord iterations per solve (one period each)",
                         Range(2, 1000), 100)
    stall: float = param("1", "scaled residual below which a solve whose residual no "
                         "longer falls is accepted without a fresh Jacobian (the map's "
                         "non-smooth floor)", Range(0.0, 1e-3), 1e-6)
    fit_residual: float = param("1", "largest scaled residual of an orbit in the fold fit "
                                "(orbits stalled above it at the map's floor are left out: "
                                "v is off by about the residual times 1 m/s, measured)",
                                Range(1e-14, 1e-2), 1e-6)
    jump: float = param("1", "largest relative change of the parameter from its prediction "
                        "in one solve of the fold fit; a larger one went to another sheet "
                        "at the same amplitude (measured at l = 0.4 m, n = 150: from the "
                        "fold at 0.482 m/s to the stable side at 0.62 m/s) and is left out",
                        Range(1e-4, 1.0), 0.03)
    end_ratio: float = param("1", "ratio of successive amplitudes on the way to the branch "
                             "end", Range(0.05, 0.95), 0.63)
    end_amplitude: float = param("rad", "smallest amplitude of the branch end",
                                 Range(1e-12, 1e-2), 1e-6)
    end_v_tol: float = param("m/s", "the branch end is reached when v changes by less than "
                             "this over two amplitude steps (the linear regime)",
                             Range(0.0, 1.0), 1e-6)

    def __post_init__(self) -> None:
        validate(self)
        check_integer(self, "points")
        check_integer(self, "maxit")


def fold_fit(amplitudes: Any, values: Any, kind: str = "min") -> dict[str, Any]:
    """The fold fit: the vertex of the least-squares parabola value(amplitude).

    Returns {"amplitude", "value", "rms", "stderr", "inside"}: the vertex, the rms of
    the fit's residuals, the standard error of the vertex value (from the residuals; 0
    for three points) and whether the vertex lies within the amplitudes given.  Raises
    ParameterError for fewer than three points or a parabola that opens the wrong way
    (no minimum for ``kind`` 'min', no maximum for 'max')."""
    x = np.asarray(amplitudes, dtype=float)
    y = np.asarray(values, dtype=float)
    if x.size < 3 or x.size != y.size or not (np.all(np.isfinite(x))
                                              and np.all(np.isfinite(y))):
        raise ParameterError(f"the fold fit needs at least three finite (amplitude, value) "
                             f"pairs, got {x.size}")
    x0, sx = float(np.mean(x)), float(np.ptp(x)) or 1.0
    u = (x - x0) / sx
    A = np.vstack([np.ones_like(u), u, u * u]).T
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    if (c[2] <= 0 and kind == "min") or (c[2] >= 0 and kind == "max"):
        raise ParameterError(f"the fold fit's parabola has no {'minimum' if kind == 'min' else 'maximum'}"
                             f" (curvature {c[2]:.3g}): the points do not bracket a turning point")
    uv = -c[1] / (2 * c[2])
    yv = float(c[0] + c[1] * uv + c[2] * uv * uv)
    r = y - A @ c
    dof = x.size - 3
    rms = float(np.sqrt(np.mean(r * r)))
    stderr = 0.0
    if dof > 0:
        s2 = float(r @ r) / dof
        g = np.array([1.0, uv, uv * uv])
        stderr = float(math.sqrt(max(s2 * g @ np.linalg.inv(A.T @ A) @ g, 0.0)))
    return {"amplitude": float(x0 + uv * sx), "value": yv, "rms": rms, "stderr": stderr,
            "inside": bool(u.min() <= uv <= u.max())}


class AmplitudeSolver:
    """Periodic orbits at a prescribed psi at the section: G(psi_0, q, T; p) = 0 solved for
    (q, T, p) by chord iterations (module docstring) with m steps per period."""

    def __init__(self, prob: ShootingProblem, m: int,
                 options: FoldOptions | None = None) -> None:
        self.prob = prob
        self.m = int(m)
        self.opt = options or FoldOptions()
        self.lu = None
        self.jacobians = 0
        self.periods0 = prob.periods_run

    @property
    def periods(self) -> int:
        return self.prob.periods_run - self.periods0

    def _jacobian(self, z: np.ndarray, p: float) -> None:
        from scipy.linalg import lu_factor
        _, J, Gp, _ = self.prob.jacobians(z, p, self.m, with_p=True)
        assert Gp is not None      # with_p=True
        self.lu = lu_factor(np.hstack([J[:, 1:], Gp[:, None]]))
        self.jacobians += 1

    def solve(self, z: np.ndarray, p: float,
              psi0: float) -> tuple[np.ndarray, float, float, int]:
        """(z, p, scaled residual, iterations) of the orbit with psi = psi0 at the section,
        from the guess (z, p).  Raises ShootingError if it does not converge to the
        tolerance or to the map's non-smooth floor (periodic.FLOOR)."""
        from scipy.linalg import lu_solve
        n = self.prob.n
        z = np.array(z, dtype=float)
        z[0] = psi0
        p = float(p)
        if self.lu is None:
            self._jacobian(z, p)
        best, last, refreshed, slow = None, math.inf, 0, 0
        for it in range(int(self.opt.maxit)):
            try:
                sh = self.prob.shooter(p)
                G = self.prob.residual(z, p, self.m)
            except (ShootingError, ParameterError, SolverFailure):
                break                       # the iterate left the model's valid inputs
            sh.S = sh.S_end.copy()          # the sliding directions: fixed point beside
            res = residual_norm(G, z, n)
            if not math.isfinite(res) or (best is not None and res > 1e3 * max(best[2], 1e-8)):
                break                       # diverging
            if best is None or res < best[2]:
                best = (z.copy(), p, res, it)
            if res < self.opt.tol:
                return z, p, res, it
            # an iteration costs one period, a Jacobian 2 (n + 3): a fresh one only when
            # the residual falls by less than 20 % three times in a row
            slow = slow + 1 if res > 0.8 * last else 0
            if slow >= 3:
                if best[2] < self.opt.stall:
                    return best                 # at the map's non-smooth floor
                if refreshed >= 2:
                    break
                try:
                    self._jacobian(z, p)   # the contraction is slow: a fresh Jacobian
                except (ShootingError, ParameterError, SolverFailure):
                    break
                refreshed += 1
                slow = 0
            last = res
            d = lu_solve(self.lu, -G)
            # damped: the period by at most 20 %, the parameter by at most 5 %
            lam = 1.0
            if abs(d[n]) > 0.2 * z[n + 1]:
                lam = 0.2 * z[n + 1] / abs(d[n])
            if abs(d[n + 1]) > 0.05 * max(abs(p), 1e-3):
                lam = min(lam, 0.05 * max(abs(p), 1e-3) / abs(d[n + 1]))
            z[1:] += lam * d[:n + 1]
            p += lam * d[n + 1]
        if best is not None and best[2] < FLOOR:
            return best
        raise ShootingError(f"no orbit with psi = {psi0:.4g} rad at the section near "
                            f"{self.prob.par} = {p:.6g} (scaled residual "
                            f"{best[2] if best else math.nan:.3g})")


def _summary(prob: ShootingProblem, z: np.ndarray, p: float, m: int,
             res: float) -> dict[str, Any]:
    """Amplitude and mean slip power of the orbit from one recorded period."""
    n = prob.n
    T = float(z[n + 1])
    _, psi_t, W = prob.shooter(p).period(z[0], 0.0, z[1:n + 1], T, m, prob.v(p), record=True)
    psi_all = np.concatenate([[z[0]], psi_t])
    return {prob.par: float(p), "psi0_rad": float(z[0]),
            "amplitude_rad": 0.5 * float(psi_all.max() - psi_all.min()), "period_s": T,
            "mean_slip_power_w": W / T, "residual": float(res), "steps_per_period": int(m)}


def _predict(done: list[Any], psi0: float) -> tuple[np.ndarray, float]:
    """(z, p) at psi0 from the solved (psi, z, p) nearest to it: linear in psi through
    the two nearest (z, p) if there are two, else the nearest scaled."""
    d = sorted(done, key=lambda r: abs(r[0] - psi0))
    if len(d) < 2 or abs(d[1][0] - d[0][0]) < 1e-15:
        return d[0][1].copy(), d[0][2]
    (a1, z1, p1), (a2, z2, p2) = d[0], d[1]
    f = (psi0 - a1) / (a2 - a1)
    return z1 + f * (z2 - z1), p1 + f * (p2 - p1)


def locate_fold(prob: ShootingProblem, guesses: list[tuple[np.ndarray, float]], *,
                options: FoldOptions | None = None,
                kind: str = "min", multipliers: bool = True) -> dict[str, Any]:
    """The fold of the branch near ``guesses`` = [(z, p), ...] (orbits near the turning
    point, at least one; with three or more their parabola centres the window).

    Returns fold_v (the parameter at the vertex, named fold_v also for another
    parameter), psi_fold_rad, the fit's rms and standard error, the points of the fit
    and, with ``multipliers``, the Floquet multipliers of the orbits at the window's
    ends and nearest the vertex (``critical``: the one nearest +1 besides the shift's)."""
    opt = options or FoldOptions()
    t0 = time.perf_counter()
    guesses = [(np.asarray(z, dtype=float), float(p)) for z, p in guesses]
    pick = np.argmin if kind == "min" else np.argmax
    extreme = guesses[int(pick([g[1] for g in guesses]))]
    tries = []
    if len(guesses) >= 3:
        try:
            f = fold_fit([g[0][0] for g in guesses], [g[1] for g in guesses], kind)
            tries.append((guesses, f["amplitude"]))
        except ParameterError:
            pass
    # then centred on the extreme guess alone: where the continuation jumped over the
    # fold (l = 0.4 m, n = 150: from 0.556 to 0.485 m/s, fold at 0.482) the parabola
    # through its three points misplaces the window and every solve in it failed
    tries.append(([extreme], extreme[0][0]))
    err: Exception | None = None
    for gs, psi_c in tries:
        try:
            return _locate_fold(prob, gs, psi_c, opt, kind, multipliers, t0)
        except (ShootingError, ParameterError) as exc:
            err = exc
    assert err is not None      # tries holds at least the extreme guess
    raise err


def _locate_fold(prob: ShootingProblem, guesses: list[tuple[np.ndarray, float]],
                 psi_c: float,
                 opt: FoldOptions, kind: str, multipliers: bool, t0: float) -> dict[str, Any]:
    """locate_fold with the window centred at psi_c."""
    n = prob.n
    g0 = min(guesses, key=lambda g: abs(g[0][0] - psi_c))
    m = prob.shooter(g0[1]).steps_for(g0[0][n + 1], prob.v(g0[1]))
    solver = AmplitudeSolver(prob, m, opt)
    done: list[Any] = [(g[0][0], g[0], g[1]) for g in guesses]
    solved: dict[float, tuple[Any, ...]] = {}
    jumped: list[dict[str, Any]] = []
    fit: dict[str, Any] = {}
    for _ in range(3):                  # the window, recentred on the vertex if needed
        k = int(opt.points)
        targets = psi_c * (1.0 + opt.window * np.linspace(-1.0, 1.0, k))
        order = sorted(targets, key=lambda a: abs(a - psi_c))
        for a in order:
            if any(abs(a - b) < 1e-3 * opt.window * psi_c for b in solved):
                continue
            # predicted from the solved orbits once there are two (the continuation's
            # guesses near the fold may sit at the map's floor, 1e-3, and close together
            # in psi: a line through them points far off)
            zg, pg = _predict(done[len(guesses):] if len(done) - len(guesses) >= 2 else done, a)
            try:
                z, p, res, its = solver.solve(zg, pg, a)
            except (ShootingError, ParameterError):
                continue
            if abs(p - pg) > opt.jump * max(abs(pg), 1e-3):
                jumped.append({"psi0_rad": float(a), prob.par: float(p), "predicted": pg})
                continue
            solved[float(a)] = (z, p, res)
            done.append((a, z, p))
        near = {a: s for a, s in solved.items()
                if abs(a - psi_c) <= opt.window * psi_c * 1.0001}
        good = {a: s for a, s in near.items() if s[2] <= opt.fit_residual}
        if len(good) >= max(3, len(near) // 2):
            near = good
        if len(near) < 3:
            raise ShootingError(f"the fold fit near {prob.par} = {g0[1]:.5g} found only "
                                f"{len(near)} orbits in its window")
        a_s = np.array(sorted(near))
        fit = fold_fit(a_s, [near[a][1] for a in a_s], kind)
        if abs(fit["amplitude"] - psi_c) <= 0.5 * opt.window * psi_c:
            break
        psi_c = fit["amplitude"]
    a_s = np.array(sorted(near))
    out = {"fold_v": fit["value"], "parameter": prob.par, "n": n, "psi_fold_rad": fit["amplitude"],
           "fit_rms": fit["rms"], "fit_stderr": fit["stderr"], "steps_per_period": m,
           "window": opt.window,
           "points": [{"psi0_rad": float(a), prob.par: float(near[a][1]),
                       "residual": float(near[a][2])} for a in a_s],
           "left_out": [{"psi0_rad": float(a), prob.par: float(s[1]), "residual": float(s[2])}
                        for a, s in sorted(solved.items()) if a not in near
                        and abs(a - psi_c) <= opt.window * psi_c * 1.0001],
           "jumped": jumped}
    if multipliers:
        out["floquet"] = []
        i_v = int(np.argmin(np.abs(a_s - fit["amplitude"])))
        for i in sorted({0, i_v, len(a_s) - 1}):
            z, p, res = near[a_s[i]]
            o = finish_orbit(prob, z, p, m, None, res, 0)
            mu = o.multipliers
            crit = mu[int(np.argmin(np.abs(mu - 1.0)))] if mu.size else complex(math.nan)
            # the two multipliers nearest +1, the shift's among them: at the fold they
            # form a Jordan block at +1, which the map's non-smoothness splits into a
            # pair 1 +- sqrt(eps) (real or complex); their product passes 1 there
            allmu = np.append(mu, o.trivial_multiplier)
            two = allmu[np.argsort(np.abs(allmu - 1.0))[:2]]
            out["floquet"].append({"psi0_rad": float(a_s[i]), prob.par: float(p),
                                   "amplitude_rad": o.amplitude_rad, "stable": o.stable,
                                   "critical": [float(crit.real), float(crit.imag)],
                                   "largest_abs": float(np.max(np.abs(mu))),
                                   "pair_product": float(np.real(np.prod(two))),
                                   "shift": [float(o.trivial_multiplier.real),
                                             float(o.trivial_multiplier.imag)]})
    out.update(jacobians=solver.jacobians, periods=solver.periods,
               wall_s=time.perf_counter() - t0)
    z, p, _ = near[a_s[int(np.argmin(np.abs(a_s - fit["amplitude"])))]]
    out["orbit"] = {"z": [float(x) for x in z], prob.par: float(p)}   # nearest the vertex
    return out


def branch_to_end(prob: ShootingProblem, z: np.ndarray, p: float, *,
                  options: FoldOptions | None = None, max_points: int = 60) -> dict[str, Any]:
    """The branch from the orbit (z, p) toward vanishing amplitude: psi at the section
    reduced by ``end_ratio`` per step (solved at that psi, m re-chosen per step as in a
    simulation), until v changes by less than ``end_v_tol`` over two steps (the linear
    regime: the orbit so small that only the edge nodes slide, where the map is linear in
    the amplitude and the branch meets the Hopf point of rolling with sliding), or the
    amplitude falls below ``end_amplitude``.  Returns {"points": [...], "end": {...},
    "reason": ...}."""
    opt = options or FoldOptions()
    n = prob.n
    z = np.asarray(z, dtype=float).copy()
    m = prob.shooter(p).steps_for(z[n + 1], prob.v(p))
    solver = AmplitudeSolver(prob, m, opt)
    done = [(z[0], z.copy(), float(p))]
    pts = [_summary(prob, z, p, m, math.nan)]
    reason = "max_points"
    a = z[0]
    while len(pts) < max_points:
        a = a * opt.end_ratio
        if a < opt.end_amplitude:
            reason = "end_amplitude"
            break
        (a1, z1, p1) = done[-1]
        zg = z1 * (a / a1)                  # q and psi scale with the amplitude
        zg[n + 1] = z1[n + 1]
        pg = p1
        if len(done) > 1:
            (a0, z0, p0) = done[-2]
            pg = p1 + (p1 - p0) / (a1 - a0) * (a - a1)
            zg[n + 1] = z1[n + 1] + (z1[n + 1] - z0[n + 1]) / (a1 - a0) * (a - a1)
        solver.m = prob.shooter(pg).steps_for(zg[n + 1], prob.v(pg))
        try:
            zn, pn, res, its = solver.solve(zg, pg, a)
        except (ShootingError, ParameterError) as exc:
            reason = f"no orbit: {exc}"
            break
        done.append((a, zn, pn))
        pts.append(_summary(prob, zn, pn, solver.m, res))
        if (len(pts) >= 3 and abs(pts[-1][prob.par] - pts[-2][prob.par]) < opt.end_v_tol
                and abs(pts[-2][prob.par] - pts[-3][prob.par]) < opt.end_v_tol):
            reason = "linear regime"
            break
    return {"points": pts, "end": pts[-1], "reason": reason,
            "jacobians": solver.jacobians, "periods": solver.periods}


def remesh(z: np.ndarray, n_from: int, n_to: int) -> np.ndarray:
    """z = (psi, q, T) of an orbit on n_from nodes carried to n_to nodes (q linearly
    interpolated along the contact patch [-a, a]; psi and T kept)."""
    q = np.asarray(z[1:n_from + 1], dtype=float)
    xs = np.linspace(-1.0, 1.0, n_from)
    qn = np.interp(np.linspace(-1.0, 1.0, n_to), xs, q)
    return np.concatenate([[z[0]], qn, [z[n_from + 1]]])


def fold_in_mesh(base: TowedWheelParams, fold: dict[str, Any], meshes: Any, *,
                 parameter: str = "v",
                 options: FoldOptions | None = None, solver_options: SolverOptions | None = None,
                 progress: Callable[[dict[str, Any]], None] | None = None
                 ) -> list[dict[str, Any]]:
    """The fold at every n of ``meshes``, each started from the fold orbit of the nearest
    mesh done before (``fold`` from locate_fold at fold["n"]; its orbit is carried by
    ``remesh``).  Returns one locate_fold result per mesh (no multipliers), by n."""
    import dataclasses
    so = solver_options or periodic_options()
    have = {int(fold["n"]): fold}
    for nn in sorted(int(k) for k in meshes):
        if nn in have:
            continue
        src = have[min(have, key=lambda k: abs(k - nn))]
        z0, p0 = np.array(src["orbit"]["z"]), float(src["orbit"][parameter])
        prob = ShootingProblem(base.replace(**{parameter: float(p0)}),
                        dataclasses.replace(so, n=nn), parameter)
        have[nn] = locate_fold(prob, [(remesh(z0, int(src["n"]), nn), p0)], options=options,
                               multipliers=False)
        if progress is not None:
            progress(have[nn])
    return [have[k] for k in sorted(have) if k in {int(x) for x in meshes} | {int(fold["n"])}]


class MeshConvergenceError(ValueError):
    """The values do not show a convergent sequence under mesh refinement."""


def _fit_limit(h: np.ndarray, f: np.ndarray, w: np.ndarray, p: float
               ) -> tuple[float, float, float, float]:
    """Weighted least squares of f = f_inf + C h^p at fixed p: (f_inf, C, chi^2, se of
    f_inf from the weights)."""
    A = np.vstack([np.ones_like(h), h ** p]).T
    Aw = A * w[:, None]
    c, *_ = np.linalg.lstsq(Aw, f * w, rcond=None)
    r = (f - A @ c) * w
    chi2 = float(r @ r)
    # the covariance from the weights, widened by the scatter if it exceeds them
    cov = np.linalg.pinv(Aw.T @ Aw) * max(1.0, chi2 / max(h.size - 2, 1))
    return float(c[0]), float(c[1]), chi2, float(math.sqrt(max(cov[0, 0], 0.0)))


def _best_order(h: np.ndarray, f: np.ndarray, w: np.ndarray, lo: float, hi: float) -> float:
    """The order p in [lo, hi] of least chi^2 (a scan, then golden section)."""
    ps = np.linspace(lo, hi, 161)
    chi = [_fit_limit(h, f, w, p)[2] for p in ps]
    k = int(np.argmin(chi))
    a, b = ps[max(k - 1, 0)], ps[min(k + 1, ps.size - 1)]
    g = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        c, d = b - g * (b - a), a + g * (b - a)
        if _fit_limit(h, f, w, c)[2] < _fit_limit(h, f, w, d)[2]:
            b = d
        else:
            a = c
    return float(0.5 * (a + b))


def extrapolate_in_mesh(ns: Any, values: Any, *, stderr: Any = None,
                        formal_order: float = 1.0,
                        min_order: float = 0.3, max_order: float = 4.0) -> dict[str, Any]:
    """The mesh limit of ``values`` computed at the meshes ``ns`` (h = 1/(n - 1)).

    Model f = f_inf + C h^p.  The observed order p: least squares over all meshes
    (weights 1/stderr, the fold fit's standard errors; equal weights without them; with
    three meshes the fit is exact); the limit f_inf at that order.  Its uncertainty is
    the largest of (a) the distance to the limit at the formal order (``formal_order``:
    1, the edge nodes' O(h) sliding), (b) the distance to the limit from the meshes
    without the coarsest (four or more meshes), (c) the fit's standard error of f_inf.
    Raises MeshConvergenceError for fewer than three meshes, values whose differences
    change sign (no monotone convergence: the mesh changes are within the scatter) or an
    observed order outside [min_order, max_order] (not in the asymptotic range)."""
    ns = np.asarray(ns, dtype=float)
    f = np.asarray(values, dtype=float)
    if ns.size != f.size:
        raise ValueError("ns and values must have the same length")
    idx = np.argsort(ns)
    ns, f = ns[idx], f[idx]
    se = None if stderr is None else np.asarray(stderr, dtype=float)[idx]
    if ns.size < 3 or len(set(ns.tolist())) != ns.size:
        raise MeshConvergenceError(f"the mesh limit needs at least three different meshes, "
                                   f"got n = {ns.astype(int).tolist()}")
    if not (np.all(np.isfinite(f)) and np.all(ns >= 2)):
        raise MeshConvergenceError(f"non-finite values or meshes below 2: {f.tolist()}")
    h = 1.0 / (ns - 1.0)
    d = np.diff(f)
    if np.any(d == 0) or not (np.all(d > 0) or np.all(d < 0)):
        raise MeshConvergenceError(
            f"the values do not converge monotonically under refinement (differences "
            f"{', '.join(f'{x:.3g}' for x in d)} at n = {ns.astype(int).tolist()}): no "
            f"extrapolation")
    if se is not None and np.all(se > 0):
        w = 1.0 / se
    else:
        w = np.ones_like(f) / max(float(np.ptp(f)), 1e-300)
    p = _best_order(h, f, w, 0.5 * min_order, 2.0 * max_order)
    if not min_order <= p <= max_order:
        raise MeshConvergenceError(f"observed order {p:.3g} outside [{min_order}, "
                                   f"{max_order}]: not in the asymptotic range")
    lim, C, chi2, se_lim = _fit_limit(h, f, w, p)
    others = {"formal_order": _fit_limit(h, f, w, formal_order)[0]}
    if ns.size >= 4:
        others["without_coarsest"] = _fit_limit(h[1:], f[1:], w[1:], p)[0]
    spread = max(abs(v - lim) for v in others.values())
    stat = se_lim if se is not None else 0.0
    return {"limit": float(lim), "uncertainty": float(max(spread, stat)), "order": float(p),
            "spread": float(spread), "stat": float(stat), "C": float(C),
            "others": {k: float(v) for k, v in others.items()},
            "n": ns.astype(int).tolist(), "values": f.tolist()}


# -- the coarse fold of a continuation, and the fold by simulation (an independent check)

def fold_from_branch(ps: np.ndarray, amps: np.ndarray, kind: str) -> float | None:
    """The coarse fold of a continuation: the fold fit (``fold_fit``, the least-squares
    parabola p(A)) through the five points around the extreme point, its
    vertex if it lies within them, else the extreme point; None if the extreme is an end
    of the branch (no fold passed).  It centres the window of the fold fit at fixed
    amplitudes (``locate_fold``), whose vertex is the reported fold."""
    i = int(np.argmin(ps) if kind == "min" else np.argmax(ps))
    if i == 0 or i == len(ps) - 1:
        return None
    lo, hi = max(0, i - 2), min(len(ps), i + 3)
    try:
        f = fold_fit(amps[lo:hi], ps[lo:hi], kind)
    except ParameterError:
        return float(ps[i])
    return f["value"] if f["inside"] else float(ps[i])


def fold_by_bisection(base: TowedWheelParams, *, n: int = 100, v_lo: float = 0.30,
                      v_hi: float = 0.42, v_start: float = 0.40, t_hold: float = 300.0,
                      tol: float = 5e-4, t_settle: float = 60.0) -> dict[str, Any]:
    """The fold speed by simulation, independent of the shooting: the settled large orbit
    at v_start is carried to a trial speed and held t_hold s; it survives if the psi
    amplitude of the last 10 s is above half its start value.  Bisection between v_lo
    (collapses) and v_hi (survives) to ``tol``.  Near the fold the orbit lingers for a
    time that grows like (v_fold - v)^(-1/2), so a finite t_hold puts the estimate
    below the fold by an amount that shrinks with t_hold (compare two t_hold)."""
    from . import make_solver
    opts = periodic_options(n)
    s0 = make_solver(base.replace(v=v_start), opts, psidot0=-0.5)
    s0.run(int(round(t_settle / s0.dt)))
    rec = s0.run(int(round(10.0 / s0.dt)))
    a0 = 0.5 * (rec[:, 0].max() - rec[:, 0].min())
    st = s0.get_state()
    trials = []

    def survives(v: float) -> bool:
        s = make_solver(base.replace(v=v_start), opts)
        s.set_state(st)
        s.set_inputs(v=v)
        s.run(int(round((t_hold - 10.0) / s.dt)))
        r = s.run(int(round(10.0 / s.dt)))
        a = 0.5 * (r[:, 0].max() - r[:, 0].min())
        trials.append((v, a))
        return bool(a > 0.5 * a0)

    lo, hi = v_lo, v_hi
    if survives(lo) or not survives(hi):
        raise ParameterError(f"the fold is not bracketed by [{v_lo}, {v_hi}] m/s "
                             f"(trials {trials})")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if survives(mid):
            hi = mid
        else:
            lo = mid
    return {"fold_v": 0.5 * (lo + hi), "bracket": [lo, hi], "n": n, "t_hold": t_hold,
            "start_amplitude_rad": a0, "trials": trials}
