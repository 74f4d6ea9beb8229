"""Reference tyre models on the caster wheel: closed forms, roots vs own simulation, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from towedwheel.linear.charfun import D0
from towedwheel.params import (DimensionlessParams, ParameterError, load_params,
                               to_dimensionless)
from towedwheel.tyres import MODELS, StraightTangent, TMeasy, VonSchlippe, analysis
from towedwheel.tyres.base import Kinematics, aligning_stiffness, cornering_stiffness
from towedwheel.tyres.caster import fit_mode, kinematics, simulate
from towedwheel.tyres.params import TyreModelParams

POINT = analysis.POINT_MODELS


def _bisect_L(model, V, S, z, B, lo, hi, tol=1e-10):
    """Independent boundary in L at fixed V from eigenvalue counts (no closed form)."""
    c_lo = analysis.n_unstable(model, V, lo, S, z, B)
    c_hi = analysis.n_unstable(model, V, hi, S, z, B)
    assert (c_lo == 0) != (c_hi == 0), "bracket does not contain a stability change"
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if (analysis.n_unstable(model, V, mid, S, z, B) == 0) == (c_lo == 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("model", POINT)
@pytest.mark.parametrize("Sigma", [0.5, 2.0, 3.29])
@pytest.mark.parametrize("V", [0.1, 0.3, 0.7])
def test_undamped_boundary_is_closed_form(model, Sigma, V):
    # closed form (Routh-Hurwitz, zeta = 0): a1 a2 - a0 a3 = 4 K V^2 (L - 1 - Sigma)
    L_cf = analysis.undamped_boundary_L(Sigma)
    L_num = _bisect_L(model, V, Sigma, 0.0, 0.0, L_cf - 0.7, L_cf + 0.9)
    assert abs(L_num - L_cf) < 1e-8  # bisection tolerance 1e-10, eigenvalues to ~1e-12


@pytest.mark.parametrize("model", POINT)
@pytest.mark.parametrize("case", [(2.0, 0.01, 0.0), (3.29, 0.00716, 260.0)])
def test_damped_hopf_points_match_closed_form(model, case):
    S, z, B = case
    found = 0
    for L in (1.0, 2.0, 2.5, 3.0):
        Vcf, wcf = analysis.hopf_closed_form(model, L, S, z, B)
        Vcf, wcf = Vcf[Vcf <= 1.2], wcf[Vcf <= 1.2]
        ch = analysis.stability_changes_along_V(model, L, S, z, B,
                                                V_grid=np.linspace(0.004, 1.2, 300),
                                                rtol=1e-11)
        Vnum = np.array([c["V"] for c in ch])
        # every certified stability change is a closed-form Hopf point
        for c in ch:
            i = np.argmin(np.abs(Vcf - c["V"])) if Vcf.size else None
            assert i is not None and abs(Vcf[i] - c["V"]) < 1e-8 * Vcf[i]  # bisection 1e-11
            assert abs(wcf[i] - c["omega"]) < 1e-6 * wcf[i]  # eigenvalue at the bracket
        # at each closed-form point the eigenvalues contain +-i omega
        for Vh, wh in zip(Vcf, wcf):
            ev = analysis.characteristic(model, Vh, L, S, z, B).eigenvalues()
            k = np.argmin(np.abs(ev - 1j * wh))
            assert abs(ev[k] - 1j * wh) < 1e-7 * wh
        found += Vnum.size
    assert found > 0  # the cases do contain damped Hopf boundaries


def _jacobian_eigs(tyre, p, eps=1e-7):
    """Eigenvalues (1/s) of the linearised caster + tyre from the tyre's own rates."""
    n = 2 + tyre.n_states

    def f(x):
        k = kinematics(x, p, p.v)
        kin = Kinematics(*(float(k[f]) for f in ("u", "v_y", "r", "psi", "y_c", "ydot_c")))
        zdot, out = tyre.rates(0.0, x[2:], kin, None)
        return np.concatenate([[x[1], (-p.b_t * x[1] + out.M_z - p.l * out.F_y) / p.J_A],
                               zdot])

    A = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        A[:, j] = (f(e) - f(-e)) / (2 * eps)
    return np.linalg.eigvals(A)


