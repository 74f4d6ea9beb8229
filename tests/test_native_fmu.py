"""TowedWheelNative.fmu: the compiled core under an FMI 2.0 wrapper, no Python inside.

Against the native solver (the same C core through ctypes: the trajectories must agree
to 1e-12 rad, and are in fact bitwise equal), a C host with no Python in its process,
libcosim, a rebuild from the FMU's own sources/, plain fmpy subprocesses (exit codes),
the binary's symbols, and every FMI status case of the issue.
"""

import math
import os
import subprocess
import sys
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, close, initialise, ramp_lane_change, run_steps, slave  # noqa: E402
from _steprule import rule_n  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackLoggerTYPE, fmi2False,  # noqa: E402
                       fmi2ModelExchange)
from fmpy.model_description import read_model_description  # noqa: E402
from towedwheel.cosim import ALL_NAMES, native_zoh_run  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions  # noqa: E402
from towedwheel.nonlinear.solver import make_solver  # noqa: E402
from towedwheel.params import TowedWheelParams  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
import towedwheel.fmu_build as builder  # noqa: E402

M = TowedWheelParams()
T_END = 20.0


@pytest.fixture(scope="session")
def native_fmu(built):
    return built.fmu("TowedWheelNative")


@pytest.fixture(scope="session")
def native_dir(built):
    return Path(built.dir("TowedWheelNative"))


@pytest.fixture(scope="session")
def host_exe(tmp_path_factory):
    """The C host (fmu_src/native/host.c), compiled here."""
    exe = tmp_path_factory.mktemp("host") / "host"
    r = subprocess.run(builder.host_command(exe), capture_output=True, text=True)
    assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    return exe


def native_solver_run(t, u, psidot0=-2.0, **opts):
    s = make_solver(M, SolverOptions(**opts), psidot0=psidot0, v=float(u[0, 0]),
                    w=float(u[0, 1]), wdot=float(u[0, 2]))
    return native_zoh_run(s, t, u)


def fmpy_run(fmu_dir, t, u, names, psidot0=-2.0, h=1e-3):
    sig = np.array(list(zip(t, u[:, 0], u[:, 1], u[:, 2])),
                   dtype=[("time", float), ("v_hitch_x", float), ("v_hitch_y", float), ("a_hitch_y", float)])
    return fmpy.simulate_fmu(str(fmu_dir), stop_time=float(t[-1]), output_interval=h,
                             input=sig, start_values={"psidot0": psidot0},
                             output=list(names))


@pytest.mark.parametrize("rule", ["kinetic", "paper"])
def test_sliding_rule_parameter_is_the_solvers(native_dir, rule):
    """The FMU's String parameter sliding_rule (default 'kinetic') runs the solver's rule:
    2 s at M with sliding, bitwise the native solver's psi and W_slip at 1 ms; the two
    rules give different trajectories (the parameter is not ignored)."""
    h = 1e-3
    t = np.round(np.arange(0.0, 2.0 + h / 2, h), 12)
    u = np.column_stack([np.full(t.size, M.v), np.zeros(t.size), np.zeros(t.size)])
    fmu, vr = slave(native_dir, "rule", start={"psidot0": -2.0, "sliding_rule": rule})
    assert fmu.getString([vr["sliding_rule"]]) == [rule.encode()]
    got = []
    k = np.arange(t.size - 1)
    for kk in k:                       # the master's times k h, as the C host test
        fmu.doStep(kk * h, h)
        got.append(fmu.getReal([vr["psi"], vr["W_slip"]]))
    close(fmu)
    tc = np.concatenate([[0.0], k * h + h])
    ref = native_solver_run(tc, u, sliding_rule=rule)[1:]
    got = np.array(got)
    assert np.array_equal(got[:, 0], ref[:, ALL_NAMES.index("psi")])
    assert np.array_equal(got[:, 1], ref[:, ALL_NAMES.index("W_slip")])
    other = native_solver_run(tc, u, sliding_rule="paper" if rule == "kinetic" else "kinetic")
    assert not np.array_equal(other[1:, ALL_NAMES.index("psi")], got[:, 0])
    if rule == "kinetic":
        assert SolverOptions().sliding_rule == "kinetic"        # the default, both sides


def test_vars_header_is_current():
    """tw_vars.h is generated from towedwheel.fmu_interface.VARIABLES (no drift), on disk
    and as committed: a build in the source tree rewrites the file, so once one has run
    only the committed text can show a header left stale in the repository (an installed
    package then refuses to build its FMUs: check_vars_header)."""
    from _tools import committed_text
    assert builder.VARS_HEADER.read_text() == builder.vars_header(), \
        "fmu_src/native/tw_vars.h is stale: run python build_fmu.py"
    head = committed_text(builder.VARS_HEADER)
    assert head is None or head == builder.vars_header(), \
        "the committed fmu_src/native/tw_vars.h is stale: commit the regenerated file"


def test_validate_and_same_variables_as_pythonfmu(native_fmu, built):
    r = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(native_fmu)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr
    py_fmu = built.fmu("TowedWheel")
    a = read_model_description(str(native_fmu))
    b = read_model_description(str(py_fmu))
    assert a.coSimulation.modelIdentifier == "TowedWheelNative"
    assert a.coSimulation.canGetAndSetFMUstate and a.coSimulation.canSerializeFMUstate
    assert len(a.modelVariables) == len(b.modelVariables)
    for va, vb in zip(a.modelVariables, b.modelVariables):
        for attr in ("name", "valueReference", "type", "causality", "variability", "unit",
                     "description", "min", "max"):
            assert getattr(va, attr) == getattr(vb, attr), (va.name, attr)
        if va.type == "Real" and vb.start is not None:
            assert float(va.start) == float(vb.start), va.name
        else:
            assert str(va.start).lower() == str(vb.start).lower(), va.name
    with zipfile.ZipFile(native_fmu) as z:
        names = set(z.namelist())
    assert {"binaries/linux64/TowedWheelNative.so", "sources/buildDescription.xml"} <= names
    # every C file the binary is built from and every header they include (the core's
    # files after issue 26's split: CORE_SOURCES)
    assert {f"sources/{f}" for f in builder.NATIVE_SOURCES + builder.NATIVE_HEADERS} <= names
    assert set(builder.CORE_SOURCES) <= set(builder.NATIVE_SOURCES)


