"""The FMU: validation, agreement with the native solver, state, importers, bad input.

Built once per session with build_fmu.py; the FMU bundles the compiled core (no numba
compile step for the default fast scheme).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, assert_valid, fmu_fixtures  # noqa: E402,F401
from towedwheel.cosim import ENERGY_NAMES, native_zoh_run  # noqa: E402
from towedwheel.nonlinear.model import OUTPUT_NAMES  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions  # noqa: E402
from towedwheel.nonlinear.solver import make_solver  # noqa: E402
from towedwheel.params import TowedWheelParams  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
COLS = OUTPUT_NAMES + ENERGY_NAMES


fmu_path, unzipped = fmu_fixtures("TowedWheel", "fmu_path", "unzipped")


def test_validate(fmu_path):
    md = assert_valid(fmu_path)
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["v_hitch_x"] == "m/s" and units["k"] == "N/m^2" and units["P_slip"] == "W"
    k = [v for v in md.modelVariables if v.name == "k"][0]
    assert float(k.min) == 1.0 and k.description        # k in [1, 1e10] N/m^2 (issue 18)
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.defaultExperiment.stopTime == "20.0"


def _native(t_comm, inputs, psidot0=-2.0, sliding=True):
    p = TowedWheelParams()  # Table 1 defaults
    s = make_solver(p, SolverOptions(sliding=sliding), psidot0=psidot0, v=float(inputs[0][0]),
                    w=float(inputs[0][1]), wdot=float(inputs[0][2]))
    return native_zoh_run(s, t_comm, inputs)


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_fmpy_agrees_with_native_at_M(unzipped, h):
    """20 s at M with sliding: fmpy and the native solver to 1e-9 rad in psi."""
    t_end = 20.0
    r = fmpy.simulate_fmu(unzipped, stop_time=t_end, output_interval=h,
                          start_values={"psidot0": -2.0}, output=["psi", "P_slip", "W_slip"])
    t = r["time"]
    n = t.size
    assert n == round(t_end / h) + 1                           # the whole run, every step
    inputs = np.tile([TowedWheelParams().v, 0.0, 0.0], (n, 1))
    ref = _native(t, inputs)
    err = np.max(np.abs(r["psi"] - ref[:, COLS.index("psi")]))
    assert err < 1e-9                                          # issue: 1e-9 rad
    assert np.max(np.abs(r["W_slip"] - ref[:, COLS.index("W_slip")])) < 1e-9


def _lane_change_inputs(t):
    """Varying towing speed and a hitch lane change (1 m over 2 s, smooth)."""
    v = 0.2978 + 0.05 * np.sin(2 * np.pi * 0.1 * t)
    T0, T = 5.0, 2.0
    s = np.clip((t - T0) / T, 0.0, 1.0)
    w = np.where((t > T0) & (t < T0 + T), 30 * s ** 2 * (1 - s) ** 2 / T, 0.0)
    wdot = np.where((t > T0) & (t < T0 + T), 60 * s * (1 - s) * (1 - 2 * s) / T ** 2, 0.0)
    return np.stack([v, w, wdot], axis=1)


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_fmpy_time_varying_inputs(unzipped, h):
    t_end = 20.0
    t = np.round(np.arange(0.0, t_end + h / 2, h), 12)
    u = _lane_change_inputs(t)
    sig = np.array(list(zip(t, u[:, 0], u[:, 1], u[:, 2])),
                   dtype=[("time", float), ("v_hitch_x", float), ("v_hitch_y", float), ("a_hitch_y", float)])
    r = fmpy.simulate_fmu(unzipped, stop_time=t_end, output_interval=h, input=sig,
                          start_values={"psidot0": -2.0}, output=["psi", "F_hitch_y"])
    assert np.allclose(r["time"], t, atol=1e-12)
    ref = _native(t, u)
    assert np.max(np.abs(r["psi"] - ref[:, COLS.index("psi")])) < 1e-9
    assert np.max(np.abs(r["F_hitch_y"])) > 0


def test_readme_variable_table_is_current(fmu_path):
    import towedwheel.fmu_build as builder
    text = (ROOT / "docs" / "fmu.md").read_text()
    block = text[text.find(builder.README_START) + len(builder.README_START):
                 text.find(builder.README_END)].strip()
    assert block == builder.variables_table(Path(fmu_path)).strip(), \
        "the variable table of docs/fmu.md is stale: run python build_fmu.py --readme"


def test_fmu_runs_without_numba(fmu_path):
    """The importer needs no numba for the default (fast) scheme: a process in which
    `import numba` fails runs the FMU; the reference scheme then says what it needs."""
    import subprocess
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "import fmpy\n"
        f"r = fmpy.simulate_fmu({fmu_path!r}, stop_time=0.5, output_interval=1e-3,\n"
        "                      start_values={'psidot0': -2.0}, output=['psi'])\n"
        "assert r.size == 501 and abs(r['psi'][-1]) > 0\n"
        "from towedwheel.nonlinear import make_solver\n"
        "from towedwheel.nonlinear.options import SolverOptions\n"
        "from towedwheel.params import TowedWheelParams\n"
        "try:\n"
        "    make_solver(TowedWheelParams(), SolverOptions(scheme='reference', n=20))\n"
        "except ImportError as e:\n"
        "    assert 'numba' in str(e), e\n"
        "else:\n"
        "    raise SystemExit('reference scheme ran without numba')\n"
        "print('ok')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stderr[-2000:]


@pytest.mark.parametrize("model", ["TowedWheel", "TowedWheelNative"])
def test_the_start_speed_is_the_hitch_speed_in_any_direction(built, model):
    """The mesh and the step at initialisation follow the hitch speed |V| =
    hypot(v_hitch_x, v_hitch_y) whatever its direction (docs/fmu.md): a hitch moving
    at 20 m/s along X, at 45 degrees and along -Y gives the same n_mesh and dt_step in
    both FMUs, those of the rule at 20 m/s (tests/_steprule.py; at point M's wheel and
    20 m/s the step is set by the patch transit, so the speed shows in it)."""
    from _fmi import close, slave
    from _steprule import rule_dt, rule_n
    p = TowedWheelParams(v=20.0)
    expect_n = rule_n(p, 20.0)
    expect_dt = rule_dt(p, SolverOptions(), 20.0, expect_n)
    got = []
    for vx, vy in ((20.0, 0.0), (12.0, 16.0), (0.0, -20.0)):
        fmu, vr = slave(built.dir(model), start={"v_hitch_x": vx, "v_hitch_y": vy})
        got.append(tuple(fmu.getReal([vr["n_mesh"], vr["dt_step"]])))
        close(fmu)
    assert got[0][0] == expect_n and got[0][1] == pytest.approx(expect_dt, rel=1e-12)
    assert got[1] == got[0] and got[2] == got[0], got


def test_fmu_log_prints_only_warnings(capsys):
    """FmuLog prints a warning (status 1) to stderr as it comes (its docstring: the
    runs' accuracy warnings); a discard, an error or a fatal message is kept, not printed
    (the error raised for the failed call quotes it, once): stderr is the one warning's
    line, exactly."""
    from towedwheel.importer import FmuLog
    log = FmuLog("TowingVehicleNative")
    for st, msg in ((2, b"input 'F_hitch_y' = nan is not finite"), (3, b"failed"),
                    (4, b"fatal"), (1, b"less accurate than asked")):
        log.logger(None, None, st, b"cat", msg)
    assert capsys.readouterr().err == \
        "towedwheel: TowingVehicleNative warning: less accurate than asked\n"
    assert [st for st, _ in log.messages] == [2, 3, 4, 1]


def test_fmu_log_keeps_warnings_and_reports_only_failures(capsys):
    """FmuLog (towedwheel.importer): every message of status warning (1) or worse is
    kept, a warning is also printed to stderr as it comes (the runs' accuracy warnings,
    fmu_runner's ``accuracy_warnings``, are read from the kept ones), an OK message (0)
    is not kept, and ``error()`` quotes only discard and worse (status >= 2); the FMU's
    doubled '%' (a format string without arguments) comes back single.  Exact strings."""
    from towedwheel.importer import FmuLog
    log = FmuLog("TowedWheel")
    for st, msg in ((0, b"ok"), (1, b"less accurate than asked: 5%% energy_tolerance"),
                    (2, b"input v rejected")):
        log.logger(None, None, st, b"cat", msg)
    assert log.messages == [(1, "less accurate than asked: 5% energy_tolerance"),
                            (2, "input v rejected")]
    assert "towedwheel: TowedWheel warning: less accurate than asked" in capsys.readouterr().err
    assert str(log.error(RuntimeError("doStep failed"))) == \
        "TowedWheel: doStep failed [failed]: input v rejected"


def test_source_hash_covers_each_fmus_slave():
    """source_hash hashes what an FMU bundles: the package, the core's C sources and the
    FMU's slave file (its docstring), so that a changed slave gets a new bundle name.
    The four pythonfmu FMUs share the package and the core and differ only in their
    slaves: their hashes differ pairwise (10 hex digits each)."""
    from towedwheel.fmu_build.pythonfmu import SLAVES, source_hash
    hashes = {model: source_hash(slave) for model, (slave, _) in SLAVES.items()}
    assert all(len(h) == 10 and int(h, 16) >= 0 for h in hashes.values())
    assert len(set(hashes.values())) == len(SLAVES) == 4, hashes


@pytest.mark.parametrize("newest", ["pkg/a.py", "src/TowedWheel.py", "src/native/twcore.c",
                                    "src/native/twcore.h", "src/shim/pythonfmu_status.c"])
def test_ensure_fmu_rebuilds_an_fmu_older_than_any_of_its_sources(tmp_path, monkeypatch,
                                                                  newest):
    """ensure_fmu rebuilds <dist>/<model>.fmu when any file it is made of is newer: the
    package's and the slaves' Python files, the C wrappers and core (native/*.c, *.h: the
    native FMUs are nothing else) and the status shim (shim/*.c).  A made-up tree with
    modification times set by os.utime (exact), the build replaced by a recorder: an FMU
    of time 350 is rebuilt when one file has time 400 (the others 100), and used as it
    is when that file goes back to 300."""
    import os

    import towedwheel.fmu_build as fb
    files = ["pkg/a.py", "src/TowedWheel.py", "src/native/twcore.c", "src/native/twcore.h",
             "src/shim/pythonfmu_status.c"]
    for f in files:
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text("")
        t = 400 if f == newest else 100
        os.utime(tmp_path / f, (t, t))
    dist = tmp_path / "dist"
    dist.mkdir()
    fmu = dist / f"{fb.NATIVE_ID}.fmu"
    fmu.write_text("")
    os.utime(fmu, (350, 350))
    monkeypatch.setattr(fb, "PKG", tmp_path / "pkg")
    monkeypatch.setattr(fb, "SRC", tmp_path / "src")
    monkeypatch.setenv("TOWEDWHEEL_DIST", str(dist))
    calls = []
    monkeypatch.setattr(fb, "build_native", lambda d: calls.append(d) or d / fmu.name)
    assert fb._newest_source() == 400
    assert fb.ensure_fmu() == fmu and calls == [dist]              # older: rebuilt
    os.utime(tmp_path / newest, (300, 300))
    assert fb.ensure_fmu() == fmu and calls == [dist]              # newer: taken as is


def test_the_bundled_core_must_be_newer_than_each_core_source_and_header(tmp_path,
                                                                         monkeypatch):
    """TowedWheel.fmu bundles _native/libtwcore.so: the build refuses a library older than
    any of the core's files, each .c of CORE_SOURCES and each header of CORE_HEADERS (an
    edited header, twcore.h's layout or tw_vars.h's table, changes the compiled code as
    much as a .c), with a BuildError saying to rebuild; a library newer than all is
    taken.  Made-up files with modification times set by os.utime (exact)."""
    import os

    from towedwheel.fmu_build import pythonfmu as pf
    from towedwheel.fmu_build.common import BuildError
    (tmp_path / "pkg" / "_native").mkdir(parents=True)
    (tmp_path / "src" / "native").mkdir(parents=True)
    lib = tmp_path / "pkg" / "_native" / "libtwcore.so"
    lib.write_text("")
    os.utime(lib, (200, 200))
    for f in pf.CORE_SOURCES + pf.CORE_HEADERS:
        (tmp_path / "src" / "native" / f).write_text("")
        os.utime(tmp_path / "src" / "native" / f, (100, 100))
    monkeypatch.setattr(pf, "PKG", tmp_path / "pkg")
    monkeypatch.setattr(pf, "SRC", tmp_path / "src")
    pf._check_core_library()                                       # newer than all
    for f in (pf.CORE_SOURCES[0], pf.CORE_HEADERS[0], pf.CORE_HEADERS[-1]):
        os.utime(tmp_path / "src" / "native" / f, (300, 300))
        with pytest.raises(BuildError, match="is older than its sources"):
            pf._check_core_library()
        os.utime(tmp_path / "src" / "native" / f, (100, 100))
    pf._check_core_library()
