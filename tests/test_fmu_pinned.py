"""The FMU's numbers pinned (issue 14).

- The resume path of the state-carrying sweeps, tested directly: a serialised FMU state
  loaded into a fresh instance (another instantiation, as in a resumed sweep) continues
  bitwise as the original would, for both schemes.
- Independence of the communication step down to 1e-5 s, as a number: with constant
  inputs the outputs at common communication points agree to 1e-12 (the internal grid
  and the Hermite interpolation between its points are the same whatever h is).
"""

from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from _fmi import slave  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def unzipped(built):
    return built.dir("TowedWheel")


def _steps(s, vr, t, h, n, v):
    out = []
    for _ in range(n):
        s.setReal([vr["v_hitch_x"]], [v])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        out.append(s.getReal([vr["psi"], vr["W_slip"], vr["q_L"]]))
    return t, np.array(out)


@pytest.mark.parametrize("scheme,n,h,steps", [("fast", 100, 0.01, 50),
                                             ("reference", 20, 0.002, 20)])
def test_serialised_state_resumes_bitwise_in_a_fresh_instance(unzipped, scheme, n, h, steps):
    start = {"psidot0": -2.0, "scheme": scheme, "n": n}
    a, vr = slave(unzipped, "original", start=start)
    t, _ = _steps(a, vr, 0.0, h, steps, 0.2978)
    st = a.getFMUstate()
    blob = bytes(a.serializeFMUstate(st))
    a.freeFMUstate(st)
    _, cont = _steps(a, vr, t, h, steps, 0.35)           # the original goes on
    a.terminate()
    a.freeInstance()
    b, vr = slave(unzipped, "resumed", start=start)        # a fresh instance, as a resume
    st = b.deSerializeFMUstate(blob)
    b.setFMUstate(st)
    b.freeFMUstate(st)
    _, res = _steps(b, vr, t, h, steps, 0.35)
    b.terminate()
    b.freeInstance()
    assert np.array_equal(cont, res)                     # bitwise
    assert np.max(np.abs(cont[:, 0])) > 1e-3             # and it moved


def test_outputs_independent_of_communication_step_down_to_1e_5_s(unzipped):
    """0.2 s at M with sliding from psidot0 = -2 rad/s (inside the large initial slip),
    communication steps 1e-5, 1e-4 and 1e-3 s: psi, W_slip and F_y at the 1 ms points
    agree to 1e-12 of max(|value|, 1) (measured: 1e-16 rad in psi, 2e-15 J in W_slip,
    3e-14 N in F_y: round-off of the interpolation weights)."""
    res = {}
    for h in (1e-5, 1e-4, 1e-3):
        s, vr = slave(unzipped, f"h{h:g}", start={"psidot0": -2.0})
        ids = [vr["psi"], vr["W_slip"], vr["F_y"]]
        n = int(round(0.2 / h))
        every = int(round(1e-3 / h))
        rows = []
        for i in range(n):
            s.doStep(currentCommunicationPoint=i * h, communicationStepSize=h)
            if (i + 1) % every == 0:
                rows.append(s.getReal(ids))
        s.terminate()
        s.freeInstance()
        res[h] = np.array(rows)
    scale = np.max(np.abs(res[1e-3]), axis=0)
    for h in (1e-5, 1e-4):
        err = np.max(np.abs(res[h] - res[1e-3]), axis=0)
        assert np.all(err <= 1e-12 * np.maximum(scale, 1.0)), (h, err)
    assert np.max(np.abs(res[1e-3][:, 1])) > 0       # sliding happened in the window


