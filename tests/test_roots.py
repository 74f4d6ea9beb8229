"""Certified roots: the paper's numbers, independent checks, the removable singularity."""

import functools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from towedwheel.linear.charfun import D, D_and_dD, D0
from towedwheel.linear.roots import (RootOnContourError, count_roots_right_of, n_unstable,
                                     newton, rightmost, root_radius, roots_in_region,
                                     spectral_candidates)
from towedwheel.params import DimensionlessParams as P
from towedwheel.params import load_params, to_dimensionless

M_POINT = P(V=0.3, L=5, Sigma=2, zeta=0.01, B=0)


@functools.lru_cache(maxsize=None)
def _leggauss(n):
    # the nodes and weights of the n-point Gauss-Legendre rule, once per session: scipy's
    # roots_legendre (Golub-Welsch on the banded Jacobi matrix, 0.5 s for n = 4000) rather
    # than numpy's leggauss (a dense companion-matrix eigenvalue problem, 15 s); the two
    # agree to 2e-16 in the nodes and 6e-13 in the weights, far inside the 1e-3 to which
    # contour_count must be an integer
    from scipy.special import roots_legendre
    return roots_legendre(n)


def contour_count(p, x0, R, n=4000):
    """Independent count: Gauss-Legendre quadrature of D'/D around a rectangle."""
    x, w = _leggauss(n)
    corners = [x0 - 1j * R, R - 1j * R, R + 1j * R, x0 + 1j * R, x0 - 1j * R]
    total = 0j
    for a, b in zip(corners[:-1], corners[1:]):
        z = 0.5 * (a + b) + 0.5 * (b - a) * x
        Dv, dDv = D_and_dD(z, p)
        total += np.sum(w * dDv / Dv) * 0.5 * (b - a)
    return total / (2j * math.pi)


def test_point_M_one_unstable_pair_near_fn():
    res = rightmost(M_POINT)
    assert res.n_unstable == 2                       # exactly one unstable pair
    lam = res.rightmost
    assert lam.real > 0
    # frequency in units of f_n is omega V (time scaled by v/2a = V omega_n)
    assert lam.imag * M_POINT.V == pytest.approx(1.0, rel=0.05)


def test_table2_unstable_range(table2_path):
    """n_unstable = 2 exactly for 0.44 <= v <= 0.75 m/s at l = 0.3 m, 0 just outside."""
    base = load_params(table2_path)

    def re_rm(v):
        return rightmost(to_dimensionless(base.replace(v=v))).rightmost.real

    v_lo = brentq(re_rm, 0.40, 0.50, xtol=1e-6)
    v_hi = brentq(re_rm, 0.70, 0.80, xtol=1e-6)
    assert abs(v_lo - 0.44) <= 0.01 and abs(v_hi - 0.75) <= 0.01   # paper: 0.44-0.75 m/s
    for v in np.linspace(v_lo + 1e-3, v_hi - 1e-3, 7):
        assert n_unstable(to_dimensionless(base.replace(v=float(v)))) == 2
    for v in (v_lo - 0.01, v_hi + 0.01):
        assert n_unstable(to_dimensionless(base.replace(v=float(v)))) == 0


@pytest.mark.parametrize("p", [
    M_POINT, P(V=0.05, L=2, Sigma=0, zeta=0, B=0), P(V=0.16, L=20, Sigma=0, zeta=0, B=0),
    P(V=0.08, L=0.5, Sigma=0, zeta=0, B=0), P(V=0.3, L=-0.8, Sigma=2, zeta=0.01, B=0),
    P(V=0.5, L=0.5, Sigma=2, zeta=0.05, B=1.0), P(V=0.02, L=1.7, Sigma=0.5, zeta=0.0, B=0),
])
def test_count_agrees_with_independent_contour_integral(p):
    n = n_unstable(p)
    R = root_radius(p) * 1.2
    ind = contour_count(p, 1e-9, R)
    assert abs(ind - round(ind.real)) < 1e-3          # quadrature converged (to 1e-3)
    assert n == round(ind.real)