def test_compiles_without_warnings(tmp_path):
    """C99, -Wall -Wextra (and -pedantic) clean: the core, the FMI wrappers, the C host;
    and -Wconversion -Wshadow clean too (issue 26, item 4): every C file of
    fmu_src/native (the core's files, both wrappers, both models, the vehicle's core)."""
    _, warnings = builder.compile_native(builder.NATIVE, tmp_path / "a.so")
    assert warnings.strip() == ""
    every = {f.name for f in builder.NATIVE.glob("*.c")}
    assert set(builder.NATIVE_SOURCES) | set(builder.NATIVE3_SOURCES) <= every
    files = sorted(str(builder.NATIVE / f) for f in every - {"host.c"})
    # host.c without -pedantic: dlsym's object pointer becomes a function pointer
    # (POSIX allows it, ISO C does not)
    for pedantic, srcs in ((["-pedantic"], files), ([], [str(builder.NATIVE / "host.c")])):
        r = subprocess.run(["gcc", "-std=c99", *pedantic, "-Wall", "-Wextra", "-Wconversion",
                            "-Wshadow", "-fsyntax-only", f"-I{builder.fmi_include_dir()}",
                            f"-I{builder.NATIVE}", *srcs],
                           capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr.strip() == "", r.stderr


def test_setup_builds_the_core_from_the_same_files():
    """setup.py's libtwcore (its own lists: it runs before the package is importable) is
    built from the core's files of towedwheel.fmu_build.native, with their headers as
    dependencies; the C core has no other .c file."""
    import ast
    tree = ast.parse((ROOT / "setup.py").read_text())
    lists = {t.id: ast.literal_eval(node.value) for node in ast.walk(tree)
             if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)
             and t.id in ("CORE_SOURCES", "CORE_HEADERS")}
    assert tuple(lists["CORE_SOURCES"]) == builder.CORE_SOURCES
    assert tuple(lists["CORE_HEADERS"]) == builder.CORE_HEADERS
    fmu_side = {"fmi2Functions.c", "fmi3Functions.c", "tw_fmu.c", "tw_model.c", "tv_model.c",
                "tvcore.c", "host.c"}
    assert {f.name for f in builder.NATIVE.glob("*.c")} - fmu_side == set(builder.CORE_SOURCES)


def test_no_python_symbols(native_dir):
    so = native_dir / "binaries" / "linux64" / "TowedWheelNative.so"
    r = subprocess.run(["nm", "-D", "--undefined-only", str(so)], capture_output=True,
                       text=True, check=True)
    undefined = [ln.split()[-1] for ln in r.stdout.splitlines() if ln.strip()]
    assert undefined and not [s for s in undefined if s.startswith(("Py", "_Py"))]
    r = subprocess.run(["ldd", str(so)], capture_output=True, text=True)
    assert "python" not in r.stdout.lower()


def test_native_fmu_equals_native_solver_ramp_lane_change(native_dir):
    """20 s at M with sliding, speed ramp and hitch lane change, h = 1 ms: the issue
    asks 1e-12 rad; the same C code gives the same bits."""
    h = 1e-3
    t = np.round(np.arange(0.0, T_END + h / 2, h), 12)
    u = ramp_lane_change(t)
    r = fmpy_run(native_dir, t, u, ["psi", "W_slip", "F_hitch_y", "q_p05", "psi_rel"])
    assert np.allclose(r["time"], t, atol=1e-12) and r.size == t.size
    ref = native_solver_run(t, u)
    err = np.max(np.abs(r["psi"] - ref[:, ALL_NAMES.index("psi")]))
    # issue: 1e-12 rad. Not bitwise: fmpy interpolates the input table at its own time
    # points (k h summed), which moves the ramp's values by an ulp or so; the C host
    # below, given the inputs exactly, is bitwise equal to the solver
    assert err < 1e-12
    # psi_rel (rad) against the direction of the input held over the step just taken
    for name, tol in (("W_slip", 1e-11), ("F_hitch_y", 1e-9), ("q_p05", 1e-14),
                      ("psi_rel", 1e-12)):
        # J, N, m: the same rounding noise carried to outputs of larger magnitude
        assert np.max(np.abs(r[name] - ref[:, ALL_NAMES.index(name)])) < tol, name
    assert np.max(ref[:, ALL_NAMES.index("W_slip")]) > 1.0     # sliding happened (J)
    assert np.max(np.abs(r["F_hitch_y"])) > 1.0                 # the lane change acted (N)


def test_native_fmu_equals_pythonfmu_fmu(native_dir, built):
    """TowedWheel.fmu (pythonfmu, bundling the same library) gives the same bits."""
    py_fmu = built.dir("TowedWheel")
    kw = dict(stop_time=5.0, output_interval=1e-2, start_values={"psidot0": -2.0},
              output=["psi", "W_slip", "E_dissipated", "q_p10"])
    a = fmpy.simulate_fmu(str(native_dir), **kw)
    b = fmpy.simulate_fmu(str(py_fmu), **kw)
    for name in kw["output"]:
        assert np.array_equal(a[name], b[name]), name


