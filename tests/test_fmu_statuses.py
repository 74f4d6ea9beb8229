"""The FMI 2.0 status inquiries answer alike in every FMU of the project (issue 21, item 4).

TowedWheelNative answers them in fmi2Functions.c, the pythonfmu FMUs (TowedWheel,
TowingCar, TowingVehicle, TyreModels) in their status adapter fmu_src/shim/
pythonfmu_status.c: fmi2LastSuccessfulTime (after initialisation: the end of the last
successful doStep) and fmi2Terminated (true after a discarded doStep, until the next
successful one or a set state) are fmi2OK; every status kind a synchronous slave cannot
give is fmi2Discard with a message (FMI 2.0, fmi2GetStatus: "If a status is required
which cannot be retrieved by the slave it returns fmi2Discard"); fmi2Error before.
"""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, slave  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (fmi2DoStepStatus, fmi2LastSuccessfulTime,  # noqa: E402
                       fmi2PendingStatus, fmi2Terminated)
from towedwheel.fmu_common import STATUS_VR  # noqa: E402

pytestmark = pytest.mark.fmu
OK, DISCARD, ERROR = 0, 2, 3
ROOT = Path(__file__).resolve().parents[1]
MODELS = ["TowedWheelNative", "TowedWheel", "TowingCar", "TowingVehicle", "TyreModels"]


def status(call, *args):
    try:
        return OK, call(*args)
    except FMICallException as e:
        return e.status, None


def answers(fmu):
    """(status, value) of every inquiry, in a fixed order."""
    return [status(fmu.getStatus, fmi2DoStepStatus),
            status(fmu.getRealStatus, fmi2LastSuccessfulTime),
            status(fmu.getRealStatus, fmi2DoStepStatus),
            status(fmu.getIntegerStatus, fmi2LastSuccessfulTime),
            status(fmu.getBooleanStatus, fmi2Terminated),
            status(fmu.getBooleanStatus, fmi2PendingStatus),
            status(fmu.getStringStatus, fmi2PendingStatus)]


def _run(built, model):
    log = Logger()
    fmu, vr = slave(built.dir(model), model, logger=log, init=False, enter=False)
    before = answers(fmu)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(3):
        fmu.doStep(k * 1e-3, 1e-3)
    after = answers(fmu)
    fmu.terminate()
    fmu.freeInstance()
    return before, after, log


