"""The nonlinear planar towing vehicle (issue 13, item 3): closed forms, symmetry,
standstill, and the consistency of its hitch outputs."""

import math

import numpy as np
import pytest
from towedwheel.params import ParameterError
from towedwheel.vehicle.params import PlanarCarParams
from towedwheel.vehicle.planar import PlanarCar, magic_formula


def run(c, t_end, h=1e-3, **inputs):
    car = PlanarCar(c)
    rows = []
    for _ in range(int(round(t_end / h))):
        car.step(h, **inputs)
        rows.append(dict(car.out))
    return car, {k: np.array([r[k] for r in rows]) for k in rows[0]}


def test_magic_formula_slope_and_peak():
    F = magic_formula(np.array([1e-7, 10.0]), 80e3, 0.9, 5000.0, 1.3, 0.0)
    assert F[0] / 1e-7 == pytest.approx(80e3, rel=1e-9)          # B C D = C_alpha
    a = np.linspace(0, 1.5, 30001)
    assert magic_formula(a, 80e3, 0.9, 5000.0, 1.3, 0.0).max() == pytest.approx(4500.0,
                                                                                 rel=1e-6)


def test_drive_from_rest_and_braking_stop():
    """From rest with a = 0.5 m/s^2: U = a t and X = a t^2/2 (RK4 exact for them);
    from 2 m/s braking at 1 m/s^2: stops after 2 m (U0^2/(2 a), to the 1 ms sub-step)
    and stays at rest, never reversing."""
    car, r = run(PlanarCarParams(U0=0.0, manoeuvre=2, delta0=0.0, a_cmd0=0.5), 4.0)
    t = np.arange(1, 4001) * 1e-3
    assert np.max(np.abs(r["U"] - 0.5 * t)) < 1e-12
    assert np.max(np.abs(r["X"] - 0.25 * t ** 2)) < 1e-12
    car, r = run(PlanarCarParams(U0=2.0, manoeuvre=2, delta0=0.0, a_cmd0=-1.0), 4.0)
    assert r["U"].min() == 0.0 and np.all(r["U"][2100:] == 0.0)
    assert abs(r["X"][-1] - 2.0) < 2e-3
    assert np.all(np.diff(r["X"]) >= -1e-12)               # it never rolls back


def test_steady_cornering_matches_the_linear_single_track_model():
    """Constant steering 0.05 rad at 5 m/s: the yaw rate follows the linear model's
    r = U delta/(L + K U^2), K = (m/L)(b/C_f - a/C_r), at the current (slowly falling)
    speed to 0.2 % (the Magic Formula's curvature at 0.3 deg of slip)."""
    c = PlanarCarParams(manoeuvre=2, delta0=0.05, U0=5.0)
    car, r = run(c, 20.0)
    L = c.a_f + c.b_r
    K = c.m_car / L * (c.b_r / c.C_f - c.a_f / c.C_r)
    U = r["U"][-1]
    assert r["r"][-1] == pytest.approx(U * c.delta0 / (L + K * U * U), rel=2e-3)


def test_any_heading_frame_invariance():
    """A turn started with the heading and position rotated by 2.3 rad: the same motion,
    rotated (positions, heading, hitch velocity and acceleration) to 1e-9."""
    th = 2.3
    base = PlanarCarParams(manoeuvre=1, U0=0.6, turn_start=0.3, brake_start=8.0)
    _, a = run(base, 10.0)
    _, b = run(base.replace(psi_c0=th, X0=0.0, Y0=0.0), 10.0)
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    for kx, ky in (("X", "Y"), ("v_hitch_x", "v_hitch_y"), ("a_hitch_x", "a_hitch_y")):
        rot = R @ np.vstack([a[kx], a[ky]])
        assert np.max(np.abs(rot[0] - b[kx])) < 1e-9 and np.max(np.abs(rot[1] - b[ky])) < 1e-9
    assert np.max(np.abs(b["psi_c"] - a["psi_c"] - th)) < 1e-12
    for k in ("U", "V", "r"):
        assert np.max(np.abs(a[k] - b[k])) < 1e-12


def test_turn_manoeuvre_turns_by_the_angle_then_stops():
    """A 90 deg turn at 0.6 m/s with 0.5 rad of steering (yaw rate U delta/L = 0.115
    rad/s: 14 s), then braking at 0.2 m/s^2 from 22 s: the heading ends within 2 % of
    90 deg (the yaw overshoot once the steering is taken back), the car at rest."""
    c = PlanarCarParams(manoeuvre=1, U0=0.6, delta0=0.5, turn_start=0.3,
                        turn_angle=math.pi / 2, brake_start=22.0, brake_decel=0.2)
    car, r = run(c, 26.0)
    assert abs(car.out["psi_c"] / (math.pi / 2) - 1) < 0.02   # straightened after the turn
    assert car.out["U"] == 0.0 and r["U"].min() == 0.0     # stopped, no reverse


