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

__all__ = ["repo_root", "DEFAULT_MODEL", "ensure_fmu", "unzipped", "run_fmu", "start_values"]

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
    """The FMU ``model`` (TowedWheelNative, TowedWheel or TowingCar): ``path`` if given and
    present, else ``dist/<model>.fmu``, (re)built by build_fmu.py when missing or older than
    the sources.  The default is TowedWheelNative: the same trajectories as the pythonfmu
    TowedWheel.fmu (both run the compiled core), cheaper per step and to instantiate."""
    root = repo_root()
    fmu = Path(path) if path else root / "dist" / f"{model}.fmu"
    if path and fmu.exists():
        return fmu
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
    """The FMU extracted into a folder beside it named by its content hash.

    The folder persists, so the numba cache the bundled package writes there is reused
    by later processes (Dask workers, later runs): the kernels compile once per build.
    ``warm`` runs a 10 ms simulation to fill that cache before workers start.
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
        try:
            os.replace(tmp, target)
        except OSError:  # another process won the race
            import shutil
            shutil.rmtree(tmp, ignore_errors=True)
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
    res = fmpy.simulate_fmu(fmu_dir, stop_time=t_end, output_interval=h, start_values=sv,
                            input=sig, output=outputs)
    return {name: np.asarray(res[name]) for name in res.dtype.names}