def test_status_inquiries_alike_in_all_fmus(built):
    got = {m: _run(built, m) for m in MODELS}
    ref_before, ref_after, _ = got["TowedWheelNative"]
    d, f = (DISCARD, None), (OK, False)
    assert ref_before == [d, d, d, d, f, d, d]            # no time before initialisation
    assert ref_after == [d, (OK, 2e-3 + 1e-3), d, d, f, d, d]   # the master's clock t + h
    for m, (before, after, log) in got.items():
        assert before == ref_before, m
        assert after == ref_after, m
        assert log.has(DISCARD, "fmi2GetIntegerStatus", "cannot give"), m
        assert not any(st >= 3 for st, _ in log.messages), (m, log.messages)


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_discarded_step_then_terminated_and_last_time(built, model):
    """A rejected input: fmi2Discard, then fmi2Terminated true and fmi2LastSuccessfulTime
    the end of the last good step (fmpy's simulate_fmu stops there instead of retrying
    the step for ever); a good step clears it."""
    fmu, vr = slave(built.dir(model), model, start={"psidot0": -2.0})
    for k in range(5):
        fmu.doStep(k * 1e-3, 1e-3)
    fmu.setReal([vr["v_hitch_x"]], [math.nan])
    assert status(fmu.doStep, 5e-3, 1e-3)[0] == DISCARD
    assert fmu.getBooleanStatus(fmi2Terminated) is True
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == 4e-3 + 1e-3
    fmu.setReal([vr["v_hitch_x"]], [0.2978])
    fmu.doStep(5e-3, 1e-3)
    assert fmu.getBooleanStatus(fmi2Terminated) is False
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == 5e-3 + 1e-3
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_a_step_of_too_many_internal_steps_is_discard_with_the_state_kept(built, model):
    """A communication step beyond TW_MAX_STEPS_PER_DOSTEP = 1e9 internal steps (h =
    1e300 at point M never returned before the twentieth session): fmi2Discard naming h,
    the step count and the longest h, the state as before (psi, the time); the run then
    goes on with an ordinary step."""
    log = Logger()
    fmu, vr = slave(built.dir(model), model, start={"psidot0": -2.0}, logger=log)
    fmu.doStep(0.0, 1e-3)
    psi = fmu.getReal([vr["psi"]])
    assert status(fmu.doStep, 1e-3, 1e300)[0] == DISCARD
    assert log.has(DISCARD, "communication step h = 1e+300 s needs"), log.messages
    assert log.has(DISCARD, "at most 1e+09 in one doStep"), log.messages
    assert fmu.getReal([vr["psi"]]) == psi
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == 1e-3
    fmu.doStep(1e-3, 1e-2)                     # the state is whole: the run goes on
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(1.1e-2, abs=1e-15)
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_fmpy_simulate_stops_at_a_rejected_input(built, model):
    """fmpy.simulate_fmu with an input out of range from t = 3 ms: the run ends at the
    last successful time (before: the native FMU answered fmi2Terminated = false and
    fmpy retried the rejected step for ever)."""
    sig = np.array([(0.0, 0.3), (0.0025, 0.3), (0.003, -2000.0), (0.01, -2000.0)],
                   dtype=[("time", float), ("v_hitch_x", float)])
    # the instance with our own callbacks (tests/_fmi.py): simulate_fmu(logger=...) would
    # leave fmpy's process-wide logger slot pointing at a freed function for later runs
    log = Logger()
    fmu, _ = slave(built.dir(model), model, logger=log, init=False, enter=False)
    r = fmpy.simulate_fmu(built.dir(model), stop_time=0.01, output_interval=1e-3,
                          input=sig, output=["psi"], timeout=60, fmu_instance=fmu)
    fmu.freeInstance()
    assert log.has(DISCARD, "'v_hitch_x'"), log.messages
    assert 2e-3 <= r["time"][-1] <= 4e-3 and len(r) < 10


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_terminated_only_after_a_discard_and_cleared_by_a_set_state(built, model):
    """fmi2Terminated is the flag of a *rejected* step (FMI 2.0, 4.2.3: the slave asks the
    master to stop): a warning (a completed step, less accurate than asked: here the
    accuracy monitor with energy_tolerance = 1e-9) leaves it false; a rejected input
    leaves the state as it was (psi, W_slip and the last successful time bitwise) and
    sets it; fmi2SetFMUstate to a state before the rejection clears it (as a good step),
    and so does fmi2Reset."""
    log = Logger()
    fmu, vr = slave(built.dir(model), model, logger=log,
                    start={"psidot0": -2.0, "energy_tolerance": 1e-9})
    st = []
    for k in range(300):   # the raw call: fmpy's doStep drops a warning status
        st.append(fmu.fmi2DoStep(fmu.component, k * 1e-2, 1e-2, 1))
        if st[-1] == 1:
            break
    assert st[-1] == 1 and set(st) <= {0, 1}, st          # fmi2Warning: the step done
    assert fmu.getBooleanStatus(fmi2Terminated) is False
    t = len(st) * 1e-2
    saved = fmu.getFMUstate()
    before = fmu.getReal([vr["psi"], vr["W_slip"]])
    fmu.setReal([vr["v_hitch_x"]], [math.inf])
    assert status(fmu.doStep, t, 1e-2)[0] == DISCARD
    assert fmu.getBooleanStatus(fmi2Terminated) is True
    assert fmu.getReal([vr["psi"], vr["W_slip"]]) == before     # the state unchanged
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(t, rel=1e-12)
    fmu.setFMUstate(saved)
    assert fmu.getBooleanStatus(fmi2Terminated) is False
    fmu.freeFMUstate(saved)
    # and fmi2Reset clears it (the instance as instantiated: nothing was discarded); the
    # state set above restored the good input
    fmu.setReal([vr["v_hitch_x"]], [math.inf])
    assert status(fmu.doStep, t, 1e-2)[0] == DISCARD
    assert fmu.getBooleanStatus(fmi2Terminated) is True
    fmu.reset()
    assert fmu.getBooleanStatus(fmi2Terminated) is False
    fmu.freeInstance()