def _host(host_exe, fmu_dir, t_end, h, psidot0, inputs=None, tmp_path=None):
    arg = "-"
    if inputs is not None:
        arg = str(tmp_path / "inputs.csv")
        np.savetxt(arg, inputs, delimiter=",", fmt="%.17g")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    r = subprocess.run([str(host_exe), str(fmu_dir), repr(t_end), repr(h), repr(psidot0),
                        arg], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    return np.loadtxt(r.stdout.splitlines(), delimiter=",")


def test_c_host_equals_native_solver_and_fmpy(host_exe, native_dir, tmp_path):
    """A C program (dlopen, no Python in its process) with the ramp and lane change:
    bitwise the native solver's trajectory, and fmpy's result to 1e-12 rad."""
    h = 1e-3
    t = np.round(np.arange(0.0, T_END + h / 2, h), 12)
    u = ramp_lane_change(t)
    out = _host(host_exe, native_dir, T_END, h, -2.0, u[:-1], tmp_path)
    assert out.shape == (t.size - 1, 4)
    # the host calls doStep(k h, h): the FMU's clock is t + h, i.e. k h + h (the master's
    # numbers, not (k + 1) h); the same communication times for the solver
    k = np.arange(t.size - 1)
    ref = native_solver_run(np.concatenate([[0.0], k * h + h]), u)[1:]
    # its first column: the time reached after step k, (k + 1) h (printed with %.17g:
    # the same double)
    assert np.array_equal(out[:, 0], (k + 1) * h)
    assert np.array_equal(out[:, 1], ref[:, ALL_NAMES.index("psi")])      # same bits
    assert np.array_equal(out[:, 2], ref[:, ALL_NAMES.index("W_slip")])
    r = fmpy_run(native_dir, t, u, ["psi", "W_slip", "P_slip"])
    assert np.max(np.abs(out[:, 1] - r["psi"][1:])) < 1e-12     # rad (fmpy's inputs)
    # constant inputs: the grid trajectory is the same; the outputs differ only by the
    # interpolation at fmpy's communication times ((k + 1) h, not k h + h: an ulp of t)
    c = _host(host_exe, native_dir, 5.0, h, -2.0)
    rc = fmpy.simulate_fmu(str(native_dir), stop_time=5.0, output_interval=h,
                           start_values={"psidot0": -2.0}, output=["psi"])
    assert np.max(np.abs(c[:, 1] - rc["psi"][1:])) < 1e-13     # rad: psidot * ulp(t)


def test_c_host_refuses_an_inputs_file_one_row_short(host_exe, native_dir, tmp_path):
    """10 steps need 10 input rows: 9 rows are refused before the FMU is loaded (exit 2,
    the counts named, nothing printed), not run with a row read past the file's end."""
    u = np.tile([0.2978, 0.0, 0.0], (9, 1))
    csv = tmp_path / "short.csv"
    np.savetxt(csv, u, delimiter=",", fmt="%.17g")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    r = subprocess.run([str(host_exe), str(native_dir), "0.01", "0.001", "-2.0", str(csv)],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2 and "9 input rows, 10 needed" in r.stderr, r.stderr
    assert r.stdout == ""
    np.savetxt(csv, np.tile([0.2978, 0.0, 0.0], (10, 1)), delimiter=",", fmt="%.17g")
    r = subprocess.run([str(host_exe), str(native_dir), "0.01", "0.001", "-2.0", str(csv)],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 10, r.stderr


def test_c_host_reaches_t_end_when_t_end_over_h_rounds_below_the_count(host_exe, native_dir):
    """t_end = 0.3 s in steps of h = 0.1 s is 3 steps (the usage: from t = 0 to t_end),
    although the double 0.3/0.1 is 2.9999999999999996: 3 rows, the last at 3 h (the
    host prints (k + 1) h: 0.30000000000000004, within 1e-15 s of t_end)."""
    assert 0.3 / 0.1 < 3.0                                  # the case that tells
    out = _host(host_exe, native_dir, 0.3, 0.1, -2.0)
    assert out.shape == (3, 4)
    assert abs(out[-1, 0] - 0.3) <= 1e-15


def test_c_host_stops_with_status_4_at_a_refused_step(host_exe, native_dir, tmp_path):
    """doStep with v_hitch_x = -2000 m/s at the 11th step (outside its range [-150,
    150]): fmi2Discard, and the host stops with exit status 4 (a step or a get that
    failed; 2 is the arguments or the binary, 3 the FMU's set-up), the FMU's message on
    stderr, the 10 good rows printed (the Linux host; the win64 one:
    tests/test_windows_wine.py)."""
    u = np.tile([0.2978, 0.0, 0.0], (20, 1))
    u[10, 0] = -2000.0
    csv = tmp_path / "bad.csv"
    np.savetxt(csv, u, delimiter=",", fmt="%.17g")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    r = subprocess.run([str(host_exe), str(native_dir), "0.02", "0.001", "-2.0", str(csv)],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 4, (r.returncode, r.stderr[-1500:])
    assert "status 2" in r.stderr and "'v_hitch_x'" in r.stderr
    assert len(r.stdout.splitlines()) == 10


def _host_rc(host_exe, args, stdout=subprocess.PIPE):
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    r = subprocess.run([str(host_exe), *map(str, args)], stdout=stdout,
                       stderr=subprocess.PIPE, text=True, timeout=60, env=env)
    return r.returncode, r.stderr


@pytest.mark.parametrize("t_end,h,psidot0,says", [
    ("abc", "0.001", "-2", "t_end = 'abc' is not a number in (0, 1000000000]"),
    ("-1", "0.001", "-2", "t_end = '-1'"),
    ("nan", "0.001", "-2", "t_end = 'nan'"),
    ("1e300", "0.001", "-2", "t_end = '1e300'"),
    ("0.01", "0", "-2", "h = '0' is not a number in (0, 0.01]"),
    ("0.01", "-0.001", "-2", "h = '-0.001'"),
    ("0.01", "nan", "-2", "h = 'nan'"),
    ("0.01", "1", "-2", "h = '1'"),
    ("1e9", "1e-3", "-2", "steps: at most 1000000000"),
    ("0.01", "0.001", "abc", "psidot0 = 'abc' is not a finite number"),
    ("0.01", "0.001", "nan", "psidot0 = 'nan'"),
])
def test_c_host_refuses_bad_numbers(host_exe, native_dir, tmp_path, t_end, h, psidot0, says):
    """t_end, h, psidot0 not numbers, out of their ranges, or too many steps: exit 2 and
    a one-line error naming the value and its range (before: atof read 'abc' as 0 and
    the host exited 0 having run no step, or ran psidot0 = 0; t_end = 1e9 with an
    inputs file was a segfault, malloc of 1e12 rows unchecked)."""
    csv = tmp_path / "u.csv"
    np.savetxt(csv, np.tile([0.2978, 0.0, 0.0], (10, 1)), delimiter=",", fmt="%.17g")
    rc, err = _host_rc(host_exe, [native_dir, t_end, h, psidot0, csv])
    assert rc == 2 and says in err and len(err.splitlines()) == 1, (rc, err)


@pytest.mark.parametrize("rows,says", [
    (["0.2978,0,0,5"] * 10, "line 1 '0.2978,0,0,5' is not 3 comma-separated numbers"),
    (["0.2978,abc,0"] * 10, "line 1 '0.2978,abc,0' is not 3"),
    (["0.2978,0,0"] * 9 + ["0.2978,0,0x"], "line 10 '0.2978,0,0x'"),
    (["v,w,a"] + ["0.2978,0,0"] * 10, "line 1 'v,w,a'"),
    ([], "0 input rows, 10 needed"),
])
def test_c_host_refuses_a_malformed_inputs_file(host_exe, native_dir, tmp_path, rows, says):
    """Every row of inputs.csv exactly three numbers: a fourth column, text, a header
    are exit 2 naming the line (before: a last row's trailing text or column was read as
    its numbers and the host ran on)."""
    csv = tmp_path / "u.csv"
    csv.write_text("".join(r + "\n" for r in rows))
    rc, err = _host_rc(host_exe, [native_dir, "0.01", "0.001", "-2.0", csv])
    assert rc == 2 and says in err, (rc, err)


def test_c_host_refuses_extra_arguments_and_reports_a_failed_output(host_exe, native_dir):
    """A 6th argument other than 'quiet', or a 7th: usage, exit 2 (before: ignored); the
    output not written (a full disk, /dev/full): exit 5 (before: 0)."""
    for extra in (["-", "loud"], ["-", "quiet", "more"]):
        rc, err = _host_rc(host_exe, [native_dir, "0.01", "0.001", "-2", *extra])
        assert rc == 2 and "usage" in err, (rc, err)
    if os.path.exists("/dev/full"):
        with open("/dev/full", "w") as full:
            rc, err = _host_rc(host_exe, [native_dir, "0.01", "0.001", "-2"], stdout=full)
        assert rc == 5 and "writing the output" in err, (rc, err)


def test_c_host_run_refuses_bad_value_references_and_rows(host_exe, native_dir, tmp_path):
    """host --run: value references not a list of integers (text, a trailing comma, more
    than 64) exit 2 naming them (before: 'abc' was no output, silently); the rows' t must
    be k h: rows unsorted or repeated are exit 2 naming the line (before: t ignored)."""
    from fmpy.model_description import read_model_description
    md = read_model_description(str(native_dir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    t = np.round(np.arange(11) * 1e-3, 12)
    good = np.column_stack([t, np.full(t.size, 0.2978)])
    csv = tmp_path / "in.csv"

    def run(rows, vin, vout):
        np.savetxt(csv, rows, delimiter=",", fmt="%.17g", header="time,v_hitch_x",
                   comments="")
        return _host_rc(host_exe, ["--run", native_dir, "TowedWheelNative", md.guid,
                                   "0.01", "0.001", csv, vin, vout])
    vin, vout = str(vr["v_hitch_x"]), str(vr["psi"])
    assert run(good, vin, vout)[0] == 0
    for bad_in, bad_out, says in (("abc", vout, "<input vrs> = 'abc'"),
                                  (vin, vout + ",", "<output vrs> = "),
                                  (vin, ",".join([vout] * 65), "at most 64")):
        rc, err = run(good, bad_in, bad_out)
        assert rc == 2 and says in err, (rc, err)
    for rows in (good[[0, 1, 3, 2, 4, 5, 6, 7, 8, 9, 10]], good[[0, 1, 1, 2, 3, 4, 5, 6, 7, 8, 9]]):
        rc, err = run(rows, vin, vout)
        assert rc == 2 and "line 4 has t = " in err and "step 2 is at t = 0.002" in err, err


def test_rebuilt_from_sources_gives_same_results(native_fmu, native_dir, tmp_path):
    """Unzip, delete the binary, compile sources/ with gcc, run: the same numbers."""
    d = tmp_path / "rebuilt"
    fmpy.extract(str(native_fmu), str(d))
    so = d / "binaries" / "linux64" / "TowedWheelNative.so"
    so.unlink()
    src = d / "sources"
    r = subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared",
                        f"-I{builder.fmi_include_dir()}", f"-I{src}",
                        *[str(src / f) for f in builder.NATIVE_SOURCES], "-o", str(so), "-lm"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    kw = dict(stop_time=5.0, output_interval=1e-3, start_values={"psidot0": -2.0},
              output=["psi", "W_slip"])
    a = fmpy.simulate_fmu(str(d), **kw)
    b = fmpy.simulate_fmu(str(native_dir), **kw)
    assert np.array_equal(a["psi"], b["psi"]) and np.array_equal(a["W_slip"], b["W_slip"])


def test_fmpy_compile_platform_binary(native_fmu, tmp_path):
    """fmpy's own build from sources/ (what an importer on another platform does)."""
    import shutil
    if shutil.which("cmake") is None:
        pytest.skip("fmpy.build.build_platform_binary needs cmake")
    from fmpy.build import build_platform_binary
    d = tmp_path / "fmpy_built"
    fmpy.extract(str(native_fmu), str(d))
    shutil.rmtree(d / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(d, build_dir=tmp_path / "build")
    kw = dict(stop_time=2.0, output_interval=1e-2, start_values={"psidot0": -2.0},
              output=["psi"])
    a = fmpy.simulate_fmu(str(d), **kw)
    b = fmpy.simulate_fmu(str(native_fmu), **kw)
    assert np.max(np.abs(a["psi"] - b["psi"])) < 1e-12        # rad; other flags, same code


def _fmu_md_build_lines() -> list[str]:
    """The command lines of docs/fmu.md's block "builds it for another platform"."""
    text = (ROOT / "docs" / "fmu.md").read_text()
    block = text.split("builds it for another\nplatform:\n\n```\n", 1)[1].split("```", 1)[0]
    return [ln.split("   #", 1)[0].strip() for ln in block.splitlines() if ln.strip()]


def test_the_docs_fmpy_build_line_runs_as_written(native_fmu, tmp_path):
    """docs/fmu.md's fmpy line, copied as it stands, in a folder holding the FMU, builds a
    binary that runs.  Until probe24e it handed fmpy the relative folder 'twn', which
    fmpy 0.3.32's CMake looks for under its own c-code folder: "Cannot find source file:
    twn/sources/fmi2Functions.c", exit status 1."""
    import shutil
    if shutil.which("cmake") is None:
        pytest.skip("fmpy.build.build_platform_binary needs cmake")
    (line,) = [ln for ln in _fmu_md_build_lines() if ln.startswith("python -c ")]
    code = line[len("python -c "):].strip().strip('"')
    shutil.copy(native_fmu, tmp_path / "TowedWheelNative.fmu")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    d = tmp_path / "twn"
    assert (d / "binaries" / "linux64" / "TowedWheelNative.so").is_file()
    kw = dict(stop_time=2.0, output_interval=1e-2, start_values={"psidot0": -2.0},
              output=["psi"])
    a = fmpy.simulate_fmu(str(d), **kw)
    b = fmpy.simulate_fmu(str(native_fmu), **kw)
    assert np.max(np.abs(a["psi"] - b["psi"])) < 1e-12        # rad; other flags, same code


def test_the_docs_compiler_lines_list_the_fmus_c_sources():
    """docs/fmu.md's cc (macOS) and cl (MSVC) lines name every C file the FMU's sources/
    holds, no more: a source added to the core and not to the doc leaves an importer
    with undefined symbols."""
    want = sorted(builder.NATIVE_SOURCES)
    for tool in ("cc ", "cl "):
        (line,) = [ln for ln in _fmu_md_build_lines() if ln.startswith(tool)]
        got = sorted(w.replace("\\", "/").split("/", 1)[1] for w in line.split()
                     if w.endswith(".c"))
        assert got == want, tool


EXIT_SCRIPT = ROOT / "benchmarks" / "fmu_exit_runs.py"


def test_plain_fmpy_subprocess_runs_exit_cleanly(native_fmu):
    """Plain subprocesses (no os._exit) that run the FMU through fmpy: every exit code 0
    (the issue's 30 runs: python benchmarks/fmu_exit_runs.py --runs 30)."""
    r = subprocess.run([sys.executable, str(EXIT_SCRIPT), "--fmu", str(native_fmu),
                        "--runs", "4", "--t-end", "1"], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4 runs, 0 non-zero exit codes" in r.stdout


# -- FMI semantics ---------------------------------------------------------------------


# the statuses both FMUs share: tests/test_fmu_life_cycle.py; what only this one refuses:


def test_fixed_parameter_after_initialisation_is_error(native_dir):
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, start={"psidot0": -2.0})
    k0 = fmu.getReal([vr["k"]])[0]
    with pytest.raises(FMICallException) as e:
        fmu.setReal([vr["k"]], [1.0])
    assert e.value.status == 3
    assert fmu.getReal([vr["k"]])[0] == k0                      # value unchanged
    assert any("parameter 'k' is fixed" in m for _, m in log.messages)
    with pytest.raises(FMICallException):
        fmu.setInteger([vr["n"]], [50])
    assert fmu.getInteger([vr["n"]])[0] == SolverOptions().n     # the default, unchanged
    fmu.doStep(0.0, 1e-3)                                       # still usable
    close(fmu)


def test_do_step_before_initialisation_is_error(native_dir):
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, init=False, enter=False)
    with pytest.raises(FMICallException) as e:
        fmu.doStep(0.0, 1e-3)
    assert e.value.status == 3
    assert any("fmi2ExitInitializationMode first" in m for _, m in log.messages)
    initialise(fmu, vr, {"psidot0": -2.0})                           # then it works
    fmu.doStep(0.0, 1e-3)
    close(fmu)


def test_incompatible_state_is_error_previous_kept(native_dir):
    log = Logger()
    a, vr = slave(native_dir, "a", logger=log, start={"psidot0": -2.0})
    b, _ = slave(native_dir, "b", logger=log, start={"psidot0": -2.0, "n": 50})
    run_steps(b, vr, 0.0, 0.1, 1e-3)
    st_b = b.getFMUstate()
    run_steps(a, vr, 0.0, 0.1, 1e-3)
    st_a = a.getFMUstate()
    ref = run_steps(a, vr, 0.1, 0.2, 1e-3)
    a.setFMUstate(st_a)
    with pytest.raises(FMICallException) as e:
        a.setFMUstate(st_b)
    assert e.value.status == 3
    assert any("n = 50" in m and "previous state kept" in m for _, m in log.messages)
    assert np.array_equal(run_steps(a, vr, 0.1, 0.2, 1e-3), ref)     # previous state kept
    with pytest.raises(FMICallException) as e:
        a.deSerializeFMUstate(b"not a state" * 10)
    assert e.value.status == 3
    a.freeFMUstate(st_a)
    b.freeFMUstate(st_b)
    close(a, b)


# -- the rest of the project takes either FMU ------------------------------------------

def test_scenario_runner_and_vehicle_master_either_fmu_same_results(native_fmu, built):
    """The scenarios' fmpy runner and the vehicle master (fmpy Jacobi, towing vehicle FMU)
    with TowedWheelNative.fmu or TowedWheel.fmu: the same numbers."""
    from towedwheel.master import run_master
    from towedwheel.fmu_build import DEFAULT_MODEL
    from towedwheel.scenarios.fmu_runner import run_fmu
    from towedwheel.importer import unzipped
    from towedwheel.scenarios.vehicle import VehicleLaneChangeSettings, system_for

    assert DEFAULT_MODEL == "TowedWheelNative"
    py_fmu = built.fmu("TowedWheel")
    names = ["psi", "W_slip", "F_hitch_y"]
    a = run_fmu(unzipped(native_fmu), M, t_end=3.0, h=1e-3, psidot0=-2.0, outputs=names)
    b = run_fmu(unzipped(py_fmu), M, t_end=3.0, h=1e-3, psidot0=-2.0, outputs=names)
    for name in names:
        assert np.array_equal(a[name], b[name]), name
    car = built.fmu("TowingVehicle")
    rec = {"car": ["Y"], "trailer": ["psi", "F_hitch_y"]}
    s = VehicleLaneChangeSettings()
    runs = [run_master(system_for(0.6, s, fmu=f, car_fmu=car, h=1e-3), 2.0, record=rec)
            for f in (native_fmu, py_fmu)]
    for key in ("trailer.psi", "trailer.F_hitch_y", "car.Y"):
        assert np.array_equal(runs[0][key], runs[1][key]), key


def test_core_layout_matches_the_python_names():
    """The indices hard-coded in twcore.c (the driver: outputs, Hermite channels,
    energies) are those of towedwheel's name tables."""
    from towedwheel._native import layout
    from towedwheel.cosim import ENERGY_NAMES, PROFILE_NAMES
    from towedwheel.nonlinear.model import OUTPUT_NAMES
    assert layout.NOUT == len(OUTPUT_NAMES) and layout.NE == len(ENERGY_NAMES)
    assert layout.NPROF == len(PROFILE_NAMES) and layout.NY == len(ALL_NAMES)
    idx = {n: i for i, n in enumerate(OUTPUT_NAMES)}
    assert (idx["psi"], idx["psidot"], idx["E_stored"], idx["psiddot"]) == (0, 1, 14, 16)
    text = (builder.NATIVE / "twcore.c").read_text()
    assert "const int ipsi = 0, iom = 1, iacc = 16;" in text
    assert "buf[k + 5] = out[14];" in text                     # E = E_stored


def test_missing_library_is_a_clear_import_error(tmp_path):
    """A package copy without libtwcore: the fast scheme raises an ImportError saying how
    to build it (no fallback to another implementation)."""
    import shutil
    src = ROOT / "fmu_src" / "towedwheel"
    shutil.copytree(src, tmp_path / "towedwheel",
                    ignore=shutil.ignore_patterns("*.so", "*.dylib", "*.dll", "__pycache__"))
    code = (
        "import sys\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "from towedwheel.nonlinear import make_solver\n"
        "from towedwheel.nonlinear.options import SolverOptions\n"
        "from towedwheel.params import TowedWheelParams\n"
        "try:\n"
        "    make_solver(TowedWheelParams())\n"
        "except ImportError as e:\n"
        "    print('ImportError:', e)\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300, env=env, cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "ImportError:" in r.stdout and "libtwcore" in r.stdout
    assert "pip install -e ." in r.stdout and "setup.py build_ext --inplace" in r.stdout


def test_calls_out_of_order_and_bad_references_are_errors(native_dir):
    """Every rejected call is fmi2Error with a message, never fmi2Fatal; the instance
    stays usable."""
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, init=False, enter=False)
    def rejected(call, needle):
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == 3, needle
        assert needle in log.messages[-1][1], (needle, log.messages[-1:])

    rejected(lambda: fmu.exitInitializationMode(), "fmi2EnterInitializationMode first")
    rejected(lambda: fmu.getReal([10_000]), "value reference 10000 does not exist")
    rejected(lambda: fmu.setReal([vr["psi"]], [1.0]), "'psi' is an output")
    rejected(lambda: fmu.setReal([vr["n"]], [1.0]),
             f"'n' (value reference {vr['n']}) is not of this type")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    rejected(lambda: fmu.enterInitializationMode(), "allowed only after")
    rejected(lambda: fmu.setupExperiment(startTime=0.0), "allowed only after")
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)
    fmu.terminate()
    with pytest.raises(FMICallException) as e:
        fmu.doStep(1e-3, 1e-3)
    assert e.value.status == 3 and "after fmi2Terminate" in log.messages[-1][1]
    fmu.freeInstance()


def _planar_run(native_dir, frame, h=1e-2, t_end=8.0):
    """The lane change with a speed ramp rotated into the direction `frame`, velocity
    only, differentiate_velocity = true: (native FMU via fmpy, the Python-facing driver)."""
    from towedwheel.cosim import CoSimDriver
    t = np.round(np.arange(0.0, t_end + h / 2, h), 12)
    u = ramp_lane_change(t)
    c, s = math.cos(frame), math.sin(frame)
    vx, vy = c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]
    sig = np.array(list(zip(t, vx, vy, 0 * t, 0 * t)),
                   dtype=[("time", float), ("v_hitch_x", float), ("v_hitch_y", float),
                          ("a_hitch_x", float), ("a_hitch_y", float)])
    r = fmpy.simulate_fmu(str(native_dir), stop_time=t_end, output_interval=h, input=sig,
                          start_values={"psidot0": -2.0, "psi0": frame,
                                        "differentiate_velocity": True},
                          output=["psi", "psi_rel"])
    sol = make_solver(M, SolverOptions(), psi0=frame, psidot0=-2.0, v=vx[0], w=vy[0])
    d = CoSimDriver(sol, differentiate_velocity=True)
    ref = []
    for k in range(t.size - 1):
        d.do_step(t[k], h, vx[k], vy[k])
        ref.append((d.value("psi"), d.value("psi_rel")))
    return r, np.array(ref)


def test_planar_inputs_and_differentiate_velocity(native_dir):
    """Issue 13 through the native FMU: the FMU and the Python-facing driver (the same C
    driver) agree to 1e-9 rad in psi and psi_rel, and psi_rel does not depend on the
    direction of motion (frame invariance, 1e-9 rad)."""
    rel = {}
    for frame in (0.0, 2.3):
        r, ref = _planar_run(native_dir, frame)
        assert np.max(np.abs(r["psi"][1:] - ref[:, 0])) < 1e-9
        assert np.max(np.abs(r["psi_rel"][1:] - ref[:, 1])) < 1e-9
        rel[frame] = r["psi_rel"]
    assert np.max(np.abs(rel[2.3] - rel[0.0])) < 1e-9


# -- the FMI API layer (round mut19f of the mutation check) ----------------------------

def _category_log(log):
    """Replace ``log``'s logger callback by one that also keeps the category: a list of
    (status, category, message), kept alive with ``log``."""
    seen = []

    def cb(env, instance, status, category, message):
        seen.append((status, category.decode(), message.decode(errors="replace")))

    log.cb.logger = fmi2CallbackLoggerTYPE(cb)
    log._cb_alive = log.cb.logger
    return seen


def test_messages_are_logged_under_their_statuses_category(native_dir):
    """FMI 2.0 (2.1.5, the logger; the standardised categories): an fmi2Error's message
    goes to logStatusError and an fmi2Discard's to logStatusDiscard, categories the
    modelDescription declares."""
    md = read_model_description(str(native_dir))
    declared = {c.name for c in md.logCategories}
    log = Logger()
    seen = _category_log(log)
    fmu, vr = slave(native_dir, logger=log, start={"psidot0": -2.0})
    with pytest.raises(FMICallException):
        fmu.setReal([vr["k"]], [1.0])                 # a fixed parameter: fmi2Error
    fmu.setReal([vr["v_hitch_x"]], [math.nan])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)                         # a NaN input: fmi2Discard
    close(fmu)
    errors = [c for st, c, _ in seen if st == 3]
    discards = [c for st, c, _ in seen if st == 2]
    assert errors and set(errors) == {"logStatusError"}, seen      # the Error's category
    assert discards and set(discards) == {"logStatusDiscard"}, seen  # the Discard's
    assert {"logStatusError", "logStatusDiscard"} <= declared, declared  # both declared


def test_enter_initialisation_in_step_mode_is_error(native_dir):
    """FMI 2.0 state machine (4.2.4): fmi2EnterInitializationMode only in the state
    Instantiated; in Step Mode it is fmi2Error, and the parameters stay fixed."""
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, start={"psidot0": -2.0})
    with pytest.raises(FMICallException) as e:
        fmu.enterInitializationMode()
    assert e.value.status == 3                                   # out of order: error
    assert "allowed only after" in log.messages[-1][1]           # logged, saying why
    with pytest.raises(FMICallException):
        fmu.setReal([vr["k"]], [1.0])                            # still Step Mode
    fmu.doStep(0.0, 1e-3)                                        # and still usable
    close(fmu)


def test_first_value_reference_past_the_table_is_error(native_dir):
    """A value reference the modelDescription does not declare is fmi2Error (FMI 2.0,
    2.1.7): the first one past the largest declared, for each getter and setter."""
    md = read_model_description(str(native_dir))
    past = max(v.valueReference for v in md.modelVariables) + 1
    assert past not in {v.valueReference for v in md.modelVariables}   # undeclared
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, init=False, enter=False)
    for call in (lambda: fmu.getReal([past]), lambda: fmu.getInteger([past]),
                 lambda: fmu.getBoolean([past]), lambda: fmu.setReal([past], [0.0])):
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == 3                               # unknown vr: error
        assert f"value reference {past} does not exist" in log.messages[-1][1]
    fmu.freeInstance()


def test_directional_derivative_is_error(native_dir):
    """providesDirectionalDerivative is false: fmi2GetDirectionalDerivative must not
    pretend to answer (FMI 2.0, 4.2.1: only with the capability); fmi2Error, logged."""
    md = read_model_description(str(native_dir))
    assert not md.coSimulation.providesDirectionalDerivative      # not declared
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, start={"psidot0": -2.0})
    with pytest.raises(FMICallException) as e:
        fmu.getDirectionalDerivative([vr["psi"]], [vr["v_hitch_x"]], [1.0])
    assert e.value.status == 3                                   # unsupported: error
    assert "directional derivatives are not supported" in log.messages[-1][1]
    close(fmu)


