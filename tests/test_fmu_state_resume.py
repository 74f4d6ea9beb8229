"""The resume path of the state-carrying sweeps, tested directly (issue 14): a
serialised FMU state loaded into a fresh instance (another instantiation, as in a
resumed sweep) continues bitwise as the original would, for both schemes."""

import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.model_description import read_model_description  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory):
    sys.path.insert(0, str(ROOT))
    import build_fmu
    fmu = build_fmu.build(tmp_path_factory.mktemp("dist_resume"))
    d = tmp_path_factory.mktemp("unz_resume")
    fmpy.extract(str(fmu), str(d))
    return str(d)


def _instance(unzipped, name, start):
    md = read_model_description(unzipped)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for k, val in start.items():
        if isinstance(val, str):
            s.setString([vr[k]], [val])
        elif isinstance(val, bool):
            s.setBoolean([vr[k]], [val])
        elif isinstance(val, int):
            s.setInteger([vr[k]], [val])
        else:
            s.setReal([vr[k]], [val])
    s.exitInitializationMode()
    return s, vr


def _steps(s, vr, t, h, n, v):
    out = []
    for _ in range(n):
        s.setReal([vr["v"]], [v])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        out.append(s.getReal([vr["psi"], vr["W_slip"], vr["q_L"]]))
    return t, np.array(out)


@pytest.mark.parametrize("scheme,n,h,steps", [("fast", 100, 0.01, 50),
                                             ("reference", 20, 0.002, 20)])
def test_serialised_state_resumes_bitwise_in_a_fresh_instance(unzipped, scheme, n, h, steps):
    start = {"psidot0": -2.0, "scheme": scheme, "n": n}
    a, vr = _instance(unzipped, "original", start)
    t, _ = _steps(a, vr, 0.0, h, steps, 0.2978)
    st = a.getFMUstate()
    blob = bytes(a.serializeFMUstate(st))
    a.freeFMUstate(st)
    _, cont = _steps(a, vr, t, h, steps, 0.35)           # the original goes on
    a.terminate()
    a.freeInstance()
    b, vr = _instance(unzipped, "resumed", start)        # a fresh instance, as a resume
    st = b.deSerializeFMUstate(blob)
    b.setFMUstate(st)
    b.freeFMUstate(st)
    _, res = _steps(b, vr, t, h, steps, 0.35)
    b.terminate()
    b.freeInstance()
    assert np.array_equal(cont, res)                     # bitwise
    assert np.max(np.abs(cont[:, 0])) > 1e-3             # and it moved
