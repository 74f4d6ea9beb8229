"""Where micro-shimmy exists: the fold of periodic orbits in two parameters (issue 22).

References: the paper's Fig. 8a (the rig's linear chart in (v, l): the islands of eq.
(14)), Fig. 8c (at l = 0.3 m: a supercritical Hopf point at the top of the island, a
subcritical one at its bottom, a fold of the branch below the island, so that stable
micro-shimmy coexists with stable rolling between the fold and the island) and the
measurement at l = 0.3 m (tyre temperature and belt current rise over 0.25-0.6 m/s).
Method: docs/bifurcation.md (section 9).

For each value of the second parameter (the caster length l, or any parameter by name)
one independent task (``region_point``, on the Dask cluster of ``sweep.run_tasks``, its
result cached and resumable): the linear island in v from (14); the branch of periodic
orbits in v from the stable orbit near the top of the island (found by simulation)
through the fold and back along the unstable branch to its end
(``bifurcation.compute_branch``); the fold by the one fold fit (``nonlinear.fold``) at
the run's n and at the other meshes, and its mesh limit with an uncertainty
(``nonlinear.fold.extrapolate_in_mesh``).  ``micro_shimmy_v_range`` is [fold, upper end
of the stable branch], the upper end the Hopf point with sliding where the branch is born
supercritically; ``coexistence_v_range`` is [fold, lower Hopf point with sliding].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .analysis import write_json_and_csv
from ..nonlinear.options import PERIODIC_N
from ..params import ParameterError, TowedWheelParams
from .spec import RunContext
from ..fields import Range, check_integer, param, validate
from ..sweep import SweepOptions, run_tasks, task_key

from ..linear.charts import ChartVl

__all__ = ["MicroShimmyRegionSettings", "parse_meshes", "island", "region_point", "check_values",
           "fold_curve", "write_fold_curve", "run"]

MESH_RANGE = Range(10, 2000)


def parse_meshes(text: str, n: int | None = None) -> list[int]:
    """"100,150,200" (or a list) -> [100, 150, 200], with ``n`` added; each in [10, 2000]."""
    items = text.replace(",", " ").split() if isinstance(text, str) else list(text)
    out = set()
    for it in items:
        try:
            k = float(it)
        except (TypeError, ValueError):
            raise ParameterError(f"setting 'meshes' = {text!r} is not valid: meshes must be "
                                 f"integers in {MESH_RANGE}, e.g. '100,150,200'") from None
        if not (k == int(k) and MESH_RANGE.contains(k)):
            raise ParameterError(f"setting 'meshes' = {text!r} is out of range: every mesh "
                                 f"must be an integer in {MESH_RANGE}")
        out.add(int(k))
    if n is not None:
        out.add(int(n))
    return sorted(out)


@dataclass(frozen=True)
class MicroShimmyRegionSettings:
    """micro_shimmy_region: the fold curve of the rig over the caster lengths of Fig. 8a."""

    l_from: float = param("m", "smallest caster length", Range(0.01, 10.0), 0.2)
    l_to: float = param("m", "largest caster length", Range(0.01, 10.0), 0.6)
    points: float = param("1", "caster lengths (evenly spaced)", Range(1, 200), 9)
    n: float = param("1", "mesh points of the branch (the run's n)", MESH_RANGE, PERIODIC_N)
    meshes: str = field(default="100,150,200,300", metadata={
        "description": "meshes of the fold's mesh limit (comma separated; n is added)"})
    v_max: float = param("m/s", "highest speed of the island search by (14)",
                         Range(0.01, 100.0), 1.6)
    max_points: float = param("1", "largest number of continuation points per branch",
                              Range(3, 10000), 80)
    chart_grid_v: float = param("1", "root-count grid of the Fig. 8a background along v",
                                Range(4, 1000), 60)
    chart_grid_l: float = param("1", "root-count grid of the Fig. 8a background along l",
                                Range(4, 1000), 50)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("points", "n", "max_points", "chart_grid_v", "chart_grid_l"):
            check_integer(self, name)
        parse_meshes(self.meshes)
        if not self.l_to >= self.l_from:
            raise ParameterError(f"setting 'l_to' = {self.l_to:g} is out of range: it must "
                                 f"be in [l_from, 10] = [{self.l_from:g}, 10]")
        if self.points > 1 and not self.l_to > self.l_from:
            raise ParameterError(f"setting 'l_to' = {self.l_to:g} is out of range: with "
                                 f"points = {self.points} it must be in (l_from, 10] = "
                                 f"({self.l_from:g}, 10] (points = 1: l_from alone)")


def island(base: TowedWheelParams, v_max: float) -> tuple[float, float] | None:
    """The first bounded speed range in (0, v_max] where (14) has unstable roots."""
    from .bifurcation import linear_hopf_points, rolling_stability
    v_lo = 0.01 * v_max
    edges = linear_hopf_points(base, "v", v_lo, v_max)
    for a, b in zip(edges, edges[1:]):
        if rolling_stability(base, "v", [0.5 * (a + b)])["n_unstable"][0] > 0:
            return float(a), float(b)
    return None


def _mesh_limit(folds: list[dict]) -> dict[str, Any]:
    from ..nonlinear.fold import MeshConvergenceError, extrapolate_in_mesh
    ok = [f for f in folds if "fold_v" in f]
    try:
        return extrapolate_in_mesh([f["n"] for f in ok], [f["fold_v"] for f in ok],
                                   stderr=[max(f["fit_stderr"], 1e-6) for f in ok])
    except MeshConvergenceError as exc:
        return {"limit": None, "uncertainty": None, "error": str(exc),
                "n": [f["n"] for f in ok], "values": [f["fold_v"] for f in ok]}


def region_point(params: dict[str, Any], parameter: str, value: float, n: int,
                 meshes: list[Any],
                 v_max: float = 1.6, max_points: int = 80) -> dict[str, Any]:
    """One point of the fold curve (module docstring): a JSON-able dict."""
    from ..nonlinear.fold import fold_in_mesh
    from ..nonlinear.periodic import ShootingError
    from .bifurcation import compute_branch
    t0 = time.perf_counter()
    base = TowedWheelParams(**params).replace(**{parameter: float(value)})
    out: dict[str, Any] = {parameter: float(value), "n_run": int(n), "n": [int(n)], "fold_v": None,
           "fold_v_converged": None, "fold_v_uncertainty": None, "hopf_v_linear": [],
           "hopf_v_sliding": [], "micro_shimmy_v_range": None, "coexistence_v_range": None,
           "max_amplitude_rad": None, "max_mean_slip_power_w": None}
    isl = island(base, v_max)
    if isl is None:
        out["note"] = f"no linear island of (14) in (0, {v_max:g}] m/s: no start orbit"
        out["wall_s"] = time.perf_counter() - t0
        return out
    lo, hi = isl
    try:
        br = compute_branch(base, p_from=lo + 0.85 * (hi - lo), p_to=0.6 * lo, n=int(n),
                            max_points=int(max_points))
    except (ShootingError, ParameterError) as exc:
        out["note"] = f"no branch: {exc}"
        out["wall_s"] = time.perf_counter() - t0
        return out
    hv = br["hopf_v"]
    out["hopf_v_linear"] = [float(x) for x in hv["linear_eq14"]]
    out["hopf_v_sliding"] = [float(x) for x in hv["with_sliding"]]
    rows = br["points"]
    stable = [r for r in rows if r["stable"]]
    if stable:
        out["max_amplitude_rad"] = max(r["amplitude_rad"] for r in stable)
        out["max_mean_slip_power_w"] = max(r["mean_slip_power_w"] for r in stable)
    out["branch"] = [[r["v"], r["amplitude_rad"], r["mean_slip_power_w"], int(r["stable"])]
                     for r in rows]
    out["branch_ends"] = hv["branch_ends"]
    end = br.get("branch_end")
    if end:
        out["branch_end"] = dict(end["end"], reason=end["reason"],
                                 hopf_with_sliding=end.get("hopf_with_sliding"),
                                 distance_to_hopf=end.get("distance_to_hopf"))
    fold = br.get("fold") or {}
    if "fold_v" not in fold:
        out["note"] = fold.get("error", "the branch passed no fold in the range")
        out["wall_s"] = time.perf_counter() - t0
        return out
    out["fold_v"] = fold["fold_v"]
    out["fold"] = {k: fold[k] for k in ("psi_fold_rad", "fit_rms", "fit_stderr", "floquet",
                                        "steps_per_period") if k in fold}
    folds = [fold]
    try:
        folds = fold_in_mesh(base, fold, meshes)
    except (ShootingError, ParameterError) as exc:
        out["mesh_note"] = f"fold at the other meshes failed: {exc}"
    out["n"] = [int(f["n"]) for f in folds]
    out["fold_v_by_n"] = {str(f["n"]): f["fold_v"] for f in folds}
    out["fold_stderr_by_n"] = {str(f["n"]): f["fit_stderr"] for f in folds}
    lim = _mesh_limit(folds)
    out["mesh_limit"] = lim
    out["fold_v_converged"] = lim["limit"]
    out["fold_v_uncertainty"] = lim["uncertainty"]
    # the stable branch's upper end: the Hopf point with sliding where it is born
    # supercritically, else its highest stable speed
    start = hv["branch_ends"]["start_side"]
    up = max(r["v"] for r in stable) if stable else None
    if start["criticality"] == "supercritical" and out["hopf_v_sliding"]:
        up = min(out["hopf_v_sliding"], key=lambda h: abs(h - start["v"]))
    if up is not None:
        out["micro_shimmy_v_range"] = [out["fold_v"], float(up)]
    below = [h for h in out["hopf_v_sliding"] if h > out["fold_v"] and (up is None or h < up)]
    if below:
        out["coexistence_v_range"] = [out["fold_v"], float(min(below))]
    out["wall_s"] = time.perf_counter() - t0
    return out


def check_values(base: TowedWheelParams, parameter: str, values: Any) -> None:
    """ParameterError (one line: the parameter and its range) unless ``parameter`` is a
    parameter of the wheel other than v and every value lies in its range."""
    fields = base.__dataclass_fields__
    if parameter not in fields or parameter == "v":
        names = [k for k in fields if k != "v"]
        raise ParameterError(f"--parameter {parameter!r} is not valid: the second parameter "
                             f"must be one of {', '.join(names)}")
    for x in values:                    # each value through the parameter's own range
        base.replace(**{parameter: float(x)})


def fold_curve(base: TowedWheelParams, parameter: str, values: Any, *, n: int = PERIODIC_N,
               meshes: Any = (), v_max: float = 1.6, max_points: int = 80,
               sweep: SweepOptions | None = None, cache: Path | None = None) -> dict[str, Any]:
    """The fold curve: ``region_point`` at every value of ``parameter`` (Dask tasks)."""
    values = [float(x) for x in values]
    check_values(base, parameter, values)
    if len(set(values)) != len(values):
        # one task per value (l_from = l_to with points = 3 was a ValueError traceback)
        raise ParameterError(f"the values of {parameter!r} must differ from each other, "
                             f"got {', '.join(f'{x:g}' for x in values)} (a range from A to "
                             f"B with A < B, or one point)")
    ms = parse_meshes(meshes, n)
    params = {k: float(getattr(base, k)) for k in base.__dataclass_fields__}
    tasks = []
    for x in values:
        kw = dict(params=params, parameter=parameter, value=x, n=int(n), meshes=ms,
                  v_max=float(v_max), max_points=int(max_points))
        tasks.append((task_key(f"region-{parameter}-{x:.6g}", **kw), region_point, kw))
    t0 = time.perf_counter()
    res = run_tasks(tasks, cache_dir=cache, options=sweep, desc="fold curve")
    pts = sorted(res.values(), key=lambda p: p[parameter])
    return {"parameter": parameter, "n_run": int(n), "meshes": ms, "points": pts,
            "params": {k: v for k, v in params.items() if k != parameter},
            "wall_s": time.perf_counter() - t0,
            "task_wall_s": [p.get("wall_s") for p in pts]}


_CSV = ("fold_v", "fold_v_converged", "fold_v_uncertainty", "hopf_v_linear",
        "hopf_v_sliding", "micro_shimmy_v_range", "coexistence_v_range",
        "max_amplitude_rad", "max_mean_slip_power_w", "n")


def _cell(x):
    if x is None:
        return ""
    if isinstance(x, (list, tuple)):
        return ";".join(_cell(y) for y in x)
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def write_fold_curve(out: Path, curve: dict[str, Any], chart: Any = None) -> dict[str, Any]:
    """fold_curve.json, fold_curve.csv and fold_curve.png in ``out``; returns a summary."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plotting.region import plot_region
    out = Path(out)
    par = curve["parameter"]
    ends = [p.get("branch_end") or {} for p in curve["points"]]
    write_json_and_csv(out, "fold_curve", curve,
                       [par, *_CSV, "branch_end_v", "branch_end_amplitude_rad"],
                       ([_cell(p[par])] + [_cell(p.get(k)) for k in _CSV]
                        + [_cell(e.get("v")), _cell(e.get("amplitude_rad"))]
                        for p, e in zip(curve["points"], ends)))
    fig, ax = plt.subplots(figsize=(8.5, 7.0))
    from ..plotting.labels import set_label
    pp = curve["params"]
    # the set by its name in the paper only when it is that set (it said "rig of Table 2"
    # for every --params); the mesh limit named only where one was found (it needs three
    # meshes: with two the title still said "mesh limit from n = 60, 80")
    which = set_label(pp, ignore=("v", "l", par)) or "parameters"
    meshes = ", ".join(str(k) for k in curve["meshes"])
    limit = (f"mesh limit from n = {meshes}" if any(
        p.get("fold_v_converged") is not None for p in curve["points"])
        else f"no mesh limit found (n = {meshes}; why: mesh_limit.error in "
             f"fold_curve.json)")
    title = (f"Where micro-shimmy exists: the fold of periodic orbits in (v, {par})\n"
             f"{which} (a = {pp['a']:g} m, sigma = {pp['sigma']:g} m, k = "
             f"{pp['k']:g} N/m^2, F_z = {pp['F_z']:g} N, mu_s = {pp['mu_s']:g}, mu_d = "
             f"{pp['mu_d']:g}), kinetic sliding rule\nbranches at n = {curve['n_run']}, "
             f"{limit}")
    plot_region(curve, ax, chart=chart, title=title)
    fig.tight_layout()
    fig.savefig(out / "fold_curve.png", dpi=130)
    plt.close(fig)
    return {"parameter": par, "points": [
        {par: p[par], **{k: p.get(k) for k in POINT_KEYS}, **null_notes(p)}
        for p in curve["points"]], "wall_s": curve.get("wall_s")}


