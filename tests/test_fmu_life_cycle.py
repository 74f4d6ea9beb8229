"""What both towed-wheel FMUs promise an importer, tested on each (TowedWheelNative.fmu,
the compiled core under its own FMI wrapper; TowedWheel.fmu, pythonfmu over the same
core): FMU states that roll back and serialise bitwise (also into another process),
independent instances and reset, results independent of the communication step, and the
statuses of the FMI standard for bad inputs (fmi2Discard, state unchanged) and bad
parameters (fmi2Error at fmi2ExitInitializationMode, with a message; never fatal).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import (Logger, assert_init_error, close, initialise, run_steps,  # noqa: E402
                  set_values, slave)
from fmpy.fmi1 import FMICallException  # noqa: E402

from towedwheel.params import TowedWheelParams  # noqa: E402

pytestmark = pytest.mark.fmu
TESTS = Path(__file__).resolve().parent
M = TowedWheelParams()
MODELS = ["TowedWheelNative", "TowedWheel"]


@pytest.fixture(params=MODELS)
def fmu_dir(request, built):
    return built.dir(request.param)


def test_rollback_and_serialise_bitwise(fmu_dir):
    fmu, vr = slave(fmu_dir, start={"psidot0": -2.0})
    run_steps(fmu, vr, 0.0, 1.0, 1e-3)
    st = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(st)
    a = run_steps(fmu, vr, 1.0, 2.0, 1e-3)
    fmu.setFMUstate(st)
    b = run_steps(fmu, vr, 1.0, 2.0, 1e-3)
    st2 = fmu.deSerializeFMUstate(blob)
    fmu.setFMUstate(st2)
    c = run_steps(fmu, vr, 1.0, 2.0, 1e-3)
    assert np.array_equal(a, b) and np.array_equal(a, c)        # bitwise
    fmu.freeFMUstate(st)
    fmu.freeFMUstate(st2)
    close(fmu)


_CHILD = """
import sys, json
sys.path.insert(0, {tests!r})
from pathlib import Path
from _fmi import slave, run_steps, close
fmu, vr = slave({d!r}, init=False, enter=False)
st = fmu.deSerializeFMUstate(Path({blob!r}).read_bytes())
fmu.setFMUstate(st)
fmu.freeFMUstate(st)
rows = run_steps(fmu, vr, 1.0, 1.5, 1e-3)
close(fmu)
print(json.dumps(rows.tolist()))
"""


def test_serialised_state_continues_in_another_process(fmu_dir, tmp_path):
    fmu, vr = slave(fmu_dir, start={"psidot0": -2.0})
    run_steps(fmu, vr, 0.0, 1.0, 1e-3)
    st = fmu.getFMUstate()
    blob = tmp_path / "state.bin"
    blob.write_bytes(bytes(fmu.serializeFMUstate(st)))
    fmu.freeFMUstate(st)
    here = run_steps(fmu, vr, 1.0, 1.5, 1e-3)
    close(fmu)
    code = _CHILD.format(tests=str(TESTS), d=str(fmu_dir), blob=str(blob))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    there = np.array(json.loads(r.stdout.splitlines()[-1]))
    assert np.array_equal(here, there)                          # bitwise, across processes


def test_native_fmu_refuses_the_guid_of_another_build(built):
    """fmi2Instantiate with a GUID other than the binary's (a modelDescription.xml and a
    binary from different builds) returns no instance, logging why (FMI 2.0: the
    importer passes the GUID of the description it read; the FMU must check it); the
    description's own GUID instantiates."""
    from fmpy.fmi2 import FMU2Slave
    from fmpy.model_description import read_model_description
    d = built.dir("TowedWheelNative")
    md = read_model_description(d)
    other = "{00000000-0000-0000-0000-000000000000}"
    assert md.guid != other
    log = Logger()
    fmu = FMU2Slave(guid=other, unzipDirectory=d,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="other")
    with pytest.raises(Exception, match="[Ii]nstantiate"):
        fmu.instantiate(callbacks=log.cb, loggingOn=True)
    assert any("GUID" in m and other in m for _, m in log.messages), log.messages
    ok, _ = slave(d, init=False, enter=False)
    ok.freeInstance()


def test_several_instances_and_reset(fmu_dir):
    f1, vr = slave(fmu_dir, "one", start={"psidot0": -2.0})
    f2, _ = slave(fmu_dir, "two", start={"psidot0": -1.0, "sliding": False})
    # interleaved stepping must not mix the instances
    r1, r2 = [], []
    for i in range(300):
        f1.doStep(i * 1e-3, 1e-3)
        f2.doStep(i * 1e-3, 1e-3)
        r1.append(f1.getReal([vr["psi"]])[0])
        r2.append(f2.getReal([vr["psi"]])[0])
    g, _ = slave(fmu_dir, "alone", start={"psidot0": -2.0})
    alone = [(g.doStep(i * 1e-3, 1e-3), g.getReal([vr["psi"]])[0])[1] for i in range(300)]
    assert np.array_equal(r1, alone) and not np.array_equal(r1, r2)
    # reset: back to instantiated; the same run again
    f1.reset()
    initialise(f1, vr, {"psidot0": -2.0})
    again = [(f1.doStep(i * 1e-3, 1e-3), f1.getReal([vr["psi"]])[0])[1] for i in range(300)]
    assert np.array_equal(again, alone)
    close(f1, f2, g)


