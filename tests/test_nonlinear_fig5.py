"""Fig. 5 of the paper at point M (Table 1): psi(0) = 0, q(x, 0) = 0, psidot(0) = -2 rad/s.

Default run: the fast scheme, 60 s, with and without sliding (about 1 s each).
Opt-in (TOWEDWHEEL_SLOW=1): the reference scheme and the mesh-convergence table."""

import math
import os

import numpy as np
import pytest

from towedwheel.nonlinear import make_solver, simulate
from towedwheel.nonlinear.simulate import spectral_peak
from towedwheel.params import SolverOptions, TowedWheelParams

M = TowedWheelParams()
FIG5 = dict(psi0=0.0, psidot0=-2.0)
slow = pytest.mark.skipif(not os.environ.get("TOWEDWHEEL_SLOW"),
                          reason="slow: set TOWEDWHEEL_SLOW=1")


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
    assert r.summary["growth_rate_per_s"] is not None  # grew from the linear instability


def test_with_sliding_micro_shimmy(runs):
    r = runs[True]
    a = r.summary["amplitude_rad"]
    assert 1e-3 < a < 0.016                            # below 0.016 rad, not decayed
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


@slow
@pytest.mark.slow
def test_reference_without_sliding_agrees_with_fast():
    ref = simulate(M, SolverOptions(scheme="reference", sliding=False, n=200), t_end=60.0,
                   initial=FIG5)
    fast = simulate(M, SolverOptions(sliding=False), t_end=60.0, initial=FIG5)
    a0, a1 = ref.summary["amplitude_rad"], fast.summary["amplitude_rad"]
    f0, f1 = ref.summary["frequency_hz"], fast.summary["frequency_hz"]
    assert abs(a1 - a0) < 0.02 * a0 and abs(f1 - f0) < 0.01 * f0     # 2 % / 1 %
    assert ref.summary["energy_residual"] < 1e-3


def _reference_on_fast_orbit(n, t_start=36.0, t_run=24.0, relax_tol=1e-4):
    """The reference with sliding is far too slow through the large initial transient
    (explicit relaxation, about 0.005 x real time); start it on the fast scheme's
    micro-shimmy orbit at t_start and let it run t_run seconds."""
    f = make_solver(M, SolverOptions(n=n), **FIG5)
    f.run(int(round(t_start / f.dt)))
    r = make_solver(M, SolverOptions(scheme="reference", n=n, relax_tol=relax_tol),
                    psi0=f.psi, psidot0=f.psidot, q0=f.q)
    rec = r.run(int(round(t_run / r.dt)), every=10)
    t = np.arange(1, len(rec) + 1) * 10 * r.dt
    psi = rec[:, 0]
    sel = t >= t[-1] - 12.0
    return 0.5 * np.ptp(psi[sel]), spectral_peak(t[sel], psi[sel])


@slow
@pytest.mark.slow
def test_reference_with_sliding_agrees_with_fast():
    a_ref, f_ref = _reference_on_fast_orbit(100)
    fast = simulate(M, SolverOptions(), t_end=60.0, initial=FIG5)
    a, f = fast.summary["amplitude_rad"], fast.summary["frequency_hz"]
    assert abs(a - a_ref) < 0.02 * a_ref and abs(f - f_ref) < 0.01 * f_ref   # 2 % / 1 %
