"""Bad paths and names are refused before any work starts (issue 26).

Every command that reads or writes a file is driven with each kind of bad path: a
missing file, a folder given for a file (and a file for a folder), a place that cannot
be written, an unknown bundled name.  Each must end with exit status 2 and one line on
stderr that names the option and the path, print nothing on stdout (no work done) and
write nothing; none may raise (an uncaught exception here is the traceback a user would
see).  The two commands of the issue are also run as programs, to see no 'Traceback'.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from towedwheel.cli import main

ROOT = Path(__file__).resolve().parents[1]
TABLE2 = str(ROOT / "scenarios" / "params" / "table2_rig.toml")


def _unwritable(tmp_path: Path) -> Path | None:
    """A folder this process cannot write in: a read-only one (not for root, whom
    permissions do not stop), else /sys (read-only to root too on Linux); None if none."""
    ro = tmp_path / "read_only"
    ro.mkdir()
    ro.chmod(0o555)
    for cand in (ro, Path("/sys")):
        try:
            fd, probe = tempfile.mkstemp(dir=cand)
        except OSError:
            return cand
        os.close(fd)
        os.unlink(probe)
    return None


# (id, argv with {tmp} = an empty folder, {file} = an existing file, {ro} = an unwritable
#  folder, {t2} = Table 2's file; the words the one line must hold)
CASES = [
    # a missing file
    ("simulate --params missing", ["simulate", "--params", "{tmp}/missing.toml", "--t-end",
     "1", "--out", "{tmp}/r.csv"], ["--params", "missing.toml", "does not exist"]),
    ("roots --params missing", ["roots", "--params", "{tmp}/missing.toml"],
     ["--params", "missing.toml", "does not exist"]),
    ("params export missing", ["params", "export", "{tmp}/missing.toml", "--format", "json",
     "--out", "{tmp}/x.json"], ["missing.toml", "does not exist"]),
    ("continuation --params missing", ["continuation", "--params", "{tmp}/m.toml", "--from",
     "0.7", "--to", "0.3", "--out", "{tmp}/o"], ["--params", "m.toml", "does not exist"]),
    ("scenario run --fmu missing", ["scenario", "run", "fmu_vs_native", "--fmu",
     "{tmp}/missing.fmu", "--out", "{tmp}/o"], ["--fmu", "missing.fmu", "does not exist"]),
    ("benchmark-tyres --params missing", ["benchmark-tyres", "--params",
     "t1={tmp}/missing.toml", "--out", "{tmp}/o"], ["--params t1", "does not exist"]),
    ("benchmark-tyres --fmu missing", ["benchmark-tyres", "--fmu", "{tmp}/missing.fmu",
     "--out", "{tmp}/o"], ["--fmu", "missing.fmu", "does not exist"]),
    ("params export: folder missing", ["params", "export", "{t2}", "--format", "json",
     "--out", "{tmp}/no/x.json"], ["--out", "does not exist"]),
    # a folder given for a file (the two tracebacks of the issue first)
    ("params export --out FOLDER", ["params", "export", "{t2}", "--format", "json", "--out",
     "{tmp}"], ["--out", "is a folder"]),
    ("simulate --out FOLDER", ["simulate", "--params", "{t2}", "--t-end", "1e4", "--out",
     "{tmp}"], ["--out", "is a folder"]),
    ("simulate --summary FOLDER", ["simulate", "--params", "{t2}", "--t-end", "1e4", "--out",
     "{tmp}/r.csv", "--summary", "{tmp}"], ["--summary", "is a folder"]),
    ("simulate --plot FOLDER", ["simulate", "--params", "{t2}", "--t-end", "1e4", "--out",
     "{tmp}/r.csv", "--plot", "{tmp}"], ["--plot", "is a folder"]),
    ("simulate --params FOLDER", ["simulate", "--params", "{tmp}", "--t-end", "1", "--out",
     "{tmp}/r.csv"], ["--params", "is a folder"]),
    ("scenario run --fmu FOLDER", ["scenario", "run", "fmu_vs_native", "--fmu", "{tmp}",
     "--out", "{tmp}/o"], ["--fmu", "is a folder"]),
    ("simulate --out under a file", ["simulate", "--params", "{t2}", "--t-end", "1e4",
     "--out", "{file}/r.csv"], ["--out", "is a file, not a folder"]),
    # a file given for a folder
    ("chart --out FILE", ["chart", "--figure", "fig2", "--out", "{file}"], ["--out", "is a file"]),
    ("vcr --out FILE", ["vcr", "--out", "{file}"], ["--out", "is a file"]),
    ("continuation --out FILE", ["continuation", "--params", "{t2}", "--from", "0.7", "--to",
     "0.3", "--out", "{file}"], ["--out", "is a file"]),
    ("fold-curve --out FILE", ["fold-curve", "--params", "{t2}", "--parameter", "l",
     "--from", "0.2", "--to", "0.3", "--points", "3", "--out", "{file}"],
     ["--out", "is a file"]),
    ("scenario run --out FILE", ["scenario", "run", "micro_shimmy_M", "--out", "{file}"],
     ["--out", "is a file"]),
    ("benchmark-tyres --out FILE", ["benchmark-tyres", "--out", "{file}"],
     ["--out", "is a file"]),
    ("build-fmu --out FILE", ["build-fmu", "--out", "{file}"], ["--out", "is a file"]),
    # a place that cannot be written
    ("simulate --out UNWRITABLE", ["simulate", "--params", "{t2}", "--t-end", "1e4", "--out",
     "{ro}/r.csv"], ["--out", "cannot write in"]),
    ("params export --out UNWRITABLE", ["params", "export", "{t2}", "--format", "ssv",
     "--out", "{ro}/x.ssv"], ["--out", "cannot write in"]),
    ("build-fmu --out UNWRITABLE", ["build-fmu", "--out", "{ro}/dist"],
     ["--out", "cannot write in"]),
    ("scenario run --out UNWRITABLE", ["scenario", "run", "micro_shimmy_M", "--out",
     "{ro}/o"], ["--out", "cannot write in"]),
    ("chart --out UNWRITABLE", ["chart", "--figure", "fig2", "--out", "{ro}/c"],
     ["--out", "cannot write in"]),
    # an unknown bundled name
    ("roots --params UNKNOWN", ["roots", "--params", "table3_rig"],
     ["--params", "table3_rig", "table2_rig", "params list"]),
    ("simulate --params UNKNOWN", ["simulate", "--params", "table3_rig", "--t-end", "1",
     "--out", "{tmp}/r.csv"], ["--params", "table3_rig", "table2_rig"]),
    ("params export UNKNOWN", ["params", "export", "table3_rig", "--format", "json", "--out",
     "{tmp}/x.json"], ["table3_rig", "table2_rig"]),
    ("fold-curve --params UNKNOWN", ["fold-curve", "--params", "table3_rig", "--parameter",
     "l", "--from", "0.2", "--to", "0.3", "--points", "3", "--out", "{tmp}/o"],
     ["--params", "table3_rig"]),
    ("benchmark-tyres --params UNKNOWN", ["benchmark-tyres", "--params", "t=table3_rig",
     "--out", "{tmp}/o"], ["--params t", "table3_rig"]),
    ("scenario run UNKNOWN", ["scenario", "run", "micro_shimmy_Q"],
     ["unknown scenario", "micro_shimmy_Q"]),
]


@pytest.mark.parametrize("argv, words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_path_is_one_line_exit_2_before_any_work(argv, words, tmp_path, capsys,
                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)                  # a default output folder lands here
    (tmp_path / "a_file.txt").write_text("x\n")
    ro = _unwritable(tmp_path) if any("{ro}" in a for a in argv) else None
    if any("{ro}" in a for a in argv) and ro is None:
        pytest.skip("no unwritable folder here")
    empty = tmp_path / "empty"
    empty.mkdir()
    argv = [a.format(tmp=empty, file=tmp_path / "a_file.txt", ro=ro, t2=TABLE2)
            for a in argv]
    rc = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, (rc, err)          # one line, exit 2
    assert lines[0].startswith("towedwheel: error: "), lines
    for w in words:                                        # it names the option and path
        assert w in lines[0], (w, lines[0])
    assert out == ""                                       # no work done, no result
    assert list(empty.iterdir()) == []                     # nothing written
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv", [
    ["params", "export", TABLE2, "--format", "json", "--out", "{tmp}"],
    ["simulate", "--params", "table1_point_M", "--t-end", "1e4", "--out", "{tmp}"],
], ids=["params export --out FOLDER", "simulate --out FOLDER"])
def test_the_issues_tracebacks_are_gone(argv, tmp_path):
    """As programs: exit 2, one line, no traceback; the simulation does not run (1e4 s of
    simulated time would take minutes; the refusal comes at once)."""
    argv = [a.format(tmp=tmp_path) for a in argv]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "fmu_src"))
    r = subprocess.run([sys.executable, "-m", "towedwheel", *argv], capture_output=True,
                       text=True, timeout=60, env=env, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "is a folder" in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_reference_scheme_without_numba_names_the_extra(tmp_path):
    """numba is an extra now: without it, the reference scheme is one line naming the
    extra (exit 1: the installation lacks it, the arguments are fine), no traceback.  In
    a fresh process (an earlier test of this one may have loaded numba and the kernels):
    `import numba` fails there."""
    code = ("import sys; sys.modules['numba'] = None\n"
            "from towedwheel.cli import main\n"
            f"sys.exit(main(['simulate', '--params', 'table1_point_M', '--scheme', "
            f"'reference', '--t-end', '0.01', '--out', {str(tmp_path / 'r.csv')!r}]))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1, r.stderr
    assert "numba" in lines[0] and "pip install 'towedwheel[reference]'" in lines[0], lines
    assert "Traceback" not in r.stderr and not (tmp_path / "r.csv").exists()
