"""Accuracy as the contract (issue 25): the mesh-and-step rule, the error estimate beside
every run, and the verdict built on it (docs/nonlinear_model.md, "The mesh-and-step rule
and the error estimate").

Each test names its tolerance and why.  The converged references are Richardson limits
of runs refined by 2 in the mesh and the step together (towedwheel.nonlinear.verdict).
"""

import math

import numpy as np
import pytest
from _steprule import rule_dt, rule_n
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.nonlinear.verdict import CATEGORIES, check_set, random_set, true_errors
from towedwheel.params import natural_frequency
from towedwheel.scenarios.envelope import POINTS, envelope_params


# -- the rule, implemented again from its documented formula (tests/_steprule.py) -------

@pytest.mark.parametrize("name", list(POINTS))
def test_rule_choice_at_each_envelope_set(name):
    """The library's n and dt at every envelope set are the documented rule's (a wrong
    coefficient in twcore.h or tw_rule.c moves one of them); exact for n."""
    p = envelope_params(name)
    r = simulate(p, SolverOptions(), t_end=0.01, keep_solver=True)
    assert r.solver.n == rule_n(p, p.v)
    assert r.summary["n"] == r.solver.n and r.summary["n_chosen"] is True
    # the step: tests/_steprule.py's independent implementation (its own stability
    # bisection: 1e-9)
    assert r.solver.dt == pytest.approx(rule_dt(p, SolverOptions(), p.v, r.solver.n),
                                        rel=1e-9)


def test_rule_follows_accuracy_and_speed():
    """n grows as 1/accuracy and at V below 2 (the clamp), the step shrinks with the
    accuracy; v_min chooses the mesh for the slowest speed."""
    p = envelope_params("caravan")                         # V = 12
    assert rule_n(p, p.v) == 49
    r = simulate(p, SolverOptions(accuracy=0.01), t_end=0.01, keep_solver=True)
    assert r.solver.n == rule_n(p, p.v, 0.01) == 97
    slow = 1.0 * 2 * p.a * natural_frequency(p)    # V = 1: 2/V = 2, twice the nodes
    r = simulate(p, SolverOptions(v_min=slow), t_end=0.01, keep_solver=True)
    assert r.solver.n == rule_n(p, slow) == 97
    # an explicit n overrides the rule
    r = simulate(p, SolverOptions(n=61), t_end=0.01, keep_solver=True)
    assert r.solver.n == 61 and r.summary["n_chosen"] is False


def test_a_coarser_accuracy_coarsens_the_step_not_the_mesh():
    """Above the default accuracy the rule keeps the default's mesh and coarsens the step
    alone: point M at accuracy 0.1 runs on n = 97 with the period's step T_n acc/30 (5x
    the default's), silent, and its amplitude and mean slip power over the envelope's
    window are within the 10 % asked for of the converged values (Richardson from that
    n and dt, refined by 2 and 4; measured -1.46 % and -3.97 %).  The mesh used to follow
    the accuracy down to 21 nodes, where the run's slip power was 21 % off and the
    estimate (a companion of 11 nodes, outside the asymptotic range) said 6 %: silent."""
    from towedwheel.nonlinear.verdict import converged
    from towedwheel.scenarios.envelope import _window
    pt, p = POINTS["point_M"], envelope_params("point_M")
    assert rule_n(p, p.v, 0.1) == rule_n(p, p.v, 0.5) == rule_n(p, p.v) == 97
    assert rule_n(p, p.v, 0.01) == 193                      # below the default: finer
    r = _run("point_M", accuracy=0.1)
    d = _run("point_M")
    assert r.solver.n == 97
    assert r.solver.dt == pytest.approx(5.0 * d.solver.dt, rel=1e-12)
    assert not r.summary["accuracy_warning"] and r.summary["error_estimate"]["max"] < 0.1
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    ref = converged(p, init, pt.t_end, r.solver.n, r.solver.dt,
                    measure=lambda x: dict(zip(("amplitude", "slip_power"),
                                               _window(x, pt.window))))
    amp, ps = _window(r, pt.window)
    # within the 0.1 asked for, and within bands that a coarser mesh or step would break:
    # measured -1.46 % and -3.97 %, the step's first-order error at 300 steps per period
    # (docs/nonlinear_model.md, point M at n = 97: -1.21 / -0.88 % in amplitude and
    # -4.01 / -2.72 % in slip power at 200 / 400 steps per period); the reference's own
    # uncertainty is below 0.5 %
    assert abs(amp / ref["amplitude"] - 1.0) < 0.03
    assert abs(ps / ref["slip_power"] - 1.0) < 0.05


# -- the estimate -----------------------------------------------------------------------

def _run(name, **opts):
    pt, p = POINTS[name], envelope_params(name)
    return simulate(p, SolverOptions(**opts), t_end=pt.t_end,
                    initial={"psi0": pt.psi0, "psidot0": pt.psidot0}, keep_solver=True)


@pytest.mark.parametrize("name", list(POINTS))
def test_default_runs_are_silent(name):
    """Every envelope set at the defaults: an estimate below the accuracy (measured
    0.55-1.06 %), no warning, and an energy residual far below its tolerance."""
    r = _run(name)
    est = r.summary["error_estimate"]
    assert 0.0 < est["max"] < 0.02
    assert est["max"] == max(est["psi"], est["F_y"], est["P_slip"])
    assert r.summary["accuracy_warning"] is False


def test_estimate_tracks_the_true_error_at_point_m():
    """At M on a coarse setting (n = 49, 100 steps per period: errors of several %) the
    estimate is within a factor 2 of the error against the converged reference of each
    quantity (first order: the estimate is the error itself to leading order)."""
    pt, p = POINTS["point_M"], envelope_params("point_M")
    T = 2 * math.pi / natural_frequency(p)
    opts = SolverOptions(n=49, dt=T / 100)
    row = check_set(p, {"psi0": pt.psi0, "psidot0": pt.psidot0}, pt.t_end, options=opts)
    assert row["category"] == CATEGORIES[1]          # inaccurate, warned
    assert 0.5 <= row["estimate"] / row["true_error"] <= 2.0


def test_forced_coarse_run_warns():
    """n = 25 and a step of T_n/50 at M: several % off; the estimate says so."""
    p = envelope_params("point_M")
    T = 2 * math.pi / natural_frequency(p)
    r = _run("point_M", n=25, dt=T / 50)
    assert r.summary["error_estimate"]["max"] > 0.05
    assert r.summary["accuracy_warning"] is True


def test_a_caster_turning_over_warns():
    """F_z = 1e-3 N at M (inside the declared ranges): no friction to speak of, the caster
    turns over; the run is not converged and the estimate says so."""
    p = envelope_params("point_M").replace(F_z=1e-3)
    r = simulate(p, SolverOptions(), t_end=10.0, initial={"psidot0": -2.0}, keep_solver=True)
    assert r.summary["accuracy_warning"] is True
    assert r.summary["error_estimate"]["max"] > 0.02


def test_small_mesh_has_no_estimate_and_says_so():
    r = _run("point_M", n=20)
    est = r.summary["error_estimate"]
    assert est["max"] is None and "no companion" in est["note"]
    r = _run("point_M", error_estimate=False)
    assert r.summary["error_estimate"]["max"] is None


def test_estimator_does_not_change_the_run():
    """The companion only reads the inputs: the run's outputs are bitwise those without
    the estimator."""
    a = _run("wheelchair_castor")
    b = _run("wheelchair_castor", error_estimate=False)
    for k in ("psi", "F_y", "P_slip"):
        assert np.array_equal(a.outputs[k], b.outputs[k])