def test_model_exchange_instantiation_refused(native_dir):
    """The modelDescription declares co-simulation only: fmi2Instantiate with
    fmi2ModelExchange returns NULL (FMI 2.0, 2.1.5) with a logged error."""
    md = read_model_description(str(native_dir))
    assert md.modelExchange is None                               # not declared
    log = Logger()
    lib = FMU2Slave(guid=md.guid, unzipDirectory=str(native_dir),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="me")
    comp = lib.fmi2Instantiate(b"me", fmi2ModelExchange, md.guid.encode(),
                               (native_dir / "resources").as_uri().encode(),
                               byref(log.cb), fmi2False, fmi2False)
    assert comp is None                                           # NULL: refused
    assert log.has(3, "co-simulation")                           # said why
    lib.freeLibrary()


def test_reset_gives_the_start_values_back(native_dir):
    """fmi2Reset puts the FMU in the state after fmi2Instantiate (FMI 2.0, 2.1.6): the
    parameters and inputs set before it read their modelDescription start values."""
    md = read_model_description(str(native_dir))
    start = {v.name: float(v.start) for v in md.modelVariables
             if v.name in ("k", "psidot0", "v_hitch_x")}
    fmu, vr = slave(native_dir, start={"k": 2 * start["k"], "psidot0": -2.0,
                                        "v_hitch_x": 1.5 * start["v_hitch_x"]})
    fmu.doStep(0.0, 1e-3)
    fmu.reset()
    for name, x in start.items():
        assert fmu.getReal([vr[name]])[0] == x, name             # the start value again
    initialise(fmu, vr)
    fmu.doStep(0.0, 1e-3)                                        # usable after the reset
    close(fmu)


