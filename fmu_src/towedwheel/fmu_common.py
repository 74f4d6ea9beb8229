"""What the FMU slaves share: a pythonfmu variable from a table entry (``FmuVar``) and the
exit guard for pythonfmu 0.7.0's C++ wrapper (``guard_process_exit``).

Imported only by the slaves (``fmu_src/TowedWheel.py``, ``TowingCar.py``,
``TyreModels.py``), so the package itself does not need pythonfmu.

The exit abort (issue 10).  The wrapper binary of every pythonfmu FMU
(``binaries/linux64/<model>.so``) keeps a global ``std::shared_ptr<PyState>`` that
``createInstance`` fills on the first instantiation.  At process exit, C++ static
destruction releases it (the control block is freed), and afterwards the library
destructor ``onLibraryUnload`` (run from ``_dl_fini``) calls the exported
``finalizePythonInterpreter``, which assigns ``nullptr`` to the destroyed ``shared_ptr``
and so releases the freed block a second time: a write into a freed heap chunk.  Whether
glibc notices ("corrupted double-linked list", SIGABRT) depends on the heap layout.
The remedy here: on the first instantiation in a process, pin the FMU's own binary
(``RTLD_NOLOAD | RTLD_NODELETE``: it is the copy the importer loaded, and it stays mapped
until the process ends) and register its ``finalizePythonInterpreter`` with the C
library's exit handlers.  Registered after the library's static destructors, it runs
before them: the shared_ptr is reset while it is alive (in a Python host the wrapper's
worker thread only joins, Python is not touched), so the static destructor and the
later ``onLibraryUnload`` find an empty pointer and free nothing.

Platforms: Linux (glibc) measured.  On Windows the wrapper calls
``finalizePythonInterpreter`` from ``DllMain`` at ``DLL_PROCESS_DETACH``; the guard is not
installed there (untested, no Windows machine).
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

from pythonfmu.enums import Fmi2Causality, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

__all__ = ["scalar_variable", "guard_process_exit", "binary_path"]

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUS = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter,
         "output": Fmi2Causality.output}
_VARI = {"continuous": Fmi2Variability.continuous, "fixed": Fmi2Variability.fixed,
         "tunable": Fmi2Variability.tunable, "discrete": Fmi2Variability.discrete}

# binaries already guarded in this process (resolved path -> the pinned library handle)
_GUARDED: dict[str, ctypes.CDLL] = {}


def scalar_variable(var, getter=None):
    """The pythonfmu ScalarVariable of ``var`` (outputs get no variability attribute)."""
    kw = dict(causality=_CAUS[var.causality], description=var.description)
    if var.causality != "output":
        kw["variability"] = _VARI[var.variability]
    if getter is not None:
        kw["getter"] = getter
    return _TYPES[var.type](var.name, **kw)


def binary_path(resources: str | None, model_identifier: str) -> Path | None:
    """The FMU binary the importer loaded: ``<fmu root>/binaries/linux64/<model>.so``.

    ``resources`` is the FMU's resources folder, as pythonfmu hands it to the slave (a
    path; a ``file://`` URI is also accepted).  None on platforms other than Linux.
    """
    if resources is None or not sys.platform.startswith("linux"):
        return None
    res = str(resources)
    if res.startswith("file://"):
        res = res[len("file://"):]
    return Path(res).resolve().parent / "binaries" / "linux64" / f"{model_identifier}.so"


def guard_process_exit(resources: str | None, model_identifier: str) -> str | None:
    """Install the exit guard for this FMU's binary once per process (see module doc).

    Returns None when the guard is in place (or not needed on this platform), otherwise
    a message saying why it could not be installed (the slave logs it as a warning).
    """
    path = binary_path(resources, model_identifier)
    if path is None:
        return None
    key = str(path)
    if key in _GUARDED:
        return None
    try:
        # RTLD_NOLOAD: only the copy already loaded by the importer (else OSError);
        # RTLD_NODELETE: never unmapped, so the registered function stays valid
        lib = ctypes.CDLL(key, mode=os.RTLD_NOW | os.RTLD_NOLOAD | os.RTLD_NODELETE)
        fin = lib.finalizePythonInterpreter
        libc = ctypes.CDLL(None)
        # glibc exports __cxa_atexit, not atexit; dso handle NULL: run at exit() only.
        # The handler takes no argument; the extra NULL argument is ignored (SysV ABI).
        reg = libc.__cxa_atexit
        reg.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
        reg.restype = ctypes.c_int
        if reg(ctypes.cast(fin, ctypes.c_void_p), None, None) != 0:
            return f"exit guard not installed: __cxa_atexit failed for {key}"
    except (OSError, AttributeError) as exc:
        return f"exit guard not installed for {key}: {exc}"
    _GUARDED[key] = lib
    return None
