"""The three towed-wheel FMUs agree bit for bit on parameter sets drawn at random.

TowedWheelNative.fmu (FMI 2.0, the C wrapper), TowedWheel.fmu (pythonfmu, the library's
ctypes driver) and fmi3/TowedWheelNative.fmu (FMI 3.0) step the same core, so on every
set they must give the same outputs to the last bit (tolerance 0) and the same warnings;
and a serialised state taken half-way repeats the second half bitwise.  The other tests
check this on the paper's sets and the envelope's; here the sets are the verdict's
random realistic ones (``towedwheel.nonlinear.verdict.random_set``: v 0.2-40 m/s, l
0.02-5 m, a 0.005-0.15 m, k 1e4-1e8 N/m^2, F_z 50-3e4 N, caster frequency 1-30 Hz), each
with one option among those the FMUs map differently (each twice) (the paper's sliding rule,
differentiated velocities, the estimate off, a mesh of the user's, another accuracy),
a communication step drawn log-uniformly in [0.2, 20] ms (not a multiple of the rule's
step), and a towing speed that swings by +-60 % with a lateral hitch sway (the mesh's
speed range left, the step re-chosen as the speed changes).  Written in the twenty-first
session: 40 such sets (seeds 1-10, 100-129) agreed before it was committed.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import close, slave, slave3  # noqa: E402
from conftest import FMI3  # noqa: E402
from fmpy.model_description import read_model_description  # noqa: E402

from towedwheel.nonlinear.verdict import random_set  # noqa: E402

pytestmark = pytest.mark.fmu

SEEDS = range(300, 312)
NSTEPS = 80
INPUTS = ("v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y")


def _case(seed):
    """(start values, communication step h, input function of t) of one random set."""
    rng = np.random.default_rng(seed)
    p, _init, _t_end = random_set(rng)
    start = {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
    start["v_hitch_x"] = start.pop("v")          # the start speed: the input's start
    start.update(psi0=0.05, psidot0=0.0)
    h = float(math.exp(rng.uniform(math.log(2e-4), math.log(2e-2))))
    opt = seed % 6           # each option twice in the 12 seeds
    if opt == 1:
        start["sliding_rule"] = "paper"
    elif opt == 2:
        start["differentiate_velocity"] = True
    elif opt == 3:
        start["error_estimate"] = False
    elif opt == 4:
        start["n"] = int(rng.integers(20, 120))
    elif opt == 5:
        start["accuracy"] = float(rng.uniform(0.005, 0.1))
    v, A = p.v, 0.05 * p.v * rng.uniform(0.0, 1.0)
    w1, w2 = rng.uniform(0.5, 5.0), rng.uniform(0.5, 20.0)

    def inputs(t):    # a consistent pair: the accelerations are the velocities' rates
        return [v * (1.0 + 0.6 * math.sin(w1 * t)), A * math.sin(w2 * t),
                v * 0.6 * w1 * math.cos(w1 * t), A * w2 * math.cos(w2 * t)]
    return start, h, inputs


def _run(d, fmi3, start, h, inputs, names, keep_state=False):
    """NSTEPS doSteps of h with the inputs at each step's midpoint: the outputs after
    each, the warnings, and (keep_state) the second half again from the state
    serialised half-way."""
    fmu, vr = (slave3 if fmi3 else slave)(d, start=start)
    get, put = (fmu.getFloat64, fmu.setFloat64) if fmi3 else (fmu.getReal, fmu.setReal)
    ivr, ovr = [vr[k] for k in INPUTS], [vr[k] for k in names]
    rows, state, again = [], None, None
    try:
        for i in range(NSTEPS):
            if keep_state and i == NSTEPS // 2:
                state = fmu.serializeFMUstate(fmu.getFMUstate())
            put(ivr, inputs((i + 0.5) * h))
            fmu.doStep(i * h, h)
            rows.append(get(ovr))
        warnings = [m.split("): ", 1)[-1] for st, m in fmu._log.messages if st == 1]
        if keep_state:
            fmu.setFMUstate(fmu.deSerializeFMUstate(state))
            again = []
            for i in range(NSTEPS // 2, NSTEPS):
                put(ivr, inputs((i + 0.5) * h))
                fmu.doStep(i * h, h)
                again.append(get(ovr))
    finally:
        close(fmu)
    return np.array(rows), warnings, None if again is None else np.array(again)


@pytest.fixture(scope="module")
def runs(built):
    d2 = built.dir("TowedWheelNative")
    md = read_model_description(d2)
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    out = {}
    for seed in SEEDS:
        start, h, inputs = _case(seed)
        out[seed] = (names,
                     _run(d2, False, start, h, inputs, names, keep_state=True),
                     _run(built.dir("TowedWheel"), False, start, h, inputs, names),
                     _run(built.dir(FMI3), True, start, h, inputs, names))
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_three_fmus_bitwise_equal_on_a_random_set(runs, seed):
    names, (r2, w2, again), (rp, wp, _), (r3, w3, _) = runs[seed]
    assert np.all(np.isfinite(r2))
    for other, label in ((rp, "TowedWheel (pythonfmu)"), (r3, "FMI 3.0")):
        differ = [n for j, n in enumerate(names) if not np.array_equal(r2[:, j], other[:, j])]
        assert not differ, f"{label} differs from TowedWheelNative in {differ}"
    # the same warnings, in the same words (the doStep prefix prints t in each one's way)
    assert w2 == wp == w3
    # the state serialised half-way repeats the second half bitwise
    assert np.array_equal(r2[NSTEPS // 2:], again)


def test_the_sample_slides_and_warns(runs):
    """The sample exercises what it is for: most runs slide, some warn."""
    slid = sum(float(np.max(r2[:, names.index("W_slip")])) > 0.0
               for names, (r2, _w, _a), _p, _3 in runs.values())
    warned = sum(bool(w) for _n, (_r, w, _a), _p, _3 in runs.values())
    assert slid >= len(SEEDS) // 2 and warned >= 1, (slid, warned)