@pytest.mark.parametrize("p", [M_POINT, P(V=0.08, L=7.6, Sigma=3.29, zeta=0.007, B=260),
                               P(V=0.03, L=3, Sigma=0, zeta=0, B=0)])
def test_roots_agree_with_discretisation_to_1e8(p):
    res = roots_in_region(p, -2.0, M=60)
    cand = spectral_candidates(p, 60)
    for r in res.roots:
        assert abs(D(r, p)) < 1e-10 * (1 + abs(r) ** 3)
        # an eigenvalue of the collocation matrix within 1e-8 of each polished root
        assert np.min(np.abs(cand - r)) < 1e-8 * (1 + abs(r))
    # complete: as many as the argument principle counts
    assert res.roots.size == count_roots_right_of(p, -2.0)


def test_no_spurious_root_at_zero():
    p = P(V=0.3, L=5, Sigma=2, zeta=0.01, B=0)
    assert abs(D0(p)) > 0.1
    res = roots_in_region(p, -1.0)
    assert np.min(np.abs(res.roots)) > 0.1            # lambda^2 D has a double root at 0; D not


def test_real_root_through_zero_at_saddle_node():
    # zeta = 0, Sigma = 0: saddle node at L = -1/3; a real root crosses the origin
    above = P(V=0.3, L=-0.3, Sigma=0, zeta=0, B=0)
    below = P(V=0.3, L=-0.4, Sigma=0, zeta=0, B=0)
    assert D0(above) > 0 > D0(below)
    # a real root crosses the origin: the count changes by one and D(0) < 0 makes it odd
    assert abs(n_unstable(below) - n_unstable(above)) == 1
    assert n_unstable(below) % 2 == 1 and n_unstable(above) % 2 == 0
    r = roots_in_region(below, -0.5).roots
    real_pos = r[(np.abs(r.imag) < 1e-12) & (r.real > 0)]
    assert real_pos.size == 1 and abs(D(real_pos[0], below)) < 1e-12
    near = P(V=0.3, L=-1 / 3 - 1e-4, Sigma=0, zeta=0, B=0)
    small = roots_in_region(near, -0.5).roots
    # undamped: D(0) = D'(0) = 0 at the saddle node, so two real roots ~ +-sqrt(1e-4)
    # sit next to the origin; both are genuine zeros of D and both are found
    tiny = small[np.abs(small) < 0.1]
    assert tiny.size == 2 and np.all(np.abs(tiny.imag) < 1e-12)
    assert tiny.real.min() < 0 < tiny.real.max()
    assert np.all(np.abs(D(tiny, near)) < 1e-13)


def test_root_on_axis_is_reported():
    # zeta = 0, L = 1 + Sigma: D = (V^2 l^2 + 1)(Sigma l + 2), roots +-i/V on the axis
    p = P(V=0.3, L=3.0, Sigma=2.0, zeta=0.0, B=0)
    with pytest.raises(RootOnContourError) as e:
        n_unstable(p)
    assert abs(abs(e.value.where.imag) - 1 / 0.3) < 1e-3


def test_radius_bound_contains_all_unstable_roots():
    # roots found with a much larger collocation all lie inside the certified radius
    for p in (M_POINT, P(V=0.02, L=1.7, Sigma=0.5, zeta=0, B=0)):
        R = root_radius(p)
        lam, ok = newton(spectral_candidates(p, 150), p)
        right = lam[ok & (lam.real > 0)]
        assert np.all(np.abs(right) < R)


def test_rightmost_certified_nothing_further_right():
    res = rightmost(P(V=0.6, L=20, Sigma=2, zeta=0.01, B=0))
    assert count_roots_right_of(P(V=0.6, L=20, Sigma=2, zeta=0.01, B=0),
                                res.rightmost.real + 1e-6) == 0


