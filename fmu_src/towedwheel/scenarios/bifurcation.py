"""The bifurcation diagram of Fig. 8c by continuation of periodic orbits (issue 12).

References: the paper's Fig. 8c (rig of Table 2, l = 0.3 m: supercritical Hopf point at
~0.75 m/s, subcritical at ~0.44 m/s, stable micro-shimmy coexisting with stable rolling
below the linear island); eq. (14) for the stability of rolling; the method in
``towedwheel.nonlinear.periodic`` (shooting on the section psidot = 0, pseudo-arclength
continuation) and docs/bifurcation.md.

``compute_branch`` starts on the stable small orbit near the supercritical Hopf point
(found by simulation at ``p_from``, refined by Newton), follows the branch toward
``p_to`` through the fold and back along the unstable branch until the orbit shrinks to
the subcritical Hopf point, and follows the start orbit the other way to the
supercritical Hopf point.  ``hopf_v`` lists the Hopf points of rolling from (14) in the
range (the linear island's edges), those of the model with sliding (zeros of the growth
rate of a tiny disturbance; O(h) from (14)'s) and the two ends of the branch with their
criticality; ``fold_v`` is the fold located at fixed amplitudes around the branch's
turning point (``nonlinear.fold.locate_fold``: the vertex of the least-squares fit
v(psi_0) over amplitudes solved with the same steps per period), or, where that fit
fails, the coarse fold of the continuation's own points (``nonlinear.fold.fold_from_branch``).

No physics here beyond that bookkeeping; the figure is drawn by ``draw_fig8c``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .analysis import SETTLED_CHANGE, unsettled_speeds, write_json_and_csv
from ..nonlinear.fold import fold_by_bisection, fold_from_branch
from ..nonlinear.options import PERIODIC_N, periodic_options
from ..params import ParameterError, TowedWheelParams, to_dimensionless
from .spec import RunContext, check_points
from ..fields import Range, check_integer, param, validate

from ..nonlinear.fold import FoldOptions
from ..sweep import SweepOptions

__all__ = ["RigBifurcationSettings", "compute_branch", "write_branch", "draw_fig8c", "rolling_stability",
           "hopf_with_sliding", "tiny_growth_rate",
           "true_sweeps", "compare", "criticality"]


@dataclass(frozen=True)
class RigBifurcationSettings:
    """rig_bifurcation: Fig. 8c by continuation of periodic orbits, with true sweeps."""

    l: float = param("m", "caster length", Range(0.01, 10.0), 0.3)
    v_from: float = param("m/s", "start of the continuation (a stable small orbit near the "
                          "supercritical Hopf point)", Range(0.001, 100.0), 0.70)
    v_to: float = param("m/s", "end of the continuation range (below the fold)",
                        Range(0.001, 100.0), 0.30)
    n: float = param("1", "mesh points of the continuation and the sweeps", Range(10, 2000),
                     PERIODIC_N)
    max_points: float = param("1", "largest number of continuation points", Range(3, 10000), 80)
    sweep_v_min: float = param("m/s", "lowest speed of the sweeps", Range(0.001, 100.0), 0.30)
    sweep_v_max: float = param("m/s", "highest speed of the sweeps", Range(0.001, 100.0), 0.80)
    sweep_n_speeds: float = param("1", "speeds of each sweep (0: no sweeps)", Range(0, 1000), 26)
    t_per_speed: float = param("s", "simulated time at each speed of a sweep", Range(1.0, 1e5),
                               120.0)
    h: float = param("s", "communication step of the sweeps", Range(1e-4, 1.0), 1e-2)
    window: float = param("s", "final window of each speed (amplitude, slip power)",
                          Range(0.1, 1e5), 20.0)
    kick_w: float = param("m/s", "up-sweep: lateral hitch velocity over the first "
                          "communication step of every speed", Range(0.0, 1.0), 1e-3)
    amp_threshold: float = param("rad", "amplitude above which a sweep speed counts as "
                                 "oscillating", Range(0.0, 1.0), 1e-3)

    def __post_init__(self) -> None:
        validate(self)
        check_points(self, "t_per_speed")
        check_integer(self, "n")
        check_integer(self, "max_points")
        check_integer(self, "sweep_n_speeds")
        if self.window > self.t_per_speed:
            raise ParameterError(f"setting 'window' = {self.window:g} is out of range: "
                                 f"window must be in (0, t_per_speed] = (0, "
                                 f"{self.t_per_speed:g}]")
        if not self.sweep_v_max > self.sweep_v_min:
            raise ParameterError(
                f"setting 'sweep_v_max' = {self.sweep_v_max:g} is out of range: it must be "
                f"in (sweep_v_min, 100] = ({self.sweep_v_min:g}, 100]")
        if self.v_from == self.v_to:
            raise ParameterError(f"setting 'v_to' = {self.v_to:g} must differ from v_from")


def rolling_stability(base: TowedWheelParams, parameter: str,
                      values: Any) -> dict[str, Any]:
    """Rightmost root of (14) and the number of unstable roots along the parameter."""
    from ..linear.roots import rightmost
    values = np.asarray(values, dtype=float)
    re, nu = [], []
    for p in values:
        pt = base.replace(**{parameter: float(p)})
        r = rightmost(to_dimensionless(pt))
        re.append(r.rightmost.real * pt.v / (2.0 * pt.a))
        nu.append(r.n_unstable)
    return {"values": values, "re_per_s": np.array(re), "n_unstable": np.array(nu)}


def linear_hopf_points(base: TowedWheelParams, parameter: str, lo: float, hi: float,
                       n_grid: int=161) -> list[float]:
    """Parameter values in [lo, hi] where the number of unstable roots of (14) changes
    (bisection on the real part of the rightmost root, to 1e-6 of the range)."""
    from ..linear.roots import rightmost
    grid = np.linspace(lo, hi, n_grid)
    st = rolling_stability(base, parameter, grid)
    out = []

    def re_at(p: float) -> float:
        pt = base.replace(**{parameter: float(p)})
        return rightmost(to_dimensionless(pt)).rightmost.real

    for k in range(len(grid) - 1):
        if (st["n_unstable"][k] > 0) != (st["n_unstable"][k + 1] > 0):
            a, b = grid[k], grid[k + 1]
            fa = re_at(a)
            for _ in range(40):
                c = 0.5 * (a + b)
                fc = re_at(c)
                if (fc > 0) == (fa > 0):
                    a, fa = c, fc
                else:
                    b = c
                if b - a < 1e-6 * (hi - lo):
                    break
            out.append(0.5 * (a + b))
    return out


def tiny_growth_rate(base: TowedWheelParams, v: float, n: int, t_end: float = 30.0,
                     parameter: str = "v") -> float:
    """Growth rate (1/s) of a tiny disturbance (psidot0 = 1e-6 rad/s) with sliding on:
    the envelope of psi fitted on [5 s, t_end] (simulate.fit_envelope)."""
    from ..nonlinear import make_solver
    from ..nonlinear.simulate import fit_envelope
    s = make_solver(base.replace(**{parameter: float(v)}), periodic_options(n),
                    psidot0=1e-6)
    rec = s.run(int(round(t_end / s.dt)))
    t = (np.arange(rec.shape[0]) + 1) * s.dt
    g = fit_envelope(t, rec[:, 0], 5.0, t_end)[0]
    if g is None:
        raise ParameterError(f"no oscillation of a tiny disturbance at {parameter} = {v}")
    return float(g)


def hopf_with_sliding(base: TowedWheelParams, parameter: str, lo: float, hi: float, n: int,
                      n_grid: int = 13, xtol: float = 2e-4) -> list[float]:
    """The Hopf points of rolling in the model with sliding: zeros of the growth rate of
    a tiny disturbance (Brent's method between grid points of opposite sign).  They
    differ from (14)'s by O(h): the edge nodes always slide (p_cr = 0 there), see
    docs/bifurcation.md section 6."""
    from scipy.optimize import brentq
    grid = np.linspace(lo, hi, n_grid)
    g = [tiny_growth_rate(base, v, n, parameter=parameter) for v in grid]
    out = []
    for k in range(n_grid - 1):
        if (g[k] > 0) != (g[k + 1] > 0):
            out.append(float(brentq(lambda v: tiny_growth_rate(base, v, n, parameter=parameter),
                                    grid[k], grid[k + 1], xtol=xtol)))
    return out


def criticality(end: dict[str, Any], rolling_unstable: bool) -> str:
    """A branch end near a Hopf point: a stable orbit where rolling is unstable is born
    in a supercritical bifurcation, an unstable orbit where rolling is stable in a
    subcritical one."""
    if end["stable"] and rolling_unstable:
        return "supercritical"
    if not end["stable"] and not rolling_unstable:
        return "subcritical"
    return "undetermined"


def _refine_fold_and_end(main, parameter, opts, kind, passed, to_end, fold_options):
    """The fold fit around the turning point of the continuation ``main`` (if it passed
    one) and the far side continued to vanishing amplitude (``nonlinear.fold``)."""
    from ..nonlinear.fold import branch_to_end, locate_fold
    from ..nonlinear.periodic import ShootingError, ShootingProblem

    def zp(c):
        return np.concatenate([[c.orbit.psi0], c.orbit.q0, [c.orbit.period_s]]), c.p

    ps = [c.p for c in main]
    fold_info = end = None
    if passed:
        i = int(np.argmin(ps) if kind == "min" else np.argmax(ps))
        prob = ShootingProblem(main[i].orbit.params, opts, parameter)
        try:
            fold_info = locate_fold(prob, [zp(c) for c in main[max(i - 1, 0):i + 2]],
                                    options=fold_options, kind=kind)
        except (ShootingError, ParameterError) as exc:
            fold_info = {"error": f"fold fit failed: {exc}"}
    if to_end and passed and (ps[-1] - min(ps) if kind == "min" else max(ps) - ps[-1]) > 0:
        # the last point lies past the fold, on the unstable side
        prob = ShootingProblem(main[-1].orbit.params, opts, parameter)
        end = branch_to_end(prob, *zp(main[-1]), options=fold_options)
    return fold_info, end


def _fold_from_below(base, opts, main, v_min, progress=None) -> list[Any]:
    """Where the continuation from above stopped short of the fold (its steps halved to
    the minimum where the return map is rough, Newton stalling at ~1e-3: measured at
    l = 0.25 m near the amplitude's maximum of 0.020 rad), the fold approached from below:
    its bracket by simulation (``fold_by_bisection``, from the lowest orbit reached), the
    stable orbit just above it by simulation and Newton, and a short continuation from
    there through the fold (arclength scaled to that orbit's amplitude).  Returns the
    continuation points (none if any step fails)."""
    from ..nonlinear.periodic import ShootingError, continue_branch, find_orbit
    v_start = min(c.p for c in main)
    try:
        br = fold_by_bisection(base, n=opts.n, v_lo=max(0.5 * v_start, 1e-3), v_hi=v_start,
                               v_start=v_start, t_hold=200.0, tol=1e-3, t_settle=150.0)
    except ParameterError:
        return []
    for dv in (0.004, 0.01):
        try:
            o = find_orbit(base.replace(v=br["bracket"][1] + dv), opts, psidot0=-0.5,
                           t_settle=100.0)
        except ShootingError:
            continue
        if o.stable:
            pts = continue_branch(o, direction=-1.0, ds=0.1, ds_max=0.4, max_points=14,
                                  p_min=v_min, amp_scale=min(5e-3, o.amplitude_rad / 3),
                                  options=opts, callback=progress)
            return pts
    return []


def compute_branch(base: TowedWheelParams, *, parameter: str = "v", p_from: float = 0.70,
                   p_to: float = 0.30, n: int = 100, ds: float = 0.1, ds_max: float = 0.4,
                   max_points: int = 80, stop_amplitude: float = 5e-4,
                   t_settle: float = 100.0, psidot0: float = -0.5, progress: Callable[..., Any] | None = None,
                   fold_options: FoldOptions | None = None, to_end: bool = True) -> dict[str, Any]:
    """The branch of periodic orbits (module docstring).  Returns the content of
    branch.json: parameter, hopf_v, fold_v (the fold fit of ``nonlinear.fold`` at fixed
    amplitudes around the turning point; ``fold``: its details), points (each a
    PeriodicOrbit.as_dict() with the continuation parameter's value under its name),
    ``branch_end`` (with ``to_end``: the far side continued at fixed amplitudes down to
    vanishing amplitude, ``nonlinear.fold.branch_to_end``) and run statistics."""
    import time

    from ..nonlinear.periodic import ShootingError, continue_branch, find_orbit
    if parameter not in base.__dataclass_fields__:
        raise ParameterError(f"--parameter {parameter!r} is not a parameter of the towed "
                             f"wheel: one of {', '.join(base.__dataclass_fields__)}")
    if not (math.isfinite(p_from) and math.isfinite(p_to) and p_from != p_to):
        raise ParameterError(f"the continuation range from {p_from} to {p_to} must be two "
                             f"different finite numbers")
    for flag, x in (("--from", p_from), ("--to", p_to)):   # both ends in the range
        try:
            base.replace(**{parameter: float(x)})
        except ParameterError as exc:
            raise ParameterError(f"{flag} = {x:g}: {exc}") from None
    t0 = time.perf_counter()
    opts = periodic_options(n)
    start_p = base.replace(**{parameter: float(p_from)})
    try:
        start = find_orbit(start_p, opts, psidot0=psidot0, t_settle=t_settle)
    except ShootingError as exc:
        # the start's own message names the speed only ("at 0.145 m/s" for --parameter F_z)
        raise ShootingError(f"no orbit to start the continuation from at {parameter} = "
                            f"{p_from:g} (--from): {exc}") from None
    if not start.stable:
        raise ParameterError(f"the orbit found by simulation at {parameter} = {p_from} is "
                             f"not stable: start the continuation on the stable branch")
    lo, hi = min(p_from, p_to), max(p_from, p_to)
    margin = 0.25 * (hi - lo)
    direction = 1.0 if p_to > p_from else -1.0
    common: dict[str, Any] = dict(parameter=parameter, ds=ds, ds_max=ds_max,
                                  stop_amplitude=stop_amplitude, options=opts,
                                  callback=progress)
    # toward the Hopf point the start is near (amplitude falls), then the main branch
    back = continue_branch(start, direction=-direction, p_min=lo - margin, p_max=hi + margin,
                           max_points=max_points // 4, **common)
    # the main branch stops at stop_amplitude on its way back to the far Hopf point; a
    # start smaller than that (a narrow island: 3.5e-5 rad at l = 0.2 m, where the branch
    # stopped after two steps) sets the threshold to half the start's amplitude
    main = continue_branch(start, direction=direction, p_min=lo, p_max=hi + margin,
                           max_points=max_points,
                           **{**common, "stop_amplitude": min(stop_amplitude,
                                                              0.5 * start.amplitude_rad)})
    kind = "min" if direction < 0 else "max"
    if (parameter == "v" and kind == "min" and fold_from_branch(
            np.array([c.p for c in main]), np.array([c.orbit.amplitude_rad for c in main]),
            kind) is None):
        main = main + _fold_from_below(base, opts, main, lo, progress)
    pts = [c for c in back[:0:-1]] + main      # ordered from the start-side Hopf point
    rows = []
    for c in pts:
        d = c.orbit.as_dict()
        d[parameter] = float(c.p)
        rows.append(d)
    ps = np.array([r[parameter] for r in rows])
    amps = np.array([r["amplitude_rad"] for r in rows])
    k_end = len(back) - 1           # index of the start in rows
    fold = fold_from_branch(ps[k_end:], amps[k_end:], kind)
    fold_info, end = _refine_fold_and_end(main, parameter, opts, kind, fold is not None,
                                          to_end, fold_options)
    if fold_info and "fold_v" in fold_info:
        fold = fold_info["fold_v"]
    # (14) does not contain F_z, mu_s, mu_d (friction), m, l_c (hitch inertia): along
    # those the linear stability does not change, so it has no Hopf point there
    linear = linear_hopf_points(base, parameter, lo - margin, hi + margin) if parameter in (
        "v", "l", "sigma", "a", "J_A", "k", "b", "b_t") else []
    sliding = hopf_with_sliding(base, parameter, lo - margin, hi + margin, n)
    if end is not None and sliding:
        e = end["end"]
        h = min(sliding, key=lambda x: abs(x - e[parameter]))
        end["hopf_with_sliding"] = h
        end["distance_to_hopf"] = abs(e[parameter] - h)
    ends = {}
    a_max = float(amps.max())
    for name, r in (("start_side", rows[0]), ("far_side", rows[-1])):
        g = tiny_growth_rate(base, r[parameter], n, parameter=parameter)
        # an end counts as near a Hopf point if the orbit has shrunk below 10 % of the
        # branch's largest amplitude; otherwise it is where the range or the budget ended
        near = r["amplitude_rad"] < 0.1 * a_max
        ends[name] = {parameter: r[parameter], "amplitude_rad": r["amplitude_rad"],
                      "stable": r["stable"], "rolling_growth_rate_per_s": g,
                      "criticality": criticality(r, g > 0) if near else
                      "not near a Hopf point (end of the range or of max_points)"}
    stab = [r["stable"] for r in rows]
    return {"parameter": parameter, "n": n, "sliding_rule": opts.sliding_rule,
            "p_from": p_from, "p_to": p_to,
            "params": {k: float(getattr(base, k)) for k in base.__dataclass_fields__
                       if k != parameter},
            "hopf_v": {"linear_eq14": linear, "with_sliding": sliding, "branch_ends": ends},
            "fold_v": fold, "fold": fold_info, "branch_end": end,
            "stability_changes": [float(0.5 * (ps[i] + ps[i + 1])) for i in range(len(ps) - 1)
                                  if stab[i] != stab[i + 1]],
            "points": rows, "wall_s": time.perf_counter() - t0}


def write_branch(out: Path, branch: dict[str, Any],
                 sweeps: dict[str, Any] | None = None) -> dict[str, Any]:
    """branch.json, branch.csv and fig8c.png in ``out``; returns the summary."""
    out = Path(out)
    par = branch["parameter"]
    write_json_and_csv(out, "branch", branch,
                       [par, "amplitude_rad", "period_s", "mean_slip_power_w", "stable",
                        "max_multiplier_abs"],
                       ([r[par], r["amplitude_rad"], r["period_s"], r["mean_slip_power_w"],
                         int(r["stable"]), r["max_multiplier_abs"]] for r in branch["points"]))
    draw_fig8c(out / "fig8c.png", branch, sweeps)
    end = branch.get("branch_end")
    return {"hopf_v": branch["hopf_v"], "fold_v": branch["fold_v"],
            "branch_end": None if end is None else dict(
                end["end"], reason=end["reason"],
                distance_to_hopf=end.get("distance_to_hopf")),
            "stability_changes": branch["stability_changes"],
            "points": len(branch["points"]), "wall_s": branch["wall_s"]}


def _runs(x, flag):
    """Index runs of equal flag values (with the neighbour, so that lines join)."""
    out, i = [], 0
    while i < len(x):
        j = i
        while j + 1 < len(x) and flag[j + 1] == flag[i]:
            j += 1
        out.append((max(i - 1, 0) if i > 0 else i, j + 1, flag[i]))
        i = j + 1
    return out


def draw_fig8c(path: Path, branch: dict[str, Any],
               sweeps: dict[str, Any] | None = None) -> None:
    """Fig. 8c: amplitude (top) and mean slip power (bottom) of the orbits against the
    parameter; stable solid, unstable dashed; rolling (amplitude 0) solid where (14) has
    no unstable root, dashed where it has; the linear island shaded; sweep results as
    markers."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plotting.labels import axis_label, set_label, unit_of
    par = branch["parameter"]
    unit = unit_of(par)                 # "[SI]" stood on the axis of any other than v, l
    pts = branch["points"]
    p = np.array([r[par] for r in pts])
    A = np.array([r["amplitude_rad"] for r in pts])
    Ps = np.array([r["mean_slip_power_w"] for r in pts])
    st = [r["stable"] for r in pts]
    base = TowedWheelParams(**{k: v for k, v in branch["params"].items()},
                            **{par: float(p[0])})
    # the rolling line and the island's shading reach the Hopf points and the sweeps drawn
    # (the shading once stopped at the grid's end, short of the island's edge at 0.756 m/s)
    hv = branch.get("hopf_v") or {}
    edges = [*(hv.get("linear_eq14") or []), *(hv.get("with_sliding") or []),
             *(r["v"] for key in ("down", "up") for r in (sweeps or {}).get(key) or []
               if par == "v")]
    lo = min(p.min(), branch["p_from"], branch["p_to"], *edges)
    hi = max(p.max(), branch["p_from"], branch["p_to"], *edges)
    grid = np.linspace(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo), 121)
    roll = rolling_stability(base, par, grid)
    # wide: the legend outside the axes took half of 8 in, the axes were squeezed
    fig, ax = plt.subplots(2, 1, figsize=(11.5, 7.5), sharex=True)
    lab_done = set()
    for a, y, ylab in ((ax[0], A, "amplitude of psi [rad]"),
                       (ax[1], Ps, "mean micro-slip power [W]")):
        for i, j, s in _runs(p, st):
            lab = "periodic orbit, stable" if s else "periodic orbit, unstable"
            a.plot(p[i:j], y[i:j], "-" if s else "--", color="tab:blue" if s else "tab:red",
                   lw=1.8, label=lab if (a, lab) not in lab_done else None)
            lab_done.add((a, lab))
        un = roll["n_unstable"] > 0
        for i, j, s in _runs(grid, list(un)):
            lab = "rolling, unstable by (14)" if s else "rolling, stable by (14)"
            a.plot(grid[i:j], np.zeros(j - i), "--" if s else "-", color="k", lw=1.2,
                   label=lab if (a, lab) not in lab_done else None)
            lab_done.add((a, lab))
        if un.any():
            a.axvspan(grid[un].min(), grid[un].max(), color="tab:red", alpha=0.07,
                      label="linear island (14)")
        a.set_ylabel(ylab)
        a.grid(alpha=0.3)
    end = branch.get("branch_end")
    if end:
        ep = [pts[-1]] + end["points"][1:]
        for a, key in ((ax[0], "amplitude_rad"), (ax[1], "mean_slip_power_w")):
            a.plot([r[par] for r in ep], [r[key] for r in ep], ":", marker=".", ms=4,
                   color="tab:red", label="unstable branch to its end (fixed-amplitude "
                   "steps; stability not computed)" if a is ax[0] else None)
    if sweeps:
        for key, mk, lab in (("down", "v", "down-sweep (FMU state carried)"),
                             ("up", "^", "up-sweep (FMU state carried)")):
            rows = sweeps.get(key) or []
            lab = f"{lab}, {sweeps.get('t_per_speed', 0):g} s per speed" if sweeps.get(
                "t_per_speed") else lab
            if rows:
                vs = [r["v"] for r in rows]
                ax[0].plot(vs, [r["amplitude_rad"] for r in rows], mk, ms=6, mfc="none",
                           color="tab:green" if key == "down" else "tab:purple", label=lab)
                ax[1].plot(vs, [r["mean_slip_power_w"] for r in rows], mk, ms=6,
                           mfc="none", color="tab:green" if key == "down" else "tab:purple")
    hs = (branch.get("hopf_v") or {}).get("with_sliding") or []
    if hs:
        for a in ax:
            a.plot(hs, np.zeros(len(hs)), "kx", ms=9, mew=1.5,
                   label="Hopf point with sliding (tiny-disturbance rate 0)"
                   if a is ax[0] else None)
    fold = branch.get("fold_v")
    if fold is not None:
        for a in ax:
            a.axvline(fold, color="0.4", lw=0.8, ls=":")
        ax[0].annotate(f"fold {fold:.3g}" + ("" if unit == "1" else f" {unit}"),
                       (fold, A.max() * 0.5), fontsize=8,
                       xytext=(4, 0), textcoords="offset points")
    # outside the axes: inside, it would cover the branch somewhere
    ax[0].legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax[1].set_xlabel(axis_label(par))
    pp = branch["params"]
    fixed = ", ".join(f"{k} = {pp[k]:g} {u}" for k, u in (("l", "m"), ("v", "m/s"))
                      if k in pp)
    # the set by its name in the paper, else its values (it said "rig of Table 2" for
    # every --params)
    which = set_label(pp, ignore=("v", "l"))
    if which is None:
        which = ", ".join(f"{k} = {pp[k]:g}" + ("" if unit_of(k) == "1" else f" {unit_of(k)}")
                          for k in ("a", "sigma", "k", "b", "J_A", "b_t", "F_z", "mu_s",
                                    "mu_d") if k in pp) + "\n"
    else:
        which += ", "
    ax[0].set_title(f"Fig. 8c by continuation of periodic orbits (shooting, n = {branch['n']})"
                    f"\n{which}{fixed}, sliding on "
                    f"({branch.get('sliding_rule', 'paper')} rule)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")   # the legend outside the axes
    plt.close(fig)


def true_sweeps(base: TowedWheelParams, vs: Any, *, fmu: str | Path | None = None,
                t_per_speed: float = 120.0,
                h: float = 0.01, window: float = 20.0, kick_w: float = 1e-3,
                n: int = 100, sweep: SweepOptions | None = None, cache: Path | None = None) -> dict[str, Any]:
    """The two state-carrying FMU sweeps of issue 12: down from the stable orbit at the
    top of the linear island (large disturbance at the highest speed inside it), up from
    stable rolling at the lowest speed (tiny disturbance, a tiny hitch kick ``kick_w`` at
    every speed).  Returns {"down": [...], "up": [...], "island": (lo, hi)}."""
    from fmpy.model_description import read_model_description

    from ..linear.sweeps import rightmost_along_v
    from ..sweep import run_tasks, task_key
    from ..fmu_build import ensure_fmu
    from ..importer import unzipped
    from .rig_sweep import linear_island, sequential_sweep
    vs = np.asarray(vs, dtype=float)
    lin = rightmost_along_v(base, np.linspace(vs.min(), vs.max(), 200))
    isl = linear_island(lin)
    inside = vs[(vs >= isl[0]) & (vs <= isl[1])] if isl else vs
    v_top = float(inside.max()) if inside.size else float(vs.max())
    fdir = unzipped(ensure_fmu(fmu))
    guid = read_model_description(fdir).guid
    params = {k: getattr(base, k) for k in base.__dataclass_fields__ if k != "v"}
    common = dict(fmu_dir=fdir, params=params, t_end=t_per_speed, h=h, window=window,
                  n=n)
    tasks = []
    for tag, order, pd, kick in (("down", vs[vs <= v_top][::-1], -0.5, 0.0),
                                 ("up", vs, -1e-4, kick_w)):
        kw = dict(common, vs=[float(v) for v in order], psidot0=pd, kick_w=float(kick))
        key = task_key(f"bif-sweep-{tag}", fmu_guid=guid,
                       **{k: kw[k] for k in kw if k != "fmu_dir"})
        if cache is not None:
            kw["cache_dir"] = str(Path(cache) / key)
        tasks.append((key, sequential_sweep, kw))
    res = run_tasks(tasks, cache_dir=cache, options=sweep, desc="rig bifurcation sweeps")
    out = {"island": isl, "down_start_m_s": v_top, "t_per_speed": t_per_speed}
    for key, r in res.items():
        out["down" if key.startswith("bif-sweep-down") else "up"] = r
    return out


def compare(branch: dict[str, Any], sw: dict[str, Any],
            amp_threshold: float) -> dict[str, Any]:
    """What the sweeps say against the branch: where the down-sweep leaves the orbit
    (should be just below the fold: the last speed on the orbit at or above it) and
    where the up-sweep leaves rolling (the first speed inside the island)."""
    down = sorted(sw.get("down") or [], key=lambda r: r["v"])
    up = sorted(sw.get("up") or [], key=lambda r: r["v"])
    d_on = [r["v"] for r in down if r["amplitude_rad"] > amp_threshold]
    u_on = [r["v"] for r in up if r["amplitude_rad"] > amp_threshold]
    up_roll = {r["v"] for r in up if r["amplitude_rad"] <= amp_threshold}
    both = sorted(v for v in d_on if v in up_roll)
    unsettled = unsettled_speeds(down + up, amp_threshold)
    out = {"down_sweep_lowest_orbit_m_s": min(d_on) if d_on else None,
           "up_sweep_first_orbit_m_s": min(u_on) if u_on else None,
           "hysteresis": bool(both),
           "coexistence_range_m_s": [both[0], both[-1]] if both else None,
           "fold_v": branch.get("fold_v"),
           "linear_island_m_s": list(sw["island"]) if sw.get("island") else None,
           # the speeds whose verdict a longer run could turn (analysis.unsettled_speeds)
           "unsettled_m_s": unsettled}
    if unsettled:
        out["unsettled_note"] = (
            f"at {len(unsettled)} speed(s) a sweep's amplitude still changes by more than "
            f"{SETTLED_CHANGE:.0%} between the halves of its window: the speeds above "
            f"that rest on them may move with a longer time per speed")
    return out


def run(p: TowedWheelParams, s: Any, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    """Scenario rig_bifurcation: the continuation, the true sweeps, Fig. 8c."""
    base = p.replace(l=s.l)
    branch = compute_branch(base, p_from=s.v_from, p_to=s.v_to, n=s.n,
                            max_points=s.max_points)
    sw = None
    if s.sweep_n_speeds > 0:
        vs = np.linspace(s.sweep_v_min, s.sweep_v_max, s.sweep_n_speeds)
        sw = true_sweeps(base, vs, fmu=ctx.fmu, t_per_speed=s.t_per_speed, h=s.h,
                         window=s.window, kick_w=s.kick_w, n=s.n, sweep=ctx.sweep,
                         cache=Path(out) / "cache")
    summary = write_branch(out, branch, sw)
    if sw is not None:
        summary["sweeps"] = compare(branch, sw, s.amp_threshold)
        (Path(out) / "sweeps.json").write_text(json.dumps(sw, indent=1, default=float))
    return summary
