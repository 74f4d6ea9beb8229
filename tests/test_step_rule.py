"""The step rule from every time scale, its stability bound, bounded work (issue 18,
items 1 and 2; docs/nonlinear_model.md, "The step rule").

- The bound of the rigid-body step (tw_rule.c ``tw_stable_dt``) against an independent
  computation (numpy's eigenvalues of the amplification matrix, tests/_steprule.py) and
  its closed-form limits; and against the largest stable step found by bisection on
  simulations of the whole discrete model at standstill, for several parameter sets.
- The rule itself: the default step is the independent implementation's, for sets from
  the paper's point M to stiff tyres and motorway speeds.
- Refusals name the setting: a fixed dt above the bound, a step setting that needs more
  than 1e6 internal steps per simulated second (dt = 1e-300, cfl with n, a parameter
  set), in the library, the CLI and both FMUs; a speed whose step needs too much work is
  a rejected input (fmi2Discard, state unchanged).
- The issue's k sweep at point M: every stiffness runs, bounded and accurate.
- Eq. (8)'s S, behind omega_n, the damping rate and the mesh rule: the core's (twcore.c
  ``tw_eq8_S``) is the Python helper's (towedwheel.params) on random parameter sets.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from _steprule import omega_damping, rule_dt, rule_n, rule_terms, stable_dt

from towedwheel._native import binding
from towedwheel.nonlinear import make_solver, simulate
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import SPEED_MAX
from towedwheel.params import ParameterError, TowedWheelParams

M = TowedWheelParams()
SETS = {
    "M": M,
    "stiff": M.replace(k=1e9),
    "heavy_damping": M.replace(b=2e5, b_t=50.0),
    "caster": TowedWheelParams(v=2.0, l=0.05, sigma=0.015, a=0.012, J_A=1.5e-3, k=1.37e6,
                               b=50.0, b_t=0.002, F_z=200.0, mu_s=0.8, mu_d=0.6, m=0.5,
                               l_c=0.03),
    "caravan": TowedWheelParams(v=25.0, l=4.0, sigma=0.45, a=0.07, J_A=15000.0, k=2.0e5,
                                b=318.0, b_t=0.0, F_z=11000.0, mu_s=1.0, mu_d=0.8, m=1200.0,
                                l_c=3.3),
}


@pytest.mark.parametrize("zeta", [0.0, 1e-3, 0.01, 0.1, 0.7, 1.0, 3.0, 10.0, 1e3])
def test_stability_bound_equals_an_independent_computation(zeta):
    w = 12.0
    c = 2 * zeta * w
    got = binding.lib.tw_stable_dt(w, c)
    # 1e-9: both bisections converge to below 1e-12; the eigenvalue solvers round apart
    assert got == pytest.approx(stable_dt(w, c), rel=1e-9)


def test_stability_bound_limits():
    # undamped: omega dt = 2 (the Hermite step is an exact-energy scheme there)
    assert binding.lib.tw_stable_dt(7.0, 0.0) * 7.0 == pytest.approx(2.0, rel=1e-9)
    # damping-dominated: c dt = 2, the explicit limit of the damping term
    c = 1e6
    assert binding.lib.tw_stable_dt(1.0, c) * c == pytest.approx(2.0, rel=1e-4)


def _step_map(p: TowedWheelParams, dt: float, n: int = 40) -> np.ndarray:
    """The one-step map of the whole discrete model (C core, no sliding) at standstill
    on (phi, psidot), measured: a small disturbance of the sticking state (q = (l - x)
    phi on the patch, or a rate) stepped once; phi back from the least-squares line of
    q against l - x (the profile stays straight at standstill)."""
    c = binding.Core(p, n, 0)
    x = np.linspace(-p.a, p.a, n)
    eps = 1e-8
    G = np.zeros((2, 2))
    for k, (phi, om) in enumerate(((eps, 0.0), (0.0, eps))):
        c.start(0.0, phi, om, (p.l - x) * phi, 0.0, 0.0, 0.0, 0.0, dt)
        c.run(1, 1, np.zeros((1, binding.NOUT)), 0.0, 0.0, 0.0, 0.0)
        G[:, k] = (np.polyfit(p.l - x, c.y[2:], 1)[0] / eps, c.y[1] / eps)
    return G


def _largest_stable_dt(p: TowedWheelParams) -> float:
    """Bisection on the spectral radius of the measured one-step map."""
    def stable(dt):
        return max(abs(np.linalg.eigvals(_step_map(p, dt)))) <= 1.0 + 1e-9
    w, cd = omega_damping(p)
    lo, hi = 0.5 * stable_dt(w, cd), 2.0 * stable_dt(w, cd)
    assert stable(lo) and not stable(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("name", ["M", "stiff", "heavy_damping", "caster"])
def test_stability_bound_is_the_discrete_models(name):
    """At standstill the discrete model is the caster's oscillator of eqs. (8), (9) (the
    patch integrals by the trapezoidal rule on n = 40 nodes): the largest step at which
    the model's own one-step map has spectral radius <= 1 is the bound."""
    p = SETS[name]
    bound = binding.Core(p, 40, 0).time_scales()["dt_stab"]
    # 1e-4: the mesh's trapezoidal moments differ from eqs. (8), (9) by O(h^2) at n = 40
    # (measured 3e-6 .. 5e-6) and the measured map's rounding is 1e-8
    assert _largest_stable_dt(p) == pytest.approx(bound, rel=1e-4)