def test_hitch_velocity_and_acceleration_are_consistent():
    """The hitch outputs form a consistent pair: their time integral is the hitch path
    (positions from X, Y, psi_c and d) and the velocity's derivative is the acceleration,
    to the 2nd-order finite-difference error (measured 1.7e-6 m/s and 1e-5 m/s^2 at
    1 ms)."""
    c = PlanarCarParams(manoeuvre=1, U0=0.6, turn_start=0.2, brake_start=6.0)
    _, r = run(c, 8.0)
    d = c.b_r + c.d_hitch
    Px = r["X"] - d * np.cos(r["psi_c"])
    Py = r["Y"] - d * np.sin(r["psi_c"])
    h = 1e-3
    assert np.max(np.abs((Px[2:] - Px[:-2]) / (2 * h) - r["v_hitch_x"][1:-1])) < 5e-6
    assert np.max(np.abs((Py[2:] - Py[:-2]) / (2 * h) - r["v_hitch_y"][1:-1])) < 5e-6
    smooth = slice(1, -1)
    ax = (r["v_hitch_x"][2:] - r["v_hitch_x"][:-2]) / (2 * h)
    ay = (r["v_hitch_y"][2:] - r["v_hitch_y"][:-2]) / (2 * h)
    # away from the instants where the manoeuvre switches its steering (jumps in a)
    ok = (np.abs(np.diff(r["delta_applied"]))[1:] == 0) & (
        np.abs(np.diff(r["delta_applied"]))[:-1] == 0) & (
        np.abs(np.diff(r["a_cmd_applied"]))[1:] == 0) & (
        np.abs(np.diff(r["a_cmd_applied"]))[:-1] == 0)
    assert np.max(np.abs(ax - r["a_hitch_x"][smooth])[ok]) < 1e-4
    assert np.max(np.abs(ay - r["a_hitch_y"][smooth])[ok]) < 1e-4


def test_bad_input_and_parameters():
    car = PlanarCar(PlanarCarParams())
    with pytest.raises(ParameterError, match="'delta'"):
        car.step(1e-3, delta=float("nan"))
    with pytest.raises(ParameterError, match="'mu'"):
        PlanarCarParams(mu=0.0)


@pytest.mark.fmu
def test_towing_vehicle_fmu_equals_the_model(tmp_path):
    """TowingVehicle.fmu (pythonfmu, built by build_fmu.py --vehicle): fmpy validates it,
    and its turn manoeuvre through fmpy equals the native model to round-off."""
    import sys
    from pathlib import Path

    import fmpy
    from fmpy.validation import validate_fmu
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import towedwheel.fmu_build as builder
    fmu = builder.build(tmp_path, "TowingVehicle")
    assert validate_fmu(str(fmu)) == []
    start = {"manoeuvre": 1.0, "U0": 0.6, "delta0": 0.5, "turn_start": 0.3,
             "brake_start": 3.0}
    r = fmpy.simulate_fmu(str(fmu), stop_time=4.0, output_interval=1e-3,
                          start_values=start, output=["psi_c", "v_hitch_x", "a_hitch_y"])
    car, ref = run(PlanarCarParams(manoeuvre=1, U0=0.6, delta0=0.5, turn_start=0.3,
                                   brake_start=3.0), 4.0)
    # fmpy's communication steps are differences of its time points (round-off apart
    # from 1 ms), so the RK4 steps differ in the last bits: 8e-16 rad measured
    for k in ("psi_c", "v_hitch_x", "a_hitch_y"):
        assert np.max(np.abs(r[k][1:] - ref[k])) < 1e-12, k


def _stop_after_turn(c_vlow):
    """Turn by 0.5 rad at 0.3 m/s, brake at 1 m/s^2 from 10 s: times, hitch speed, U."""
    c = PlanarCarParams(manoeuvre=1, U0=0.3, delta0=0.6, turn_start=0.3, turn_angle=0.5,
                        brake_start=10.0, brake_decel=1.0, h_max=1e-2, c_vlow=c_vlow)
    car = PlanarCar(c)
    rows = []
    for _ in range(1500):
        car.step(0.01)
        rows.append((car.t, math.hypot(car.out["v_hitch_x"], car.out["v_hitch_y"]),
                     car.out["U"]))
    return np.array(rows).T


def test_low_speed_damping_stops_the_standstill_sway():
    """At U = 0 the relaxed axles are undamped springs C_alpha/sigma; the low-speed damping
    (planar.py header) makes the sway after a stop decay, and is off above v_low."""
    t, sp0, U0 = _stop_after_turn(0.0)
    t, sp, U = _stop_after_turn(PlanarCarParams().c_vlow)
    fast = U0 >= PlanarCarParams().v_low
    i_slow = int(np.argmax(~fast))
    # above v_low the two runs are the same model: identical to the last bit
    assert np.array_equal(sp[:i_slow], sp0[:i_slow])
    ts = t[np.argmax((U == 0.0) & (t > 10.0))]
    late = t > ts + 1.0
    print("stop at", ts, "s; max hitch speed 1 s after it: undamped", sp0[late].max(),
          "damped", sp[late].max())
    # undamped: the sway keeps its amplitude (measured 3.9e-2 m/s to the end, 4 s on)
    assert sp0[t > ts + 3.0].max() > 1e-2
    # damped: below 1 um/s one second after the stop (measured 1.9e-8 m/s; the slowest
    # mode of the near-critically damped axles decays at ~20/s, so 1 s is > e^-15 of the
    # 3.5e-3 m/s at the stop)
    assert sp[late].max() < 1e-6
    with pytest.raises(ParameterError, match="c_vlow"):
        PlanarCar(PlanarCarParams(c_vlow=1e6, h_max=1e-2))   # RK4 cannot resolve it
    with pytest.raises(ParameterError, match="c_vlow"):
        PlanarCarParams(c_vlow=-1.0)


def test_a_manoeuvre_is_one_of_the_numbered_ones():
    """Both towing vehicles' manoeuvre selects a numbered manoeuvre (0, 1, 2 and, for the
    planar vehicle, 3): a value between two (1.5) names none and is refused with a message
    naming the parameter; a whole number given as a float (2.0) is the manoeuvre 2, held
    as an int."""
    from towedwheel.vehicle.params import CarParams
    for cls in (CarParams, PlanarCarParams):
        with pytest.raises(ParameterError, match="'manoeuvre' = 1.5 .* integer"):
            cls(manoeuvre=1.5)
        c = cls(manoeuvre=2.0)
        assert c.manoeuvre == 2 and isinstance(c.manoeuvre, int)
