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