@pytest.mark.parametrize("n", [0, 50])
def test_calculated_n_mesh_is_the_mesh_in_use(native_dir, n):
    """n_mesh: n when set, else the rule's choice (modelDescription: "mesh points in
    use"): at the default parameters and start speed, the n of the rule's independent
    transcription (tests/_steprule.py).  Exact (integers)."""
    fmu, vr = slave(native_dir, start={"n": n, "psidot0": -2.0})
    got = fmu.getReal([vr["n_mesh"]])[0]
    close(fmu)
    p = TowedWheelParams()
    assert got == (n if n else rule_n(p, p.v))                   # as set, or the rule's


def test_calculated_dt_step_is_the_fixed_dt(native_dir):
    """dt_step is the internal step in use: with a fixed dt, that dt (identity), not the
    step rule's dt_max; with the rule (dt = 0), at most dt_max."""
    fmu, vr = slave(native_dir, start={"dt": 2e-4, "psidot0": -2.0})
    fmu.doStep(0.0, 1e-3)
    assert fmu.getReal([vr["dt_step"]])[0] == 2e-4               # the fixed step
    close(fmu)
    fmu, vr = slave(native_dir, start={"psidot0": -2.0})
    fmu.doStep(0.0, 1e-3)
    dt, dt_max = fmu.getReal([vr["dt_step"], vr["dt_max"]])
    close(fmu)
    assert 0.0 < dt <= dt_max                                    # the rule's bound


