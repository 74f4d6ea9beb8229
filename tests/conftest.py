import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# under pytest-xdist (the README's test command: one worker per CPU) each worker keeps
# to one BLAS thread, so that two workers do not run four threads on two cores; set
# before numpy is first imported in the worker (a plain run keeps numpy's default)
if os.environ.get("PYTEST_XDIST_WORKER"):
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / "scenarios" / "params"


@pytest.fixture
def table1_path():
    return PARAMS / "table1_point_M.toml"


@pytest.fixture
def table2_path():
    return PARAMS / "table2_rig.toml"


FMI3 = "TowedWheelNative3"   # built.fmu(FMI3): fmi3/TowedWheelNative.fmu (FMI 3.0)
CAR = "TowingVehicleNative"  # built.fmu(CAR): the native towing vehicle (FMI 2.0)
CAR3 = "TowingVehicleNative3"   # fmi3/TowingVehicleNative.fmu (FMI 3.0)


class _Built:
    """The project's FMUs, each built once per test session (``towedwheel.fmu_build``) and
    extracted once: ``built.fmu(model)`` is the .fmu file (model ``FMI3``: the FMI 3.0
    TowedWheelNative), ``built.dir(model)`` the
    folder it was extracted to (a pythonfmu FMU's package stays imported in the process,
    so every run of it must use the same folder)."""

    def __init__(self, tmp_path_factory):
        self._tmp = tmp_path_factory
        self._fmu, self._dir = {}, {}

    def fmu(self, model: str = "TowedWheelNative") -> Path:
        if model not in self._fmu:
            import towedwheel.fmu_build as builder
            from towedwheel.fmu_build import vehicle_native
            dest = self._tmp.mktemp(f"dist_{model}")
            self._fmu[model] = (builder.build_native(dest) if model == "TowedWheelNative"
                                else builder.build_native_fmi3(dest) if model == FMI3
                                else vehicle_native.build_vehicle_native(dest) if model == CAR
                                else vehicle_native.build_vehicle_native_fmi3(dest)
                                if model == CAR3
                                else builder.build(dest, model))
        return self._fmu[model]

    def dir(self, model: str = "TowedWheelNative") -> str:
        if model not in self._dir:
            import fmpy
            d = self._tmp.mktemp(f"unz_{model}")
            fmpy.extract(str(self.fmu(model)), str(d))
            self._dir[model] = str(d)
        return self._dir[model]


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    return _Built(tmp_path_factory)


@pytest.fixture(autouse=True)
def _fmpy_logger_slot():
    """fmpy keeps one process-wide logger slot (towedwheel.importer.restore_fmpy_logger):
    a test that runs an FMU with its own logger leaves the slot pointing at a freed
    thunk, and the next test whose FMU logs through fmpy's default callbacks would call
    freed memory (a segfault of the whole suite).  Every test starts and ends with the
    slot on a logger that lives as long as the process."""
    from towedwheel.importer import restore_fmpy_logger
    restore_fmpy_logger()
    yield
    restore_fmpy_logger()


@pytest.fixture(autouse=True)
def _working_directory_kept():
    """Each test starts in the folder the previous one started in: a test whose FMU fails
    to load through fmpy outside the package's guard (towedwheel.importer.kept_cwd) would
    leave the process in that FMU's binaries folder, and a later test's relative path
    (scenarios/params/...) would name nothing (a fresh-clone CI run met it once, in
    test_accuracy_monitor's CLI call, 2 of 1812 tests)."""
    import os
    cwd = os.getcwd()
    yield
    if os.getcwd() != cwd:
        os.chdir(cwd)
