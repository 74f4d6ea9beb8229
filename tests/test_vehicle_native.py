"""TowingVehicleNative.fmu: the planar towing vehicle of towedwheel.vehicle.planar in C
(native/tvcore.c behind the shared FMI wrappers, native/tv_model.c).

- Every output, bitwise, equals the Python car's (PlanarCar) over the double lane change
  and the 90 deg turn with its braking stop, FMI 2.0 and 3.0: the hitch forces are the
  towed wheel's, recorded in the coupled run of the fmpy master with the native car
  (Jacobi: the car steps from t_k with the trailer's outputs at t_k), and replayed into
  PlanarCar.  Tolerance 0: the C code keeps planar.py's operand order, compiles without
  fused multiply-adds and calls the same libm (sin, cos, atan, pow, sqrt).
- Statuses: a non-finite input is Discard with the state unchanged; a bad parameter is
  Error at initialisation with a message naming it and its range; a saved state
  continues bitwise; another model's state is refused.
- The car's own checks, clock and sub-steps: the damper's stability bound with the
  longer axle arm, h <= 0 refused as by PlanarCar, the clock the sum of the steps when
  the step changes, sub-steps of at most h_max, manoeuvre 1's braking brake_start after
  the start time.
- tv_vars.h is the table's (towedwheel.vehicle.fmu_variables), and the sources compile
  -Wall -Wextra -pedantic clean.
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _fmi import close, slave, slave3  # noqa: E402
from conftest import CAR, CAR3  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

from towedwheel.fmu_build import vehicle_native  # noqa: E402
from towedwheel.master import run_master  # noqa: E402
from towedwheel.params import load_params  # noqa: E402
from towedwheel.vehicle.params import PlanarCarParams  # noqa: E402
from towedwheel.vehicle.planar import OUTPUTS, PlanarCar  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _lane(built):
    from towedwheel.scenarios.vehicle import VehicleLaneChangeSettings, system_for
    s = VehicleLaneChangeSettings()
    # 16 s at 0.6 m/s: the whole lane change (lane_start 1 m + 3 + 2 + 3 m) and after
    return system_for(s.v_inside, s, built.fmu(), built.fmu(CAR)), 16.0


def _turn(built):
    from towedwheel.scenarios.vehicle_turn import VehicleTurnSettings, system_for
    p = load_params(ROOT / "scenarios" / "params" / "table1_point_M.toml")
    s = VehicleTurnSettings()
    # the turn at 0.2978 m/s, then the braking stop from brake_start = 26 s
    return system_for(p, s, built.fmu(), built.fmu(CAR)), 30.0


@pytest.fixture(scope="module", params=["lane_change", "turn"])
def coupled(request, built):
    """(car parameters, h, recorded run) of the coupled system with the native car."""
    system, t_end = (_lane if request.param == "lane_change" else _turn)(built)
    rec = {"car": list(OUTPUTS), "trailer": ["F_hitch_x", "F_hitch_y"]}
    r = run_master(system, t_end, record=rec)
    c = PlanarCarParams(**system.initial["car"])
    return request.param, c, system.base_step, r


def _python_car(c, h, r):
    """PlanarCar with the recorded hitch forces: its outputs at every recorded step."""
    car = PlanarCar(c, 0.0)
    n = len(r["time"])
    out = np.zeros((n, len(OUTPUTS)))
    out[0] = [car.out[k] for k in OUTPUTS]
    fx, fy = r["trailer.F_hitch_x"], r["trailer.F_hitch_y"]
    for k in range(n - 1):
        car.step(h, 0.0, 0.0, float(fx[k]), float(fy[k]))
        out[k + 1] = [car.out[k2] for k2 in OUTPUTS]
    return out


def test_coupled_native_car_is_the_python_car(coupled):
    """The native car's outputs in the coupled run (fmpy master, FMI 2.0) are PlanarCar's
    with the same hitch forces, every output at every step, bitwise."""
    name, c, h, r = coupled
    py = _python_car(c, h, r)
    for j, o in enumerate(OUTPUTS):
        bad = np.flatnonzero(r["car." + o] != py[:, j])
        assert bad.size == 0, (name, o, bad[:3], r["car." + o][bad[:3]], py[bad[:3], j])
    # the run did what it is for (not a car standing still): the lane change's offset,
    # the turn's heading and the stop
    if name == "lane_change":
        # m: the path's offset is 0.3 m; the CG, steered by the steady-state inverse of
        # the path curvature, overshoots it (0.467 m measured)
        assert 0.3 < np.max(r["car.Y"]) < 0.6
    else:
        assert abs(r["car.psi_c"][-1] - math.pi / 2) < 0.05 and r["car.U"][-1] == 0.0


def test_fmi3_car_is_the_python_car(coupled, built):
    """The FMI 3.0 car, stepped with the same hitch forces: the same doubles."""
    name, c, h, r = coupled
    py = _python_car(c, h, r)
    fmu, vr = slave3(built.dir(CAR3), start={k: float(v) for k, v in
                                             vars(c).items()})
    try:
        n = len(r["time"])
        got = np.zeros((n, len(OUTPUTS)))
        vrs = [vr[o] for o in OUTPUTS]
        got[0] = fmu.getFloat64(vrs)
        for k in range(n - 1):
            fmu.setFloat64([vr["F_hitch_x"], vr["F_hitch_y"]],
                           [float(r["trailer.F_hitch_x"][k]), float(r["trailer.F_hitch_y"][k])])
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            got[k + 1] = fmu.getFloat64(vrs)
    finally:
        close(fmu)
    assert np.array_equal(got, py), name


def _car(built, start=None, init=True, enter=True):
    return slave(built.dir(CAR), name="car", start=start, init=init, enter=enter)


def test_rejected_input_is_discard_with_state_unchanged(built):
    fmu, vr = _car(built, start={"manoeuvre": 2.0, "a_cmd0": 0.5})
    try:
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        before = fmu.getReal([vr[o] for o in OUTPUTS])
        fmu.setReal([vr["F_hitch_y"]], [float("nan")])
        with pytest.raises(FMICallException) as e:
            fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
        assert e.value.status == 2                                      # fmi2Discard
        assert fmu._log.has(2, "input 'F_hitch_y' = nan is not finite")
        assert fmu.getReal([vr[o] for o in OUTPUTS]) == before
        fmu.setReal([vr["F_hitch_y"]], [0.0])                           # goes on
        fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
    finally:
        close(fmu)


@pytest.mark.parametrize("name, value", [("delta", math.nextafter(0.6, 1.0)),
                                         ("delta", math.nextafter(-0.6, -1.0)),
                                         ("a_cmd", math.nextafter(20.0, 21.0))])
def test_an_input_just_outside_its_range_is_named_with_its_own_value(built, name, value):
    """An input one ulp beyond its bound (what fmpy's linear input interpolation makes of
    a delta held at 0.6 rad: 0.6000000000000001) is Discard, and the message prints the
    value so that it reads back to itself, in the native and the Python car alike; the
    bound itself is accepted (the range is closed).  Before the twenty-first session the
    message said "input 'delta' = 0.6 is out of range: ... must be in [-0.6, 0.6]"."""
    import re

    from towedwheel.params import ParameterError
    bound = round(value, 1)
    fmu, vr = _car(built)
    try:
        fmu.setReal([vr[name]], [bound])
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)   # accepted
        fmu.setReal([vr[name]], [value])
        with pytest.raises(FMICallException) as e:
            fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
        assert e.value.status == 2                                      # fmi2Discard
        text = [m for st, m in fmu._log.messages if st == 2][-1]
    finally:
        close(fmu)
    got = re.search(rf"input '{name}' = (\S+) is out of range", text)
    assert got and float(got.group(1)) == value, text
    car = PlanarCar(PlanarCarParams())
    with pytest.raises(ParameterError) as pe:
        car.step(0.01, **{name: value})
    assert f"input '{name}' = {got.group(1)} is out of range" in str(pe.value)


@pytest.mark.parametrize("start, needle", [
    ({"m_car": -1.0}, "parameter 'm_car' = -1 is out of range"),
    ({"manoeuvre": 1.5}, "parameter 'manoeuvre' = 1.5 must be an integer"),
    ({"c_vlow": 1e6, "h_max": 0.1}, "c_vlow = 1e+06 N s/m is too stiff for h_max = 0.1 s"),
])
def test_bad_parameter_is_error_naming_it(built, start, needle):
    fmu, vr = _car(built, start=start, init=False)
    try:
        with pytest.raises(FMICallException) as e:
            fmu.exitInitializationMode()
        assert e.value.status == 3                                      # fmi2Error
        assert fmu._log.has(3, "TowingVehicleNative", needle), fmu._log.messages
        with pytest.raises(FMICallException):                            # never steps
            fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    finally:
        # freed, not terminated: never initialised (fmi2Terminate is fmi2Error there
        # since the probe24c session)
        fmu.freeInstance()


@pytest.mark.parametrize("model", [CAR, "TowingVehicle"])
def test_outputs_before_initialisation_are_the_initial_vehicle(built, model):
    """Both vehicle FMUs (the native and the pythonfmu TowingVehicle.fmu): a master
    transferring values in initialisation mode hands the trailer the vehicle's initial
    hitch speed (every output the Python car's at t = 0, exact)."""
    fmu, vr = slave(built.dir(model), name="car", start={"U0": 0.7, "psi_c0": 0.3},
                    init=False)
    try:
        want = PlanarCar(PlanarCarParams(U0=0.7, psi_c0=0.3)).out
        got = fmu.getReal([vr[o] for o in OUTPUTS])
        assert got == [want[o] for o in OUTPUTS]
    finally:
        # freed in Initialization Mode without fmi2Terminate: the state machine allows
        # terminate only after initialisation (fmi2Error since the probe23a session)
        fmu.freeInstance()


def test_saved_state_continues_bitwise_and_foreign_state_is_refused(built):
    start = {"manoeuvre": 3.0, "U0": 0.6}
    fmu, vr = _car(built, start=start)
    other, _ = slave(built.dir(), name="wheel")
    try:
        for k in range(50):
            fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
        st = fmu.deSerializeFMUstate(fmu.serializeFMUstate(fmu.getFMUstate()))
        run = []
        for _ in range(2):
            fmu.setFMUstate(st)
            for k in range(50, 80):
                fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
            run.append(fmu.getReal([vr[o] for o in OUTPUTS]))
        assert run[0] == run[1]
        with pytest.raises(FMICallException):
            fmu.setFMUstate(other.getFMUstate())                        # the wheel's state
        assert fmu._log.has(3, "not a TowingVehicleNative state")
        assert fmu.getReal([vr[o] for o in OUTPUTS]) == run[1]          # state kept
    finally:
        close(fmu, other)


def test_vehicle_variables_units_agree_with_their_quantities_and_the_wheel():
    """The one table of the vehicle FMUs' variables (both FMUs are built from it): an
    input has the unit of the same quantity elsewhere in the table (a_cmd that of the
    parameter a_cmd0 and the output a_cmd_applied, m/s^2; delta that of delta0 and
    delta_applied, rad), the hitch-force inputs that of TowedWheel's outputs they are
    connected to (N), the hitch outputs that of TowedWheel's inputs (exact strings)."""
    from towedwheel.fmu_interface import by_name
    from towedwheel.vehicle.fmu_variables import VEHICLE_VARIABLES
    unit = {v.name: v.unit for v in VEHICLE_VARIABLES}
    assert unit["a_cmd"] == unit["a_cmd0"] == unit["a_cmd_applied"] == "m/s^2"
    assert unit["delta"] == unit["delta0"] == unit["delta_applied"] == "rad"
    wheel = by_name()
    for n in ("F_hitch_x", "F_hitch_y", "v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y"):
        assert unit[n] == wheel[n].unit, n


def test_default_experiment_is_the_pythonfmu_vehicles(built):
    """TowingVehicleNative.fmu (FMI 2.0 and 3.0) declares TowingVehicle.fmu's default
    experiment: 0 to 30 s (the turn and its braking stop), the same step."""
    from fmpy.model_description import read_model_description

    def de(model):
        d = read_model_description(str(built.fmu(model))).defaultExperiment
        return float(d.startTime), float(d.stopTime), float(d.stepSize)
    want = de("TowingVehicle")
    assert want[:2] == (0.0, 30.0)
    assert de(CAR) == want and de(CAR3) == want


def test_every_variable_has_the_tables_description_in_both_fmi_versions(built):
    """Every variable of TowingVehicleNative.fmu, FMI 2.0 and 3.0, carries the
    description of the one table (towedwheel.vehicle.fmu_variables), as the wheel's
    FMUs do: an importer's tool shows what delta, a_cmd, v_hitch_x ... are.  Before the
    twenty-first session the FMI 2.0 vehicle's modelDescription.xml had no description
    for any of its 55 variables (its FMI 3.0 twin had them)."""
    from fmpy.model_description import read_model_description

    from towedwheel.vehicle.fmu_variables import VEHICLE_VARIABLES
    want = {v.name: v.description for v in VEHICLE_VARIABLES}
    assert all(want.values())
    for model in (CAR, CAR3):
        got = {v.name: v.description for v in
               read_model_description(str(built.fmu(model))).modelVariables
               if v.name != "time"}
        assert got == want, model


def test_vars_header_is_current_and_sources_compile_clean(tmp_path):
    """tv_vars.h is the vehicle's variable table, on disk and as committed (a build in
    the source tree rewrites it: test_native_fmu.test_vars_header_is_current)."""
    from _tools import committed_text
    assert vehicle_native.VEHICLE_VARS_HEADER.read_text() == \
        vehicle_native.vehicle_vars_header()
    head = committed_text(vehicle_native.VEHICLE_VARS_HEADER)
    assert head is None or head == vehicle_native.vehicle_vars_header(), \
        "the committed fmu_src/native/tv_vars.h is stale: commit the regenerated file"
    from towedwheel.fmu_build import native
    for sources in (vehicle_native.VEHICLE_SOURCES, vehicle_native.VEHICLE3_SOURCES):
        r = subprocess.run(["gcc", "-std=c99", "-pedantic", "-Wall", "-Wextra",
                            "-fsyntax-only", f"-I{native.fmi_include_dir()}",
                            f"-I{native.NATIVE}", *[str(native.NATIVE / f) for f in sources]],
                           capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr.strip() == "", r.stderr


# -- the car's checks, clock and sub-steps (round mut20a) ------------------------------

@pytest.mark.parametrize("a_f, b_r", [(1.1, 1.5), (1.5, 1.1)])
def test_damper_stability_bound_uses_the_longer_axle_arm(built, a_f, b_r):
    """The low-speed damper's bound (planar.py's module docstring, PlanarCar.__init__):
    h_max c_vlow (1/m_car + max(a_f, b_r)^2/I_z) <= 1, the longer arm's yaw mode the
    stiffest.  c_vlow 2 % above the bound of the hand formula is refused (fmi2Error,
    the message), 2 % below it initialises; either axle the longer.  2 %: clear of the
    rounding of the bound (1e-16), well inside the 38 % between the longer and the
    shorter arm's bounds (the shorter would let 1.02 times the bound through)."""
    m, I_z, h_max = 1300.0, 2000.0, 1e-3
    bound = 1.0 / (h_max * (1.0 / m + max(a_f, b_r) ** 2 / I_z))      # N s/m, 5.28e5
    shorter = 1.0 / (h_max * (1.0 / m + min(a_f, b_r) ** 2 / I_z))
    assert shorter > 1.3 * bound                                       # a test that tells
    base = {"m_car": m, "I_z": I_z, "h_max": h_max, "a_f": a_f, "b_r": b_r}
    fmu, vr = _car(built, start=dict(base, c_vlow=1.02 * bound), init=False)
    try:
        with pytest.raises(FMICallException) as e:
            fmu.exitInitializationMode()
        assert e.value.status == 3                                      # fmi2Error
        assert fmu._log.has(3, "too stiff for h_max"), fmu._log.messages
    finally:
        fmu.freeInstance()                     # never initialised: freed, not terminated
    fmu, vr = _car(built, start=dict(base, c_vlow=0.98 * bound))        # initialises
    close(fmu)


@pytest.mark.parametrize("h", [0.0, -0.01])
def test_a_zero_or_negative_step_is_discard_as_in_the_python_car(built, h):
    """A communication step h <= 0 is a rejected input: PlanarCar.step refuses it
    (ParameterError, "h = ... must be > 0") and the FMU answers fmi2Discard with that
    message, its outputs unchanged; the next step h > 0 goes on."""
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match="must be > 0"):
        PlanarCar(PlanarCarParams(U0=1.0)).step(h)
    fmu, vr = _car(built, start={"U0": 1.0})
    try:
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        before = fmu.getReal([vr[o] for o in OUTPUTS])
        with pytest.raises(FMICallException) as e:
            fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=h)
        assert e.value.status == 2                                      # fmi2Discard
        assert fmu._log.has(2, f"communication step h = {h:g} must be > 0"), \
            fmu._log.messages
        assert fmu.getReal([vr[o] for o in OUTPUTS]) == before
        fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)
    finally:
        close(fmu)


