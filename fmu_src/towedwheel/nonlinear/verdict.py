"""The error estimate's verdict against converged references (issue 25, item 4).

A run at the library's defaults (the mesh-and-step rule, the error estimator beside it)
is *accurate* when every quantity the estimate covers is within the accuracy asked for
of its converged value: the largest |psi| and the rms of psi over the run, the largest
|F_y| and its rms, the mean slip power over the run (against at least 5 % of the mean
dissipated power, as the estimator; twcore.c ``tw_error_estimate``).  The converged value
is the Richardson limit of three runs refined by 2 in the mesh and the step together
(n - 1 and 1/dt doubled), from the default run's n and dt, with the observed order
(clamped to [0.5, 3]; where the differences change sign, the finest run, with the last
difference as its uncertainty).  ``check_set`` classifies one run (with ``mesh_check``, also against the same step on a
mesh 4x finer, ``mesh_alone``: a diagonal reference cannot see slip the mesh does not
resolve); ``random_set`` draws
the realistic sets of the issue.  Used by ``benchmarks/study_verdict.py`` and
``tests/test_error_estimate.py``.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..params import (ParameterError, TowedWheelParams, natural_frequency, stiffness_integral,
                      to_dimensionless)
from .options import SolverOptions
from .simulate import SimulationResult, estimate_or_residual_warns, simulate

__all__ = ["CATEGORIES", "QUANTITIES", "SPEED_PROFILES", "quantities", "converged",
           "mesh_alone", "check_set", "random_set", "speed_profile", "profile_v_min"]

CATEGORIES = ("accurate, silent", "inaccurate, warned", "accurate, warned (false alarm)",
              "inaccurate, silent (miss)", "refused")
QUANTITIES = ("psi_max", "psi_rms", "F_max", "F_rms", "P_slip")


def quantities(r: SimulationResult) -> dict[str, float]:
    """The estimate's quantities of a run (right-point sums over the recorded steps, as
    the core's statistics)."""
    t = r.time
    dt = np.diff(t)
    psi, F = r.outputs["psi"], r.outputs["F_y"]
    T = float(t[-1] - t[0])
    return {"psi_max": float(np.abs(psi).max()),
            "psi_rms": float(math.sqrt(np.sum(dt * psi[1:] ** 2) / T)),
            "F_max": float(np.abs(F).max()),
            "F_rms": float(math.sqrt(np.sum(dt * F[1:] ** 2) / T)),
            "P_slip": float(r.energy["W_slip"] / T),
            "P_diss": float((r.energy["W_slip"] + r.energy["W_visc"]) / T)}


def converges_monotonically(d1: float, d2: float) -> bool:
    """Do two successive differences of levels refined by 2 (d1 the coarser) shrink with
    one sign?  Only such levels are extrapolated (``richardson_limit``)."""
    return d1 != 0.0 and d2 != 0.0 and d1 * d2 > 0.0 and abs(d2) < abs(d1)


def richardson_limit(q1: float, q2: float, q3: float) -> float:
    """The limit of three levels refined by 2 (q3 the finest), with the observed order
    log2(d1/d2) clamped to [0.5, 3].  Only a sequence that converges monotonically is
    extrapolated: where the differences change sign or do not shrink (|d2| >= |d1|:
    the coarse levels are outside the asymptotic range, and an order clamped at 0.5
    would extrapolate 2.4 d2 beyond the finest level, the farther the less the sequence
    converges), the limit is the finest level itself (its uncertainty, ``converged``,
    the last difference)."""
    d1, d2 = q2 - q1, q3 - q2
    if not converges_monotonically(d1, d2):
        return q3
    p = min(max(math.log2(abs(d1 / d2)), 0.5), 3.0)
    return float(q3 + d2 / (2.0 ** p - 1.0))


def limit_uncertainty(q1: float, q2: float, q3: float) -> float:
    """The uncertainty of ``richardson_limit``: its distance from the finest level, and
    at least the last difference where the sequence does not converge monotonically
    (the differences change sign or do not shrink)."""
    u = abs(richardson_limit(q1, q2, q3) - q3)
    if not converges_monotonically(q2 - q1, q3 - q2):
        u = max(u, abs(q3 - q2))
    return u


