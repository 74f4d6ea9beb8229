"""Estimates (17), (23) and the chart data (domain counts, labels)."""

import math

import numpy as np
import pytest

from towedwheel.linear.charts import chart_VL, chart_vl, label_domains
from towedwheel.linear.estimates import (island_estimate, island_estimate_dimensionless,
                                         island_estimate_eq23)
from towedwheel.params import load_params


def test_eq17_equals_eq23(table2_path):
    p = load_params(table2_path)
    e17, e23 = island_estimate(p), island_estimate_eq23(p)
    assert e17["v_lo"] == pytest.approx(e23["v_lo"], rel=1e-14)
    assert e17["v_hi"] == pytest.approx(e23["v_hi"], rel=1e-14)
    assert e17["l_min"] == pytest.approx(p.a + p.sigma)
    d = island_estimate_dimensionless(p.sigma / p.a)
    assert d["V_lo"] == pytest.approx(1 / (2 * math.pi)) and d["V_hi"] == pytest.approx(1 / math.pi)
    # eq. (17) is dimensionally the V band 1/(2 pi) .. 1/pi
    assert e17["v_lo"] / (2 * p.a * p.omega_n) == pytest.approx(1 / (2 * math.pi))


def test_label_domains():
    c = np.zeros((10, 10), dtype=int)
    c[2:6, 2:6] = 2
    labs = label_domains(c)
    assert sorted(v for _, _, v in labs) == [0, 2]
    i, j, v = [l for l in labs if l[2] == 2][0]
    assert c[i, j] == 2


def test_fig4_panel_counts_M_inside_island():
    ch = chart_VL(Sigma=2.0, zeta=0.01, B=0.0, V_range=(0.0, 1.0), L_range=(-1.0, 50.0),
                  L_log=10.0, n_grid=(25, 20), n_omega=400, n_L=200, marks={"M": (0.3, 5.0)})
    assert set(np.unique(ch.counts)) >= {0, 2}
    j = np.argmin(np.abs(ch.grid_V - 0.3))
    i = np.argmin(np.abs(ch.grid_L - 5.0))
    assert ch.counts[i, j] == 2                        # M lies in an unstable island
    assert len(ch.hopf) > 100
    assert any(v == 2 for _, _, v in ch.labels) and any(v == 0 for _, _, v in ch.labels)


def test_fig8a_chart_small(table2_path):
    ch = chart_vl(load_params(table2_path), v_range=(0.0, 1.0), l_range=(0.05, 0.6),
                  n_grid=(20, 12))
    assert ch.hopf["v"].size > 50 and ch.counts.shape == (12, 20)
    assert ch.counts.max() >= 2


def test_shading_follows_the_boundary_not_the_grid():
    """A disc of instability on a 20 x 20 grid with its boundary points: the raster
    shading errs only along the boundary's pixel band, the nearest-grid shading along a
    half-cell band; with a gap in the boundary the sides mix only near the gap, still
    better than the grid (measured: 0.08 %, 0.20 % with the gap, grid 1.9 %)."""
    from towedwheel.plotting.charts import boundary_shading
    xs = us = (np.arange(20) + 0.5) / 20
    inside = lambda x, u: (x - 0.5) ** 2 + (u - 0.5) ** 2 < 0.3 ** 2  # noqa: E731
    stable = ~inside(xs[None, :], us[:, None])
    th = np.linspace(0, 2 * np.pi, 4000)
    bx, bu = 0.5 + 0.3 * np.cos(th), 0.5 + 0.3 * np.sin(th)
    X, U, val = boundary_shading(xs, us, stable, bx, bu, (0, 1), (0, 1), n=(400, 400))
    truth = ~inside(X[None, :], U[:, None])
    err = np.mean((val > 0.5) != truth)
    jx = np.abs(X[:, None] - xs[None, :]).argmin(1)
    ju = np.abs(U[:, None] - us[None, :]).argmin(1)
    err_grid = np.mean(stable[np.ix_(ju, jx)] != truth)
    # band of ~1 pixel (1/400) along a circumference 1.88: ~0.5 % of the area; the grid's
    # half cell (1/40) band: ~3 %; assert a clear factor, not the exact numbers
    assert err < 0.01 and err < 0.3 * err_grid, (err, err_grid)
    gap = (th > 0.3) & (th < 6.0)                 # a wide gap joins inside and outside
    _, _, val2 = boundary_shading(xs, us, stable, bx[gap], bu[gap], (0, 1), (0, 1),
                                  n=(400, 400))
    err2 = np.mean((val2 > 0.5) != truth)
    assert err2 < 0.3 * err_grid, (err2, err_grid)   # the gap costs only near the gap