# steps of 0.01 s (10 sub-steps of h_max = 1e-3), 0.0025 s (3 sub-steps of 8.3e-4 s:
# a new sub-step, the clock rebased) and 0.02 s (20 of 1e-3 again)
_STEPS = [0.01] * 10 + [0.0025] * 4 + [0.02] * 2


def test_clock_is_the_sum_of_the_steps_when_the_step_changes(built):
    """The car's clock (tvcore.h: t = t_base + i dt, rebased when the sub-step changes)
    is the master's, the sum of the communication steps: fmi2LastSuccessfulTime (FMI
    2.0: the end of the last step) and fmi3DoStep's lastSuccessfulTime after every step.
    1e-12 s: the sums' rounding (1e-17) and the rebased clock's; a clock that counts
    the previous sub-steps again would be 0.08 s off."""
    from fmpy.fmi2 import fmi2LastSuccessfulTime
    want = np.cumsum(_STEPS)
    fmu, _ = _car(built, start={"U0": 1.0})
    fmu3, _ = slave3(built.dir(CAR3), start={"U0": 1.0})
    try:
        t = 0.0
        for k, h in enumerate(_STEPS):
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            last3 = fmu3.doStep(currentCommunicationPoint=t, communicationStepSize=h)[3]
            t += h
            assert fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(
                want[k], abs=1e-12), k
            assert last3 == pytest.approx(want[k], abs=1e-12), k
    finally:
        close(fmu, fmu3)


