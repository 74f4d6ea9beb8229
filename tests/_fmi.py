"""What the FMU tests share: a logger that collects an FMU's messages, the life cycle
of an FMU2Slave (instantiate, start values, initialise, step, close) and of an FMI 3.0
FMU3Slave, and the hitch inputs of the ramp and lane change."""

import fmpy
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)


def fmu_fixtures(model, path_name, dir_name):
    """Two session fixtures of a test module (``a, b = fmu_fixtures(...)`` at its top
    level): ``path_name``, the .fmu file of ``model`` built once per session (a str),
    and ``dir_name``, the folder it was extracted to (conftest's ``built``)."""
    import pytest

    @pytest.fixture(scope="session", name=path_name)
    def path(built):
        return str(built.fmu(model))

    @pytest.fixture(scope="session", name=dir_name)
    def folder(built):
        return built.dir(model)

    return path, folder


class Logger:
    """Collects the FMU's log messages (status, text)."""

    def __init__(self):
        self.messages = []

        def log(env, instance, status, category, message):
            self.messages.append((status, message.decode(errors="replace")))

        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(log)
        # fmpy's calloc/free have pointer-sized return types (a bare CDLL(None).calloc
        # returns int and would truncate 64-bit pointers)
        self.cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)

    def has(self, status, *needles):
        """A message of ``status`` containing every needle."""
        return any(st == status and all(n in m for n in needles) for st, m in self.messages)


# the setter and the conversion of each declared type; any other (Real, Float64) is a
# float through setReal (FMI 2.0) or setFloat64 (FMI 3.0)
_SETTERS = {"Boolean": ("setBoolean", bool), "Integer": ("setInteger", int),
            "String": ("setString", str), "UInt64": ("setUInt64", int)}


def call_status(call, *args):
    """The fmi2Status of ``call(*args)`` (an fmpy FMU method): 0 where it returned, else
    the status of fmpy's FMICallException (the tests of statuses compare numbers)."""
    from fmpy.fmi1 import FMICallException
    try:
        call(*args)
    except FMICallException as e:
        return e.status
    return 0


def set_values(fmu, vr, types, values):
    """Set {name: value} through the setter of each variable's declared type (an
    FMU2Slave or an FMU3Slave)."""
    real = "setFloat64" if hasattr(fmu, "setFloat64") else "setReal"
    for k, val in values.items():
        setter, conv = _SETTERS.get(types[k], (real, float))
        getattr(fmu, setter)([vr[k]], [conv(val)])


def slave(d, name="fmu", logger=None, start=None, init=True, enter=True):
    """An FMU2Slave of the extracted FMU ``d``, instantiated (with ``logger``'s callbacks),
    in initialisation mode with the ``start`` values set (``enter``), and initialised
    (``init``).  Returns (fmu, {name: value reference})."""
    from fmpy.fmi2 import FMU2Slave
    from fmpy.model_description import read_model_description

    md = read_model_description(str(d))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(d),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    # our own callbacks, kept alive with the instance: fmpy's default callbacks log
    # through a process-wide slot that an earlier fmpy.simulate_fmu(logger=...) may have
    # left pointing at a freed Python function (an fmpy limitation)
    fmu._log = logger if logger is not None else Logger()
    fmu.instantiate(callbacks=fmu._log.cb, loggingOn=True)
    fmu._types = {v.name: v.type for v in md.modelVariables}
    if enter or init:
        initialise(fmu, vr, start, exit=init)
    return fmu, vr


def initialise(fmu, vr, start=None, exit=True):
    """setupExperiment(0), enterInitializationMode, the start values, exit (``exit``)."""
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    set_values(fmu, vr, fmu._types, start or {})
    if exit:
        fmu.exitInitializationMode()


