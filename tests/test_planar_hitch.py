"""The towed wheel under any planar hitch motion (issue 13, items 1 and 2).

Inputs: the hitch velocity (v, w) and acceleration (vdot, wdot) in the ground frame (the
FMU's v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y); outputs psi (ground frame) and psi_rel
(relative to the hitch velocity, docs/planar_hitch.md).  Checked here:

- frame invariance: towing along any direction theta with psi0 rotated by theta gives the
  psi_rel(t) of towing along X, with and without sliding, to 1e-9 rad;
- the inertia moment of the longitudinal acceleration in closed form:
  d psiddot / d a_x = -m l_c sin(psi) / J_A and d F_hitch_x / d a_x = m (1 + l_c sin psi
  d psiddot / d a_x), at any state (the moment is linear in the acceleration);
- a speed ramp from rest and a braking stop to standstill: the energy balance closes
  with the a_x term (and does not without it), the step follows |V| (dt_max at rest),
  and psi_rel stays defined at standstill;
- towing backwards (v_hitch_x < 0) is accepted: the caster trails the reversed motion.
"""

import math

import numpy as np
import pytest
from _steprule import rule_dt
from towedwheel.cosim import ALL_NAMES, CoSimDriver, wrap_pi
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import ParameterError, TowedWheelParams

M = TowedWheelParams()          # Table 1, point M
IPSI, IREL = ALL_NAMES.index("psi"), ALL_NAMES.index("psi_rel")


def _run_rotated(theta, sliding, t_end=3.0, h=0.01, psi0_rel=0.05):
    """psi_rel(t) towing along direction theta at M's speed, with a speed modulation and
    a lateral (relative to the towing direction) sinusoidal hitch motion, all rotated."""
    c, s = math.cos(theta), math.sin(theta)
    U = M.v

    def body(t):
        # velocity and acceleration in the towing frame: longitudinal and lateral
        vl = U * (1.0 + 0.2 * math.sin(2.0 * t))
        al = U * 0.4 * math.cos(2.0 * t)
        vt = 0.02 * math.sin(5.0 * t)
        at = 0.1 * math.cos(5.0 * t)
        return vl, vt, al, at

    vl, vt, al, at = body(0.0)
    # psi0 in its range [-pi, pi] (the FMUs' and the library's): theta + psi0_rel wrapped
    solver = make_solver(M, SolverOptions(sliding=sliding, n=60),
                         psi0=math.remainder(theta + psi0_rel, 2.0 * math.pi),
                         psidot0=-2.0 if sliding else -0.5, v=c * vl - s * vt,
                         w=s * vl + c * vt, vdot=c * al - s * at, wdot=s * al + c * at)
    d = CoSimDriver(solver)
    out = [d.value("psi_rel")]
    for k in range(int(round(t_end / h))):
        vl, vt, al, at = body(k * h)
        d.do_step(k * h, h, c * vl - s * vt, s * vl + c * vt, s * al + c * at,
                  c * al - s * at)
        out.append(d.value("psi_rel"))
    return np.array(out), solver


@pytest.mark.parametrize("sliding", [False, True])
def test_frame_invariance_of_psi_rel(sliding):
    ref, s0 = _run_rotated(0.0, sliding)
    if sliding:
        assert s0.energy()["W_slip"] > 1e-3          # the run really slides (measured 0.5 J)
    for theta in (0.7, 2.0, -2.5, math.pi):
        got, _ = _run_rotated(theta, sliding)
        # issue 13: 1e-9 rad; measured < 1e-12 (rounding of sin/cos of rotated angles)
        assert np.max(np.abs(got - ref)) < 1e-9, theta


