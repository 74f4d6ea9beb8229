"""The co-simulation engines' process plumbing (towedwheel.engine_logs): ecos's debug log
of the FMUs' statuses read back, the other text of the C stdout passed on, and the
private TMPDIR of a run (mut22b: the mutation round found these lines unchecked).

The captured logs below are ecos's own lines (ecospy 0.7.2, ``EcosLib.set_log_level(
"debug")``), copied from a run of TowedWheelNative.fmu with tests/test_ssp.py's
diverging set, with the messages shortened: "[time] [ecos] [debug] [<the FMU's resolved
path (FMI 2.0) or instance name (FMI 3.0)>] fmi2<Status> <the FMU's message>".
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from towedwheel.engine_logs import ecos_messages, private_tmpdir
from towedwheel.importer import FmuError
from towedwheel.system import SystemStructure

STAMP = "[2026-12-25 09:18:09.646] [ecos] [debug] "


def _system(path: Path) -> SystemStructure:
    return SystemStructure(base_step=1e-2, start_time=0.0, simulators={"tw": path})


def _line(who: str, status: str, msg: str) -> str:
    return f"{STAMP}[{who}] {status} {msg}"


def test_the_first_failed_status_is_the_error_naming_the_component(tmp_path, capsys):
    """A discard, an error and a fatal status each refuse the run with an FmuError that
    names the component (not the FMU's path) and the first failure's status and message
    (ecos goes on stepping after a failed step: the later lines are the FMU refusing the
    steps after it, whose message is about the time, not the cause)."""
    fmu = (tmp_path / "TowedWheelNative.fmu").resolve()
    system = _system(fmu)
    first = "TowedWheelNative: doStep(t = 0.02, h = 0.01) rejected: non-finite state"
    later = ("TowedWheelNative: doStep(t = 0.03, h = 0.01) rejected: doStep current time "
             "t = 0.03 does not match the FMU's time 0.02")
    for status in ("Discard", "Error", "Fatal"):
        text = "\n".join([f"{STAMP}Initializing simulation..",
                          _line(str(fmu), "fmi2" + status, first),
                          _line(str(fmu), "fmi2Discard", later)])
        with pytest.raises(FmuError) as e:
            ecos_messages(text, system)
        assert str(e.value).startswith(f"tw FMU: a doStep failed in ecos "
                                       f"[{status.lower()}]: {first} ("), str(e.value)
        assert "does not match" not in str(e.value)
    # FMI 3.0: the instance name and the status without its prefix
    with pytest.raises(FmuError, match=r"^tw FMU: a doStep failed in ecos \[discard\]: x"):
        ecos_messages(_line("tw", "Discard", "x"), system)
    capsys.readouterr()


def test_a_warning_goes_to_stderr_and_other_text_to_stdout(tmp_path, capsys):
    """An FMU's warning is printed to stderr as run_master prints it; the text of the C
    stdout that is not ecos's debug log (what an FMU or a C library printed in the run)
    is passed on to stdout, where it would have gone without the capture; ecos's own
    debug lines are not printed; an OK run raises nothing."""
    fmu = (tmp_path / "TowedWheelNative.fmu").resolve()
    text = "\n".join([f"{STAMP}Initializing simulation..",
                      "fmi4c: note from the importer",
                      _line(str(fmu), "fmi2Warning", "TowedWheelNative: the force is large"),
                      _line(str(fmu), "fmi2OK", "TowedWheelNative: fine"),
                      "",
                      "an FMU's own print",
                      f"{STAMP}Terminated."])
    ecos_messages(text, _system(fmu))
    out = capsys.readouterr()
    assert out.out == "fmi4c: note from the importer\nan FMU's own print\n", out
    assert out.err == "towedwheel: tw FMU warning: TowedWheelNative: the force is large\n", out


@pytest.mark.fmu
def test_ecos_names_the_component_of_an_fmu_given_by_a_relative_path(built, tmp_path,
                                                                       monkeypatch):
    """ecos logs an FMI 2.0 FMU by the resolved path run_ecos gives it: an FMU given by a
    path relative to the current folder is still named by its component in the error
    (against a real ecos run of the diverging set of tests/test_ssp.py, whose first
    refused step is at t = 0.02 s)."""
    from _tools import require_module
    require_module("ecospy", "ecospy 0.7.2 (NTNU's ecos; needs libtbb12)")
    from test_ssp import _DIVERGES

    from towedwheel.master import run_ecos
    shutil.copy(built.fmu("TowedWheelNative"), tmp_path / "tw.fmu")
    monkeypatch.chdir(tmp_path)
    system = SystemStructure(base_step=1e-2, start_time=0.0,
                             simulators={"tw": Path("tw.fmu")},
                             initial={"tw": dict(_DIVERGES)})
    with pytest.raises(FmuError, match=r"^tw FMU: a doStep failed in ecos \[discard\]: "
                                       r"TowedWheelNative: doStep\(t = 0\.02, h = 0\.01\) "
                                       r"rejected: non-finite state"):
        run_ecos(system, 0.05, record={"tw": ["psi"]})


@pytest.mark.parametrize("before", [None, "set"])
def test_private_tmpdir_restores_tmpdir_as_it_was(tmp_path, monkeypatch, before):
    """TMPDIR is a new folder inside the block; afterwards the folder (with what was left
    in it) is gone and TMPDIR is as before: unset if it was unset (a TMPDIR left pointing
    at a removed folder makes the next C library's temporary file fail), else its old
    value."""
    if before is None:
        monkeypatch.delenv("TMPDIR", raising=False)
    else:
        monkeypatch.setenv("TMPDIR", str(tmp_path))
    with private_tmpdir("towedwheel_test_") as d:
        assert os.environ["TMPDIR"] == d and Path(d).is_dir()
        assert Path(d).name.startswith("towedwheel_test_")
        (Path(d) / "left_behind").write_text("x")
    assert not Path(d).exists()
    if before is None:
        assert "TMPDIR" not in os.environ
    else:
        assert os.environ["TMPDIR"] == str(tmp_path)


def test_c_stdout_captured_takes_the_c_librarys_buffered_lines():
    """A C printf inside the block is in the captured text: fd 1 is a file there, so the
    C library buffers the line, and it must be flushed before fd 1 is switched back (else
    it is written later, outside the capture, here at the process's exit).  Run in a
    child process without PYTHONUNBUFFERED (which makes Python set the C library's stdout
    unbuffered, and the flush invisible): a run's usual buffered stdout."""
    import subprocess
    import sys

    import towedwheel
    if sys.platform == "win32":
        pytest.skip("CDLL(None) is POSIX")
    code = ("import ctypes, os, sys\n"
            "from towedwheel.engine_logs import c_stdout_captured\n"
            "libc = ctypes.CDLL(None)\n"
            "with c_stdout_captured() as log:\n"
            "    libc.printf(b'from C %d\\n', 7)\n"
            "    os.write(1, b'from fd 1\\n')\n"
            "sys.stderr.write(repr(log[0]))\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    env["PYTHONPATH"] = os.pathsep.join(
        [str(Path(towedwheel.__file__).resolve().parents[1]), env.get("PYTHONPATH", "")])
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                       text=True, timeout=60, check=True)
    assert "from C 7" in r.stderr and "from fd 1" in r.stderr, r.stderr
    assert "from C 7" not in r.stdout, r.stdout


def test_c_stdout_captured_without_a_c_library_to_load(monkeypatch):
    """Where ctypes.CDLL(None) fails (Windows: TypeError, no name to load; elsewhere
    OSError) the switch of fd 1 goes without the fflush instead of failing."""
    import ctypes

    from towedwheel.engine_logs import c_stdout_captured
    for exc in (TypeError, OSError):
        def no_libc(name, *a, exc=exc, **k):
            raise exc("no C library by that name")
        monkeypatch.setattr(ctypes, "CDLL", no_libc)
        with c_stdout_captured() as log:
            os.write(1, b"still captured\n")
        assert "still captured" in log[0], (exc, log)


@pytest.mark.fmu
def test_an_fmus_warning_reaches_stderr_in_every_engine(built, tmp_path, capfd):
    """The trailer's accuracy warning (the lane change of the SSP archive at h = 10 ms:
    the error estimate of F_y passes the accuracy 0.02 at t = 29.04 s; docs/fmu.md, "When
    the FMU warns") is shown by run_master, run_ecos and libcosim alike.  Before
    the probe24f session run_libcosim set libcosim's log level to ERROR, so libcosim,
    which logs an FMU's fmi2Warning at its warning level, never showed it: the same
    archive warned in two engines and ran silently in the third."""
    from _tools import require_module
    require_module("ecospy", "ecospy 0.7.2 (NTNU's ecos; needs libtbb12)")
    from conftest import CAR

    import towedwheel.fmu_build as builder
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.system import opened_system, with_overrides
    ssp = builder.build_ssp(tmp_path, built.fmu("TowedWheelNative"), built.fmu(CAR))
    with opened_system(ssp) as s:
        system = with_overrides(s, None, 0.01)
        for run in (run_master, run_ecos, run_libcosim_isolated):
            capfd.readouterr()
            run(system, 30.0, record={"trailer": ["psi"]})
            got = capfd.readouterr()
            # run_master and run_ecos print it on stderr, libcosim in its own log format
            # on stdout (its logger's stream)
            err = got.err + got.out
            assert "error estimate 0.02" in err and "is above accuracy = 0.02" in err, \
                (run.__name__, err[-500:])
