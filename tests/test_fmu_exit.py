"""Host processes that ran this project's pythonfmu FMUs leave cleanly (issue 10).

Plain subprocesses, as a user runs them (no ``os._exit``): each must end with exit status
0 and no heap-corruption message on stderr.  Before the exit guard in
``towedwheel.fmu_common`` the abort was random (SIGABRT in 7 of 30 plain fmpy runs of
TowedWheel, 26 of 30 of TowingCar, 2 of 10 libcosim runs of TowingCar on this machine),
so a small sample can miss a regression; ``benchmarks/exit_status.py`` runs the full count
(30 fmpy scripts, 30 ``fmpy simulate`` calls, 10 libcosim scripts per FMU).
"""

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("fmpy")
pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]

_spec = importlib.util.spec_from_file_location("exit_status", ROOT / "benchmarks" / "exit_status.py")
exit_status = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(exit_status)


_spec = importlib.util.spec_from_file_location("memory_per_instance",
                                               ROOT / "benchmarks" / "memory_per_instance.py")
memory = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(memory)

from conftest import CAR, CAR3, FMI3  # noqa: E402
from _tools import require_module  # noqa: E402


@pytest.fixture(scope="module")
def fmus(built):
    out = {m: built.fmu(m) for m in exit_status.FMUS}
    out["TowedWheelNative"] = built.fmu("TowedWheelNative")
    out["fmi3/TowedWheelNative"] = built.fmu(FMI3)
    out["TowingVehicleNative"] = built.fmu(CAR)
    out["fmi3/TowingVehicleNative"] = built.fmu(CAR3)
    return out


@pytest.mark.parametrize("model", exit_status.FMUS)
def test_plain_fmpy_scripts_exit_0(fmus, model):
    r = exit_status.count(fmus[model], "fmpy", 5, workers=2)
    # every run: status 0, no "corrupted ..." on stderr (no tolerance: one abort fails)
    assert r["not_clean"] == 0 and r["statuses"] == [0], r


@pytest.mark.parametrize("model", exit_status.FMUS)
def test_plain_libcosim_scripts_exit_0(fmus, model):
    pytest.importorskip("libcosimpy")
    r = exit_status.count(fmus[model], "cosim", 2, workers=2)
    assert r["not_clean"] == 0 and r["statuses"] == [0], r


def test_fmpy_simulate_cli_exit_0(fmus):
    r = exit_status.count(fmus["TowedWheel"], "cli", 2, workers=2)
    assert r["not_clean"] == 0 and r["statuses"] == [0], r


def test_many_instantiations_keep_the_slave_module_alive(fmus):
    """200 instantiate/free cycles in one process (the wrapper's findClass releases a
    borrowed reference to the slave module's __dict__ each time)."""
    rc, refs, err = exit_status.cycles(fmus["TowedWheel"], 200)
    assert exit_status.is_clean(rc, err), err[-600:]
    first, least, last = refs
    assert least >= first          # exact integers: the dict's references never drop


@pytest.mark.parametrize("model", exit_status.NATIVE_FMUS)
def test_native_fmus_plain_fmpy_and_ecos_scripts_exit_0(fmus, model):
    """TowedWheelNative and TowingVehicleNative, FMI 2.0 and 3.0: plain fmpy and ecos
    scripts exit cleanly."""
    r = exit_status.count(fmus[model], "fmpy", 3, workers=2)
    assert r["not_clean"] == 0 and r["statuses"] == [0], r
    require_module("ecospy", "ecospy (NTNU's ecos)")
    r = exit_status.count(fmus[model], "ecos", 2, workers=2)
    assert r["not_clean"] == 0 and r["statuses"] == [0], r


def test_pythonfmu_instances_do_not_grow_the_heap(fmus):
    """100 instantiate/initialise/step/free cycles of TowedWheel.fmu after 30 of warm-up:
    the Python heap (tracemalloc) grows by less than 1 KiB per cycle and sys.path not at
    all (before the status adapter reused the wrapper's instances: 9.85 KiB per cycle and
    one sys.path entry per instantiation; the full 1000 cycles, with the RSS:
    benchmarks/memory_per_instance.py).  The bound: measured 195-322 B per cycle over
    nine runs of this test's measurement (eighth session, the tree of the session's
    start and its end alike), of it about 240 B at the slave's side and the rest fmpy's
    ctypes function pointers, collected late; the former bound of 256 B failed a CI run
    at 271 B.  1 KiB stays ten times below the regression it guards against."""
    r = memory.measure(fmus["TowedWheel"], 100, warmup=30, trace=True, timeout=600)
    assert r["py_per_cycle"] < 1024, r
    assert r["sys_path"] < 20, r