@pytest.mark.parametrize("scheme", ["fast", "reference"])
def test_inertia_moment_of_the_longitudinal_acceleration_in_closed_form(scheme):
    """At the initial state and after one step (the step's own moment evaluation)."""
    p = M
    rng = np.random.default_rng(3)
    for psi0 in (0.3, -1.2, 2.5):
        q0 = 1e-4 * rng.standard_normal(40)
        base = dict(psi0=psi0, psidot0=0.7, q0=q0, v=0.2, w=-0.1, wdot=0.3)
        opts = SolverOptions(n=40, scheme=scheme, sliding=False)
        s0 = make_solver(p, opts, vdot=0.0, **base).outputs()
        ax = 2.0
        s1 = make_solver(p, opts, vdot=ax, **base).outputs()
        d_acc = (s1["psiddot"] - s0["psiddot"]) / ax
        want = -p.m * p.l_c * math.sin(psi0) / p.J_A
        # linear in a_x: equal up to the rounding of the other terms (|psiddot| ~ 1e3)
        assert d_acc == pytest.approx(want, rel=1e-9, abs=1e-9)
        dF = (s1["F_hitch_x"] - s0["F_hitch_x"]) / ax
        assert dF == pytest.approx(p.m * (1.0 + p.l_c * math.sin(psi0) * want), rel=1e-9)
        # the lateral hitch force sees a_x only through psiddot
        dFy = (s1["F_hitch_y"] - s0["F_hitch_y"]) / ax
        assert dFy == pytest.approx(-p.m * p.l_c * math.cos(psi0) * want, rel=1e-9)
    # one step with a_x against one without: psidot differs by dt * d psiddot to first
    # order (the transport does not see a_x; the second order, the moment of the changed
    # psidot, is the rest): measured relative deviation 1.6e-3 (fast scheme)
    a0 = make_solver(p, SolverOptions(n=40, scheme=scheme, sliding=False), psi0=0.4,
                     v=0.2, vdot=0.0)
    a1 = make_solver(p, SolverOptions(n=40, scheme=scheme, sliding=False), psi0=0.4,
                     v=0.2, vdot=ax)
    a0.step()
    a1.step()
    want = -p.m * p.l_c * math.sin(0.4) / p.J_A * ax * a0.dt
    assert (a1.psidot - a0.psidot) == pytest.approx(want, rel=5e-3)


def _ramp_stop(t, T1=2.0, T2=3.0, T3=5.0, U=0.3):
    """Speed along a direction: 0 -> U over [0, T1] (cosine ramp, smooth), held, then a
    braking stop U -> 0 over [T2, T3], rest after.  Returns (speed, acceleration)."""
    if t < T1:
        return 0.5 * U * (1 - math.cos(math.pi * t / T1)), \
            0.5 * U * math.pi / T1 * math.sin(math.pi * t / T1)
    if t < T2:
        return U, 0.0
    if t < T3:
        x = (t - T2) / (T3 - T2)
        return 0.5 * U * (1 + math.cos(math.pi * x)), \
            -0.5 * U * math.pi / (T3 - T2) * math.sin(math.pi * x)
    return 0.0, 0.0


def test_speed_ramp_and_braking_stop_energy_and_standstill():
    """A heavy caster (m l_c = 6 kg m) towed along theta = 0.4 rad with psi0 off the towing
    direction, so that the acceleration has a lever arm: from rest, a ramp, a braking
    stop, rest.  The balance E - E0 = W_tow - W_visc - W_slip - W_edge - W_string closes
    only if P_tow carries the work of the a_x part of the inertia moment (W_ax here)."""
    p = M.replace(m=40.0, l_c=0.15)
    theta, h, t_end = 0.4, 1e-3, 6.0
    c, s = math.cos(theta), math.sin(theta)
    solver = make_solver(p, SolverOptions(n=60, sliding=False), psi0=theta + 0.3,
                         psidot0=0.0, v=0.0, w=0.0)
    d = CoSimDriver(solver)
    dt_rest = rule_dt(p, solver.options, 0.0)         # the rule at rest: T_n/120 here
    assert solver.dt == pytest.approx(dt_rest, rel=1e-12)
    assert d.value("psi_rel") == pytest.approx(theta + 0.3)   # before motion: ground X
    W_ax = 0.0
    for k in range(int(round(t_end / h))):
        t = k * h
        U, A = _ramp_stop(t)
        psi_before, om_before = solver.psi, solver.psidot
        d.do_step(t, h, c * U, s * U, s * A, c * A)
        # work of the a_x part of the inertia moment, -m l_c a_x sin(psi) psidot
        W_ax += -p.m * p.l_c * c * A * math.sin(0.5 * (psi_before + solver.psi)) \
            * 0.5 * (om_before + solver.psidot) * h
        if U > 0.0:
            # the step follows |V| (the rule, tests/_steprule.py; 1e-12: rounding of the
            # independent implementation)
            assert solver.dt == pytest.approx(rule_dt(p, solver.options, U), rel=1e-12) \
                or solver.v_dt != U
    assert solver.dt == pytest.approx(dt_rest, rel=1e-12)     # at rest again
    assert all(math.isfinite(d.value(n)) for n in ALL_NAMES)
    # at standstill psi_rel is relative to the last direction of motion (theta)
    assert d.value("psi_rel") == pytest.approx(wrap_pi(d.value("psi") - theta), abs=1e-15)
    e = solver.energy()
    scale = abs(e["W_tow"]) + e["W_visc"] + abs(e["W_edge"])
    # measured: residual 2.7e-5 of the works (1.5e-5 J), W_ax = 0.48 of them
    assert abs(e["residual"]) < 1e-3 * scale
    assert abs(W_ax) > 0.1 * scale                    # the a_x term is not negligible


