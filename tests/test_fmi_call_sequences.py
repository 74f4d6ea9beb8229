"""Call sequences an FMI importer makes, against the standard's text (probe22b session).

Each test is one sequence the probe22b session ran against every FMU and found answered
against the standard or the project's status rules (docs/fmi.md, section 3): a
communication step of zero, the FMU-state functions given NULL or a buffer of the wrong
size.  Calls that could crash the process run in a subprocess of their own.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger3, call_status, close, slave, slave3  # noqa: E402
from conftest import CAR3, FMI3  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

pytestmark = pytest.mark.fmu
OK, DISCARD, ERROR = 0, 2, 3
TESTS = Path(__file__).resolve().parent
OUTS = ("psi", "psidot", "W_slip", "q_L")



@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel", "TowingVehicleNative"])
def test_a_zero_communication_step_is_discard_with_the_state_kept(built, model):
    """FMI 3.0, fmi3DoStep: "communicationStepSize must be > 0.0" (FMI 2.0's reference
    FMUs refuse it too).  Before the probe22b session the towed-wheel FMUs answered OK
    (their driver takes h = 0 as a step of nothing) where the vehicles answered Discard:
    now every FMU answers Discard with a message, and the run goes on bitwise as if the
    call had not been made.  h = inf likewise (the message's "and finite"; mut22b)."""
    names = OUTS if model != "TowingVehicleNative" else ("X", "Y", "psi_c", "U")
    runs = []
    for zero in (False, True):
        fmu, vr = slave(built.dir(model), model)
        fmu.doStep(0.0, 1e-3)
        if zero:
            before = fmu.getReal([vr[k] for k in names])
            # one rule, one message (the vehicles'); h = inf too: "> 0 and finite"
            for h in (0.0, -1e-3, math.nan, math.inf):
                assert call_status(fmu.doStep, 1e-3, h) == DISCARD
                assert fmu._log.has(DISCARD, f"h = {h:g} must be > 0 and finite"), \
                    fmu._log.messages
            assert fmu.getReal([vr[k] for k in names]) == before     # exact: unchanged
        for i in range(1, 20):
            fmu.doStep(i * 1e-3, 1e-3)
        runs.append(fmu.getReal([vr[k] for k in names]))
        close(fmu)
    assert runs[0] == runs[1]          # bitwise: the refused call changed nothing


def test_a_zero_communication_step_is_discard_in_fmi3(built):
    """The FMI 3.0 TowedWheelNative: the standard's own words (fmi3DoStep,
    "communicationStepSize must be > 0.0"); fmi3Discard, logged, outputs unchanged."""
    log = Logger3()
    fmu, vr = slave3(built.dir(FMI3), logger=log)
    fmu.doStep(0.0, 1e-3)
    before = fmu.getFloat64([vr[k] for k in OUTS])
    with pytest.raises(FMICallException) as e:
        fmu.doStep(1e-3, 0.0)
    assert e.value.status == DISCARD and log.has(DISCARD, "h = 0 must be > 0 and finite")
    assert fmu.getFloat64([vr[k] for k in OUTS]) == before          # exact: unchanged
    fmu.doStep(1e-3, 1e-3)
    fmu.terminate()
    fmu.freeInstance()


_NULLS = textwrap.dedent("""
    import ctypes, json, sys
    sys.path.insert(0, sys.argv[2])
    from _fmi import slave
    fmu, vr = slave(sys.argv[1], sys.argv[3])
    fmu.doStep(0.0, 1e-3)
    dll, c, out = fmu.dll, fmu.component, {}
    size = ctypes.c_size_t()
    buf = (ctypes.c_char * 64)()
    out["set"] = dll.fmi2SetFMUstate(c, None)
    out["size"] = dll.fmi2SerializedFMUstateSize(c, None, ctypes.byref(size))
    out["serialize"] = dll.fmi2SerializeFMUstate(c, None, buf, 64)
    out["free"] = dll.fmi2FreeFMUstate(c, None)
    out["get"] = dll.fmi2GetFMUstate(c, None)
    out["deserialize"] = dll.fmi2DeSerializeFMUstate(c, buf, 64, None)
    out["deserialize bytes"] = dll.fmi2DeSerializeFMUstate(c, None, 64,
                                                           ctypes.byref(ctypes.c_void_p()))
    null = ctypes.c_void_p()          # FMI 2.0: "If a null pointer is provided, the call
    out["free null state"] = dll.fmi2FreeFMUstate(c, ctypes.byref(null))   # is ignored"
    out["messages"] = fmu._log.messages
    fmu.doStep(1e-3, 1e-3)            # the instance still steps
    out["psi"] = fmu.getReal([vr["psi"]])[0]
    print(json.dumps(out))
""")


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel", "TyreModels"])
def test_null_fmu_state_arguments_are_errors_not_fatal(built, model):
    """fmi2SetFMUstate, fmi2SerializedFMUstateSize, fmi2SerializeFMUstate given a NULL
    state, fmi2FreeFMUstate and fmi2GetFMUstate a NULL FMUstate pointer: fmi2Error with
    a message naming the function, the instance unharmed (project rule: never fatal).
    Before the probe22b session the pythonfmu FMUs answered fmi2Fatal (pythonfmu's
    wrapper handed the NULL to Python) and fmi2FreeFMUstate(NULL) was a segfault of the
    importer (the status adapter now checks the arguments); the native FMUs answered
    fmi2Error already.  fmi2DeSerializeFMUstate given a NULL buffer or FMUstate pointer:
    fmi2Error too; fmi2FreeFMUstate of a pointer to a NULL state: fmi2OK, nothing done
    (FMI 2.0: "If a null pointer is provided, the call is ignored"; mut22b)."""
    r = subprocess.run([sys.executable, "-c", _NULLS, built.dir(model), str(TESTS), model],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]           # no segfault (-11 before)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for call in ("set", "size", "serialize", "free", "get", "deserialize",
                 "deserialize bytes"):
        assert out[call] == ERROR, (call, out)
    assert out["free null state"] == OK, out
    assert not any(st == 4 for st, _ in out["messages"]), out["messages"]   # never fatal
    assert len([m for st, m in out["messages"] if st == ERROR]) >= 7, out["messages"]
    assert out["psi"] == out["psi"]                                    # finite, not NaN


