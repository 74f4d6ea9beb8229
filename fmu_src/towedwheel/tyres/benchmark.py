"""The native back-end of the tyre benchmark: the reference models on the caster wheel.

For each reference model at a parameter set (Table 1, point M; Table 2, the rig), the
steps of ``pipeline.row`` (the exact string first: it is the reference):

- point: the rightmost root at the set's point (certified ``n_unstable``, growth rate
  1/s, frequency Hz), the model's own simulation there (growth rate and frequency
  fitted; relative errors) and its cornering stiffness against the string's;
- speeds: stability changes along v at the set's caster length l (certified counts,
  bisection): the unstable speed ranges and crossing frequencies;
- island: the (V, L) chart at the set's Sigma, zeta, B (zeta, B held fixed as in the
  paper's Fig. 4): certified counts on a grid, Hopf points (closed form for the
  single-point models, D-subdivision for the delay models), unstable fractions below
  and above L = 1 + Sigma, and whether the model finds the long-caster island
  L > 1 + Sigma (the micro-shimmy domain): an unstable grid cell there, or an unstable
  stretch on one of the V-lines at L = (1 + Sigma) x {1.25, 1.5, 2, 3, 5, 10};
- nonlinear: amplitude and slip power where defined (TMeasy; the nonlinear stretched
  string when ``towedwheel.nonlinear`` is installed) at the exact string's
  ``pipeline.probe_speed``;

and after each row the charts: Re of the rightmost root against v and certified counts
in the dimensional (v, l) plane (the paper's Figs. 8b and 8a).  ``run`` returns the rows
and the charts (``pipeline.write_outputs`` writes and plots them).
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

import numpy as np

from ..linear.dsubdivision import L_to_u, u_to_L, dimensionless_along_l, hopf_points_VL
from ..linear.roots import RootOnContourError
from ..params import natural_frequency, to_dimensionless
from . import MODELS, analysis
from .base import cornering_stiffness
from .caster import fit_mode, limit_cycle, simulate, settled
from .params import BenchmarkConfig
from .pipeline import markdown, probe_speed, unstable_ranges, write_outputs
from .pipeline import run as run_rows
from .stretched_string import simulate_nonlinear

from ..params import DimensionlessParams
from ..params import TowedWheelParams

__all__ = ["BenchmarkConfig", "NativeTyre", "run", "markdown", "write_outputs"]


class NativeTyre:
    """One reference model as a back-end of ``pipeline.row`` (module header)."""

    identity: dict[str, Any] = {}   # nothing beyond model and label (read only)

    def __init__(self, model: str, cfg: BenchmarkConfig,
                 mapper: Callable[..., Any] | None = None, shared: Any = None) -> None:
        self.model, self.label, self.cfg, self.mapper = model, MODELS[model].label, cfg, mapper
        # the set's probe speed of the nonlinear runs: the exact string's (run first)
        self.shared = {} if shared is None else shared
        self.chart: dict[str, Any] = {}

    def point(self, p: TowedWheelParams, d: DimensionlessParams) -> dict[str, Any]:
        cfg = self.cfg
        tyre = MODELS[self.model](p, cfg.extra)  # applicability (ParameterError)
        t0 = time.perf_counter()
        lr = analysis.rightmost(self.model, d.V, d.L, d.Sigma, d.zeta, d.B, cfg.extra)
        t_lin = time.perf_counter() - t0
        scale = p.v / (2.0 * p.a)
        return {"n_unstable": lr.n_unstable,
                "rightmost_root": [lr.rightmost.real, lr.rightmost.imag],
                "growth_rate_per_s": lr.rightmost.real * scale,
                "frequency_hz": lr.rightmost.imag * scale / (2 * math.pi),
                "linear_point_wall_s": t_lin,
                # the mapping: the model's own cornering stiffness against the string's
                "C_alpha_N_per_rad": cornering_stiffness(tyre.wheel),
                "C_alpha_rel_string": cornering_stiffness(tyre.wheel) / cornering_stiffness(p),
                **_mode_check(self.model, p, cfg, lr.rightmost)}

    def speeds(self, p: TowedWheelParams, d: DimensionlessParams) -> dict[str, Any]:
        return _speeds(self.model, p, d, self.cfg)

    def island(self, p: TowedWheelParams, d: DimensionlessParams,
               row: dict[str, Any]) -> dict[str, Any]:
        cfg, model = self.cfg, self.model
        refine = cfg.point_refine if model in analysis.POINT_MODELS else 1
        gV, gL = _grid(cfg, refine)
        counts = analysis.count_grid(model, gV, gL, d.Sigma, d.zeta, d.B,
                                     mapper=self.mapper if refine == 1 else None,
                                     extra=cfg.extra)
        hopf = _hopf_points(model, d, cfg)
        self.chart = {"gV": gV, "gL": gL, "counts": counts, "hopf": hopf}
        return {**_island(model, d, counts, gV, gL, cfg), "n_hopf_points": len(hopf["V"])}

    def nonlinear(self, p: TowedWheelParams, row: dict[str, Any]) -> dict[str, Any]:
        if self.model == "stretched_string":   # the reference's probe serves the set
            self.shared["v"] = probe_speed(row)
        return _nonlinear(self.model, p, self.shared.get("v", p.v), self.cfg)

    def charts(self, p: TowedWheelParams, d: DimensionlessParams) -> dict[str, Any]:
        return {**self.chart, "along_v": _along_v(self.model, p, d, self.cfg),
                "vl": _vl_counts(self.model, p, self.cfg, self.mapper)}


def run(param_files: Any = None, cfg: BenchmarkConfig | None = None,
        progress: Callable[..., Any] | None = None) -> tuple[list[dict], dict]:
    """All rows (one per model and parameter set) and the chart data for the plots."""
    from ..sweep import SweepOptions, dask_mapper

    cfg = cfg or BenchmarkConfig()
    charts: dict[str, Any] = {}
    order = ["stretched_string"] + [m for m in cfg.models if m != "stretched_string"]

    def tyres(set_name, p: TowedWheelParams):
        d = to_dimensionless(p)
        ch = charts[set_name] = {"d": d, "p": p, "models": {}}
        shared: dict[str, Any] = {}
        for model in order:
            tyre = NativeTyre(model, cfg, mapper, shared)
            yield tyre
            ch["models"][model] = tyre.charts(p, d)   # after its row (not in its wall_s)

    # the grids run on the Dask sweep machinery (a LocalCluster of cfg.workers
    # single-threaded processes; in this process when workers == 1)
    opts = SweepOptions(workers=max(1, cfg.workers), serial=cfg.workers <= 1, progress=False)
    with dask_mapper(opts, desc="tyre grids") as mapper:
        rows = run_rows(tyres, param_files, progress)
    return rows, charts


def _grid(cfg: BenchmarkConfig, refine: int = 1):
    nV, nL = cfg.n_V * refine, cfg.n_L * refine
    gV = np.linspace(cfg.V_max / nV, cfg.V_max, nV) - 0.5 * cfg.V_max / nV
    u = np.linspace(L_to_u(cfg.L_range[0], cfg.L_log), L_to_u(cfg.L_range[1], cfg.L_log),
                    nL + 1)
    gL = u_to_L(0.5 * (u[:-1] + u[1:]), cfg.L_log)
    return gV, gL


def _mode_check(model, p, cfg, lam_dimless) -> dict[str, Any]:
    """The model's own simulation at p (linear regime) against its rightmost root."""
    tyre = MODELS[model](p, cfg.extra)
    scale = p.v / (2.0 * p.a)
    s = lam_dimless * scale
    t0 = time.perf_counter()
    r = simulate(tyre, p, t_end=cfg.sim_t_end, psidot0=1e-5)
    out: dict[str, Any] = {"sim_wall_s": time.perf_counter() - t0}
    if abs(s.imag) > 1e-9:
        fm = fit_mode(r.t, r.psi)
        out.update(sim_growth_rate_per_s=fm["growth_rate"], sim_frequency_hz=fm["frequency_hz"])
        out["growth_rel_error"] = abs(fm["growth_rate"] - s.real) / abs(s.real)
        out["frequency_rel_error"] = abs(2 * math.pi * fm["frequency_hz"] - s.imag) / abs(s.imag)
    else:  # a real dominant root: slope of log|psi| over the second half
        sel = r.t >= 0.5 * r.t[-1]
        g = float(np.polyfit(r.t[sel], np.log(np.abs(r.psi[sel])), 1)[0])
        out.update(sim_growth_rate_per_s=g, sim_frequency_hz=0.0,
                   growth_rel_error=abs(g - s.real) / abs(s.real), frequency_rel_error=None)
    return out