@pytest.mark.parametrize("p", [
    M_POINT, P(V=0.05, L=2, Sigma=0, zeta=0, B=0), P(V=0.5, L=0.5, Sigma=2, zeta=0.05, B=1.0),
    P(V=0.3, L=-0.8, Sigma=2, zeta=0.01, B=0), P(V=2.0, L=8.0, Sigma=4.0, zeta=0.2, B=3.0),
])
@pytest.mark.parametrize("shift", [0.0, 0.7])
def test_bounds_of_the_certified_count_hold_where_they_are_used(p, shift):
    """The count is certified only if its bounds are bounds: on {Re lambda >= -shift,
    |lambda| <= rho}, |D'| <= _dD_bound (the sampling step of the phase tracking) and
    |D| <= _D_scale (the rounding allowance), checked at 20000 random points with rho
    from 0.01 to 3 root radii, D' the analytic derivative (test_charfun checks it by
    differences).  A factor 1 + 1e-12 for the rounding of the bound's evaluation; at
    large |lambda| D' tends to 3 d3 lambda^2, so a bound with a smaller leading term
    fails there."""
    from towedwheel.linear.charfun import coefficients
    from towedwheel.linear.roots import _D_scale, _dD_bound
    c = coefficients(p)
    rng = np.random.default_rng(3)
    R = root_radius(c, shift)
    rho = R * np.exp(rng.uniform(math.log(0.01 / R), math.log(3.0), 20000))
    # a point of modulus rho in the half plane Re lambda >= -shift (angles +-theta_max)
    th_max = np.where(rho > shift, np.pi / 2 + np.arcsin(np.minimum(shift / rho, 1.0)),
                      np.pi)
    lam = rho * np.exp(1j * rng.uniform(-1.0, 1.0, rho.size) * th_max)
    assert np.all(lam.real >= -shift - 1e-12 * rho)
    Dv, dDv = D_and_dD(lam, c)
    assert np.all(np.abs(dDv) <= _dD_bound(c, shift, rho) * (1.0 + 1e-12))
    assert np.all(np.abs(Dv) <= _D_scale(c, shift, rho) * (1.0 + 1e-12))


def test_rightmost_along_v_in_physical_units(table2_path):
    """Fig. 8b's rightmost root against the towing speed (linear.sweeps.rightmost_along_v)
    in 1/s and Hz: at point M and at the rig, at speeds inside and outside their
    islands, against the root of eq. (14) in dimensional form found by Newton's method
    from the natural frequency (tests/_char14.py, an independent implementation; there
    it is the rightmost root).  1e-9 relative: both converge to rounding (measured
    agreement 1e-14); n_unstable is 2 exactly where the growth rate is positive."""
    from _char14 import root_near_natural

    from towedwheel.linear.sweeps import rightmost_along_v
    from towedwheel.params import TowedWheelParams
    for p in (TowedWheelParams(), load_params(table2_path)):
        vs = [0.3, 0.6, 0.9]
        r = rightmost_along_v(p, vs)
        for i, v in enumerate(vs):
            rate, f = root_near_natural(p.replace(v=v))
            assert r["re_per_s"][i] == pytest.approx(rate, rel=1e-9), (p, v)
            assert r["f_hz"][i] == pytest.approx(f, rel=1e-9), (p, v)
            assert r["n_unstable"][i] == (2 if rate > 0 else 0)


def test_a_listing_beyond_the_collocation_cap_is_an_error_with_the_certified_count(
        monkeypatch, capsys):
    """roots_in_region stops at M_MAX (twentieth session: at V = 2e-4, L = -0.85 the
    growing collocation ran for minutes, at V = 8260 a RuntimeError escaped as a
    traceback): a RootListError naming the point, the count and M_MAX; the command
    says it in one line, exit 1, with n_unstable from the argument principle (point M:
    2, Fig. 2's one unstable pair).  The cap lowered to 10 so that point M, which needs
    M = 16 and more, meets it at once."""
    from towedwheel.cli import main
    from towedwheel.errors import RootListError
    from towedwheel.linear import roots as R
    monkeypatch.setattr(R, "M_MAX", 10)
    pm = P(V=0.3, L=5.0, Sigma=2.0, zeta=0.01, B=0.0)
    with pytest.raises(RootListError, match=r"V = 0\.3, L = 5, .*counts \d+ right of .*"
                       r"M_MAX = 10"):
        R.roots_in_region(pm, -1.0)
    rc = main(["roots", "--V", "0.3", "--L", "5", "--Sigma", "2", "--zeta", "0.01"])
    err = capsys.readouterr().err
    assert rc == 1 and len(err.strip().splitlines()) == 1
    assert err.startswith("towedwheel: roots: ") and "n_unstable = 2 (certified" in err