def test_variable_communication_step_is_declared(built):
    """The car takes a new communication step at any doStep (the clock test above), so
    its modelDescriptions, FMI 2.0 and 3.0 (written by the wheel's functions, as the
    wheel's), declare canHandleVariableCommunicationStepSize (an importer may otherwise
    refuse to vary the step)."""
    from fmpy.model_description import read_model_description
    for model in (CAR, CAR3):
        cs = read_model_description(str(built.fmu(model))).coSimulation
        assert cs.canHandleVariableCommunicationStepSize is True, model


def test_a_step_is_split_into_sub_steps_of_at_most_h_max(built):
    """A communication step h = 1.5 h_max is taken as 2 RK4 sub-steps of 0.75 h_max
    (the smallest count with sub-steps <= h_max): 40 steps of 1.5 h_max give the
    outputs of 80 steps of 0.75 h_max (one sub-step each), bitwise (the same
    arithmetic: 1.5e-3/2 is the double 7.5e-4; manoeuvre 2's inputs are constant).  One
    sub-step of 1.5 h_max would differ (RK4's error)."""
    start = {"manoeuvre": 2.0, "delta0": 0.2, "a_cmd0": 0.3, "U0": 1.0, "h_max": 1e-3}
    assert 1.5e-3 / 2 == 7.5e-4
    a, _ = _car(built, start=start)
    b, vr = _car(built, start=start)
    try:
        for k in range(40):
            a.doStep(currentCommunicationPoint=k * 1.5e-3, communicationStepSize=1.5e-3)
        for k in range(80):
            b.doStep(currentCommunicationPoint=k * 7.5e-4, communicationStepSize=7.5e-4)
        got, want = (f.getReal([vr[o] for o in OUTPUTS]) for f in (a, b))
        assert got == want
        assert want[OUTPUTS.index("r")] > 0.01                          # it turned (rad/s)
    finally:
        close(a, b)


