"""Scenario stability_charts: Figs. 2, 3 (with its lower panel V_cr(Sigma)), 4 and 8a.

The grids of certified root counts run on the Dask cluster (``sweep.dask_mapper``).
Writes one PNG per panel and the data of every panel as CSV.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..linear.charts import PRESETS, chart_VL, chart_vl
from ..linear.dsubdivision import vcr_first_island
from ..params import TowedWheelParams
from .spec import RunContext
from ..fields import Range, check_integer, param, validate
from ..sweep import dask_mapper

__all__ = ["ChartsSettings", "run"]


@dataclass(frozen=True)
class ChartsSettings:
    """stability_charts: Figs. 2, 3, 4 and 8a."""

    grid_V: float = param("1", "root-count grid points along V (domain labels, shading)",
                          Range(4, 1000), 72)
    grid_L: float = param("1", "root-count grid points along L", Range(4, 1000), 60)
    n_omega: float = param("1", "frequencies of the Hopf scan", Range(50, 100000), 1600)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("grid_V", "grid_L", "n_omega"):
            check_integer(self, name)


def _csv(path: Path, header, rows) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def _one_legend(f: Any, path: Path) -> None:
    """A row of panels with one legend below them, the entries of every panel's legend
    once: each panel's own, on a 4.2 in wide panel, ran over its L tick labels (100 and
    200 hidden) and over the islands' tops."""
    import matplotlib.pyplot as plt
    handles: dict[str, Any] = {}
    for ax in f.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        for h, t in zip(leg.legend_handles, leg.get_texts()):
            handles.setdefault(t.get_text(), h)
        leg.remove()
    f.legend(list(handles.values()), list(handles), loc="lower center", ncol=4,
             fontsize=8, frameon=False)
    f.tight_layout(rect=(0.0, 0.1, 1.0, 1.0))      # the legend's row below the panels
    f.savefig(path, dpi=130)
    plt.close(f)


def run(p: TowedWheelParams, s: ChartsSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plotting.charts import plot_chart_VL, plot_chart_vl, plot_vcr, save

    out.mkdir(parents=True, exist_ok=True)
    grid = (int(s.grid_V), int(s.grid_L))
    files = []
    summary: dict[str, Any] = {"scenario": "stability_charts", "panels": {}}
    with dask_mapper(ctx.sweep, desc="chart grids") as mapper:
        for fig in ("fig2", "fig3", "fig4"):
            panels = PRESETS[fig]
            f, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.6),
                                   squeeze=False)
            kw: dict[str, Any]
            for i, kw in enumerate(panels):
                # n_omega is set for the paper's omega <= 8 pi: the same spacing in omega
                # for a preset that scans further (fig2)
                n_om = int(round(s.n_omega * kw.get("omega_max", 8 * math.pi) / (8 * math.pi)))
                ch = chart_VL(**dict(kw, n_grid=grid, n_omega=n_om), mapper=mapper)  # type: ignore[arg-type]  # a preset's keys are chart_VL's
                stem = f"{fig}{'abcd'[i] if len(panels) > 1 else ''}"
                _csv(out / f"{stem}_hopf.csv", ["omega", "V", "L"],
                     zip(ch.hopf.omega, ch.hopf.V, ch.hopf.L))
                _csv(out / f"{stem}_counts.csv", ["V", "L", "n_unstable"],
                     [(V, L, ch.counts[a, b]) for a, L in enumerate(ch.grid_L)
                      for b, V in enumerate(ch.grid_V)])
                plot_chart_VL(ch, axes[0, i])
                summary["panels"][stem] = {
                    "Sigma": ch.Sigma, "zeta": ch.zeta, "B": ch.B,
                    "hopf_points": int(len(ch.hopf)),
                    "domain_counts": sorted({int(v) for _, _, v in ch.labels}),
                    "asymptotes_V": [float(a) for a in ch.asymptotes_undamped]}
            if len(panels) > 1:
                _one_legend(f, out / f"{fig}.png")
            else:
                save(f, out / f"{fig}.png")
            files.append(f"{fig}.png")
        S = np.concatenate([[0.0], np.geomspace(0.05, 50.0, 30)])
        Vc = vcr_first_island(S)
        _csv(out / "fig3_vcr.csv", ["Sigma", "V_cr"], zip(S, Vc))
        f, ax = plt.subplots(figsize=(5, 3.8))
        plot_vcr(S, Vc, ax)
        save(f, out / "fig3_vcr.png")
        files.append("fig3_vcr.png")
        chv = chart_vl(p, n_grid=grid, mapper=mapper)
        _csv(out / "fig8a_hopf.csv", ["v_m_s", "l_m", "omega", "f_hz"],
             zip(chv.hopf["v"], chv.hopf["l"], chv.hopf["omega"], chv.hopf["f"]))
        f, ax = plt.subplots(figsize=(5.5, 5.5))
        plot_chart_vl(chv, ax)
        save(f, out / "fig8a.png")
        files.append("fig8a.png")
    summary["figures"] = files
    summary["vcr_sigma_50"] = float(Vc[-1])
    return summary
