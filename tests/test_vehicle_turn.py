"""The towed wheel behind the nonlinear planar towing vehicle: a 90 deg turn at a speed
inside the island, then a braking stop (issue 13, item 3's scenario; both masters).

TowingVehicle.fmu (the lead's planar single-track car, manoeuvre 1) sends the hitch
velocity and acceleration in the ground frame (a consistent pair) to TowedWheelNative.fmu
(Table 1, point M's parameters); the trailer's hitch force goes back.  Checked: the
project's fmpy master (Jacobi) and OSP
libcosim agree; the caster follows the car round the turn (psi ends near the car's
heading, psi_rel stays small while the car moves) and the run ends at standstill with
every output finite.
"""

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")
pytest.importorskip("libcosimpy")

from towedwheel.master import run_libcosim_isolated, run_master  # noqa: E402
from towedwheel.system import SystemStructure  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
U = 0.2978            # point M's speed: inside the micro-shimmy island of Table 1
REC = {"car": ["psi_c", "U", "v_hitch_x", "v_hitch_y"],
       "trailer": ["psi", "psi_rel", "F_hitch_x", "F_hitch_y", "W_slip"]}


@pytest.fixture(scope="module")
def system(built):
    car = built.fmu("TowingVehicle")
    trailer = built.fmu("TowedWheelNative")
    conns = [("car", n, "trailer", n) for n in ("v_hitch_x", "v_hitch_y", "a_hitch_x",
                                               "a_hitch_y")]
    conns += [("trailer", n, "car", n) for n in ("F_hitch_x", "F_hitch_y")]
    # 90 deg at 0.6 rad of steering: yaw rate U delta / (a_f + b_r) = 0.069 rad/s, 23 s;
    # braking at 0.2 m/s^2 from 26 s: at rest after 1.5 s
    init = {"car": {"manoeuvre": 1.0, "U0": U, "delta0": 0.6, "turn_start": 0.3,
                    "turn_angle": math.pi / 2, "brake_start": 26.0, "brake_decel": 0.2,
                    "h_max": 1e-2, "v_low": 1.0},      # as the scenario (its toml)
            "trailer": {"v_hitch_x": U, "psidot0": -0.01}}
    return SystemStructure(base_step=1e-2, start_time=0.0,
                           simulators={"car": car.resolve(), "trailer": trailer.resolve()},
                           initial=init, connections=conns)


def test_vehicle_turn_both_masters(system):
    t_end = 32.0
    a = run_master(system, t_end, record=REC)
    b = run_libcosim_isolated(system, t_end, record=REC)
    n = min(a["time"].size, b["time"].size)
    for k in ("trailer.psi", "trailer.psi_rel", "trailer.F_hitch_y", "car.psi_c"):
        d = np.max(np.abs(a[k][:n] - b[k][:n]))
        print(k, "masters differ by", d)
        # the same Jacobi scheme on the same FMUs: round-off (measured 3.3e-15 rad in psi,
        # 2.1e-13 rad in psi_rel, 6.4e-13 N)
        assert d < 1e-9, k
    psi_c, psi, rel = a["car.psi_c"], a["trailer.psi"], a["trailer.psi_rel"]
    print("car heading at the end", psi_c[-1], "caster", psi[-1], "W_slip",
          a["trailer.W_slip"][-1])
    assert abs(psi_c[-1] / (math.pi / 2) - 1) < 0.05           # the car turned 90 deg
    assert abs(psi[-1] - psi_c[-1]) < 0.2          # the caster followed (measured 0.123)
    t = a["time"]
    print("max |psi_rel| at turn-in (t < 5 s)", np.max(np.abs(rel[t < 5.0])))
    steady = (t > 5.0) & (t < 26.0)               # in the turn, before the braking
    print("max |psi_rel| in the turn", np.max(np.abs(rel[steady])))
    # trailing through the turn.  Not asserted, measured: at turn-in (the steering step
    # at 1 s) the hitch behind the rear axle swings out, its velocity turns by
    # at once and psi_rel jumps (to 0.25 rad with the scenario's v_low = 1 m/s; 0.45 rad
    # without the low-speed damping) before the caster follows;
    # after the stop (U = 0 from 27.62 s): _standstill_checks
    # measured 0.045 (micro-shimmy at M; 0.102 without the vehicle's low-speed damping,
    # whose lateral mode the micro-shimmy then drives)
    assert np.max(np.abs(rel[steady])) < 0.15
    assert a["car.U"][-1] == 0.0                               # at rest
    assert all(np.all(np.isfinite(a[k])) for k in a)
    _standstill_checks(a)