@pytest.mark.parametrize("name", sorted(SETS))
def test_default_step_is_the_rule(name):
    p = SETS[name]
    o = SolverOptions()
    for v in (0.0, 0.3 * p.v, p.v, min(10 * p.v, SPEED_MAX)):   # the declared range
        s = make_solver(p.replace(v=v) if v > 0 else p, o, v=v)
        # 1e-9: the rule's two implementations (bisections, rounding)
        assert s.dt == pytest.approx(rule_dt(p, o, v, s.n), rel=1e-9), (name, v)


def test_every_term_of_the_rule_binds_somewhere_and_is_the_cores():
    """Each of the rule's terms (tests/_steprule.py ``rule_terms``: dt_max, T_n/120, the
    accuracy's period and transit terms, half the stability bound, the Courant term below
    and at the cap of g(V)) is the least one somewhere on a grid of the sets above, the
    options (accuracy, cfl, dt_max) and speeds over the declared range, and there the
    core's step is the independent implementation's: a term the core drops, or a changed
    cap or coefficient, is off by a factor there (the defaults alone bind three terms).
    The mesh the rule chose is ``rule_n``'s (exact), never below the default accuracy's
    49 nodes (its mesh term does not coarsen above the default accuracy: the error
    estimate is validated on those meshes), which binds at accuracies 0.1 and 0.5."""
    import collections
    import itertools
    bound: collections.Counter = collections.Counter()
    floor = 0
    for (name, p), acc, cfl, dt_max in itertools.product(
            SETS.items(), (0.02, 0.1, 0.5), (0.25, 1.0, 4.0), (1.0, 1e-4)):
        o = SolverOptions(accuracy=acc, cfl=cfl, dt_max=dt_max)
        for v in (0.0, 0.3 * p.v, p.v, min(10 * p.v, SPEED_MAX), SPEED_MAX):
            s = make_solver(p.replace(v=v) if v > 0 else p, o, v=v)
            assert s.n == rule_n(p, v, acc), (name, acc, v)
            assert s.n >= 49, (name, acc, v, s.n)
            floor += s.n == 49 and acc > 0.02
            t = rule_terms(p, o, v, s.n)
            least = min(t, key=t.get)
            bound[least] += 1
            # 1e-9: the rule's two implementations (bisections, rounding; measured 4e-13)
            assert s.dt == pytest.approx(t[least], rel=1e-9), (name, acc, cfl, dt_max, v)
    assert set(bound) == {"dt_max", "period", "accuracy_period", "stability", "courant",
                          "courant_capped", "accuracy_transit"}, bound
    assert floor > 0


