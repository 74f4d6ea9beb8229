"""The coupled system as one FMU, for importers without SSP: ``TowedWheelSystem.fmu``, a
container FMU (FMI 2.0 co-simulation) of the native towing vehicle and the native towed
wheel, built by the FMU Manipulation Toolbox's ``fmucontainer`` (pip install
fmu-manipulation-toolbox; ``towedwheel build-fmu --container``).

The container is described from the one description of the system,
``scenarios/vehicle/OspSystemStructure.xml`` (the same as TowedWheelSystem.ssp): its
connections are the container's links, its initial values the embedded FMUs' start
values, its communication step the container's internal step; the toolbox's own SSP
import is not used because it leaves the parameter bindings out (the archive's
components would run at their defaults).  Exposed outputs: ``OUTPUTS`` as
``<component>_<variable>`` (``trailer_psi``, ...; the toolbox names the links'
variables ``<component>.<variable>``).  The container steps both FMUs from t to t + h
with the outputs at t (its parallel mode: the Jacobi scheme of ``master.run_master``)
and initialises the car before the trailer, which gets the car's initial hitch speed.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from .. import resources
from .common import BuildError

from ..system import SystemStructure

__all__ = ["CONTAINER_ID", "OUTPUTS", "container_description", "build_container"]

CONTAINER_ID = "TowedWheelSystem"
OUTPUTS = {"trailer": ("psi", "psidot", "F_hitch_x", "F_hitch_y", "P_tow", "W_slip"),
           "car": ("X", "Y", "psi_c", "U", "X_hitch", "Y_hitch")}


def container_description(system: SystemStructure) -> dict[str, Any]:
    """The toolbox's JSON description of the container of ``system`` (a
    SystemStructure), its FMUs named ``<component>.fmu``."""
    return {"name": f"{CONTAINER_ID}.fmu", "step_size": system.base_step,
            "auto_link": False, "auto_input": False, "auto_output": False,
            "auto_parameter": False, "auto_local": False,
            "fmu": [f"{c}.fmu" for c in system.simulators],
            "link": [[f"{a}.fmu", o, f"{b}.fmu", i] for a, o, b, i in system.connections],
            "output": [[f"{c}.fmu", v, f"{c}_{v}"] for c, vs in OUTPUTS.items() for v in vs],
            "start": [[f"{c}.fmu", k, v] for c, iv in system.initial.items()
                      for k, v in iv.items()]}


def build_container(dest: Path, trailer: Path, car: Path) -> Path:
    """Build ``dest/TowedWheelSystem.fmu`` from the two FMUs (``fmucontainer``)."""
    from ..system import read_osp
    exe = shutil.which("fmucontainer")
    if exe is None:
        raise BuildError("fmucontainer not found: pip install fmu-manipulation-toolbox "
                         "(the container FMU is built by the FMU Manipulation Toolbox)")
    system = read_osp(resources.scenario_dir() / "vehicle" / "OspSystemStructure.xml")
    system.simulators = {"car": Path(car), "trailer": Path(trailer)}
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="towedwheel_container_") as tmpdir:
        tmp = Path(tmpdir)
        for comp, fmu in system.simulators.items():
            shutil.copyfile(fmu, tmp / f"{comp}.fmu")
        desc = tmp / f"{CONTAINER_ID}.json"
        desc.write_text(json.dumps(container_description(system), indent=1))
        r = subprocess.run([exe, "-container", desc.name, "-fmu-directory", str(tmp)],
                           capture_output=True, text=True, cwd=tmp)
        out = tmp / f"{CONTAINER_ID}.fmu"
        if r.returncode != 0 or not out.is_file():
            raise BuildError(f"fmucontainer failed (exit {r.returncode}):\n"
                             f"{(r.stdout + r.stderr)[-3000:]}")
        shutil.move(out, dest / out.name)
    return dest / f"{CONTAINER_ID}.fmu"
