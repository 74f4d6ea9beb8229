"""The internal step follows the speed (issue 12 item 4).

With the default step (``SolverOptions.dt = 0``) a step taken at a speed other than the
one dt was chosen for re-chooses dt = min(cfl h / v, dt_max) and restarts the time grid
at the current time.  Checked here: the Courant number of a speed ramp never exceeds the
``cfl`` setting, time stays t_base + i dt, constant speed is untouched (bitwise), the
communication-point driver's result still does not depend on the communication step, a
roll-back across a speed change is bitwise, and a ramp 0.1 -> 0.6 m/s at the rig reaches
the slip power of a run started at 0.6 m/s (the former fixed step does not).
"""

import json

import numpy as np
import pytest
from _steprule import rule_dt
from towedwheel.cosim import CoSimDriver
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import TowedWheelParams, load_params

M = TowedWheelParams()


def _ramp(t):
    """0.1 m/s, then 0.5 m/s^2 up to 1.0 m/s (changes at every step), held."""
    return 0.1 if t < 0.2 else min(1.0, 0.1 + 0.5 * (t - 0.2))


@pytest.mark.parametrize("scheme", ["fast", "reference"])
def test_a_speed_change_keeps_the_clock(scheme):
    """When the speed changes the step, the grid restarts where it stands: the step after
    the change ends one new step after the time before it (t = t_base + i dt with
    t_base moved to the change), and the clock runs on from there.  At 20 and 30 m/s the
    patch transit sets the step, so it changes with the speed.  First in this file: with
    a broken clock the loops of the tests below never reach their end."""
    p = TowedWheelParams(v=20.0)
    s = make_solver(p, SolverOptions(scheme=scheme, n=41), psidot0=-2.0)
    for _ in range(5):
        s.step(20.0)
    t5, dt0 = s.t, s.dt
    assert t5 == pytest.approx(5 * dt0, rel=1e-15)
    s.step(30.0)
    assert s.dt != dt0 and s.t == t5 + s.dt, (t5, dt0, s.t, s.dt)
    s.step(30.0)
    assert s.t == t5 + 2 * s.dt


@pytest.mark.parametrize("scheme,cfl", [("fast", 1.0), ("fast", 2.0), ("reference", None)])
def test_courant_number_of_a_ramp_never_above_the_setting(scheme, cfl):
    # accuracy 0.3: the accuracy terms of the rule slack (T_n/100, 0.6 2a/v), so that
    # the transport's Courant term binds and follows the speed (what is tested here)
    opts = SolverOptions(n=40, scheme=scheme, accuracy=0.3,
                         **({} if cfl is None else {"cfl": cfl}))
    s = make_solver(M, opts, v=_ramp, psidot0=-1.0)
    h = s.mesh.h
    # V <= 1 on the ramp at M: the transport's Courant number is cfl itself (g(V) = 1)
    limit = cfl if cfl is not None else 1.0 / s.courant_divisor
    courant, capped, dts = [], [], []
    t_end = 2.2 if scheme == "fast" else 0.25     # the reference scheme: 20x more steps
    while s.t < t_end:
        v = s.v_fun(s.t)
        s.step()
        courant.append(v * s.dt / h)
        dts.append(s.dt)
        # the rule (tests/_steprule.py, an independent implementation for the fast
        # scheme); the reference scheme: min(h/(20 v), dt_max) at these speeds
        capped.append(v * rule_dt(M, opts, v) / h if scheme == "fast"
                      else min(limit, v * opts.dt_max / h))
        # time is t_base + i dt with the grid restarted at each change (exact)
        assert s.t == s.t_base + s.i * s.dt
    courant = np.array(courant)
    # 1e-12: the rounding of cfl h / v times v / h
    assert courant.max() <= limit * (1 + 1e-12)
    # the step follows: at every speed of the ramp the Courant number is the rule's,
    # the setting itself or v dt_max / h where dt_max caps the step (1e-12 as above)
    assert np.all(np.abs(courant / np.array(capped) - 1.0) < 1e-12)
    # and the ramp did change the step: many distinct steps, many at the setting itself
    # (with cfl = 2 the caster's T_n/120 caps the step below 0.97 m/s: 63 steps at it)
    assert np.sum(courant > limit * (1 - 1e-12)) > 50 and len(set(dts)) > 10
    assert np.all(np.isfinite(s.y))


def test_constant_speed_is_bitwise_the_fixed_step_run():
    """At constant speed nothing changes: the default step equals dt set by hand."""
    a = make_solver(M, SolverOptions(n=40), psidot0=-2.0)
    b = make_solver(M, SolverOptions(n=40, dt=a.dt), psidot0=-2.0)
    a.run(300)
    for _ in range(300):
        b.step()
    assert np.array_equal(a.y, b.y) and np.array_equal(a.out, b.out) and a.t == b.t