def test_a_string_that_fills_the_buffer_is_refused_the_value_kept(native_dir):
    """fmi2SetString keeps a String parameter in a buffer of TWF_STR = 64 bytes, its
    terminating NUL included (tw_fmu.h): 63 characters are the longest it keeps whole.
    63 characters are taken (fmi2OK, read back whole); 64 are fmi2Error with a message
    and the value before kept (FMI 2.0, 2.1.7: the value reads back as it was set),
    instead of cut to 63 characters with fmi2OK."""
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, init=False, enter=False)
    s63, s64 = "f" * 63, "g" * 64
    fmu.setString([vr["scheme"]], [s63])
    assert fmu.getString([vr["scheme"]]) == [s63.encode()]
    with pytest.raises(FMICallException) as e:
        fmu.setString([vr["scheme"]], [s64])
    assert e.value.status == 3                                   # fmi2Error
    assert log.has(3, "'scheme'", "too long"), log.messages
    assert fmu.getString([vr["scheme"]]) == [s63.encode()]       # unchanged
    fmu.freeInstance()


def test_a_percent_sign_reaches_the_fmi2_logger_doubled(native_dir):
    """FMI 2.0 (2.1.5): fmi2CallbackLogger takes printf-style arguments after its message,
    so the message is a format string; this FMU passes none, so a '%' of the text goes out
    as '%%' (a host that formats the message prints the text; fmpy, which does not, shows
    '%%').  A scheme named '5%d' is refused at initialisation with its value quoted: the
    message holds '5%%d', and formatting it printf-style without arguments (Python's %
    with ()) gives the text '5%d' back."""
    log = Logger()
    fmu, vr = slave(native_dir, logger=log, init=False)
    fmu.setString([vr["scheme"]], ["5%d"])
    with pytest.raises(FMICallException) as e:
        fmu.exitInitializationMode()
    assert e.value.status == 3
    msgs = [m for st, m in log.messages if st == 3 and "scheme" in m]
    assert msgs and all("'5%%d'" in m for m in msgs), log.messages
    assert "parameter 'scheme' = '5%d'" in msgs[0] % ()
    fmu.freeInstance()