@pytest.mark.parametrize("model", POINT)
def test_characteristic_polynomial_is_the_models_own(model, table2_path):
    # the char. polynomial (docs/tyre_models.md) against the Jacobian of the tyre's rates
    p = load_params(table2_path).replace(v=0.6)
    d = to_dimensionless(p)
    lam = analysis.characteristic(model, d.V, d.L, d.Sigma, d.zeta, d.B).eigenvalues()
    s_poly = np.sort_complex(lam * p.v / (2 * p.a))
    s_jac = np.sort_complex(_jacobian_eigs(MODELS[model](p), p))
    assert np.allclose(s_poly, s_jac, rtol=1e-6, atol=1e-6)  # central differences ~1e-9


POINTS = [("table1_point_M.toml", None), ("table2_rig.toml", None), ("table2_rig.toml", 0.6)]


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("where", POINTS, ids=["M", "rig", "rig-v0.6"])
def test_roots_agree_with_own_simulation(model, where):
    from pathlib import Path
    fname, v = where
    p = load_params(Path(__file__).resolve().parents[1] / "scenarios" / "params" / fname)
    if v is not None:
        p = p.replace(v=v)
    d = to_dimensionless(p)
    tyre = MODELS[model](p)
    lr = tyre.characteristic(d).analyse()
    s = lr.rightmost * p.v / (2 * p.a)
    # at least 40 steps per delay 2a/v, and |s| h <= 0.1 (the C_alpha-matched brush's
    # 7.5 Hz mode at the rig's 0.145 m/s needs 260 steps per delay)
    tau = 2 * p.a / p.v
    spd = max(40, 2 * math.ceil(abs(s) * tau / 0.2))
    r = simulate(tyre, p, t_end=6.0, psidot0=1e-5, steps_per_delay=spd)  # |psi| < 1e-4
    assert np.max(np.abs(r.psi)) < 1e-3
    if abs(s.imag) > 1e-9:
        fm = fit_mode(r.t, r.psi)
        assert abs(fm["growth_rate"] - s.real) < 0.01 * abs(s.real)  # issue 6: within 1 %
        assert abs(2 * math.pi * fm["frequency_hz"] - s.imag) < 0.01 * s.imag
    else:
        sel = r.t >= 3.0
        g = np.polyfit(r.t[sel], np.log(np.abs(r.psi[sel])), 1)[0]
        assert abs(g - s.real) < 0.01 * abs(s.real)


@pytest.mark.parametrize("model", ["von_schlippe", "straight_tangent"])
@pytest.mark.parametrize("z", [0.0, 0.01])
def test_string_shape_models_keep_the_exact_steady_state(model, z):
    # lambda -> 0: eq. (15) of the paper, damping term included
    for L in (-0.5, 1.0, 5.0, 30.0):
        d = DimensionlessParams(V=0.3, L=L, Sigma=2.0, zeta=z, B=3.0)
        ch = analysis.characteristic(model, d.V, d.L, d.Sigma, d.zeta, d.B)
        assert abs(ch(0.0).real / 2.0 - D0(d)) < 1e-12 * (1 + abs(D0(d)))  # d(0) = 2


@pytest.mark.parametrize("model", ["pacejka_relaxation", "tmeasy"])
def test_point_models_steady_state_undamped(model):
    for L in (-0.5, 1.0, 5.0, 30.0):
        d = DimensionlessParams(V=0.3, L=L, Sigma=2.0, zeta=0.0, B=0.0)
        ch = analysis.characteristic(model, d.V, d.L, d.Sigma, d.zeta, d.B)
        assert abs(ch(0.0).real / 2.0 - D0(d)) < 1e-12 * (1 + abs(D0(d)))


@pytest.mark.parametrize("model", list(MODELS))
def test_steady_cornering_force_and_moment(model, table1_path):
    # steady slip alpha: F_y = C_alpha alpha, M_z = -C_M alpha (the string's), b = 0
    p = load_params(table1_path).replace(b=0.0)
    tyre = MODELS[model](p)
    alpha = 1e-7  # TMeasy's curve deviates from C_alpha s by ~ s/s_M = 3e-7 relative
    kin = Kinematics(u=p.v, v_y=-p.v * alpha, r=0.0, psi=alpha, y_c=0.0, ydot_c=0.0)
    if tyre.delay:  # a steady history: ground positions drift with y_c' = u sin(psi) + v_y = 0
        class Steady:
            steps = 40

            def kin(self, lags):
                n = len(lags)
                return {"psi": np.full(n, alpha), "y_c": np.zeros(n), "r": np.zeros(n),
                        "ydot_c": np.zeros(n)}

            def z(self, lags):
                return np.full((len(lags), 1), p.sigma * alpha), np.zeros((len(lags), 1))
        past = Steady()
    else:
        past = None
    # steady internal state: solve zdot = 0 by a few Newton steps on the model's own rates
    zs = np.zeros(tyre.n_states)
    for _ in range(20):
        f0, _ = tyre.rates(0.0, zs, kin, past)
        J = np.array([[(tyre.rates(0.0, zs + 1e-12, kin, past)[0][0] - f0[0]) / 1e-12]])
        zs = zs - np.linalg.solve(J, f0) if abs(J[0, 0]) > 0 else zs
    _, out = tyre.rates(0.0, zs, kin, past)
    pp = tyre.wheel
    C, CM = cornering_stiffness(pp), aligning_stiffness(pp)
    assert abs(out.F_y - C * alpha) < 1e-6 * C * alpha   # Newton + differences
    assert abs(out.M_z + CM * alpha) < 1e-6 * CM * alpha


