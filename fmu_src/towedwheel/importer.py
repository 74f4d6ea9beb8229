"""How the project's own masters import an FMU with fmpy: the FMU's messages, the error
that carries them, and one extraction of each built FMU per process.

Used by the co-simulation master (``towedwheel.master``), the tyre-FMU harness and the
scenarios (``towedwheel.scenarios.fmu_runner``).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["FmuError", "FmuLog", "unzipped", "restore_fmpy_logger"]

_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


class FmuError(RuntimeError):
    """An FMU call failed; the message carries the FMU's own log lines."""


class FmuLog:
    """The FMU's messages, for fmpy: ``logger`` (for ``simulate_fmu``) or ``callbacks()``
    (for ``FMU2Slave.instantiate``).  Warnings are printed to stderr as they come; every
    message of status warning or worse is kept for ``error()``."""

    def __init__(self, name: str = "FMU") -> None:
        self.name = name
        self.messages: list[tuple[int, str]] = []
        self._keep: list[Any] = []     # the ctypes callbacks, alive while fmpy holds them

    def logger(self, env: Any, instance: Any, status: int, category: bytes,
               message: bytes) -> None:
        text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
        text = text.replace("%%", "%")      # a format string without arguments
        status = int(status)
        if status >= 1:
            self.messages.append((status, text))
        if status == 1:
            print(f"towedwheel: {self.name} warning: {text}", file=sys.stderr)

    def callbacks(self) -> Any:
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

    def error(self, exc: BaseException) -> FmuError:
        """The FmuError for a failed call ``exc`` (fmpy's FMICallException)."""
        status = getattr(exc, "status", None)
        label = _STATUS[status] if isinstance(status, int) and 0 <= status < 6 else "failed"
        said = "; ".join(m for st, m in self.messages if st >= 2) or "(no message)"
        return FmuError(f"{self.name}: {exc} [{label}]: {said}")


_KEEP: list[Any] = []


def restore_fmpy_logger() -> None:
    """Point fmpy's logger proxy at a logger that lives as long as the process.

    fmpy formats an FMU's messages through one process-wide slot (its C proxy keeps the
    last logger given to ``addLoggerProxy``); ``fmpy.simulate_fmu(logger=f)`` leaves the
    slot pointing at a ctypes thunk of ``f`` that is freed when the call returns, and
    the next FMU run with fmpy's default callbacks that logs a message (a warning, say)
    would call freed memory.  Called after every such run of ours."""
    try:
        from ctypes import byref

        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage
        from fmpy.logging import addLoggerProxy
    except Exception:  # noqa: BLE001 - no proxy on this platform: nothing to restore
        return
    if not _KEEP:
        # the thunk object itself is kept: reading ``cb.logger`` back would give a new
        # function object over the same address that does not own the thunk, and
        # assigning that one would free the thunk the proxy still points at
        _KEEP.append(fmi2CallbackLoggerTYPE(printLogMessage))
    cb = fmi2CallbackFunctions()
    cb.logger = _KEEP[0]
    addLoggerProxy(byref(cb))


_UNZ: dict[str, str] = {}


class kept_cwd:
    """The working directory as it was, after the block (a context manager).  fmpy
    changes to an FMU's binary folder to load its library and, when the load fails,
    raises without changing back (fmpy/fmi1.py, ``_FMU.__init__``): the importer's
    process was left in the unzipped FMU's folder, where a relative path names another
    file (and which the next extraction may remove).  Every place that loads an FMU
    through fmpy does it inside this block."""

    def __enter__(self) -> None:
        self.cwd = os.getcwd()

    def __exit__(self, *exc: Any) -> None:
        if os.getcwd() != self.cwd:
            os.chdir(self.cwd)


def fmu2_slave(**kwargs: Any) -> Any:
    """fmpy's ``FMU2Slave(**kwargs)`` with the working directory kept (``kept_cwd``)."""
    from fmpy.fmi2 import FMU2Slave
    with kept_cwd():
        return FMU2Slave(**kwargs)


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

    from .resources import not_an_fmu

    fmu = Path(fmu).resolve()
    key = str(fmu)
    if key in _UNZ and os.path.isdir(_UNZ[key]):
        return _UNZ[key]
    # an FMU is a zip archive with a modelDescription.xml at its root: anything else is
    # said before a folder is made beside it (a text file once left an empty .unzip_*
    # folder and a BadZipFile traceback)
    why = not_an_fmu(fmu)
    if why is not None:
        raise FmuError(f"'{fmu}' is not an FMU: {why}")
    digest = hashlib.sha1(fmu.read_bytes()).hexdigest()[:12]
    target = fmu.parent / f".{fmu.stem}_{digest}"
    if not (target / "modelDescription.xml").exists():
        import shutil
        tmp = Path(tempfile.mkdtemp(prefix=".unzip_", dir=fmu.parent))
        try:
            fmpy.extract(key, str(tmp))
        except Exception as exc:   # a damaged archive: no half-extracted folder left
            shutil.rmtree(tmp, ignore_errors=True)
            raise FmuError(f"'{fmu}' cannot be extracted: {exc}") from exc
        try:
            os.replace(tmp, target)
        except OSError:  # another process won the race
            shutil.rmtree(tmp, ignore_errors=True)
        for old in fmu.parent.glob(f".{fmu.stem}_*"):
            if old.is_dir() and old != target and len(old.name) == len(target.name):
                shutil.rmtree(old, ignore_errors=True)   # a previous build's extraction
    _UNZ[key] = str(target)
    if warm and fmu.stem == "TowedWheel":
        with kept_cwd():
            fmpy.simulate_fmu(str(target), stop_time=0.01, output_interval=0.005,
                              output=["psi"])
    return _UNZ[key]
