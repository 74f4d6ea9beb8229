"""D-subdivision boundaries against closed forms and the rightmost root's sign change."""

import math

import numpy as np
import pytest

from towedwheel.linear.charfun import D
from towedwheel.linear.dsubdivision import (hopf_points_along_omega, hopf_points_VL,
                                            hopf_points_vl, long_caster_asymptotes,
                                            saddle_node_L, vcr_first_island)
from towedwheel.linear.estimates import L_saddle_node_undamped, vcr_brush
from towedwheel.linear.roots import n_unstable, rightmost
from towedwheel.params import DimensionlessParams as P
from towedwheel.params import load_params, to_dimensionless
from towedwheel.linear import dsubdivision as ds
from towedwheel.linear.sweeps import rightmost_along_v


@pytest.mark.parametrize("omega_max, count", [(7 * math.pi, 3), (8 * math.pi, 4),
                                               (6 * math.pi, 3)])
def test_brush_asymptotes_eq16(omega_max, count):
    """Eq. (16): V_cr = 1/(2 j pi) at omega = 2 j pi, every j with 2 j pi <= omega_max:
    an asymptote at omega_max itself is found (probe22a: Fig. 2, scanned to 8 pi, had no
    j = 4 line: a touching zero on the scan's last point was never a local minimum)."""
    Vc, w = long_caster_asymptotes(0.0, 0.0, omega_max=omega_max)
    assert Vc.size == count
    for j in range(1, count + 1):
        assert Vc[j - 1] == pytest.approx(vcr_brush(j), rel=1e-7)   # V_cr = 1/(2 j pi)
        assert w[j - 1] == pytest.approx(2 * j * math.pi, rel=1e-6)


def test_brush_island_closes_on_asymptote_for_long_caster():
    """At L = 1e4 the j = 1 island's two Hopf speeds bracket 1/(2 pi) closely."""
    w, V = hopf_points_along_omega(1e4, 0.0, 0.0, 0.0, omega_max=8.0, n_omega=4000)
    near = V[np.abs(V - 1 / (2 * math.pi)) < 0.02]
    assert near.size == 2
    assert near.min() < 1 / (2 * math.pi) < near.max()
    assert near.max() - near.min() < 0.02


def test_vcr_sigma_tends_to_one_over_pi():
    S = np.array([0.0, 0.5, 2.0, 10.0, 100.0, 1000.0])
    Vc = vcr_first_island(S)
    assert Vc[0] == pytest.approx(1 / (2 * math.pi), rel=1e-6)
    assert np.all(np.diff(Vc) > 0)                    # monotone in Sigma
    assert Vc[-1] == pytest.approx(1 / math.pi, rel=0.01)   # -> 1/pi


@pytest.mark.parametrize("Sigma, zeta, B", [(0.0, 0.05, 0.0), (2.0, 0.05, 1.0),
                                           (0.5, 1.0, 0.3)])
def test_saddle_node_at_rest_is_the_undamped_line(Sigma, zeta, B):
    """V = 0, the static limit, is in saddle_node_L's range: there the damping term
    8 zeta V (Sigma+1)^2 N of the quartic vanishes, what is left is N_B (2 N - 2 L (L-1-Sigma)
    (Sigma+1)) with N_B > 0 for B >= 0, so the one real root is the undamped L_SN of
    eq. (15) for every zeta and B.  Closed form; rel 1e-10: np.roots of a quartic with
    a double complex pair, the real root simple."""
    (L,) = saddle_node_L([0.0], Sigma, zeta, B)
    assert L.size == 1 and L[0] == pytest.approx(L_saddle_node_undamped(Sigma), rel=1e-10)


def test_saddle_node_closed_form():
    for S in (0.0, 1.0, 2.0):
        L = saddle_node_L([0.3], S, 0.0, 0.0)[0]
        assert L.size == 1 and L[0] == pytest.approx(L_saddle_node_undamped(S), rel=1e-10)
    assert L_saddle_node_undamped(0.0) == pytest.approx(-1 / 3)
    # damped: D(0) vanishes at the returned L
    for L in saddle_node_L([0.4], 2.0, 0.05, 1.0)[0]:
        assert abs(D(0.0, P(V=0.4, L=float(L), Sigma=2.0, zeta=0.05, B=1.0))) < 1e-12


@pytest.mark.parametrize("L,Sigma,zeta,B", [(5.0, 2.0, 0.01, 0.0), (0.5, 0.0, 0.0, 0.0),
                                            (7.6, 3.29, 0.007, 260.0), (2.0, 2.0, 0.002, 0.0)])