def test_point_M_and_the_rig_take_the_accuracy_step():
    """Where V < 1 the accuracy's step binds: T_n acc/30 (1500 steps per natural period at
    the default accuracy; docs/nonlinear_model.md, the mesh-and-step rule)."""
    import math
    for p in (M, TowedWheelParams(v=0.6, l=0.3, sigma=0.13, a=0.0395, J_A=3.6132,
                                  k=62600.0, b=19.0, b_t=0.61, F_z=180.0, mu_s=1.5,
                                  mu_d=1.0, m=10.0, l_c=0.15)):
        s = make_solver(p, SolverOptions())
        w, _ = omega_damping(p)
        assert s.dt == pytest.approx(2 * math.pi / w * SolverOptions().accuracy / 30,
                                     rel=1e-12)


def test_fixed_dt_above_the_bound_is_refused():
    p = M.replace(k=1e8)                                # dt_stab = 4e-3 s: inside [0, 0.1]
    bound = binding.Core(p, 150, 2).time_scales()["dt_stab"]
    make_solver(p, SolverOptions(dt=0.99 * bound))                  # stable: accepted
    with pytest.raises(ParameterError, match=r"'dt' = .* unstable above dt_stab"):
        make_solver(p, SolverOptions(dt=1.01 * bound))
    # the reference scheme's own bound (SSP-RK3: omega_n dt <= sqrt(3) undamped)
    with pytest.raises(ParameterError, match=r"'dt' = .* SSP-RK3 step is unstable"):
        make_solver(p, SolverOptions(dt=3.6e-3, scheme="reference", n=20))
    make_solver(p, SolverOptions(dt=3.3e-3, scheme="reference", n=20))


@pytest.mark.parametrize("opts,p,needle", [
    ({"dt": 1e-300}, M, r"'dt' = 1e-300 s would need 1e\+300 internal steps"),
    ({"cfl": 0.05, "n": 5000}, M.replace(v=10.0), r"options 'cfl' = 0.05 and 'n' = 5000"),
    ({}, M.replace(k=1e10, J_A=1e-6, m=0.0), r"parameters k, J_A, .* omega_n"),
])
def test_work_bound_refusals_name_the_setting(opts, p, needle):
    with pytest.raises(ParameterError, match=needle):
        make_solver(p, SolverOptions(**opts))


def test_a_speed_needing_too_much_work_is_rejected_in_the_step():
    s = make_solver(M, SolverOptions(cfl=0.05, n=5000), psidot0=-2.0)
    s.run(2)
    with pytest.raises(ParameterError, match="'cfl' = 0.05 and 'n' = 5000"):
        s.step(10.0, 0.0, 0.0)
    assert s.status == "running"


def test_cli_refuses_with_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "towedwheel", "simulate", "--params",
                        "scenarios/params/table1_point_M.toml", "--set", "k=1e10",
                        "--set", "J_A=1e-6", "--set", "m=0", "--t-end", "0.1",
                        "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "omega_n" in lines[0] and "Traceback" not in r.stderr


@pytest.mark.parametrize("k", [1e6, 1e8, 1e10])
def test_stiff_tyres_run_bounded_and_accurate(k):
    """The issue's sweep at M with only k raised (up to the declared 1e10): no refusal, a
    bounded motion (the tyre force within twice the friction limit mu_s F_z; before the
    step rule k = 1e10 gave |psi| = 1e5 rad and |F_y| = 1.7e6 N) and an energy residual
    under the monitor's default tolerance 1e-3 (measured 5.5e-4 .. 6.4e-4 over 20 s)."""
    p = M.replace(k=k)
    r = simulate(p, SolverOptions(), t_end=1.0, initial={"psidot0": -2.0})
    assert np.max(np.abs(r.outputs["psi"])) < 0.5
    assert np.max(np.abs(r.outputs["F_y"])) < 2.0 * p.mu_s * p.F_z
    assert r.summary["energy_residual"] < 1e-3
    w, _ = omega_damping(p)
    assert r.summary["dt_s"] <= 2 * math.pi / (120 * w) * (1 + 1e-12)


