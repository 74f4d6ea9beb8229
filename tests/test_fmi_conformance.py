"""FMI 2.0 statuses of the pythonfmu FMUs, through fmpy's FMU2Slave (issue 10).

The semantics (``towedwheel.fmu_common.StatusSlave`` behind the status adapter
``fmu_src/shim/pythonfmu_status.c``):
- a bad parameter: fmi2ExitInitializationMode answers fmi2Error with a message naming it;
- a fixed parameter set after initialisation: fmi2Error, message, value and model unchanged;
- doStep before initialisation: fmi2Error with a message saying what to call first;
- fmi2SetFMUstate with a state of another mesh/scheme (or corrupt): fmi2Error, the
  instance keeps its previous state;
- a bad input: fmi2Discard, logged, state unchanged (tests/test_fmu.py);
- never fmi2Fatal; error and warning messages reach the importer's logger without debug
  logging.
Statuses: 0 OK, 1 warning, 2 discard, 3 error, 4 fatal.
"""

import subprocess
import sys
import math
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.model_description import read_model_description  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
ERROR, DISCARD = 3, 2


@pytest.fixture(scope="module")
def dirs(built):
    out = {m: built.dir(m) for m in ("TowedWheel", "TowingCar", "TyreModels")}
    out["TowedWheel.fmu"] = str(built.fmu("TowedWheel"))
    return out


class Slave:
    """An FMU2Slave with its value references, types and a message log."""

    def __init__(self, d, name="i", logging_on=False):
        self.md = read_model_description(d)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.typ = {v.name: v.type for v in self.md.modelVariables}
        self.log = Logger()
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=d,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=self.log.cb, loggingOn=logging_on)

    def status(self, fname, *args):
        try:
            getattr(self.fmu, fname)(*args)
        except FMICallException as e:
            return e.status
        return 0

    def set(self, name, value):
        t = self.typ[name]
        f = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean",
             "String": "setString"}[t]
        return self.status(f, [self.vr[name]], [value])

    def get(self, name):
        t = self.typ[name]
        f = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
             "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[t]
        return f([self.vr[name]])[0]

    def init(self, **start):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for k, v in start.items():
            assert self.set(k, v) == 0, self.log.messages
        return self.status("exitInitializationMode")

    def run(self, i0, n, h=1e-3, names=("psi", "psidot", "q_L")):
        """Steps i0 .. i0 + n - 1 of size h (communication points (i0 + i) h)."""
        rows = []
        for i in range(i0, i0 + n):
            self.fmu.doStep(currentCommunicationPoint=i * h, communicationStepSize=h)
            rows.append(self.fmu.getReal([self.vr[k] for k in names]))
        return np.array(rows)

    def free(self):
        self.fmu.freeInstance()


# -- bad parameters: fmi2Error at exitInitializationMode ------------------------------
@pytest.mark.parametrize("start,needle", [({"k": -1.0}, "'k'"),
                                          ({"mu_d": 1.5, "mu_s": 1.0}, "mu_d"),
                                          ({"a": 0.0}, "'a'"), ({"scheme": "foo"}, "scheme"),
                                          ({"k": math.nan}, "'k'"),
                                          ({"sliding_rule": "foo"}, "sliding_rule")])
def test_bad_parameter_is_error_at_initialisation(dirs, start, needle):
    s = Slave(dirs["TowedWheel"])
    assert s.init(**start) == ERROR                  # exact status, not fatal (4)
    assert s.log.has(ERROR, "cannot initialise", needle), s.log.messages
    # the message arrived although the importer did not switch debug logging on
    assert s.status("doStep", 0.0, 1e-3) == ERROR    # every later step: error, no physics
    assert s.log.has(ERROR, "fmi2DoStep refused", "initialisation failed", "fmi2Reset")
    # fmi2Reset, valid parameters: the instance runs
    assert s.status("reset") == 0
    assert s.init(psidot0=-2.0) == 0
    assert math.isfinite(s.run(0, 5)[-1, 0])
    s.free()