def test_random_sample_is_accurate_or_warns():
    """Five realistic sets drawn at random (seed 7; the issue's ranges), each against its
    converged reference: none silent and inaccurate (a miss).  The full sample is
    benchmarks/study_verdict.py (docs/testing.md).

    The five checks are independent: they run in two fresh processes (spawned, so no
    state of this one is inherited), each the same check_set on the same set; measured,
    the same five categories as in this process (three accurate and silent, then two
    inaccurate and warned), in 9 s instead of 21 s (the test alone)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    rng = np.random.default_rng(7)
    sets = [random_set(rng) for _ in range(5)]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        rows = list(pool.map(check_set, *zip(*sets)))
    cats = [row["category"] for row in rows]
    assert len(cats) == 5
    assert CATEGORIES[3] not in cats, cats


def test_random_sets_are_valid_draws_of_the_declared_ranges():
    """random_set draws again where the parameters' checks refuse a draw (J_A below
    m l_c^2, or above its range), so that no seed stops the sample (seeds 2, 3, 4, 11
    and 14 did, with a ParameterError); every set lies in the ranges of the docstring,
    its J_A gives the drawn caster frequency (1-30 Hz) and the caster's own inertia
    m l_c^2 fits inside J_A."""
    for seed in range(40):
        rng = np.random.default_rng(seed)
        for _ in range(10):
            p, init, t_end = random_set(rng)
            assert 0.005 <= p.a <= 0.15 and p.a <= p.sigma <= 8.0 * p.a
            assert 0.02 <= p.l <= 5.0 and 1e4 <= p.k <= 1e8 and 50.0 <= p.F_z <= 3e4
            assert 0.2 <= p.v <= 40.0 and p.b == pytest.approx(1.6e-3 * p.k, rel=1e-12)
            f_n = natural_frequency(p) / (2.0 * math.pi)
            assert 1.0 * (1 - 1e-9) <= f_n <= 30.0 * (1 + 1e-9)
            assert p.m * p.l_c ** 2 <= p.J_A
            assert init == {"psi0": 0.05, "psidot0": 0.0}
            assert t_end == pytest.approx(min(20.0, 25.0 / f_n), rel=1e-12)


def test_low_order_allowance_warns_where_the_first_order_estimate_missed():
    """benchmarks/study_verdict.py --seed 5, set #3 (V = 67; the caster grows from 0.05 to
    0.27 rad): the default run is 3.3-3.5 % above its converged slip power (docs/
    testing.md), and the slip power converges in dt with an observed order of 0.46-0.88.
    The first-order estimate was 1.84 % (silent, a miss); with K(V = 67) = 1.88 it is
    3.45 % and the run warns.  One default run (the converged reference is the study's,
    20 s)."""
    from towedwheel.params import TowedWheelParams, to_dimensionless
    p = TowedWheelParams(v=22.98705072216671, l=0.028510994349524643,
                         sigma=0.09009523613780232, a=0.012587426249615404,
                         J_A=11.275471164546186, k=5208661.471507722, b=8333.858354412356,
                         b_t=0.0, F_z=13067.95002686906, mu_s=1.0, mu_d=0.7, m=1.0,
                         l_c=0.014255497174762322)
    r = simulate(p, SolverOptions(), t_end=11.53886211064031,
                 initial={"psi0": 0.05, "psidot0": 0.0})
    est = r.summary["error_estimate"]["max"]
    K = low_order_factor(to_dimensionless(p).V)
    assert K == pytest.approx(1.875, abs=1e-3)
    assert est / K == pytest.approx(0.0184, abs=5e-4) and est / K < 0.02  # first order
    assert est == pytest.approx(0.0345, abs=1e-3)
    assert r.summary["accuracy_warning"] is True


def test_verdict_reference_step(monkeypatch):
    """check_set(reference_step=0.5) starts the converged reference's levels at the run's
    n and half its step (study_verdict.py --reference-step)."""
    from towedwheel.nonlinear import verdict
    seen = []

    def fake(p, init, t_end, n, dt, sliding=True, measure=None, inputs=None):
        seen.append((n, dt, inputs))
        raise RuntimeError("stop")
    monkeypatch.setattr(verdict, "converged", fake)
    pt, p = POINTS["caravan"], envelope_params("caravan")
    for step in (1.0, 0.5):
        with pytest.raises(RuntimeError, match="stop"):
            verdict.check_set(p, {"psi0": pt.psi0}, 0.05, reference_step=step)
    assert seen[0][0] == seen[1][0] == 49
    assert seen[1][1] == 0.5 * seen[0][1] == pytest.approx(0.5 * 2.24e-4, rel=1e-9)
    # the run's hitch inputs go to its reference
    sway = verdict.hitch_sway(p, 0.02)
    with pytest.raises(RuntimeError, match="stop"):
        verdict.check_set(p, {"psi0": 0.0}, 0.05, inputs=sway)
    assert seen[0][2] is None and seen[2][2] is sway


def test_verdict_mesh_check_judges_against_the_same_step_on_a_finer_mesh(monkeypatch):
    """check_set(mesh_check=True) (study_verdict.py --mesh-check): a run that the
    diagonal reference finds accurate is inaccurate where it differs from the same step
    on a 4x finer mesh by more than the accuracy (the diagonal cannot see slip the mesh
    does not resolve); mesh_alone is that run, (4n - 3, dt)."""
    from towedwheel.nonlinear import verdict
    pt, p = POINTS["caravan"], envelope_params("caravan")
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    # mesh_alone is the run at 4n - 3 nodes and the run's own step, no estimate beside it
    o = SolverOptions(n=81, dt=2e-4, error_estimate=False)
    direct = verdict.quantities(simulate(p, o, t_end=0.02, initial=init))
    assert verdict.mesh_alone(p, init, 0.02, 21, 2e-4) == direct   # the same run, bitwise
    seen = []

    def exact(p, init, t_end, n, dt, sliding=True, measure=None, inputs=None):
        r = simulate(p, SolverOptions(n=n, dt=dt), t_end=t_end, initial=init)
        return dict(verdict.quantities(r), uncertainty={}, finest={})

    def finer(scale):
        def fake(p, init, t_end, n, dt, sliding=True, inputs=None):
            seen.append((n, dt))
            q = verdict.quantities(simulate(p, SolverOptions(n=n, dt=dt), t_end=t_end,
                                            initial=init))
            return dict(q, P_slip=q["P_slip"] * scale)
        return fake
    # the diagonal reference is the run itself: accurate, whatever the mesh check says
    monkeypatch.setattr(verdict, "converged", exact)
    monkeypatch.setattr(verdict, "mesh_alone", finer(1.0))
    row = verdict.check_set(p, init, 0.05, mesh_check=True)
    assert seen[-1] == (row["n"], row["dt"]) == (49, pytest.approx(2.24e-4, rel=1e-2))
    assert row["diagonal_accurate"] and row["mesh_error"] == 0.0
    assert row["category"] == "accurate, silent"
    # 10 % more slip on the finer mesh: 0.1 / 1.1 of the reference's slip power > 0.02
    monkeypatch.setattr(verdict, "mesh_alone", finer(1.1))
    row = verdict.check_set(p, init, 0.05, mesh_check=True)
    assert row["diagonal_accurate"] and row["mesh_worst"] == "P_slip"
    assert row["mesh_error"] == pytest.approx(0.1 / 1.1, rel=1e-9)   # _rel against the finer
    assert row["category"] == "inaccurate, silent (miss)"
    # without the check the same run is accurate
    row = verdict.check_set(p, init, 0.05)
    assert row["category"] == "accurate, silent" and "mesh_error" not in row


# -- the FMU ---------------------------------------------------------------------------

def test_native_fmu_reports_the_library_estimate(built):
    """TowedWheelNative.fmu at the defaults (point M, Fig. 5): n_mesh and dt_step are the
    rule's, error_* the library driver's to round-off of the interpolation-free grid
    statistics (bitwise: the same C code on the same grid), and no warning."""
    import fmpy
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.params import TowedWheelParams
    res = fmpy.simulate_fmu(str(built.fmu()), stop_time=5.0, output_interval=0.01,
                            output=["psi", "error_max", "error_psi", "error_F_y",
                                    "error_P_slip", "n_mesh", "dt_step"])
    p = TowedWheelParams()
    s = make_solver(p, SolverOptions(), psidot0=-2.0)
    d = CoSimDriver(s, 0.0)
    for k in range(500):
        d.do_step(0.01 * k, 0.01, v=p.v)
    assert res["n_mesh"][-1] == s.n == rule_n(p, p.v)
    assert res["dt_step"][-1] == s.dt
    est = s.error_estimate()
    assert res["error_max"][-1] == est["max"]
    assert res["error_P_slip"][-1] == est["P_slip"]
    assert 0.0 < res["error_max"][-1] < 0.02


@pytest.mark.parametrize("start", [{"v_min": 0.3}, {"accuracy": 0.01}])
def test_native_fmu_mesh_is_the_rules_for_v_min_and_accuracy(built, start):
    """n = 0: TowedWheelNative.fmu's mesh is the rule's (tests/_steprule.py) for the slowest
    speed declared in v_min and for the accuracy asked for, as the library's: point M
    started at 3 m/s (the start speed's mesh at the default accuracy: 61 nodes), v_min =
    0.3 m/s asks for 97, accuracy = 0.01 for 121.  Exact (an integer)."""
    import fmpy
    from towedwheel.params import TowedWheelParams
    p = TowedWheelParams().replace(v=3.0)
    res = fmpy.simulate_fmu(str(built.fmu()), stop_time=0.01, output_interval=0.01,
                            start_values={"v_hitch_x": 3.0, **start}, output=["n_mesh"])
    expect = rule_n(p, start.get("v_min", 3.0), start.get("accuracy", 0.02))
    assert res["n_mesh"][-1] == expect != rule_n(p, 3.0)


def test_speed_below_the_mesh_range_warns_once():
    """The mesh chosen at 3 m/s at M (V = 3: 61 nodes, the Courant floor binding); the
    hitch slows to 0.3 m/s (V = 0.3: the rule asks for 97): one warning naming the speed
    and v_min, then no more; declared with v_min = 0.3 m/s the same run is silent on
    it."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.params import TowedWheelParams
    p = TowedWheelParams().replace(v=3.0)

    def drive(opts):
        s = make_solver(p, opts, psidot0=-0.5)
        d = CoSimDriver(s, 0.0)
        msgs = []
        for k in range(200):
            v = 3.0 if k < 50 else 0.3
            m = d.do_step(0.01 * k, 0.01, v=v)
            if m:
                msgs.append(m)
        return s, msgs

    s, msgs = drive(SolverOptions())
    assert s.n == rule_n(p, 3.0) == 61
    slow = [m for m in msgs if "below the speed range" in m]
    assert len(slow) == 1 and "0.3 m/s" in slow[0] and "v_min" in slow[0]
    # its numbers: the run's mesh and the speed it was chosen for (the start's: v_min not
    # declared), and the mesh the rule asks for at the slow speed (tests/_steprule.py)
    assert "(n = 61 from v_min = 3 m/s;" in slow[0], slow
    assert f"the rule asks for n = {rule_n(p, 0.3)} here" in slow[0], slow
    s, msgs = drive(SolverOptions(v_min=0.3))
    assert s.n == 97 and not [m for m in msgs if "below the speed range" in m]


def test_simulate_says_when_the_hitch_slows_below_the_mesh_range():
    """simulate() with a time-varying speed says what the FMUs' monitor says: the caravan
    (its mesh, 49 nodes, chosen at the start's 25 m/s) braking to 5 m/s (V = 2.4: the rule
    asks for 61) has ``speed_range_note`` naming the speed, the mesh, the rule's n and
    v_min, and ``accuracy_warning`` (the run, 2 s, is shorter than the 10 natural periods
    that judge the estimate: the note is the only warning).  Declared with v_min = 5 m/s
    the mesh is the rule's there and the run is silent.  (probe24a: the summary said
    nothing, while the co-simulation driver on the same inputs warned once.)"""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("caravan")

    def v(t):                   # 25 m/s, braked to 5 m/s over 1 s from t = 0.5 s
        x = min(max((t - 0.5) / 1.0, 0.0), 1.0)
        return p.v - 0.4 * p.v * (1.0 - math.cos(math.pi * x))

    def vdot(t):
        x = (t - 0.5) / 1.0
        return -0.4 * p.v * math.pi * math.sin(math.pi * x) if 0.0 < x < 1.0 else 0.0
    inputs = {"v": v, "vdot": vdot}
    r = simulate(p, SolverOptions(), t_end=2.0, inputs=inputs, initial={"psi0": 0.02})
    note = r.summary.get("speed_range_note")
    assert r.summary["n"] == rule_n(p, p.v) == 49
    assert note and "v_min" in note and r.summary["accuracy_warning"], r.summary
    need = rule_n(p, 5.0)                       # 61: the slowest speed's mesh
    assert "(n = 49 from v_min = 25 m/s;" in note, note
    # the first step below the range: the rule asks for 51 there (exact integers)
    assert "the rule asks for n = 51 here" in note and 51 <= need, note
    # the driver (the FMUs' monitor) on the same inputs: one warning, the same numbers
    d = CoSimDriver(make_solver(p, SolverOptions(), v=v, vdot=vdot, psi0=0.02), 0.0)
    msgs = [m for k in range(200) if (m := d.do_step(0.01 * k, 0.01, v=v(0.01 * k),
                                                     vdot=vdot(0.01 * k)))]
    assert len(msgs) == 1 and "(n = 49 from v_min = 25 m/s;" in msgs[0], msgs
    assert "the rule asks for n = 51 here" in msgs[0], msgs
    # the remedy the note names: v_min declared, the mesh is the rule's for it, silent
    r = simulate(p, SolverOptions(v_min=5.0), t_end=2.0, inputs=inputs,
                 initial={"psi0": 0.02})
    assert r.summary["n"] == need and "speed_range_note" not in r.summary
    assert not r.summary["accuracy_warning"], r.summary


def test_refine_does_not_rerun_for_the_speed_range_alone():
    """A run warned only because its speed is below the mesh's range (point M at
    0.2978 m/s with v_min = 3 m/s declared: 61 nodes where the rule asks for 97; 0.2 s,
    too short for the estimate to be judged) is not re-run by refine: a finer step does
    not give the nodes, and a re-run's explicit n would drop the range's check and end
    silent on the same mesh.  refine_note names v_min."""
    from towedwheel.params import TowedWheelParams
    r = simulate(TowedWheelParams(), SolverOptions(v_min=3.0), t_end=0.2,
                 initial={"psidot0": -2.0}, refine=2)
    assert r.summary["n"] == 61 and r.summary["accuracy_warning"]
    assert len(r.summary["refinements"]) == 1 and "v_min" in r.summary["refine_note"]


def test_verdict_reference_under_a_braking_starts_from_the_smallest_step():
    """check_set's converged reference under a varying towing speed starts from the run's
    smallest step: the caravan braked from 25 to 5 m/s (verdict.speed_profile "brake")
    steps 2.24e-4 s at 25 m/s and 2.81e-4 s at 5 m/s (the step follows the speed); its
    reference's coarsest level must not be coarser than the run was anywhere (it took
    the last, largest step: probe24a).  The judged step is the run's smallest (exact:
    the recorded steps, record_every = 1, to 1e-12 of the time's round-off)."""
    from towedwheel.nonlinear.verdict import speed_profile
    p = envelope_params("caravan")
    inputs = speed_profile(p, "brake", 2.5)
    r = simulate(p, SolverOptions(), t_end=2.5, inputs=inputs, initial={"psi0": 0.02},
                 keep_solver=True)
    steps = np.diff(r.time)
    assert steps.max() > 1.2 * steps.min()             # the step followed the speed
    row = check_set(p, {"psi0": 0.02, "psidot0": 0.0}, 2.5, inputs=inputs)
    assert row["dt"] == pytest.approx(steps.min(), rel=1e-12) and row["dt"] < r.solver.dt
    assert row["category"] in CATEGORIES


def test_speed_profile_names_its_kinds():
    """The profiles' speeds as documented (held until 0.2 t_end, a ramp over 0.3 t_end
    here: accel 0.3 v -> v, brake v -> 0.2 v, stopgo v -> 0 held 0.1 t_end -> v; exact
    at the holds, 1e-12 for the cosine's round-off); an unknown profile is one error
    naming it and the kinds there are."""
    from towedwheel.nonlinear.verdict import speed_profile
    from towedwheel.params import ParameterError
    p = envelope_params("caravan")
    for kind, ends, mid in (("accel", (0.3, 1.0), None), ("brake", (1.0, 0.2), None),
                            ("stopgo", (1.0, 1.0), 0.0)):
        u = speed_profile(p, kind, 10.0)           # ramps over 3 s, stop held 1 s
        assert (u["v"](0.0), u["v"](10.0)) == pytest.approx(
            (ends[0] * p.v, ends[1] * p.v), rel=1e-12, abs=1e-12)
        assert u["vdot"](0.0) == 0.0 == u["vdot"](10.0)
        if mid is not None:
            assert u["v"](5.5) == pytest.approx(mid, abs=1e-12)   # at rest in 5-6 s
    with pytest.raises(ParameterError, match=r"speed profile 'ramp' is not one of "
                                             r"\('accel', 'brake', 'stopgo'\)"):
        speed_profile(envelope_params("caravan"), "ramp", 2.0)


def _stats(st, n):
    """The run's statistics in a core's state (twcore.h: after S): T, max|psi|, int
    psi^2, max|F_y|, int F_y^2."""
    from towedwheel._native import layout as L
    o = L.ST_Y + 2 * n + 2
    return st[o:o + L.NSTAT]


def low_order_factor(V):
    """docs/nonlinear_model.md, "The error estimate": the patch transit's share of the
    step error, V / (V + V_T) with V_T = 2 * 30 / (2 pi) (where the rule's two terms
    meet), counted twice."""
    return 1.0 + V / (V + 2.0 * 30.0 / (2.0 * math.pi))


# point M at V = 0.3 (factor 1.03), the nose gear at V = 4.44 (1.32), the caravan at
# V = 12 (1.56) and sped up to V = 40 (1.81)
@pytest.mark.parametrize("name,V", [("point_M", None), ("nose_gear", None),
                                    ("caravan", None), ("caravan", 40.0)])
def test_estimate_is_the_documented_formula(name, V):
    # (the slip power's floor, 5 % of the dissipated power, binds in none of the envelope
    # sets: slip is 73-96 % of the dissipation there)
    """The estimate recomputed here from the run's and the companion's states (twcore.h
    layout) by the formula of docs/nonlinear_model.md: e = K(V) |Q_c - Q_f| / (r - 1) /
    max(|Q_f|, floor) with the low-order allowance K(V) = 1 + V/(V + V_T); the companion
    on (n - 1)/2 + 1 nodes at twice the step; the statistics the documented sums.  Exact
    to 1e-12 (the same sums, other rounding)."""
    from towedwheel._native import layout as L
    pt, p = POINTS[name], envelope_params(name)
    if V is not None:
        p = p.replace(v=V * 2 * p.a * natural_frequency(p))
    r = simulate(p, SolverOptions(), t_end=pt.t_end,
                 initial={"psi0": pt.psi0, "psidot0": pt.psidot0}, keep_solver=True)
    K = low_order_factor(p.v / (2 * p.a * natural_frequency(p)))
    assert K == pytest.approx({"point_M": 1.030, "nose_gear": 1.317, "caravan": 1.557 if V
                               is None else 1.807}[name], abs=1e-3)
    s = r.solver
    st = s.core.st
    n = s.n
    nc = L.comp_n(n)
    k0 = L.base_size(n) + L.NCTRL
    kst = st[k0:k0 + L.base_size(nc)]
    assert kst[L.ST_DT] == 2 * s.dt                          # the companion's step
    f, g = _stats(st, n), _stats(kst, nc)
    # the run's statistics are those of its recorded outputs (right-point sums)
    q = r.outputs
    dts = np.diff(r.time)
    assert f[0] == pytest.approx(r.time[-1], rel=1e-10)      # a sum of the steps
    # the companion advanced to the run's time, within half its step (twi_comp_follow)
    assert abs(g[0] - f[0]) <= 0.5 * kst[L.ST_DT] * (1 + 1e-9)
    assert f[1] == np.abs(q["psi"]).max() and f[3] == np.abs(q["F_y"]).max()
    assert f[2] == pytest.approx(np.sum(dts * q["psi"][1:] ** 2), rel=1e-9)
    assert f[4] == pytest.approx(np.sum(dts * q["F_y"][1:] ** 2), rel=1e-9)
    # the slip work of the steps in which only the edge nodes slid (slide_frac at most
    # (W_0 + W_{n-1})/2a = 1/(n-1)), from the recorded outputs
    edge = q["slide_frac"][1:] <= (1 + 1e-9) / (n - 1)
    assert f[5] == pytest.approx(np.sum((dts * q["P_slip"][1:])[edge]), rel=1e-9, abs=1e-300)
    rr = (n - 1) / (nc - 1)

    def rel(a, b, floor):
        return abs(a - b) / max(abs(b), floor)
    ep = max(rel(g[1], f[1], 1e-6), rel(math.sqrt(g[2] / g[0]), math.sqrt(f[2] / f[0]), 1e-6))
    fref = p.mu_s * p.F_z
    eF = max(rel(g[3], f[3], 1e-6 * fref),
             rel(math.sqrt(g[4] / g[0]), math.sqrt(f[4] / f[0]), 1e-6 * fref))
    af, ag = st[L.ST_ACC:L.ST_ACC + 5], kst[L.ST_ACC:L.ST_ACC + 5]
    Pf, Pg, Df = af[2] / f[0], ag[2] / g[0], (af[1] + af[2]) / f[0]
    eS = rel(Pg, Pf, 0.05 * Df)
    est = s.error_estimate()
    for key, val in (("psi", ep), ("F_y", eF)):
        assert est[key] == pytest.approx(K * val / (rr - 1), rel=1e-12), key
    # the slip power's: at least the share the mesh does not resolve (twcore.c
    # slip_unresolved; zero or below the companion's at these sets)
    unres = (f[5] / f[0]) / max(abs(Pf), 0.05 * Df)
    assert est["P_slip"] == pytest.approx(max(K * eS / (rr - 1), unres), rel=1e-12)


def test_the_slip_power_estimate_is_floored_at_5_percent_of_the_dissipation():
    """Where the slip power is a sliver of the dissipation its relative error is measured
    against 5 % of the mean dissipated power (twcore.c tw_error_estimate): the caravan
    crawling at 0.05 m/s with its king pin damped (b_t = 1e4 N m s/rad) after a kick of
    0.002 rad/s dissipates 3.5 % of its energy by slip, so the floor binds (the envelope
    sets, 73-96 % slip, never reach it).  Recomputed from the two states to 1e-12."""
    from towedwheel._native import layout as L
    p = envelope_params("caravan").replace(v=0.05, b_t=1e4)
    T = 2 * math.pi / natural_frequency(p)
    r = simulate(p, SolverOptions(), t_end=12 * T, initial={"psidot0": 0.002},
                 keep_solver=True)
    s = r.solver
    n, nc = s.n, L.comp_n(s.n)
    st = s.core.st
    k0 = L.base_size(n) + L.NCTRL
    kst = st[k0:k0 + L.base_size(nc)]
    f, g = _stats(st, n), _stats(kst, nc)
    af, ag = st[L.ST_ACC:L.ST_ACC + 5], kst[L.ST_ACC:L.ST_ACC + 5]
    Pf, Pg, Df = af[2] / f[0], ag[2] / g[0], (af[1] + af[2]) / f[0]
    assert 0 < Pf < 0.05 * Df                                  # the floor binds
    K = low_order_factor(p.v / (2 * p.a * natural_frequency(p)))
    expect = K * abs(Pg - Pf) / (0.05 * Df) / ((n - 1) / (nc - 1) - 1)
    assert s.error_estimate()["P_slip"] == pytest.approx(expect, rel=1e-12)


def test_a_diverged_companion_says_nothing_is_converged():
    """A companion that fails (a non-finite state) while the run goes on: the estimate is
    infinite (not a number read from its last statistics), and the driver warns once,
    naming the companion, after the settling time (twcore.c tw_error_estimate, the
    monitor).  The companion's psi is made NaN inside the run's state array, where the
    companion's state lives."""
    import math
    from towedwheel._native import layout as L
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("caravan")
    s = make_solver(p, SolverOptions(), psi0=0.02)
    k0 = L.base_size(s.n) + L.NCTRL           # the companion's state in the run's
    s.run(200, every=200)
    s.core.st[k0 + L.ST_Y] = math.nan
    s.run(10, every=10)
    assert s.error_estimate() == {"max": math.inf, "psi": math.inf, "F_y": math.inf,
                                  "P_slip": math.inf}
    assert math.isfinite(s.core.st[L.ST_Y]) and s.core.st[k0 + L.ST_STATUS] == 1.0
    s = make_solver(p, SolverOptions(), psi0=0.02)
    d = CoSimDriver(s)
    settle = 10 * 2 * math.pi / natural_frequency(p)      # TW_EST_SETTLE periods
    msgs = []
    for k in range(int(1.2 * settle / 0.01)):
        if k == 10:
            s.core.st[k0 + L.ST_Y] = math.nan
        if m := d.do_step(0.01 * k, 0.01, v=p.v):
            msgs.append(m)
    assert len(msgs) == 1 and "companion run" in msgs[0] and "diverged" in msgs[0], msgs


def test_the_library_judges_the_estimate_after_ten_natural_periods():
    """A forced coarse run at M (n = 25, dt = T_n/50; its estimate 11 % in psi from the
    start): shorter than TW_EST_SETTLE = 10 natural periods (7 and 9.9) the estimate is
    reported with a note and not judged; from 10.1 periods on it warns (simulate's
    _settled, as the FMUs' monitor).  The energy residual's check is off here."""
    p = envelope_params("point_M")
    T = 2 * math.pi / natural_frequency(p)
    for k, warns in ((7.0, False), (9.9, False), (10.1, True)):
        r = simulate(p, SolverOptions(n=25, dt=T / 50, energy_tolerance=0.0), t_end=k * T,
                     initial={"psidot0": -2.0})
        est = r.summary["error_estimate"]
        assert est["max"] > 0.05 and r.summary["accuracy_warning"] is warns, k
        assert ("note" in est) is not warns, k


def test_the_driver_does_not_judge_a_start_up_transient():
    """The rig from rest into a hitch sway (verdict.hitch_sway, 2 % of v) through the
    compiled driver at 1 ms: the estimate of the run's means so far is 15 % after the
    first doStep and about 1 % from two natural periods on; the monitor judges it only
    from TW_EST_SETTLE = 10 periods on, so 12 periods pass silent (a monitor judging
    from the start would warn at once)."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.nonlinear.verdict import hitch_sway
    p = envelope_params("rig_0.6")
    T = 2 * math.pi / natural_frequency(p)
    inp = hitch_sway(p, 0.02)
    s = make_solver(p, SolverOptions())
    d = CoSimDriver(s)
    h, msgs, first = 1e-3, [], None
    for k in range(int(12 * T / h)):
        t = k * h
        if m := d.do_step(t, h, v=p.v, w=inp["w"](t), wdot=inp["wdot"](t)):
            msgs.append(m)
        if first is None:
            first = s.error_estimate()["max"]
    assert first > 0.05 and s.error_estimate()["max"] < 0.02
    assert msgs == []


def test_the_statistics_start_from_the_initial_state():
    """The run's and the companion's statistics start at t = 0 from the initial state:
    the largest |psi| and |F_y| are those of the initial outputs (a caster started at
    psi = 0.05 rad has a viscous patch force at once), the sums zero (twcore.c
    stats_start; a peak at t = 0 is in 20 of 34 random sets whose peak comes before a
    drop, docs/testing.md).  Exact."""
    from towedwheel._native import layout as L
    from towedwheel.nonlinear.solver import make_solver
    s = make_solver(envelope_params("caravan"), SolverOptions(), psi0=0.05)
    out = s.outputs()
    assert abs(out["F_y"]) > 0.0
    st, n, nc = s.core.st, s.n, L.comp_n(s.n)
    k0 = L.base_size(n) + L.NCTRL
    for stats in (_stats(st, n), _stats(st[k0:k0 + L.base_size(nc)], nc)):
        # T, largest |psi|, int psi^2, largest |F_y|, int F_y^2, the edge-only slip work
        assert list(stats) == [0.0, 0.05, 0.0, abs(out["F_y"]), 0.0, 0.0]


def test_estimate_warning_is_given_once():
    """A coarse run through the driver (M, n = 25, dt = T_n/50): one estimate warning in
    40 s, not one per doStep."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("point_M")
    T = 2 * math.pi / natural_frequency(p)
    d = CoSimDriver(make_solver(p, SolverOptions(n=25, dt=T / 50, energy_tolerance=0.0),
                                psidot0=-2.0))
    msgs = [m for k in range(400) if (m := d.do_step(0.1 * k, 0.1, v=p.v))]
    assert len(msgs) == 1 and "error estimate" in msgs[0], msgs
    # n and dt set by the user: the general remedy, not the rule's
    assert "set n = 0 and dt = 0 (the rule)" in msgs[0] and "chosen by the rule" not in msgs[0]


def test_a_fixed_step_on_the_rules_mesh_gets_the_general_remedy():
    """The rule's mesh (n = 0) with a step of the user's (M, dt = T_n/50, 30x the rule's):
    the estimate warns, with the general remedy, not the rule run's ('n and dt chosen by
    the rule', a step to set): dt is not the rule's, so that text would be wrong."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("point_M")
    T = 2 * math.pi / natural_frequency(p)
    s = make_solver(p, SolverOptions(dt=T / 50, energy_tolerance=0.0), psidot0=-2.0)
    assert s.n == rule_n(p, p.v) and s.dt == T / 50
    d = CoSimDriver(s)
    # 12 natural periods: judged from 10 on (TW_EST_SETTLE)
    msgs = [m for k in range(int(12 * T / 0.1)) if (m := d.do_step(0.1 * k, 0.1, v=p.v))]
    assert len(msgs) == 1 and "error estimate" in msgs[0], msgs
    assert "set n = 0 and dt = 0 (the rule)" in msgs[0] and "chosen by the rule" not in msgs[0]


def test_the_companion_starts_from_the_runs_initial_deformation():
    """A run started from a deformation q0: its companion starts from q0 at its own nodes,
    every other node of the run's odd mesh (twcore.c tw_core_start), so that the two
    runs the estimate compares start from one state.  1e-12 of max |q0|: the companion's
    node positions against the run's (linear interpolation at coinciding nodes; measured
    1e-18 m)."""
    from towedwheel._native import layout as L
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("caravan")
    n = rule_n(p, p.v)
    x = np.linspace(-p.a, p.a, n)
    q0 = 1e-3 * (1 - (x / p.a) ** 2) * (1 + x / p.a)      # m, zero at the edges, skewed
    s = make_solver(p, SolverOptions(), q0=q0)
    nc = L.comp_n(n)
    assert s.n == n and (n - 1) == 2 * (nc - 1)
    k0 = L.base_size(n) + L.NCTRL
    kq = s.core.st[k0 + L.ST_Y + 2:k0 + L.ST_Y + 2 + nc]
    assert np.allclose(kq, q0[::2], rtol=0, atol=1e-12 * np.abs(q0).max())


# a random set of the verdict's sample (study_verdict.py --seed 41, #12; V = 5.67, the
# slip power 3 % of the dissipation): the rule's run warns, its error first order in dt
SEED41_12 = dict(v=12.96, l=0.1478, sigma=0.3726, a=0.08313, J_A=301.7, k=1.175e6,
                 b=1879.0, b_t=0.0, F_z=202.0, mu_s=1.0, mu_d=0.7, m=1.0, l_c=0.0739)


def test_a_rule_run_that_warns_names_a_step_that_meets_the_accuracy():
    """Where n and dt are the rule's, the warning names the step that brings the estimate
    to half the accuracy at first order in the step (dt acc / (2 estimate)), and a run at
    that step does: its estimate within [0.25, 0.75] x the accuracy (the estimate at the
    warning is of the run so far, and the order is not exactly one).  The CLI gives the
    same remedy from the run's last estimate, and --refine; with a step of the user's,
    lower --dt."""
    import re

    from towedwheel.cli import main
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.params import TowedWheelParams
    p = TowedWheelParams(**SEED41_12)
    d = CoSimDriver(make_solver(p, SolverOptions(energy_tolerance=0.0), psi0=0.05))
    dt0 = d.solver.dt
    # (this set also exceeds the friction limit, 5.5 mu_s F_z: that warning apart)
    msgs = [m for k in range(114) if (m := d.do_step(0.1 * k, 0.1, v=p.v))
            and "error estimate" in m]
    assert len(msgs) == 1 and "chosen by the rule" in msgs[0], msgs
    est = float(re.search(r"error estimate ([0-9.e+-]+) of", msgs[0]).group(1))
    dt_fo = float(re.search(r"dt = ([0-9.e+-]+) s would bring the estimate to half",
                            msgs[0]).group(1))
    assert dt_fo == pytest.approx(0.5 * dt0 * 0.02 / est, rel=0.03)   # printed to 2 digits
    # it names the quantity whose estimate is the largest of the three it lists (here the
    # slip power: a third of the psi and F_y ones would not lead); exact, the same prints
    m = re.search(r"error estimate ([0-9.e+-]+) of (.+?) at t = .*\(estimates: psi "
                  r"([0-9.e+-]+), F_y ([0-9.e+-]+), slip power ([0-9.e+-]+);", msgs[0])
    three = [float(m.group(k)) for k in (3, 4, 5)]
    assert float(m.group(1)) == max(three)
    assert m.group(2) == ("psi", "the lateral force F_y",
                          "the mean slip power")[int(np.argmax(three))], msgs[0]
    r = simulate(p, SolverOptions(dt=dt_fo), t_end=11.4, initial={"psi0": 0.05})
    assert 0.25 * 0.02 <= r.summary["error_estimate"]["max"] <= 0.75 * 0.02

    def cli_warning(*extra):
        import contextlib
        import io
        import tempfile
        err = io.StringIO()
        with tempfile.TemporaryDirectory() as out, contextlib.redirect_stderr(err):
            main(["simulate", "--params", "table1_point_M", *sum(
                (["--set", f"{k}={v}"] for k, v in SEED41_12.items()), []),
                "--t-end", "11.4", "--psi0", "0.05", "--psidot0", "0", "--out", out,
                "--no-progress", *extra])
        return [ln for ln in err.getvalue().splitlines()
                if "warning" in ln and "error estimate" in ln]

    w = cli_warning()
    assert len(w) == 1 and "re-run with --refine 4" in w[0] and "half the accuracy" in w[0], w
    # the CLI's step is the core's formula on the whole run's estimate: dt acc / (2 est)
    # with the rule's dt (the CLI's run is dt0's: the same set, start and rule); 5 %: the
    # step printed to 2 digits (half a unit of the second), the estimate to 3
    est_cli = float(re.search(r"the error estimate ([0-9.e+-]+) exceeds", w[0]).group(1))
    dt_cli = float(re.search(r"dt = ([0-9.e+-]+) s would bring", w[0]).group(1))
    assert dt_cli == pytest.approx(0.5 * dt0 * 0.02 / est_cli, rel=0.05), w
    w = cli_warning("--dt", "1e-4")
    assert len(w) == 1 and "lower --dt (at first order" in w[0], w


# a shopping-trolley castor (probe24d: v = 0.5 m/s, a = 2.5 mm, F_z = 40 N, 50 Hz; V =
# 0.32): the rule's run (n = 97) warns at an estimate of 0.46, of the slip power
TROLLEY = dict(v=0.5, l=0.03, sigma=0.005, a=0.0025, J_A=2.776e-05, k=2e5, b=320.0,
               b_t=0.0, F_z=40.0, mu_s=1.0, mu_d=0.7, m=0.05, l_c=0.015)


def test_a_warning_does_not_name_a_step_below_the_work_bound():
    """Where the step that would bring the estimate to half the accuracy is below the
    work bound (1e6 steps per simulated second), which refuses it as dt, the core's
    warning (FMUs, driver) and the CLI's say so and name the mesh instead of "set dt"
    (before probe24d both named dt = 2.9e-07 s, which the same tools refuse; a step 8x
    finer raised this run's estimate to 0.93, the mesh 8x finer lowered it to 0.001)."""
    import contextlib
    import io
    import re
    import tempfile

    from towedwheel.cli import main
    from towedwheel.cosim import CoSimDriver
    from towedwheel.errors import ParameterError
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.params import TowedWheelParams
    p = TowedWheelParams(**TROLLEY)
    d = CoSimDriver(make_solver(p, SolverOptions(), psi0=0.05))
    msgs = [m for k in range(50) if (m := d.do_step(0.01 * k, 0.01, v=p.v))
            and "error estimate" in m]
    assert len(msgs) == 1 and "chosen by the rule" in msgs[0], msgs
    dt_fo = float(re.search(r"dt = ([0-9.e+-]+) s would bring the estimate to half",
                            msgs[0]).group(1))
    assert dt_fo < 1e-6, msgs[0]         # the case: below the bound (2.9e-07 s)
    assert "below the smallest step allowed (1e-06 s" in msgs[0], msgs[0]
    assert "raise n" in msgs[0] and "set dt" not in msgs[0], msgs[0]
    with pytest.raises(ParameterError, match="dt"):   # why it is no remedy: refused
        simulate(p, SolverOptions(dt=dt_fo), t_end=0.5, initial={"psi0": 0.05})
    err = io.StringIO()
    with tempfile.TemporaryDirectory() as out, contextlib.redirect_stderr(err):
        main(["simulate", "--params", "table1_point_M", *sum(
            (["--set", f"{k}={v}"] for k, v in TROLLEY.items()), []),
            "--t-end", "0.5", "--psi0", "0.05", "--psidot0", "0", "--out", out,
            "--no-progress"])
    w = [ln for ln in err.getvalue().splitlines()
         if "warning" in ln and "error estimate" in ln]
    assert len(w) == 1 and "below the smallest step allowed, 1e-06 s" in w[0], w
    assert "raise --n" in w[0] and "set --dt" not in w[0], w


def test_speed_ramp_from_standstill_to_30_m_s():
    """The default FMU driver from standstill (the mesh for V -> 0: 97 nodes, which
    serves every faster speed) up a ramp to 30 m/s in 3 s at M with sliding: the step
    follows the speed (at 30 m/s v dt/(2a) = 0.04, the transit's limit; at standstill
    1500 steps per period), no speed-range warning, the estimate reported and finite."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("point_M")
    s = make_solver(p, SolverOptions(), v=0.0, psidot0=-0.5)
    assert s.n == rule_n(p, 0.0) == 97
    T = 2 * math.pi / natural_frequency(p)
    assert s.dt == pytest.approx(T / 1500, rel=1e-12)
    d = CoSimDriver(s)
    h, msgs = 0.01, []
    for k in range(400):
        v = min(30.0, 10.0 * k * h)
        m = d.do_step(k * h, h, v=v, vdot=10.0 if k * h < 3.0 else 0.0)
        if m:
            msgs.append(m)
    assert not [m for m in msgs if "below the speed range" in m], msgs
    assert s.dt == pytest.approx(0.04 * 2 * p.a / 30.0, rel=1e-12)
    est = s.error_estimate()
    assert math.isfinite(est["max"]) and est["max"] >= 0.0
    assert all(math.isfinite(d.value(nm)) for nm in ("psi", "F_hitch_x", "W_slip"))


def test_richardson_limit_of_the_verdicts_reference():
    """The converged reference of the verdict and of the envelope scenario
    (verdict.richardson_limit, limit_uncertainty) on sequences whose limits are known in
    closed form; to rounding (1e-12 relative)."""
    from towedwheel.nonlinear.verdict import limit_uncertainty, richardson_limit
    L, C = 0.0754, 0.013
    for p in (0.5, 1.0, 2.0, 3.0):       # q_k = L + C 2^(-p k): exact within the clamps
        q = [L + C * 2.0 ** (-p * k) for k in range(3)]
        assert richardson_limit(*q) == pytest.approx(L, rel=1e-12, abs=1e-15)
        assert limit_uncertainty(*q) == pytest.approx(abs(L - q[2]), rel=1e-9)
    q = [L + C * 2.0 ** (-4.0 * k) for k in range(3)]      # order 4: clamped at 3
    assert richardson_limit(*q) == pytest.approx(q[2] + (q[2] - q[1]) / 7.0, rel=1e-12)
    q = [L + C * 1.2 ** (-k) for k in range(3)]            # order 0.26: clamped at 0.5
    assert richardson_limit(*q) == pytest.approx(
        q[2] + (q[2] - q[1]) / (math.sqrt(2.0) - 1.0), rel=1e-12)
    # not converging monotonically: no extrapolation, the last difference the uncertainty
    for q, u in (([1.0, 1.01, 1.03], 0.02),     # the differences grow
                 ([1.0, 1.01, 1.02], 0.01),     # they do not shrink
                 ([1.0, 1.02, 1.01], 0.01),     # they change sign
                 ([1.0, 1.0, 1.01], 0.01)):     # the first is zero
        assert richardson_limit(*q) == q[2]
        assert limit_uncertainty(*q) == pytest.approx(u, rel=1e-9)


def test_verdict_under_hitch_motion():
    """The FMUs' other input: the caravan from rest with its hitch swaying laterally near
    resonance (verdict.hitch_sway, 2 % of v, 4 s; the run and its converged reference
    alike).  Measured: accurate and silent, true error 0.49 % (slip power), estimate
    0.39 %; band: the category, the true error below 1 %, the estimate within a factor 3
    of it (first order: the estimate is the error to leading order)."""
    from towedwheel.nonlinear.verdict import hitch_sway
    p = envelope_params("caravan")
    sway = hitch_sway(p, 0.02)
    # the inputs agree with each other: wdot the derivative of w (central differences,
    # h = 1e-5 s: truncation 1e-9 relative), amplitude 2 % of v at 0.8 omega_n
    w8 = 0.8 * natural_frequency(p)
    for t in (0.0, 0.37, 1.9):
        fd = (sway["w"](t + 1e-5) - sway["w"](t - 1e-5)) / 2e-5
        assert fd == pytest.approx(sway["wdot"](t), rel=1e-7, abs=1e-9 * p.v * w8)
    assert sway["w"](math.pi / (2 * w8)) == pytest.approx(0.02 * p.v, rel=1e-12)
    row = check_set(p, {"psi0": 0.0, "psidot0": 0.0}, 4.0, inputs=sway)
    assert row["category"] == CATEGORIES[0], row
    assert row["true_error"] < 0.01
    assert 1.0 / 3.0 <= row["estimate"] / row["true_error"] <= 3.0
    # the sway is the only excitation: without it the caster stays at rest
    assert row["errors"]["psi_max"] < 0.005


def test_smallest_mesh_with_a_companion_has_an_estimate():
    """The error estimator's companion needs n >= 21 (SolverOptions.error_estimate's
    'needs n >= 21', twcore.h TW_COMP_MIN_N): on n = 21, the smallest such mesh, the
    solver reports an estimate (a finite number; 1 s of a run, too short to be judged,
    but there), on n = 20 none, and says why."""
    p = envelope_params("point_M")
    for n, has in ((21, True), (20, False)):
        r = simulate(p, SolverOptions(n=n), t_end=1.0, initial={"psidot0": -2.0},
                     keep_solver=True)
        est = r.solver.error_estimate()
        assert (est["max"] is not None) == has, (n, est)
        if has:
            assert math.isfinite(est["max"]) and est["max"] >= 0.0
        else:
            assert "no companion" in est["note"]
        # the summary says the same: a short run's estimate is 'not judged' where there
        # is one; where there is none, its note says why (not that it is not judged)
        note = r.summary["error_estimate"]["note"]
        assert ("not judged" in note) == has and ("no companion" in note) == (not has), note


def test_true_errors_use_the_estimators_floors():
    """verdict.true_errors: |q - ref| / max(|ref|, floor) with the floors of twcore.c
    tw_error_estimate: 1e-6 rad for psi, 1e-6 mu_s F_z for F_y, and 5 % of the
    reference's mean dissipated power for the slip power.  Hand-computed values; to
    rounding (1e-12 relative)."""
    ref = {"psi_max": 0.0, "psi_rms": 0.1, "F_max": 0.0, "F_rms": 50.0, "P_slip": 0.01,
           "P_diss": 1.0}
    q = {"psi_max": 2e-6, "psi_rms": 0.103, "F_max": 1e-3, "F_rms": 49.0, "P_slip": 0.02}
    e = true_errors(q, ref, fref=200.0)
    assert e["psi_max"] == pytest.approx(2.0, rel=1e-12)       # 2e-6 / 1e-6
    assert e["psi_rms"] == pytest.approx(0.03, rel=1e-12)      # |ref| above the floor
    assert e["F_max"] == pytest.approx(1e-3 / 2e-4, rel=1e-12)  # floor 1e-6 x 200 N
    assert e["F_rms"] == pytest.approx(0.02, rel=1e-12)
    # the slip power a sliver (1 %) of the dissipation: against 5 % of it, 0.05 W, not
    # against itself (which would call a 0.01 W difference 100 %)
    assert e["P_slip"] == pytest.approx(0.01 / 0.05, rel=1e-12)
    ref["P_slip"] = 0.5                                          # above the floor: itself
    assert true_errors(q, ref, 200.0)["P_slip"] == pytest.approx(0.48 / 0.5, rel=1e-12)


def test_slip_the_mesh_does_not_resolve_is_in_the_estimate():
    """The rig (Table 2) at 0.1 m/s from psi(0) = 3e-4 rad at rest, 3 s: only the two edge
    nodes slide at the rule's mesh (n = 97; p_cr = 0 there), the true sliding zones being
    narrower than a cell.  The slip booked is the edge nodes' jump loss, 4.2e-8 J, against
    3.6e-7 J at 4x the mesh and 1/8 the step (measured; 3.8e-7 at 8x): the run's slip power
    is off by a factor of 8.6, and the companion repeats it (its estimate 1.5 %).  The
    slip's estimate is at least the share of the slip from steps in which only edge nodes
    slid (twcore.c slip_unresolved): 1 here, exactly, and the summary's note names the
    mesh as the remedy.  Band: the refined run must have at least 5x the slip work (the
    claim), and from psi(0) = 0.05 rad, where the zones are wide, the share is 1.3e-7
    (band 1e-4) and the estimate is the companion's (1.9 %)."""
    p = envelope_params("rig_0.6").replace(v=0.1)
    r = simulate(p, SolverOptions(), t_end=3.0, initial={"psi0": 3e-4, "psidot0": 0.0})
    s, est = r.summary, r.summary["error_estimate"]
    assert s["n"] == 97 and s["slip_unresolved"] == 1.0
    assert est["P_slip"] == 1.0 and est["max"] == 1.0 and s["accuracy_warning"]
    assert "raise n" in s["slip_unresolved_note"] and "n = 97" in s["slip_unresolved_note"]
    from towedwheel.nonlinear.solver import make_solver
    f = make_solver(p, SolverOptions(n=385, dt=s["dt_s"] / 8, error_estimate=False),
                    psi0=3e-4, psidot0=0.0)
    k = int(round(3.0 / f.dt))
    f.run(k, every=k)
    assert f.energy()["W_slip"] > 5 * r.energy["W_slip"]
    big = simulate(p, SolverOptions(), t_end=3.0, initial={"psi0": 0.05, "psidot0": 0.0})
    assert big.summary["slip_unresolved"] < 1e-4
    assert "slip_unresolved_note" not in big.summary
    assert 0.0 < big.summary["error_estimate"]["P_slip"] < 0.05