_GETTERS = textwrap.dedent("""
    import ctypes, json, sys
    sys.path.insert(0, sys.argv[2])
    from _fmi import slave
    fmu, vr = slave(sys.argv[1], sys.argv[3])
    dll, c, out = fmu.dll, fmu.component, {}
    ref = (ctypes.c_uint * 1)(9999)
    out["other"] = [k for k in vr if fmu._types[k] != "Real"][0]
    other = (ctypes.c_uint * 1)(vr[out["other"]])
    out["real"] = dll.fmi2GetReal(c, ref, 1, (ctypes.c_double * 1)())
    out["integer"] = dll.fmi2GetInteger(c, ref, 1, (ctypes.c_int * 1)())
    out["boolean"] = dll.fmi2GetBoolean(c, ref, 1, (ctypes.c_int * 1)())
    out["string"] = dll.fmi2GetString(c, ref, 1, (ctypes.c_char_p * 1)())
    out["set"] = dll.fmi2SetReal(c, ref, 1, (ctypes.c_double * 1)(1.0))
    out["wrong type"] = dll.fmi2GetReal(c, other, 1, (ctypes.c_double * 1)())
    out["messages"] = fmu._log.messages
    out["step"] = dll.fmi2DoStep(c, ctypes.c_double(0.0), ctypes.c_double(1e-3), 1)
    out["ok"] = dll.fmi2GetReal(c, (ctypes.c_uint * 1)(vr[sys.argv[4]]), 1,
                                (ctypes.c_double * 1)())
    print(json.dumps(out))
""")


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel", "TyreModels"])
def test_an_unknown_value_reference_is_an_error_in_every_getter(built, model):
    """fmi2Get{Real,Integer,Boolean,String} of a value reference the FMU does not have,
    fmi2SetReal of it and fmi2GetReal of a variable of another type: fmi2Error with a
    message naming it (the variable of another type by its name, mut22b),
    and the instance goes on (doStep, a valid get: fmi2OK).  Before the probe22b session
    the pythonfmu FMUs' getters answered fmi2Fatal (pythonfmu's own getters raise) and a
    later call of the same instance crashed the importer (a segfault); the setters and
    the native FMUs answered fmi2Error already."""
    output = "F_y" if model == "TyreModels" else "psi"
    r = subprocess.run([sys.executable, "-c", _GETTERS, built.dir(model), str(TESTS), model,
                        output], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for call in ("real", "integer", "boolean", "string", "set", "wrong type"):
        assert out[call] == ERROR, (call, out)
    assert out["step"] == OK and out["ok"] == OK, out
    errors = [m for st, m in out["messages"] if st == ERROR]
    assert len([m for m in errors if "9999" in m]) >= 5, out["messages"]
    # the wrong type's message names the variable (its name, not only its value
    # reference) and the type asked for, in every FMU (the native ones' words and
    # fmu_common's differ)
    assert any(out["other"] in m and "fmi2GetReal" in m and "not" in m
               for m in errors if "9999" not in m), out["messages"]
    assert not any(st == 4 for st, _ in out["messages"]), out["messages"]   # never fatal


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_serialising_into_a_short_buffer_is_an_error_and_a_long_one_gets_the_state(
        built, model):
    """FMI 2.0, fmi2SerializeFMUstate: "size" is the buffer's, the state's own size given
    by fmi2SerializedFMUstateSize.  A buffer one byte short: fmi2Error with a message
    naming both sizes (before the probe22b session TowedWheel.fmu answered fmi2OK with a
    silently truncated state: pythonfmu's wrapper copies `size` bytes whatever the
    state's length); a longer buffer: the state in its first bytes, which deserialise to
    the same state (before, pythonfmu's wrapper read past the state's end to fill it)."""
    import ctypes
    fmu, vr = slave(built.dir(model), model)
    fmu.doStep(0.0, 1e-3)
    st = fmu.getFMUstate()
    dll, c = fmu.dll, fmu.component
    size = ctypes.c_size_t()
    assert dll.fmi2SerializedFMUstateSize(c, st, ctypes.byref(size)) == OK
    n = size.value
    short = (ctypes.c_char * (n - 1))()
    assert dll.fmi2SerializeFMUstate(c, st, short, n - 1) == ERROR
    assert fmu._log.has(ERROR, "too small", str(n - 1), str(n)), fmu._log.messages
    long_ = (ctypes.c_char * (n + 64))(*([b"\x00"] * (n + 64)))
    assert dll.fmi2SerializeFMUstate(c, st, long_, n + 64) == OK
    assert bytes(long_)[:n] == bytes(fmu.serializeFMUstate(st))    # exact: the same bytes
    assert bytes(long_)[n:] == b"\x00" * 64                        # nothing written after
    fmu.freeFMUstate(st)
    close(fmu)


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel", "TowingVehicleNative",
                                   "TowingCar", "TyreModels"])
