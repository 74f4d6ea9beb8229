"""Issue 27, item 4: third-party checkers and one more way in (all pinned in .ci/run).

- The FMU Manipulation Toolbox (fmu-manipulation-toolbox 2.0): ``fmutool -input F
  -check`` on every FMU the project ships (the native wheel and vehicle, FMI 2.0 and
  3.0; the pythonfmu TowedWheel, TowingCar, TowingVehicle, TyreModels; the container)
  says "compliant with FMI-x" and "No semantic error", exit 0, no ERROR or WARNING line;
  the same command on an FMU with a semantic error (an output of variability fixed)
  exits non-zero naming it (the check can fail).
- pyssp-standard 0.9.1 reads TowedWheelSystem.ssp: its default experiment (start and
  stop time), the two components and their FMUs, the six connections and each
  component's parameter set with the values of scenarios/vehicle/OspSystemStructure.xml.
- The container FMU of the two native FMUs (towedwheel.fmu_build.container, the toolbox's
  fmucontainer) runs in fmpy and gives run_master's trajectory on the archive bitwise:
  both are the Jacobi scheme with the car initialised first (measured: 0 difference
  over 5 s in psi, the hitch forces and the car's Y).
"""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _tools import require, require_module  # noqa: E402
from conftest import CAR, CAR3, FMI3  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("TowedWheelNative", FMI3, CAR, CAR3, "TowedWheel", "TowingCar", "TowingVehicle",
           "TyreModels")


def _fmutool():
    return require(shutil.which("fmutool"), "fmutool (pip install fmu-manipulation-toolbox)")


def _check(fmu):
    r = subprocess.run([_fmutool(), "-input", str(fmu), "-check"], capture_output=True,
                       text=True, timeout=300)
    return r.returncode, r.stdout + r.stderr


@pytest.fixture(scope="module")
def container(built, tmp_path_factory):
    require(shutil.which("fmucontainer"), "fmucontainer (pip install fmu-manipulation-toolbox)")
    from towedwheel.fmu_build.container import build_container
    return build_container(tmp_path_factory.mktemp("container"), built.fmu(), built.fmu(CAR))


@pytest.fixture(scope="module")
def archive(built, tmp_path_factory):
    import towedwheel.fmu_build as builder
    return builder.build_ssp(tmp_path_factory.mktemp("ssp_checkers"), built.fmu(),
                             built.fmu(CAR))


def test_fmutool_check_is_clean_on_every_shipped_fmu(built, container, tmp_path):
    fmus = [built.fmu(m) for m in SHIPPED] + [container]
    # the check can fail: an output declared fixed
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(built.fmu(CAR)) as a, zipfile.ZipFile(bad, "w") as b:
        for info in a.infolist():
            data = a.read(info.filename)
            if info.filename == "modelDescription.xml":
                data = data.replace(b'causality="output"',
                                    b'causality="output" variability="fixed"', 1)
            b.writestr(info, data)
    # the checker's runs (one process each, about 1 s) side by side; each checked as before
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(max_workers=max(2, min(4, os.cpu_count() or 1))) as pool:
        *results, (rc_bad, out_bad) = pool.map(_check, fmus + [bad])
    for fmu, (rc, out) in zip(fmus, results):
        from fmpy.model_description import read_model_description
        v = read_model_description(str(fmu)).fmiVersion[0]
        report = [ln for ln in out.splitlines() if "compliant" in ln or "semantic" in ln]
        print(f"fmutool -check {fmu.name} (FMI {v}): {' / '.join(report)}")
        assert rc == 0, out
        assert f"This FMU seems to be compliant with FMI-{v}.0." in out, out
        assert f"No semantic error against the FMI-{v} standard." in out, out
        assert not [ln for ln in out.splitlines() if ln.startswith(("ERROR", "WARNING"))], out
    rc, out = rc_bad, out_bad
    assert rc != 0 and "causality='output' and variability='fixed'" in out, out


def test_pyssp_standard_reads_the_archive_and_its_parameter_sets(archive):
    pyssp = require_module("pyssp_standard", "pyssp-standard 0.9.1")
    from towedwheel.system import SSP_PARAMETER_SET, read_osp
    osp = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    with pyssp.SSP(str(archive), mode="r") as ssp:
        assert sorted(ssp.resources) == ["car.fmu", "trailer.fmu"]
        with ssp.system_structure as ssd:
            de = ssd.default_experiment
            assert (de.start_time, de.stop_time) == (0.0, 20.0)
            comps = {c.name: c for c in ssd.system.elements}
            assert set(comps) == {"car", "trailer"}
            assert len(ssd.system.connections) == len(osp.connections) == 6
            for name, c in comps.items():
                assert c.source == f"resources/{name}.fmu"
                (binding,) = c.parameter_bindings
                assert binding.ssv.name == SSP_PARAMETER_SET
                values = {p["name"]: p["type_value"].parameter["value"]
                          for p in binding.ssv.parameters}
                assert {k: float(v) for k, v in values.items()} == \
                    {k: float(v) for k, v in osp.initial[name].items()}, name


def test_container_fmu_in_fmpy_is_run_master(container, archive):
    import fmpy
    from towedwheel.master import run_master
    names = {"trailer_psi": "trailer.psi", "trailer_F_hitch_x": "trailer.F_hitch_x",
             "trailer_F_hitch_y": "trailer.F_hitch_y", "car_Y": "car.Y"}
    r = fmpy.simulate_fmu(str(container), stop_time=5.0, step_size=0.001,
                          output_interval=0.001, output=list(names))
    m = run_master(archive, 5.0, record={"trailer": ["psi", "F_hitch_x", "F_hitch_y"],
                                         "car": ["Y"]})
    assert np.array_equal(r["time"], m["time"])
    for a, b in names.items():
        d = float(np.max(np.abs(r[a] - m[b])))
        print(f"container in fmpy vs run_master, 5 s: max |delta {b}| = {d:.3g}")
        assert d == 0.0, b
    assert np.max(np.abs(m["trailer.psi"])) > 0.1                 # the lane change moved it