def converged(p: TowedWheelParams, init: dict[str, Any], t_end: float, n: int, dt: float,
              sliding: bool = True,
              measure: Callable[[SimulationResult], dict[str, float]] | None = None,
              inputs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Richardson limits of the quantities ``measure(result)`` (default ``quantities``)
    from (n, dt), (2n - 1, dt/2), (4n - 3, dt/4), with the hitch ``inputs`` of
    ``simulate``; the finest run's values under ``"finest"``."""
    measure = measure or quantities
    levels: list[dict[str, float]] = []
    for k in range(3):
        o = SolverOptions(n=(n - 1) * 2 ** k + 1, dt=dt / 2 ** k, error_estimate=False,
                          sliding=sliding)
        levels.append(measure(simulate(p, o, t_end=t_end, inputs=inputs, initial=init)))
    out: dict[str, Any] = {q: richardson_limit(*(lv[q] for lv in levels)) for q in levels[0]}
    out["uncertainty"] = {q: limit_uncertainty(*(lv[q] for lv in levels)) for q in levels[0]}
    out["finest"] = levels[-1]
    if "P_diss" in out:
        out["P_diss"] = levels[-1]["P_diss"]
    return out


def mesh_alone(p: TowedWheelParams, init: dict[str, Any], t_end: float, n: int, dt: float,
               sliding: bool = True,
               inputs: dict[str, Any] | None = None) -> dict[str, float]:
    """The quantities of the run at the step dt on a mesh 4x finer (4n - 3 nodes).  The
    converged reference refines the mesh and the step together; where only the edge
    nodes slide (sliding zones narrower than a cell) the slip booked is their jump loss,
    which every level of that diagonal repeats, so the reference is blind to it
    (docs/nonlinear_model.md, "Slip the mesh does not resolve"; refined in the mesh
    alone, such slip works halve with each doubling of n).  The run's difference to this
    one is its mesh error at its own step, less the finer mesh's own (about a quarter of
    it at first order): a lower bound of the error that the diagonal cannot show."""
    o = SolverOptions(n=(n - 1) * 4 + 1, dt=dt, error_estimate=False, sliding=sliding)
    return quantities(simulate(p, o, t_end=t_end, inputs=inputs, initial=init))


def _rel(a: float, b: float, floor: float) -> float:
    s = max(abs(b), floor)
    return abs(a - b) / s if s > 0 else 0.0


def true_errors(q: dict[str, Any], ref: dict[str, Any], fref: float) -> dict[str, float]:
    """Relative errors of a run's quantities against the converged ones (the floors of
    twcore.c tw_error_estimate)."""
    return {"psi_max": _rel(q["psi_max"], ref["psi_max"], 1e-6),
            "psi_rms": _rel(q["psi_rms"], ref["psi_rms"], 1e-6),
            "F_max": _rel(q["F_max"], ref["F_max"], 1e-6 * fref),
            "F_rms": _rel(q["F_rms"], ref["F_rms"], 1e-6 * fref),
            "P_slip": _rel(q["P_slip"], ref["P_slip"], 0.05 * ref["P_diss"])}


def check_set(p: TowedWheelParams, init: dict[str, Any], t_end: float,
              accuracy: float = 0.02,
              options: SolverOptions | None = None,
              reference_step: float = 1.0, refine: int = 0,
              inputs: dict[str, Any] | None = None,
              mesh_check: bool = False) -> dict[str, Any]:
    """One set: the default run (or ``options``), its estimate, its true error, the
    category (CATEGORIES).  The converged reference's coarsest level has the run's n and
    ``reference_step`` times its dt (0.5: a reference one level further converged, at
    twice the cost; at V >> 1 the default's coarsest level can be outside the asymptotic
    range, docs/testing.md).  ``refine``: the run is ``simulate(refine=...)``'s, judged
    at the n and dt of its last run.  ``inputs``: the hitch motion of ``simulate`` (the
    run and its reference alike; e.g. ``hitch_sway``, ``speed_profile``; where ``v`` is a
    function, the step follows a varying speed and the reference starts from the run's
    smallest step).  ``mesh_check``: the run is also inaccurate where it differs from
    ``mesh_alone`` by more than the accuracy (the row's ``mesh_error``, ``mesh_errors``;
    the category from both)."""
    d = to_dimensionless(p)
    row: dict[str, Any] = {"params": {k: float(v) for k, v in p.__dict__.items()},
                           "V": d.V, "L": d.L, "Sigma": d.Sigma, "init": init,
                           "t_end": t_end}
    o = options or SolverOptions(accuracy=accuracy)
    try:
        r = simulate(p, o, t_end=t_end, inputs=inputs, initial=init, keep_solver=True,
                     refine=refine)
    except ParameterError as e:
        row.update(category="refused", message=str(e), n=0, dt=0.0, estimate=0.0,
                   true_error=0.0, worst="-", realtime_factor=0.0)
        return row
    est = r.summary["error_estimate"]["max"]
    assert r.solver is not None       # keep_solver=True
    n, dt = r.solver.n, r.solver.dt
    if inputs is not None and callable(inputs.get("v")) and len(r.time) > 1:
        # the step followed a varying towing speed: the reference's fixed step starts
        # from the run's smallest, not its last (a braking run ends on its largest step)
        dt = min(dt, float(np.diff(r.time).min()) / max(1, int(o.record_every)))
    ref = converged(p, init, t_end, n, dt * reference_step, sliding=o.sliding,
                    inputs=inputs)
    q = quantities(r)
    errs = true_errors(q, ref, p.mu_s * p.F_z)
    worst = max(errs, key=lambda k: errs[k])
    accurate = errs[worst] <= o.accuracy
    if mesh_check:
        merrs = true_errors(q, mesh_alone(p, init, t_end, n, dt, sliding=o.sliding,
                                          inputs=inputs), p.mu_s * p.F_z)
        mworst = max(merrs, key=lambda k: merrs[k])
        row.update(mesh_errors=merrs, mesh_error=merrs[mworst], mesh_worst=mworst,
                   diagonal_accurate=accurate)
        accurate = accurate and merrs[mworst] <= o.accuracy
    warned = bool(r.summary["accuracy_warning"])
    cat = (CATEGORIES[0] if accurate and not warned else CATEGORIES[1] if warned and not
           accurate else CATEGORIES[2] if warned else CATEGORIES[3])
    row.update(n=n, dt=dt, estimate=-1.0 if est is None else est, true_error=errs[worst],
               errors=errs, worst=worst, category=cat, warned=warned,
               energy_residual=r.summary["energy_residual"],
               realtime_factor=r.summary["realtime_factor"],
               runs=len(r.summary.get("refinements", [None])),
               # the largest |F_y| against the friction limit (beyond 1: the model is
               # outside its range, whatever the verdict; docs/nonlinear_model.md)
               friction_ratio=r.summary["F_y_max_N"] / (p.mu_s * p.F_z),
               friction_exceeded=bool(r.summary["friction_exceeded"]),
               # the hitch below the speed range the mesh was chosen for (its note)
               speed_range=r.summary.get("speed_range_note"),
               # warned by the speed range alone (before probe24a such a run was silent)
               range_only=bool(warned and r.summary.get("speed_range_note")
                               and not r.summary["relaxation_capped"]
                               and not estimate_or_residual_warns(r.summary, p)))
    return row


def hitch_sway(p: TowedWheelParams, amplitude: float) -> dict[str, Any]:
    """The hitch inputs of a lateral sway near resonance: the hitch's lateral velocity
    w(t) = amplitude v sin(0.8 omega_n t) (m/s) and its rate wdot (m/s^2), omega_n of eq.
    (8); the towing speed v of the set."""
    A, w = amplitude * p.v, 0.8 * natural_frequency(p)
    return {"w": lambda t: A * math.sin(w * t), "wdot": lambda t: A * w * math.cos(w * t)}


SPEED_PROFILES = ("accel", "brake", "stopgo")


def speed_profile(p: TowedWheelParams, kind: str, t_end: float) -> dict[str, Any]:
    """The hitch inputs of a towing speed that varies as a towing vehicle makes it: held
    until 0.2 t_end, then a cosine ramp over T = min(3 s, 0.3 t_end) (the speed's rate
    ``vdot`` with it): "accel" from 0.3 v to v, "brake" from v to 0.2 v, "stopgo" from v
    to rest, held min(1 s, 0.1 t_end), and back to v over T; v the set's speed."""
    if kind not in SPEED_PROFILES:
        raise ParameterError(f"speed profile {kind!r} is not one of {SPEED_PROFILES}")
    t1, T, hold = 0.2 * t_end, min(3.0, 0.3 * t_end), min(1.0, 0.1 * t_end)

    def ramp(t: float, start: float) -> tuple[float, float]:
        # the cosine step 0 -> 1 over [start, start + T] and its rate (1/s)
        x = (t - start) / T
        if x <= 0.0 or x >= 1.0:
            return (0.0 if x <= 0.0 else 1.0), 0.0
        return 0.5 * (1.0 - math.cos(math.pi * x)), 0.5 * math.pi / T * math.sin(math.pi * x)
    if kind == "stopgo":
        t2 = t1 + T + hold

        def v(t: float) -> float:
            return p.v * (1.0 - ramp(t, t1)[0] + ramp(t, t2)[0])

        def vdot(t: float) -> float:
            return p.v * (ramp(t, t2)[1] - ramp(t, t1)[1])
        return {"v": v, "vdot": vdot}
    a, b = (0.3 * p.v, p.v) if kind == "accel" else (p.v, 0.2 * p.v)
    return {"v": lambda t: a + (b - a) * ramp(t, t1)[0],
            "vdot": lambda t: (b - a) * ramp(t, t1)[1]}


def profile_v_min(p: TowedWheelParams, kind: str) -> float:
    """The slowest speed of ``speed_profile`` as v_min declares it: 0.3 v, 0.2 v, and for
    a stop a speed at V = 0.5, at most v (any speed at V <= 1 asks the rule for its most
    nodes; 0 would mean the start speed)."""
    return (0.3 * p.v if kind == "accel" else 0.2 * p.v if kind == "brake"
            else min(p.v, 0.5 * 2.0 * p.a * natural_frequency(p)))


def random_set(rng: np.random.Generator) -> tuple[TowedWheelParams, dict[str, float], float]:
    """A realistic set of the issue's ranges (log-uniform where a range spans decades),
    its disturbance (psi(0) = 0.05 rad) and run length (25 natural periods, at most 20
    s).  A draw that the parameters' own checks refuse (J_A, set by the caster frequency,
    below m l_c^2 or above its range) is drawn again: the sample covers the sets the
    library accepts, and a seed whose draws are all valid gives the same sets as
    before."""
    def logu(lo: float, hi: float) -> float:
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    for _ in range(1000):
        a = logu(0.005, 0.15)
        sigma = a * rng.uniform(1.0, 8.0)
        l = logu(0.02, 5.0)
        k = logu(1e4, 1e8)
        F_z = logu(50.0, 3e4)
        f_n = logu(1.0, 30.0)
        v = logu(0.2, 40.0)
        S = stiffness_integral(a, l, sigma)    # eq. (8)
        J_A = 2.0 * k * S / (2.0 * math.pi * f_n) ** 2
        try:
            p = TowedWheelParams(v=v, l=l, sigma=sigma, a=a, J_A=J_A, k=k, b=1.6e-3 * k,
                                 b_t=0.0, F_z=F_z, mu_s=1.0, mu_d=0.7, m=1.0, l_c=0.5 * l)
        except ParameterError:
            continue
        break
    else:   # pragma: no cover (about one draw in five is refused)
        raise RuntimeError("random_set: no valid set in 1000 draws")
    t_end = min(20.0, 25.0 * 2.0 * math.pi / natural_frequency(p))
    return p, {"psi0": 0.05, "psidot0": 0.0}, t_end