def test_braking_starts_brake_start_after_the_start_time(built):
    """Manoeuvre 1 from a start time t0 = 10 s (fmi2SetupExperiment): the turn (0.02 rad
    from path length 0, done at 0.26 s), then braking (a_cmd_applied = -brake_decel)
    from brake_start = 2 s after the start on, as PlanarCar (t - t0 >= brake_start): the
    first step that brakes is the one ending at t0 + 2.01 s (its sub-steps from
    t0 + 2 s on brake), the same step as from t0 = 0; at the absolute time 2 s the car
    would brake as soon as the turn is done."""
    start = {"manoeuvre": 1.0, "turn_start": 0.0, "turn_angle": 0.02, "U0": 1.0,
             "brake_start": 2.0, "brake_decel": 0.5}
    first = {}
    for t0 in (0.0, 10.0):
        fmu, vr = _car(built, init=False, enter=False)
        try:
            fmu.setupExperiment(startTime=t0)
            fmu.enterInitializationMode()
            for k, v in start.items():
                fmu.setReal([vr[k]], [v])
            fmu.exitInitializationMode()
            for k in range(250):
                fmu.doStep(currentCommunicationPoint=t0 + k * 0.01, communicationStepSize=0.01)
                if fmu.getReal([vr["a_cmd_applied"]])[0] == -0.5:
                    first[t0] = k
                    break
        finally:
            close(fmu)
    assert first == {0.0: 200, 10.0: 200}, first