def test_declared_output_dependencies_are_what_the_fmu_computes(built, model):
    """FMI 2.0, ModelStructure/Outputs: an Unknown without ``dependencies`` depends on
    every input; ``dependencies=""`` on none.  Measured after a step: every input set to
    another value, no output of the wheel, the vehicles or the car changes before the
    next doStep (exact comparison: the same bits), so they declare dependencies="" (before
    the probe22b session they declared nothing, and a master saw an algebraic loop
    between the vehicle and the wheel); TyreModels's forces follow its inputs at once and
    it declares nothing (depends on every input)."""
    from fmpy.model_description import read_model_description
    md = read_model_description(built.dir(model))
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    fmu, vr = slave(built.dir(model), model)
    fmu.doStep(0.0, 1e-3)
    before = fmu.getReal([v.valueReference for v in outputs])
    fmu.setReal([v.valueReference for v in inputs],
                [0.5 + 0.1 * i for i in range(len(inputs))])     # in every input's range
    after = fmu.getReal([v.valueReference for v in outputs])
    close(fmu)
    moved = {v.name for v, x, y in zip(outputs, before, after) if x != y}
    declared = {v.name: [d.name for d in md.outputs[i].dependencies]
                if md.outputs[i].dependencies is not None else None
                for i, v in enumerate(outputs)}
    if model == "TyreModels":
        assert moved and all(declared[n] is None for n in moved), (moved, declared)
    else:
        assert moved == set(), moved
        assert all(d == [] for d in declared.values()), declared