def test_fixed_step_set_by_the_user_stays_fixed():
    s = make_solver(M, SolverOptions(n=40, dt=1e-4), v=_ramp, psidot0=-1.0)
    for _ in range(3000):
        s.step()
    assert s.dt == 1e-4 and s.i == 3000


def test_rollback_across_a_speed_change_is_bitwise():
    # accuracy 0.3: the Courant term binds (see above)
    s = make_solver(M, SolverOptions(n=40, accuracy=0.3), v=_ramp, psidot0=-2.0)
    while s.t < 0.15:
        s.step()
    st = json.loads(json.dumps(s.get_state()))
    dt0 = s.dt
    while s.t < 1.2:
        s.step()
    assert s.dt != dt0                              # the step changed after the roll-back point
    y1, t1, dt1 = s.y.copy(), s.t, s.dt
    s.set_state(st)
    while s.t < 1.2:
        s.step()
    assert np.array_equal(s.y, y1) and s.t == t1 and s.dt == dt1


def _driver_run(h, T=3.0):
    """The compiled driver with the speed stepped at every 0.5 s (a common point of all
    communication steps h used below)."""
    s = make_solver(M, SolverOptions(n=40), psidot0=-2.0)
    d = CoSimDriver(s)
    k, rows = 0, {}
    while k * h < T - 1e-12:
        t = k * h
        v = 0.5 + 0.5 * (int(round(t, 9) // 0.5) % 3)     # 0.5, 1.0, 1.5 m/s
        d.do_step(t, h, v)
        k += 1
        rows[round(k * h, 9)] = (d.value("psi"), d.value("W_slip"))
    return s, rows


def test_driver_result_independent_of_communication_step_with_speed_steps():
    runs = {h: _driver_run(h) for h in (0.5, 0.1, 0.01)}
    s5, r5 = runs[0.5]
    for h in (0.1, 0.01):
        s, r = runs[h]
        assert np.array_equal(s.y, s5.y)               # the same grid trajectory, bitwise
        for t, val in r5.items():
            # outputs at the common points: the same bracketing grid points; 1e-15 rad,
            # 1e-14 J: the interpolation weight (t - t0)/(t1 - t0) from t summed by the
            # master in different ways
            assert abs(r[t][0] - val[0]) < 1e-15 and abs(r[t][1] - val[1]) < 1e-14


def _rig_run(vfun, t_hold, T, opts, window=10.0):
    """Steps with v(t) until t_hold, then v(t_hold) held (batch) until T; the last
    window's mean slip power and amplitude, the largest Courant number."""
    s = make_solver(load_params_rig(), opts, v=vfun, psidot0=0.05)
    h, cmax = s.mesh.h, 0.0
    while s.t < t_hold:
        v = s.v_fun(s.t)
        s.step()
        cmax = max(cmax, v * s.dt / h)
    v = vfun(s.t)
    s.step()                                   # the held speed's own step from here
    cmax = max(cmax, v * s.dt / h)
    nrest, nw = int(round((T - s.t) / s.dt)), int(round(window / s.dt))
    rec = s.run(nrest)[-nw:]
    return rec[:, 11].mean(), 0.5 * (rec[:, 0].max() - rec[:, 0].min()), cmax


def load_params_rig():
    from pathlib import Path
    return load_params(Path(__file__).resolve().parents[1] / "scenarios" / "params"
                       / "table2_rig.toml")


def test_sweep_reaches_the_slip_power_of_a_run_started_at_that_speed():
    """Rig, n = 100: 0.1 m/s, a ramp to 0.6 m/s (inside the island: one attracting
    orbit), held to 60 s, against a run at 0.6 m/s from the start.  Measured (docs/
    bifurcation.md): slip power 0.11773 vs 0.11751 W (+0.19 %), amplitude 0.0091432 vs
    0.0091450 rad with the paper's sliding rule; with the former step kept from 0.1 m/s
    (Courant 6) 5.5 % off under the kinetic rule (29 % under the paper's)."""
    ramp = lambda t: 0.1 if t < 1.0 else min(0.6, 0.1 + 0.5 * (t - 1.0))
    P_r, A_r, c_r = _rig_run(ramp, 2.0, 60.0, SolverOptions(n=100))
    P_c, A_c, c_c = _rig_run(lambda t: 0.6, 0.0, 60.0, SolverOptions(n=100))
    # 1e-12: rounding of cfl h / v; the setting is cfl = 1
    assert c_r <= 1.0 + 1e-12 and c_c <= 1.0 + 1e-12
    # 1 %: the window mean of the slip power still moves by 0.3 % between 60, 100 and
    # 150 s of settling (measured, both runs); the fixed step is 29 % low
    assert abs(P_r / P_c - 1.0) < 0.01
    # 0.1 %: the amplitude has settled to 2e-4 relative at 60 s (measured)
    assert abs(A_r / A_c - 1.0) < 1e-3
    # the former behaviour (dt kept from 0.1 m/s) fails the 1 % band: the test can fail
    # (measured 5.5 % with the kinetic sliding rule, which converges in dt; 29 % with the
    # paper's rule)
    dt01 = 2 * load_params_rig().a / 99 / 0.1
    P_f, _, c_f = _rig_run(ramp, 2.0, 60.0, SolverOptions(n=100, dt=dt01))
    assert c_f > 5.9 and abs(P_f / P_c - 1.0) > 0.03


def test_state_saved_without_the_step_rule_is_a_clear_error():
    from towedwheel.params import ParameterError
    s = make_solver(M, SolverOptions(n=40))
    st = s.get_state()
    del st["v_dt"]
    with pytest.raises(ParameterError, match="v_dt"):
        s.set_state(st)


@pytest.mark.parametrize("scheme", ["fast", "reference"])
def test_the_step_follows_the_hitch_speed_in_any_direction(scheme):
    """The speed that chooses the step is |V| = hypot(v, w), the hitch's speed whatever
    its direction: a hitch at 20 m/s along X, at 36.9 degrees (12, 16) and along -Y gets
    the same step at the start and after a step, each scheme its own rule's (the
    reference scheme's rule is its explicit sub-steps'; at 20 m/s the patch transit sets
    both, so a wrong speed shows)."""
    p = TowedWheelParams(v=20.0)
    dts = []
    for v, w in ((20.0, 0.0), (12.0, 16.0), (0.0, -20.0)):
        s = make_solver(p, SolverOptions(scheme=scheme), v=v, w=w)
        start = s.dt
        s.step(v, w)
        dts.append((start, s.dt))
    assert dts[0][0] == dts[0][1]
    assert dts[1] == dts[0] and dts[2] == dts[0], dts
    if scheme == "fast":
        assert dts[0][0] == pytest.approx(rule_dt(p, SolverOptions(), 20.0, s.n), rel=1e-12)


@pytest.mark.parametrize("scheme", ["fast", "reference"])
def test_the_state_records_the_speed_its_step_was_chosen_for(scheme):
    """get_state()['v_dt'] is the hitch speed the current step was chosen for (not the
    step): after a change to 30 m/s it is 30, and a restored state carries it on (the
    next step at that speed keeps the step and the clock: t = t_base + i dt)."""
    p = TowedWheelParams(v=20.0)
    s = make_solver(p, SolverOptions(scheme=scheme, n=41), psidot0=-2.0)
    s.step(20.0)
    assert s.get_state()["v_dt"] == 20.0
    s.step(30.0)
    st = s.get_state()
    assert st["v_dt"] == 30.0 and st["dt"] == s.dt
    r = make_solver(p, SolverOptions(scheme=scheme, n=41), psidot0=-2.0)
    r.set_state(st)
    assert r.v_dt == 30.0 and r.dt == s.dt and r.t == s.t
    s.step(30.0)
    r.step(30.0)
    assert r.t == s.t and np.array_equal(r.y, s.y)


def test_a_speed_rise_beyond_the_work_bound_is_discarded_and_the_run_goes_on():
    """The C driver with the step following the speed (cfl = 1e-3, so that a speed
    within the inputs' range needs a rule step below 1/MAX_STEPS_PER_S = 1e-6 s): a doStep
    whose hitch speed would need more steps per simulated second than the bound is
    rejected, TW_DISCARD (1, twcore.h: fmi2Discard, the input's fault, the instance
    stays usable; not TW_ERROR, 2),
    with the reason; nothing is stepped, so the same doStep at the old speed, from the
    same time, is then accepted (0).  Statuses exact."""
    from towedwheel._native import binding
    cfl, dt_max = 1e-3, 5e-3
    c = binding.Core(M, 41, 1)
    c.start(0.0, 0.0, -2.0, None, M.v, 0.0, 0.0, 0.0, c.default_dt(M.v, cfl, dt_max))
    c.set_step_rule(cfl, dt_max)
    c.driver_reset(0.0)
    fast = 40.0
    assert c.default_dt(M.v, cfl, dt_max) > 1e-6 > c.default_dt(fast, cfl, dt_max)
    assert c.driver_do_step(0.0, 1e-4, M.v, 0.0, 0.0, 0.0) == 0
    assert c.driver_do_step(1e-4, 1e-4, fast, 0.0, 0.0, 0.0) == 1, c.message()
    assert "rejected" in c.message() and "bound" in c.message(), c.message()
    assert c.driver_do_step(1e-4, 1e-4, M.v, 0.0, 0.0, 0.0) == 0, c.message()
