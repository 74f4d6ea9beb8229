"""The native towing vehicle, TowingVehicleNative.fmu: the C car ``native/tvcore.c`` (the
planar car of ``towedwheel.vehicle.planar``) behind the same FMI 2.0 and 3.0 wrappers as
TowedWheelNative (``fmi2Functions.c``, ``fmi3Functions.c`` over ``tw_fmu.c``; the model
file ``tv_model.c``), with the variable table ``native/tv_vars.h`` generated from
``towedwheel.vehicle.fmu_variables.VEHICLE_VARIABLES`` (the pythonfmu TowingVehicle.fmu's
variables, in its order).  No Python inside: the SSP archive of the coupled system runs
in any FMI importer with it (``towedwheel.fmu_build.build_ssp``)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from .common import BuildError
from .native import (FMI3_SUBDIR, NATIVE, check_vars_header, zip_native,
                     native_model_description, native_model_description_fmi3, table_header,
                     write_vars_header)

__all__ = ["VEHICLE_NATIVE_ID", "VEHICLE_VARS_HEADER", "VEHICLE_SOURCES",
           "VEHICLE3_SOURCES", "VEHICLE_HEADERS", "vehicle_vars_header", "vehicle_guid",
           "write_vehicle_vars_header", "build_vehicle_native", "build_vehicle_native_fmi3"]

VEHICLE_NATIVE_ID = "TowingVehicleNative"
VEHICLE_VARS_HEADER = NATIVE / "tv_vars.h"
VEHICLE_SOURCES = ("fmi2Functions.c", "tw_fmu.c", "tv_model.c", "tvcore.c")     # FMI 2.0
VEHICLE3_SOURCES = ("fmi3Functions.c", "tw_fmu.c", "tv_model.c", "tvcore.c")    # FMI 3.0
VEHICLE_HEADERS = ("tvcore.h", "tv_vars.h", "tw_fmu.h", "twf_var.h")
_DESCRIPTION = ("Nonlinear planar single-track towing vehicle (Magic-Formula axles, any "
                "heading, drive and brake) with a hitch behind the rear axle (compiled C)")
_STOP = "30.0"   # the default experiment: TowingVehicle.fmu's


def vehicle_vars_header() -> str:
    """tv_vars.h: the vehicle's table (value references = positions in
    VEHICLE_VARIABLES; an output's index in the core's outputs = planar.OUTPUTS)."""
    from ..vehicle.fmu_variables import VEHICLE_VARIABLES
    from ..vehicle.planar import OUTPUTS
    return table_header(VEHICLE_VARIABLES, "TV", VEHICLE_NATIVE_ID, "tv_vars.h",
                        "towedwheel.vehicle.fmu_variables.VEHICLE_VARIABLES",
                        lambda n: OUTPUTS.index(n) if n in OUTPUTS else -1)


def vehicle_guid() -> str:
    m = re.search(r'#define TV_GUID "([^"]+)"', vehicle_vars_header())
    if m is None:
        raise BuildError("tv_vars.h has no TV_GUID: regenerate it (python3 build_fmu.py)")
    return m.group(1)


def write_vehicle_vars_header(path: Path = VEHICLE_VARS_HEADER) -> bool:
    """Write tv_vars.h; True if it changed."""
    return write_vars_header(path, vehicle_vars_header())


def _check_header() -> None:
    check_vars_header(VEHICLE_VARS_HEADER, vehicle_vars_header())


def _spec(fmi: int) -> dict[str, Any]:
    from ..vehicle.fmu_variables import VEHICLE_VARIABLES
    if fmi == 2:
        md = native_model_description(vehicle_guid(), VEHICLE_VARIABLES, VEHICLE_NATIVE_ID,
                                      _DESCRIPTION, VEHICLE_SOURCES, "TowingVehicle", _STOP)
    else:
        md = native_model_description_fmi3(vehicle_guid(), VEHICLE_VARIABLES,
                                           VEHICLE_NATIVE_ID, _DESCRIPTION, False, _STOP)
    return {"id": VEHICLE_NATIVE_ID, "headers": VEHICLE_HEADERS, "md": md,
            "sources": VEHICLE_SOURCES if fmi == 2 else VEHICLE3_SOURCES}


def build_vehicle_native(dest: Path, cc: str = "gcc") -> Path:
    """Build dest/TowingVehicleNative.fmu (FMI 2.0): binaries/linux64, binaries/win64
    (mingw-w64, where installed), sources/."""
    _check_header()
    return zip_native(Path(dest) / f"{VEHICLE_NATIVE_ID}.fmu", 2, cc, _spec(2))


def build_vehicle_native_fmi3(dest: Path, cc: str = "gcc") -> Path:
    """Build dest/fmi3/TowingVehicleNative.fmu (FMI 3.0): binaries/x86_64-linux,
    binaries/x86_64-windows (mingw-w64, where installed), sources/."""
    _check_header()
    return zip_native(Path(dest) / FMI3_SUBDIR / f"{VEHICLE_NATIVE_ID}.fmu", 3, cc,
                       _spec(3))
