"""Every FMU gives bitwise the trajectories stored before the house move (issue 19).

``tests/reference/fmu_trajectories.npz`` was written by this module's ``__main__`` on
main at e3b5afe, before the code was reorganised (the builder moved into the package,
settings moved beside their rooms, the tyre pipelines merged).  A reorganisation changes
no number: each run below must reproduce its stored outputs to the last bit (tolerance
0).  A deliberate change of the numerics regenerates the file
(``python tests/test_fmu_trajectories_stored.py``) and says why in its commit.

The runs cover both towed-wheel FMUs (both sliding rules, both schemes, hitch motion
through all four inputs), the two towing vehicles and every reference tyre model of
TyreModels.fmu.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
REF = ROOT / "tests" / "reference" / "fmu_trajectories.npz"

fmpy = pytest.importorskip("fmpy")
pytestmark = pytest.mark.fmu


def _hitch_inputs(t_end: float, h: float, v0: float) -> np.ndarray:
    """A consistent hitch velocity/acceleration pair: a lateral sine and a speed ramp."""
    t = np.arange(0.0, t_end + h, h)
    w, A = 2.0 * math.pi * 1.3, 0.01
    vx = v0 + 0.05 * t
    ax = np.full_like(t, 0.05)
    vy = A * w * np.cos(w * t)
    ay = -A * w * w * np.sin(w * t)
    names = ("time", "v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y")
    return np.array(list(zip(t, vx, vy, ax, ay)), dtype=[(n, float) for n in names])


def _tyre_inputs(t_end: float, h: float) -> np.ndarray:
    t = np.arange(0.0, t_end + h, h)
    w = 2.0 * math.pi * 2.0
    psi = 0.02 * np.sin(w * t)
    r = 0.02 * w * np.cos(w * t)
    names = ("time", "u", "v_y", "r", "psi", "y_c", "ydot_c")
    rows = zip(t, np.full_like(t, 0.6), 0.01 * np.cos(w * t), r, psi, 0.005 * np.sin(w * t),
               0.005 * w * np.cos(w * t))
    return np.array(list(rows), dtype=[(n, float) for n in names])


# name -> (FMU model, start values, stop time, communication step, input kind)
RUNS = {
    "native_default": ("TowedWheelNative", {}, 3.0, 0.01, None),
    "native_paper_rule": ("TowedWheelNative", {"sliding_rule": "paper", "n": 100}, 2.0,
                          0.005, None),
    "native_no_sliding": ("TowedWheelNative", {"sliding": False}, 2.0, 0.01, None),
    "native_rig_hitch": ("TowedWheelNative", {
        "l": 0.3, "sigma": 0.13, "J_A": 3.6132, "b": 19.0, "b_t": 0.61, "F_z": 180.0,
        "mu_s": 1.5, "mu_d": 1.0, "l_c": 0.15, "psidot0": -0.5, "v_hitch_x": 0.6}, 2.0, 0.002, "hitch"),
    "python_default": ("TowedWheel", {}, 1.0, 0.01, None),
    "python_reference": ("TowedWheel", {"scheme": "reference", "n": 20}, 0.2, 0.002, None),
    "python_hitch": ("TowedWheel", {"psidot0": -0.5}, 1.0, 0.005, "hitch"),
    "vehicle_turn": ("TowingVehicle", {"manoeuvre": 1, "U0": 0.6, "brake_start": 2.0},
                     4.0, 0.01, None),
    "car_lane_change": ("TowingCar", {"manoeuvre": 1}, 4.0, 0.01, None),
    **{f"tyre_{m}": ("TyreModels", {"model": m}, 1.0, 0.002, "tyre")
       for m in ("stretched_string", "brush", "brush_matched", "von_schlippe",
                 "straight_tangent", "pacejka_relaxation", "tmeasy")},
}


def _build(model: str, dest: Path) -> Path:
    import towedwheel.fmu_build as builder
    fmu = builder.build_native(dest) if model == "TowedWheelNative" else \
        builder.build(dest, model)
    # one extraction per FMU, kept: a pythonfmu FMU's package stays imported in this
    # process, so a second run must find it where the first one loaded it from
    target = dest / f"unzipped_{model}"
    fmpy.extract(str(fmu), str(target))
    return target


def run(name: str, fmu: Path) -> np.ndarray:
    """The run ``name`` of RUNS through fmpy (``fmu``: the extracted FMU's folder): a
    structured array of every output."""
    from fmpy.model_description import read_model_description

    model, start, t_end, h, kind = RUNS[name]
    md = read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    start = dict(start)
    inp = None
    if kind == "hitch":
        inp = _hitch_inputs(t_end, h, start.get("v_hitch_x", 0.2978))
    elif kind == "tyre":
        inp = _tyre_inputs(t_end, h)
    res = fmpy.simulate_fmu(str(fmu), stop_time=t_end, output_interval=h,
                            start_values=start, input=inp, output=outputs)
    return res


@pytest.fixture(scope="module")
def fmus(built):
    return {m: built.dir(m) for m in sorted({r[0] for r in RUNS.values()})}


@pytest.fixture(scope="module")
def stored():
    with np.load(REF) as d:
        return {k: d[k] for k in d.files}


@pytest.mark.parametrize("name", sorted(RUNS))
def test_trajectories_bitwise_as_stored(fmus, stored, name):
    res = run(name, fmus[RUNS[name][0]])
    ref = stored[name]
    # tolerance 0: a reorganisation must not change one bit of any output; outputs
    # added later (energy_residual, issue 18) are not in the stored file
    assert set(ref.dtype.names) <= set(res.dtype.names), name
    assert len(res) == len(ref), name
    for col in ref.dtype.names:
        a, b = np.asarray(res[col]), np.asarray(ref[col])
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        assert same.all(), (f"{name}.{col}: first difference at sample "
                            f"{int(np.argmin(same))}: {a[~same][0]!r} vs {b[~same][0]!r}")


if __name__ == "__main__":  # write the reference file
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        dest = Path(tmp)
        built = {m: _build(m, dest) for m in sorted({r[0] for r in RUNS.values()})}
        out = {name: run(name, built[RUNS[name][0]]) for name in sorted(RUNS)}
    np.savez_compressed(REF, **out)
    print(f"wrote {REF} ({REF.stat().st_size} bytes, {len(out)} runs)")