def test_instances_stepped_in_parallel_threads_give_the_sequential_bits(native_dir, built):
    """Co-simulation masters step their FMUs in parallel threads (libcosim does): the
    native FMUs keep no global state (fmu_src/native/README.md), so four instances, three
    towed wheels of different parameters and mesh and a native car, stepped at once in
    four threads (ctypes releases the GIL in each FMI call) give bitwise the outputs of
    the same runs one after the other, in three repetitions.  Written in the
    twenty-first session (the property was promised, not tested)."""
    import threading
    wheel = ["psi", "F_hitch_y", "W_slip", "error_max"]
    cases = [("a", native_dir, {"psidot0": -2.0}, wheel),
             ("b", native_dir, {"psidot0": 1.0, "l": 0.3}, wheel),
             ("c", built.dir("TowingVehicleNative"), {"manoeuvre": 3, "U0": 0.6},
              ["X", "Y", "r", "U"]),
             ("d", native_dir, {"psidot0": -2.0, "n": 61}, wheel)]

    def run(d, start, names, out, key):
        fmu, vr = slave(d, name=key, start=start)
        rows, h = [], 0.01
        try:
            for i in range(300):
                if names is wheel:           # a hitch sway, a consistent pair
                    fmu.setReal([vr["v_hitch_y"], vr["a_hitch_y"]],
                                [0.02 * math.sin(3 * i * h), 0.06 * math.cos(3 * i * h)])
                fmu.doStep(i * h, h)
                rows.append(fmu.getReal([vr[n] for n in names]))
        finally:
            close(fmu)
        out[key] = np.array(rows)
    alone: dict = {}
    for key, d, start, names in cases:
        run(d, start, names, alone, key)
    for _ in range(3):
        together: dict = {}
        threads = [threading.Thread(target=run, args=(d, start, names, together, key))
                   for key, d, start, names in cases]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert set(together) == set(alone)
        for key in alone:
            assert np.array_equal(alone[key], together[key]), key