V_HOLD = 1e-2       # m/s: the hitch counts as standing (docs/vehicle_cosim.md)


def _psi_rel_with_hold(a, v_hold):
    from towedwheel.cosim import hitch_direction, wrap_pi
    d, out = 0.0, np.empty(a["time"].size)
    for k, (v, w, psi) in enumerate(zip(a["car.v_hitch_x"], a["car.v_hitch_y"],
                                        a["trailer.psi"])):
        d = hitch_direction(v, w, d, v_hold)
        out[k] = wrap_pi(psi - d)
    return out


def _standstill_checks(a):
    """After the braking stop (U = 0 from 27.62 s) the vehicle's low-speed damping (planar.py
    header) lets the sway decay: what is left is the caster's own standstill oscillation
    (about 2 Hz, damped by the caster's b), which moves the hitch on the damped axles.
    Without the damping the hitch swayed at up to 5e-2 m/s to the end (measured,
    c_vlow = 0, 35 s run)."""
    t = a["time"]
    speed = np.hypot(a["car.v_hitch_x"], a["car.v_hitch_y"])
    late = t > 30.5
    print("max hitch speed after 30.5 s", speed[late].max())
    # measured 2.8e-4 m/s; the hitch sways at 2.3 mm/s just after the stop, below the
    # hold V_HOLD = 1 cm/s (1/30 of the towing speed)
    assert speed[late].max() < 1e-3
    stopped = t > 27.7                   # U = 0 from 27.62 s
    assert speed[stopped].max() < V_HOLD
    # the caster stands: psi moves by its decaying standstill oscillation only
    # (measured peak-to-peak 2.0e-3 rad after 30.5 s; band 2x)
    print("psi peak-to-peak after 30.5 s", np.ptp(a["trailer.psi"][late]))
    assert np.ptp(a["trailer.psi"][late]) < 4e-3
    # psi_rel with the hold below V_HOLD (docs/vehicle_cosim.md): it keeps the last
    # direction of motion, the same as psi up to that oscillation
    held = _psi_rel_with_hold(a, V_HOLD)
    print("psi_rel (hold below 1 cm/s) peak-to-peak after 30.5 s", np.ptp(held[late]))
    assert np.ptp(held[late]) < 4e-3
    # the FMU's own psi_rel holds the same way (twcore.c hitch_dir, TW_V_HOLD = 1 cm/s):
    # measured 1.8e-3 rad (it flipped by +1.45 / -1.69 rad when it held only at exact
    # standstill)
    print("FMU psi_rel peak-to-peak after 30.5 s", np.ptp(a["trailer.psi_rel"][late]))
    assert np.ptp(a["trailer.psi_rel"][late]) < 4e-3
    assert np.array_equal(a["trailer.psi_rel"][late], held[late])
    # from the stop on psi_rel no longer flips with the sway (it flipped by 3.1 rad with
    # a hold of 1 mm/s): it moves with the caster's decaying oscillation only
    print("FMU psi_rel and psi peak-to-peak after the stop",
          np.ptp(a["trailer.psi_rel"][stopped]), np.ptp(a["trailer.psi"][stopped]))
    assert np.ptp(a["trailer.psi_rel"][stopped]) <= np.ptp(a["trailer.psi"][stopped]) + 1e-12


def test_energy_bookkeeping_across_the_coupling_in_the_turn(system):
    """Issue 13 item 5: hitch work (ground frame, F_hitch . V_hitch) = the trailer's towing
    work W_tow + Delta G, G = m |V|^2/2 - m l_c psidot (e_y . V) (the structure's kinetic
    energy beyond E_stored; exact for any planar motion, docs/vehicle_cosim.md), up to
    the splitting error of the coupling, which falls with the communication step, and
    the trailer's own discretisation error, which does not (it follows the trailer's
    internal step).  To 26 s, before the braking."""
    from dataclasses import replace

    from towedwheel.scenarios.vehicle import hitch_energy_check
    rec = {"car": ["v_hitch_x", "v_hitch_y"],
           "trailer": ["psi", "psidot", "F_hitch_x", "F_hitch_y", "W_tow"]}
    from towedwheel.params import TowedWheelParams
    m, l_c = TowedWheelParams().m, TowedWheelParams().l_c   # the trailer runs its defaults
    res = {}
    for h in (0.01, 0.005):
        a = run_master(replace(system, base_step=h), 26.0, record=rec)
        res[h] = hitch_energy_check(a, m, l_c)
    for h, r in res.items():
        print(h, {k: f"{v:.4g}" for k, v in r.items()})
    a, b = res[0.01], res[0.005]
    # the hitch work converges in h (measured 0.548, 0.536 J; 0.532 ... 0.531 J from 20
    # to 1.25 ms, docs/vehicle_cosim.md): 5 %
    assert abs(a["W_hitch_j"] / b["W_hitch_j"] - 1) < 0.05
    # the energy the coupling creates at the interface is first order in h (measured
    # 2.67e-2, 1.48e-2 J: ratio 0.55)
    assert 0.4 < b["splitting_j"] / a["splitting_j"] < 0.65
    # what is left with the trailer's sampling is its own discretisation error, not
    # the coupling's: 3.6e-2, 2.5e-2 J here (first order in the trailer's cfl,
    # docs/vehicle_cosim.md); bound 10 % of the hitch work
    assert abs(b["trailer_residual_j"]) < 0.1 * b["W_hitch_j"]