def test_tmeasy_curve_and_nonlinear_bound(table1_path):
    p = load_params(table1_path)
    tm = TMeasy(p)
    s = np.linspace(-5 * tm.sS, 5 * tm.sS, 2001)
    F = tm.force_curve(s)
    assert abs(np.max(F) - p.mu_s * p.F_z) < 1e-9 * p.F_z          # maximum F_M = mu_s F_z
    assert abs(F[-1] - p.mu_d * p.F_z) < 1e-12 * p.F_z             # sliding F_S = mu_d F_z
    ds = 1e-9 * tm.sM
    assert abs(tm.force_curve(ds) / ds - cornering_stiffness(p)) < 1e-6 * cornering_stiffness(p)
    assert np.allclose(F, -tm.force_curve(-s))                     # odd
    # the force never exceeds F_M in a large-amplitude simulation (short caster: unstable)
    pp = p.replace(l=0.5 * (p.a + p.sigma), v=0.8)
    r = simulate(TMeasy(pp), pp, t_end=4.0, psidot0=-2.0)
    assert np.max(np.abs(r.F_y)) < 1.05 * p.mu_s * p.F_z  # d_y part can exceed F^S slightly
    assert np.all(r.P_slip >= -1e-9)                              # slip power dissipates


def test_bad_input_is_a_parameter_error(table1_path):
    p = load_params(table1_path)
    with pytest.raises(ParameterError, match="tm_sS_rel"):
        TyreModelParams(tm_sS_rel=0.5)
    with pytest.raises(ParameterError, match="tm_sM_rel"):
        TyreModelParams(tm_sM_rel=-1.0)
    with pytest.raises(ParameterError, match="sigma"):
        VonSchlippe(p.replace(sigma=0.0))
    with pytest.raises(ParameterError, match="sigma"):
        StraightTangent(p.replace(sigma=0.0))
    for cls in MODELS.values():
        with pytest.raises(ParameterError, match="'v'"):
            cls(p.replace(v=0.0))
    from towedwheel.tyres.benchmark import BenchmarkConfig
    with pytest.raises(ParameterError, match="unknown tyre model"):
        BenchmarkConfig(models=["pacejka", "tmeasy"])


def test_brush_point_is_the_wheel_with_sigma_zero(table2_path):
    # the brush's own dimensionless point = eqs. (8)-(10) of the same wheel with sigma = 0
    from towedwheel.tyres.brush import brush_point
    p = load_params(table2_path).replace(v=0.6)
    got = brush_point(to_dimensionless(p))
    want = to_dimensionless(p.replace(sigma=0.0))
    for f in ("V", "L", "Sigma", "zeta", "B"):
        assert abs(getattr(got, f) - getattr(want, f)) <= 1e-12 * (1 + abs(getattr(want, f)))