def test_the_driver_names_the_mesh_where_the_slip_is_not_resolved():
    """The same rig through the communication-point driver (as the FMUs), 40 s (judged
    from 10 natural periods of eq. (8) on: the warning comes at 2.7 s): one warning, of
    the mean slip power, naming the edge nodes and the mesh as the remedy, not a step to
    set."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("rig_0.6").replace(v=0.1)
    import re
    s = make_solver(p, SolverOptions(energy_tolerance=0.0), psi0=3e-4, psidot0=0.0, v=p.v)
    d = CoSimDriver(s)
    msgs, est = [], None
    for k in range(400):
        if m := d.do_step(0.1 * k, 0.1, v=p.v):
            msgs.append(m)
            est = s.error_estimate()     # at the warning's step (the communication point's)
    assert len(msgs) == 1, msgs
    assert "of the mean slip power" in msgs[0] and "only the patch's edge nodes slid" in msgs[0]
    assert "raise n" in msgs[0] and "dt = " not in msgs[0], msgs[0]
    # the run's own mesh (the rule's, 97; its companion's is 49), and the other two
    # estimates under their own names, as printed with %.3g (rel 5e-3: half a unit in the
    # third digit; psi's and F_y's differ 100x here)
    assert s.n == 97 and f"(n = {s.n})" in msgs[0], msgs[0]
    got = re.search(r"estimates: psi ([0-9.e+-]+), F_y ([0-9.e+-]+), slip power "
                    r"([0-9.e+-]+)\)", msgs[0])
    assert got, msgs[0]
    assert float(got[1]) == pytest.approx(est["psi"], rel=5e-3)
    assert float(got[2]) == pytest.approx(est["F_y"], rel=5e-3)
    assert float(got[3]) == pytest.approx(est["P_slip"], rel=5e-3)


def test_refine_turns_to_the_mesh_first_where_the_slip_is_not_resolved():
    """simulate(refine=1) on that run: the re-run doubles the mesh at the same step (a
    finer step at n = 97 would lower the edge nodes' jump loss, further from the
    converged slip), and its slip work is 6.8x the first run's (measured; band 5x)."""
    p = envelope_params("rig_0.6").replace(v=0.1)
    r = simulate(p, SolverOptions(), t_end=3.0, initial={"psi0": 3e-4, "psidot0": 0.0},
                 refine=1)
    runs = r.summary["refinements"]
    assert [x["n"] for x in runs] == [97, 193]
    assert runs[1]["dt_s"] == runs[0]["dt_s"]
    first = simulate(p, SolverOptions(), t_end=3.0, initial={"psi0": 3e-4, "psidot0": 0.0})
    assert r.energy["W_slip"] > 5 * first.energy["W_slip"]


