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

from ..errors import ParameterError
from ..fields import Range, check_number, field_map
from ..params import SPEED_MAX, DimensionlessParams, TowedWheelParams
from .dsubdivision import (OMEGA_MAX_RANGE, HopfPoints, L_to_u, u_to_L, dimensionless_along_l,
                           hopf_points_VL, hopf_points_vl, long_caster_asymptotes,
                           saddle_node_L)
from .roots import RootOnContourError, n_unstable

__all__ = ["ChartVL", "chart_VL", "count_grid", "label_domains", "ChartVl", "chart_vl",
           "PRESETS", "GRID_RANGE", "OMEGA_MAX_RANGE", "check_grid", "check_chart_VL",
           "check_chart_vl"]

#: cells of a chart's grid of certified root counts along each axis (a chart of
#: 1000 x 1000 counts takes hours; 0 divided by zero, a negative count was a traceback)
GRID_RANGE = Range(1, 1000)


def check_grid(n_grid: Any, name: str = "n_grid") -> tuple[int, int]:
    """A chart's grid (NV, NL): two integers, each in GRID_RANGE; else a ParameterError."""
    ok = (isinstance(n_grid, (tuple, list)) and len(n_grid) == 2
          and all(isinstance(k, (int, np.integer)) and not isinstance(k, bool)
                  and GRID_RANGE.contains(float(k)) for k in n_grid))
    if not ok:
        raise ParameterError(f"{name} = {n_grid!r} is out of range: the grid of certified "
                             f"root counts must be two integers (NV, NL), each in "
                             f"{GRID_RANGE}")
    return int(n_grid[0]), int(n_grid[1])


def check_chart_VL(V_max: float, L_range: tuple[float, float], L_log: float,
                   omega_max: float, n_grid: Any = (72, 60)) -> None:
    """The axes and grids of a (V, L) chart, before any work: V_max and L in the ranges
    of DimensionlessParams (V > 0, |L| <= 1e6), L_min < L_max, L_log > 0, omega_max in
    OMEGA_MAX_RANGE; a ParameterError names the value and its range."""
    dl = field_map(DimensionlessParams)
    check_number("chart value", "V_max", "the largest V of the chart", V_max,
                 dl["V"].metadata["range"])
    for name, val in (("L_min", L_range[0]), ("L_max", L_range[1])):
        check_number("chart value", name, "a caster length L = l/a of the chart", val,
                     dl["L"].metadata["range"])
    if not L_range[1] > L_range[0]:
        raise ParameterError(f"chart values 'L_min' = {L_range[0]:g} and 'L_max' = "
                             f"{L_range[1]:g}: L_max must be larger than L_min")
    check_number("chart value", "L_log", "the L above which the axis is logarithmic",
                 L_log, Range(0.0, dl["L"].metadata["range"].hi, lo_open=True))
    check_number("chart value", "omega_max", "the largest frequency scanned", omega_max,
                 OMEGA_MAX_RANGE)
    check_grid(n_grid)


def check_chart_vl(v_max: float, l_range: tuple[float, float], n_grid: Any = (60, 50)) -> None:
    """The axes and grid of a dimensional (v, l) chart: v_max in (0, SPEED_MAX], l_max
    above l_min and within the caster lengths of TowedWheelParams."""
    check_number("chart value", "v_max", "the largest v of the chart, m/s", v_max,
                 Range(0.0, SPEED_MAX, lo_open=True))
    lr = field_map(TowedWheelParams)["l"].metadata["range"]
    check_number("chart value", "l_max", "the largest l of the chart, m", l_range[1],
                 Range(l_range[0], lr.hi, lo_open=True))
    check_grid(n_grid)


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
    check_chart_VL(V_range[1], L_range, L_log, omega_max, n_grid)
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
    check_chart_vl(v_range[1], l_range, n_grid)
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