def null_notes(p: dict[str, Any]) -> dict[str, str]:
    """Why a point's fold or mesh limit is null (docs/outputs.md: a null has its note):
    ``note`` (no island, branch or fold) and ``fold_v_converged_note`` (the mesh limit
    refused: ``mesh_note``, the fold at the other meshes failed, then ``mesh_limit.error``);
    the summary gave the nulls without a word, the reason only in fold_curve.json."""
    out: dict[str, str] = {}
    if p.get("note"):
        out["note"] = str(p["note"])
    if p.get("fold_v_converged") is None:
        # the other meshes' failure first: it is why the limit had the run's mesh alone
        # (mesh_limit.error was taken first, and it is always there then: the note said
        # 'needs at least three different meshes' and never why; noticed by mut22d)
        why = "; ".join(str(x) for x in (p.get("mesh_note"),
                                         (p.get("mesh_limit") or {}).get("error")) if x)
        why = why or str(p.get("note") or "")
        if why:
            out["fold_v_converged_note"] = str(why)
    return out


def region_chart(base: TowedWheelParams, curve: dict[str, Any], grid: Any = (60, 50),
                 sweep: SweepOptions | None = None,
                 v_max: float | None = None) -> ChartVl:
    """The Fig. 8a chart behind the region plot, over the curve's range of l."""
    from ..linear.charts import chart_vl
    from ..sweep import dask_mapper
    ls = [p["l"] for p in curve["points"]]
    vs = [x for p in curve["points"] for x in (p.get("micro_shimmy_v_range") or [])]
    vs += [x for p in curve["points"] for x in p.get("hopf_v_linear") or []]
    l_lo, l_hi = max(0.01, min(ls) - 0.1), max(ls) + 0.1
    v_hi = v_max or (1.1 * max(vs) if vs else 1.2)
    with dask_mapper(sweep, desc="Fig. 8a grid") as mapper:
        return chart_vl(base, v_range=(0.0, v_hi), l_range=(l_lo, l_hi),
                        n_grid=(int(grid[0]), int(grid[1])), mapper=mapper)


