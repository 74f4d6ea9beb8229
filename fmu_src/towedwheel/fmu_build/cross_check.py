"""The project's FMUs in the layout of the FMI cross-check rules (``towedwheel build-fmu
--cross-check DIR``):

    DIR/fmus/<fmi version>/cs/<platform>/towedwheel/<version>/<Model>/
        <Model>.fmu  <Model>_in.csv  <Model>_ref.csv  <Model>_ref.opt  <Model>_cc.log
        ReadMe.md

for TowedWheelNative and TowingVehicleNative (FMI 2.0 and 3.0, linux64 and win64: one
FMU with both binaries) and the pythonfmu TowedWheel (FMI 2.0, linux64 only: it needs a
Python with numpy and scipy).  fmpy's validator (``fmpy.cross_check.
validate_vendor_repo.validate_repo``) reads this layout; tests/test_cross_check.py runs
it, simulates every FMU from its ``_in.csv`` with fmpy and the win64 entries under Wine
with the C host (``native/host.c --run``), and compares with ``_ref.csv``.

The reference results do not come from the FMUs: the towed wheel's from the library's
communication-point driver (``towedwheel.cosim.CoSimDriver`` over the compiled core,
the solver the FMUs wrap), the vehicle's from the Python car
(``towedwheel.vehicle.planar.PlanarCar``), each stepped with the inputs of ``_in.csv``
held over the communication step (zero-order hold, as the FMUs are stepped); the
parameters at their defaults.

Inputs (zero at t = 0 where their start value is zero, so that the initial outputs do
not depend on whether an importer applies the first row before or after
initialisation; velocity and acceleration a consistent pair):
- the wheel: v_hitch_x = its start value (point M's 0.2978 m/s), v_hitch_y =
  A (1 - cos w t), a_hitch_y = A w sin w t, a_hitch_x = 0 (A = 0.05 m/s, w = pi rad/s);
- the vehicle (manoeuvre 0: steering and drive from the inputs): delta = 0.1 sin(0.4 pi
  t) rad, a_cmd = 0.3 sin(0.3 t) m/s^2, F_hitch_x = -40 (1 - cos t) N, F_hitch_y =
  20 sin(1.3 t) N.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CROSS_CHECK_MODELS", "XcModel", "write_cross_check", "entry_dirs",
           "reference", "inputs"]

T_END = 10.0       # s, StopTime
STEP = 0.01        # s, the communication step (StepSize) and the output interval
REL_TOL = 1e-4     # the .opt file's RelTol


@dataclass(frozen=True)
class XcModel:
    name: str                 # model identifier = folder = FMU file name
    fmi: str                  # "2.0" or "3.0"
    platforms: tuple[str, ...]
    kind: str                 # "wheel" or "vehicle"
    what: str                 # one line for the ReadMe


CROSS_CHECK_MODELS = (
    XcModel("TowedWheelNative", "2.0", ("linux64", "win64"), "wheel",
            "towed caster wheel, exact stretched-string tyre with partial sliding (C)"),
    XcModel("TowedWheelNative", "3.0", ("linux64", "win64"), "wheel",
            "the same under FMI 3.0 (q an array output on its own grid of nq points)"),
    XcModel("TowingVehicleNative", "2.0", ("linux64", "win64"), "vehicle",
            "nonlinear planar towing vehicle, Magic-Formula axles (C)"),
    XcModel("TowingVehicleNative", "3.0", ("linux64", "win64"), "vehicle",
            "the same under FMI 3.0"),
    XcModel("TowedWheel", "2.0", ("linux64",), "wheel",
            "the towed wheel as a pythonfmu FMU (needs Python with numpy and scipy)"),
)

_WHEEL_IN = ("v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y")
_WHEEL_OUT = ("psi", "psidot", "F_hitch_x", "F_hitch_y", "q_L", "W_slip")
_CAR_IN = ("delta", "a_cmd", "F_hitch_x", "F_hitch_y")
_CAR_OUT = ("X", "Y", "psi_c", "U", "V", "r", "v_hitch_x", "v_hitch_y", "a_hitch_x",
            "a_hitch_y")


def io_names(kind: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    return (_WHEEL_IN, _WHEEL_OUT) if kind == "wheel" else (_CAR_IN, _CAR_OUT)


def times() -> np.ndarray:
    return STEP * np.arange(int(round(T_END / STEP)) + 1)


def inputs(kind: str) -> np.ndarray:
    """The _in.csv rows (time, inputs) at the communication points (module docstring)."""
    t = times()
    if kind == "wheel":
        from ..fmu_interface import by_name
        v0 = float(by_name()["v_hitch_x"].start)  # type: ignore[arg-type]  # a Real's start
        A, w = 0.05, math.pi
        cols = [np.full_like(t, v0), A * (1 - np.cos(w * t)), np.zeros_like(t),
                A * w * np.sin(w * t)]
    else:
        cols = [0.1 * np.sin(0.4 * math.pi * t), 0.3 * np.sin(0.3 * t),
                -40.0 * (1 - np.cos(t)), 20.0 * np.sin(1.3 * t)]
    return np.column_stack([t] + cols)


def reference(kind: str, u: np.ndarray) -> np.ndarray:
    """The _ref.csv rows (time, outputs) from the library, inputs u held over each step."""
    names = io_names(kind)[1]
    t = u[:, 0]
    out = np.zeros((len(t), len(names)))
    if kind == "wheel":
        from ..cosim import CoSimDriver
        from ..fmu_interface import VARIABLES, build_options, build_params, solver_inputs
        from ..nonlinear.solver import make_solver
        vals = {v.name: v.start for v in VARIABLES}
        vals.update(dict(zip(_WHEEL_IN, u[0, 1:])))
        solver = make_solver(build_params(vals), build_options(vals), t0=0.0,
                             psi0=vals["psi0"], psidot0=vals["psidot0"],
                             **solver_inputs(vals))
        d = CoSimDriver(solver, 0.0, differentiate_velocity=bool(vals["differentiate_velocity"]))
        idx = [CoSimDriver.names.index(n) for n in names]
        out[0] = d.y[idx]
        for k in range(len(t) - 1):
            vx, vy, ax, ay = u[k, 1:]
            d.do_step(t[k], STEP, v=vx, w=vy, vdot=ax, wdot=ay)
            out[k + 1] = d.y[idx]
    else:
        from ..vehicle.params import PlanarCarParams
        from ..vehicle.planar import PlanarCar
        car = PlanarCar(PlanarCarParams(), 0.0)
        out[0] = [car.out[n] for n in names]
        for k in range(len(t) - 1):
            car.step(STEP, *(float(x) for x in u[k, 1:]))
            out[k + 1] = [car.out[n] for n in names]
    return np.column_stack([t, out])


def _csv(path: Path, names, rows: np.ndarray) -> None:
    np.savetxt(path, rows, delimiter=",", fmt="%.17g", header=",".join(names),
               comments="")


def entry_dirs(root: Path, version: str) -> Iterator[tuple[XcModel, str, Path]]:
    """(XcModel, platform, folder) of every entry of the layout under ``root``."""
    for m in CROSS_CHECK_MODELS:
        for plat in m.platforms:
            yield m, plat, (Path(root) / "fmus" / m.fmi / "cs" / plat / "towedwheel"
                            / version / m.name)


def _readme(m: XcModel, plat: str, version: str) -> str:
    ins, outs = io_names(m.kind)
    ref = ("towedwheel.cosim.CoSimDriver over the compiled core (the solver the FMU "
           "wraps)" if m.kind == "wheel" else "towedwheel.vehicle.planar.PlanarCar (the "
           "Python car; the C car is bitwise equal to it on Linux)")
    return f"""# {m.name} (FMI {m.fmi}, co-simulation, {plat})

