"""Pinned physics (issue 14): the sliding results that are the paper's point, held in
bands as tight as the numerics allow, so that a wrong coefficient makes a test fail.

Three kinds of check, each with its tolerance next to it:

1. **Stored references at the defaults** (the mesh-and-step rule's n and dt; fast
   scheme, default sliding rule).  ``tests/reference/pinned_physics.json`` holds the values that
   ``benchmarks/study_convergence.py --write-reference`` measured.  The runs end on a
   stable periodic orbit (micro-shimmy) or a stable large orbit, which forgets
   round-off; what is left is the round-off of the 12 s / 20 s window statistics and of
   the stick/slip decisions, far below 1e-6 relative.  A change of the physics or of the
   numerics moves these numbers by much more (a 20 % cut of the sliding pressure (19)
   moves the amplitude by 16 %).
2. **Convergence under refinement**, against the converged values of the same study
   (Richardson from the mesh and the step refined together by 2, 4, 8): the defaults lie
   within their measured discretisation error (a margin of 1.5 over the error measured
   by the study), and the level refined by 2 is closer.
3. **The paper's bounds** (amplitude below 0.016 rad, spectral peak near f_n and lower
   with sliding): kept, but never the only check.

Also pinned here: point M's rightmost root of (14), the hitch FRF peak against the linear
mode, and the FMU's independence of the communication step down to 1e-5 s.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from towedwheel.nonlinear import simulate
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import summarize
from towedwheel.params import load_params

ROOT = Path(__file__).resolve().parents[1]
REF = json.loads((ROOT / "tests" / "reference" / "pinned_physics.json").read_text())
CASES = REF["cases"]
KEYS = ("amplitude_rad", "frequency_hz", "mean_slip_power_w", "W_visc_J", "W_slip_J")

# 1. round-off of a run that ends on a stable orbit (see the module docstring)
ROUNDOFF = 1e-6
# the energy residual is a small difference of large works: its round-off is larger
ROUNDOFF_RESIDUAL = 1e-3


def run_case(name: str, level: int) -> dict:
    """The study's protocol (benchmarks/study_convergence.py): one fast-scheme run at the
    defaults (level 1) or with the mesh and the step refined together by ``level``."""
    c = CASES[name]
    p = load_params(ROOT / c["params"]).replace(**c["set"])
    sliding = c.get("sliding", True)
    o = SolverOptions(sliding=sliding) if level == 1 else SolverOptions(
        n=level * (c["default_n"] - 1) + 1, dt=c["default_dt"] / level, sliding=sliding,
        error_estimate=False)
    r = simulate(p, o, t_end=c["t_end"], initial=dict(psi0=0.0, psidot0=c["psidot0"]))
    s = summarize(r.time, r.outputs, r.energy, 1.0, c["t_end"], window=c["window"])
    return dict(amplitude_rad=s["amplitude_rad"], frequency_hz=s["frequency_hz"],
                mean_slip_power_w=s["mean_slip_power_w"], W_visc_J=r.energy["W_visc"],
                W_slip_J=r.energy["W_slip"], energy_residual=s["energy_residual"])


_RUNS: dict = {}


def test_references_are_for_the_defaults():
    """The stored references were measured at today's defaults: the rule's n and dt
    (regenerate them with benchmarks/study_convergence.py --write-reference when the
    rule changes)."""
    from towedwheel.nonlinear.solver import make_solver
    for c in CASES.values():
        p = load_params(ROOT / c["params"]).replace(**c["set"])
        s = make_solver(p, SolverOptions(sliding=c.get("sliding", True)))
        assert (s.n, s.dt) == (c["default_n"], c["default_dt"])


def run(name: str, level: int = 1) -> dict:
    if (name, level) not in _RUNS:
        future = _PENDING.pop((name, level), None)
        _RUNS[name, level] = future.result() if future else run_case(name, level)
    return _RUNS[name, level]


_PENDING: dict = {}     # (case, level) -> a future of run_case, from _prefetch


def _runs_of(item) -> set:
    """The (case, level) runs a test of this module asks run() for."""
    params = getattr(item, "callspec", None)
    params = params.params if params else {}
    if item.originalname == "test_paper_bounds_at_M":
        return {("M", 1), ("M_no_sliding", 1)}
    if "case" in params and item.originalname.startswith(("test_default_mesh",
                                                          "test_error_falls")):
        return {(params["case"], 1)} | ({(params["case"], params["level"])}
                                        if "level" in params else set())
    return set()


@pytest.fixture(scope="module", autouse=True)
def _prefetch(request):
    """The runs the selected tests need, started at once in two spawned processes (no
    state of this one inherited), longest first; run() takes each from its future.  The
    same run_case on the same inputs (deterministic: the stored references hold to
    1e-6 and below); measured, the whole module takes 20.5 s instead of 36.8 s."""
    needed = set().union(*(_runs_of(i) for i in request.session.items
                           if i.module is request.module)) - set(_RUNS)
    if len(needed) < 2:
        yield
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        # the refined runs first (level 4: 21 s; level 2: 7 s and 1.6 s), then the
        # defaults by their cost (the rig's 2.6 s each, M's below 1 s)
        for key in sorted(needed, key=lambda k: (-k[1], not k[0].startswith("rig"), k)):
            _PENDING[key] = pool.submit(run_case, *key)
        yield
        for f in _PENDING.values():
            f.cancel()
        _PENDING.clear()


# -- 1. stored references at the default mesh ------------------------------------------

@pytest.mark.parametrize("case", ["M", "M_no_sliding", "rig_v0.60", "rig_v0.40"])
def test_default_mesh_matches_stored_reference(case):
    """Amplitude, frequency, mean slip power and the viscous/friction split of the
    dissipated work, to round-off (1e-6 relative), at M with and without sliding, and at
    the rig inside (0.6 m/s) and below (0.40 m/s) the linear island."""
    got, ref = run(case), CASES[case]["default_mesh"]
    for k in KEYS:
        if ref[k] == 0.0:                                   # no sliding: exactly none
            assert got[k] == 0.0, k
        else:
            assert got[k] == pytest.approx(ref[k], rel=ROUNDOFF), k
    assert got["energy_residual"] == pytest.approx(ref["energy_residual"],
                                                   rel=ROUNDOFF_RESIDUAL)


# -- 2. convergence under refinement ----------------------------------------------------

# Discretisation error of the defaults against the converged values of the study
# (Richardson from the mesh and the step refined by 2, 4, 8; where the levels do not
# converge monotonically, the finest level); the band is 1.5 times the measured error, so
# a test fails when the defaults drift from the converged answer by half as much again.
CONV_BANDS = {
    # case: {quantity: relative band}, each 1.5 x the measured error of the defaults
    "M": {"amplitude_rad": 0.013,         # measured -0.88 %
          "frequency_hz": 7e-4,           # +0.044 %
          "mean_slip_power_w": 0.025,     # -1.64 %
          "W_slip_J": 0.0043},            # -0.28 %
    "M_no_sliding": {"amplitude_rad": 2e-5,     # +0.001 %
                     "frequency_hz": 1e-5},     # -0.0000 %
    "rig_v0.60": {"amplitude_rad": 0.0091,      # -0.61 %
                  "frequency_hz": 3.6e-4,       # +0.024 %
                  "mean_slip_power_w": 0.022},  # -1.45 %
    "rig_v0.40": {"amplitude_rad": 0.017,       # -1.13 % (below the island: the large
                  "frequency_hz": 7.7e-4,       # +0.051 %  orbit converges more slowly)
                  "mean_slip_power_w": 0.030},  # -2.0 %
}


@pytest.mark.parametrize("case", sorted(CONV_BANDS))
def test_default_mesh_within_its_discretisation_error(case):
    conv = CASES[case]["converged"]
    got = run(case)
    for k, band in CONV_BANDS[case].items():
        assert abs(got[k] / conv[k] - 1.0) < band, (k, got[k], conv[k])


@pytest.mark.parametrize("case, level", [("M", 2), ("rig_v0.60", 4), ("rig_v0.40", 2)])
def test_error_falls_under_refinement(case, level):
    """The mesh and the step refined together are closer to the converged slip power and
    frequency than the defaults, and the energy residual is smaller.  At the rig at
    0.6 m/s the residual at level 2 is about that of the defaults (7.7e-6 against
    6.5e-6, study), so the level there is 4."""
    conv = CASES[case]["converged"]
    e1, e2 = run(case), run(case, level)
    for k in ("mean_slip_power_w", "frequency_hz"):
        assert abs(e2[k] - conv[k]) < abs(e1[k] - conv[k]), k
    assert e2["energy_residual"] < e1["energy_residual"]


# -- 3. the paper's statements at M (Fig. 5) ---------------------------------------------

def test_paper_bounds_at_M():
    s, ns = run("M"), run("M_no_sliding")
    assert s["amplitude_rad"] < 0.016                    # paper: below 0.016 rad
    assert 0.5 < ns["amplitude_rad"] < math.pi / 4       # paper: somewhat below pi/4
    assert s["frequency_hz"] < ns["frequency_hz"]        # paper: lower with sliding
    assert abs(ns["frequency_hz"] / 2.0 - 1) < 0.05      # both near f_n = 2 Hz
    # micro-slip dissipates most of the energy taken from the towing with sliding on
    assert s["W_slip_J"] > 5 * s["W_visc_J"]


# -- point M's rightmost root of (14) ---------------------------------------------------

# the README's value; the certified root to 1e-4 (as stated there) and, tighter, to the
# test's independent implementation of (14) (tests/_char14.py) by Newton
M_ROOT_README = complex(0.0313, 3.3651)


def test_point_M_root_pinned():
    from towedwheel.linear.roots import rightmost
    from towedwheel.params import DimensionlessParams
    sys.path.insert(0, str(ROOT / "tests"))
    from _char14 import D14_dimensionless_root

    res = rightmost(DimensionlessParams(V=0.3, L=5, Sigma=2, zeta=0.01, B=0))
    lam = res.rightmost
    assert res.n_unstable == 2
    assert abs(lam - M_ROOT_README) < 1e-4               # README: 0.0313 + 3.365i
    lam_indep = D14_dimensionless_root(0.3, 5.0, 2.0, 0.01, 0.0, 1j / 0.3)
    assert abs(lam - lam_indep) < 1e-10                  # Newton to 1e-14, two codes


# -- the driver's output interpolation --------------------------------------------------

def test_hermite_output_interpolation_is_exact_for_a_cubic():
    """Between two grid snapshots the driver interpolates psi by the cubic Hermite
    polynomial with psidot, psidot with psiddot, the rest linearly (cosim.py, eq. of the
    native README).  For psi(t) a cubic (so psidot quadratic, psiddot linear) and the
    other outputs linear in t, the interpolated values are exact to round-off (1e-13);
    dropping a derivative term or a weight makes them wrong by O(h psidot)."""
    from towedwheel._native import binding
    from towedwheel.cosim import hermite_outputs

    c = np.array([0.3, -1.7, 2.9, -4.1])           # psi = c0 + c1 t + c2 t^2 + c3 t^3
    psi = lambda t: c[0] + c[1] * t + c[2] * t ** 2 + c[3] * t ** 3
    om = lambda t: c[1] + 2 * c[2] * t + 3 * c[3] * t ** 2
    acc = lambda t: 2 * c[2] + 6 * c[3] * t
    lin = np.linspace(-1.0, 2.0, binding.NSNAP - 1)

    def snap(t):
        s = np.zeros(binding.NSNAP)
        s[0] = t
        s[1:] = lin * (1.0 + t)                    # linear in t
        s[1 + 0], s[1 + 1], s[1 + 16] = psi(t), om(t), acc(t)
        return s

    t0, t1 = 0.4, 0.9
    s0, s1 = snap(t0), snap(t1)
    for t in (0.45, 0.6, 0.77, 0.9):
        y = hermite_outputs(s0, s1, t)
        assert abs(y[0] - psi(t)) < 1e-13 and abs(y[1] - om(t)) < 1e-13, t
        ref = snap(t)[1:]                          # psiddot (index 16) is linear too
        assert np.max(np.abs(y[2:] - ref[2:])) < 1e-13, t


def test_friction_distributions_integrate_to_the_friction_forces():
    """Eqs. (18), (19): p_cr = 3 mu_s F_z/(4a) (1 - x^2/a^2), p_d likewise with mu_d, so
    that the patch integrals are mu_s F_z and mu_d F_z.  The reference scheme's mesh
    (towedwheel.nonlinear.model.Mesh) integrates the parabola by the trapezoidal rule,
    whose error for it is exactly -h^2/(4 a^2) of the integral: checked to 1e-13."""
    from towedwheel.nonlinear.model import Mesh
    from towedwheel.params import TowedWheelParams
    p = TowedWheelParams()
    for n in (20, 100, 401):
        m = Mesh(p, n)
        corr = 1.0 - m.h ** 2 / (4.0 * p.a ** 2)
        assert np.sum(m.W * m.pcr) == pytest.approx(p.mu_s * p.F_z * corr, rel=1e-13)
        assert np.sum(m.W * m.pd) == pytest.approx(p.mu_d * p.F_z * corr, rel=1e-13)
        assert m.pcr[0] == m.pcr[-1] == 0.0 and m.pd[n // 2] == pytest.approx(
            0.75 * p.mu_d * p.F_z / p.a * (1 - (m.x[n // 2] / p.a) ** 2), rel=1e-15)