def _speeds(model, p, d, cfg) -> dict[str, Any]:
    """Stability changes along v at the set's l: speeds, ranges, crossing frequencies."""
    wn = natural_frequency(p)
    vfac = 2.0 * p.a * wn
    Vg = np.linspace(0.004, cfg.v_sweep_max / vfac, cfg.n_v_sweep)
    ch = analysis.stability_changes_along_V(model, d.L, d.Sigma, d.zeta, d.B, V_grid=Vg,
                                            extra=cfg.extra)
    first = analysis._safe_count(model, float(Vg[0]), d.L, d.Sigma, d.zeta, d.B, cfg.extra)
    return {"critical_speeds_m_s": [c["V"] * vfac for c in ch],
            "crossing_frequencies_hz": [c["omega"] * c["V"] * wn / (2 * math.pi) for c in ch],
            "unstable_speed_ranges_m_s": unstable_ranges(
                [(c["V"] * vfac, c["from"] == 0) for c in ch], first > 0, float(Vg[-1] * vfac)),
            "speed_sweep_max_m_s": float(Vg[-1] * vfac)}


def _island(model, d, counts, gV, gL, cfg) -> dict[str, Any]:
    """Does the model find an unstable domain with L > 1 + Sigma?"""
    Lmin = 1.0 + d.Sigma
    above = gL > Lmin
    cells = counts[above] > 0
    V_hits = [float(gV[j]) for i in np.flatnonzero(above) for j in np.flatnonzero(counts[i] > 0)]
    lines = {}
    for f in (1.25, 1.5, 2.0, 3.0, 5.0, 10.0):
        L = f * Lmin
        if L > cfg.L_range[1]:
            continue
        ch = analysis.stability_changes_along_V(model, L, d.Sigma, d.zeta, d.B,
                                                V_grid=np.linspace(0.004, cfg.V_max, cfg.n_V_line),
                                                extra=cfg.extra)
        lines[f"{L:.4g}"] = unstable_ranges([(c["V"], c["from"] == 0) for c in ch], False,
                                            cfg.V_max)
    found = bool(cells.any()) or any(lines.values())
    Vs = V_hits + [v for r in lines.values() for rr in r for v in rr]
    return {"finds_long_caster_island": found,
            "island_V_range": [min(Vs), max(Vs)] if found and Vs else None,
            "island_lines_V_ranges": lines,
            "unstable_fraction_above": float(cells.mean()) if cells.size else 0.0,
            "unstable_fraction_below": float((counts[~above] > 0).mean())
            if (~above).any() else 0.0}


