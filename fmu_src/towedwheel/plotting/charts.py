"""Stability charts as in the paper's Figs. 2-4, 3 (lower panel) and 8a-b.

Conventions of the paper kept: stable domains shaded, boundaries thick, the number of
unstable characteristic roots written (encircled) in each domain, long-caster
asymptotes dashed, a logarithmic L axis above a threshold (linear below, so that the
short and pushed casters L <= 1 stay readable).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..linear.dsubdivision import L_to_u, u_to_L  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..linear.charts import ChartVl, ChartVL

__all__ = ["plot_chart_VL", "plot_chart_vl", "plot_vcr", "plot_rightmost_vs_v",
           "set_linlog_yaxis", "save"]


def set_linlog_yaxis(ax: Axes, L_log: float, L_range: tuple[float, float]) -> None:
    """y axis linear up to L_log, logarithmic above (the map is C1 at L_log)."""
    ax.set_yscale("function", functions=(lambda y: L_to_u(y, L_log),
                                         lambda u: u_to_L(u, L_log)))
    ax.set_ylim(*L_range)
    # linear ticks no closer than 1/16 of the axis height (in the axis coordinate u)
    span = L_to_u(L_range[1], L_log) - L_to_u(L_range[0], L_log)
    step = next(st for st in (1, 2, 5, 10, 20) if st >= span / 16.0)
    lo = math.ceil(L_range[0] / step) * step
    ticks: list[float] = [int(round(t)) for t in np.arange(lo, min(L_log, L_range[1]) + 1e-9, step)]
    if L_range[0] <= 1 <= min(L_log, L_range[1]) and 1 not in ticks and step <= 2:
        ticks.append(1)                      # L = 1: contact patch edge, worth a tick
    ticks += [t for t in (10, 20, 50, 100, 200, 500, 1000)
              if L_log < t <= L_range[1] or (t == L_log and t not in ticks)]
    if L_log not in ticks and L_log <= L_range[1]:
        ticks.append(L_log)
    ax.set_yticks(sorted(set(ticks)))
    ax.axhline(L_log, color="0.85", lw=0.6, zorder=0)


def _labels(ax: Axes, labels: list[tuple[int, int, int]], xs: np.ndarray, ys: np.ndarray,
            min_px: float = 16.0) -> None:
    """The circled counts; a label closer than ``min_px`` (display pixels, after the
    axes' scales are set) to one already drawn is left out, so that the counts of
    narrow domains crowding together (fig2 near L = 1-2) do not overlap."""
    placed: list[np.ndarray] = []
    box = ax.get_window_extent()
    inward = 9.0        # display pixels: a circled count is about 16 px wide
    for i, j, val in labels:
        pos = ax.transData.transform((xs[j], ys[i]))
        # a count on the grid's edge row or column moved inside the frame (fig8a's first
        # row is l = l_min, the axis' edge: its circle was cut in half)
        pos = np.array([min(max(pos[0], box.x0 + inward), box.x1 - inward),
                        min(max(pos[1], box.y0 + inward), box.y1 - inward)])
        if any(np.hypot(*(pos - q)) < min_px for q in placed):
            continue
        placed.append(pos)
        x, y = ax.transData.inverted().transform(pos)
        ax.annotate(str(val), (x, y), ha="center", va="center", fontsize=8,
                    bbox=dict(boxstyle="circle,pad=0.25", fc="white", ec="k", lw=0.6),
                    zorder=6)


def _legend(ax: Axes, *, undamped: bool = False, sn: bool = False, asymptotes: Any = None,
            L1: bool = False, est: bool = False, l1_label: str = "L = 1 + Sigma",
            rig: Any = None, marks: Any = ()) -> None:
    """One legend entry per line type drawn, the shading and the circled counts."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    h = [Patch(fc="0.85", ec="none", label="stable (no root with Re > 0)"),
         Line2D([], [], ls="none", marker="o", ms=8, mfc="white", mec="k",
                label="circled: number of unstable roots"),
         Line2D([], [], ls="none", marker=".", color="k", label="Hopf boundary")]
    if undamped:
        h.append(Line2D([], [], ls="none", marker=".", color="0.45",
                        label="Hopf boundary, undamped"))
    if sn:
        h.append(Line2D([], [], ls="none", marker=".", color="tab:blue",
                        label="saddle-node line (lambda = 0)"))
    if asymptotes:
        h.append(Line2D([], [], ls="--", color="tab:red", label=asymptotes))
    if est:
        h.append(Line2D([], [], ls="--", color="tab:red", label="estimates, eq. (17)"))
    if L1:
        h.append(Line2D([], [], ls=":", color="tab:green", label=l1_label))
    if rig:
        h.append(Line2D([], [], ls="-.", color="tab:purple", label=rig))
    if marks:
        h.append(Line2D([], [], ls="none", marker="x", color="tab:red", mew=2,
                        label="parameter point " + ", ".join(marks)))
    ax.legend(handles=h, fontsize=6.5, loc="upper right", framealpha=0.9)