def _step3(fmu, t, h):
    """fmi3DoStep's status (0 OK, 2 Discard, ...) through fmpy's FMU3Slave."""
    try:
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return 0
    except FMICallException as e:
        return e.status


def _vehicle(built, model, start=None):
    if model == CAR3:
        return slave3(built.dir(CAR3), start=start)
    return slave(built.dir(model), name="car", start=start)


def _get(fmu, vr):
    get = fmu.getFloat64 if hasattr(fmu, "getFloat64") else fmu.getReal
    return get([vr[o] for o in OUTPUTS])


def _set(fmu, vr, name, x):
    (fmu.setFloat64 if hasattr(fmu, "setFloat64") else fmu.setReal)([vr[name]], [x])


@pytest.mark.parametrize("model", [CAR, CAR3, "TowingVehicle"])
def test_a_runaway_step_is_discard_with_the_state_kept(built, model):
    """A finite hitch force far beyond the tyres' grip (F_hitch_y = 1e10 N) makes the car
    run away within a few steps: the step whose state or outputs are not finite is
    fmi2Discard with a message naming the inputs, the state before it kept (the outputs
    finite and unchanged), and the run goes on at that time with a sane force.  Found by
    probing (session probe20c): before, every step answered OK and the outputs turned
    NaN after 3 steps (native FMI 2.0 and 3.0 and the pythonfmu TowingVehicle alike)."""
    fmu, vr = _vehicle(built, model)
    try:
        t, h = 0.0, 0.01
        assert _step3(fmu, t, h) == 0
        t += h
        _set(fmu, vr, "F_hitch_y", 1e10)
        for _ in range(20):
            before = _get(fmu, vr)
            st = _step3(fmu, t, h)
            if st != 0:
                break
            t += h
        assert st == 2, st                                            # fmi2Discard
        assert fmu._log.has(2, "non-finite vehicle state", "F_hitch_y = 1e+10",
                            "the state before it is kept"), fmu._log.messages
        after = _get(fmu, vr)
        assert after == before and all(math.isfinite(x) for x in after)
        _set(fmu, vr, "F_hitch_y", 0.0)
        assert _step3(fmu, t, h) == 0                                 # goes on
    finally:
        close(fmu)
    car = PlanarCar(PlanarCarParams(), 0.0)                           # the library alike
    car.step(0.01, 0.0, 0.0, 0.0, 1e10)
    from towedwheel.errors import StepRejected
    with pytest.raises(StepRejected, match="non-finite vehicle state"):
        for _ in range(20):
            car.step(0.01, 0.0, 0.0, 0.0, 1e10)
    assert all(math.isfinite(x) for x in car.out.values())


