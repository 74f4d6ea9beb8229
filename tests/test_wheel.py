"""A wheel that stands alone, outside the source tree (issue 20, item 4; issue 26, item 2).

``pip wheel .`` builds the package with the compiled core.  It is installed into a fresh
virtual environment, built from the base interpreter without the system's site
packages; a ``.pth`` file gives that venv the site folders of the environment running
the tests (a venv or the system Python, whichever it is), so that the wheel's
dependencies are found there, offline (``pip install --no-index``: pip checks that every
requirement of the wheel is met and fetches nothing).  Lines of a ``.pth`` file are
appended to ``sys.path`` after the venv's own site packages, and ``.pth`` files inside
those folders are not run, so an editable install of the tree cannot shadow the wheel:
the test checks that the package imported is the wheel's.

Run from a folder outside the tree, the wheel builds the FMUs into ``./dist`` (the
default of ``towedwheel build-fmu`` from a wheel), lists the scenarios and runs two,
lists the bundled parameter sets and exports one by its name.
"""

from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.fmu


def _run(cmd, cwd, env, timeout=600):
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{cmd}: {r.stdout[-2000:]}\n{r.stderr[-4000:]}"
    return r


def _site_dirs() -> list[str]:
    """The site folders of the running environment (venv or not), in its order."""
    dirs = list(site.getsitepackages()) + [sysconfig.get_paths()["purelib"],
                                           sysconfig.get_paths()["platlib"]]
    if site.ENABLE_USER_SITE:
        dirs.append(site.getusersitepackages())
    return [d for d in dict.fromkeys(dirs) if os.path.isdir(d)]


def _base_python() -> str:
    """The base interpreter (outside any venv), which ``python -m venv`` builds on."""
    base = getattr(sys, "_base_executable", None)
    return base if base and os.path.exists(base) else sys.executable


