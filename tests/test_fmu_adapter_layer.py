"""The FMU adapter layer against the FMI 2.0 standard's text (mut20d, twentieth session).

Each test pins one promise of ``towedwheel.fmu_common.StatusSlave`` (the life cycle and
statuses of the pythonfmu FMUs), of the TyreModels stepper
(``towedwheel.tyres.fmu_adapter``), of ``run_fmu`` or of ``params export`` that the
mutation list left open.  The compiled TowedWheelNative FMU runs the same checks where
the promise is the standard's, not the slave's: two implementations, one text.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, call_status, close, initialise, slave  # noqa: E402
from fmpy.fmi2 import fmi2LastSuccessfulTime  # noqa: E402

pytestmark = pytest.mark.fmu
OK, DISCARD, ERROR = 0, 2, 3
MODELS = ["TowedWheelNative", "TowedWheel"]



@pytest.mark.parametrize("model", MODELS)
def test_the_clock_starts_at_setup_experiments_start_time(built, model):
    """FMI 2.0, fmi2SetupExperiment: "startTime ... the fixed start time"; the first
    fmi2DoStep's currentCommunicationPoint is it, and fmi2LastSuccessfulTime after the
    step is startTime + h (exact: 2.5 and 2.5 + 2^-10 are binary numbers)."""
    fmu, vr = slave(built.dir(model), model, init=False, enter=False)
    fmu.setupExperiment(startTime=2.5)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = 2.0 ** -10
    assert call_status(fmu.doStep, 2.5, h) == OK, fmu._log.messages
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == 2.5 + h
    close(fmu)


@pytest.mark.parametrize("model", MODELS)
def test_a_discard_is_the_answer_of_its_own_call_only(built, model):
    """FMI 2.0 (2.1.3): a function's status is that of the call; a discarded doStep does
    not make the next fmi2DeSerializeFMUstate of a good state answer fmi2Discard."""
    fmu, vr = slave(built.dir(model), model, start={"psidot0": -2.0})
    fmu.doStep(0.0, 1e-3)
    blob = fmu.serializeFMUstate(fmu.getFMUstate())
    fmu.setReal([vr["v_hitch_x"]], [math.nan])
    assert call_status(fmu.doStep, 1e-3, 1e-3) == DISCARD
    st = fmu.deSerializeFMUstate(blob)            # raises on anything worse than warning
    fmu.setFMUstate(st)
    fmu.freeFMUstate(st)
    close(fmu)


@pytest.mark.parametrize("model", MODELS)
def test_do_step_after_terminate_is_an_error(built, model):
    """FMI 2.0 co-simulation state machine (4.2.4): after fmi2Terminate the slave is in
    state "terminated", where fmi2DoStep is not allowed (fmi2Error); fmi2Reset or
    fmi2FreeInstance follow."""
    log = Logger()
    fmu, vr = slave(built.dir(model), model, logger=log)
    fmu.doStep(0.0, 1e-3)
    fmu.terminate()
    assert call_status(fmu.doStep, 1e-3, 1e-3) == ERROR
    fmu.freeInstance()


def test_a_failed_initialisations_state_keeps_its_reason(built):
    """The state of an instance whose initialisation failed, set into a fresh instance
    (fmi2Reset), is that failed instance: the doStep refusal names the bad parameter as
    the original did (the slave's docstring: every later doStep answers fmi2Error)."""
    log = Logger()
    fmu, vr = slave(built.dir("TowedWheel"), "TowedWheel", logger=log, init=False)
    fmu.setReal([vr["k"]], [-1.0])
    assert call_status(fmu.exitInitializationMode) == ERROR
    blob = fmu.serializeFMUstate(fmu.getFMUstate())
    fmu.reset()
    st = fmu.deSerializeFMUstate(blob)
    fmu.setFMUstate(st)
    fmu.freeFMUstate(st)
    n = len(log.messages)
    assert call_status(fmu.doStep, 0.0, 1e-3) == ERROR
    refusal = [m for _, m in log.messages[n:] if "fmi2DoStep refused" in m]
    assert refusal and "'k'" in refusal[0] and "None" not in refusal[0], log.messages[n:]
    fmu.freeInstance()


def test_a_terminated_instance_refuses_a_state_of_other_parameters(built):
    """The slave's docstring: a state of an instance with other fixed parameters is
    refused (fmi2Error, previous state kept) once this instance is initialised; a
    terminated instance has been (FMI 2.0 allows fmi2SetFMUstate there)."""
    log = Logger()
    fmu, vr = slave(built.dir("TowedWheel"), "TowedWheel", logger=log,
                    start={"psidot0": -2.0})
    fmu.doStep(0.0, 1e-3)
    st = fmu.getFMUstate()
    fmu.reset()
    initialise(fmu, vr, {"psidot0": -2.0, "k": 1.5 * fmu.getReal([vr["k"]])[0]})
    fmu.terminate()
    assert call_status(fmu.setFMUstate, st) == ERROR
    assert log.has(ERROR, "other fixed parameters", "k (state"), log.messages
    fmu.freeFMUstate(st)
    fmu.freeInstance()


def _stepper(model="von_schlippe"):
    from towedwheel.params import load_params
    from towedwheel.tyres import MODELS
    from towedwheel.tyres.fmu_adapter import TyreStepper
    from conftest import PARAMS
    p = load_params(PARAMS / "table2_rig.toml").replace(v=0.6)
    return TyreStepper(MODELS[model](p), n_delay=10)


def test_tyre_stepper_delayed_inputs_of_a_ramp_are_the_ramp():
    """The module header: the inputs held over [t, t + h] are the kinematics at the
    midpoint t + h/2, and the delayed inputs are their cubic Lagrange interpolation,
    exact for a polynomial of degree <= 3.  A ramp v_y = c s sampled at the midpoints
    reads back as c (t_c - lag h_d) at every lag inside the history: 1e-12 of the
    ramp's scale (rounding only).  A sample at the step's end instead would read c h/2
    too low (1/80 of the scale here)."""
    from towedwheel.tyres.base import Kinematics
    st = _stepper()
    h, c = 0.37 * st.h_d, 0.05
    for k in range(40):
        st.do_step(st.t, h, Kinematics(u=0.6, v_y=c * (k + 0.5) * h, r=0.0))
    past = st._past
    past.t_c = st.t
    lags = np.linspace(1.0, 12.0, 23)                 # inside the stored samples
    want = c * (st.t - lags * st.h_d)
    got = past.kin(lags)["v_y"]
    assert np.max(np.abs(got - want)) <= 1e-12 * c * st.t
    assert abs(past.kin([4.0])["v_y"][0] - c * (st.t - 4.0 * st.h_d)) <= 1e-12 * c * st.t


@pytest.mark.parametrize("model", ["von_schlippe", "stretched_string"])
def test_tyre_stepper_initial_state_set_is_a_fresh_stepper(model):
    """Identity: the state of a fresh stepper, set into one that has stepped, makes it
    that fresh stepper: the same steps give bitwise the same forces and states (40 steps
    of half a delay sub-step: the delayed inputs reach back past the start, to the
    steady-rolling samples the first step lays down)."""
    from towedwheel.tyres.base import Kinematics
    kin = [Kinematics(u=0.6, v_y=0.01 * math.sin(0.3 * k), r=0.05 * math.cos(0.2 * k),
                      psi=0.02 * math.sin(0.3 * k + 0.4), y_c=0.002 * math.cos(0.2 * k),
                      ydot_c=0.004 * math.sin(0.2 * k))
           for k in range(40)]         # 20 delays: the steady-rolling samples are read
    fresh, used = _stepper(model), _stepper(model)
    s0 = used.get_state()
    h = 0.5 * fresh.h_d
    for k in range(7):
        used.do_step(used.t, h, kin[-1 - k])
    used.set_state(s0)
    for q in kin:
        a, b = fresh.do_step(fresh.t, h, q), used.do_step(used.t, h, q)
        assert (a.F_y, a.M_z) == (b.F_y, b.M_z)
        assert np.array_equal(fresh.z, used.z)


def test_params_export_name_of_too_many_utf8_bytes_is_one_line(tmp_path, capsys):
    """--name is at most 200 bytes in UTF-8 (the file STEM.json within the file system's
    255 bytes): 150 two-byte characters (300 bytes) are refused in one line, exit 2,
    nothing written (counted in characters they would pass and meet an OSError)."""
    from towedwheel.cli import main
    from conftest import PARAMS
    name = "\u00e9" * 150
    assert len(name) == 150 and len(name.encode()) == 300
    out = tmp_path / "o"
    try:
        rc = main(["params", "export", str(PARAMS / "table2_rig.toml"), "--format", "json",
                   "--out", str(out), "--name", name])
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, err
    assert "200 bytes" in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists() or list(out.iterdir()) == []