def test_towing_backwards_is_accepted_and_the_caster_turns_round():
    """v_hitch = (-U, 0) at M with sliding: the caster, started 0.3 rad off trailing the
    +X direction, turns round to trail the reversed motion (psi_rel from -2.84 rad to the
    micro-shimmy of Fig. 5 around 0)."""
    p = M
    solver = make_solver(p, SolverOptions(n=40), psi0=0.3, psidot0=0.0, v=-p.v, w=0.0)
    d = CoSimDriver(solver)
    assert d.value("psi_rel") == pytest.approx(0.3 - math.pi, abs=1e-15)
    late = []
    for k in range(4000):
        d.do_step(k * 5e-3, 5e-3, -p.v, 0.0)
        if k >= 3000:
            late.append(d.value("psi_rel"))
    print("max |psi_rel| over the last 5 s:", max(map(abs, late)))
    assert max(map(abs, late)) < 0.2


def test_inputs_name_their_range():
    with pytest.raises(ParameterError, match="'vdot'.*a_hitch_x"):
        make_solver(M, SolverOptions(n=40), vdot=math.nan)
    with pytest.raises(ParameterError, match="'v'.*v_hitch_x.*-150, 150"):
        make_solver(M, SolverOptions(n=40), v=-2000.0)


def _lane(t, Y=0.3, T0=0.5, T=2.0):
    """Quintic lane change of the hitch by Y over T from T0: (y, dy/dt, d2y/dt2)."""
    s = min(max((t - T0) / T, 0.0), 1.0)
    return (Y * s ** 3 * (10 - 15 * s + 6 * s * s),
            Y * 30 * s * s * (1 - s) ** 2 / T,
            Y * 60 * s * (1 - s) * (1 - 2 * s) / T ** 2)


def _lane_run(mode, h, U=0.3, t_end=3.5):
    """'given': velocity and acceleration; 'none': velocity only; 'diff': velocity only,
    the driver differentiates it.  Returns psi(t), F_hitch_y(t) at t = k h."""
    p = M
    s = make_solver(p, SolverOptions(n=60, sliding=False), psidot0=0.0, v=U)
    d = CoSimDriver(s, differentiate_velocity=(mode == "diff"))
    psi, fy = [], []
    for k in range(int(round(t_end / h))):
        _, w, wdot = _lane(k * h)
        d.do_step(k * h, h, U, w, wdot if mode == "given" else 0.0)
        psi.append(d.value("psi"))
        fy.append(d.value("F_hitch_y"))
    return np.array(psi), np.array(fy)