def test_result_independent_of_communication_step(fmu_dir):
    """Constant inputs: 1 ms, 10 ms and 0.5 s communication steps, same values (the
    internal grid does not depend on h; outputs are interpolated between its points)."""
    res = {}
    for h in (1e-3, 1e-2, 0.5):
        res[h] = fmpy.simulate_fmu(fmu_dir, stop_time=5.0, output_interval=h,
                                   start_values={"psidot0": -2.0}, output=["psi", "W_slip"])
    for h in (1e-3, 1e-2):
        idx = np.searchsorted(res[h]["time"], res[0.5]["time"] - 1e-9)
        for name in ("psi", "W_slip"):
            # 1e-12: the Hermite interpolation between the same grid points, rounding only
            assert np.max(np.abs(res[h][name][idx] - res[0.5][name])) < 1e-12


def test_tiny_and_large_steps(fmu_dir):
    fmu, vr = slave(fmu_dir, start={"psidot0": -2.0})
    run_steps(fmu, vr, 0.0, 1e-3, 1e-5)                         # h = 1e-5 s
    fmu.doStep(1e-3, 1.0)                                       # h = 1 s
    assert math.isfinite(fmu.getReal([vr["psi"]])[0])
    close(fmu)


@pytest.mark.parametrize("name,value", [("v_hitch_x", math.nan), ("v_hitch_x", -2000.0),
                                        ("v_hitch_y", math.inf), ("a_hitch_y", math.nan),
                                        ("a_hitch_x", math.nan), ("a_hitch_y", 2e6),
                                        ("a_hitch_x", -2e6)])
def test_bad_input_is_discarded_state_unchanged(fmu_dir, name, value):
    log = Logger()
    fmu, vr = slave(fmu_dir, logger=log, start={"psidot0": -2.0})
    run_steps(fmu, vr, 0.0, 0.1, 1e-3)
    st = fmu.getFMUstate()
    good = run_steps(fmu, vr, 0.1, 0.2, 1e-3)
    fmu.setFMUstate(st)
    before = fmu.getReal([vr["psi"], vr["W_slip"]])
    fmu.setReal([vr[name]], [value])
    with pytest.raises(FMICallException) as e:
        fmu.doStep(0.1, 1e-3)
    assert e.value.status == 2                                  # fmi2Discard, not fatal
    assert any(s == 2 and f"'{name}'" in m and "must be in" in m
               for s, m in log.messages), log.messages
    assert fmu.getReal([vr["psi"], vr["W_slip"]]) == before     # state unchanged
    fmu.setReal([vr[name]], [{"v_hitch_x": M.v}.get(name, 0.0)])  # the importer goes on
    again = run_steps(fmu, vr, 0.1, 0.2, 1e-3)
    assert np.array_equal(good, again)
    fmu.freeFMUstate(st)
    close(fmu)


@pytest.mark.parametrize("start,needle", [
    ({"k": 0.0}, "parameter 'k' = 0 is out of range"), ({"k": -5.0}, "'k'"),
    ({"mu_d": 1.5}, "'mu_d'"), ({"n": 5}, "'n'"), ({"J_A": math.nan}, "'J_A'"),
    ({"sigma": -0.1}, "'sigma'"), ({"sigma": 0.0}, "'sigma'"),
    ({"v_hitch_x": -2000.0}, "'v_hitch_x'"),
    ({"sliding_rule": "static"}, "'sliding_rule' = 'static' is not valid"),
    ({"scheme": "reference"}, "use TowedWheel.fmu")])   # only TowedWheel.fmu has it
def test_bad_parameter_is_error_at_exit_initialization(fmu_dir, start, needle):
    if start.get("scheme") == "reference" and "TowedWheelNative" not in str(fmu_dir):
        pytest.skip("TowedWheel.fmu runs the reference scheme")
    log = Logger()
    fmu, vr = slave(fmu_dir, logger=log, init=False, enter=False)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    set_values(fmu, vr, fmu._types, start)
    assert_init_error(fmu, log, needle)
    ok, vr = slave(fmu_dir, "ok", start={"psidot0": -2.0})      # the importer survives
    ok.doStep(0.0, 1e-3)
    assert math.isfinite(ok.getReal([vr["psi"]])[0])
    close(ok)


def test_libcosim_runs_the_fmu(fmu_dir, built, request):
    """OSP libcosim, a second importer, gives the native solver's trajectory."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    from towedwheel.cosim import native_zoh_run
    from towedwheel.nonlinear.options import SolverOptions
    from towedwheel.nonlinear.solver import make_solver

    model = request.node.callspec.params["fmu_dir"]
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=1_000_000)      # 1 ms
    idx = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(built.fmu(model)),
                                                         instance_name="tw"))
    vr = {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference
          for v in ex.slave_variables(idx)}
    ex.real_initial_value(idx, vr["psidot0"], -2.0)
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    obs.start_time_series(idx, vr["psi"], CosimVariableType.REAL)
    ex.simulate_until(target_time=2_000_000_000)                  # 2 s
    times, _, vals = obs.time_series_real_samples(idx, vr["psi"], from_step=1,
                                                    sample_count=2000)
    t = np.concatenate([[0.0], np.array(times) * 1e-9])
    assert t.size > 1000
    s = make_solver(M, SolverOptions(), psidot0=-2.0, v=M.v)
    ref = native_zoh_run(s, t, np.tile([M.v, 0.0, 0.0], (t.size, 1)))[1:, 0]
    # the same core under every wrapper: equal to rounding
    assert np.max(np.abs(np.array(vals) - ref)) < 1e-12           # rad
