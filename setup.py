"""Build step of the package.

1. The compiled core (fmu_src/native/twcore.c and its other files, CORE_SOURCES) as a
   plain shared library
   ``towedwheel/_native/libtwcore.so`` loaded with ctypes (no Python C API).
2. In a wheel (``pip wheel .`` / ``pip install .``), the files the package needs from
   outside its folder, shipped inside it (``towedwheel.resources`` finds them): the FMU
   slaves, the C sources and the status adapter under ``towedwheel/_fmu_src/``, the
   scenario and parameter files under ``towedwheel/_data/scenarios/``.  An editable
   install (``pip install -e .``) reads them from the source tree instead.

``pyproject.toml`` holds the metadata; this file only adds these (needs a C99 compiler).
"""

import os
import shutil
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py
from setuptools.command.bdist_wheel import bdist_wheel

HERE = Path(__file__).resolve().parent
NATIVE = os.path.join("fmu_src", "native")
# -ffp-contract=off: no fused multiply-add, so every build of the core (this library,
# the native FMU, a rebuild from the FMU's sources) rounds the same way
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-ffp-contract=off"]
# the core's C files and headers: those of towedwheel.fmu_build.native (CORE_SOURCES,
# CORE_HEADERS; not imported here, setup.py runs before the package is importable;
# tests/test_native_fmu.py checks that the lists agree)
CORE_SOURCES = ["twcore.c", "tw_rule.c", "tw_state.c", "tw_step.c", "tw_transport.c",
                "tw_relax.c"]
CORE_HEADERS = ["twcore.h", "tw_internal.h", "tw_vars.h", "twf_var.h"]

# (source folder, patterns, destination inside the package)
SHIPPED = [
    ("fmu_src", ["TowedWheel.py", "TowingCar.py", "TowingVehicle.py", "TyreModels.py"],
     "_fmu_src"),
    (".", ["LICENSE"], "_fmu_src"),       # into the FMUs' documentation/licenses/
    ("fmu_src/native", ["*.c", "*.h", "README.md"], "_fmu_src/native"),
    ("fmu_src/shim", ["*.c"], "_fmu_src/shim"),
    ("scenarios", ["*.toml"], "_data/scenarios"),
    ("scenarios/params", ["*.toml"], "_data/scenarios/params"),
    ("scenarios/vehicle", ["*.xml"], "_data/scenarios/vehicle"),
]


class build_plain_lib(build_ext):
    """build_ext for a ctypes library: no PyInit_ export, plain file name."""

    def get_export_symbols(self, ext):
        return ext.export_symbols

    def get_ext_filename(self, ext_name):
        suffix = ".dll" if sys.platform == "win32" else (
            ".dylib" if sys.platform == "darwin" else ".so")
        return os.path.join(*ext_name.split(".")) + suffix


class build_py_with_sources(build_py):
    """build_py that also ships the slaves, C sources and scenario files (SHIPPED)."""

    def run(self):
        super().run()
        if self.editable_mode:
            return
        pkg = Path(self.build_lib) / "towedwheel"
        for src, patterns, dest in SHIPPED:
            for pattern in patterns:
                for f in sorted((HERE / src).glob(pattern)):
                    target = pkg / dest / f.name
                    target.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(f, target)


class bdist_wheel_any_python(bdist_wheel):
    """bdist_wheel tagged py3-none-<platform>: the compiled core is a plain C library
    loaded with ctypes (no Python C API), so one wheel serves every Python 3 of its
    platform.  setuptools tags a package with an extension for the building interpreter
    (cp311-cp311-linux_x86_64), and before the probe22b session pip refused the wheel in
    any other Python ("not a supported wheel on this platform"; the README: Python 3.10
    or newer, "in any venv; the file travels")."""

    def get_tag(self):
        _, _, plat = super().get_tag()
        return "py3", "none", plat


setup(
    ext_modules=[Extension(
        "towedwheel._native.libtwcore",
        sources=[os.path.join(NATIVE, f) for f in CORE_SOURCES],
        depends=[os.path.join(NATIVE, f) for f in CORE_HEADERS],
        include_dirs=[NATIVE],
        extra_compile_args=[] if sys.platform == "win32" else CFLAGS,
        libraries=[] if sys.platform == "win32" else ["m"],
    )],
    cmdclass={"build_ext": build_plain_lib, "build_py": build_py_with_sources,
              "bdist_wheel": bdist_wheel_any_python},
)
