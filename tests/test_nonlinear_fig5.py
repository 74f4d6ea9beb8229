"""Fig. 5 of the paper at point M (Table 1): psi(0) = 0, q(x, 0) = 0, psidot(0) = -2 rad/s.

The fast scheme, 60 s, with and without sliding (about 1 s each), and its agreement with
the paper's reference scheme (a few seconds).  The tight pins of these numbers (stored
references, convergence bands) are in test_pinned_physics.py."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from towedwheel.nonlinear import make_solver, simulate
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import spectral_peak
from towedwheel.params import TowedWheelParams

M = TowedWheelParams()
FIG5 = dict(psi0=0.0, psidot0=-2.0)
# the converged values of benchmarks/study_convergence.py (mesh and step refined together)
FINE_M = json.loads((Path(__file__).resolve().parent / "reference" / "pinned_physics.json")
                    .read_text())["cases"]["M"]["converged"]


@pytest.fixture(scope="module")
def runs():
    return {sl: simulate(M, SolverOptions(sliding=sl), t_end=60.0, initial=FIG5)
            for sl in (False, True)}


def _amp(res, t0, t1):
    sel = (res.time >= t0) & (res.time <= t1)
    return 0.5 * np.ptp(res["psi"][sel])


def test_without_sliding_periodic_orbit_below_pi_over_4(runs):
    r = runs[False]
    a = r.summary["amplitude_rad"]
    assert 0.5 < a < math.pi / 4                       # "somewhat below pi/4"
    assert abs(_amp(r, 36, 48) - a) < 0.01 * a         # settled: last two 12 s agree 1 %
    assert r.summary["q_max_m"] > 0.05                 # large deformation (paper ~0.1 m)
    # grew from the linear instability: the envelope fit runs up to 30 % of the saturated
    # amplitude, where the geometric nonlinearity already lowers the rate (measured
    # 0.1086 1/s against Re lambda v/(2a) = 0.1178 1/s from (14), -8 %); the 1 % check of
    # the linear regime against (14) is tests/test_nonlinear_linear.py
    g_lin = 0.0312587 * M.v / (2 * M.a)                # point M's root (test_pinned_physics)
    assert abs(r.summary["growth_rate_per_s"] / g_lin - 1) < 0.12


def test_with_sliding_micro_shimmy(runs):
    r = runs[True]
    a = r.summary["amplitude_rad"]
    assert 1e-3 < a < 0.016                            # paper: below 0.016 rad, not decayed
    # issue 12: within 2 % of the converged value (n = 1600, tests/reference; measured
    # -1.0 % at the default n = 150; pinned tightly in test_pinned_physics.py)
    assert abs(a / FINE_M["amplitude_rad"] - 1) < 0.02
    assert abs(r.summary["mean_slip_power_w"] / FINE_M["mean_slip_power_w"] - 1) < 0.02
    assert r.summary["growth_rate_per_s"] is None      # no exponential growth phase:
    # sliding caps the amplitude during the first oscillations
    assert r.summary["mean_slip_power_w"] > 0          # micro-slips dissipate
    assert r.summary["q_max_m"] < 0.1 * runs[False].summary["q_max_m"]


def test_spectral_peaks_near_fn_lower_with_sliding(runs):
    fn = M.f_n
    f0 = runs[False].summary["frequency_hz"]
    f1 = runs[True].summary["frequency_hz"]
    assert abs(f0 - fn) < 0.05 * fn and abs(f1 - fn) < 0.05 * fn    # near f_n = 2 Hz
    assert f1 < f0                                                  # lower with sliding


@pytest.mark.parametrize("sliding", [False, True])
def test_energy_balance_closes(runs, sliding):
    r = runs[sliding]
    e = r.energy
    assert r.summary["energy_residual"] < 1e-3         # of the energy dissipated (visc+slip)
    assert e["W_visc"] > 0 and (e["W_slip"] > 0) == sliding


def test_reference_without_sliding_agrees_with_fast():
    """The paper's scheme (RK3, upwind, n = 100) and the fast scheme, 60 s at M without
    sliding: measured differences 0.006 % in amplitude and 0.002 % in frequency; the
    bands (0.1 %, 0.05 %) are the reference scheme's own discretisation error at n = 100
    (its amplitude moves by 0.03 % from n = 50 to n = 100)."""
    ref = simulate(M, SolverOptions(scheme="reference", sliding=False, n=100), t_end=60.0,
                   initial=FIG5)
    fast = simulate(M, SolverOptions(sliding=False, n=100), t_end=60.0, initial=FIG5)
    a0, a1 = ref.summary["amplitude_rad"], fast.summary["amplitude_rad"]
    f0, f1 = ref.summary["frequency_hz"], fast.summary["frequency_hz"]
    assert abs(a1 - a0) < 1e-3 * a0 and abs(f1 - f0) < 5e-4 * f0
    assert ref.summary["energy_residual"] < 1e-3


def _reference_on_fast_orbit(n, t_start=36.0, t_run=4.0, window=2.0, relax_tol=1e-4):
    """The reference with sliding is far too slow through the large initial transient
    (explicit relaxation, about 0.005 x real time); start it on the fast scheme's
    micro-shimmy orbit at t_start and let it run t_run seconds.  Returns the amplitude,
    frequency and mean slip power of the last ``window`` seconds for the reference and
    for the fast scheme over the same window."""
    f = make_solver(M, SolverOptions(n=n), **FIG5)
    f.run(int(round(t_start / f.dt)))
    r = make_solver(M, SolverOptions(scheme="reference", n=n, relax_tol=relax_tol),
                    psi0=f.psi, psidot0=f.psidot, q0=f.q)
    out = {}
    for name, s in (("reference", r), ("fast", f)):
        rec = s.run(int(round(t_run / s.dt)), every=1)
        t = np.arange(1, len(rec) + 1) * s.dt
        sel = t >= t[-1] - window
        psi = rec[sel, 0]
        out[name] = (0.5 * np.ptp(psi), spectral_peak(t[sel], psi), float(np.mean(rec[sel, 11])))
    return out


def test_reference_with_sliding_agrees_with_fast():
    """Both schemes on the micro-shimmy orbit at M with sliding (n = 100, the kinetic
    rule), 4 s from the fast scheme's state at 36 s, last 2 s (4 periods).  Measured:
    amplitude 0.04 %, frequency 0.14 %, mean slip power 0.34 % apart (with the paper's
    rule and the jump's loss counted as viscous the slip powers were 4.6 % apart).
    Bands: 0.5 % and 0.3 % (the schemes' difference on the settled 12 s window, plus
    the short window), slip power 1 % (three times the measured difference: the direct
    and the explicit relaxation split the dissipation the same way)."""
    out = _reference_on_fast_orbit(100)
    (a_ref, f_ref, p_ref), (a, f, p) = out["reference"], out["fast"]
    assert abs(a - a_ref) < 5e-3 * a_ref and abs(f - f_ref) < 3e-3 * f_ref
    assert abs(p - p_ref) < 0.01 * p_ref


def test_schemes_agree_under_hitch_motion():
    """Both schemes under a hitch lane change (0.3 m in 1 s from t = 0.5 s, quintic, with
    its consistent lateral acceleration), 3 s at M without sliding, n = 100, with a heavy
    caster (m = 40 kg, l_c = 0.3 m) so that the hitch's inertia moment m l_c wdot cos(psi)
    matters: the caster angles agree to 1 % of their peak (measured 0.36 %, the schemes'
    discretisation difference); the same run with that moment's sign flipped differs by
    13.6 %."""
    def lane(t, Y=0.3, T=1.0, t0=0.5):
        s = min(max((t - t0) / T, 0.0), 1.0)
        inside = t0 < t < t0 + T
        w = Y * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / T if inside else 0.0
        wd = Y * (60 * s - 180 * s ** 2 + 120 * s ** 3) / T ** 2 if inside else 0.0
        return w, wd

    heavy = M.replace(m=40.0, l_c=0.3)
    inputs = {"w": lambda t: lane(t)[0], "wdot": lambda t: lane(t)[1]}
    out = {}
    for scheme in ("fast", "reference"):
        r = simulate(heavy, SolverOptions(scheme=scheme, sliding=False, n=100), t_end=3.0,
                     inputs=inputs, initial=dict(psi0=0.0, psidot0=0.0))
        out[scheme] = (r.time, r["psi"])
    tf, pf = out["fast"]
    pr_on_f = np.interp(tf, *out["reference"])
    peak = np.max(np.abs(pf))
    assert peak > 0.1
    assert np.max(np.abs(pf - pr_on_f)) < 0.01 * peak
