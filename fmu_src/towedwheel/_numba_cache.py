"""A numba cache locator for the copies of this package bundled in FMUs.

An FMU importer extracts the FMU into a fresh temporary folder for every run, so numba's
own cache (next to the source file, keyed by its path and modification time) misses
every time and the kernels compile again in every process. For a bundled copy (the
package imported under a build-unique name such as ``towedwheel_fmu_<hash>``) this
locator keeps the cache in a per-user folder named after that bundle, keyed by the
source file's *content*, so a build compiles once per machine.

Folder: ``$TOWEDWHEEL_NUMBA_CACHE`` or ``$XDG_CACHE_HOME/towedwheel/numba`` (default
``~/.cache/towedwheel/numba``). Not used for the installed ``towedwheel`` package.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

__all__ = ["install"]

_installed = False


def _root() -> Path:
    env = os.environ.get("TOWEDWHEEL_NUMBA_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "towedwheel" / "numba"


def install(package_name: str, package_dir: str) -> None:
    """Register the locator for ``package_name`` (a bundled copy living in package_dir)."""
    global _installed
    if _installed:
        return
    try:
        from numba.core import caching
    except Exception:  # pragma: no cover - numba missing: nothing to cache
        return
    pkg_dir = os.path.abspath(package_dir)

    class BundleCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        def __init__(self, py_func: Any, py_file: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            rel = os.path.relpath(os.path.dirname(os.path.abspath(py_file)), pkg_dir)
            self._cache_path = str(_root() / package_name / rel)

        def get_cache_path(self) -> str:
            return self._cache_path

        def get_source_stamp(self) -> str:
            with open(self._py_file, "rb") as fh:
                return hashlib.sha1(fh.read()).hexdigest()

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            path = os.path.abspath(py_file)
            if not (os.path.exists(path) and path.startswith(pkg_dir + os.sep)):
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()  # type: ignore[no-untyped-call]  # numba's
            except OSError:
                return None
            return self

    caching.CacheImpl._locator_classes.insert(0, BundleCacheLocator)
    _installed = True