@pytest.mark.parametrize("model", ["von_schlippe", "stretched_string"])   # states that move
def test_fmu_adapters_delayed_states_one_at_a_time_are_the_vectors(model, table2_path):
    """The tyre FMU adapter's history (tyres/fmu_adapter.py ``_History``) read one time at
    a time (the scalar paths ``_z1``, ``_kin1``, taken by the models' single lags) equals
    the vectorised read at the same times: before the start (the steady state), inside
    the stored steps (the cubic Hermite of the state and its rate, the Lagrange cubic of
    the inputs) and ahead of them within the running step (first-order extrapolation
    from the step's start).  40 communication steps of 0.37 delay sub-steps with varying
    kinematics; 1e-12 of the values' scale (the same formulas, numpy's powers)."""
    from towedwheel.tyres.fmu_adapter import TyreStepper
    p = load_params(table2_path).replace(v=0.6)
    st = TyreStepper(MODELS[model](p), n_delay=10)
    h = 0.37 * st.h_d
    for k in range(40):
        t = k * h
        st.do_step(st.t, h, Kinematics(u=0.6, v_y=0.01 * math.sin(7 * t),
                                       r=0.2 * math.cos(5 * t), psi=0.01 * math.sin(5 * t)))
    past = st._past
    past.t_c = st.t
    # a running step from half a step back, with a rate of its own (its extrapolation)
    st._cur, st._cur_t = (st.z, np.linspace(0.1, 0.3, st.nz)), st.t - 0.5 * h
    lags = np.concatenate([np.linspace(-0.9, 0.0, 7),        # ahead: the running step
                           np.linspace(0.05, 12.0, 31),      # inside the history
                           np.linspace(60.0, 70.0, 3)])      # before the start
    X, D = past.z(lags)
    K = past.kin(lags)
    inside = (lags > 0.0) & (lags < 12.5)
    assert np.all(np.abs(D[inside]) > 0) and np.all(np.abs(D[lags < 0]) > 0)
    sx, sd = np.max(np.abs(X)), np.max(np.abs(D))
    for i, lag in enumerate(lags):
        x1, d1 = past.z([lag])
        assert np.max(np.abs(x1[0] - X[i])) <= 1e-12 * sx, lag
        assert np.max(np.abs(d1[0] - D[i])) <= 1e-12 * sd, lag
        k1 = past.kin([lag])
        for f in K:
            assert abs(k1[f][0] - K[f][i]) <= 1e-12 * max(1.0, np.max(np.abs(K[f]))), (f, lag)



def test_caster_delayed_states_at_half_steps_are_exact_for_a_cubic(table2_path):
    """The caster's history (tyres/caster.py ``_Past``) at a half step between stored
    steps is the cubic Hermite of the two ends' states and rates: exact for a cubic in
    time, its value and its rate (the RK4 stages at t + h/2 read these; a wrong weight
    makes the scheme lower order).  At whole steps the stored values; before the start,
    zero.  1e-12 of the scale (rounding)."""
    from towedwheel.tyres.caster import _Past
    p = load_params(table2_path)
    h, N = 0.01, 30
    t = h * np.arange(N)
    c = np.array([[0.3, -1.0, 2.0, 5.0], [-0.2, 0.7, -3.0, 4.0], [1.0, 0.1, 0.5, -6.0]])

    def cubic(s):       # three state components, each a cubic in time
        return np.stack([k[0] + s * (k[1] + s * (k[2] + s * k[3])) for k in c], axis=-1)

    def rate(s):
        return np.stack([k[1] + s * (2 * k[2] + s * 3 * k[3]) for k in c], axis=-1)
    past = _Past(cubic(t), rate(t), 10, h, p, p.v)
    past.n = 20
    lags = np.array([0, 3, 7, 19, 22])
    for theta, s_off in ((0.5, 0.5), (0.0, 0.0), (1.0, 1.0)):
        past.theta = theta
        x, d = past._state(lags)
        s = h * (past.n - lags + s_off)
        ok = (past.n - lags) >= 0
        assert np.allclose(x[ok], cubic(s[ok]), rtol=0, atol=1e-12)
        assert np.allclose(d[ok], rate(s[ok]), rtol=0, atol=1e-12)
        assert np.all(x[~ok] == 0.0) and np.all(d[~ok] == 0.0)


# a pushed caster with von Schlippe's tyre (Sigma, zeta of point M, B = 0): certified
# counts 2 at V = 0.05, 0 at 0.0925, 1 from 0.0964 on (measured: 0.2, 0.5, 1.0); the odd
# change between 0.0925 and 0.0964 is a real root crossing lambda = 0 (a complex pair
# changes the count by two)
PUSHED = ("von_schlippe", -0.7, 2.0, 0.01, 0.0)


