"""fmi3/TowedWheelNative.fmu: the same C core under an FMI 3.0 wrapper (issue 21, item 1).

Against the FMI 2.0 TowedWheelNative.fmu (the same core through the shared wrapper code
tw_fmu.c: bitwise equal outputs over a sliding run with hitch inputs), the core itself
(the array output q is the core's q, bitwise), fmpy's validation, the FMI 3.0 statuses
(the FMI 2.0 FMU's), the structural parameter n, the FMU state and ecos (which reads
FMI 3.0).
"""

import math
import subprocess
import sys

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger3, ramp_lane_change, set_values3, slave, slave3  # noqa: E402
from conftest import FMI3  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.model_description import read_model_description  # noqa: E402

pytestmark = pytest.mark.fmu
ERROR, DISCARD = 3, 2


@pytest.fixture(scope="module")
def fmu3(built):
    return built.fmu(FMI3)


@pytest.fixture(scope="module")
def dir3(built):
    return built.dir(FMI3)


def test_fmpy_validate_clean(fmu3):
    r = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu3)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr


def test_same_variables_as_fmi2(fmu3, built):
    """Every FMI 2.0 variable with the same name, value reference, unit, range, start
    and description (n a UInt64); q an array on its own output grid of the structural
    parameter nq (issue 25: the importer's array size does not follow the mesh)."""
    a = read_model_description(str(built.fmu("TowedWheelNative")))
    b = read_model_description(str(fmu3))
    assert b.fmiVersion == "3.0" and b.guid == a.guid
    assert b.coSimulation.canGetAndSetFMUstate and b.coSimulation.canSerializeFMUstate
    by = {v.name: v for v in b.modelVariables}
    types = {"Real": "Float64", "Integer": "UInt64", "Boolean": "Boolean", "String": "String"}
    for va in a.modelVariables:
        vb = by[va.name]
        assert vb.valueReference == va.valueReference and vb.type == types[va.type], va.name
        for attr in ("unit", "description", "variability") + (
                () if va.name == "n" else ("min", "max")):   # fmpy reads no UInt64 min/max
            assert getattr(vb, attr) == getattr(va, attr), (va.name, attr)
        assert vb.causality == va.causality
        if va.start is not None:
            assert str(vb.start).lower() == str(va.start).lower(), va.name
    q = by["q"]
    assert q.causality == "output" and q.type == "Float64" and q.unit == "m"
    assert [d.variable.name for d in q.dimensions] == ["nq"]
    assert by["nq"].causality == "structuralParameter" and by["nq"].type == "UInt64"
    assert int(by["nq"].start) == 101
    assert by["time"].causality == "independent"
    import xml.etree.ElementTree as ET
    import zipfile
    with zipfile.ZipFile(fmu3) as z:
        n = ET.fromstring(z.read("modelDescription.xml")).find(".//UInt64[@name='n']")
    n2 = next(v for v in a.modelVariables if v.name == "n")
    assert (n.get("min"), n.get("max"), n.get("variability")) == (n2.min, n2.max, "fixed")
    assert set(by) == {v.name for v in a.modelVariables} | {"q", "time", "nq"}


def _inputs(t):
    u = ramp_lane_change(t)
    return np.array(list(zip(t, u[:, 0], u[:, 1], u[:, 2])),
                    dtype=[("time", float), ("v_hitch_x", float), ("v_hitch_y", float),
                           ("a_hitch_y", float)])


def test_fmpy_simulate_equals_fmi2_bitwise(dir3, built):
    """fmpy.simulate_fmu, 8 s at M with sliding, the speed ramp and the hitch lane change
    (inputs v_hitch_x, v_hitch_y, a_hitch_y), 1 ms: every output the two FMUs share,
    bitwise (measured: max |difference| 0 for all 36 outputs)."""
    h = 1e-3
    t = np.round(np.arange(0.0, 8.0 + h / 2, h), 12)
    md = read_model_description(built.dir("TowedWheelNative"))
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    kw = dict(stop_time=8.0, output_interval=h, input=_inputs(t),
              start_values={"psidot0": -2.0}, output=names)
    r2 = fmpy.simulate_fmu(built.dir("TowedWheelNative"), **kw)
    r3 = fmpy.simulate_fmu(dir3, **kw)
    assert r3.size == r2.size == t.size
    assert np.array_equal(r2["time"], r3["time"])
    diff = {n: float(np.max(np.abs(r2[n] - r3[n]))) for n in names}
    print("FMI 3.0 vs FMI 2.0, max |difference| per output:", max(diff.values()))
    for n in names:
        assert np.array_equal(r2[n], r3[n]), (n, diff[n])
    assert np.max(r2["W_slip"]) > 1.0 and np.max(np.abs(r2["F_hitch_y"])) > 1.0   # slid, moved