towedwheel {version}: {m.what}.

- Inputs (`{m.name}_in.csv`, sampled at the communication points, to be held over each
  step): {", ".join(ins)}.
- Outputs compared (`{m.name}_ref.csv`): {", ".join(outs)}.
- Parameters: the FMU's defaults (start values).
- Experiment (`{m.name}_ref.opt`): 0 to {T_END:g} s, communication step {STEP:g} s.
- The reference does not come from the FMU: it is {ref}, stepped with the same inputs.

Built with `towedwheel build-fmu --cross-check DIR` (source: the towedwheel repository,
`fmu_src/towedwheel/fmu_build/cross_check.py`).
"""


def write_cross_check(root: Path, fmus: dict[tuple[str, str], Path]) -> list[Path]:
    """Write the layout under ``root`` from the built FMUs ``fmus[(name, fmi)]``; returns
    the entry folders."""
    from .. import __version__
    import fmpy
    import platform as pf
    root = Path(root)
    done, cache = [], {}
    for m, plat, d in entry_dirs(root, __version__):
        d.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(fmus[(m.name, m.fmi)], d / f"{m.name}.fmu")
        ins, outs = io_names(m.kind)
        if m.kind not in cache:
            u = inputs(m.kind)
            cache[m.kind] = (u, reference(m.kind, u))
        u, ref = cache[m.kind]
        _csv(d / f"{m.name}_in.csv", ("time",) + ins, u)
        _csv(d / f"{m.name}_ref.csv", ("time",) + outs, ref)
        (d / f"{m.name}_ref.opt").write_text(
            f"StepSize,{STEP!r}\nStartTime,0.0\nStopTime,{T_END!r}\nRelTol,{REL_TOL!r}\n")
        (d / f"{m.name}_cc.log").write_text(
            f"towedwheel {__version__} build-fmu --cross-check: {m.name} (FMI {m.fmi}, "
            f"{plat})\nreference: {'CoSimDriver' if m.kind == 'wheel' else 'PlanarCar'} "
            f"(towedwheel {__version__}, numpy {np.__version__}, fmpy {fmpy.__version__},"
            f" {pf.system()} {pf.machine()}), {len(u)} samples, step {STEP!r} s, inputs "
            f"held over each step\n")
        (d / "ReadMe.md").write_text(_readme(m, plat, __version__))
        done.append(d)
    return done