def test_fmi3_outputs_declare_no_dependency(built):
    """The FMI 3.0 TowedWheelNative declares every output (q too) dependencies="" as its
    FMI 2.0 twin, whose outputs were measured above (FMI 3.0 forbids a get after a set
    without a doStep between, so the FMI 3.0 FMU cannot be measured)."""
    import zipfile
    from xml.etree import ElementTree as ET
    with zipfile.ZipFile(built.fmu(FMI3)) as z:
        ms = ET.fromstring(z.read("modelDescription.xml")).find("ModelStructure")
    outputs = ms.findall("Output")
    assert outputs and all(o.get("dependencies") == "" for o in outputs)


@pytest.mark.parametrize("model", [FMI3, CAR3])
def test_fmi3_variable_dependencies_agree_with_the_model_description(built, model):
    """fmi3GetNumberOfVariableDependencies and fmi3GetVariableDependencies after
    initialisation: every output (the array q too) 0 dependencies, fmi3OK, as the model
    description's dependencies=""; an input or parameter, or an output before
    fmi3ExitInitializationMode (an initial unknown, which depends on every input and
    parameter), fmi3Error with a message; asking for more than 0 dependencies fmi3Error;
    after fmi3Terminate the outputs' answer is that after initialisation (mut22b).
    Before the probe22b session both answered fmi3Error ("modelDescription.xml gives
    none") for every variable."""
    import ctypes

    from fmpy.model_description import read_model_description
    d = built.dir(model)
    md = read_model_description(d)
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    others = [v.valueReference for v in md.modelVariables
              if v.causality in ("input", "parameter")][:3]
    log = Logger3()
    fmu, vr = slave3(d, logger=log, init=False)
    dll, c, n = fmu.dll, fmu.component, ctypes.c_size_t(99)
    assert dll.fmi3GetNumberOfVariableDependencies(c, outputs[0], ctypes.byref(n)) == ERROR
    assert log.has(ERROR, "initial unknown")
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()

    def none_of_the_outputs_depends():
        for ref in outputs:
            n.value = 99
            assert dll.fmi3GetNumberOfVariableDependencies(c, ref, ctypes.byref(n)) == OK, ref
            assert n.value == 0, ref
            assert dll.fmi3GetVariableDependencies(c, ref, None, None, None, None, 0) == OK

    none_of_the_outputs_depends()
    assert dll.fmi3GetVariableDependencies(c, outputs[0], None, None, None, None, 1) == ERROR
    for ref in others:
        assert dll.fmi3GetNumberOfVariableDependencies(c, ref, ctypes.byref(n)) == ERROR
        assert log.has(ERROR, f"value reference {ref} is not an output")
    fmu.terminate()
    # Terminated: the outputs keep their last values and still depend on nothing
    none_of_the_outputs_depends()
    fmu.freeInstance()


# -- the co-simulation state machine (probe24b session) ---------------------------------

def _state_bytes(fmu, fmi3):
    """The instance's serialised FMU state: every value, the phase and the core's state
    (tw_fmu.h), so equal bytes mean a refused call changed nothing."""
    get = fmu.getFMUState if fmi3 else fmu.getFMUstate
    ser = fmu.serializeFMUState if fmi3 else fmu.serializeFMUstate
    free = fmu.freeFMUState if fmi3 else fmu.freeFMUstate
    s = get()
    b = bytes(ser(s))
    free(s)
    return b