@pytest.mark.parametrize("model", [CAR, CAR3, "TowingVehicle"])
@pytest.mark.parametrize("h", [1e300, 10001.0])
def test_a_step_of_too_many_sub_steps_is_discard(built, model, h):
    """A communication step of more than 1e7 sub-steps of h_max is refused (fmi2Discard,
    the message names h, the count, h_max and the longest h), at once, the state kept.
    Found by probing: before, h = 1e300 was undefined behaviour in the native car
    ((long) of 1e303 sub-steps: one giant step, OK, X = 6e299) and looped for ever in
    the Python car; h = 1e6 ran 1e9 sub-steps."""
    fmu, vr = _vehicle(built, model)
    try:
        assert _step3(fmu, 0.0, 0.01) == 0
        before = _get(fmu, vr)
        assert _step3(fmu, 0.01, h) == 2                              # fmi2Discard
        assert fmu._log.has(2, f"communication step h = {h:g} s needs",
                            "sub-steps of at most h_max = 0.001 s",
                            "at most 1e+07 in one doStep, h in (0, 10000] s"), \
            fmu._log.messages
        assert _get(fmu, vr) == before
        assert _step3(fmu, 0.01, 0.01) == 0
    finally:
        close(fmu)


@pytest.mark.parametrize("model", [CAR, CAR3])
@pytest.mark.parametrize("t", [math.nan, 5.0, 0.0])
def test_a_step_from_another_time_is_discard(built, model, t):
    """doStep's currentCommunicationPoint must be the car's time (the end of the last
    step, within 1e-9 relative, as the wheel's): NaN, a jump ahead or a repeated step is
    fmi2Discard naming both times, the state kept.  Found by probing: before, the car
    ignored t and stepped on (FMI 2.0 and 3.0; the pythonfmu vehicles: test_fmu_statuses)."""
    fmu, vr = _vehicle(built, model)
    try:
        assert _step3(fmu, 0.0, 0.01) == 0
        before = _get(fmu, vr)
        assert _step3(fmu, t, 0.01) == 2                              # fmi2Discard
        assert fmu._log.has(2, f"doStep current time t = {t:.17g} does not match the "
                            "FMU's time 0.01"), fmu._log.messages
        assert _get(fmu, vr) == before
        assert _step3(fmu, 0.01, 0.01) == 0
    finally:
        close(fmu)


