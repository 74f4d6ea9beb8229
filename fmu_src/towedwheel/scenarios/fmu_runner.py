"""Running the towed-wheel FMU (TowedWheelNative.fmu or TowedWheel.fmu) through fmpy (the scenarios' only way to simulate).

``ensure_fmu()`` builds ``dist/TowedWheelNative.fmu`` (or another model) with
``build_fmu.py`` when it is missing or older than the sources; ``unzipped()`` extracts it once per process; ``run_fmu()`` runs
one simulation and returns time series as numpy arrays.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..params import TowedWheelParams

__all__ = ["repo_root", "DEFAULT_MODEL", "ensure_fmu", "unzipped", "run_fmu", "start_values", "FmuError",
           "FmuLog"]

_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


class FmuError(RuntimeError):
    """An FMU call failed; the message carries the FMU's own log lines."""


class FmuLog:
    """The FMU's messages, for fmpy: ``logger`` (for ``simulate_fmu``) or ``callbacks()``
    (for ``FMU2Slave.instantiate``).  Warnings are printed to stderr as they come; every
    message of status warning or worse is kept for ``error()``."""

    def __init__(self, name: str = "FMU"):
        self.name = name
        self.messages: list[tuple[int, str]] = []
        self._keep = []

    def logger(self, env, instance, status, category, message):
        text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
        text = text.replace("%%", "%")      # a format string without arguments
        status = int(status)
        if status >= 1:
            self.messages.append((status, text))
        if status == 1:
            print(f"towedwheel: {self.name} warning: {text}", file=sys.stderr)

    def callbacks(self):
        """fmi2CallbackFunctions around ``logger`` (fmpy's calloc/free)."""
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self.logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # No fmpy.logging.addLoggerProxy here: that proxy keeps ONE process-wide slot for
        # the Python logger it formats for, so registering ours would leave fmpy's default
        # callbacks (and every other instance) calling this logger after it is freed (a
        # segfault seen in the test suite).  Our FMUs pass messages without format
        # arguments ('%' doubled), which the logger undoes.
        self._keep.append(cb)  # the FMU holds the pointer while it lives
        return cb

    def error(self, exc) -> FmuError:
        """The FmuError for a failed call ``exc`` (fmpy's FMICallException)."""
        status = getattr(exc, "status", None)
        label = _STATUS[status] if isinstance(status, int) and 0 <= status < 6 else "failed"
        said = "; ".join(m for st, m in self.messages if st >= 2) or "(no message)"
        return FmuError(f"{self.name}: {exc} [{label}]: {said}")

_UNZ: dict[str, str] = {}