def _in_state(d, model, state):
    """A native FMU instance brought to ``state`` (the FMI 2.0 table's names; FMI 3.0:
    the same stations of its state machine) and the input it is driven by."""
    fmi3 = model in (FMI3, CAR3)
    inp = "v_hitch_x" if "Wheel" in model else "delta"
    bad = {"l": 1e3} if "Wheel" in model else {"m_car": 1e7}      # beyond the range
    fmu, vr = (slave3 if fmi3 else slave)(d, model, init=False, **({} if fmi3 else
                                                                  {"enter": False}))
    if state != "instantiated":
        if fmi3:
            fmu.enterInitializationMode(startTime=0.0)
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        if state == "error":
            (fmu.setFloat64 if fmi3 else fmu.setReal)([vr[k] for k in bad], list(bad.values()))
    if state in ("stepComplete", "stepFailed", "terminated"):
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-3)
        if state == "stepFailed":
            (fmu.setFloat64 if fmi3 else fmu.setReal)([vr[inp]], [math.nan])
            assert call_status(fmu.doStep, 1e-3, 1e-3) == DISCARD
        if state == "terminated":
            fmu.terminate()
    if state == "error":
        assert call_status(fmu.exitInitializationMode) == ERROR
    fmu._log.messages.clear()
    return fmu, vr


# (state, call) a call the standard does not allow there (FMI 2.0.4, 4.2.4's table;
# FMI 3.0.2's state machine), the state's name in the message of each FMI version
_OUT_OF_ORDER = [
    ("instantiated", "exitInitializationMode"), ("instantiated", "terminate"),
    ("instantiated", "doStep"), ("initializationMode", "setupExperiment"),
    ("initializationMode", "enterInitializationMode"), ("initializationMode", "terminate"),
    ("initializationMode", "doStep"), ("stepComplete", "setupExperiment"),
    ("stepComplete", "enterInitializationMode"), ("stepComplete", "exitInitializationMode"),
    ("stepComplete", "setParameter"), ("stepFailed", "exitInitializationMode"),
    ("terminated", "terminate"), ("terminated", "doStep"), ("terminated", "setParameter"),
    ("terminated", "enterInitializationMode"), ("error", "exitInitializationMode"),
    ("error", "doStep"), ("error", "enterInitializationMode"), ("error", "terminate")]
_NAMES3 = {"instantiated": "Instantiated", "initializationMode": "Initialization Mode",
           "stepComplete": "Step Mode", "stepFailed": "Step Mode (the last step discarded)",
           "terminated": "Terminated",
           "error": "Step Mode after a failed fmi3ExitInitializationMode"}