def test_the_sub_step_follows_the_slip_angles_relaxation_rate(built):
    """The sub-step is h_max, or sigma_alpha/|U| where that is shorter (|U| taken at most
    100 m/s), so that RK4 stays accurate and stable on the slip angles' relaxation rate
    |U|/sigma_alpha (its real stability limit: h rate <= 2.79).  At sigma_alpha = 8 mm and
    30 m/s (rate 3750 1/s, h_max = 1 ms: h rate = 3.75) the car, steered at 0.02 rad,
    agrees over 0.5 s with a run at h_max = 25 us (itself within 1e-11 of one at 12.5 us)
    to 2e-6 relative in r, F_yf, V and Y (measured: 5.5e-8, 7.8e-8, 1.6e-7, 6.6e-7: the
    fast mode resolved at h rate = 1, the band three times the largest); the C car gives
    the same bits.  Before the
    twenty-first session the slip angles grew for 0.5 s with fmi2OK and every step after
    was discarded as non-finite.  At the defaults (sigma_alpha = 0.5 m) the sub-step is
    h_max at every speed of the range of U0 (1/rate >= 5 ms)."""
    def run(**kw):
        car = PlanarCar(PlanarCarParams(sigma_alpha=0.008, U0=30.0, manoeuvre=2,
                                        delta0=0.02, **kw), 0.0)
        for _ in range(50):
            car.step(0.01)
        return car
    car, ref = run(), run(h_max=2.5e-5)
    assert car.sub_step_max() == pytest.approx(0.008 / abs(car.s[3]), rel=1e-15)
    for k in ("r", "F_yf", "V", "Y"):
        assert car.out[k] == pytest.approx(ref.out[k], rel=2e-6), k
    for U0 in (0.0, 0.6, 30.0, 100.0):
        assert PlanarCar(PlanarCarParams(U0=U0), 0.0).sub_step_max() == 1e-3
    fast = PlanarCar(PlanarCarParams(sigma_alpha=0.008, U0=100.0), 0.0)
    fast.s[3] = 1e5                     # a state running away: not followed beyond 100 m/s
    assert fast.sub_step_max() == pytest.approx(0.008 / 100.0, rel=1e-15)
    start = {"sigma_alpha": 0.008, "U0": 30.0, "manoeuvre": 2, "delta0": 0.02}
    _c_car_is_the_python_car(built, start, 50, car, ("r", "F_yf", "V", "Y"))


def _c_car_is_the_python_car(built, start, steps, car, names):
    """The C car (FMI 2.0 and 3.0) from ``start``, ``steps`` doSteps of 0.01 s: the
    outputs ``names`` bitwise the Python car's ``car`` after as many steps."""
    for model in (CAR, CAR3):
        fmu, vr = slave(built.dir(model), name="car", start=start) if model == CAR else \
            slave3(built.dir(model), name="car", start=start)
        get = fmu.getFloat64 if model == CAR3 else fmu.getReal
        try:
            for i in range(steps):
                fmu.doStep(i * 0.01, 0.01)
            assert get([vr[k] for k in names]) == [car.out[k] for k in names], model
        finally:
            close(fmu)


def _random_car(seed):
    """A vehicle drawn at random over realistic ranges (log-uniform where a range spans
    decades; each manoeuvre; from rest or moving), its communication step and inputs."""
    rng = np.random.default_rng(seed)

    def logu(lo, hi):
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    kw = dict(m_car=logu(300, 4e4), a_f=rng.uniform(0.5, 3), b_r=rng.uniform(0.5, 3),
              C_f=logu(2e4, 1e6), C_r=logu(2e4, 1e6), mu=rng.uniform(0.2, 1.2),
              mf_C=rng.uniform(1.1, 1.9), mf_E=rng.uniform(-2, 0.9),
              sigma_alpha=logu(0.005, 2.0), U0=float(rng.choice([0.0, logu(0.1, 40.0)])),
              manoeuvre=seed % 4, delta0=rng.uniform(-0.3, 0.3), a_cmd0=rng.uniform(-5, 5),
              d_hitch=rng.uniform(0, 3), psi_c0=rng.uniform(-3, 3),
              brake_start=rng.uniform(0, 5), brake_decel=rng.uniform(0, 8),
              turn_start=rng.uniform(0, 10), lane_offset=rng.uniform(-2, 2),
              h_max=logu(1e-4, 5e-3))
    kw["I_z"] = kw["m_car"] * kw["a_f"] * kw["b_r"] * rng.uniform(0.8, 1.2)
    h = logu(1e-3, 5e-2)
    fx, fy, w = rng.uniform(-2000, 2000), rng.uniform(-2000, 2000), rng.uniform(0.5, 5)

    def inputs(t):     # delta, a_cmd, F_hitch_x, F_hitch_y
        return [0.2 * math.sin(w * t), 2.0 * math.cos(0.5 * w * t), fx * math.sin(w * t),
                fy * math.cos(w * t)]
    return kw, h, inputs


