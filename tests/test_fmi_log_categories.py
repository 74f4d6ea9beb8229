"""FMI details measured against the standard (twenty-third session, probe23a): the log
categories of fmi2SetDebugLogging / fmi3SetDebugLogging and fmi2Terminate /
fmi3Terminate out of order, in every build (the native FMUs in C, FMI 2.0 and 3.0; the
pythonfmu FMUs behind the status adapter fmu_src/shim/pythonfmu_status.c).

The standard's words: FMI 2.0.4, 2.1.5 (the logger "should only be called for log
categories that were enabled by a call to fmi2SetDebugLogging ... or via loggingOn =
fmi2True in fmi2Instantiate"; fmi2SetDebugLogging: "If nCategories == 0, loggingOn
applies to all log categories"; "The allowed values of categories are defined in the
modelDescription.xml file via element <LogCategories>"); FMI 3.0.2, 2.3.1 (the same
for logMessage, "must only be called"); FMI 2.0.4, 4.2.4 (fmi2Terminate only in the
states stepComplete and stepFailed); FMI 3.0.2, 2.2.3 ("a function call not allowed in
the current state according to the respective state machine, the FMU must return
fmi3Error").  docs/testing.md, section 1, "FMI details against the standard".
"""

from __future__ import annotations

import math
import re

import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import close, initialise  # noqa: E402
from conftest import CAR, CAR3, FMI3  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,  # noqa: E402
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.model_description import read_model_description  # noqa: E402

pytestmark = pytest.mark.fmu
OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
# the FMI 2.0 builds: the native ones (tw_fmu.c) and two pythonfmu slaves behind the
# adapter (the wheel and the tyre models: another slave, the same adapter)
FMI2 = ["TowedWheelNative", CAR, "TowedWheel", "TyreModels"]
FMI3S = [FMI3, CAR3]


class CatLogger:
    """An FMI 2.0 logger that keeps (status, category, message) of every message."""

    def __init__(self):
        self.seen: list[tuple[int, str | None, str]] = []

        def log(env, instance, status, category, message):
            self.seen.append((status, category.decode() if category else None,
                              message.decode(errors="replace")))

        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(log)
        self.cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)

    def of(self, status):
        return [m for st, _, m in self.seen if st == status]


class CatLogger3(CatLogger):
    """The same for FMI 3.0 (its logger has no instance name)."""

    def __init__(self):
        self.seen = []

    def __call__(self, env, status, category, message):
        self.seen.append((status, category.decode() if category else None,
                          message.decode(errors="replace")))


def _declared(d):
    return [c.name for c in read_model_description(str(d)).logCategories]


def _fmu2(d, logging_on, start=None, init=True):
    """An FMU2Slave of the extracted FMU ``d``, instantiated with ``logging_on``
    (a CatLogger in fmu.log), initialised (``init``).  Returns (fmu, vr)."""
    md = read_model_description(str(d))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(d),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="lc")
    fmu.log = CatLogger()
    fmu.instantiate(callbacks=fmu.log.cb, loggingOn=logging_on)
    fmu._types = {v.name: v.type for v in md.modelVariables}
    if init:
        initialise(fmu, vr, start)
    return fmu, vr


def _fmu3(d, logging_on, init=True):
    from fmpy.fmi3 import FMU3Slave
    md = read_model_description(str(d))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(d),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="lc3")
    fmu.log = CatLogger3()
    fmu.instantiate(loggingOn=logging_on, logMessage=fmu.log)
    if init:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
    return fmu, vr


def _status(call, *args):
    try:
        call(*args)
    except FMICallException as e:
        return e.status
    return OK


def _refused_error(fmu, vr, model):
    """Provoke one fmi2Error/fmi3Error after initialisation: set a fixed parameter (the
    wheel's stiffness k, the vehicle's cornering stiffness C_f, the tyre models' sigma)."""
    name = {"TyreModels": "sigma"}.get(model, "k" if "Wheel" in model else "C_f")
    setter = fmu.setFloat64 if hasattr(fmu, "setFloat64") else fmu.setReal
    return _status(setter, [vr[name]], [1.0])


# -- log categories -----------------------------------------------------------------------

