"""Estimates (17), (23) and the chart data (domain counts, labels)."""

import math

import numpy as np
import pytest

from towedwheel.linear.charts import chart_VL, chart_vl, label_domains
from towedwheel.linear.estimates import (island_estimate, island_estimate_dimensionless,
                                         island_estimate_eq23)
from towedwheel.params import load_params


def test_eq17_and_eq23_against_the_certified_analysis(table2_path):
    """The closed-form estimates against independent numbers: eq. (17) and eq. (23) are
    one band written with omega_n and with f_n (1e-14); its ends in V are eq. (16)'s
    first asymptote 1/(2 pi) and 1/pi; and the numerically computed V_cr(Sigma) of the
    first island (D-subdivision of the L -> infinity limit, Fig. 3) lies inside the band,
    at 1/(2 pi) for Sigma = 0 (eq. (16)) to 1e-6 and near 1/pi for large Sigma."""
    from towedwheel.linear.dsubdivision import vcr_first_island
    from towedwheel.linear.estimates import vcr_brush
    p = load_params(table2_path)
    e17, e23 = island_estimate(p), island_estimate_eq23(p)
    assert e17["v_lo"] == pytest.approx(e23["v_lo"], rel=1e-14)
    assert e17["v_hi"] == pytest.approx(e23["v_hi"], rel=1e-14)
    assert e17["l_min"] == pytest.approx(p.a + p.sigma, rel=1e-15)
    V_lo = e17["v_lo"] / (2 * p.a * p.omega_n)
    V_hi = e17["v_hi"] / (2 * p.a * p.omega_n)
    assert V_lo == pytest.approx(vcr_brush(1), rel=1e-12) and V_hi == pytest.approx(2 * V_lo)
    d = island_estimate_dimensionless(p.sigma / p.a)
    assert (d["V_lo"], d["V_hi"]) == pytest.approx((V_lo, V_hi), rel=1e-12)
    v0, v_rig, v_big = vcr_first_island([0.0, p.sigma / p.a, 1000.0])
    assert v0 == pytest.approx(1 / (2 * math.pi), rel=1e-6)            # eq. (16), j = 1
    assert V_lo < v_rig < V_hi
    assert v_big == pytest.approx(1 / math.pi, rel=2e-3)               # Fig. 3: -> 1/pi


def test_saddle_node_line_is_the_zero_of_eq15():
    """L_SN(Sigma) of the undamped saddle-node line against brentq on D(0) of eq. (15)."""
    from scipy.optimize import brentq

    from towedwheel.linear.charfun import D0
    from towedwheel.linear.estimates import L_saddle_node_undamped
    from towedwheel.params import DimensionlessParams as P
    for S in (0.0, 0.5, 2.0, 3.29):
        L = brentq(lambda L: D0(P(V=0.3, L=L, Sigma=S, zeta=0.0, B=0.0)), -0.999, -1e-6,
                   xtol=1e-14)
        assert L_saddle_node_undamped(S) == pytest.approx(L, abs=1e-12)
    assert L_saddle_node_undamped(0.0) == pytest.approx(-1 / 3, rel=1e-15)   # the paper's


def test_label_domains():
    c = np.zeros((10, 10), dtype=int)
    c[2:6, 2:6] = 2
    labs = label_domains(c)
    assert sorted(v for _, _, v in labs) == [0, 2]
    i, j, v = [l for l in labs if l[2] == 2][0]
    assert c[i, j] == 2


def test_boundary_cells_are_not_a_domain():
    """mut22a: a grid point with a root on the contour gets -1 (``_count_one``: on a
    boundary, no certified count); a band of such cells is a boundary, not a domain
    whose number is circled.  Two domains (0 left, 2 right) split by a band of -1 two
    cells wide (40 cells, far above min_cells): exactly one label each, none for -1,
    each at a cell of its own count farthest from the others (the band's middle is
    column 5, the most interior cells of the domains are columns 2 and 7-8)."""
    c = np.zeros((20, 10), dtype=int)
    c[:, 4:6] = -1
    c[:, 6:] = 2
    labs = label_domains(c)
    assert sorted(v for _, _, v in labs) == [0, 2]          # exact: one label per domain
    for i, j, v in labs:
        assert c[i, j] == v
    assert {j for _, j, v in labs if v == 0} <= {1, 2} and {j for _, j, v in labs
                                                            if v == 2} <= {7, 8}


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


def test_fig8a_counts_are_the_rigs_own_root_counts(table2_path):
    """Each cell of the (v, l) chart counts the unstable roots of the rig at that cell's
    v and l: recomputed here from the dimensional parameters (to_dimensionless of the rig
    with v and l replaced, V = v/(2 a omega_n) and the rest), cell by cell; exact (integer
    counts), cells on a boundary (-1) skipped."""
    from towedwheel.linear.roots import RootOnContourError, n_unstable
    from towedwheel.params import to_dimensionless
    p = load_params(table2_path)
    ch = chart_vl(p, v_range=(0.0, 1.0), l_range=(0.05, 0.6), n_grid=(8, 5))
    assert ch.counts.shape == (5, 8)
    checked = 0
    for i, l in enumerate(ch.grid_l):
        for j, v in enumerate(ch.grid_v):
            if ch.counts[i, j] < 0:
                continue
            try:
                n = n_unstable(to_dimensionless(p.replace(v=float(v), l=float(l))))
            except RootOnContourError:
                continue
            assert ch.counts[i, j] == n, (v, l)
            checked += 1
    assert checked >= 35 and ch.counts.max() >= 2