def repo_root() -> Path:
    """The project folder (holds build_fmu.py and scenarios/)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "build_fmu.py").exists():
            return parent
    return Path.cwd()


DEFAULT_MODEL = "TowedWheelNative"   # the faster FMU (compiled core, no Python inside)


def ensure_fmu(path: str | Path | None = None, model: str = DEFAULT_MODEL) -> Path:
    """The FMU ``model`` (TowedWheelNative, TowedWheel or TowingCar): ``path`` if given (an
    error when it does not exist), else ``dist/<model>.fmu``, (re)built by build_fmu.py
    when missing or older than the sources.  The default is TowedWheelNative: the same
    trajectories as the pythonfmu TowedWheel.fmu (both run the compiled core), cheaper per
    step and to instantiate."""
    root = repo_root()
    if path:
        fmu = Path(path)
        if not fmu.is_file():
            from ..params import ParameterError
            raise ParameterError(
                f"FMU file '{path}' does not exist; build one with 'python build_fmu.py "
                f"--dest FOLDER' (writes FOLDER/{model}.fmu) or leave the option out to use "
                f"dist/{model}.fmu (built when missing)")
        return fmu
    fmu = root / "dist" / f"{model}.fmu"
    src = root / "fmu_src"
    newest = max(f.stat().st_mtime for f in list(src.rglob("*.py")) + list(src.rglob("*.[ch]")))
    if not fmu.exists() or fmu.stat().st_mtime < newest:
        sys.path.insert(0, str(root))
        import build_fmu
        if fmu.stem == "TowedWheelNative":
            fmu = build_fmu.build_native(fmu.parent)
        else:
            fmu = build_fmu.build(fmu.parent, fmu.stem if path else model)
    return fmu


def unzipped(fmu: str | Path, warm: bool = True) -> str:
    """The FMU extracted into a folder beside it named by its content hash,
    ``.<name>_<hash>`` (e.g. ``dist/.TowedWheel_3f2a9c1b7d04``).

    One extraction per build serves every process of a run (Dask workers get the folder,
    not the zip).  Folders of other builds of the same FMU beside it are stale and are
    removed when a new one is made, so there is at most one per FMU; deleting them by hand
    is safe when nothing runs.  ``warm`` runs a 10 ms simulation first, which compiles the
    numba kernels into the per-user cache before workers start.
    """
    import hashlib

    import fmpy

    fmu = Path(fmu).resolve()
    key = str(fmu)
    if key in _UNZ and os.path.isdir(_UNZ[key]):
        return _UNZ[key]
    digest = hashlib.sha1(fmu.read_bytes()).hexdigest()[:12]
    target = fmu.parent / f".{fmu.stem}_{digest}"
    if not (target / "modelDescription.xml").exists():
        tmp = Path(tempfile.mkdtemp(prefix=".unzip_", dir=fmu.parent))
        fmpy.extract(key, str(tmp))
        import shutil
        try:
            os.replace(tmp, target)
        except OSError:  # another process won the race
            shutil.rmtree(tmp, ignore_errors=True)
        for old in fmu.parent.glob(f".{fmu.stem}_*"):
            if old.is_dir() and old != target and len(old.name) == len(target.name):
                shutil.rmtree(old, ignore_errors=True)   # a previous build's extraction
    _UNZ[key] = str(target)
    if warm and fmu.stem == "TowedWheel":
        fmpy.simulate_fmu(str(target), stop_time=0.01, output_interval=0.005,
                          output=["psi"])
    return _UNZ[key]


def start_values(p: TowedWheelParams, **extra) -> dict:
    """FMU start values: every physical parameter (v is the input's start value)."""
    sv = {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
    sv.update(extra)
    return sv


def run_fmu(fmu_dir: str, p: TowedWheelParams, *, t_end: float, h: float,
            psi0: float = 0.0, psidot0: float = 0.0, sliding: bool = True,
            inputs: np.ndarray | None = None, outputs=None, **options) -> dict[str, np.ndarray]:
    """One FMU run via fmpy.simulate_fmu; ``inputs`` columns: time, v, w, wdot."""
    import fmpy

    sv = start_values(p, psi0=psi0, psidot0=psidot0, sliding=bool(sliding), **options)
    sig = None
    if inputs is not None:
        sig = np.array([tuple(r) for r in inputs],
                       dtype=[("time", float), ("v", float), ("w", float), ("wdot", float)])
    from fmpy.fmi1 import FMICallException

    log = FmuLog("TowedWheel FMU")
    try:
        res = fmpy.simulate_fmu(fmu_dir, stop_time=t_end, output_interval=h, start_values=sv,
                                input=sig, output=outputs, logger=log.logger)
    except FMICallException as exc:
        raise log.error(exc) from None
    t_last = float(res["time"][-1]) if len(res) else float("nan")
    if not t_last >= t_end - 0.5 * h:
        # fmpy ends a run quietly when doStep answers fmi2Discard: say so, with the reason
        said = "; ".join(m for st, m in log.messages if st >= 2) or "(no message)"
        raise FmuError(f"TowedWheel FMU: the run stopped at t = {t_last:g} s of {t_end:g} s: "
                       f"{said}")
    return {name: np.asarray(res[name]) for name in res.dtype.names}