def test_hopf_crossings_match_rightmost_sign_change(L, Sigma, zeta, B):
    """Along a line of constant L: n_unstable changes by 2 across every Hopf point."""
    w, V = hopf_points_along_omega(L, Sigma, zeta, B, omega_max=40.0, n_omega=8000)
    keep = (V > 0.03) & (V < 1.5)
    w, V = w[keep], V[keep]
    assert V.size >= 2
    for Vh, wh in zip(V, w):
        assert abs(D(1j * wh, P(V=Vh, L=L, Sigma=Sigma, zeta=zeta, B=B))) < 1e-8
    for Vh in V:
        d = 1e-5 * Vh
        lo = rightmost(P(V=Vh - d, L=L, Sigma=Sigma, zeta=zeta, B=B))
        hi = rightmost(P(V=Vh + d, L=L, Sigma=Sigma, zeta=zeta, B=B))
        if abs(lo.n_unstable - hi.n_unstable) == 2:
            continue
        # two boundaries closer than 2d can cancel; otherwise the count must jump by 2
        others = V[np.abs(V - Vh) < 3 * d]
        assert others.size > 1, (Vh, lo.n_unstable, hi.n_unstable)


def test_horizontal_boundary_L_equals_1_plus_sigma():
    """zeta = 0: L = 1 + Sigma is a Hopf boundary (omega = 1/V); crossing it in L at
    large V flips the stability (stable above for large V)."""
    h = hopf_points_VL(2.0, 0.0, 0.0, omega_max=8 * math.pi, L_range=(-1, 100), V_max=1.0,
                       n_omega=400, n_L=200)
    on_line = np.abs(h.L - 3.0) < 1e-9
    assert on_line.sum() > 50
    assert np.allclose(h.omega[on_line] * h.V[on_line], 1.0, rtol=1e-6)
    assert n_unstable(P(V=0.8, L=3.05, Sigma=2.0, zeta=0.0, B=0)) == 0
    assert n_unstable(P(V=0.8, L=2.95, Sigma=2.0, zeta=0.0, B=0)) == 2


def test_dimensional_chart_points_are_on_boundary(table2_path):
    base = load_params(table2_path)
    h = hopf_points_vl(base, l_range=(0.28, 0.32), v_max=1.2, n_l=5, n_omega=3000)
    at03 = np.isclose(h["l"], 0.30)
    v = np.sort(h["v"][at03])
    # the rig's unstable speed range at l = 0.3 m: 0.44-0.75 m/s (paper, Fig. 8b)
    assert np.any(np.abs(v - 0.44) < 0.01) and np.any(np.abs(v - 0.75) < 0.01)
    for vi in v[(v > 0.2)]:
        lo = n_unstable(to_dimensionless(base.replace(v=float(vi) * (1 - 1e-4))))
        hi = n_unstable(to_dimensionless(base.replace(v=float(vi) * (1 + 1e-4))))
        assert abs(lo - hi) == 2


def test_vl_hopf_points_are_roots_with_their_frequency_in_hz(table2_path):
    """Fig. 8a's Hopf points (hopf_points_vl, a coarse scan of the rig of Table 2): each
    (v, l, omega) is a root D(i omega) = 0 of eq. (14) at the rig with that v and l
    (|D| below 1e-8 of |D| at 1.01 omega: a bisected crossing; measured at most 5e-14),
    and its f is the root's frequency in Hz, omega v/(2a)/(2 pi) (a dimensional
    exponent is lambda v/(2a)); rel 1e-12: the same product in another order."""
    base = load_params(table2_path)
    h = hopf_points_vl(base, l_range=(0.1, 0.6), n_l=12, n_omega=600)
    assert h["v"].size >= 5
    for v, l, om, f in zip(h["v"], h["l"], h["omega"], h["f"]):
        d = to_dimensionless(base.replace(v=float(v), l=float(l)))
        assert abs(D(1j * om, d)) < 1e-8 * abs(D(1j * om * 1.01, d)), (v, l, om)
        assert f == pytest.approx(om * v / (2 * base.a) / (2 * np.pi), rel=1e-12)