def boundary_shading(xs: np.ndarray, us: np.ndarray, stable: np.ndarray, bx: np.ndarray,
                     bu: np.ndarray, x_range: tuple[float, float], u_range: tuple[float, float],
                     n: tuple[int, int] = (640, 560), width: int = 2
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stable/unstable on a fine raster whose domains follow the boundary points.

    ``stable`` is the certified grid (rows: ``us``, columns: ``xs``); ``bx``, ``bu`` the
    boundary points (Hopf, saddle-node), all in plot coordinates.  The raster pixels
    within ``width`` pixels of a boundary point are walls; every grid point seeds its
    value at its pixel and the values spread pixel by pixel around the walls (a
    geodesic Voronoi partition), so a pixel takes the value of the nearest grid point it
    can reach without crossing a boundary.  Where the boundary has a gap the two sides
    mix only near the gap; pixels no seed reaches take the nearest grid point's value.
    Returns (x, u, values) for contourf.
    """
    from scipy import ndimage

    nx, nu = n
    X = np.linspace(x_range[0], x_range[1], nx)
    U = np.linspace(u_range[0], u_range[1], nu)
    jx = np.clip(np.searchsorted(xs, X), 1, len(xs) - 1)
    jx -= (X - xs[jx - 1]) < (xs[jx] - X)
    ju = np.clip(np.searchsorted(us, U), 1, len(us) - 1)
    ju -= (U - us[ju - 1]) < (us[ju] - U)
    near = stable[np.ix_(ju, jx)].astype(np.int8) + 1          # 1 unstable, 2 stable
    wall = np.zeros((nu, nx), dtype=bool)
    ok = np.isfinite(bx) & np.isfinite(bu)
    px = np.round((np.asarray(bx)[ok] - x_range[0]) / (x_range[1] - x_range[0]) * (nx - 1))
    pu = np.round((np.asarray(bu)[ok] - u_range[0]) / (u_range[1] - u_range[0]) * (nu - 1))
    inside = (px >= 0) & (px < nx) & (pu >= 0) & (pu < nu)
    wall[pu[inside].astype(int), px[inside].astype(int)] = True
    wall = ndimage.binary_dilation(wall, iterations=width)
    val = np.zeros((nu, nx), dtype=np.int8)                     # 0: not reached yet
    gi = np.round((us - u_range[0]) / (u_range[1] - u_range[0]) * (nu - 1)).astype(int)
    gj = np.round((xs - x_range[0]) / (x_range[1] - x_range[0]) * (nx - 1)).astype(int)
    okg = (gi >= 0) & (gi < nu)
    okj = (gj >= 0) & (gj < nx)
    seeds = (stable.astype(np.int8) + 1)[np.ix_(okg, okj)]
    GI, GJ = np.meshgrid(gi[okg], gj[okj], indexing="ij")
    free = ~wall[GI, GJ]
    val[GI[free], GJ[free]] = seeds[free]
    for _ in range(nx + nu):                                   # spread around the walls
        todo = (val == 0) & ~wall
        if not todo.any():
            break
        grown = val.copy()
        for sh, ax_ in ((1, 0), (-1, 0), (1, 1), (-1, 1)):
            nb = np.roll(val, sh, axis=ax_)
            # no wrap-around at the raster's edges
            if ax_ == 0:
                nb[0 if sh == 1 else -1, :] = 0
            else:
                nb[:, 0 if sh == 1 else -1] = 0
            take = todo & (grown == 0) & (nb > 0)
            grown[take] = nb[take]
        if np.array_equal(grown, val):
            break
        val = grown
    val = np.where(val == 0, near, val)                         # unreached: nearest grid
    # wall pixels: the value of the nearest non-wall pixel
    idx = ndimage.distance_transform_edt(wall, return_distances=False, return_indices=True)
    val = val[idx[0], idx[1]]
    return X, U, (val == 2).astype(float)


def plot_chart_VL(ch: ChartVL, ax: Axes | None = None, title: str | None = None) -> Axes:
    """One (V, L) chart: shading from the certified counts, boundaries, asymptotes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    stable = ch.counts == 0
    bV = np.concatenate([ch.hopf.V, ch.sn_V]) if len(ch.hopf) else np.asarray(ch.sn_V)
    bL = np.concatenate([ch.hopf.L, ch.sn_L]) if len(ch.hopf) else np.asarray(ch.sn_L)
    u_rng = (float(L_to_u(ch.L_range[0], ch.L_log)), float(L_to_u(ch.L_range[1], ch.L_log)))
    X, U, val = boundary_shading(ch.grid_V, np.asarray(L_to_u(ch.grid_L, ch.L_log)),
                                 stable, bV, np.asarray(L_to_u(bL, ch.L_log)),
                                 ch.V_range, u_rng)
    ax.contourf(X, u_to_L(U, ch.L_log), val, levels=[0.5, 1.5], colors=["0.85"], zorder=0)
    if ch.hopf_undamped is not None and len(ch.hopf_undamped):
        ax.plot(ch.hopf_undamped.V, ch.hopf_undamped.L, ",", color="0.45", zorder=2)
    if len(ch.hopf):
        # boundary points beyond the paper's omega <= 8 pi (fig2's narrow islands at small
        # V) as single pixels: drawn, but not as a solid blob where the islands crowd
        hi = np.asarray(ch.hopf.omega) > 8 * math.pi + 1e-9
        ax.plot(ch.hopf.V[~hi], ch.hopf.L[~hi], ".", ms=1.2, color="k", zorder=3)
        if hi.any():
            ax.plot(ch.hopf.V[hi], ch.hopf.L[hi], ",", color="0.25", zorder=3)
    if ch.sn_V.size:
        ax.plot(ch.sn_V, ch.sn_L, ".", ms=1.2, color="tab:blue", zorder=3)
    for Vc in ch.asymptotes_undamped:
        ax.axvline(Vc, ls="--", color="tab:red", lw=0.9, zorder=4)
    ax.axhline(1.0 + ch.Sigma, ls=":", color="tab:green", lw=1.0, zorder=4)
    set_linlog_yaxis(ax, ch.L_log, ch.L_range)
    ax.set_xlim(*ch.V_range)
    _labels(ax, ch.labels, ch.grid_V, ch.grid_L)        # after the scales: pixel spacing
    # the long-caster asymptotes are eq. (16)'s V = 1/(2 j pi) only for Sigma = 0; at
    # Sigma > 0 they are the islands' V_cr, located numerically (undamped string)
    asym = None
    if len(ch.asymptotes_undamped):
        asym = ("asymptotes V = 1/(2 j pi), eq. (16)" if ch.Sigma == 0.0 else
                "long-caster asymptotes V_cr (islands' edges as L -> inf, numerical)")
    _legend(ax, undamped=ch.hopf_undamped is not None and len(ch.hopf_undamped) > 0,
            sn=bool(ch.sn_V.size), asymptotes=asym, L1=True, marks=tuple(ch.marks))
    for name, (V, L) in ch.marks.items():
        ax.plot([V], [L], "x", color="tab:red", ms=8, mew=2, zorder=7)
        ax.annotate(name, (V, L), xytext=(5, 5), textcoords="offset points", color="tab:red")
    ax.set_xlabel("V")
    ax.set_ylabel("L")
    ax.set_title(title or f"Sigma = {ch.Sigma:g}, zeta = {ch.zeta:g}, B = {ch.B:g}",
                 fontsize=9)
    return ax


def plot_chart_vl(ch: ChartVl, ax: Axes | None = None, title: str | None = None,
                  rig_l: float | None = 0.3) -> Axes:
    """Fig. 8a: the rig's chart in (v, l) with the eq. (17) asymptotes dashed and the
    caster length of the rig's sweeps (``rig_l``, m; None: not drawn)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    X, Y, val = boundary_shading(ch.grid_v, ch.grid_l, ch.counts == 0,
                                 np.asarray(ch.hopf["v"]), np.asarray(ch.hopf["l"]),
                                 ch.v_range, ch.l_range)
    ax.contourf(X, Y, val, levels=[0.5, 1.5], colors=["0.85"], zorder=0)
    ax.plot(ch.hopf["v"], ch.hopf["l"], ".", ms=1.2, color="k", zorder=3)
    e = ch.estimate
    ax.plot(e["v_lo"], e["l"], "--", color="tab:red", lw=0.9)
    ax.plot(e["v_hi"], e["l"], "--", color="tab:red", lw=0.9)
    # the islands start above L = 1 + Sigma, i.e. l = (a + sigma): its own line type
    ax.axhline(e["l_min"], ls=":", color="tab:green", lw=1.0)
    ax.set_xlim(*ch.v_range)
    ax.set_ylim(*ch.l_range)
    rig = None
    from .labels import set_label
    # the sweeps' line belongs to the paper's rig (it was drawn for every --params)
    b0 = ch.base
    is_rig = set_label({k: getattr(b0, k) for k in b0.__dataclass_fields__},
                       ignore=("v", "l")) == "rig of Table 2"
    if rig_l is not None and is_rig and ch.l_range[0] <= rig_l <= ch.l_range[1]:
        ax.axhline(rig_l, ls="-.", color="tab:purple", lw=1.0, zorder=5)
        rig = f"l = {rig_l:g} m: the rig's speed sweeps (Figs. 8b-e)"
    _labels(ax, ch.labels, ch.grid_v, ch.grid_l)
    _legend(ax, est=True, L1=True,
            l1_label=f"l = a + sigma = {e['l_min']:.3g} m (L = 1 + Sigma)", rig=rig)
    ax.set_xlabel("v [m/s]")
    ax.set_ylabel("l [m]")
    b = ch.base
    ax.set_title(title or f"stability in (v, l): a = {b.a:g} m, sigma = {b.sigma:g} m, "
                          f"k = {b.k:g} N/m^2,\nb = {b.b:g} N s/m^2, J_A = {b.J_A:g} kg m^2, "
                          f"b_t = {b.b_t:g} N m s/rad", fontsize=8)
    return ax


def plot_vcr(Sigmas: Any, Vcr: Any, ax: Axes | None = None) -> Axes:
    """Fig. 3, lower panel: V_cr of the first long-caster island against Sigma.

    Sigma on a logarithmic axis; the value at Sigma = 0 (the brush limit) cannot sit on
    it and is drawn as a marker at the left edge, labelled as such."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.8))
    S = np.asarray(Sigmas, dtype=float)
    V = np.asarray(Vcr, dtype=float)
    pos = S > 0
    ax.plot(S[pos], V[pos], "k-", label="V_cr(Sigma), first island")
    ax.set_xscale("log")
    if np.any(~pos):
        x0 = S[pos].min() / 1.6 if pos.any() else 1e-2
        ax.plot([x0], [V[~pos][0]], "ko", mfc="white",
                label=f"Sigma = 0 (left edge): V_cr = {V[~pos][0]:.4f}")
        ax.set_xlim(left=x0 / 1.3)
    ax.axhline(1 / math.pi, ls="--", color="tab:red", lw=0.9, label="1/pi (Sigma -> inf)")
    ax.axhline(1 / (2 * math.pi), ls=":", color="tab:blue", lw=0.9,
               label="1/(2 pi), eq. (16) (Sigma = 0)")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, max(hi, 1.04 / math.pi))   # keep the 1/pi line inside the frame
    ax.set_xlabel("Sigma = sigma/a (log scale)")
    ax.set_ylabel("V_cr = v_cr/(2 a omega_n)")
    # the point of the curve: the undamped long-caster limit (B drops out there)
    ax.set_title("first long-caster island: L -> inf, zeta = 0 (B drops out)", fontsize=9)
    # below the axes: inside, it hid the 1/pi line (upper left) or the 1/(2 pi) one
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2)
    return ax


def plot_rightmost_vs_v(v: Any, re: Any, ax: Axes | None = None, unit: str = "1/s") -> Axes:
    """Fig. 8b: real part of the rightmost root against the towing speed."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3))
    ax.plot(v, re, "k-")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("v [m/s]")
    ax.set_ylabel(f"Re lambda [{unit}]")
    return ax


def save(fig: Figure, path: Any) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