@pytest.mark.parametrize("model", ["TowedWheelNative", FMI3, "TowingVehicleNative", CAR3])
def test_a_call_out_of_order_is_an_error_naming_the_call_and_the_state(built, model):
    """Every call the state machine does not allow in a state (the sweep of the probe24b
    session: every call in every state, docs/testing.md section 1): fmi2Error (fmi3Error)
    with a message naming the call and the state the instance is in, the instance's FMU
    state bytewise unchanged, and it goes on: reset, initialised again, it steps.  Before
    the probe24b session the messages named what to call first but not the state
    ("fmi2ExitInitializationMode without fmi2EnterInitializationMode" in Step Mode, where
    it had been called), and an error after a failed initialisation said only "not
    initialised"."""
    fmi3 = model in (FMI3, CAR3)
    api = "fmi3" if fmi3 else "fmi2"
    par = "n" if "Wheel" in model else "m_car"
    for state, call in _OUT_OF_ORDER:
        if fmi3 and call == "setupExperiment":
            continue                                   # FMI 3.0 has none
        fmu, vr = _in_state(built.dir(model), model, state)
        before = _state_bytes(fmu, fmi3)
        fmu._log.messages.clear()
        t = 1e-3 if state in ("stepComplete", "stepFailed", "terminated") else 0.0
        name, do = {
            "exitInitializationMode": ("ExitInitializationMode", fmu.exitInitializationMode),
            "terminate": ("Terminate", fmu.terminate),
            "doStep": ("DoStep", lambda: fmu.doStep(t, 1e-3)),
            "setupExperiment": ("SetupExperiment", lambda: fmu.setupExperiment(startTime=0.0)),
            "enterInitializationMode": (
                "EnterInitializationMode",
                (lambda: fmu.enterInitializationMode(startTime=0.0)) if fmi3
                else fmu.enterInitializationMode),
            "setParameter": (("SetUInt64" if "Wheel" in model else "SetFloat64") if fmi3
                             else ("SetInteger" if "Wheel" in model else "SetReal"),
                             lambda: (getattr(fmu, ("setUInt64" if fmi3 else "setInteger")
                                              if "Wheel" in model else
                                              ("setFloat64" if fmi3 else "setReal")))(
                                 [vr[par]], [80 if "Wheel" in model else 1500.0])),
        }[call]
        where = _NAMES3[state] if fmi3 else state
        assert call_status(do) == ERROR, (state, call)
        # the state named as the state ("in state X" / "(state X)"), not merely somewhere in
        # the text (arguments swapped in a format put "instantiated" into a function name)
        assert fmu._log.has(ERROR, f"{api}{name}", f"state {where}"), (
            state, call, fmu._log.messages)
        assert _state_bytes(fmu, fmi3) == before, (state, call)     # exact: nothing changed
        fmu.reset()                                    # and the instance is usable
        if fmi3:
            fmu.enterInitializationMode(startTime=0.0)
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-3)
        close(fmu)


# -- terminate after a failed initialisation (probe24c session) ------------------------

# a parameter beyond its range (each FMU's own message at fmi2ExitInitializationMode)
_BAD = {"TowedWheelNative": ("l", 1e3), FMI3: ("l", 1e3), "TowedWheel": ("l", 1e3),
        "TowingVehicleNative": ("m_car", 1e7), CAR3: ("m_car", 1e7),
        "TowingCar": ("m_car", 1e7), "TowingVehicle": ("m_car", 1e7),
        "TyreModels": ("v", 0.0)}


@pytest.mark.parametrize("model", list(_BAD))
def test_terminate_after_a_failed_initialisation_is_an_error_naming_what_to_call(built,
                                                                                  model):
    """fmi2Terminate after a fmi2ExitInitializationMode that answered fmi2Error (a bad
    parameter): FMI 2.0.4's table has no fmi2Terminate in the state error (fmi2Reset and
    fmi2FreeInstance only), FMI 3.0.2: a call "not allowed in the current state ... must
    return fmi3Error", and the Reference FMUs answer Error there.  Every FMU: Error (never
    Fatal) with a message naming the call, the state and what to call instead, the
    instance unchanged: reset, initialised with a valid value, it steps, and it frees.
    Before the probe24c session every FMU answered OK (this project's clean-up code
    terminated there; it frees such an instance now)."""
    fmi3 = model in (FMI3, CAR3)
    api = "fmi3" if fmi3 else "fmi2"
    name, bad = _BAD[model]
    fmu, vr = (slave3 if fmi3 else slave)(built.dir(model), model, init=False,
                                          **({} if fmi3 else {"enter": False}))
    setter = fmu.setFloat64 if fmi3 else fmu.setReal
    good = (fmu.getFloat64 if fmi3 else fmu.getReal)([vr[name]])[0]

    def initialise():
        if fmi3:
            fmu.enterInitializationMode(startTime=0.0)
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()

    initialise()
    setter([vr[name]], [bad])
    assert call_status(fmu.exitInitializationMode) == ERROR
    assert fmu._log.has(ERROR, f"'{name}'"), fmu._log.messages       # the first error
    fmu._log.messages.clear()
    assert call_status(fmu.terminate) == ERROR                        # not OK, not Fatal
    assert fmu._log.has(ERROR, f"{api}Terminate", "error" if not fmi3 else
                        "after a failed fmi3ExitInitializationMode",
                        f"{api}FreeInstance", f"{api}Reset"), fmu._log.messages
    assert call_status(fmu.doStep, 0.0, 1e-3) == ERROR                # still not initialised
    fmu.reset()                                                       # and it goes on
    initialise()
    setter([vr[name]], [good])
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)
    close(fmu)


