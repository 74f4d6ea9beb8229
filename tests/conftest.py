import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / "scenarios" / "params"


@pytest.fixture
def table1_path():
    return PARAMS / "table1_point_M.toml"


@pytest.fixture
def table2_path():
    return PARAMS / "table2_rig.toml"


# pythonfmu FMUs that ran in this process (through fmpy or libcosim) occasionally corrupt
# the heap in library destructors at interpreter exit ("corrupted double-linked list",
# seen in about 1 of 10 plain fmpy runs of the TowedWheel FMU, never during a run).
# Once pytest has reported, leave with its exit status without running them.
_EXIT = {"status": None}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    import sys
    if _EXIT["status"] is not None and os.environ.get("TOWEDWHEEL_NO_FAST_EXIT") != "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT["status"])