def test_a_grid_point_on_the_saddle_node_line_is_marked_minus_one():
    """The documented rule of the charts (module header): a grid point that falls on a
    boundary gets -1, not a count.  On the saddle-node line (eq. (15): lambda = 0 is a
    root, L = -1/3 for Sigma = 0, brentq of D(0) otherwise) the certified count meets a
    root on its contour; 1 % on either side of the line the counts are 1 and 2 (a real
    root crosses: they differ by one)."""
    from scipy.optimize import brentq

    from towedwheel.linear.charfun import D0
    from towedwheel.linear.charts import count_grid
    from towedwheel.params import DimensionlessParams as P
    for S, z in ((0.0, 0.0), (2.0, 0.01)):
        L = brentq(lambda L: D0(P(V=0.3, L=L, Sigma=S, zeta=z, B=0.0)), -0.999, -1e-6,
                   xtol=1e-15)
        on, above, below = count_grid([(0.3, L, S, z, 0.0), (0.3, 0.99 * L, S, z, 0.0),
                                       (0.3, 1.01 * L, S, z, 0.0)])
        assert on == -1, (S, z, L)
        assert abs(int(above) - int(below)) == 1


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


def test_chart_VL_draws_the_line_where_the_islands_start():
    """The (V, L) chart's dotted line is L = 1 + Sigma (the caster longer than the patch
    and its tails: where the long-caster islands start), at the chart's own Sigma: L = 3
    for Sigma = 2, exact (a coordinate passed through).  A coarse chart (6 x 8 grid, 100
    frequencies): the line does not depend on the counts."""
    import matplotlib.pyplot as plt

    from towedwheel.plotting.charts import plot_chart_VL
    ch = chart_VL(Sigma=2.0, zeta=0.0, B=0.0, V_range=(0.0, 0.6), L_range=(-1.0, 20.0),
                  L_log=5.0, n_grid=(8, 6), n_omega=100, n_L=60)
    fig, ax = plt.subplots()
    try:
        plot_chart_VL(ch, ax)
        dotted = [ln for ln in ax.lines if ln.get_linestyle() == ":"]
        assert len(dotted) == 1 and list(dotted[0].get_ydata()) == [3.0, 3.0]
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "L = 1 + Sigma" in labels
    finally:
        plt.close(fig)


@pytest.mark.parametrize("kw, needle", [
    (dict(n_grid=(0, 0)), r"n_grid = \(0, 0\) .* \[1, 1000\]"),
    (dict(n_grid=(-1, 5)), r"n_grid = \(-1, 5\)"),
    (dict(L_range=(-1.0, math.inf)), "'L_max' = inf is not finite"),
    (dict(L_range=(-1e300, 10.0)), r"'L_min' = -1e\+300 is out of range"),
    (dict(L_range=(5.0, 5.0)), "L_max must be larger than L_min"),
    (dict(V_range=(0.0, math.nan)), "'V_max' = nan is not finite"),
    (dict(omega_max=1e5), r"'omega_max' = 100000 is out of range: .* \(0, 10000\]"),
    (dict(L_log=0.0), "'L_log' = 0 is out of range"),
])
def test_chart_VL_refuses_axes_and_grids_out_of_range_before_work(kw, needle):
    """probe20d: a grid of 0 was a ZeroDivisionError, -1 a numpy ValueError; an infinite
    L_max ran four seconds and was refused as 'L' = nan, L_min = -1e300 ran 43 s."""
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=needle):
        chart_VL(2.0, 0.01, **kw)


def test_chart_vl_refuses_a_speed_above_the_range(table2_path):
    """probe20d: fig8a and fig8b took --v-max above the speed range (150 m/s)."""
    from towedwheel.params import ParameterError
    p = load_params(table2_path)
    with pytest.raises(ParameterError, match=r"'v_max' = 1000 is out of range: .* \(0, 150\]"):
        chart_vl(p, v_range=(0.0, 1000.0))
    with pytest.raises(ParameterError, match=r"'l_max' = 0.001 is out of range"):
        chart_vl(p, l_range=(0.01, 0.001))


@pytest.mark.parametrize("bad", [math.nan, 1.5, 0, -2, True, "1"])
def test_vcr_brush_takes_the_index_of_an_asymptote(bad):
    """probe22a: vcr_brush(nan) returned nan and vcr_brush(1.5) a V_cr of no island."""
    from towedwheel.linear.estimates import vcr_brush
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=r"j = .* integer in \[1, inf\)"):
        vcr_brush(bad)
    assert vcr_brush(3) == 1.0 / (6.0 * math.pi)     # exact: the same expression


@pytest.mark.parametrize("bad", [-1.0, math.nan, 2e6])
def test_the_closed_forms_in_Sigma_refuse_a_Sigma_out_of_range(bad):
    """probe22a: L_saddle_node_undamped(-1) was a ZeroDivisionError, nan a silent nan in
    both it and island_estimate_dimensionless."""
    from towedwheel.linear.estimates import (L_saddle_node_undamped,
                                             island_estimate_dimensionless)
    from towedwheel.params import ParameterError
    for fn in (L_saddle_node_undamped, island_estimate_dimensionless):
        with pytest.raises(ParameterError, match=r"'Sigma' .* \[0, 1e\+06\]"):
            fn(bad)


def test_the_dimensional_estimates_name_a_wrong_argument():
    """probe22a: island_estimate("x") was an AttributeError on 'k'."""
    from towedwheel.linear.estimates import island_estimate, island_estimate_eq23
    from towedwheel.params import ParameterError
    for fn in (island_estimate, island_estimate_eq23):
        with pytest.raises(ParameterError, match="is not a TowedWheelParams"):
            fn("x")
