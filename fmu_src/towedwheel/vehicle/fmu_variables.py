"""Variables of the towing-vehicle FMUs (one table): TowingVehicle.fmu (pythonfmu,
``fmu_src/TowingVehicle.py`` registers them in this order) and TowingVehicleNative.fmu
(C, ``native/tv_vars.h`` is generated from ``VEHICLE_VARIABLES``: value reference =
position).

Inputs: steering ``delta``, drive/brake demand ``a_cmd`` and the trailer's ``F_hitch_x``,
``F_hitch_y`` (ground frame); parameters: the fields of ``PlanarCarParams`` in their
order; outputs: ``towedwheel.vehicle.planar.OUTPUTS`` (the hitch velocity and
acceleration in the ground frame connect to TowedWheel's inputs of the same names).
"""

from __future__ import annotations

from ..fmu_interface import FmuVar
from ..fields import describe_fields
from .params import VEHICLE_INPUTS, PlanarCarParams
from .planar import OUTPUTS, UNITS

__all__ = ["INPUTS", "DESCRIPTIONS", "VEHICLE_VARIABLES", "VEHICLE_ID", "VEHICLE_NATIVE_ID"]

VEHICLE_ID = "TowingVehicle"                 # pythonfmu
VEHICLE_NATIVE_ID = "TowingVehicleNative"    # C

#: (name, unit, description), start 0 (their ranges: params.VEHICLE_INPUTS)
INPUTS = tuple((name, unit, desc) for name, unit, desc, _rng in VEHICLE_INPUTS)
_RANGES = {name: rng for name, _unit, _desc, rng in VEHICLE_INPUTS}

DESCRIPTIONS = {
    "X": "position of the centre of mass along X", "Y": "position of the centre of "
    "mass along Y", "psi_c": "heading of the vehicle (any angle)",
    "U": "forward speed of the centre of mass (vehicle frame)",
    "V": "lateral speed of the centre of mass (vehicle frame)", "r": "yaw rate",
    "X_hitch": "position of the hitch point along X",
    "Y_hitch": "position of the hitch point along Y",
    "v_hitch_x": "hitch velocity along the ground X axis",
    "v_hitch_y": "hitch velocity along the ground Y axis",
    "a_hitch_x": "hitch acceleration along X", "a_hitch_y": "hitch acceleration along Y",
    "v": "= v_hitch_x (alias, the linear TowingCar's name)",
    "w": "= v_hitch_y (alias, the linear TowingCar's name)",
    "wdot": "= a_hitch_y (alias, the linear TowingCar's name)",
    "delta_applied": "steering angle applied", "a_cmd_applied": "drive/brake demand applied",
    "F_yf": "lateral force of the front axle", "F_yr": "lateral force of the rear axle",
    "P_hitch": "power the vehicle delivers to the trailer through the hitch",
    "P_drive": "drive (> 0) or brake (< 0) power"}


def _variables() -> list[FmuVar]:
    out = [FmuVar(name, "Real", "input", "continuous", unit, desc, 0.0, _RANGES[name])
           for name, unit, desc in INPUTS]
    for d in describe_fields(PlanarCarParams):
        out.append(FmuVar.real_parameter(d))
    out += [FmuVar(name, "Real", "output", "continuous", UNITS[name], DESCRIPTIONS[name],
                   0.0) for name in OUTPUTS]
    return out


VEHICLE_VARIABLES: list[FmuVar] = _variables()