@pytest.mark.parametrize("bad", [0, -3, 51, 2.0, True])
def test_rightmost_refuses_a_root_count_out_of_range(bad):
    """probe20d: ``roots --count 0`` printed no roots and -3 all but the last three
    (roots[:-3]); 100 moved the region to 8127 roots and listed for minutes before
    failing and blaming the point.  min_roots is an integer in [1, MAX_ROOTS]."""
    from towedwheel.linear.roots import MAX_ROOTS
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=rf"min_roots = .* \[1, {MAX_ROOTS}\]"):
        rightmost(P(), min_roots=bad)
    assert np.sum(rightmost(P(), min_roots=MAX_ROOTS).roots.imag >= 0) >= MAX_ROOTS


@pytest.mark.parametrize("fn", [count_roots_right_of, roots_in_region,
                                lambda p, x0: rightmost(p, x0)])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -1e9, "0", True])
def test_the_left_edge_x0_of_a_region_is_checked(fn, bad):
    """probe22a: x0 = nan was a LinAlgError, -1e9 an OverflowError in the bounds, and
    roots_in_region(p, inf) returned an empty list called complete (then
    ``.rightmost`` an IndexError).  x0 is a finite number in [X0_MIN, inf)."""
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=r"x0 = .* \[-700, inf\)"):
        fn(M_POINT, bad)


@pytest.mark.parametrize("x0", [0.5, 1.0, 2.0, 50.0])
def test_rightmost_from_a_region_right_of_every_root_finds_the_rightmost(x0):
    """probe22a: from x0 >= 1 the next region 1.5 x0 - 0.5 was not to the left (x0 = 1
    stayed at 1, x0 = 2 went right): 'no characteristic root found' at point M, whose
    rightmost root is at Re 0.0313.  A region at x0 >= 0 without enough roots restarts
    at the default -0.5."""
    res = rightmost(M_POINT, x0)
    # 1e-9: the root is Newton-polished to ~1e-13, the same root from any region
    assert abs(res.rightmost - rightmost(M_POINT).rightmost) < 1e-9
    assert res.rightmost.real > 0.03


def test_a_line_far_left_is_not_called_a_stability_boundary():
    """probe22a: count_roots_right_of(p, -40) at a point with no root near Re = -40
    said 'the parameter point is on a stability boundary': this far left the terms of D
    grow like e^40 and rounding hides its sign.  Only Re lambda = 0 is a boundary."""
    p = P(V=0.2, L=3, Sigma=1, zeta=0.02, B=0.5)
    with pytest.raises(RootOnContourError) as e:
        count_roots_right_of(p, -40.0)
    assert "stability boundary" not in str(e.value) and "further right" in str(e.value)
    with pytest.raises(RootOnContourError, match="on a stability boundary"):
        n_unstable(P(V=0.3, L=3.0, Sigma=2.0, zeta=0.0, B=0))   # L = 1 + Sigma, undamped


@pytest.mark.parametrize("bad", ["x", None, load_params])
def test_a_point_that_is_not_dimensionless_params_is_named(bad):
    """probe22a: n_unstable("x") was an AttributeError on 'V'."""
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match="is not a DimensionlessParams"):
        n_unstable(bad)


def test_rightmost_at_a_point_on_a_stability_boundary_says_so():
    """mut22a: rightmost cannot move its region past a root on Re lambda = 0 (every
    region's n_unstable meets it): roots_in_region flags the error on_axis and
    rightmost raises it at once.  Unflagged, rightmost moved x0 40 times and said 'no
    characteristic root found'.  Closed form: zeta = 0, L = 1 + Sigma gives
    D = (V^2 lambda^2 + 1)(Sigma lambda + 2), roots +-i/V; 1e-3 as in
    test_root_on_axis_is_reported (the contour's sampling locates the root)."""
    p = P(V=0.3, L=3.0, Sigma=2.0, zeta=0.0, B=0)
    with pytest.raises(RootOnContourError, match="on a stability boundary") as e:
        rightmost(p)
    assert e.value.on_axis
    assert abs(abs(e.value.where.imag) - 1 / 0.3) < 1e-3 and abs(e.value.where.real) < 1e-3