def test_refine_stays_on_the_mesh_until_the_unresolved_slip_is_resolved():
    """simulate(refine=4), the CLI's advice for that run: the re-run at n = 193 estimates
    0.73 (its companion is on n = 97, whose edge-only slip it repeats), less than 1.5x
    below the first run's 1.0; the re-runs stay on the mesh (a step re-run there went
    to 0.97 and the refinement ended warned at n = 769) and the last run, n = 1537 at the
    rule's step, is silent and within the accuracy of the mesh-converged slip power
    (measured 0.28 % against n = 3073 at the same step; 0.14 % against n = 1537 at dt/4)."""
    p = envelope_params("rig_0.6").replace(v=0.1)
    init = {"psi0": 3e-4, "psidot0": 0.0}
    r = simulate(p, SolverOptions(), t_end=3.0, initial=init, refine=4)
    runs = r.summary["refinements"]
    assert [x["n"] for x in runs] == [97, 193, 385, 769, 1537], runs
    assert {x["dt_s"] for x in runs} == {runs[0]["dt_s"]}, runs     # the mesh alone
    assert not r.summary["accuracy_warning"], r.summary.get("refine_note")
    ref = simulate(p, SolverOptions(n=3073, dt=runs[0]["dt_s"], error_estimate=False),
                   t_end=3.0, initial=init)
    W, D = ref.energy["W_slip"], ref.energy["W_slip"] + ref.energy["W_visc"]
    # the accuracy asked for (0.02), on the estimator's floor of 5 % of the dissipation
    assert abs(r.energy["W_slip"] - W) / max(W, 0.05 * D) < 0.02


