"""Build step of the package: the compiled core (fmu_src/native/twcore.c) as a plain
shared library ``towedwheel/_native/libtwcore.so`` loaded with ctypes (no Python C API).

``pyproject.toml`` holds the metadata; this file only adds the library, built at
``pip install -e .`` / ``pip install .`` (needs a C99 compiler).  During development:
``python setup.py build_ext --inplace``.
"""

import os
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

NATIVE = os.path.join("fmu_src", "native")
# -ffp-contract=off: no fused multiply-add, so every build of the core (this library,
# the native FMU, a rebuild from the FMU's sources) rounds the same way
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-ffp-contract=off"]


class build_plain_lib(build_ext):
    """build_ext for a ctypes library: no PyInit_ export, plain file name."""

    def get_export_symbols(self, ext):
        return ext.export_symbols

    def get_ext_filename(self, ext_name):
        suffix = ".dll" if sys.platform == "win32" else (
            ".dylib" if sys.platform == "darwin" else ".so")
        return os.path.join(*ext_name.split(".")) + suffix


setup(
    ext_modules=[Extension(
        "towedwheel._native.libtwcore",
        sources=[os.path.join(NATIVE, "twcore.c")],
        include_dirs=[NATIVE],
        extra_compile_args=[] if sys.platform == "win32" else CFLAGS,
        libraries=[] if sys.platform == "win32" else ["m"],
    )],
    cmdclass={"build_ext": build_plain_lib},
)
