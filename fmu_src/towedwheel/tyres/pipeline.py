"""One tyre-benchmark pipeline on the caster wheel (issue 6; the paper's conclusion).

A row is one tyre at one parameter set (Table 1, point M; Table 2, the rig).  ``row``
makes every row from the methods of a back-end, in this order:

- ``point``: growth rate (1/s) and frequency (Hz) at the set's point;
- ``speeds``: the stability changes along v at the set's caster length l: unstable
  speed ranges (``unstable_ranges``), critical speeds, crossing frequencies;
- ``island``: ``finds_long_caster_island`` (an unstable domain with L > 1 + Sigma, the
  micro-shimmy domain) and ``island_V_range``;
- ``nonlinear``: amplitude, frequency and slip power of a run from psidot(0) = -2 rad/s
  at ``probe_speed``, where defined;

and the wall time.  The back-ends: the reference models evaluated natively
(``towedwheel.tyres.benchmark``: certified root counts, the models' own simulations) and
any tyre FMU through fmpy (``towedwheel.tyres.harness``).  What only one of them can
measure it adds to its own methods' fields (the native certified ``n_unstable``, the
(V, L) chart fractions, Hopf points and charts; the harness settings and fit residuals);
a field a back-end cannot measure is None or absent, '-' in the table.

``run``: the rows of every set; ``markdown``: the one table; ``write_outputs``:
benchmark.json, benchmark.md and, with the native charts, the PNGs (docs/tyre_models.md,
sections 6 and 7).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from ..params import (ParameterError, TowedWheelParams, load_params, natural_frequency,
                      to_dimensionless)
from ..resources import params_dir
from . import MODELS

from .params import BenchmarkConfig

__all__ = ["default_param_files", "row", "run", "probe_speed", "unstable_ranges", "markdown",
           "jsonable", "write_outputs", "plot_overlays"]


def default_param_files() -> dict[str, Path]:
    """Table 1 and Table 2 parameter files: ./scenarios/params, else the package's
    (``resources.params_dir``: the project's, or those shipped in the wheel)."""
    names = {"table1": "table1_point_M.toml", "table2": "table2_rig.toml"}
    for d in (Path.cwd() / "scenarios" / "params", params_dir()):
        if all((d / n).is_file() for n in names.values()):
            return {k: d / n for k, n in names.items()}
    raise ParameterError("parameter files table1_point_M.toml / table2_rig.toml not found "
                         "under ./scenarios/params; give them with --params FILE|NAME")


def row(tyre: Any, p: TowedWheelParams, set_name: str,
        params_file: str = "") -> dict[str, Any]:
    """The row of the back-end ``tyre`` at the parameter set ``p`` (module header)."""
    t0 = time.perf_counter()
    d = to_dimensionless(p)
    r = {"model": tyre.model, "label": tyre.label, **tyre.identity, "params": set_name,
         "params_file": params_file,
         "dimensionless": {"V": d.V, "L": d.L, "Sigma": d.Sigma, "zeta": d.zeta, "B": d.B},
         "v_m_s": p.v, "l_m": p.l, "omega_n_rad_s": natural_frequency(p)}
    r.update(tyre.point(p, d))
    r.update(tyre.speeds(p, d))
    r.update(tyre.island(p, d, r))
    r["nonlinear"] = tyre.nonlinear(p, r)
    r["wall_s"] = time.perf_counter() - t0
    return r


def run(tyres: Callable[[str, TowedWheelParams], Iterable],
        param_files: dict[str, Any] | None = None,
        progress: Callable[..., Any] | None = None) -> list[dict]:
    """The rows of every parameter set (default Table 1 and Table 2); ``tyres(name, p)``
    yields the back-ends of a set in the order of their rows."""
    rows: list[dict] = []
    for set_name, path in (param_files or default_param_files()).items():
        given = isinstance(path, TowedWheelParams)
        p: TowedWheelParams = path if isinstance(path, TowedWheelParams) else load_params(path)
        for tyre in tyres(set_name, p):
            rows.append(row(tyre, p, set_name, "" if given else str(path)))
            if progress:
                progress(f"{set_name:7s} {tyre.model:20s} {rows[-1]['wall_s']:6.1f} s")
    return rows


def probe_speed(r: dict[str, Any]) -> float:
    """Towing speed of the nonlinear run: the set's v if the tyre is unstable there (the
    certified count where the back-end has one, else the sign of the growth rate), else
    the middle of its first unstable speed range, else the set's v."""
    n, rng = r.get("n_unstable"), r["unstable_speed_ranges_m_s"]
    if (n > 0 if n is not None else r["growth_rate_per_s"] > 0) or not rng:
        return r["v_m_s"]
    return 0.5 * (rng[0][0] + rng[0][1])


def unstable_ranges(changes: list[tuple[float, bool]], unstable_first: bool,
                    end: float) -> list[list[float]]:
    """[[from, to], ...] along a line from its stability changes [(v, to_unstable)] in
    order: unstable from 0 if ``unstable_first``, up to ``end`` if unstable at the end."""
    ranges: list[list[float]] = []
    start = 0.0 if unstable_first else None
    for v, to_unstable in changes:
        if to_unstable:
            start = v
        elif start is not None:
            ranges.append([start, v])
            start = None
    if start is not None:
        ranges.append([start, end])
    return ranges


# -- the table ----------------------------------------------------------------------------

def _fmt_ranges(ranges) -> str:
    return ", ".join(f"{a:.3f}-{b:.3f}" for a, b in ranges)


def _fmt_speeds(r) -> str:
    if not r["unstable_speed_ranges_m_s"]:
        return f"stable for v <= {r['speed_sweep_max_m_s']:.2f}"
    return _fmt_ranges(r["unstable_speed_ranges_m_s"])


def _fmt_freqs(r) -> str:
    return ", ".join(f"{f:.3g}" for f in r["crossing_frequencies_hz"])


def _fmt_nl(r) -> tuple[str, str]:
    """(amplitude, slip power) cells: the string's runs with and without sliding, one
    limit-cycle run (TMeasy also at its short caster; an FMU), or why there is none."""
    nl = r["nonlinear"]
    if "without_sliding" in nl:
        amps: list[str] = []
        pws: list[str] = []
        for key, lab in (("without_sliding", "no sliding"), ("with_sliding", "sliding")):
            e = nl[key]
            if not e.get("available"):
                why = "skipped" if "skipped" in e.get("reason", "") else "not available"
                amps.append(f"{lab}: {why}")
                pws.append(f"{lab}: {why}")
            else:
                amps.append(f"{lab}: {e['amplitude_rad']:.3g} (v = {nl['v_m_s']:.3f} m/s, "
                            f"t = {e['t_end_s']:g} s)")
                pws.append(f"{lab}: {e['mean_slip_power_w']:.3g}")
        return "; ".join(amps), "; ".join(pws)
    if not nl.get("defined", True):   # a linear force law (native), or no run (the harness)
        return ("-", "-") if r.get("source") == "fmu" else ("not defined (linear)", "not defined")
    amp = (f"{nl['amplitude_rad']:.3g} ({'decays to 0, ' if nl['decays'] else ''}"
           f"v = {nl['v_m_s']:.3f} m/s, psidot0 = {nl['psidot0_rad_s']:g} rad/s, "
           f"t = {nl['t_end_s']:g} s)")
    pw = (f"{nl['mean_slip_power_w']:.3g}" if nl.get("has_slip_power", True)
          else "no P_slip output")
    sc = nl.get("short_caster")
    if sc:
        amp += (f"; short caster l = {sc['l_m']:.4g} m (n_unstable {sc['n_unstable']}): "
                f"{sc['amplitude_rad']:.3g} " + (f"({sc['frequency_note']})"
                                                 if sc["frequency_hz"] is None
                                                 else f"at {sc['frequency_hz']:.3g} Hz"))
        pw += f"; short caster: {sc['mean_slip_power_w']:.3g}"
    return amp, pw


_TITLE = {False: "# Tyre-model benchmark on the caster wheel",
          True: "# Tyre-FMU benchmark on the caster wheel (harness)"}
_INTRO = {False: "Unstable speed ranges at the set's caster length l (certified root "
                 "counts); island: an unstable domain with L > 1 + Sigma in the (V, L) "
                 "chart at the set's Sigma, zeta, B. Growth rate and frequency of the "
                 "rightmost root at the set's point; 'sim err' = relative error of the "
                 "model's own simulation against it.",
          True: "Growth rate and frequency at the set's point fitted from the harness run; "
                "unstable speed ranges at the set's l from sign changes of the fitted "
                "growth rate (bisection); island: an unstable run with L = l/a > 1 + Sigma. "
                "n_unst., sim err and the (V, L) fractions need the model's roots: '-'."}


def markdown(rows: list[dict]) -> str:
    """The table of the rows of either back-end; '-' where a back-end cannot measure."""
    fmu = {r.get("source") == "fmu" for r in rows} or {False}
    lines = [_TITLE[fmu == {True}], ""] + [s for k in (False, True) if k in fmu
                                           for s in (_INTRO[k], "")]
    hdr = ("| set | model | n_unst. | growth [1/s] | f [Hz] | sim err growth / f | "
           "unstable v at l [m/s] | crossing f [Hz] | long-caster island | island V range | "
           "unstable fraction below / above 1+Sigma | amplitude [rad] | slip power [W] |")
    lines += [hdr, "|" + "---|" * (hdr.count("|") - 1)]
    for r in rows:
        n, ge, fe = r.get("n_unstable"), r.get("growth_rel_error"), r.get("frequency_rel_error")
        err = "-" if ge is None else f"{ge:.1e} / " + ("-" if fe is None else f"{fe:.1e}")
        frac = (f"{r['unstable_fraction_below']:.2f} / {r['unstable_fraction_above']:.2f}"
                if "unstable_fraction_below" in r else "-")
        isl = r["island_V_range"]
        amp, pw = _fmt_nl(r)
        lines.append(
            f"| {r['params']} (l = {r['l_m']:.4g} m) | {r['label']} | "
            f"{'-' if n is None else n} | {r['growth_rate_per_s']:.4g} | "
            f"{r['frequency_hz']:.4g} | {err} | {_fmt_speeds(r)} | {_fmt_freqs(r) or '-'} | "
            f"{'yes' if r['finds_long_caster_island'] else 'no'} | "
            f"{_fmt_ranges([isl]) if isl else '-'} | {frac} | {amp} | {pw} |")
    # the statement the issue asks for, about the reference models (an FMU's island is
    # probed by runs, not charted: its row above says what it found)
    rig = [r for r in rows if r["params"] == "table2" and r.get("source") != "fmu"]
    if rig:
        d = rig[0]["dimensionless"]
        lines += ["", f"## Long-caster island at the rig (Table 2, l = {rig[0]['l_m']:.3g} m, "
                  f"L = {d['L']:.3g} > 1 + Sigma = {1 + d['Sigma']:.3g})", ""]
        for r in sorted(rig, key=lambda r: not r["unstable_speed_ranges_m_s"]):
            rel = r.get("C_alpha_rel_string", 1.0)
            head = f"- {r['label']}" + ("" if abs(rel - 1.0) < 1e-9 else
                                        f" [not comparable as printed: its C_alpha is "
                                        f"{100 * rel:.1f} % of the string's]")
            chart = ("island in the (V, L) chart: "
                     + ("yes" if r["finds_long_caster_island"] else "no"))
            if r["unstable_speed_ranges_m_s"]:
                lines.append(f"{head}: predicts a long-caster instability, unstable for v in "
                             f"{_fmt_speeds(r)} m/s (crossing frequencies {_fmt_freqs(r)} Hz); "
                             f"{chart}")
            else:
                lines.append(f"{head}: does not predict it (stable for all v <= "
                             f"{r['speed_sweep_max_m_s']:.2f} m/s at this l); {chart}")
        lines += ["", "The paper (Fig. 8b, exact string) gives 0.44-0.75 m/s.", "",
                  "Mapping: every model has the string's cornering stiffness "
                  "C_alpha = 2 k (a + sigma)^2 except `brush` (the string's bristles, "
                  "sigma = 0: C_alpha = 2 k a^2); `brush_matched` is the brush with its "
                  "bristles scaled to the string's C_alpha (docs/tyre_models.md)."]
    return "\n".join(lines) + "\n"


# -- the files ----------------------------------------------------------------------------

_COLORS = {"stretched_string": "k", "brush": "tab:purple", "brush_matched": "tab:pink",
           "von_schlippe": "tab:red", "straight_tangent": "tab:green",
           "pacejka_relaxation": "tab:blue", "tmeasy": "tab:orange"}


def plot_overlays(charts: dict[str, Any], out: Path, cfg: BenchmarkConfig) -> list[Path]:
    """overlay_<set>.png: every model's Hopf boundary on the string's (V, L) chart, and
    dimensional_<set>.png (``_plot_dimensional``), from the native back-end's charts."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from ..plotting.charts import save, set_linlog_yaxis

    paths = []
    for set_name, ch in charts.items():
        d = ch["d"]
        fig, ax = plt.subplots(figsize=(7.5, 6.5))
        ex = ch["models"].get("stretched_string")
        handles = []
        if ex is not None:
            stable = (ex["counts"] == 0).astype(float)
            ax.contourf(ex["gV"], ex["gL"], stable, levels=[0.5, 1.5], colors=["0.88"])
        for model, m in ch["models"].items():
            # each model once: its Hopf boundary points (exact, from the D-subdivision or
            # the closed form), not also the contour of its coarse count grid
            col = _COLORS.get(model, "0.3")
            ms = 2.5 if model == "stretched_string" else 1.6
            if m["hopf"]["V"]:
                ax.plot(m["hopf"]["V"], m["hopf"]["L"], ".", ms=ms, color=col)
            else:
                ind = (m["counts"] > 0).astype(float)
                if ind.min() < ind.max():
                    ax.contour(m["gV"], m["gL"], ind, levels=[0.5], colors=[col],
                               linewidths=1.0)
            handles.append(Line2D([], [], color=col, marker=".", ls="none", ms=8,
                                  label=MODELS[model].label))
        ax.axhline(1 + d.Sigma, ls="--", color="0.4", lw=0.8)
        ax.plot([d.V], [d.L], "x", color="tab:red", ms=8, mew=2)
        ax.annotate(f"{set_name} point", (d.V, d.L), xytext=(5, 5), textcoords="offset points",
                    color="tab:red", fontsize=8)
        set_linlog_yaxis(ax, cfg.L_log, cfg.L_range)
        ax.set_xlim(0, cfg.V_max)
        ax.set_xlabel("V")
        ax.set_ylabel("L")
        ax.set_title(f"{set_name}: Sigma = {d.Sigma:.3g}, zeta = {d.zeta:.3g}, B = {d.B:.3g}\n"
                     f"grey: stable (exact string, certified counts on the grid); dots: each "
                     f"model's Hopf boundary; dashed: L = 1 + Sigma", fontsize=8)
        ax.legend(handles=handles, fontsize=7, loc="upper right")
        save(fig, out / f"overlay_{set_name}.png")
        save(_plot_dimensional(set_name, ch, plt, Line2D), out / f"dimensional_{set_name}.png")
        paths += [out / f"overlay_{set_name}.png", out / f"dimensional_{set_name}.png"]
    return paths


def _plot_dimensional(set_name, ch, plt, Line2D):
    """Fig. 8a/8b analogues: (v, l) boundaries and Re(rightmost) against v at l."""
    p = ch["p"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
    handles = []
    ex = ch["models"].get("stretched_string")
    if ex is not None:
        vl = ex["vl"]
        ax1.contourf(vl["v"], vl["l"], (vl["counts"] == 0).astype(float), levels=[0.5, 1.5],
                     colors=["0.88"])
    for model, m in ch["models"].items():
        col = _COLORS.get(model, "0.3")
        vl = m["vl"]
        ind = (vl["counts"] > 0).astype(float)
        if ind.min() < ind.max():
            ax1.contour(vl["v"], vl["l"], ind, levels=[0.5], colors=[col],
                        linewidths=1.6 if model == "stretched_string" else 1.0)
        av = m["along_v"]
        ax2.plot(av["v"], av["re_per_s"], "-", color=col, lw=1.2)
        handles.append(Line2D([], [], color=col, label=MODELS[model].label))
    ax1.axhline(p.a + p.sigma, ls="--", color="0.4", lw=0.8)
    ax1.axhline(p.l, ls=":", color="tab:red", lw=0.8)
    ax1.set_xlabel("v [m/s]")
    ax1.set_ylabel("l [m]")
    ax1.set_title(f"{set_name}: stability boundaries in (v, l); grey: stable (exact string); "
                  f"dashed l = a + sigma, dotted l = {p.l:g} m", fontsize=8)
    ax1.legend(handles=handles, fontsize=7, loc="upper right")
    ax2.axhline(0.0, color="0.5", lw=0.6)
    ax2.set_xlabel("v [m/s]")
    ax2.set_ylabel("Re of the rightmost root [1/s]")
    ax2.set_title(f"{set_name}: rightmost root at l = {p.l:g} m", fontsize=8)
    lo = min(np.nanmin(m["along_v"]["re_per_s"]) for m in ch["models"].values())
    hi = max(np.nanmax(m["along_v"]["re_per_s"]) for m in ch["models"].values())
    ax2.set_ylim(max(lo, -3.0), max(hi, 0.5) * 1.1)
    return fig


def jsonable(x: Any) -> Any:
    """x with numpy scalars and arrays as Python numbers and lists, paths as strings."""
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer, np.ndarray)):
        return x.tolist()
    return str(x) if isinstance(x, Path) else x


def write_outputs(rows: list[dict[str, Any]], charts: dict[str, Any] | None, out: Path,
                  cfg: BenchmarkConfig, wall_s: float) -> dict[str, Any]:
    """benchmark.json (the rows), benchmark.md (the table) and, with the native back-end's
    ``charts``, the PNGs and benchmark_config.json; ``cfg``: the back-end's settings
    (``BenchmarkConfig``; ``TyreHarnessParams`` with ``charts`` None)."""
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Any] = {"json": out / "benchmark.json", "markdown": out / "benchmark.md"}
    paths["json"].write_text(json.dumps(jsonable(rows), indent=1))
    foot = (f"Harness: {wall_s:.1f} s wall; settings {vars(cfg)}." if charts is None else
            f"Whole benchmark: {wall_s:.1f} s wall, {cfg.workers} worker(s).")
    paths["markdown"].write_text(markdown(rows) + f"\n{foot}\n")
    if charts is not None:
        paths["png"] = plot_overlays(charts, out, cfg)
        paths["config"] = out / "benchmark_config.json"
        paths["config"].write_text(json.dumps(jsonable(cfg.as_dict()), indent=1))
    return paths
