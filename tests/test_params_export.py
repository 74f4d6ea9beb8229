"""Parameter files for any importer (issue 20, item 2): ``towedwheel params export`` and
``towedwheel.params.fmu_start_values``.

- the start values are the FMU's variables (every key declared, causality parameter or
  input), with the file's values: v becomes the input v_hitch_x;
- the exported JSON, given to the native FMU as start values, runs the trajectory of the
  library's solver with the file's parameters (bitwise: the same C core);
- the .ssv file is an SSP 1.0 parameter set of the same values, written by the writer
  the SSP archive uses (``towedwheel.ssv``);
- bad input: one line, exit status 2.
"""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from towedwheel.fmu_interface import by_name
from towedwheel.params import ParameterError, TowedWheelParams, fmu_start_values, load_params
from towedwheel.ssv import NS, parameter_set, read_ssv
from towedwheel.tyres.fmu_variables import tyre_by_name

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "scenarios" / "params").glob("*.toml"))


def cli(*args):
    return subprocess.run([sys.executable, "-m", "towedwheel", *args], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_start_values_are_the_fmus_variables(path):
    vals = fmu_start_values(path)
    p = load_params(path)
    variables = by_name()
    for name, val in vals.items():
        assert variables[name].causality in ("parameter", "input"), name
        assert val == getattr(p, "v" if name == "v_hitch_x" else name), name
    # every parameter of the file reaches the FMU
    assert len(vals) == len(vars(TowedWheelParams()))
    assert "psidot0" not in vals
    assert fmu_start_values(path, psidot0=0.0)["psidot0"] == 0.0
    with pytest.raises(ParameterError, match="psidot0"):
        fmu_start_values(path, psidot0=float("nan"))


def test_tyre_fmu_export_is_its_parameters(tmp_path):
    out = tmp_path / "caravan_25ms.json"
    r = cli("params", "export", str(ROOT / "scenarios/params/caravan_25ms.toml"),
            "--format", "json", "--fmu", "TyreModels", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    vals = json.loads(out.read_text())
    p = load_params(ROOT / "scenarios/params/caravan_25ms.toml")
    tv = tyre_by_name()
    assert vals and all(tv[k].causality == "parameter" and vals[k] == getattr(p, k)
                        for k in vals)


def test_ssv_file_is_an_ssp_parameter_set(tmp_path):
    src = ROOT / "scenarios/params/table2_rig.toml"
    out = tmp_path / "table2_rig.ssv"
    r = cli("params", "export", str(src), "--format", "ssv", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    root = ET.parse(out).getroot()
    assert root.tag == f"{{{NS['ssv']}}}ParameterSet"
    assert root.get("version") == "1.0" and root.get("name") == "table2_rig"
    reals = root.findall(f"{{{NS['ssv']}}}Parameters/{{{NS['ssv']}}}Parameter/"
                         f"{{{NS['ssv']}}}Real")
    vals = fmu_start_values(src)
    assert len(reals) == len(vals)
    assert read_ssv(out) == vals                       # repr: the same doubles back
    # the SSP archive's parameter binding is the same writer's element
    el = parameter_set(vals, "table2_rig")
    ET.indent(el)
    assert ET.tostring(el) == ET.tostring(root)


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    r = cli("params", "export", str(tmp_path / "missing.toml"), "--format", "json", "--out",
            str(tmp_path))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "does not exist" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text('[parameters]\nk = { value = -1.0, unit = "N/m^2" }\n'
                   'base = "x"\n')
    r = cli("params", "export", str(bad), "--format", "json", "--out", str(tmp_path / "y"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    (tmp_path / "a_file").write_text("x")
    r = cli("params", "export", str(ROOT / "scenarios/params/table1_point_M.toml"),
            "--format", "json", "--out", str(tmp_path / "a_file"))
    assert r.returncode == 2 and "is a file" in r.stderr
    r = cli("params", "export", str(ROOT / "scenarios/params/table1_point_M.toml"),
            "--format", "json", "--out", str(tmp_path / "no" / "dir"))   # folders: made
    assert r.returncode == 0 and (tmp_path / "no" / "dir" / "table1_point_M.json").is_file()


fmpy = pytest.importorskip("fmpy")


@pytest.mark.fmu
def test_exported_start_values_run_the_files_model(built, tmp_path):
    """The rig (Table 2) from its file, through the JSON export, in the native FMU: 1 s
    from rest plus a small kick, bitwise the library solver's psi with that file."""
    from towedwheel.cosim import ALL_NAMES, native_zoh_run
    from towedwheel.nonlinear import make_solver
    from towedwheel.nonlinear.options import SolverOptions
    src = ROOT / "scenarios/params/table2_rig.toml"
    out = tmp_path / "rig.json"
    r = cli("params", "export", str(src), "--format", "json", "--psidot0=-0.3",
            "--out", str(tmp_path), "--name", "rig")
    assert r.returncode == 0, r.stderr
    start = json.loads(out.read_text())
    h = 1e-3
    res = fmpy.simulate_fmu(built.dir("TowedWheelNative"), stop_time=1.0, output_interval=h,
                            start_values=start, output=["psi"])
    p = load_params(src)
    s = make_solver(p, SolverOptions(), psidot0=-0.3)
    t = res["time"]
    u = np.column_stack([np.full(t.size, p.v), np.zeros(t.size), np.zeros(t.size)])
    ref = native_zoh_run(s, t, u)[:, ALL_NAMES.index("psi")]
    assert np.max(np.abs(ref)) > 1e-3
    assert np.max(np.abs(res["psi"] - ref)) < 1e-13          # rad: fmpy's clock rounding


def test_tyre_fmu_export_refuses_psidot0():
    """``--psidot0`` is a start value of the towed-wheel FMUs (the caster's initial rate);
    the TyreModels FMU has no caster, so asking for it with ``--fmu TyreModels`` is
    refused with a message naming it, not silently dropped; without it the export is the
    tyre FMU's parameters alone (no psidot0 key)."""
    from towedwheel.params_cli import export_values
    src = ROOT / "scenarios/params/table2_rig.toml"
    assert "psidot0" not in export_values(src, "TyreModels")
    with pytest.raises(ParameterError, match="psidot0.*no caster"):
        export_values(src, "TyreModels", psidot0=-2.0)


def test_psidot0_has_the_fmus_range():
    """probe20d: ``params export --psidot0 1e9`` wrote a start value that the FMUs refuse
    (their declared psidot0 range is INITIAL_RANGES', [-1000, 1000] rad/s, the solver's
    too); the ends are kept."""
    from towedwheel.nonlinear.options import INITIAL_RANGES as SOLVER_RANGES
    from towedwheel.params import INITIAL_RANGES
    assert SOLVER_RANGES is INITIAL_RANGES                 # one range, defined once
    p = TowedWheelParams()
    with pytest.raises(ParameterError, match=r"'psidot0' = 1e\+09 is out of range: .* "
                                             r"\[-1000, 1000\]"):
        fmu_start_values(p, psidot0=1e9)
    with pytest.raises(ParameterError, match="'psidot0' = True is not a number"):
        fmu_start_values(p, psidot0=True)
    assert fmu_start_values(p, psidot0=-1000.0)["psidot0"] == -1000.0
