"""Where micro-shimmy exists: the fold curve over the (v, l) chart of Fig. 8a (issue 22).

``plot_region(curve, ax, chart)`` draws, over the linear chart (Fig. 8a: the islands of
eq. (14), stable shaded, when ``chart`` is given; otherwise the islands' edges from the
points), the region where stable micro-shimmy exists (from the fold of periodic orbits
to the upper, supercritical Hopf point), the coexistence band (from the fold to the
lower, subcritical Hopf point with sliding: stable rolling and stable micro-shimmy side
by side), the fold at the run's mesh and in the mesh limit, and the paper's measured
speed range at l = 0.3 m.  ``curve`` is the content of fold_curve.json.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes

    from ..linear.charts import ChartVl

__all__ = ["plot_region", "MEASURED_L03"]

#: the paper's measurement at the rig, l = 0.3 m: the tyre temperature and the belt
#: current rise over this speed range (m/s)
MEASURED_L03 = (0.25, 0.6)


def _rows(curve: dict[str, Any]) -> tuple[str, list[dict[str, Any]]]:
    par = curve["parameter"]
    pts = sorted((p for p in curve["points"] if p.get("fold_v") is not None),
                 key=lambda p: p[par])
    return par, pts


def plot_region(curve: dict[str, Any], ax: Axes | None = None, chart: ChartVl | None = None,
                title: str | None = None) -> Axes:
    """The region plot (module docstring); returns the axes."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from .charts import plot_chart_vl
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 6.5))
    from .labels import axis_label, set_label
    par, pts = _rows(curve)
    handles: list[Artist] = []
    if chart is not None and par == "l":
        plot_chart_vl(chart, ax)
        first = ax.get_legend()
        assert first is not None          # plot_chart_vl draws its legend
        first.set_title("linear chart, Fig. 8a (eq. (14))", prop={"size": 7})  # type: ignore[arg-type]  # matplotlib takes a dict
        ax.add_artist(first)
    else:
        allp = sorted(curve["points"], key=lambda p: p[par])
        for k in range(2):
            ys = [p[par] for p in allp if len(p.get("hopf_v_linear") or []) > k]
            xs = [p["hopf_v_linear"][k] for p in allp if len(p.get("hopf_v_linear") or []) > k]
            ax.plot(xs, ys, "k.-", lw=0.8, ms=3)
        handles.append(Line2D([], [], color="k", marker=".", lw=0.8,
                              label="Hopf points of rolling, eq. (14)"))
    if pts:
        y = np.array([p[par] for p in pts])
        fold = np.array([p["fold_v"] for p in pts])
        rng = np.array([p["micro_shimmy_v_range"] for p in pts], dtype=float)
        ax.fill_betweenx(y, rng[:, 0], rng[:, 1], color="tab:blue", alpha=0.18, lw=0,
                         zorder=1)
        handles.append(Patch(fc="tab:blue", alpha=0.18,
                             label="stable micro-shimmy exists (fold to upper Hopf point)"))
        co = [(p[par], p["coexistence_v_range"]) for p in pts if p.get("coexistence_v_range")]
        if co:
            cy = np.array([c[0] for c in co])
            cr = np.array([c[1] for c in co], dtype=float)
            ax.fill_betweenx(cy, cr[:, 0], cr[:, 1], facecolor="none", edgecolor="tab:purple",
                             hatch="////", lw=0, zorder=2)
            handles.append(Patch(fc="none", ec="tab:purple", hatch="////",
                                 label="coexistence with stable rolling (fold to lower "
                                       "Hopf point)"))
        n_run = curve.get("n_run", pts[0].get("n_run"))
        ax.plot(fold, y, "-o", color="tab:blue", ms=4, lw=1.5, zorder=5)
        handles.append(Line2D([], [], color="tab:blue", marker="o", ms=4,
                              label=f"fold of periodic orbits, n = {n_run}"))
        conv = [(p[par], p["fold_v_converged"], p["fold_v_uncertainty"]) for p in pts
                if p.get("fold_v_converged") is not None]
        if conv:
            c = np.array(conv)
            ax.errorbar(c[:, 1], c[:, 0], xerr=c[:, 2], fmt="s", color="tab:green", ms=4,
                        capsize=3, mfc="white", zorder=6)
            handles.append(Line2D([], [], color="tab:green", marker="s", mfc="white", ms=4,
                                  ls="none", label="fold, mesh limit (+- uncertainty)"))
        hx, hy = [], []
        for p in pts:
            for h in p.get("hopf_v_sliding") or []:
                hx.append(h)
                hy.append(p[par])
        if hx:
            ax.plot(hx, hy, "x", color="tab:red", ms=6, mew=1.5, zorder=6)
            handles.append(Line2D([], [], color="tab:red", marker="x", ls="none", mew=1.5,
                                  label=f"Hopf points with sliding, n = {n_run}"))
    # the paper's measurement belongs to its rig only (it was drawn for every --params)
    if par == "l" and set_label(curve.get("params") or {}, ignore=("v", "l")) == \
            "rig of Table 2":
        lo, hi = MEASURED_L03
        ax.plot([lo, hi], [0.3, 0.3], "-", color="tab:orange", lw=4, alpha=0.9,
                solid_capstyle="butt", zorder=7)
        ax.plot([lo, hi], [0.3, 0.3], "|", color="tab:orange", ms=14, mew=2, zorder=7)
        handles.append(Line2D([], [], color="tab:orange", lw=4,
                              label=f"measured at l = 0.3 m (paper): {lo:g}-{hi:g} m/s"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.92)
    ax.set_xlabel("towing speed v [m/s]")
    ax.set_ylabel(axis_label(par))          # "[SI]" stood there for most parameters
    if title:
        ax.set_title(title, fontsize=9)
    return ax