def test_wheel_in_a_fresh_venv_outside_the_tree(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("PYTHON") and k not in ("VIRTUAL_ENV", "TOWEDWHEEL_DIST")}
    env.update(XDG_CACHE_HOME=str(tmp_path / "cache"), MPLBACKEND="Agg",
               PIP_DISABLE_PIP_VERSION_CHECK="1")
    wheels = tmp_path / "wheels"          # (the build back-end from pip's cache or PyPI)
    # the wheel builds while the venv is made (two independent processes, on two cores)
    wheel_cmd = [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w",
                 str(wheels)]
    building = subprocess.Popen(wheel_cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    try:
        venv = tmp_path / "venv"
        # without pip of its own (ensurepip's copy took 5 s): the running environment's
        # pip installs into it below, run by the venv's interpreter (``pip --python``)
        _run([_base_python(), "-m", "venv", "--without-pip", str(venv)], tmp_path, env)
        py = venv / "bin" / "python"
        r = _run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                 tmp_path, env)
        (Path(r.stdout.strip()) / "_towedwheel_test_deps.pth").write_text(
            "\n".join(_site_dirs()) + "\n")
    finally:
        out, err = building.communicate(timeout=600)
    assert building.returncode == 0, f"{wheel_cmd}: {out[-2000:]}\n{err[-4000:]}"
    (whl,) = wheels.glob("towedwheel-*.whl")
    # one wheel for every Python 3 of the platform (the core is a ctypes library, no
    # Python C API): tagged py3-none, and pip takes it for the oldest and a newer Python
    # than the one that built it (before the probe22b session: cp311-cp311, refused by
    # every other Python); a dry run, nothing fetched
    assert "-py3-none-" in whl.name, whl.name
    # and for this platform only: the core is a compiled library (a py3-none-any wheel
    # installs on every platform and fails at import with no core); the tag is the
    # interpreter's platform as PEP 425 spells it (sysconfig's, '-' and '.' as '_')
    import sysconfig
    plat = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    assert whl.name.endswith(f"-py3-none-{plat}.whl"), (whl.name, plat)
    for version in ("3.10", "3.13"):
        _run([sys.executable, "-m", "pip", "install", "--dry-run", "-q", "--no-index",
              "--no-deps", "--only-binary=:all:", "--python-version", version, "--target",
              str(tmp_path / f"dry{version}"), str(whl)], tmp_path, env)
    # with its dependencies, from the running environment only: nothing fetched
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-index",
          str(whl)], tmp_path, env)
    work = tmp_path / "work"
    work.mkdir()
    r = _run([str(py), "-c", "import towedwheel; print(towedwheel.__file__)"], work, env)
    assert Path(r.stdout.strip()).is_relative_to(venv), r.stdout     # the wheel's package
    # its dependencies: the running environment's (a venv's own, not its base's)
    r = _run([str(py), "-c", "import fmpy, pythonfmu; print(pythonfmu.__file__)"], work, env)
    assert any(Path(r.stdout.strip()).is_relative_to(d) for d in _site_dirs()), r.stdout
    tw = [str(venv / "bin" / "towedwheel")]
    # build-fmu without --out: from a wheel, dist/ in the current folder
    r = _run(tw + ["build-fmu"], work, env)
    assert {p.name for p in (work / "dist").glob("*.fmu")} >= {"TowedWheel.fmu",
                                                               "TowedWheelNative.fmu"}
    # the licence the native FMU carries (documentation/licenses/) came with the wheel
    import zipfile
    with zipfile.ZipFile(work / "dist" / "TowedWheelNative.fmu") as z:
        assert z.read("documentation/licenses/license.txt") == (ROOT / "LICENSE").read_bytes()
    r = _run(tw + ["scenario", "list"], work, env)
    names = {line.split()[0] for line in r.stdout.splitlines() if line.strip()}
    shipped = {p.stem for p in (ROOT / "scenarios").glob("*.toml")}
    assert names == shipped
    # a scenario from the shipped files, with the FMU built above
    r = _run(tw + ["scenario", "run", "fmu_vs_native", "--out", str(work / "out"), "--fmu",
                   str(work / "dist" / "TowedWheelNative.fmu")], work, env)
    summary = json.loads((work / "out" / "summary.json").read_text())
    assert summary["agree"] is True
    err = r.stderr.splitlines()          # the heartbeat of a command that may run long
    assert err[0] == "scenario fmu_vs_native: started", err[:3]
    assert err[-1].startswith("scenario fmu_vs_native: done after "), err[-3:]
    # the main job's scenario, shortened (its FMU: ./dist's, the default from a wheel)
    _run(tw + ["scenario", "run", "micro_shimmy_M", "--setting", "t_end=3", "--setting",
               "t_star=2", "--setting", "window=2", "--no-progress"], work, env)
    assert (work / "out" / "micro_shimmy_M" / "summary.json").is_file()
    # the parameter files shipped in the package: listed, and exported by name
    r = _run([str(py), "-c", "from towedwheel.resources import params_dir; "
              "print(params_dir())"], work, env)
    pdir = Path(r.stdout.strip())
    assert pdir.is_relative_to(venv) and (pdir / "table2_rig.toml").is_file(), pdir
    r = _run(tw + ["params", "list"], work, env)
    listed = {line.split()[0] for line in r.stdout.splitlines() if line[:1].strip()}
    assert {p.stem for p in (ROOT / "scenarios" / "params").glob("*.toml")} <= listed
    assert "Table 2: experimental rig" in r.stdout and "source: " in r.stdout
    _run(tw + ["params", "export", "table2_rig", "--format", "json", "--out", str(work)],
         work, env)
    assert json.loads((work / "table2_rig.json").read_text())["v_hitch_x"] == 0.145


def test_one_version():
    """Issue 26: the version is written once (towedwheel.__version__); pyproject reads it
    and the citation file repeats it (checked here, because CFF cannot include)."""
    import importlib.metadata
    import re
    import tomllib

    import towedwheel
    root = Path(__file__).resolve().parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert importlib.metadata.version("towedwheel") == towedwheel.__version__
    cff = re.search(r"^version:\s*(\S+)", (root / "CITATION.cff").read_text(), re.M)
    assert cff and cff.group(1) == towedwheel.__version__


def test_the_package_summary_names_what_it_ships():
    """The summary pip and the package index show (pyproject's description) names the
    FMI versions of the FMUs the package builds: before the probe22b session it said
    "FMI 2.0 FMU" while the package builds FMI 2.0 and 3.0 FMUs and an SSP archive."""
    import tomllib
    summary = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["description"]
    assert "FMI 2.0 and 3.0" in summary and "SSP" in summary, summary
    assert "\n" not in summary and len(summary) < 200, summary   # one line (Summary field)