def test_velocity_without_acceleration_and_the_differentiating_option():
    """A 0.3 m lane change at 0.3 m/s (Table 1): a velocity sent without its acceleration
    drops the inertia moment; differentiate_velocity recovers it to O(h)."""
    err = {}
    for h in (0.01, 0.005):
        psi0, fy0 = _lane_run("given", h)
        for mode in ("none", "diff"):
            psi, fy = _lane_run(mode, h)
            err[mode, h] = (np.max(np.abs(psi - psi0)), np.max(np.abs(fy - fy0)))
    print({k: tuple(f"{x:.3g}" for x in v) for k, v in err.items()})
    # measured (psi rad, F_hitch_y N): velocity only 1.03e-3, 2.99 (both h); differentiated
    # 2.6e-5, 0.107 (h = 10 ms) and 1.3e-5, 0.054 (5 ms)
    assert err["none", 0.01][1] > 1.0 and err["none", 0.01][0] > 1e-4
    # differentiated: much closer, and first order in h (one-step lag): ratio 0.5
    assert err["diff", 0.01][1] < 0.1 * err["none", 0.01][1]
    assert err["diff", 0.01][0] < 0.1 * err["none", 0.01][0]
    assert 0.3 < err["diff", 0.005][1] / err["diff", 0.01][1] < 0.7


def test_differentiating_driver_rolls_back_bitwise():
    s = make_solver(M, SolverOptions(n=40, sliding=False), psidot0=0.0)
    d = CoSimDriver(s, differentiate_velocity=True)
    for k in range(50):
        d.do_step(k * 0.01, 0.01, M.v, _lane(k * 0.01, T0=0.1, T=0.5)[1])
    st = d.get_state()
    run = lambda: [(d.do_step(k * 0.01, 0.01, M.v, _lane(k * 0.01, T0=0.1, T=0.5)[1]),
                    d.value("F_hitch_y"))[1] for k in range(50, 80)]
    first = run()
    d.set_state(st)
    assert run() == first


def test_the_drivers_differentiate_the_velocities_alike():
    """differentiate_velocity in the reference scheme's Python driver is the C driver's
    (twcore.c tw_driver_do_step): the given accelerations ignored, the difference
    quotients (V_k - V_{k-1}) / (t_k - t_{k-1}) of x and y in their own slots, 0 at the
    first step; the two drivers' differentiation states equal after the same doSteps."""
    M = TowedWheelParams()
    seq = [(0.30, 0.00), (0.32, 0.01), (0.35, 0.03)]
    h, states = 0.01, {}
    for scheme in ("fast", "reference"):
        s = make_solver(M, SolverOptions(scheme=scheme, n=21), v=0.30, psidot0=0.0)
        d = CoSimDriver(s, 0.0, differentiate_velocity=True)
        got = []
        for k, (v, w) in enumerate(seq):
            d.do_step(k * h, h, v, w, 123.0, -456.0)       # accelerations ignored
            got.append(list(d.diff_state))
        states[scheme] = got
    assert states["fast"] == states["reference"], states
    last = states["fast"][-1]
    assert last[1:4] == [0.35, 0.03, 2 * h]                 # the sample: v, w, its time
    assert last[4] == pytest.approx((0.35 - 0.32) / h, rel=1e-12)     # x: a_hitch_x
    assert last[5] == pytest.approx((0.03 - 0.01) / h, rel=1e-12)     # y: a_hitch_y
    assert states["fast"][0][4:] == [0.0, 0.0]                        # none at the first


def test_wrap_pi_maps_minus_pi_to_pi():
    """cosim.wrap_pi wraps to (-pi, pi], as twcore.c's wrap_pi (psi_rel of both FMUs): the
    range's one open end is -pi, so -pi (the double nearest) becomes +pi, and +pi stays;
    the doubles beside them stay (they are inside); other angles move by whole turns
    (hand: 3pi/2 -> -pi/2, -3pi/2 -> pi/2, to 1 ulp of 2pi).  Exact where exact."""
    assert wrap_pi(-math.pi) == math.pi
    assert wrap_pi(math.pi) == math.pi
    inside = math.nextafter(-math.pi, 0.0)
    assert wrap_pi(inside) == inside
    assert wrap_pi(1.5 * math.pi) == pytest.approx(-0.5 * math.pi, abs=1e-15)
    assert wrap_pi(-1.5 * math.pi) == pytest.approx(0.5 * math.pi, abs=1e-15)
    assert wrap_pi(0.0) == 0.0