def test_crossing_candidates_include_a_static_divergence_of_a_delay_model():
    """crossing_candidates lists every V at which a root lies on the imaginary axis, the
    static ones (lambda = 0: D(0) = p(0) + r(0) e^0 = 0, the delayed part included) too:
    for the pushed caster one candidate lies between 0.0925 and 0.0964, and the
    certified counts (the argument principle, independent of the candidates) are 0 just
    below it and 1 just above (1e-5 of V: the root is then ~1e-5 off the axis, beyond the
    count's tolerance of a root on the contour)."""
    m, L, S, z, B = PUSHED
    assert (analysis.n_unstable(m, 0.0925, L, S, z, B),
            analysis.n_unstable(m, 0.0964, L, S, z, B)) == (0, 1)
    cand = analysis.crossing_candidates(m, L, S, z, B, 0.004, 1.2)
    inside = [float(c) for c in cand if 0.0925 < c < 0.0964]
    assert inside, cand
    V0 = inside[-1]
    assert (analysis.n_unstable(m, V0 * (1 - 1e-5), L, S, z, B),
            analysis.n_unstable(m, V0 * (1 + 1e-5), L, S, z, B)) == (0, 1)


def test_stability_changes_along_V_agree_with_the_certified_counts_between_them():
    """stability_changes_along_V for the pushed caster: between consecutive reported
    changes (and before the first, after the last) the certified count at the interval's
    middle is zero or not as the changes say, and the last change is to unstable: the
    static divergence just above the stable window (0.0923, 0.0926), omega 0 (a real
    root).  Before the twenty-first session the count beside that candidate was -1 (a
    root within the contour's tolerance of the axis) on the window's side, the pair of
    certified counts 0 and 1 around it was never compared, and the line was reported
    stable for all V > 0.0923 although the count is 1 there."""
    m, L, S, z, B = PUSHED
    ch = analysis.stability_changes_along_V(m, L, S, z, B)
    assert [(c["from"] > 0, c["to"] > 0) for c in ch] == [(True, False), (False, True)], ch
    assert 0.0925 < ch[-1]["V"] < 0.0964 and ch[-1]["omega"] == pytest.approx(0.0, abs=1e-6)
    edges = [0.004] + [c["V"] for c in ch] + [1.2]
    sides = [ch[0]["from"] > 0] + [c["to"] > 0 for c in ch]
    for a, b, unstable in zip(edges, edges[1:], sides):
        assert (analysis.n_unstable(m, 0.5 * (a + b), L, S, z, B) > 0) == unstable, (a, b)


@pytest.mark.parametrize("x0", [-3.0, -1.0, 0.0])
def test_quasi_polynomial_roots_against_lambert_w(x0):
    """mut22a: the tyre models' root machinery (charfun.QuasiPolynomial: root radius,
    certified count, listing) on a quasi-polynomial with roots in closed form:
    lambda + a + b e^-lambda = 0 is mu e^mu = -b e^a with mu = lambda + a, so the roots
    are W_k(-b e^a) - a over the branches k of Lambert's W (a = 1, b = 2: one pair near
    -0.09 +- 2i, the others going left like ln(2/(2 pi k))).  The radius for
    Re lambda >= x0 (-shift) must hold every such root (it needs the factor e^shift of
    |e^-lambda|: without it the count at x0 = -3 missed 12 of 14 roots); the count is the
    number of branches with Re > x0 (exact) and the listing those roots (1e-10: Newton
    to ~1e-13, scipy's lambertw to rounding).  Branches |k| <= 30 reach Re ~ -4.5."""
    from scipy.special import lambertw

    from towedwheel.tyres.charfun import QuasiPolynomial
    a, b = 1.0, 2.0
    w = np.array([lambertw(-b * math.exp(a), k) - a for k in range(-30, 31)])
    assert np.all(np.abs(w + a + b * np.exp(-w)) < 1e-12 * (1 + np.abs(w)))
    right = w[w.real > x0]
    q = QuasiPolynomial([a, 1.0], [b])
    assert np.all(np.abs(w[w.real >= x0]) < q.radius(-x0))
    assert q.count_right_of(x0) == right.size
    got = q.roots_in_region(x0)
    assert got.size == right.size
    for r in right:
        assert np.min(np.abs(got - r)) < 1e-10 * (1 + abs(r))


@pytest.mark.parametrize("p, r", [([1.0, 1.0], [0.0, 2.0]), ([1.0, 1.0], [1.0, 0.0, 1.0]),
                                  ([2.0, 0.0, 1.0], [0.0, 0.0, 0.5])])