@pytest.mark.parametrize("model,start,needle", [("TowingCar", {"m_car": -1.0}, "m_car"),
                                                ("TyreModels", {"model": "magic"}, "model")])
def test_bad_parameter_is_error_in_every_fmu(dirs, model, start, needle):
    s = Slave(dirs[model])
    assert s.init(**start) == ERROR
    assert s.log.has(ERROR, needle), s.log.messages
    s.free()


# -- fixed parameters after initialisation ---------------------------------------------
@pytest.mark.parametrize("name,value", [("k", 1000.0), ("n", 50), ("psidot0", 0.0),
                                        ("scheme", "reference"), ("sliding", False)])
def test_fixed_parameter_after_initialisation_refused(dirs, name, value):
    ref = Slave(dirs["TowedWheel"], "ref")
    assert ref.init() == 0
    expect = ref.run(0, 40)
    s = Slave(dirs["TowedWheel"], "s")
    assert s.init() == 0
    s.run(0, 20)
    before = s.get(name)
    assert s.set(name, value) == ERROR
    assert s.log.has(ERROR, name, "fixed parameter", "unchanged"), s.log.messages
    assert s.get(name) == before                     # the value reads back unchanged
    got = s.run(20, 20)
    assert np.array_equal(got, expect[20:])          # and the model is unchanged (bitwise)
    ref.free()
    s.free()


def test_inputs_and_fixed_parameters_before_initialisation_accepted(dirs):
    s = Slave(dirs["TowedWheel"])
    s.fmu.setupExperiment(startTime=0.0)
    assert s.set("k", 60000.0) == 0                  # instantiated mode: allowed
    s.fmu.enterInitializationMode()
    assert s.set("n", 50) == 0                       # initialisation mode: allowed
    assert s.status("exitInitializationMode") == 0
    assert s.set("v_hitch_x", 0.3) == 0                      # an input: allowed while stepping
    assert s.get("k") == 60000.0 and s.get("n") == 50
    s.free()


@pytest.mark.parametrize("model,name,value", [("TowingCar", "U", 1.0),
                                              ("TyreModels", "k", 1.0)])
def test_fixed_parameter_refused_in_every_fmu(dirs, model, name, value):
    s = Slave(dirs[model])
    assert s.init() == 0
    before = s.get(name)
    assert s.set(name, value) == ERROR
    assert s.get(name) == before
    assert s.log.has(ERROR, name, "fixed parameter")
    s.free()


# -- calls out of order ----------------------------------------------------------------
@pytest.mark.parametrize("model", ["TowedWheel", "TowingCar", "TyreModels"])
def test_do_step_before_initialisation_is_error(dirs, model):
    s = Slave(dirs[model])
    assert s.status("doStep", 0.0, 1e-3) == ERROR
    assert s.log.has(ERROR, "fmi2DoStep refused",
                     "call fmi2EnterInitializationMode and fmi2ExitInitializationMode first")
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert s.status("doStep", 0.0, 1e-3) == ERROR
    assert s.log.has(ERROR, "call fmi2ExitInitializationMode first")
    assert s.status("exitInitializationMode") == 0   # the instance is still usable
    assert s.status("doStep", 0.0, 1e-3) == 0
    s.free()


def test_exit_initialisation_without_enter_is_error(dirs):
    s = Slave(dirs["TowedWheel"])
    s.fmu.setupExperiment(startTime=0.0)
    assert s.status("exitInitializationMode") == ERROR
    assert s.log.has(ERROR, "call fmi2EnterInitializationMode first")
    s.free()