@pytest.mark.parametrize("x0", [-40.0, -0.5])
def test_a_root_on_the_counting_line_names_that_line(x0, monkeypatch):
    """mut22a: the error of a count that cannot be certified names the line it counts
    right of, Re lambda = x0 (the contour is built at -shift = x0; the message had the
    wrong sign in a mutation).  At x0 = -40 rounding hides the sign of D (test above);
    at x0 = -0.5 the tracking's refinement is cut to force the failure there."""
    from towedwheel.linear import roots as R
    p = P(V=0.2, L=3, Sigma=1, zeta=0.02, B=0.5)
    if x0 > -20:
        monkeypatch.setattr(R, "ROUND_REL", 1e3)        # every step 'uncertified'
    with pytest.raises(RootOnContourError) as e:
        count_roots_right_of(p, x0)
    assert f"line Re lambda = {x0:g} " in str(e.value)
    assert e.value.where.real == pytest.approx(x0) or abs(e.value.where) > abs(x0)


def test_each_derivative_bound_of_the_terms_holds_and_is_attained():
    """mut22a: _bounds gives |A'| <= dA and |g'| <= dg on Re lambda >= -shift, the parts
    of _dD_bound (the certified step of the phase tracking).  g(lambda) =
    2 (L+1) phi_1(-lambda) - 4 phi_2(-lambda) with phi_k(z) = sum_j z^j/(j+k)!, so
    |g'| <= (|L+1| + 4/6) e^max(shift,0) (|phi_1'| <= 1/2, |phi_2'| <= 1/6), attained
    at lambda = 0 for L = -1, shift = 0 (4 phi_2'(0) = 4/3! = 2/3): a bound below it
    (1/3) fails there, which the sampled total bound of the test above does not see (its
    other terms leave slack).
    A' = -Sigma s_plus e^-lambda, |A'| = dA on Re lambda = -shift.  g' from the series
    (60 terms, |lambda| <= 4: cancellation below 1e-14), independent of charfun.phi;
    1e-12 relative for rounding."""
    from math import factorial

    from towedwheel.linear.charfun import coefficients
    from towedwheel.linear.roots import _bounds

    def dphi(z, k):   # d/dz phi_k(z) = sum_{j >= 1} j z^(j-1)/(j+k)!
        return sum(j * z ** (j - 1) / factorial(j + k) for j in range(1, 60))

    rng = np.random.default_rng(7)
    for L, S, shift in ((-1.0, 2.0, 0.0), (-1.0, 0.5, 0.7), (3.0, 2.0, 0.0), (-4.0, 1.0, 0.3)):
        c = coefficients(P(V=0.3, L=L, Sigma=S, zeta=0.01, B=0))
        _, _, dA, _, dg = _bounds(c, shift)
        lam = np.concatenate([[0.0, -shift + 0j, -shift + 2j],
                              rng.uniform(-shift, 4.0, 400) + 1j * rng.uniform(-4, 4, 400)])
        lam = lam[(lam.real >= -shift) & (np.abs(lam) <= 4.0)]
        dg_true = np.abs(-2.0 * (L + 1.0) * dphi(-lam, 1) + 4.0 * dphi(-lam, 2))
        assert np.all(dg_true <= dg * (1.0 + 1e-12)), (L, S, shift)
        dA_true = np.abs(S * c.s_plus * np.exp(-lam))
        assert np.all(dA_true <= dA * (1.0 + 1e-12)), (L, S, shift)
        if L == -1.0 and shift == 0.0:
            assert dg_true[0] == pytest.approx(dg, rel=1e-12)      # attained at 0: 2/3
        assert dA_true[1] == pytest.approx(dA, rel=1e-12)          # attained on the line