def assert_init_error(fmu, log, needle):
    """A bad start value: exitInitializationMode returns fmi2Error (status 3, never
    fatal) with a message of status 3 naming ``needle`` in ``log`` (a Logger), and a
    doStep of the uninitialised instance is an error too; then the instance is freed
    (not terminated: the FMI 2.0 table allows only fmi2Reset and fmi2FreeInstance after a
    failed initialisation, and this project's FMUs answer fmi2Terminate with fmi2Error)."""
    import pytest
    from fmpy.fmi1 import FMICallException
    with pytest.raises(FMICallException) as e:
        fmu.exitInitializationMode()
    assert e.value.status == 3                                  # fmi2Error, never fatal
    assert any(st == 3 and needle in m for st, m in log.messages), log.messages
    with pytest.raises(FMICallException) as e:
        fmu.doStep(0.0, 1e-3)
    assert e.value.status == 3                                  # not initialised: error
    fmu.freeInstance()


def assert_valid(fmu_path):
    """fmpy's validation of the .fmu file finds no problem, both through the API and on
    the command line (`fmpy validate`); returns its model description."""
    import subprocess
    import sys

    from fmpy.model_description import read_model_description
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmu_path)) == []
    r = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "No problems found" in r.stdout     # `fmpy validate`
    return read_model_description(str(fmu_path))


def run_steps(fmu, vr, t0, t1, h, names=("psi", "psidot", "W_slip", "q_L")):
    """doStep from t0 to t1 in steps h; the outputs ``names`` after each step."""
    import numpy as np
    rows = []
    for i in range(int(round((t1 - t0) / h))):
        fmu.doStep(currentCommunicationPoint=t0 + i * h, communicationStepSize=h)
        rows.append(fmu.getReal([vr[k] for k in names]))
    return np.array(rows)


def close(*fmus):
    for f in fmus:
        f.terminate()
        f.freeInstance()


def ramp_lane_change(t):
    """Hitch inputs (v_hitch_x, v_hitch_y, a_hitch_y) at the times t: a speed ramp
    0.2978 -> 0.45 m/s over 4..12 s and a hitch lane change of 1 m over 2 s at t = 5 s
    (smooth: w = dY/dt, wdot = d^2Y/dt^2)."""
    import numpy as np
    from towedwheel.params import TowedWheelParams
    v0 = TowedWheelParams().v
    v = v0 + (0.45 - v0) * np.clip((t - 4.0) / 8.0, 0.0, 1.0)
    T0, T = 5.0, 2.0
    s = np.clip((t - T0) / T, 0.0, 1.0)
    inside = (t > T0) & (t < T0 + T)
    w = np.where(inside, 30 * s ** 2 * (1 - s) ** 2 / T, 0.0)
    wdot = np.where(inside, 60 * s * (1 - s) * (1 - 2 * s) / T ** 2, 0.0)
    return np.stack([v, w, wdot], axis=1)


class Logger3:
    """Collects an FMI 3.0 FMU's log messages (status, text)."""

    def __init__(self):
        self.messages = []

    def __call__(self, env, status, category, message):
        self.messages.append((status, message.decode(errors="replace")))

    def has(self, status, *needles):
        return any(st == status and all(n in m for n in needles) for st, m in self.messages)


def slave3(d, name="fmu3", logger=None, start=None, n=None, init=True, nq=None):
    """An FMU3Slave of the extracted FMI 3.0 FMU ``d``: instantiated (``logger``: a
    Logger3), the structural parameter ``nq`` (q's output grid) set in Configuration
    Mode if given, the mesh ``n`` and the ``start`` values set in Initialization Mode
    and initialised (``init``).  Returns (fmu, {name: value reference}); fmu._log is the
    logger."""
    from fmpy.fmi3 import FMU3Slave
    from fmpy.model_description import read_model_description

    md = read_model_description(str(d))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(d),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu._log = logger if logger is not None else Logger3()
    fmu.instantiate(loggingOn=True, logMessage=fmu._log)
    fmu._types = {v.name: v.type for v in md.modelVariables}
    if nq is not None:
        fmu.enterConfigurationMode()
        fmu.setUInt64([vr["nq"]], [int(nq)])
        fmu.exitConfigurationMode()
    if init:
        fmu.enterInitializationMode(startTime=0.0)
        set_values3(fmu, vr, dict(start or {}, **({} if n is None else {"n": n})))
        fmu.exitInitializationMode()
    return fmu, vr


def set_values3(fmu, vr, values):
    """set_values for an FMU3Slave made by slave3 (its declared types in fmu._types)."""
    set_values(fmu, vr, fmu._types, values)