def _hopf_points(model, d, cfg) -> dict[str, Any]:
    """Hopf points of the (V, L) chart: D-subdivision of eq. (14) for the exact string,
    closed form (Routh-Hurwitz) or D-subdivision along n_L_hopf lines of L otherwise."""
    if model == "stretched_string":
        h = hopf_points_VL(d.Sigma, d.zeta, d.B, L_range=cfg.L_range, V_max=cfg.V_max,
                           L_log=cfg.L_log, n_omega=800, n_L=350)
        return {"V": h.V.tolist(), "L": h.L.tolist()}
    u = np.linspace(L_to_u(cfg.L_range[0], cfg.L_log), L_to_u(cfg.L_range[1], cfg.L_log),
                    cfg.n_L_hopf)
    V, L = [], []
    for Li in u_to_L(u, cfg.L_log):
        if model in analysis.POINT_MODELS:
            Vh, _ = analysis.hopf_closed_form(model, float(Li), d.Sigma, d.zeta, d.B,
                                              cfg.extra, V_max=cfg.V_max)
        else:
            Vh, _ = analysis.hopf_dsubdivision(model, float(Li), d.Sigma, d.zeta, d.B,
                                               n_omega=1500)
            Vh = Vh[Vh <= cfg.V_max]
        V += Vh.tolist()
        L += [float(Li)] * len(Vh)
    return {"V": V, "L": L}