def test_q_array_is_the_cores_q(dir3):
    """The array output q after every doStep is the core's q (its state at the grid
    point the step ended on), over the lane change with sliding, against the same core
    stepped by towedwheel's CoSimDriver (ctypes): bitwise where the output grid is the
    mesh (nq = n, n = 41), and linear between the nodes otherwise (the default nq = 101 on
    the rule's mesh, and nq = 21 on n = 41: every other node, bitwise)."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear.options import SolverOptions
    from towedwheel.nonlinear.solver import make_solver
    from towedwheel.params import TowedWheelParams

    h = 1e-3
    t = np.round(np.arange(0.0, 6.0 + h / 2, h), 12)
    u = ramp_lane_change(t)
    for n, nq in ((41, 41), (41, 21), (0, None)):
        fmu, vr = slave3(dir3, start={"psidot0": -2.0}, n=n or None, nq=nq)
        solver = make_solver(TowedWheelParams(), SolverOptions(n=n), psidot0=-2.0,
                             v=float(u[0, 0]), w=float(u[0, 1]), wdot=float(u[0, 2]))
        drv = CoSimDriver(solver, 0.0)
        m = nq or 101
        assert fmu.getUInt64([vr["nq"]]) == [m]
        x, xm = np.linspace(-1.0, 1.0, m), np.linspace(-1.0, 1.0, solver.n)
        for k in range(t.size - 1):
            fmu.setFloat64([vr["v_hitch_x"], vr["v_hitch_y"], vr["a_hitch_y"]], list(u[k]))
            fmu.doStep(k * h, h)
            drv.do_step(k * h, h, v=u[k, 0], w=u[k, 1], wdot=u[k, 2])
            if k % 97 == 0 or k == t.size - 2:
                q = np.array(fmu.getFloat64([vr["q"]], nValues=m))
                if nq is not None:
                    assert np.array_equal(q, solver.y[2:][::(solver.n - 1) // (m - 1)]), (n, k)
                else:     # linear interpolation: 1e-15 m, the rounding of the positions
                    assert np.allclose(q, np.interp(x, xm, solver.y[2:]), rtol=0, atol=1e-15)
                assert fmu.getFloat64([vr["psi"]]) == [drv.value("psi")]
        assert np.max(np.abs(q)) > 1e-4                          # a deformed patch (m)
        # and the samples q_p00, q_p10 of the patch edges are its end nodes' values
        fmu.terminate()
        fmu.freeInstance()


def test_structural_parameter_nq(dir3):
    log = Logger3()
    fmu, vr = slave3(dir3, logger=log, init=False)
    # not in Instantiated (FMI 3.0: structural parameters in Configuration Mode only)
    with pytest.raises(FMICallException) as e:
        fmu.setUInt64([vr["nq"]], [40])
    assert e.value.status == ERROR and log.has(ERROR, "structural parameter", "Configuration")
    fmu.enterConfigurationMode()
    with pytest.raises(FMICallException) as e:
        fmu.setUInt64([vr["nq"]], [1])                     # checked at the set
    assert e.value.status == ERROR and log.has(ERROR, "'nq' = 1 is out of range")
    with pytest.raises(FMICallException) as e:
        fmu.setFloat64([vr["k"]], [1e5])                   # only nq in Configuration Mode
    assert e.value.status == ERROR
    fmu.setUInt64([vr["nq"]], [12])
    fmu.exitConfigurationMode()
    assert len(fmu.getFloat64([vr["q"]], nValues=12)) == 12   # zeros before initialisation
    with pytest.raises(FMICallException):
        fmu.getFloat64([vr["q"]], nValues=150)                # nValues must be nq
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)
    assert len(fmu.getFloat64([vr["q"], vr["psi"]], nValues=13)) == 13
    with pytest.raises(FMICallException):
        fmu.enterConfigurationMode()                       # nq is fixed after that
    # the message names the structural parameters (before: "n", which is not one)
    assert log.has(ERROR, "structural parameters are fixed")
    fmu.terminate()
    fmu.freeInstance()


def test_statuses_as_fmi2(dir3):
    """A bad input: fmi3Discard, logged, state unchanged; a bad parameter: fmi3Error at
    fmi3ExitInitializationMode and doStep after it; a fixed parameter after
    initialisation: fmi3Error; doStep before initialisation: fmi3Error naming what to
    call first; never fatal."""
    log = Logger3()
    fmu, vr = slave3(dir3, logger=log, start={"psidot0": -2.0})
    for k in range(50):
        fmu.doStep(k * 1e-3, 1e-3)
    before = fmu.getFloat64([vr["psi"], vr["W_slip"]])
    fmu.setFloat64([vr["v_hitch_x"]], [math.nan])
    with pytest.raises(FMICallException) as e:
        fmu.doStep(0.05, 1e-3)
    assert e.value.status == DISCARD and log.has(DISCARD, "'v_hitch_x'", "must be in")
    assert fmu.getFloat64([vr["psi"], vr["W_slip"]]) == before
    with pytest.raises(FMICallException) as e:
        fmu.setFloat64([vr["k"]], [1.0])
    assert e.value.status == ERROR and log.has(ERROR, "parameter 'k' is fixed")
    fmu.terminate()
    fmu.freeInstance()
    log = Logger3()
    bad, vr = slave3(dir3, logger=log, init=False)
    with pytest.raises(FMICallException) as e:
        bad.doStep(0.0, 1e-3)
    assert e.value.status == ERROR and log.has(ERROR, "fmi3ExitInitializationMode first")
    bad.enterInitializationMode(startTime=0.0)
    set_values3(bad, vr, {"mu_d": 1.5})
    with pytest.raises(FMICallException) as e:
        bad.exitInitializationMode()
    assert e.value.status == ERROR and log.has(ERROR, "'mu_d'")
    with pytest.raises(FMICallException) as e:
        bad.doStep(0.0, 1e-3)
    assert e.value.status == ERROR
    bad.freeInstance()             # not fmi3Terminate: the instance was never initialised


def test_state_rollback_serialise_and_refusals(dir3, built):
    """Get/set and serialised FMU states bitwise; a corrupted or foreign state is
    fmi3Error with the previous state kept; the serialised bytes are the FMI 2.0 FMU's
    format (a state moves between the two FMUs)."""
    log = Logger3()
    fmu, vr = slave3(dir3, logger=log, start={"psidot0": -2.0})
    out = [vr["psi"], vr["W_slip"], vr["q"]]

    def run(k0, k1):
        rows = []
        for k in range(k0, k1):
            fmu.doStep(k * 1e-3, 1e-3)
            rows.append(fmu.getFloat64(out, nValues=103))
        return np.array(rows)

    run(0, 500)
    st = fmu.getFMUState()
    blob = fmu.serializeFMUState(st)
    a = run(500, 700)
    fmu.setFMUState(st)
    assert np.array_equal(run(500, 700), a)
    st2 = fmu.deserializeFMUState(blob)
    fmu.setFMUState(st2)
    assert np.array_equal(run(500, 700), a)
    m = len(blob) // 2                                          # a bit of the core's state
    for bad in (blob[:-1], blob[:m] + bytes([blob[m] ^ 4]) + blob[m + 1:]):
        with pytest.raises(FMICallException) as e:
            fmu.deserializeFMUState(bad)
        assert e.value.status == ERROR
    assert log.has(ERROR, "truncated") and log.has(ERROR, "checksum")
    # a foreign state: another n
    other, _ = slave3(dir3, "other", start={"psidot0": -2.0}, n=40)
    other.doStep(0.0, 1e-3)
    foreign = other.getFMUState()
    fmu.setFMUState(st)
    with pytest.raises(FMICallException) as e:
        fmu.setFMUState(foreign)
    assert e.value.status == ERROR and log.has(ERROR, "n = 40", "previous state kept")
    assert np.array_equal(run(500, 700), a)                   # previous state kept
    # the FMI 2.0 FMU's serialised state continues here, bitwise
    f2, vr2 = slave(built.dir("TowedWheelNative"), start={"psidot0": -2.0})
    for k in range(500):
        f2.doStep(k * 1e-3, 1e-3)
    s2 = f2.getFMUstate()
    blob2 = bytes(f2.serializeFMUstate(s2))
    assert blob2 == blob                                       # the same bytes
    f2.freeFMUstate(s2)
    f2.terminate()
    f2.freeInstance()
    fmu.freeFMUState(st)
    fmu.freeFMUState(st2)
    other.freeFMUState(foreign)
    for f in (fmu, other):
        f.terminate()
        f.freeInstance()


def test_ecos_runs_the_fmi3_fmu(fmu3, dir3):
    """NTNU's ecos reads FMI 3.0 (ecospy 0.7.2): the FMI 3.0 FMU alone, 5 s at M with
    sliding, against fmpy's run of it.  Tolerance 1e-12 rad: the same core, but ecos's
    clock is the sum of its steps, so the outputs are interpolated an ulp or so off the
    times k h (measured 9.8e-14 rad over 5 s).  ecos prints 'Function "fmi3GetVersion" is
    not provided by this FMU.' while it loads any FMI 3.0 FMU (fmi4c, the loader inside
    ecos, calls a placeholder before it has resolved the binary's functions; the binary
    exports fmi3GetVersion)."""
    from _tools import require_module
    require_module("ecospy", "ecospy 0.7.2 (NTNU's ecos; needs libtbb12)")
    from pathlib import Path
    from towedwheel.master import run_ecos
    from towedwheel.system import SystemStructure
    system = SystemStructure(base_step=1e-3, start_time=0.0, simulators={"tw": Path(fmu3)},
                             initial={"tw": {"psidot0": -2.0}})
    e = run_ecos(system, 5.0, record={"tw": ["psi", "W_slip"]})
    r = fmpy.simulate_fmu(dir3, stop_time=5.0, output_interval=1e-3,
                          start_values={"psidot0": -2.0}, output=["psi", "W_slip"])
    assert e["time"].size == r.size
    d = float(np.max(np.abs(e["tw.psi"] - r["psi"])))
    print("ecos vs fmpy, FMI 3.0 FMU, 5 s: max |delta psi|", d)
    assert d < 1e-12 and r["W_slip"][-1] > 1.0


def test_the_fmi3_vehicle_system_in_each_master(fmu3, built):
    """The vehicle system with both native FMUs as FMI 3.0 (the car and the trailer of
    the SSP archive): ecos runs it with the FMI 2.0 system's trajectory (1e-9 rad, the
    engines' documented agreement; measured 4.6e-14 rad over 10 s at 5 ms); run_master
    (fmpy's FMI 2.0 slaves) and libcosim (no FMI 3.0) refuse it, a ParameterError naming
    the component; a string for the trailer's Float64 l and 20.5 for its UInt64 n are
    ParameterErrors naming them in ecos.  Before the probe24f session run_master failed
    in fmpy ("Cannot find shared library ...") and libcosim with "Unable to create
    execution from path", and ecos ran l = '0.4m' and n = 20.5 at the FMU's defaults
    with a warning of its own (_initialises checks FMI 2.0 FMUs only)."""
    from _tools import require_module
    require_module("ecospy", "ecospy 0.7.2 (NTNU's ecos; needs libtbb12)")
    from conftest import CAR, CAR3
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.params import ParameterError
    from towedwheel.system import read_osp, with_overrides
    from pathlib import Path
    osp = read_osp(Path(__file__).resolve().parents[1] / "scenarios" / "vehicle"
                   / "OspSystemStructure.xml")
    two = with_overrides(osp, None, 5e-3)
    two.simulators = {"car": built.fmu(CAR), "trailer": built.fmu("TowedWheelNative")}
    three = with_overrides(osp, None, 5e-3)
    three.simulators = {"car": built.fmu(CAR3), "trailer": fmu3}
    rec = {"trailer": ["psi", "F_hitch_y"], "car": ["psi_c"]}
    ref, got = run_master(two, 2.0, record=rec), run_ecos(three, 2.0, record=rec)
    assert np.abs(got["trailer.psi"] - ref["trailer.psi"]).max() < 1e-9
    for run, engine in ((run_master, "run_master"), (run_libcosim_isolated, "libcosim")):
        with pytest.raises(ParameterError, match=f"component 'car': .* is an FMI 3.0 FMU; "
                                                 f"{engine} runs FMI 2.0 FMUs only"):
            run(three, 0.01, record=rec)
    for values, said in (({"l": "0.4m"}, r"trailer\.l = '0\.4m' is not a number"),
                         ({"n": 20.5}, r"trailer\.n = 20\.5 is not an integer")):
        with pytest.raises(ParameterError, match=said):
            run_ecos(with_overrides(three, {"trailer": values}), 0.01, record=rec)


def test_do_step_flags_and_last_successful_time(dir3):
    """fmi3DoStep's returned arguments (FMI 3.0, 4.2.1): after a good step
    terminateSimulation false and lastSuccessfulTime = t + h; after a rejected input
    (fmi3Discard) terminateSimulation true (the FMI 2.0 FMU's fmi2Terminated) and
    lastSuccessfulTime the end of the last good step, t; a good step clears the flag.
    eventHandlingNeeded and earlyReturn stay false (no events, no early return).  The
    raw call, since fmpy's doStep raises on fmi3Discard and loses the arguments."""
    from ctypes import byref

    from fmpy.fmi3 import fmi3Boolean, fmi3Float64
    fmu, vr = slave3(dir3, logger=Logger3(), start={"psidot0": -2.0})

    def step(t, h):
        ev, term, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        try:
            fmu.fmi3DoStep(fmu.component, t, h, fmi3Boolean(True), byref(ev), byref(term),
                           byref(early), byref(last))
            s = 0
        except FMICallException as e:
            s = e.status
        return s, bool(ev.value), bool(term.value), bool(early.value), last.value

    def check(got, status, terminate, t_last):
        # the flags exactly; the time to rounding (t + h summed in another order)
        assert got[:4] == (status, False, terminate, False), got
        assert got[4] == pytest.approx(t_last, rel=1e-12, abs=0.0), got

    for k in range(5):
        check(step(k * 1e-3, 1e-3), 0, False, (k + 1) * 1e-3)
    fmu.setFloat64([vr["v_hitch_x"]], [math.nan])
    check(step(5e-3, 1e-3), DISCARD, True, 5e-3)
    fmu.setFloat64([vr["v_hitch_x"]], [0.2978])
    check(step(5e-3, 1e-3), 0, False, 6e-3)
    fmu.terminate()
    fmu.freeInstance()


def test_structural_parameter_nq_declared_range(dir3):
    """nq takes every value of the range its modelDescription declares, both ends
    included, and refuses one beyond either end (FMI 3.0, 2.4.7.4: min and max bound the
    values a variable may be set to): the binary's bounds (tw_fmu.h TWF_NQ_MIN/MAX) are
    the declared ones.  Integers: exact, no tolerance."""
    import xml.etree.ElementTree as ET
    from pathlib import Path
    nq = ET.parse(Path(dir3) / "modelDescription.xml").getroot().find(
        ".//UInt64[@name='nq']")
    lo, hi = int(nq.get("min")), int(nq.get("max"))
    for val, ok in ((lo, True), (hi, True), (lo - 1, False), (hi + 1, False)):
        log = Logger3()
        fmu, vr = slave3(dir3, logger=log, init=False)
        fmu.enterConfigurationMode()
        if ok:
            fmu.setUInt64([vr["nq"]], [val])
            fmu.exitConfigurationMode()
            assert fmu.getUInt64([vr["nq"]]) == [val]
        else:
            with pytest.raises(FMICallException) as e:
                fmu.setUInt64([vr["nq"]], [val])
            assert e.value.status == ERROR and log.has(ERROR, f"'nq' = {val} is out of range")
        fmu.freeInstance()


def test_the_friction_limit_warning_as_fmi2(dir3):
    """A run beyond the friction limit (tests/test_accuracy_monitor.py's far set): one
    fmi3Warning with the message, the steps go on (fmi3OK after it)."""
    from _sets import FAR
    log = Logger3()
    start = {k: getattr(FAR, k) for k in FAR.__dataclass_fields__ if k != "v"}
    start.update(v_hitch_x=FAR.v, psi0=0.05, energy_tolerance=0.0)
    fmu, vr = slave3(dir3, logger=log, start=start)
    for k in range(5):
        fmu.doStep(k * 1e-3, 1e-3)
    warns = [m for st, m in log.messages if st == 1]
    assert len(warns) == 1 and "above the friction limit mu_s F_z" in warns[0], warns
    fmu.terminate()
    fmu.freeInstance()


def test_do_step_flags_after_a_warning(dir3):
    """fmi3DoStep after a completed step that warns (fmi3Warning: the friction limit, the
    far set of tests/test_accuracy_monitor.py): the step is taken, so lastSuccessfulTime
    is its end t + h (FMI 3.0, 4.2.1: the time up to which the FMU computed), and a
    warning is no event, no early return and no request to stop (this FMU has no event
    mode): eventHandlingNeeded, earlyReturn and terminateSimulation false at every step,
    the warning's included.  The raw call, as in the test above."""
    from ctypes import byref

    from _sets import FAR
    from fmpy.fmi3 import fmi3Boolean, fmi3Float64
    start = {k: getattr(FAR, k) for k in FAR.__dataclass_fields__ if k != "v"}
    start.update(v_hitch_x=FAR.v, psi0=0.05, energy_tolerance=0.0)
    fmu, vr = slave3(dir3, logger=Logger3(), start=start)
    statuses = []
    for k in range(5):
        ev, term, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        s = fmu.fmi3DoStep(fmu.component, k * 1e-3, 1e-3, fmi3Boolean(True), byref(ev),
                           byref(term), byref(early), byref(last))
        statuses.append(s)
        # the flags exactly; the time to rounding (t + h summed in another order)
        assert (bool(ev.value), bool(term.value), bool(early.value)) == (
            False, False, False), (k, s)
        assert last.value == pytest.approx((k + 1) * 1e-3, rel=1e-12, abs=0.0), (k, s)
    assert statuses.count(1) == 1 and set(statuses) == {0, 1}, statuses   # one warning
    fmu.terminate()
    fmu.freeInstance()


def test_event_mode_used_is_refused_by_an_fmu_without_event_mode(dir3):
    """FMI 3.0, fmi3InstantiateCoSimulation: eventModeUsed = fmi3True is allowed only
    if the FMU declares hasEventMode = true; this FMU declares false, so instantiating
    with eventModeUsed = true fails (NULL: fmpy's "Failed to instantiate FMU") with a
    message saying why, and with eventModeUsed = false the same FMU instantiates."""
    import xml.etree.ElementTree as ET
    from pathlib import Path

    from fmpy.fmi3 import FMU3Slave
    cs = ET.parse(Path(dir3) / "modelDescription.xml").getroot().find("CoSimulation")
    assert cs.get("hasEventMode") == "false"
    md = read_model_description(dir3)
    log = Logger3()
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=dir3,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ev")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(loggingOn=True, eventModeUsed=True, logMessage=log)
    assert log.has(ERROR, "event mode is not supported")
    fmu.instantiate(loggingOn=True, eventModeUsed=False, logMessage=log)
    fmu.freeInstance()


def test_a_refused_set_uint64_changes_nothing(dir3):
    """fmi3SetUInt64 of nq twice, the second value out of its range [2, 5000]: fmi3Error,
    and the first value is not set either (fmi3Functions.c: every value checked before
    any is written, so that a rejected call changes nothing): nq keeps its declared
    start.  Integers: exact."""
    import xml.etree.ElementTree as ET
    from pathlib import Path
    start = int(ET.parse(Path(dir3) / "modelDescription.xml").getroot().find(
        ".//UInt64[@name='nq']").get("start"))
    assert start != 12
    log = Logger3()
    fmu, vr = slave3(dir3, logger=log, init=False)
    fmu.enterConfigurationMode()
    with pytest.raises(FMICallException) as e:
        fmu.setUInt64([vr["nq"], vr["nq"]], [12, 1])
    assert e.value.status == ERROR and log.has(ERROR, "'nq' = 1 is out of range")
    fmu.exitConfigurationMode()
    assert fmu.getUInt64([vr["nq"]]) == [start]
    assert len(fmu.getFloat64([vr["q"]], nValues=start)) == start
    fmu.freeInstance()


def test_set_string_with_more_values_than_variables_is_an_error(dir3):
    """FMI 3.0 (2.2.6.2, getting and setting values): nValues is the number of values in
    the array, the sum of the variables' sizes (a String variable: one value each); a
    call with nValues = 2 for one variable is fmi3Error and sets nothing.  The raw call,
    since fmpy's setString passes nValues = len(values)."""
    from fmpy.fmi3 import fmi3String, fmi3ValueReference
    log = Logger3()
    fmu, vr = slave3(dir3, logger=log, init=False)
    before = fmu.getString([vr["sliding_rule"]])
    other = b"kinetic" if before[0] != "kinetic" else b"paper"
    vrs = (fmi3ValueReference * 1)(vr["sliding_rule"])
    vals = (fmi3String * 2)(other, other)
    with pytest.raises(FMICallException) as e:
        fmu.fmi3SetString(fmu.component, vrs, 1, vals, 2)
    assert e.value.status == ERROR and log.has(ERROR, "nValues = 2")
    assert fmu.getString([vr["sliding_rule"]]) == before
    fmu.freeInstance()



def test_q_is_the_state_at_the_grid_point_the_step_ended_on(dir3):
    """q is the solver's state at its grid point t_g (the step's last, t + h <= t_g <
    t + h + dt), not interpolated to the communication time as the scalar outputs are
    (q_L, q_R, q_p00..q_p10: linear in time between the two grid points around t + h,
    towedwheel.cosim).  Before the probe24h session the model description (and
    docs/fmi.md) said q was "at the communication time": an importer comparing q on nq =
    11 with q_p00..q_p10 found them 2.1e-6 m apart over the lane change (the step rule's
    dt = 3.3e-4 s does not divide h = 1 ms).  Where the grid hits the communication
    points (dt = 1e-4 s, h = 1 ms) the two agree to 1e-15 m (the rounding of the grid
    times t0 + k dt against k h, measured 6.4e-17 m); elsewhere they differ by less than
    one grid step's change, dt max |dq/dt| (the rate from consecutive q_p samples)."""
    import xml.etree.ElementTree as ET
    from pathlib import Path

    from towedwheel.cosim import PROFILE_NAMES
    desc = ET.parse(Path(dir3) / "modelDescription.xml").getroot().find(
        ".//Float64[@name='q']").get("description")
    assert "grid point" in desc and "at the communication time" not in desc, desc
    h = 1e-3
    t = np.round(np.arange(0.0, 6.0 + h / 2, h), 12)
    u = ramp_lane_change(t)
    for start, on_grid in (({"dt": 1e-4}, True), ({}, False)):
        fmu, vr = slave3(dir3, start=dict(start, psidot0=-2.0), nq=11)
        refs = [vr["q"]] + [vr[p] for p in PROFILE_NAMES] + [vr["dt_step"]]
        diff, rate, prev = 0.0, 0.0, None
        for k in range(t.size - 1):
            fmu.setFloat64([vr["v_hitch_x"], vr["v_hitch_y"], vr["a_hitch_y"]], list(u[k]))
            fmu.doStep(k * h, h)
            o = np.array(fmu.getFloat64(refs, nValues=23))
            diff = max(diff, float(np.max(np.abs(o[:11] - o[11:22]))))
            if prev is not None:
                rate = max(rate, float(np.max(np.abs(o[11:22] - prev))) / h)
            prev = o[11:22]
        dt = o[22]
        fmu.terminate()
        fmu.freeInstance()
        print(start, "dt", dt, "max |q - q_p|", diff, "bound dt max|dq/dt|", dt * rate)
        if on_grid:
            assert diff < 1e-15, diff
        else:
            assert 1e-9 < diff < dt * rate, (diff, dt * rate)


def test_nq_out_of_range_message_names_the_value_set(dir3):
    """A UInt64 nq beyond 2^53 is refused (fmi3Error, nq unchanged) with the value the
    importer set in the message, exactly: before the probe24h session the check went
    through a double and the message named 2^53 = 9007199254740992 for 2^53 + 1.
    Integers: exact."""
    log = Logger3()
    fmu, vr = slave3(dir3, logger=log, init=False)
    fmu.enterConfigurationMode()
    for bad in (2 ** 53 + 1, 2 ** 64 - 1):
        with pytest.raises(FMICallException) as e:
            fmu.setUInt64([vr["nq"]], [bad])
        assert e.value.status == ERROR and log.has(ERROR, f"'nq' = {bad} is out of range")
    fmu.exitConfigurationMode()
    assert fmu.getUInt64([vr["nq"]]) == [101]
    fmu.freeInstance()
