"""Issue 27, item 2: the coupled system anyone can run.

TowedWheelSystem.ssp holds the two native FMUs (TowingVehicleNative, TowedWheelNative):
NTNU's ecos (ecospy 0.7.2) and OSP libcosim (libcosimpy 0.0.6), each installed from
PyPI into a fresh venv with numpy and nothing else (no project, no scipy), run it from
outside the source tree (tests/engines/run_archive.py, which imports neither the
project nor anything but the engine and numpy), and give run_master's trailer angle and
hitch forces to 1e-9 (the same Jacobi scheme; the differences are round-off of the
engines' clocks, printed).

A pythonfmu FMU that cannot import its module (what the archive's pythonfmu car did in
such a venv: "No module named 'scipy'", and ecos went on with it) is an error of the
project's own masters, run_master and the scenario runners, naming the component and
the FMU's message, and no FMU of the system is stepped.
"""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _tools import require  # noqa: E402
from conftest import CAR  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DRIVER = ROOT / "tests" / "engines" / "run_archive.py"
ENGINES = {"ecos": ["ecospy==0.7.2"], "libcosim": ["libcosimpy==0.0.6"]}
NAMES = ["trailer.psi", "trailer.F_hitch_x", "trailer.F_hitch_y", "car.Y"]
T_END = 5.0