@pytest.mark.parametrize("model", [FMI3, CAR3])
def test_a_call_out_of_order_in_configuration_mode_names_configuration_mode(built, model):
    """FMI 3.0.2's Configuration Mode (after fmi3EnterConfigurationMode):
    fmi3EnterInitializationMode, fmi3DoStep, fmi3Terminate and a second
    fmi3EnterConfigurationMode are not allowed there (fmi3ExitConfigurationMode first);
    each is fmi3Error naming the call and the state Configuration Mode (the sweep above
    starts from the other states only), and the instance goes on after
    fmi3ExitConfigurationMode.  The vehicle has no structural parameter: its
    fmi3EnterConfigurationMode is itself refused, naming why."""
    fmu, vr = slave3(built.dir(model), model, init=False)
    fmu._log.messages.clear()
    if model == CAR3:
        assert call_status(fmu.enterConfigurationMode) == ERROR
        assert fmu._log.has(ERROR, "fmi3EnterConfigurationMode", "no structural parameters")
        fmu.freeInstance()                       # never initialised: nothing to terminate
        return
    fmu.enterConfigurationMode()
    for name, do in (("EnterInitializationMode", lambda: fmu.enterInitializationMode(
            startTime=0.0)), ("DoStep", lambda: fmu.doStep(0.0, 1e-3)),
                     ("Terminate", fmu.terminate),
                     ("EnterConfigurationMode", fmu.enterConfigurationMode)):
        assert call_status(do) == ERROR, name
        assert fmu._log.has(ERROR, f"fmi3{name}", "state Configuration Mode"), (
            name, fmu._log.messages)
    fmu.exitConfigurationMode()
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)
    close(fmu)


_NULL_INSTANCE = textwrap.dedent("""
    import ctypes, json, subprocess, sys
    so = sys.argv[1]
    names = subprocess.run(["nm", "-D", "--defined-only", so], capture_output=True,
                           text=True, check=True).stdout.split()
    lib = ctypes.CDLL(so)
    out = {}
    for name in names:
        if not name.startswith(("fmi2", "fmi3")) or "Instantiate" in name \\
                or name in ("fmi2GetVersion", "fmi2GetTypesPlatform", "fmi3GetVersion"):
            continue
        f = getattr(lib, name)
        f.restype = ctypes.c_int
        # the instance NULL, every other argument 0 (a pointer NULL, a number 0): the
        # call must not look at them
        out[name] = f(None, *([ctypes.c_void_p(0)] * 9))
    print(json.dumps(out))
""")


@pytest.mark.parametrize("model", ["TowedWheelNative", FMI3, "TowingVehicleNative", CAR3])
def test_a_null_instance_is_an_error_in_every_function(built, model):
    """A NULL instance pointer given to every exported function that takes one (the
    probe24b sweep): fmi2Error / fmi3Error, no crash (fmi2FreeInstance(NULL): nothing);
    in a subprocess of its own, so that a crash fails this test only.  Found right."""
    import glob
    so = glob.glob(f"{built.dir(model)}/binaries/*/*.so")[0]
    r = subprocess.run([sys.executable, "-c", _NULL_INSTANCE, so], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-2000:]                     # no segfault
    out = json.loads(r.stdout)
    assert len(out) >= (70 if model in (FMI3, CAR3) else 30), sorted(out)
    wrong = {k: v for k, v in out.items() if v != ERROR and "FreeInstance" not in k}
    assert not wrong, wrong
