"""Stability-chart data: boundaries, asymptotes and n_unstable in every domain.

A chart is the D-subdivision (``dsubdivision``) plus a grid of certified root counts
(``roots.n_unstable``) from which every domain gets its number of unstable roots (the
encircled numbers of the paper's Figs. 2-4) and the stable domains their shading.
Grid points that fall on a boundary within rounding get -1.

Presets reproduce the paper's figures: Fig. 2 (Sigma = 0, zeta = 0, omega in [0, 8 pi],
log L above 5), Fig. 3 (several Sigma, undamped, log L above 10), Fig. 4 (Sigma = 2,
several zeta, point M, log L above 10).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

import numpy as np

from ..params import DimensionlessParams, TowedWheelParams
from .dsubdivision import (HopfPoints, L_to_u, u_to_L, dimensionless_along_l,
                           hopf_points_VL, hopf_points_vl, long_caster_asymptotes,
                           saddle_node_L)
from .roots import RootOnContourError, n_unstable

__all__ = ["ChartVL", "chart_VL", "count_grid", "label_domains", "ChartVl", "chart_vl",
           "PRESETS"]


def _count_one(args: tuple[float, float, float, float, float]) -> int:
    V, L, S, z, B = args
    try:
        return n_unstable(DimensionlessParams(V=V, L=L, Sigma=S, zeta=z, B=B))
    except RootOnContourError:
        return -1


def count_grid(points: Iterable[tuple[float, float, float, float, float]],
               mapper: Callable[[Callable[[Any], Any], list[Any]], Iterable[Any]] | None = None) -> np.ndarray:
    """n_unstable at each (V, L, Sigma, zeta, B); ``mapper`` may parallelise (map-like)."""
    pts = list(points)
    m = map if mapper is None else mapper
    return np.array(list(m(_count_one, pts)), dtype=int)


def label_domains(counts: np.ndarray, min_cells: int = 4) -> list[tuple[int, int, int]]:
    """For each connected domain of equal count: (i, j, count) of its most interior cell."""
    from scipy import ndimage

    out = []
    for val in np.unique(counts):
        if val < 0:
            continue
        lab, n = ndimage.label(counts == val)
        if n == 0:
            continue
        dist = ndimage.distance_transform_edt(np.pad(lab > 0, 1))[1:-1, 1:-1]
        for k in range(1, n + 1):
            mask = lab == k
            if mask.sum() < min_cells:
                continue
            d = np.where(mask, dist, -1)
            i, j = np.unravel_index(np.argmax(d), d.shape)
            out.append((int(i), int(j), int(val)))
    return out


@dataclass
class ChartVL:
    """A stability chart in the (V, L) plane."""

    Sigma: float
    zeta: float
    B: float
    L_log: float
    V_range: tuple[Any, ...]
    L_range: tuple[Any, ...]
    hopf: HopfPoints
    hopf_undamped: HopfPoints | None
    sn_V: np.ndarray
    sn_L: np.ndarray
    asymptotes: np.ndarray            # V_cr of the long-caster asymptotes (this zeta)
    asymptotes_undamped: np.ndarray
    grid_V: np.ndarray
    grid_L: np.ndarray
    counts: np.ndarray                # shape (len(grid_L), len(grid_V))
    labels: list[Any] = field(default_factory=list)
    marks: dict[str, Any] = field(default_factory=dict)


def chart_VL(Sigma: float, zeta: float = 0.0, B: float = 0.0, *,
             omega_max: float = 8 * math.pi,
             V_range: tuple[float, float] = (0.0, 0.6),
             L_range: tuple[float, float] = (-1.0, 100.0), L_log: float = 5.0,
             n_grid: tuple[int, int] = (72, 60), mapper: Callable[[Callable[[Any], Any], list[Any]], Iterable[Any]] | None = None,
             n_omega: int = 1600, n_L: int = 700,
             marks: dict[str, Any] | None = None, asymptotes_omega_max: float | None = None) -> ChartVL:
    """Boundaries, asymptotes and domain counts of one (V, L) chart (the asymptotes drawn
    up to ``asymptotes_omega_max``, default ``omega_max``)."""
    hopf = hopf_points_VL(Sigma, zeta, B, omega_max=omega_max, L_range=L_range,
                          V_max=V_range[1], L_log=L_log, n_omega=n_omega, n_L=n_L)
    und = None
    if zeta > 0 or B > 0:
        und = hopf_points_VL(Sigma, 0.0, 0.0, omega_max=omega_max, L_range=L_range,
                             V_max=V_range[1], L_log=L_log, n_omega=n_omega, n_L=n_L)
    sn_V = np.linspace(V_range[1] / 400, V_range[1], 400)
    snL = saddle_node_L(sn_V, Sigma, zeta, B)
    sv, sl = [], []
    for Vi, Ls in zip(sn_V, snL):
        for Li in Ls:
            if L_range[0] <= Li <= L_range[1]:
                sv.append(Vi)
                sl.append(Li)
    om_a = omega_max if asymptotes_omega_max is None else asymptotes_omega_max
    asy, _ = long_caster_asymptotes(Sigma, zeta, omega_max=om_a)
    asy0, _ = long_caster_asymptotes(Sigma, 0.0, omega_max=om_a) if zeta > 0 else (asy, None)
    nV, nL = n_grid
    gV = np.linspace(V_range[1] / nV, V_range[1], nV) - 0.5 * V_range[1] / nV
    gV = np.maximum(gV, V_range[1] * 1e-3)
    u = np.linspace(L_to_u(L_range[0], L_log), L_to_u(L_range[1], L_log), nL + 1)
    gL = u_to_L(0.5 * (u[:-1] + u[1:]), L_log)
    pts = [(float(V), float(L), Sigma, zeta, B) for L in gL for V in gV]
    counts = count_grid(pts, mapper).reshape(nL, nV)
    return ChartVL(Sigma=Sigma, zeta=zeta, B=B, L_log=L_log, V_range=tuple(V_range),
                   L_range=tuple(L_range), hopf=hopf, hopf_undamped=und,
                   sn_V=np.array(sv), sn_L=np.array(sl),
                   asymptotes=asy[asy <= V_range[1]],
                   asymptotes_undamped=asy0[asy0 <= V_range[1]],
                   grid_V=gV, grid_L=gL, counts=counts, labels=label_domains(counts),
                   marks=dict(marks or {}))


@dataclass
class ChartVl:
    """A stability chart of a rig in the dimensional (v, l) plane (Fig. 8a)."""

    base: TowedWheelParams
    v_range: tuple[Any, ...]
    l_range: tuple[Any, ...]
    hopf: dict[str, Any]
    estimate: dict[str, Any]          # eq. (17) lines: v_lo(l), v_hi(l), l_min
    grid_v: np.ndarray
    grid_l: np.ndarray
    counts: np.ndarray
    labels: list[Any] = field(default_factory=list)


def chart_vl(base: TowedWheelParams, *, v_range: tuple[float, float] = (0.0, 1.2),
             l_range: tuple[float, float] = (0.01, 1.0), n_grid: tuple[int, int] = (60, 50),
             mapper: Callable[[Callable[[Any], Any], list[Any]], Iterable[Any]] | None = None, omega_max: float = 60.0) -> ChartVl:
    """Fig. 8a: D-subdivision of the rig ``base`` in (v, l), with the eq. (17) asymptotes."""
    from .estimates import island_estimate

    hopf = hopf_points_vl(base, l_range=l_range, v_max=v_range[1], omega_max=omega_max)
    ls = np.linspace(l_range[0], l_range[1], 200)
    est = [island_estimate(base.replace(l=float(l))) for l in ls]
    estimate = {"l": ls, "v_lo": np.array([e["v_lo"] for e in est]),
                "v_hi": np.array([e["v_hi"] for e in est]), "l_min": base.a + base.sigma}
    nv, nl = n_grid
    gv = np.linspace(v_range[1] / nv, v_range[1], nv) - 0.5 * v_range[1] / nv
    gv = np.maximum(gv, v_range[1] * 1e-3)
    gl = np.linspace(l_range[0], l_range[1], nl)
    dl = dimensionless_along_l(base, gl)
    pts = []
    for i, l in enumerate(gl):
        for v in gv:
            V = v / (2.0 * base.a * dl["omega_n"][i])
            pts.append((float(V), float(dl["L"][i]), float(dl["Sigma"][i]),
                        float(dl["zeta"][i]), float(dl["B"][i])))
    counts = count_grid(pts, mapper).reshape(nl, nv)
    return ChartVl(base=base, v_range=tuple(v_range), l_range=tuple(l_range), hopf=hopf,
                   estimate=estimate, grid_v=gv, grid_l=gl, counts=counts,
                   labels=label_domains(counts))


# Figure presets: name -> list[Any] of chart_VL keyword sets (one per panel)
PRESETS: dict[str, list[dict[str, Any]]] = {
    # fig2: the paper scans omega <= 8 pi; its narrower islands at V < 0.04 cross at
    # higher frequencies (island j near V = 1/(2 j pi) at omega ~ 2 j pi) and would show
    # only as certified cells without boundaries.  Scanned to 40 pi (j <= 20, V >= 0.008;
    # the extra points drawn as single pixels), the asymptotes of (16) to 8 pi as the paper.
    "fig2": [dict(Sigma=0.0, zeta=0.0, B=0.0, omega_max=40 * math.pi, n_omega=8000,
                  V_range=(0.0, 0.5), L_range=(-1.0, 100.0), L_log=5.0,
                  asymptotes_omega_max=8 * math.pi)],
    "fig3": [dict(Sigma=S, zeta=0.0, B=0.0, omega_max=8 * math.pi, V_range=(0.0, 1.0),
                  L_range=(-1.0, 300.0), L_log=10.0) for S in (0.5, 1.0, 2.0, 4.0)],
    # point M (V = 0.3, L = 5) has zeta = 0.01: marked in that panel only
    "fig4": [dict(Sigma=2.0, zeta=z, B=0.0, omega_max=8 * math.pi, V_range=(0.0, 1.0),
                  L_range=(-1.0, 300.0), L_log=10.0,
                  marks={"M": (0.3, 5.0)} if z == 0.01 else {})
             for z in (0.002, 0.01, 0.03, 0.1)],
}