# -- FMU state of another instance ---------------------------------------------------------
@pytest.mark.parametrize("other", [{"n": 50}, {"scheme": "reference"}, {"sliding": False}])
def test_set_state_of_other_mesh_or_scheme_refused(dirs, other):
    a = Slave(dirs["TowedWheel"], "a")
    assert a.init() == 0
    a.run(0, 30)
    b = Slave(dirs["TowedWheel"], "b")
    assert b.init(**other) == 0
    b.run(0, 10)
    foreign = b.fmu.getFMUstate()
    keep = a.fmu.getFMUstate()
    expect = a.run(30, 20)
    a.fmu.setFMUstate(keep)
    assert a.status("setFMUstate", foreign) == ERROR
    name = next(iter(other))
    assert a.log.has(ERROR, "fmi2SetFMUstate refused", name, "keeps its previous state")
    got = a.run(30, 20)                           # a continues from its own state
    assert np.array_equal(got, expect)
    for f, st in ((a, keep), (b, foreign)):
        f.fmu.freeFMUstate(st)
    a.free()
    b.free()


def test_corrupt_serialised_state_refused_not_fatal(dirs):
    s = Slave(dirs["TowedWheel"])
    assert s.init() == 0
    s.run(0, 10)
    keep = s.fmu.getFMUstate()
    expect = s.run(10, 10)
    s.fmu.setFMUstate(keep)
    bad = s.fmu.deSerializeFMUstate(b"{not json")    # the blob is kept, not parsed away
    assert s.status("setFMUstate", bad) == ERROR
    assert s.log.has(ERROR, "not a serialised FMU state")
    assert np.array_equal(s.run(10, 10), expect)
    s.fmu.freeFMUstate(bad)
    s.fmu.freeFMUstate(keep)
    s.free()


# -- messages reach the user -----------------------------------------------------------
def test_messages_reach_fmpy_without_debug_logging(dirs):
    """simulate_fmu with a bad start value of the input v_hitch_x (debug logging off):
    fmpy raises with the status and its logger received the reason, naming the input and
    its range."""
    from towedwheel.importer import restore_fmpy_logger
    got = []
    try:
        with pytest.raises(FMICallException) as e:
            fmpy.simulate_fmu(dirs["TowedWheel"], stop_time=0.01, output_interval=1e-3,
                              start_values={"v_hitch_x": -2000.0},
                              logger=lambda env, inst, st, cat, msg: got.append((st, msg)))
    finally:
        restore_fmpy_logger()     # fmpy's proxy would keep pointing at the freed lambda
    assert e.value.status == ERROR                   # the model cannot start out of range
    assert any(st == ERROR and b"'v_hitch_x'" in msg and b"[-150, 150]" in msg
               for st, msg in got), got


def test_default_logger_survives_restoring_the_slot(built):
    """After a run with its own logger and restore_fmpy_logger (twice, as the suite's
    fixture does), a run with fmpy's default callbacks whose FMU logs a warning prints it
    and exits 0: the slot points at a live thunk (before the fix it pointed at a freed
    one and the process died with SIGSEGV).  In a plain subprocess, so a crash is an
    exit code and not the end of the suite."""
    code = (
        "import fmpy\n"
        "from towedwheel.importer import restore_fmpy_logger\n"
        "fmu = %r\n"
        "try:\n"
        "    fmpy.simulate_fmu(fmu, stop_time=0.01, output_interval=1e-3,\n"
        "        start_values={'v_hitch_x': -2000.0}, logger=lambda *a: None)\n"
        "except Exception:\n"
        "    pass\n"
        "restore_fmpy_logger(); restore_fmpy_logger()\n"
        "r = fmpy.simulate_fmu(fmu, stop_time=0.1, output_interval=0.01,\n"
        "    start_values={'energy_tolerance': 1e-12})\n"
        "print('rows', len(r))\n" % built.dir("TowedWheelNative"))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, (p.returncode, p.stderr[-2000:])
    assert "[WARNING]" in p.stdout and "energy_tolerance" in p.stdout, p.stdout
    assert "rows 11" in p.stdout, p.stdout


def test_ok_messages_only_with_debug_logging(dirs):
    quiet = Slave(dirs["TowedWheel"], "quiet", logging_on=False)
    loud = Slave(dirs["TowedWheel"], "loud", logging_on=True)
    for s in (quiet, loud):
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
        s.fmu.setReal([s.vr["v_hitch_x"]], [math.nan])
        assert s.status("doStep", 0.0, 1e-3) == DISCARD
        assert s.log.has(DISCARD, "'v_hitch_x'")     # warnings and worse: always
    quiet.free()
    loud.free()


