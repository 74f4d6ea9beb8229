"""Where the project's files are: in the source tree, or shipped inside the package.

The package runs from two places:

- the source tree (``pip install -e .``, or ``fmu_src`` on the path): the FMU slaves and
  the C sources sit in ``fmu_src/`` beside the package, the scenario and parameter files
  in the project's ``scenarios/``, built FMUs go to its ``dist/``;
- an installed wheel: ``setup.py`` copies the slaves and C sources into
  ``towedwheel/_fmu_src/`` and the scenario files into ``towedwheel/_data/scenarios/``;
  built FMUs go to ``$TOWEDWHEEL_DIST`` or ``./dist`` in the current folder.

Every other module asks here, so that nothing else knows which of the two it is.

The paths a user names are checked here too, before any work starts: ``params_file``
(a parameter file, or a bundled set by its name), ``input_file``, ``output_file`` and
``output_folder``; each refusal is a ``ParameterError`` that names the option and the
path, on one line.  ``MissingExtra`` is the error of an optional dependency that is not
installed; its message names the pip extra that brings it.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import ParameterError

__all__ = ["PKG", "source_root", "fmu_sources", "license_file", "scenario_dir", "params_dir", "dist_dir",
           "bundled_params", "params_file", "input_file", "output_file",
           "output_folder", "MissingExtra"]

PKG = Path(__file__).resolve().parent


def source_root() -> Path | None:
    """The project folder when the package runs from the source tree, else None."""
    root = PKG.parent.parent
    if (root / "build_fmu.py").is_file() and (PKG.parent / "native" / "twcore.c").is_file():
        return root
    return None


def fmu_sources() -> Path:
    """The folder with the FMU slaves (``TowedWheel.py``, ...), ``native/`` (the C core and
    its FMI wrappers) and ``shim/`` (the status adapter)."""
    root = source_root()
    return PKG.parent if root is not None else PKG / "_fmu_src"


def license_file() -> Path:
    """The project's licence text (``LICENSE``), which the FMUs carry in
    ``documentation/licenses/``: the project's file in the source tree, its copy under
    ``_fmu_src/`` in a wheel."""
    root = source_root()
    return root / "LICENSE" if root is not None else PKG / "_fmu_src" / "LICENSE"


def scenario_dir() -> Path:
    """The scenario files (``*.toml``), with ``params/`` and ``vehicle/`` inside."""
    root = source_root()
    return root / "scenarios" if root is not None else PKG / "_data" / "scenarios"


def params_dir() -> Path:
    """The parameter files (Table 1, Table 2 and the envelope's sets)."""
    return scenario_dir() / "params"


def dist_dir() -> Path:
    """Where built FMUs go by default: ``$TOWEDWHEEL_DIST``, else the project's ``dist/``
    (source tree: the folder of the README's quick starts), else ``dist`` in the current
    folder (an installed wheel)."""
    env = os.environ.get("TOWEDWHEEL_DIST")
    if env:
        return Path(env)
    root = source_root()
    if root is not None:
        return root / "dist"
    return Path.cwd() / "dist"


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message (one line) names the extra
    that installs it, e.g. ``pip install 'towedwheel[reference]'``."""


# -- the parameter sets shipped with the package ------------------------------------------

def bundled_params() -> dict[str, Path]:
    """The bundled parameter sets: {name (the file's stem): file}, sorted by name."""
    return {f.stem: f for f in sorted(params_dir().glob("*.toml"))}


def params_file(text: str | Path, what: str = "--params") -> Path:
    """A parameter file named by the user (option ``what``): a path to a TOML file, or
    the name of a bundled set (``table2_rig``, ``table2_rig.toml``; ``bundled_params``).
    A path that exists wins over a bundled name; a folder, or neither, is refused."""
    _not_empty(text, what)
    path = Path(text)
    if path.is_file():
        return path
    if path.is_dir():
        raise ParameterError(f"{what} '{text}' is a folder: give a parameter file (TOML) "
                             f"or the name of a bundled set ('towedwheel params list')")
    sets = bundled_params()
    name = path.name[:-5] if path.name.endswith(".toml") else path.name
    if str(text) in (name, name + ".toml") and name in sets:
        return sets[name]
    raise ParameterError(f"{what} '{text}' does not exist, nor is it a bundled parameter "
                         f"set (one of {', '.join(sets)}; 'towedwheel params list')")


# -- paths given by the user, checked before the work starts ------------------------------

def _not_empty(text: str | Path, what: str) -> None:
    """An empty path is refused: Path('') is the current folder ('--out ""', an unset
    shell variable, wrote into it; 'build-fmu --out ""' fell back to dist/)."""
    if isinstance(text, str) and not text.strip():
        raise ParameterError(f"{what} {text!r} is empty: give a path")


def input_file(text: str | Path, what: str) -> Path:
    """A file to read (option ``what``): it exists and is not a folder."""
    _not_empty(text, what)
    path = Path(text)
    if path.is_dir():
        raise ParameterError(f"{what} '{text}' is a folder, not a file")
    if not path.is_file():
        raise ParameterError(f"{what} '{text}' does not exist")
    return path


def not_an_fmu(path: str | Path) -> str | None:
    """Why the file ``path`` is not an FMU (a zip archive with modelDescription.xml at its
    root), or None if it is one; the callers raise their own error with it."""
    import zipfile
    if not zipfile.is_zipfile(path):
        return ("not a zip archive (an FMU is a zip with modelDescription.xml at its "
                "root)")
    with zipfile.ZipFile(path) as z:
        if "modelDescription.xml" not in z.namelist():
            return "the zip archive has no modelDescription.xml at its root"
    return None


def fmu_file(text: str | Path, what: str) -> Path:
    """An FMU to read (option ``what``): a file that is a zip archive with
    modelDescription.xml at its root."""
    path = input_file(text, what)
    why = not_an_fmu(path)
    if why is not None:
        raise ParameterError(f"{what} '{text}' is not an FMU: {why}")
    return path


def _writable_below(path: Path, what: str, text: str | Path) -> None:
    """The nearest existing folder at or above ``path`` is a folder we may write in."""
    anc = path
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise ParameterError(f"{what} '{text}': '{anc}' is a file, not a folder")
    try:                                   # a probe: permissions alone mislead (root,
        fd, probe = tempfile.mkstemp(dir=anc, prefix=".towedwheel-probe-")   # read-only
        os.close(fd)                                                         # mounts)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(f"{what} '{text}': cannot write in '{anc}' "
                             f"({exc.strerror or exc})") from None


def output_file(text: str | Path, what: str, parent_must_exist: bool = False) -> Path:
    """A file to write (option ``what``): not a folder, in a place we may write to
    (its folder is made when missing, unless ``parent_must_exist``)."""
    _not_empty(text, what)
    path = Path(text)
    if path.is_dir():
        raise ParameterError(f"{what} '{text}' is a folder, not a file: give a file name")
    if parent_must_exist and not path.absolute().parent.is_dir():
        raise ParameterError(f"{what} '{text}': the folder '{path.parent}' does not exist")
    _writable_below(path.absolute().parent, what, text)
    return path


def output_folder(text: str | Path, what: str) -> Path:
    """A folder to write into (option ``what``): not a file, in a place we may write to
    (made when missing)."""
    _not_empty(text, what)
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{what} '{text}' is a file: give a folder")
    _writable_below(path.absolute(), what, text)
    return path
