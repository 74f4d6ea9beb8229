"""The sweeps' kick (rig_sweep.sequential_sweep, docs/bifurcation.md section 4) is a
consistent pair: the lateral hitch velocity kick_w held over the first communication
step of every speed comes with the acceleration of that velocity change, +kick_w/h over
that step and -kick_w/h over the next, then 0 (issue 13: a velocity without its
acceleration drops the inertia moment)."""

from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]


class _Recorder:
    """Stands in for fmpy's FMU2Slave: records the inputs held over every doStep."""

    steps: list = []

    def __init__(self, **kw):
        self.vals = {}

    def setReal(self, refs, vals):
        self.vals.update(zip(refs, vals))

    def doStep(self, currentCommunicationPoint, communicationStepSize):
        _Recorder.steps.append(dict(self.vals))

    def getReal(self, refs):
        return [0.0] * len(refs)

    def __getattr__(self, name):         # the life-cycle calls: nothing to record
        return lambda *a, **k: None


def test_the_kick_carries_its_acceleration(tmp_path, monkeypatch):
    import towedwheel.fmu_build as builder
    import fmpy.fmi2
    from fmpy.model_description import read_model_description

    from towedwheel.importer import unzipped
    from towedwheel.scenarios.rig_sweep import sequential_sweep
    d = unzipped(builder.build_native(tmp_path), warm=False)
    vr = {v.name: v.valueReference for v in read_model_description(d).modelVariables}
    monkeypatch.setattr(fmpy.fmi2, "FMU2Slave", _Recorder)
    _Recorder.steps = []
    h, kick = 0.01, 1e-3
    sequential_sweep(d, {}, [0.4, 0.5], psidot0=0.0, t_end=0.05, h=h, window=0.05,
                     kick_w=kick)
    w = np.array([s[vr["v_hitch_y"]] for s in _Recorder.steps])
    a = np.array([s.get(vr["a_hitch_y"], 0.0) for s in _Recorder.steps])
    assert len(w) == 10                                  # 5 steps at each of 2 speeds
    for k in (0, 5):                                     # the first step of each speed
        assert w[k] == kick and a[k] == pytest.approx(kick / h, rel=1e-15)
        assert w[k + 1] == 0.0 and a[k + 1] == pytest.approx(-kick / h, rel=1e-15)
        assert np.all(w[k + 2:k + 5] == 0.0) and np.all(a[k + 2:k + 5] == 0.0)
    # the pair integrates to the held velocity: sum a h = the velocity's change (0 after
    # the kick), and the displacement of the held velocity, kick h, is the kick's
    assert abs(np.sum(a[:5]) * h) < 1e-18 and np.sum(w[:5]) * h == pytest.approx(kick * h)