def _in_process_towed_wheel():
    """The pythonfmu slave class TowedWheel (fmu_src/TowedWheel.py) of this tree, imported
    in this process (no FMU build: the slave's own methods, behind the status adapter)."""
    spec = importlib.util.spec_from_file_location("_towedwheel_slave_under_test",
                                                  ROOT / "fmu_src" / "TowedWheel.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sl = mod.TowedWheel(instance_name="in_process")
    sl.setup_experiment(0.0)
    sl.enter_initialization_mode()
    sl.exit_initialization_mode()
    return sl


def test_pythonfmu_do_step_discard_for_a_rejected_input_error_for_a_failed_solver():
    """StatusSlave.do_step, the pythonfmu slaves' doStep (docs/architecture.md,
    "Failures"): a rejected input answers fmi2Discard (the state is kept: the importer may
    restore one and go on), a solver that had failed before answers fmi2Error (only a
    saved state helps); the verdict is read through STATUS_VR, as the status adapter
    reads it, and is cleared by the read."""
    sl = _in_process_towed_wheel()
    assert sl.do_step(0.0, 0.01) and sl.get_integer([STATUS_VR]) == [OK]
    good = sl.v_hitch_x
    sl.v_hitch_x = math.nan
    assert not sl.do_step(0.01, 0.01)
    assert sl.get_integer([STATUS_VR]) == [DISCARD]
    sl.v_hitch_x = good
    sl._driver.solver.status = "failed"
    assert not sl.do_step(0.01, 0.01)
    assert sl.get_integer([STATUS_VR]) == [ERROR]


@pytest.mark.parametrize("model", MODELS + ["TowingVehicleNative"])
@pytest.mark.parametrize("t", [math.nan, 5.0, 0.0])
def test_a_step_from_another_time_is_discard_in_every_fmu(built, model, t):
    """doStep's currentCommunicationPoint must be the FMU's time, the end of the last
    step (1e-9 relative): NaN, a jump ahead or a repeated step is fmi2Discard naming both
    times, the state and outputs kept, and the step from the right time goes on, in
    every FMU alike (the pythonfmu slaves: towedwheel.fmu_common.StatusSlave.do_step;
    the native ones: tw_fmu.c).  Found by probing (session probe20c): TowingCar,
    TowingVehicle and TowingVehicleNative ignored t and stepped on with fmi2OK."""
    fmu, vr = slave(built.dir(model), model)
    outs = [v for v, r in sorted(vr.items(), key=lambda kv: kv[1])
            if v in ("psi", "F_y", "M_z", "X", "Y", "r", "w")]
    try:
        for k in range(2):
            fmu.doStep(k * 1e-3, 1e-3)
        before = fmu.getReal([vr[o] for o in outs])
        assert status(fmu.doStep, t, 1e-3)[0] == DISCARD
        assert fmu._log.has(DISCARD, "does not match the FMU's time"), fmu._log.messages
        assert fmu.getBooleanStatus(fmi2Terminated) is True
        assert fmu.getReal([vr[o] for o in outs]) == before
        fmu.doStep(2e-3, 1e-3)
        assert fmu.getBooleanStatus(fmi2Terminated) is False
    finally:
        fmu.terminate()
        fmu.freeInstance()


VEHICLES = ["TowingCar", "TowingVehicle", "TowingVehicleNative"]


@pytest.mark.parametrize("model", VEHICLES)
def test_vehicle_inputs_declared_ranges_are_what_do_step_accepts(built, model):
    """The vehicles' inputs delta (the road wheels' steering angle) and a_cmd declare the
    ranges of the parameters delta0 and a_cmd0 ([-0.6, 0.6] rad, [-20, 20] m/s^2) in
    modelDescription.xml, and a doStep with the bound itself is fmi2OK, with the next
    double beyond it (or 30: degrees sent by mistake) fmi2Discard naming the input and
    the range, the outputs kept.  Before the twenty-first session the inputs declared no
    range and delta = 30 rad stepped on with fmi2OK (sin and cos wrap it into another
    steering angle); the parameters delta0, a_cmd0 had these ranges."""
    from fmpy import read_model_description
    md = read_model_description(str(built.dir(model)))
    decl = {v.name: (v.min, v.max) for v in md.modelVariables if v.causality == "input"}
    bounds = {"delta": (-0.6, 0.6), "a_cmd": (-20.0, 20.0)}
    names = [n for n in bounds if n in decl]
    assert names == (["delta"] if model == "TowingCar" else ["delta", "a_cmd"])
    for n in names:
        assert tuple(float(x) for x in decl[n]) == bounds[n]
    assert decl["F_hitch_y"] == (None, None)           # any finite force
    fmu, vr = slave(built.dir(model), model)
    outs = [vr[o] for o in ("Y_hitch", "delta_applied") if o in vr]
    t = 0.0
    try:
        for n in names:
            for edge in bounds[n]:
                beyond = math.nextafter(edge, math.copysign(math.inf, edge))
                for bad in (beyond, 30.0 if edge > 0 else -30.0):
                    fmu.setReal([vr[n]], [0.0])
                    fmu.doStep(t, 1e-3)
                    t += 1e-3
                    before = fmu.getReal(outs)
                    fmu.setReal([vr[n]], [bad])
                    assert status(fmu.doStep, t, 1e-3)[0] == DISCARD, (n, bad)
                    # the value as it is (one ulp beyond the bound is not printed as
                    # the bound: the shortest text that reads back to it)
                    shown = f"{bad:g}" if float(f"{bad:g}") == bad else repr(bad)
                    assert fmu._log.has(DISCARD, f"input '{n}' = {shown} is out of range",
                                        f"must be in [{bounds[n][0]:g}, {bounds[n][1]:g}]"), \
                        fmu._log.messages
                    assert fmu.getReal(outs) == before
                fmu.setReal([vr[n]], [edge])
                fmu.doStep(t, 1e-3)                    # the bound itself: fmi2OK
                t += 1e-3
    finally:
        fmu.terminate()
        fmu.freeInstance()