def _clean_env():
    """The environment of a user's shell: no PYTHONPATH, no venv of ours."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    return env


@pytest.fixture(scope="session")
def engine_python(tmp_path_factory):
    """engine -> the python of a fresh venv with only that engine's package and numpy
    (pip from PyPI; created once per session)."""
    cache = {}

    def get(engine):
        if engine not in cache:
            d = tmp_path_factory.mktemp(f"venv_{engine}")
            subprocess.run([sys.executable, "-m", "venv", str(d)], check=True,
                           env=_clean_env())
            py = d / "bin" / "python"
            r = subprocess.run([str(py), "-m", "pip", "install", "-q", *ENGINES[engine],
                                "numpy"], capture_output=True, text=True, env=_clean_env())
            require(r.returncode == 0, f"{ENGINES[engine][0]} and numpy from PyPI in a "
                    f"fresh venv (pip said: {r.stderr.strip()[-400:]})")
            cache[engine] = py
        return cache[engine]
    return get


@pytest.fixture(scope="module")
def archive(built, tmp_path_factory):
    import towedwheel.fmu_build as builder
    return builder.build_ssp(tmp_path_factory.mktemp("ssp_native"), built.fmu(),
                             built.fmu(CAR))


def test_archive_holds_no_python(archive):
    with zipfile.ZipFile(archive) as z:
        for comp in ("car", "trailer"):
            with zipfile.ZipFile(z.open(f"resources/{comp}.fmu")) as f:
                names = f.namelist()
                assert not [n for n in names if n.startswith("resources/")], comp
                assert any(n.startswith("binaries/linux64/") for n in names), comp


@pytest.fixture(scope="module")
def master_run(archive):
    """The archive's run by the project's master (run_master), the reference of both
    engines: computed once, on first use (a skipped engine test does not compute it)."""
    cache = {}

    def get():
        if not cache:
            from towedwheel.master import run_master
            cache["ref"] = run_master(archive, T_END, record={
                "trailer": ["psi", "F_hitch_x", "F_hitch_y"], "car": ["Y"]})
        return cache["ref"]
    return get


@pytest.mark.parametrize("engine", ["ecos", "libcosim"])
def test_engine_from_a_fresh_venv_runs_the_archive(engine, engine_python, archive,
                                                    master_run, tmp_path):
    if engine == "ecos":
        require(Path("/usr/lib/x86_64-linux-gnu/libtbb.so.12").exists()
                or subprocess.run(["sh", "-c", "ldconfig -p | grep -q libtbb.so.12"]).returncode
                == 0, "libtbb12 (ecos's runtime)")
    py = engine_python(engine)
    # the venv has the engine and numpy, and nothing of the project
    for mod in ("towedwheel", "scipy", "fmpy", "pythonfmu"):
        r = subprocess.run([str(py), "-c", f"import {mod}"], capture_output=True,
                           cwd=tmp_path, env=_clean_env())
        assert r.returncode != 0, f"{mod} is importable in the fresh venv"
    out = tmp_path / "result.npz"
    # TMPDIR in the test's folder: ecos extracts the archive there and leaves it
    # (ecospy 0.7.2), as a user's own script would
    r = subprocess.run([str(py), str(DRIVER), engine, str(archive), str(T_END), "0.001",
                        str(out), *NAMES], capture_output=True, text=True, cwd=tmp_path,
                       env=dict(_clean_env(), TMPDIR=str(tmp_path)), timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    got = np.load(out)
    ref = master_run()
    assert np.array_equal(got["time"].size, ref["time"].size)
    for nm in NAMES:
        d = float(np.max(np.abs(got[nm] - ref[nm])))
        print(f"{engine} (fresh venv) vs run_master, {T_END:g} s: max |delta {nm}| = {d:.3g}")
        assert d < 1e-9, nm      # the band (measured: see the printed values)
    assert np.max(np.abs(ref["trailer.psi"])) > 0.1               # the lane change moved it


# -- a pythonfmu FMU that cannot import its module ---------------------------------------

def _broken(fmu: Path, dest: Path) -> Path:
    """A copy of the pythonfmu FMU whose slave module imports a module that is not
    there (as TowingVehicle.fmu in a Python without scipy)."""
    with zipfile.ZipFile(fmu) as a, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as b:
        for info in a.infolist():
            data = a.read(info.filename)
            if info.filename == "resources/TowingVehicle.py":
                data = b"import scipy_is_not_here  # noqa: F401\n" + data
            b.writestr(info, data)
    return dest


@pytest.fixture(scope="module")
def broken_car(built, tmp_path_factory):
    return _broken(built.fmu("TowingVehicle"), tmp_path_factory.mktemp("broken") /
                   "TowingVehicle.fmu")


# the FMU's own message: pythonfmu's findClass fails; in a process that already loaded a
# TowingVehicle slave (this test session) with another error than the missing module
_FAILED = r"(?s)car FMU: Failed to instantiate model \[failed\]: .*\[ctor\] findClass"


def test_masters_report_a_pythonfmu_fmu_that_cannot_import(broken_car, built, monkeypatch,
                                                           tmp_path):
    import towedwheel.master as master
    from towedwheel.importer import FmuError
    from towedwheel.system import read_osp
    steps = []
    monkeypatch.setattr(master._Slave, "do_step", lambda self, t, h: steps.append(t))
    osp = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    # the trailer first: it instantiates, the car then fails
    osp.simulators = {"trailer": Path(built.fmu()), "car": broken_car}
    with pytest.raises(FmuError, match=_FAILED):
        master.run_master(osp, 1.0)
    # the vehicle scenario's runner (its fmpy master)
    from towedwheel.params import load_params
    from towedwheel.scenarios import vehicle_turn
    from towedwheel.scenarios.spec import RunContext
    p = load_params(ROOT / "scenarios" / "params" / "table1_point_M.toml")
    s = vehicle_turn.VehicleTurnSettings(t_end=1.0, libcosim=False)
    with pytest.raises(FmuError, match=_FAILED):
        vehicle_turn.run(p, s, tmp_path / "turn", RunContext(car_fmu=broken_car))
    assert steps == []                                  # nothing of the system stepped
    # the single-FMU runner of the trailer scenarios (fmpy.simulate_fmu)
    from towedwheel.scenarios.fmu_runner import run_fmu
    d = tmp_path / "unz"
    import fmpy
    fmpy.extract(str(broken_car), str(d))
    with pytest.raises(FmuError, match=r"(?s)TowedWheel FMU: Failed to instantiate model"):
        run_fmu(str(d), p, t_end=0.1, h=0.01)


def test_run_master_names_the_missing_module_in_a_fresh_process(broken_car, built, tmp_path):
    """As a user's process meets it: the error names the module that is not there."""
    script = tmp_path / "run.py"
    script.write_text(
        "import sys\n"
        "from pathlib import Path\n"
        "from towedwheel.importer import FmuError\n"
        "from towedwheel.master import run_master\n"
        "from towedwheel.system import read_osp\n"
        "osp = read_osp(sys.argv[1])\n"
        "osp.simulators = {'trailer': Path(sys.argv[2]), 'car': Path(sys.argv[3])}\n"
        "try:\n"
        "    run_master(osp, 1.0)\n"
        "except FmuError as exc:\n"
        "    print(exc)\n"
        "    sys.exit(3)\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "fmu_src"))
    r = subprocess.run([sys.executable, str(script),
                        str(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml"),
                        str(built.fmu()), str(broken_car)], capture_output=True, text=True,
                       env=env, cwd=tmp_path, timeout=300)
    assert r.returncode == 3, r.stdout + r.stderr
    assert "car FMU: Failed to instantiate model" in r.stdout
    assert "No module named 'scipy_is_not_here'" in r.stdout, r.stdout