def _along_v(model, p, d, cfg) -> dict[str, Any]:
    """Real part (1/s) and frequency (Hz) of the rightmost root against v at the set's l."""
    wn = natural_frequency(p)
    v = np.linspace(cfg.v_sweep_max / cfg.n_v_plot, cfg.v_sweep_max, cfg.n_v_plot)
    re, f, missing = [], [], []
    for vi in v:
        V = vi / (2.0 * p.a * wn)
        try:
            lr = analysis.rightmost(model, V, d.L, d.Sigma, d.zeta, d.B, cfg.extra)
            re.append(lr.rightmost.real * vi / (2 * p.a))
            f.append(lr.rightmost.imag * vi / (2 * p.a) / (2 * math.pi))
        except RootOnContourError as exc:
            # a root within rounding of the counting contour: this speed lies on a
            # stability boundary; the point is left out of the curve and said so
            re.append(float("nan"))
            f.append(float("nan"))
            missing.append({"v": float(vi), "reason": f"RootOnContourError: {exc}"})
    return {"v": v, "re_per_s": np.array(re), "f_hz": np.array(f), "missing": missing}


def _vl_counts(model, p, cfg, mapper) -> dict[str, Any]:
    """Certified counts in the dimensional (v, l) plane of the set's wheel (Fig. 8a)."""
    nv, nl = cfg.vl_grid
    gv = np.linspace(cfg.v_sweep_max / nv, cfg.v_sweep_max, nv) - 0.5 * cfg.v_sweep_max / nv
    gl = np.linspace(cfg.l_max / nl, cfg.l_max, nl)
    dl = dimensionless_along_l(p, gl)
    tasks = [(model, float(v / (2.0 * p.a * dl["omega_n"][i])), float(dl["L"][i]),
              float(dl["Sigma"][i]), float(dl["zeta"][i]), float(dl["B"][i]), cfg.extra)
             for i in range(nl) for v in gv]
    m = map if mapper is None else mapper
    counts = np.array(list(m(analysis._count_task, tasks)), dtype=int).reshape(nl, nv)
    return {"v": gv, "l": gl, "counts": counts}


def _nonlinear(model, p, v_probe, cfg) -> dict[str, Any]:
    """TMeasy from psidot(0) = -2 rad/s at the probe speed and at a short caster
    l = (a + sigma)/2 < a + sigma (its own shimmy domain); the nonlinear string with and
    without sliding; for the linear force laws nothing to measure."""
    pp = p.replace(v=v_probe)
    if model == "tmeasy":
        tyre = MODELS[model](pp, cfg.extra)
        r = simulate(tyre, pp, t_end=cfg.nonlinear_t_end, psidot0=-2.0, record_every=2)
        lc = settled(r, cfg.nonlinear_t_end)
        lc.update(v_m_s=v_probe, psidot0_rad_s=-2.0, t_end_s=cfg.nonlinear_t_end)
        ps = pp.replace(l=0.5 * (p.a + p.sigma))
        ds = to_dimensionless(ps)
        rs = simulate(MODELS[model](ps, cfg.extra), ps, t_end=cfg.nonlinear_t_end,
                      psidot0=-2.0, record_every=2)
        sc = limit_cycle(rs, window=min(5.0, 0.25 * cfg.nonlinear_t_end))
        sc.update(l_m=ps.l, v_m_s=ps.v, n_unstable=analysis.n_unstable(
            model, ds.V, ds.L, ds.Sigma, ds.zeta, ds.B, cfg.extra))
        lc["short_caster"] = sc
        return lc
    if model == "stretched_string":
        out = {}
        for sliding in (False, True):
            key = "with_sliding" if sliding else "without_sliding"
            if cfg.string_nonlinear_t_end <= 0:
                out[key] = {"available": False, "reason": "skipped (t_end = 0)"}
                continue
            try:
                out[key] = simulate_nonlinear(pp, sliding, cfg.string_nonlinear_t_end)
            except Exception as exc:  # report, do not hide
                out[key] = {"available": False, "reason": f"{type(exc).__name__}: {exc}"}
        out["v_m_s"] = v_probe
        return out
    return {"defined": False, "reason": "linear tyre force law (no saturation)"}
