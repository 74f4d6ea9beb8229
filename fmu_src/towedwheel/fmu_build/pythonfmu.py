"""The pythonfmu FMUs: TowedWheel.fmu, TowingCar.fmu, TowingVehicle.fmu, TyreModels.fmu
(a thin slave in ``fmu_src/`` over a renamed copy of the package, pythonfmu's wrapper,
the FMI status adapter in front of it; ``towedwheel.fmu_build`` describes the steps)."""

from __future__ import annotations

import hashlib
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

from .. import resources
from .common import PKG, SRC, BuildError, postprocess
from .native import CORE_HEADERS, CORE_SOURCES

__all__ = ["SLAVES", "source_hash", "build", "compile_status_shim"]

SLAVE = SRC / "TowedWheel.py"
CAR_SLAVE = SRC / "TowingCar.py"
TYRE_SLAVE = SRC / "TyreModels.py"
VEHICLE_SLAVE = SRC / "TowingVehicle.py"
# slave file -> prefix of its bundled package name (unique per FMU and per build)
SLAVES = {"TowedWheel": (SLAVE, "towedwheel_fmu"), "TowingCar": (CAR_SLAVE, "towingcar_fmu"),
          "TyreModels": (TYRE_SLAVE, "tyremodels_fmu"),
          "TowingVehicle": (VEHICLE_SLAVE, "towingvehicle_fmu")}


def source_hash(slave: Path = SLAVE) -> str:
    """A short hash of what the FMU bundles: the package (without the sources a wheel
    ships inside it), the C core's sources, the slave.  Names relative to the package's
    parent and to the slaves' folder, so that the source tree and an installed wheel
    (whose slaves sit in ``towedwheel/_fmu_src``) give the same hash."""
    h = hashlib.sha1()
    pkg = [f for f in sorted(PKG.rglob("*.py"))
           if not {"_fmu_src", "_data"} & set(f.relative_to(PKG).parts)]
    for f, base in ([(f, PKG.parent) for f in pkg]
                    + [(f, SRC) for f in sorted((SRC / "native").glob("*.[ch]"))]
                    + [(slave, SRC)]):
        h.update(f.relative_to(base).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def _check_core_library() -> None:
    """TowedWheel.fmu bundles the compiled core built from fmu_src/native: it must exist
    and be newer than its sources (else the two FMUs would run different code)."""
    libs = sorted((PKG / "_native").glob("libtwcore.*"))
    how = "with 'python3 -m pip install -e .'"
    if not libs:
        raise BuildError(f"the compiled core {PKG / '_native'}/libtwcore.* is missing: "
                         f"build it {how}")
    if resources.source_root() is None:
        return        # an installed wheel: the library was built from the shipped sources
    newest_src = max((SRC / "native" / f).stat().st_mtime
                     for f in CORE_SOURCES + CORE_HEADERS)
    if max(f.stat().st_mtime for f in libs) < newest_src:
        raise BuildError(f"the compiled core {libs[0]} is older than its sources "
                         f"fmu_src/native/{{{','.join(CORE_SOURCES + CORE_HEADERS)}}}: "
                         f"rebuild it {how}")


def build(dest: Path, model: str = "TowedWheel") -> Path:
    """Build one FMU (a key of SLAVES: TowedWheel, TowingCar, TyreModels, TowingVehicle)
    into ``dest``."""
    from pythonfmu import FmuBuilder

    slave, prefix = SLAVES[model]
    if model == "TowedWheel":
        _check_core_library()
    dest.mkdir(parents=True, exist_ok=True)
    bundle = f"{prefix}_{source_hash(slave)}"
    with tempfile.TemporaryDirectory(prefix="towedwheel_fmu_") as tmpdir:
        tmp = Path(tmpdir)
        shutil.copytree(PKG, tmp / bundle, ignore=shutil.ignore_patterns(
            "__pycache__", "*.pyc", "*.nbi", "*.nbc", "_fmu_src", "_data"))
        text = slave.read_text()
        assert '_PKG = "towedwheel"' in text
        (tmp / slave.name).write_text(text.replace('_PKG = "towedwheel"', f'_PKG = "{bundle}"'))
        fmu = FmuBuilder.build_FMU(tmp / slave.name, dest=dest,
                                   project_files=[tmp / bundle],
                                   canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        # pythonfmu imported the slave and its bundled package from the temporary folder:
        # forget them, or an FMU loaded later in this process would find the stale
        # modules (whose folder is gone) instead of the FMU's own resources
        sys.modules.pop(model, None)
        for name in [m for m in sys.modules if m == bundle or m.startswith(bundle + ".")]:
            del sys.modules[name]
        # rewrite modelDescription.xml
        fixed = tmp / "fixed.fmu"
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(fixed, "w",
                                                          zipfile.ZIP_DEFLATED) as zout:
            linux_bin = f"binaries/linux64/{model}.so"
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = postprocess(data, model)
                if item.filename == linux_bin:
                    # pythonfmu's wrapper moves aside; the status adapter takes its name
                    inner = item.filename[:-3] + STATUS_INNER_SUFFIX + ".so"
                    zi = zipfile.ZipInfo(inner, item.date_time)
                    zi.external_attr, zi.compress_type = item.external_attr, item.compress_type
                    zout.writestr(zi, data)
                    data = compile_status_shim(model, tmp)
                zout.writestr(item, data)
        shutil.move(fixed, fmu)
    return Path(fmu)


SHIM_SRC = SRC / "shim" / "pythonfmu_status.c"
STATUS_INNER_SUFFIX = "_pythonfmu"   # = towedwheel.fmu_common.INNER_SUFFIX


def compile_status_shim(model: str, tmp: Path) -> bytes:
    """The FMI status adapter (``fmu_src/shim/pythonfmu_status.c``) compiled for ``model``.

    pythonfmu's wrapper answers fmi2Fatal for every Python exception and cannot answer
    fmi2Error; the adapter in front of it can (see the C file).  Needs a C compiler
    (``cc``, or ``$CC``) and fmpy's FMI 2.0 headers (``fmpy/c-code``).
    """
    import os
    import shlex
    import subprocess

    import fmpy
    from ..fmu_common import INNER_SUFFIX, STATUS_VR, TIME_VR

    assert INNER_SUFFIX == STATUS_INNER_SUFFIX
    headers = Path(fmpy.__file__).parent / "c-code"
    out = tmp / f"{model}_status.so"
    cc = shlex.split(os.environ.get("CC", "cc"))
    cmd = cc + ["-std=c99", "-O2", "-Wall", "-Wextra", "-shared", "-fPIC", f"-I{headers}",
                f'-DSHIM_INNER="{model}{INNER_SUFFIX}.so"', f"-DSHIM_STATUS_VR={STATUS_VR}u",
                f"-DSHIM_TIME_VR={TIME_VR}u", f'-DSHIM_MODEL="{model}"',
                str(SHIM_SRC), "-o", str(out), "-ldl", "-lpthread"]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise BuildError(f"no C compiler '{cc[0]}' (set CC): needed for the FMI status "
                         f"adapter {SHIM_SRC.name}") from None
    if r.returncode != 0:
        raise BuildError(f"compiling {SHIM_SRC.name} failed:\n"
                         f"{r.stderr}")
    return out.read_bytes()
