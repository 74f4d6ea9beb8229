"""The win64 binary of TowedWheelNative.fmu, run (issue 21, item 2): under Wine, in the C
host fmu_src/native/host.c cross-compiled with mingw-w64 (no Python on the Windows side).

20 s at M with sliding, the speed ramp and the hitch lane change, 1 ms: the Windows
trajectory against the Linux one (the same host and FMU, compiled for Linux).  Not
bitwise: the DLL's libm is another (mingw-w64's libmingwex for sin, cos, exp, atan2;
msvcrt's _hypot, Wine's implementation under Wine), whose results differ from glibc's by
an ulp or a few for some arguments (measured: hypot in 13 % of random arguments, sin,
cos, exp, atan2 in 0.1 %); the trajectories part from 4.26 s on and end apart by
4.2e-15 rad (psi), 1.1e-13 J (W_slip), 2.2e-11 W (P_slip).  Tolerances: 1e-12 rad,
1e-10 J, 1e-8 W (the rounding noise of the two libms, with a margin of about 200).
Also: a rejected input is fmi2Discard there too, with the message through the logger.

What is not run under Wine: the FMI 3.0 DLL (the host speaks FMI 2.0; its exports and
imports are checked below), the pythonfmu FMUs (TowedWheel.fmu's win64 binary is
pythonfmu's own wrapper without the status adapter), any importer other than this host.
"""

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from _fmi import ramp_lane_change
from _tools import require
from conftest import FMI3

pytestmark = pytest.mark.fmu
TOL = {"psi": 1e-12, "W_slip": 1e-10, "P_slip": 1e-8}


def _compile_host(cc, out):
    import towedwheel.fmu_build as builder
    r = subprocess.run(builder.host_command(out, cc), capture_output=True, text=True)
    assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    return out


@pytest.fixture(scope="module")
def wine(tmp_path_factory):
    """(run(exe, args) -> CompletedProcess, path converter) under a fresh Wine prefix."""
    import towedwheel.fmu_build as builder
    require(shutil.which(builder.MINGW64), "the mingw-w64 cross compiler x86_64-w64-mingw32-gcc")
    require(shutil.which("wine"), "Wine (wine64)")
    prefix = tmp_path_factory.mktemp("wineprefix")
    env = dict(os.environ, WINEPREFIX=str(prefix), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")     # no Mono/Gecko installers

    def run(exe, args, timeout=300):
        return subprocess.run(["wine", str(exe), *args], capture_output=True, text=True,
                              timeout=timeout, env=env)

    return run, (lambda p: "Z:" + str(Path(p).resolve()).replace("/", "\\"))


@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    import towedwheel.fmu_build as builder
    d = tmp_path_factory.mktemp("hosts")
    linux = _compile_host("gcc", d / "host")
    win = None
    if shutil.which(builder.MINGW64):
        win = _compile_host(builder.MINGW64, d / "host.exe")
    return linux, win


def _rows(text):
    return np.loadtxt(text.splitlines(), delimiter=",")


def test_win64_dll_under_wine_equals_linux(built, wine, hosts, tmp_path):
    run, winpath = wine
    linux, win = hosts
    d = Path(built.dir("TowedWheelNative"))
    assert (d / "binaries" / "win64" / "TowedWheelNative.dll").is_file()
    h = 1e-3
    t = np.round(np.arange(0.0, 20.0 + h / 2, h), 12)
    csv = tmp_path / "inputs.csv"
    np.savetxt(csv, ramp_lane_change(t)[:-1], delimiter=",", fmt="%.17g")
    r = run(win, [winpath(d), "20.0", "0.001", "-2.0", winpath(csv)])
    assert r.returncode == 0, r.stderr[-2000:]
    w = _rows(r.stdout)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    p = subprocess.run([str(linux), str(d), "20.0", "0.001", "-2.0", str(csv)],
                       capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr
    lin = _rows(p.stdout)
    assert w.shape == lin.shape == (t.size - 1, 4)
    assert np.array_equal(w[:, 0], lin[:, 0])                           # the same times
    diff = {n: float(np.max(np.abs(w[:, i + 1] - lin[:, i + 1])))
            for i, n in enumerate(("psi", "W_slip", "P_slip"))}
    same = int(np.sum(np.all(w == lin, axis=1)))
    print(f"Wine vs Linux, 20 s: max |difference| {diff}; {same} of {len(w)} rows bitwise")
    for n, tol in TOL.items():
        assert diff[n] < tol, (n, diff[n])
    assert np.max(lin[:, 2]) > 1.0                                      # it slid (J)


def test_win64_dll_rejects_a_bad_input_under_wine(built, wine, hosts, tmp_path):
    """doStep with v_hitch_x = -2000 m/s at the 11th step: fmi2Discard (the host stops
    with status 4) and the message names the input and its range."""
    run, winpath = wine
    _, win = hosts
    d = Path(built.dir("TowedWheelNative"))
    u = np.tile([0.2978, 0.0, 0.0], (20, 1))
    u[10, 0] = -2000.0
    csv = tmp_path / "bad.csv"
    np.savetxt(csv, u, delimiter=",", fmt="%.17g")
    r = run(win, [winpath(d), "0.02", "0.001", "-2.0", winpath(csv)])
    assert r.returncode == 4, (r.returncode, r.stderr[-1500:])
    assert "status 2" in r.stderr and "'v_hitch_x'" in r.stderr and "[-150, 150]" in r.stderr
    assert len(_rows(r.stdout)) == 10                                   # 10 good steps


@pytest.mark.parametrize("model", ["TowedWheelNative", FMI3])
def test_win64_dlls_export_fmi_and_need_only_system_dlls(built, model, tmp_path):
    import towedwheel.fmu_build as builder
    require(shutil.which(builder.MINGW64), "the mingw-w64 cross compiler")
    fmi, folder = ("fmi2", "win64") if model == "TowedWheelNative" else ("fmi3", "x86_64-windows")
    with zipfile.ZipFile(built.fmu(model)) as z:
        dll = tmp_path / "TowedWheelNative.dll"
        dll.write_bytes(z.read(f"binaries/{folder}/TowedWheelNative.dll"))
    r = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True,
                       text=True, check=True)
    for f in ("Instantiate" if fmi == "fmi2" else "InstantiateCoSimulation", "DoStep",
              "GetFMUstate" if fmi == "fmi2" else "GetFMUState", "SerializedFMUstateSize"
              if fmi == "fmi2" else "SerializedFMUStateSize"):
        assert f"{fmi}{f}" in r.stdout, f
    dlls = {ln.split()[-1].lower() for ln in r.stdout.splitlines() if "DLL Name" in ln}
    assert dlls <= {"kernel32.dll", "msvcrt.dll"}, dlls