def test_vehicle_turn_scenario(tmp_path):
    """The scenario through the CLI's function, shortened (a 0.2 rad turn, then braking
    at 0.3 m/s^2 from 6 s): both masters agree to round-off until the braking (measured
    1.4e-15 rad; the stop is an event, the speed clamps at 0, which a round-off
    difference moves by one step: 2.2e-4 rad after it), the energy across the hitch
    closes to the splitting and the trailer's discretisation error at h = 10 ms
    (measured 2.7 % here, 3.0 % for the full scenario; band 3.5 %), the vehicle stops,
    and the figure is written."""
    from towedwheel.scenarios import run_scenario
    settings = {"t_end": 9.0, "turn_angle": 0.2, "brake_start": 6.0, "brake_decel": 0.3}
    s = run_scenario("vehicle_turn", tmp_path, settings=settings)
    assert s["max_abs_diff_psi_masters_before_braking_rad"] < 1e-9
    assert s["max_abs_diff_psi_masters_rad"] < 1e-2
    assert abs(s["energy"]["relative_residual"]) < 0.035
    assert s["stop_time_s"] is not None and 6.0 < s["stop_time_s"] < 8.0
    assert (tmp_path / "vehicle_turn.png").stat().st_size > 10_000
    # the summary's moving/stopped split is U > 1 mm/s (module docstring), read back from
    # the run's own CSV (written with repr: the same doubles): the stop time is the
    # first sample after brake_start with U <= 1 mm/s.  Braking at 0.3 m/s^2 the speed
    # falls 3 mm/s per 10 ms step, so a split at 1 cm/s would put the stop two or three
    # samples earlier, at a speed above 1 mm/s
    import csv
    with (tmp_path / "vehicle_turn.csv").open() as fh:
        rows = list(csv.reader(fh))
    col = {k: np.array([float(r[i]) for r in rows[1:]]) for i, k in enumerate(rows[0])}
    t, U = col["time"], col["car.U"]
    k = int(np.flatnonzero(t == s["stop_time_s"])[0])
    print("U at the stop time and the sample before", U[k], U[k - 1])
    assert U[k] <= 1e-3 < U[k - 1] and t[k - 1] > settings["brake_start"]
    moving = U > 1e-3
    assert s["max_abs_psi_rel_moving_rad"] == np.max(np.abs(col["trailer.psi_rel"][moving]))
    # the trailer's error estimate at the end: the FMU's output error_max, last sample
    # (the same double through the CSV's repr); an estimate ran (not -1)
    assert s["trailer_error_estimate"] == col["trailer.error_max"][-1] > 0.0


def test_vehicle_turn_system_caps_the_vehicles_internal_step(built):
    """system_for: the vehicle's internal step h_max is the communication step, at most
    10 ms (the car's axle dynamics are integrated at that step whatever the masters'
    step; exact: a setting passed through)."""
    from towedwheel.params import load_params
    from towedwheel.scenarios.vehicle_turn import VehicleTurnSettings, system_for
    p = load_params(ROOT / "scenarios" / "params" / "table1_point_M.toml")
    fmus = (built.fmu("TowedWheelNative"), built.fmu("TowingVehicle"))
    for h, want in ((0.05, 1e-2), (1e-2, 1e-2), (2e-3, 2e-3)):
        system = system_for(p, VehicleTurnSettings(h=h), *fmus)
        assert system.base_step == h and system.initial["car"]["h_max"] == want, h