def test_eq8_S_of_the_core_is_the_python_helpers():
    """Eq. (8)'s S = a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma) has one home in C
    (tw_eq8_S, read by omega_n, the damping rate and tw_rule_n) and one in Python
    (towedwheel.params): the two agree to 1e-15 relative on random parameter sets over
    the declared ranges' orders of magnitude (the same operations: in fact bitwise)."""
    from towedwheel.params import stiffness_integral
    rng = np.random.default_rng(26)
    worst = 0.0
    for _ in range(2000):
        l, a, sigma = 10.0 ** rng.uniform(-3.0, 1.0, 3)
        p = M.replace(l=float(l), a=float(a), sigma=float(sigma), m=0.0, l_c=0.0,
                      k=float(10.0 ** rng.uniform(3.0, 9.0)),
                      J_A=float(10.0 ** rng.uniform(-4.0, 4.0)))
        s_c, s_py = binding.eq8_S(p), stiffness_integral(p.a, p.l, p.sigma)
        assert s_py > 0.0
        worst = max(worst, abs(s_c - s_py) / s_py)
    assert worst <= 1e-15, worst
    # and the core's omega_n and damping rate are built from it (eqs. (8), (9))
    ts = binding.Core(M, 50, 2).time_scales()
    S = binding.eq8_S(M)
    assert ts["omega_n"] == math.sqrt(2.0 * M.k / M.J_A * S)
    assert ts["damping_rate"] == (2.0 * M.b * S + M.b_t) / M.J_A


@pytest.mark.parametrize("v", [0.3, 2.0, 1e-3])
def test_reference_scheme_default_step_is_the_papers(v):
    """The reference scheme's default step is the paper's empirical formula
    dt = 2a/(20 v (n - 1)) (section 4), capped by the option dt_max: computed here from a,
    v and n alone (not from the solver's mesh or its attributes).  At M with n = 41 the
    caster's stability cap (about 0.14 s) never binds; at 1 mm/s the formula's 0.099 s is
    above the default dt_max = 5 ms, which then is the step; a smaller dt_max caps it at
    every speed.  1e-12 relative: the same few operations in another order."""
    n = 41
    paper = 2.0 * M.a / (20.0 * v * (n - 1))
    for dt_max in (SolverOptions().dt_max, 1e-5):
        s = make_solver(M.replace(v=v), SolverOptions(scheme="reference", n=n,
                                                      dt_max=dt_max))
        assert s.dt == pytest.approx(min(paper, dt_max), rel=1e-12), (v, dt_max)


def test_reference_scheme_steps_are_third_order_in_time():
    """The reference scheme's time stepping is SSP-RK3 (Shu and Osher; section 4): on the
    semi-discrete model (fixed mesh n = 20, no sliding, so the right-hand side is smooth)
    halving a fixed dt divides the error at t = 0.02 s by 2^3.  The error of each run
    against one with dt/32 of the finest (whose own error is 1/32^3 of it); the ratios
    measured 8.0 and 8.1; a second-order stage set (the mutation
    py_ref_rk3_third_stage_half) gives about 4.  Asserted > 6.5: clear of both."""
    T = 0.02

    def run(dt):
        s = make_solver(M, SolverOptions(scheme="reference", n=20, dt=dt, sliding=False),
                        psidot0=-2.0)
        s.run(int(round(T / dt)))
        return s.y.copy()
    ref = run(T / 3200)
    err = [np.max(np.abs(run(T / k) - ref)) for k in (25, 50, 100)]
    ratios = [err[i] / err[i + 1] for i in range(2)]
    assert min(ratios) > 6.5, (err, ratios)