def run(p: TowedWheelParams, s: MicroShimmyRegionSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    """Scenario micro_shimmy_region: the fold curve over l, fold_curve.{json,csv,png}."""
    ls = np.linspace(s.l_from, s.l_to, int(s.points)) if s.points > 1 else [s.l_from]
    curve = fold_curve(p, "l", ls, n=int(s.n), meshes=s.meshes, v_max=s.v_max,
                       max_points=int(s.max_points), sweep=ctx.sweep, cache=Path(out) / "cache")
    chart = region_chart(p, curve, (s.chart_grid_v, s.chart_grid_l), ctx.sweep)
    summary = write_fold_curve(out, curve, chart)
    at = at_l_03(curve)
    if at is not None:
        summary["at_l_0.3"] = at
    return summary


#: the keys of a point of the summary (write_fold_curve), then those at_l_03 adds
POINT_KEYS = ("fold_v", "fold_v_converged", "fold_v_uncertainty", "hopf_v_sliding",
              "micro_shimmy_v_range")


def at_l_03(curve: dict[str, Any]) -> dict[str, Any] | None:
    """The summary's ``at_l_0.3`` block: the point at l = 0.3 m (the rig's, Fig. 8) when
    it is a grid value, with the keys of every point (docs/outputs.md: "the same",
    hopf_v_sliding was left out before the twenty-second session) and
    coexistence_v_range, branch_end and the notes of a null."""
    at = [q for q in curve["points"] if math.isclose(q["l"], 0.3, abs_tol=1e-9)]
    if not at:
        return None
    return {**{k: at[0].get(k) for k in POINT_KEYS + ("coexistence_v_range", "branch_end")},
            **null_notes(at[0])}