# -- default experiment: the paper's Fig. 5 case ------------------------------------------
def test_default_experiment_is_fig5_with_sliding(dirs):
    md = read_model_description(dirs["TowedWheel"])
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 20.0, 1e-3)
    start = {v.name: v.start for v in md.modelVariables}
    assert float(start["psidot0"]) == -2.0 and start["sliding"] == "true"
    assert float(start["v_hitch_x"]) == 0.2978 and float(start["l"]) == 0.1975   # Table 1, M
    r = fmpy.simulate_fmu(dirs["TowedWheel"], stop_time=1.0, output=["psi", "W_slip"])
    ref = fmpy.simulate_fmu(dirs["TowedWheel"], stop_time=1.0, output=["psi", "W_slip"],
                            start_values={"psidot0": -2.0, "sliding": True})
    assert np.array_equal(r["psi"], ref["psi"])      # the defaults are that case, bitwise
    assert np.max(np.abs(r["psi"])) > 1e-3           # not the all-zero equilibrium
    assert r["W_slip"][-1] > 0.0                     # and it slides


# -- the project's own importers report the FMU's messages ------------------------------
def test_scenario_runner_reports_fmu_errors(dirs):
    from towedwheel.params import TowedWheelParams
    from towedwheel.importer import FmuError
    from towedwheel.scenarios.fmu_runner import run_fmu

    # a hitch velocity out of range (fmpy interpolates it linearly: below -150 m/s from
    # t = 2.5 ms, so the step from 3 ms is rejected): fmpy alone stops quietly there
    inputs = np.array([[0.0, 0.3, 0.0, 0.0], [0.005, -300.0, 0.0, 0.0],
                       [0.01, -300.0, 0.0, 0.0]])
    with pytest.raises(FmuError) as e:
        run_fmu(dirs["TowedWheel"], TowedWheelParams(), t_end=0.01, h=1e-3, inputs=inputs)
    msg = str(e.value)
    assert "stopped at t = 0.003 s of 0.01 s" in msg and "'v_hitch_x'" in msg and "[-150, 150]" in msg
    # the last step alone rejected (the input out of range from t = 9 ms: the step from
    # 9 ms to 10 ms): a run one communication step short is reported too, not taken for
    # a complete one
    inputs = np.array([[0.0, 0.3, 0.0, 0.0], [0.0085, 0.3, 0.0, 0.0],
                       [0.009, -300.0, 0.0, 0.0], [0.01, -300.0, 0.0, 0.0]])
    with pytest.raises(FmuError) as e:
        run_fmu(dirs["TowedWheel"], TowedWheelParams(), t_end=0.01, h=1e-3, inputs=inputs)
    assert "stopped at t = 0.009 s of 0.01 s" in str(e.value)
    with pytest.raises(FmuError) as e:
        run_fmu(dirs["TowedWheel"], TowedWheelParams(), t_end=0.01, h=1e-3, dt=-1.0)
    assert "status 3" in str(e.value) and "'dt'" in str(e.value)


def test_master_reports_fmu_errors(dirs, built):
    from towedwheel.master import run_master
    from towedwheel.importer import FmuError
    from towedwheel.scenarios.vehicle import VehicleLaneChangeSettings, system_for

    d = Path(dirs["TowedWheel.fmu"]).parent
    car = built.fmu("TowingVehicle")             # the vehicle of the lane change
    sysm = system_for(0.6, VehicleLaneChangeSettings(), fmu=d / "TowedWheel.fmu",
                      car_fmu=car, h=1e-3)
    with pytest.raises(FmuError) as e:
        run_master(sysm, 0.01, initial_overrides={"trailer": {"mu_d": 2.0}})
    assert "trailer FMU" in str(e.value) and "mu_d" in str(e.value)