@pytest.mark.parametrize("seed", range(400, 412))
def test_native_car_is_the_python_car_on_random_sets(built, seed):
    """Every output after every step, bitwise, on vehicles drawn at random (each of the four
    manoeuvres three times, short relaxation lengths where the sub-step follows the slip
    angles, random communication steps and time-varying inputs): the C car keeps
    planar.py's operations (module docstring), so tolerance 0 on any set, not only the
    lane change and the turn above.  Written in the twenty-first session: 35 sets agreed
    before it was committed."""
    kw, h, inputs = _random_car(seed)
    car = PlanarCar(PlanarCarParams(**kw), 0.0)
    fmu, vr = slave(built.dir(CAR), name="car", start=kw)
    ivr = [vr[k] for k in ("delta", "a_cmd", "F_hitch_x", "F_hitch_y")]
    ovr = [vr[k] for k in OUTPUTS]
    try:
        for i in range(int(min(300, 5.0 / h))):
            u = inputs(i * h)
            car.step(h, *u)
            fmu.setReal(ivr, u)
            fmu.doStep(i * h, h)
            assert fmu.getReal(ovr) == [car.out[k] for k in OUTPUTS], (i, kw)
    finally:
        close(fmu)


def test_the_sub_step_takes_the_speed_at_most_100_m_s_in_both_cars(built):
    """Above U_RATE_MAX = 100 m/s (the top of U0's range) the sub-step stays
    sigma_alpha/100 m/s, in planar.py and tvcore.c alike: a car at U0 = 100 m/s with a
    drive of a_cmd0 = 20 m/s^2 (manoeuvre 2) reaches 120 m/s in 1 s (hand: 100 + 20 * 1,
    to 1e-3 relative: the tyres' drag at delta0 = 0.002 rad); at sigma_alpha = 0.05 m the
    sub-step is 0.05/100 = 0.5 ms all along (not 0.05/120), and the C car gives the
    Python car's bits (tolerance 0: the same operations).  The rate 120/0.05 at that
    sub-step is h rate = 1.2, inside RK4's real stability limit 2.79."""
    start = {"sigma_alpha": 0.05, "U0": 100.0, "manoeuvre": 2, "delta0": 0.002,
             "a_cmd0": 20.0}
    car = PlanarCar(PlanarCarParams(**start), 0.0)
    for _ in range(100):
        car.step(0.01)
    assert car.out["U"] == pytest.approx(120.0, rel=1e-3)
    assert car.sub_step_max() == 0.05 / 100.0
    _c_car_is_the_python_car(built, start, 100, car, ("U", "r", "F_yf", "F_yr", "V", "Y"))


@pytest.mark.parametrize("model", [CAR, CAR3, "TowingVehicle"])
def test_a_step_of_too_many_sub_steps_names_the_longest_step_taken(built, model):
    """Where sigma_alpha/|U| binds the sub-step, a doStep of more than 1e7 sub-steps is
    fmi2Discard naming that sub-step and the longest h it takes, 1e7 sigma_alpha/|U|:
    at sigma_alpha = 8 mm and U0 = 30 m/s, 1e7 * 0.008/30 = 2666.67 s (hand), not 1e7
    h_max = 1e4 s (a step of 1e4 s is refused, so naming it would ask for a refused
    step); h = 1e4 s needs 1e4 * 30/0.008 = 3.75e7 sub-steps.  The Python car raises the
    same words."""
    start = {"sigma_alpha": 0.008, "U0": 30.0}
    words = ("needs 3.75e+07 sub-steps", "sigma_alpha/|U| = 0.000266667 s (below h_max = "
             "0.001 s)", "h in (0, 2666.67] s")
    from towedwheel.errors import StepRejected
    with pytest.raises(StepRejected) as e:
        PlanarCar(PlanarCarParams(**start), 0.0).step(1e4)
    assert all(w in str(e.value) for w in words), str(e.value)
    fmu, vr = _vehicle(built, model, start)
    try:
        assert _step3(fmu, 0.0, 1e4) == 2                              # fmi2Discard
        assert fmu._log.has(2, *words), fmu._log.messages
    finally:
        close(fmu)