def test_a_neutral_or_advanced_quasi_polynomial_is_refused(p, r):
    """mut22a: the root machinery needs a retarded quasi-polynomial (deg r < deg p: then
    D ~ p's leading term far out and the root radius exists); with deg r >= deg p
    (neutral, e.g. lambda + 1 + 2 lambda e^-lambda) infinitely many roots lie in a
    vertical strip, or (advanced) go to the right: no radius exists and the count would
    be wrong; refused.  With deg p raised to deg r + 1 (retarded) it is taken."""
    from towedwheel.tyres.charfun import QuasiPolynomial
    with pytest.raises(ValueError, match="neutral or advanced"):
        QuasiPolynomial(p, r)
    QuasiPolynomial(p + [0.0] * (len(r) - len(p)) + [1.0], r)      # retarded


@pytest.mark.parametrize("method", ["count_right_of", "roots_in_region"])
@pytest.mark.parametrize("q", [([1.0, 1.0], [2.0]), ([2.0, 3.0, 1.0], None)],
                         ids=["retarded", "polynomial"])
@pytest.mark.parametrize("bad", [math.inf, math.nan, -math.inf, -1e9, -800.0, "0", True])
def test_the_tyre_root_machinery_checks_the_left_edge_x0(bad, q, method):
    """probe22c: QuasiPolynomial took x0 unchecked while eq. (14)'s roots got
    ``_check_x0`` (probe22a): inf counted 0 roots and listed an empty 'complete' list,
    nan was a LinAlgError (a polynomial: 0 roots), -1e9 an OverflowError.  The same rule
    now: x0 a finite number in [X0_MIN, inf), refused in one ParameterError naming it."""
    from towedwheel.params import ParameterError
    from towedwheel.tyres.charfun import QuasiPolynomial
    with pytest.raises(ParameterError, match=r"x0 = .* \[-700, inf\)"):
        getattr(QuasiPolynomial(*q), method)(bad)


def test_the_tyre_listing_stops_at_the_collocation_cap(monkeypatch):
    """probe22c: QuasiPolynomial.roots_in_region grew its collocation size M by 1.5x six
    times without ``linear.roots.M_MAX`` (eq. (14)'s cap: past it a listing runs for
    minutes and then fails).  The candidates are emptied so that the listing must grow M,
    and the cap lowered to 30 (the first M is 20): no collocation above the cap is built,
    and the RootListError names the count and M_MAX."""
    from towedwheel.errors import RootListError
    from towedwheel.linear import roots as R
    from towedwheel.tyres.charfun import QuasiPolynomial
    sizes = []

    def no_candidates(p, r, M):
        sizes.append(M)
        return np.zeros(0, dtype=complex)

    monkeypatch.setattr(R, "M_MAX", 30)
    monkeypatch.setattr(R, "spectral_candidates_qp", no_candidates)
    q = QuasiPolynomial([1.0, 1.0], [2.0])
    with pytest.raises(RootListError, match=r"counts \d+ right of Re lambda = -1, .*"
                       r"M_MAX = 30"):
        q.roots_in_region(-1.0)
    assert sizes and max(sizes) <= 30


def test_the_tyre_listing_builds_a_collocation_of_exactly_m_max(monkeypatch, table2_path):
    """mut22d: the cap is on sizes above M_MAX, as in eq. (14)'s listing
    (linear.roots.roots_in_region: 'if M > M_MAX: break', so M = M_MAX itself is built).
    With no candidates the tyre listing's sizes are 20, then 1.5 M + 4 = 34, 55, ...; with
    M_MAX = 34 the sizes built are 20 and 34 (exact integers), none above, and eq. (14)'s
    listing started at M = 34 builds that one too."""
    from towedwheel.errors import RootListError
    from towedwheel.linear import roots as R
    from towedwheel.params import to_dimensionless
    from towedwheel.tyres.charfun import QuasiPolynomial
    sizes: list[int] = []

    def no_candidates(p, *args):
        sizes.append(args[-1])
        return np.zeros(0, dtype=complex)

    monkeypatch.setattr(R, "M_MAX", 34)
    monkeypatch.setattr(R, "spectral_candidates_qp", no_candidates)
    monkeypatch.setattr(R, "spectral_candidates", no_candidates)
    with pytest.raises(RootListError, match="M_MAX = 34"):
        QuasiPolynomial([1.0, 1.0], [2.0]).roots_in_region(-1.0)
    assert sizes == [20, 34]
    sizes.clear()
    d = to_dimensionless(load_params(table2_path))        # 3 roots right of -1
    with pytest.raises(RootListError):
        R.roots_in_region(d, -1.0, M=34)
    assert sizes == [34]