@pytest.mark.parametrize("model", FMI2 + FMI3S)
def test_an_unknown_log_category_is_error_naming_it_and_the_declared_ones(built, model):
    """fmi2SetDebugLogging with a category the modelDescription does not declare is
    fmi2Error with a message naming it and every declared category (the list the FMU
    filters by is the one it declares), nothing changed; each declared one is taken.
    Before the probe23a session any name was taken with fmi2OK."""
    d = built.dir(model)
    declared = _declared(d)
    assert {"logStatusWarning", "logStatusDiscard", "logStatusError", "logAll"} <= set(declared)
    fmu, vr = (_fmu3 if model in FMI3S else _fmu2)(d, logging_on=False)
    assert _status(fmu.setDebugLogging, True, ["logEvents"]) == ERROR
    said = [m for m in fmu.log.of(ERROR) if "'logEvents'" in m]
    assert len(said) == 1, fmu.log.seen
    listed = re.search(r"LogCategories\): (.*); logging unchanged", said[0])
    assert listed and listed.group(1).split(", ") == declared, (said, declared)
    for c in declared:                                     # every declared one: OK
        assert _status(fmu.setDebugLogging, False, [c]) == OK
        assert _status(fmu.setDebugLogging, True, [c]) == OK
    # a refused list changes nothing: logStatusError stays on although listed first
    assert _status(fmu.setDebugLogging, False, ["logStatusError", "nope"]) == ERROR
    n = len(fmu.log.of(ERROR))
    assert _refused_error(fmu, vr, model) == ERROR
    assert len(fmu.log.of(ERROR)) == n + 1, fmu.log.seen   # still logged
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("model", FMI2 + FMI3S)
def test_debug_logging_is_filtered_by_category(built, model):
    """The logger is called only for enabled categories: loggingOn = false at
    instantiation keeps the status categories (an Error's reason is logged: FMI 3.0,
    "must provide the reason", and fmpy's simulate_fmu instantiates with loggingOn =
    false); (false, 0 categories) turns every category off, so an Error is answered
    without a message; (true, [logStatusError]) turns that one on again; (false,
    [logStatusError]) only that one off; logAll switches all.  Every message comes under
    a declared category (the pythonfmu wrapper's own had the category "").  Before the
    probe23a session every message of Warning or worse was passed whatever was asked."""
    d = built.dir(model)
    declared = set(_declared(d))
    fmu, vr = (_fmu3 if model in FMI3S else _fmu2)(d, logging_on=False)
    log = fmu.log

    def errors_logged_by_one_refusal():
        n = len(log.of(ERROR))
        assert _refused_error(fmu, vr, model) == ERROR        # the status either way
        return len(log.of(ERROR)) - n

    assert errors_logged_by_one_refusal() == 1               # loggingOn = false: kept
    fmu.setDebugLogging(False, [])
    assert errors_logged_by_one_refusal() == 0               # all off: no message
    fmu.setDebugLogging(True, ["logStatusError"])
    assert errors_logged_by_one_refusal() == 1
    fmu.setDebugLogging(False, ["logStatusError"])
    assert errors_logged_by_one_refusal() == 0
    fmu.setDebugLogging(True, ["logAll"])
    assert errors_logged_by_one_refusal() == 1
    fmu.setDebugLogging(False, ["logAll"])
    assert errors_logged_by_one_refusal() == 0
    fmu.setDebugLogging(True, [])
    assert errors_logged_by_one_refusal() == 1
    cats = {c for _, c, _ in log.seen}
    assert cats <= declared, (cats, declared)               # only declared categories
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_a_discard_is_logged_under_its_own_category_only(built, model):
    """(false, [logStatusDiscard]): a rejected input's fmi2Discard comes without a
    message while errors still come; the doStep's status is Discard either way."""
    fmu, vr = _fmu2(built.dir(model), logging_on=True)
    fmu.setDebugLogging(False, ["logStatusDiscard"])
    fmu.setReal([vr["v_hitch_x"]], [math.nan])
    assert _status(fmu.doStep, 0.0, 1e-3) == DISCARD
    assert fmu.log.of(DISCARD) == [], fmu.log.seen
    assert _refused_error(fmu, vr, model) == ERROR and fmu.log.of(ERROR)
    assert {c for st, c, _ in fmu.log.seen if st == ERROR} == {"logStatusError"}
    close(fmu)


# -- fmi2Terminate / fmi3Terminate out of order -----------------------------------------

@pytest.mark.parametrize("model", FMI2 + FMI3S)
def test_terminate_twice_or_before_initialisation_is_error(built, model):
    """fmi2Terminate (fmi3Terminate) only after initialisation, once: a second call is
    fmi2Error naming what happened, and so is one in the states instantiated and
    Initialization Mode; the instance can still be freed (and reset) cleanly.  Before
    the probe23a session every such call answered OK.  After a failed
    fmi2ExitInitializationMode terminate is OK (an importer's clean-up path)."""
    d = built.dir(model)
    fmi3 = model in FMI3S
    make = _fmu3 if fmi3 else _fmu2
    api = "fmi3" if fmi3 else "fmi2"
    fmu, vr = make(d, logging_on=False)
    assert _status(fmu.terminate) == OK
    assert _status(fmu.terminate) == ERROR
    assert any("terminated already" in m for m in fmu.log.of(ERROR)), fmu.log.seen
    fmu.reset()                                              # and it goes on after it
    fresh, _ = make(d, logging_on=False, init=False)
    assert _status(fresh.terminate) == ERROR                 # instantiated
    assert any(f"{api}Terminate before initialisation" in m
               for m in fresh.log.of(ERROR)), fresh.log.seen
    if fmi3:
        fresh.enterInitializationMode(startTime=0.0)
    else:
        fresh.setupExperiment(startTime=0.0)
        fresh.enterInitializationMode()
    assert _status(fresh.terminate) == ERROR                 # Initialization Mode
    fresh.exitInitializationMode()                          # the refusal changed nothing
    fresh.doStep(0.0, 1e-3)
    assert _status(fresh.terminate) == OK
    for f in (fmu, fresh):
        f.freeInstance()


# fmi2Terminate after a failed initialisation: fmi2Error since the probe24c session (it was
# test_terminate_after_a_failed_initialisation_is_ok here), tests/test_fmi_call_sequences.py
# ::test_terminate_after_a_failed_initialisation_is_an_error_naming_what_to_call