def test_unresolved_slip_names_the_mesh_when_another_estimate_is_larger():
    """The nose gear (scenarios/params) from rest under a lateral hitch sway of 1e-3 of
    its speed (verdict.hitch_sway), 12 natural periods: the force's estimate is the
    largest (0.24) and the slip power's, 0.115, is the share the mesh does not resolve.
    The error is the mesh's there (the largest |F_y| 14.0 / 15.1 / 15.1 N at n = 55, 109,
    217: probe23d), so the summary's note and the driver's warning name the mesh first,
    not only a finer step (before, the warning named dt = 3.1e-6 s, at which the run
    still warned, 0.80).  Band on the mesh's effect: the largest |F_y| at n = 109 at
    least 5 % above n = 55's (measured 7 %)."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.nonlinear.verdict import hitch_sway
    from towedwheel.params import load_params
    p = load_params("nose_gear_20ms")
    T = 2 * math.pi / natural_frequency(p)
    sway = hitch_sway(p, 1e-3)
    r = simulate(p, SolverOptions(), t_end=12 * T, inputs=sway)
    est = r.summary["error_estimate"]
    assert est["F_y"] == est["max"] > est["P_slip"] == r.summary["slip_unresolved"] > 0.02
    assert "raise n" in r.summary["slip_unresolved_note"]
    fine = simulate(p, SolverOptions(n=2 * (r.summary["n"] - 1) + 1, dt=r.summary["dt_s"]),
                    t_end=12 * T, inputs=sway)
    assert fine.summary["F_y_max_N"] > 1.05 * r.summary["F_y_max_N"]
    d = CoSimDriver(make_solver(p, SolverOptions(energy_tolerance=0.0), v=p.v))
    h = T / 20
    msgs = [m for k in range(240) if (m := d.do_step(k * h, h, v=p.v, w=sway["w"](k * h),
                                                     wdot=sway["wdot"](k * h)))]
    assert len(msgs) == 1, msgs
    assert "of the lateral force F_y" in msgs[0] and "raise n first" in msgs[0], msgs[0]


@pytest.mark.parametrize("psi0, b_t", [(3e-3, 0.61), (3e-4, 61.0)])
def test_the_unresolved_share_is_recomputed_from_the_steps(psi0, b_t):
    """twcore.c slip_unresolved against its definition, recomputed from the run's own
    per-step outputs (docs/nonlinear_model.md, "Slip the mesh does not resolve"): the work
    dt P_slip of the steps whose slide_frac is at most 1/(n-1) (only the two edge nodes
    slid), over the run's time, against the mean slip power |W_slip|/T floored at 5 % of
    the mean dissipated power (W_slip + W_visc)/T.  The rig at 0.1 m/s, 3 s: from psi(0) =
    3e-3 rad interior nodes slide in most steps (a share of 8.5e-5, measured); at 100x the
    castor damping from 3e-4 rad all the slip is edge-only but a sliver of the dissipation
    (P = 0.61 x 5 % of D), so the share is P / (0.05 D), not 1.  Tolerance 1e-9 relative:
    the same sums in another order (measured 1e-15).  The slip's estimate is at least the
    share, and the note (base.slip_unresolved_note) is given only where the estimate is
    the share and above the accuracy."""
    from towedwheel.nonlinear.model import OUTPUT_NAMES
    from towedwheel.nonlinear.solver import make_solver
    p = envelope_params("rig_0.6").replace(v=0.1, b_t=b_t)
    f = make_solver(p, SolverOptions(), psi0=psi0, psidot0=0.0)
    k = int(round(3.0 / f.dt))
    rows = f.run(k, every=1)
    sf, ps = rows[:, OUTPUT_NAMES.index("slide_frac")], rows[:, OUTPUT_NAMES.index("P_slip")]
    edge_only = sf <= (1.0 + 1e-9) / (f.n - 1)
    assert 0 < edge_only.sum() and (sf[edge_only] > 0).any()     # the case is exercised
    T, E = k * f.dt, f.energy()
    P, D = abs(E["W_slip"]) / T, (E["W_slip"] + E["W_visc"]) / T
    ref = f.dt * ps[edge_only].sum() / T / max(P, 0.05 * D)
    u = f.slip_unresolved()
    assert u == pytest.approx(ref, rel=1e-9)
    est = f.error_estimate()
    assert est["P_slip"] >= u and est["max"] >= est["P_slip"]
    if b_t > 1.0:
        # all the slip edge-only: the share is the slip power over the floor, in (0, 1)
        assert P < 0.05 * D and u == pytest.approx(P / (0.05 * D), rel=1e-9)
        assert est["P_slip"] == est["max"] == u and u > 0.02
        assert f"n = {f.n}" in f.slip_unresolved_note(est, 0.02)
        assert f.slip_unresolved_note(est, 1.01 * u) is None    # within the accuracy
    else:
        assert 0.0 < u < 1e-3 < est["max"]                      # the companion's estimate
        assert f.slip_unresolved_note(est, 0.02) is None        # not the share: no note


def test_the_cli_names_the_mesh_where_the_slip_is_not_resolved(tmp_path):
    """`towedwheel simulate` on the rig at 0.1 m/s from psi(0) = 3e-4 rad at rest, 3 s
    (the rule's n = 97): the warning line carries the summary's note (raise n) and says
    that --refine refines the mesh first here, not a step to set (before the note, the
    CLI's hint was "set --dt", at which the slip power moves away from the converged)."""
    import subprocess
    import sys
    from pathlib import Path
    r = subprocess.run([sys.executable, "-m", "towedwheel", "simulate", "--params",
                        "table2_rig", "--set", "v=0.1", "--psi0", "3e-4", "--psidot0", "0",
                        "--t-end", "3", "--out", str(tmp_path / "o")], capture_output=True,
                       text=True, timeout=120, cwd=str(Path(__file__).resolve().parents[1]))
    assert r.returncode == 0, r.stderr
    warn = [ln for ln in r.stderr.splitlines() if ln.startswith("towedwheel: warning")]
    assert len(warn) == 1, r.stderr
    assert "narrower than a mesh cell (n = 97)" in warn[0] and "raise n" in warn[0]
    assert "--refine 4 refines the mesh first here" in warn[0]
    assert "set --dt" not in warn[0] and "at first order in the step" not in warn[0]


# -- mut24a: the speed range's watch, the profiles' rates, the verdict's steps ----------

def test_speed_range_watched_only_where_the_fmus_monitor_watches_it():
    """The speed range is watched where the FMUs' monitor watches it (twcore.c monitor:
    with the error estimate on): point M at 0.2978 m/s with v_min = 3 m/s (61 nodes, the
    rule asks for 97 there) notes it with the estimate, and without one neither the
    library nor the co-simulation driver (the C monitor) on the same run says a word of
    it.  The threshold is the rule's at the accuracy asked for: at accuracy = 0.01 the
    mesh at 3 m/s is tests/_steprule.py's 121 nodes and the rule asks for 193 at 0.2978
    m/s (above the 97 of the default accuracy's rule at rest: a threshold of the default
    accuracy would find no speed that asks for more than 121).  Exact integers."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.params import TowedWheelParams
    p = TowedWheelParams()

    def lib(**kw):
        return simulate(p, SolverOptions(v_min=3.0, **kw), t_end=0.2,
                        initial={"psidot0": -2.0}).summary

    def driver(**kw):
        d = CoSimDriver(make_solver(p, SolverOptions(v_min=3.0, **kw), psidot0=-2.0), 0.0)
        return [m for k in range(20) if (m := d.do_step(0.01 * k, 0.01, v=p.v))]
    assert "(n = 61 from v_min = 3 m/s; the rule asks for n = 97 here)" in lib()[
        "speed_range_note"]
    assert any("below the speed range" in m for m in driver())
    s = lib(error_estimate=False)
    assert s["n"] == 61 and "speed_range_note" not in s and not s["accuracy_warning"], s
    assert not [m for m in driver(error_estimate=False) if "below the speed range" in m]
    s = lib(accuracy=0.01)
    assert rule_n(p, 3.0, 0.01) == s["n"] == 121 and rule_n(p, p.v, 0.01) == 193
    assert "(n = 121 from v_min = 3 m/s; the rule asks for n = 193 here)" in s.get(
        "speed_range_note", ""), s


def test_speed_range_note_names_the_time_of_the_speed_it_names():
    """The note's speed is the hitch's speed at the note's time: under the caravan's
    braking (25 -> 5 m/s) v(t_note) is the noted speed.  Tolerance 2e-5 relative: both
    are printed with %g (6 digits: 5e-6 of the speed; 5e-7 s of t ~ 1 s at |vdot| <= 31
    m/s^2, 6e-7 of the speed), well below the one step later the note would be off by
    (2.24e-4 s at ~30 m/s^2: 3e-4 of the speed)."""
    import re
    from towedwheel.nonlinear.verdict import speed_profile
    p = envelope_params("caravan")
    inputs = speed_profile(p, "brake", 2.5)
    r = simulate(p, SolverOptions(), t_end=2.5, inputs=inputs, initial={"psi0": 0.02})
    m = re.search(r"hitch speed (\S+) m/s at t = (\S+) s", r.summary["speed_range_note"])
    assert m, r.summary
    speed, t = float(m.group(1)), float(m.group(2))
    assert 0.5 < t < 1.25 and speed < p.v                    # within the ramp (0.5-1.25 s)
    assert inputs["v"](t) == pytest.approx(speed, rel=2e-5)


def test_speed_profile_rates_are_the_speeds_derivatives():
    """Each profile's vdot is the derivative of its v (the model takes both: a vdot that
    is not v's is a different tow): the central difference over h = 1e-5 s at points in
    the ramps and holds.  Tolerance 1e-6 of v: the difference's truncation h^2/6 |v'''|
    (v''' <= v (pi/T)^3 / 2 ~ 14 m/s^3 at T = 3 s: 2.4e-10) and round-off (1e-16 v / h:
    2.5e-10) far below; a rate off by a factor or a sign is off by ~|vdot| (up to 13
    m/s^2)."""
    from towedwheel.nonlinear.verdict import speed_profile
    p = envelope_params("caravan")
    h = 1e-5
    for kind in ("accel", "brake", "stopgo"):
        u = speed_profile(p, kind, 10.0)       # ramps 2-5 s (stopgo: and back 6-9 s)
        for t in (1.0, 2.3, 3.5, 4.9, 5.5, 6.4, 7.5, 8.8, 9.5):
            num = (u["v"](t + h) - u["v"](t - h)) / (2.0 * h)
            assert u["vdot"](t) == pytest.approx(num, abs=1e-6 * p.v), (kind, t)
        assert max(abs(u["vdot"](t)) for t in (3.5, 7.5)) > 1.0      # the ramps move


def test_profile_v_min_is_the_profiles_slowest_speed():
    """profile_v_min: the accel's start 0.3 v and the brake's end 0.2 v (the profiles'
    own slowest speeds, speed_profile), and for a stop the speed at V = v / (2 a omega_n)
    = 0.5 (params.to_dimensionless), at most v (a set slower than that declares its own
    speed).  1e-12: round-off."""
    from towedwheel.nonlinear.verdict import profile_v_min, speed_profile
    from towedwheel.params import TowedWheelParams, to_dimensionless
    p = envelope_params("caravan")                                   # V = 12
    for kind in ("accel", "brake"):
        u = speed_profile(p, kind, 10.0)
        slowest = min(u["v"](t) for t in np.linspace(0.0, 10.0, 1001))
        assert profile_v_min(p, kind) == pytest.approx(slowest, rel=1e-12)
    v_stop = profile_v_min(p, "stopgo")
    assert to_dimensionless(p.replace(v=v_stop)).V == pytest.approx(0.5, rel=1e-12)
    slow = TowedWheelParams().replace(v=0.1)                          # V ~ 0.1 < 0.5
    assert to_dimensionless(slow).V < 0.5 and profile_v_min(slow, "stopgo") == 0.1


def test_verdict_steps_under_a_varying_speed_and_with_the_mesh_check(monkeypatch):
    """check_set's steps: under a braking recorded every 2nd step the reference starts
    from the run's smallest step (the smallest recorded interval / 2, against the same
    run recorded every step: 1e-3, the step changes by far less between two steps);
    with mesh_check and reference_step = 0.5 the finer mesh runs at the run's own step
    and the run's hitch inputs, the reference at half the step."""
    from towedwheel.nonlinear import verdict
    p = envelope_params("caravan")
    init = {"psi0": 0.02, "psidot0": 0.0}
    inputs = verdict.speed_profile(p, "brake", 2.5)
    seen = []

    def stop(p, init, t_end, n, dt, sliding=True, measure=None, inputs=None):
        seen.append(dt)
        raise RuntimeError("stop")
    monkeypatch.setattr(verdict, "converged", stop)
    with pytest.raises(RuntimeError, match="stop"):
        verdict.check_set(p, init, 2.5, inputs=inputs,
                          options=SolverOptions(record_every=2))
    r = simulate(p, SolverOptions(), t_end=2.5, inputs=inputs, initial=init)
    assert seen[0] == pytest.approx(np.diff(r.time).min(), rel=1e-3)
    # the mesh check: the finer mesh at the run's step and inputs (sway), the reference
    # at reference_step times it
    pt = POINTS["caravan"]
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    sway = verdict.hitch_sway(p, 0.02)
    calls: dict[str, tuple] = {}

    def exact(p, init, t_end, n, dt, sliding=True, measure=None, inputs=None):
        calls["converged"] = (n, dt, inputs)
        r = simulate(p, SolverOptions(n=n, dt=dt), t_end=t_end, initial=init, inputs=inputs)
        return dict(verdict.quantities(r), uncertainty={}, finest={})

    def finer(p, init, t_end, n, dt, sliding=True, inputs=None):
        calls["mesh_alone"] = (n, dt, inputs)
        return verdict.quantities(simulate(p, SolverOptions(n=n, dt=dt), t_end=t_end,
                                           initial=init, inputs=inputs))
    monkeypatch.setattr(verdict, "converged", exact)
    monkeypatch.setattr(verdict, "mesh_alone", finer)
    row = verdict.check_set(p, init, 0.05, inputs=sway, mesh_check=True, reference_step=0.5)
    assert calls["mesh_alone"] == (row["n"], row["dt"], sway)
    assert calls["converged"] == (row["n"], 0.5 * row["dt"], sway)