def test_vcr_refuses_sigma_beyond_its_range():
    """probe20d: ``vcr --sigma-max 1e300`` printed a V_cr of 1e299 (the quadratic
    overflowed), --sigma-max 0.01 spaced the curve backwards from 0.05 and --n 1e8 ran
    for ever; each Sigma is in [0, 1e6], the curve's in [0.05, 1e6], n in [2, 1000]."""
    from towedwheel.linear.dsubdivision import vcr_first_island, vcr_sigmas
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=r"'Sigma' = 1e\+300 is out of range"):
        vcr_first_island([1e300])
    with pytest.raises(ParameterError, match="'Sigma' = nan is not finite"):
        vcr_first_island([float("nan")])
    with pytest.raises(ParameterError, match=r"'sigma_max' = 0.01 .* \[0.05, 1e\+06\]"):
        vcr_sigmas(0.01, 4)
    with pytest.raises(ParameterError, match=r"'n' = 100000000 .* \[2, 1000\]"):
        vcr_sigmas(20.0, 100_000_000)
    S = vcr_sigmas(1e6, 3)
    assert list(S) == [0.0, 0.05, 1e6]
    assert vcr_first_island(S)[-1] == pytest.approx(1 / math.pi, rel=1e-5)


def _rig():
    from towedwheel.params import load_params
    from towedwheel.resources import params_dir
    return load_params(params_dir() / "table2_rig.toml")


@pytest.mark.parametrize("call, needle", [
    (lambda: ds.hopf_points_VL(-1.0, 0.0, 0.0, n_omega=50, n_L=50), r"'Sigma' = -1 .*\[0, 1e\+06\]"),
    (lambda: ds.hopf_points_VL(1.0, math.nan, 0.0, n_omega=50, n_L=50), r"'zeta' = nan is not finite"),
    (lambda: ds.hopf_points_VL(1.0, 0.0, 0.0, n_omega=0, n_L=50), r"'n_omega' = 0 .*\[2, 1e\+07\]"),
    (lambda: ds.hopf_points_VL(1.0, 0.0, 0.0, omega_max=-1.0), r"'omega_max' = -1 .*\(0, 10000\]"),
    (lambda: ds.hopf_points_VL(1.0, 0.0, 0.0, L_range=(5.0, 1.0)), r"L_max must be larger"),
    (lambda: ds.long_caster_asymptotes(math.nan), r"'Sigma' = nan is not finite"),
    (lambda: ds.long_caster_asymptotes(-1.0), r"'Sigma' = -1 .*\[0, 1e\+06\]"),
    (lambda: ds.long_caster_asymptotes(1.0, -1.0), r"'zeta' = -1 .*\[0, 1000\]"),
    (lambda: ds.long_caster_asymptotes(1.0, n=1), r"'n' = 1 .*\[2, 1e\+07\]"),
    # tol = 0: no touching zero has |Im V| < 0, the asymptotes an empty list, silently
    (lambda: ds.long_caster_asymptotes(0.0, tol=0.0), r"'tol' = 0 is out of range"),
    (lambda: ds.saddle_node_L(np.array([math.nan]), 1.0, 0.01, 0.0), r"'V' = nan is not finite"),
    (lambda: ds.saddle_node_L(np.array([0.3]), -1.0, 0.01, 0.0), r"'Sigma' = -1"),
    (lambda: ds.hopf_points_along_omega(math.nan, 1.0, 0.0, 0.0), r"'L' = nan is not finite"),
    (lambda: ds.dimensionless_along_l(_rig(), np.array([-200.0])), r"'l' = -200 .*\[-100, 100\]"),
    (lambda: ds.dimensionless_along_l("x", np.array([0.3])), r"not a TowedWheelParams"),
    (lambda: ds.hopf_points_vl(_rig(), l_range=(0.5, 0.1)), r"l_max must be larger"),
    # l_max = l_min: a chart of one caster length, no range
    (lambda: ds.hopf_points_vl(_rig(), l_range=(0.3, 0.3)), r"l_max must be larger"),
    (lambda: rightmost_along_v("x", np.array([0.5])), r"not a TowedWheelParams"),
])
def test_the_d_subdivision_functions_check_their_arguments(call, needle):
    """probe22a: these computed on whatever came: Sigma = -1 gave Hopf points (and L_SN
    lines), zeta = nan and Sigma = nan an empty list, omega_max = -1 a point at
    omega = -1, n_omega = 0 a ZeroDivisionError, V = nan a LinAlgError, l = -200 m
    (outside [-100, 100]) a chart, a reversed l_range points, a str base an
    AttributeError.  Each argument is checked against its one range before any work."""
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=needle):
        call()
