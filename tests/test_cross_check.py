"""Issue 27, item 3: the FMUs in the FMI cross-check layout (towedwheel.fmu_build.cross_check).

- fmpy's validator of a vendor repository (fmpy.cross_check.validate_vendor_repo.
  validate_repo) finds no problem in the layout; it checks FMI 1.0 and 2.0 entries only,
  so the 3.0 entries go through its per-entry check validate_test_fmu as well.
- Every linux64 entry simulated by fmpy from its _in.csv matches its _ref.csv (which
  comes from the library, not the FMU): the cross-check rules' check
  (fmpy.cross_check.validate_result, a band of 10 % around the reference and at most
  10 % of samples outside) and, tighter, 1e-9 of each signal's largest magnitude: the
  FMUs run the reference's solver, and fmpy applies the inputs by interpolating the
  CSV at its own communication times, an ulp or so off the CSV's (measured: at most
  7.6e-13 N on F_hitch_y, 5.3e-14 m on X).
- The FMI 2.0 win64 entries run under Wine through the C host (native/host.c --run,
  cross-compiled with mingw-w64; it reads the CSV's inputs exactly) and match the
  reference within the same band (measured: the vehicle bitwise but for 5.6e-17 m/s^2 on
  a_hitch_y, the wheel 4.2e-12 N on F_hitch_y: the Windows C library's functions round
  differently from glibc's in the last bit).  Not run under Wine: the FMI 3.0 DLLs (the
  host speaks FMI 2.0).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _tools import require  # noqa: E402
from conftest import CAR, CAR3, FMI3  # noqa: E402

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def layout(built, tmp_path_factory):
    from towedwheel.fmu_build.cross_check import write_cross_check
    fmus = {("TowedWheelNative", "2.0"): built.fmu(), ("TowedWheelNative", "3.0"): built.fmu(FMI3),
            ("TowingVehicleNative", "2.0"): built.fmu(CAR),
            ("TowingVehicleNative", "3.0"): built.fmu(CAR3),
            ("TowedWheel", "2.0"): built.fmu("TowedWheel")}
    root = tmp_path_factory.mktemp("xc")
    return root, write_cross_check(root, fmus)


def _entry(d):
    from fmpy.cross_check.validate_vendor_repo import read_csv
    from fmpy.util import read_ref_opt_file
    name = d.name
    return (name, read_csv(str(d / f"{name}_in.csv")), read_csv(str(d / f"{name}_ref.csv")),
            read_ref_opt_file(str(d / f"{name}_ref.opt")))


def _close(got, ref, where):
    for n in ref.dtype.names[1:]:
        scale = max(1.0, float(np.max(np.abs(ref[n]))))
        d = float(np.max(np.abs(got[n] - ref[n])))
        print(f"{where}: max |{n} - ref| = {d:.3g}")
        assert d <= 1e-9 * scale, (where, n, d)


def test_layout_and_validator(layout):
    from fmpy.cross_check.validate_vendor_repo import validate_repo, validate_test_fmu
    root, dirs = layout
    fmu_count, result_count, problems = validate_repo(str(root))
    print(f"validate_repo: {len(problems)} problems, {fmu_count} FMUs, {result_count} results")
    assert problems == [] and fmu_count == len(dirs) == 9 and result_count == 0
    for d in dirs:
        assert validate_test_fmu(str(d)) == [], d             # the 3.0 entries too
        name = d.name
        assert sorted(p.name for p in d.iterdir()) == sorted(
            [f"{name}.fmu", f"{name}_in.csv", f"{name}_ref.csv", f"{name}_ref.opt",
             f"{name}_cc.log", "ReadMe.md"])
    plats = {(d.parts[-6], d.parts[-4], d.name) for d in dirs}
    assert ("2.0", "win64", "TowedWheel") not in plats          # pythonfmu: linux64 only
    assert ("3.0", "win64", "TowingVehicleNative") in plats


def test_fmpy_from_the_input_files_matches_the_references(layout, built):
    import fmpy
    from fmpy.cross_check import validate_result
    root, dirs = layout
    for d in dirs:
        if d.parts[-4] != "linux64":
            continue
        name, inp, ref, opt = _entry(d)
        fmu = str(d / f"{name}.fmu")
        if name == "TowedWheel":
            # a pythonfmu FMU's package stays imported in the process: run the session's
            # extraction of the same file (tests/conftest.py), not a second one
            assert (d / f"{name}.fmu").read_bytes() == built.fmu(name).read_bytes()
            fmu = built.dir(name)
        r = fmpy.simulate_fmu(fmu, stop_time=opt["StopTime"],
                              step_size=opt["StepSize"], output_interval=opt["StepSize"],
                              input=inp, output=list(ref.dtype.names[1:]))
        assert validate_result(r, ref, opt["StartTime"], opt["StopTime"]) is None, d
        assert np.array_equal(r["time"], ref["time"])
        _close(r, ref, f"fmpy {d.parts[-6]} {name}")
    # the references are not the FMU's constants: the runs move (rad, m)
    assert np.ptp(_entry(dirs[0])[2]["psi"]) > 1e-3


def test_win64_entries_under_wine_through_the_c_host(layout, tmp_path_factory):
    import towedwheel.fmu_build as builder
    from fmpy.model_description import read_model_description
    require(shutil.which(builder.MINGW64), "the mingw-w64 cross compiler x86_64-w64-mingw32-gcc")
    require(shutil.which("wine"), "Wine (wine64)")
    root, dirs = layout
    tmp = tmp_path_factory.mktemp("xc_wine")
    exe = tmp / "host.exe"
    r = subprocess.run(builder.host_command(exe, builder.MINGW64), capture_output=True,
                       text=True)
    assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    env = dict(os.environ, WINEPREFIX=str(tmp / "prefix"), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")
    winpath = lambda p: "Z:" + str(Path(p).resolve()).replace("/", "\\")  # noqa: E731
    ran = 0
    for d in dirs:
        if d.parts[-4] != "win64" or d.parts[-6] != "2.0":
            continue
        name, inp, ref, opt = _entry(d)
        unz = tmp / f"unz_{name}"
        import fmpy
        fmpy.extract(str(d / f"{name}.fmu"), str(unz))
        md = read_model_description(str(unz))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        vin = ",".join(str(vr[n]) for n in inp.dtype.names[1:])
        vout = ",".join(str(vr[n]) for n in ref.dtype.names[1:])
        p = subprocess.run(["wine", str(exe), "--run", winpath(unz), name, md.guid,
                            repr(opt["StopTime"]), repr(opt["StepSize"]),
                            winpath(d / f"{name}_in.csv"), vin, vout],
                           capture_output=True, text=True, timeout=600, env=env)
        assert p.returncode == 0, p.stderr[-2000:]
        rows = np.loadtxt(p.stdout.splitlines(), delimiter=",")
        got = np.rec.fromarrays(rows.T, names=list(ref.dtype.names))
        assert rows.shape == (ref.size, len(ref.dtype.names))
        _close(got, ref, f"Wine host {name}")
        ran += 1
    assert ran == 2


def test_wheel_inputs_are_a_velocity_and_its_derivative():
    """The wheel's _in.csv (the module docstring: "velocity and acceleration a consistent
    pair"): a_hitch_y is d/dt of v_hitch_y = A (1 - cos w t), i.e. A w sin w t, and
    a_hitch_x = 0 the derivative of the constant v_hitch_x; checked by central
    differences of the rows.  5e-5 m/s^2: twice the differences' truncation error
    A w^3 STEP^2/6 = 2.6e-5 (A = 0.05 m/s, w = pi rad/s, STEP = 0.01 s); a pair off by
    the factor w would be up to A (w - 1) = 0.11 m/s^2 off."""
    from towedwheel.fmu_build.cross_check import STEP, inputs
    u = inputs("wheel")                       # time, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y
    assert np.allclose(np.diff(u[:, 0]), STEP, rtol=0, atol=1e-12)
    dv = (u[2:, 2] - u[:-2, 2]) / (2 * STEP)
    assert np.max(np.abs(dv - u[1:-1, 4])) < 5e-5
    assert np.ptp(u[:, 1]) == 0.0 and np.all(u[:, 3] == 0.0)
    assert np.max(np.abs(u[:, 4])) > 0.1                  # the sway moves (A w = 0.16 m/s^2)
