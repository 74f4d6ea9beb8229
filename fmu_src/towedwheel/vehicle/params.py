"""Parameters of the towing vehicles (``towedwheel.vehicle``): the linear single-track
car (``bicycle``, TowingCar.fmu) and the nonlinear planar vehicle (``planar``,
TowingVehicle.fmu).  SI units; validated on construction like the wheel's parameters."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..fields import (Range, check_integer, check_number, nonnegative, param, positive,
                      validate)

__all__ = ["CarParams", "PlanarCarParams", "VEHICLE_INPUTS", "check_vehicle_inputs"]

#: The vehicles' inputs, (name, unit, description, range), in the FMUs' order (the linear
#: car has no a_cmd).  The FMUs declare the ranges (min, max) and a doStep with an input
#: outside is fmi2Discard naming it.  delta, the road wheels' steering angle: the range of
#: the parameter delta0 (a car's lock is about 0.6 rad), so that a steering-wheel angle or
#: degrees sent by mistake are refused instead of wrapped by sin and cos into another
#: steering angle; a_cmd: the range of a_cmd0 (about 2 g); the hitch forces: any finite
#: value (a force beyond the model makes the step run away, refused on its own).
VEHICLE_INPUTS = (
    ("delta", "rad", "steering angle (manoeuvre 0), positive to the left", Range(-0.6, 0.6)),
    ("a_cmd", "m/s^2", "drive (> 0) or brake (< 0) demand (manoeuvre 0)", Range(-20.0, 20.0)),
    ("F_hitch_x", "N", "TowedWheel's F_hitch_x: force of the king pin on the towed "
                       "structure along X (the vehicle receives its negative)", Range()),
    ("F_hitch_y", "N", "TowedWheel's F_hitch_y: force of the king pin on the towed "
                       "structure along Y (the vehicle receives its negative)", Range()))


def check_vehicle_inputs(**values: float) -> None:
    """Each input (by name) finite and in its range of VEHICLE_INPUTS, else a
    ParameterError naming it, its description and unit and the range (the words of the
    native vehicle's table, tv_vars.h)."""
    rows = {name: (unit, desc, rng) for name, unit, desc, rng in VEHICLE_INPUTS}
    for name, val in values.items():
        unit, desc, rng = rows[name]
        check_number("input", name, f"{name} ({desc}, {unit})", val, rng)


@dataclass(frozen=True)
class _SingleTrack:
    """The fields both cars share (first, in this order: the FMUs' value references)."""

    m_car: float = param("kg", "mass of the car", positive(1e5), 1300.0)
    I_z: float = param("kg m^2", "yaw moment of inertia of the car", positive(1e6), 2000.0)
    a_f: float = param("m", "distance from the centre of mass to the front axle",
                       positive(10.0), 1.1)
    b_r: float = param("m", "distance from the centre of mass to the rear axle",
                       positive(10.0), 1.5)
    C_f: float = param("N/rad", "cornering stiffness of the front axle", positive(1e7), 80e3)
    C_r: float = param("N/rad", "cornering stiffness of the rear axle", positive(1e7), 90e3)

    def __post_init__(self) -> None:
        validate(self)
        check_integer(self, "manoeuvre")

    def replace(self, **changes: Any) -> Any:
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class CarParams(_SingleTrack):
    """Linear single-track (bicycle) towing car; defaults: a small passenger car.

    The hitch point sits on the car's centre line ``d_hitch`` behind the rear axle.
    Manoeuvres: 0 = steering angle from the input ``delta``; 1 = built-in ISO-style
    double lane change of the car's path (steering from the path curvature); 2 =
    constant steering angle ``delta0``.
    """

    d_hitch: float = param("m", "distance from the rear axle back to the hitch point",
                           nonnegative(10.0), 0.9)
    U: float = param("m/s", "forward speed of the car (held by its drive)", positive(100.0), 0.6)
    manoeuvre: float = param("1", "0: steering from input delta; 1: double lane change; "
                             "2: constant steering delta0", Range(0, 2), 1)
    delta0: float = param("rad", "steering angle of manoeuvre 2", Range(-0.6, 0.6), 0.0)
    lane_offset: float = param("m", "lateral offset of the double lane change", Range(-20.0, 20.0),
                               0.5)
    lane_change_length: float = param("m", "path length of each lane change", positive(1000.0),
                                      3.0)
    lane_hold_length: float = param("m", "path length driven in the offset lane",
                                    nonnegative(1000.0), 2.0)
    lane_start: float = param("m", "path length before the first lane change",
                              nonnegative(1000.0), 1.0)


@dataclass(frozen=True)
class PlanarCarParams(_SingleTrack):
    """Nonlinear planar single-track towing vehicle (``towedwheel.vehicle.planar``):
    Magic-Formula axles with relaxed slip angles, any heading, drive/brake demand,
    standstill; defaults: a small passenger car at the rig's walking speeds.

    Manoeuvres: 0 = steering ``delta`` and drive/brake ``a_cmd`` from the inputs; 1 = a
    turn by ``turn_angle`` with steering ``delta0`` after ``turn_start`` m, then braking at
    ``brake_decel`` to a stop from ``brake_start`` s on; 2 = constant ``delta0``, ``a_cmd0``;
    3 = the double lane change (``lane_*``) at the speed U0 held by the drive.
    """

    mu: float = param("1", "friction coefficient of the axles (peak lateral force mu F_z)",
                      positive(5.0), 0.9)
    mf_C: float = param("1", "Magic Formula shape factor C", Range(1.0, 2.0), 1.3)
    mf_E: float = param("1", "Magic Formula curvature factor E", Range(-10.0, 1.0), 0.0)
    sigma_alpha: float = param("m", "relaxation length of the axles' slip angles",
                               positive(10.0), 0.5)
    c_vlow: float = param("N s/m", "low-speed damping of each axle's lateral slip velocity "
                          "at standstill (faded out by |U| = v_low; 0: none)", nonnegative(1e6),
                          2.0e4)
    v_low: float = param("m/s", "forward speed above which the low-speed damping is off",
                         positive(10.0), 0.1)
    d_hitch: float = param("m", "distance from the rear axle back to the hitch point",
                           nonnegative(10.0), 0.9)
    U0: float = param("m/s", "initial forward speed (0: start from rest)", nonnegative(100.0), 0.6)
    X0: float = param("m", "initial X of the centre of mass", Range(-1e6, 1e6), 0.0)
    Y0: float = param("m", "initial Y of the centre of mass", Range(-1e6, 1e6), 0.0)
    psi_c0: float = param("rad", "initial heading (any angle)", Range(-100.0, 100.0), 0.0)
    manoeuvre: float = param("1", "0: steering and drive from the inputs; 1: turn, then braking "
                             "stop; 2: constant delta0 and a_cmd0; 3: double lane change at "
                             "the held speed U0", Range(0, 3), 0)
    delta0: float = param("rad", "steering angle of manoeuvres 1 and 2", Range(-0.6, 0.6), 0.2)
    a_cmd0: float = param("m/s^2", "drive (> 0) or brake (< 0) demand of manoeuvre 2",
                          Range(-20.0, 20.0), 0.0)
    turn_start: float = param("m", "manoeuvre 1: path length before the turn", nonnegative(1e4), 1.0)
    turn_angle: float = param("rad", "manoeuvre 1: heading change of the turn",
                              Range(-7.0, 7.0), math.pi / 2)
    brake_start: float = param("s", "manoeuvre 1: time at which braking to a stop starts",
                               nonnegative(1e5), 30.0)
    brake_decel: float = param("m/s^2", "manoeuvre 1: braking deceleration", nonnegative(20.0), 0.2)
    lane_offset: float = param("m", "manoeuvre 3: lateral offset of the double lane change",
                               Range(-20.0, 20.0), 0.3)
    lane_change_length: float = param("m", "manoeuvre 3: path length of each lane change",
                                      positive(1000.0), 3.0)
    lane_hold_length: float = param("m", "manoeuvre 3: path length driven in the offset lane",
                                    nonnegative(1000.0), 2.0)
    lane_start: float = param("m", "manoeuvre 3: path length before the first lane change",
                              nonnegative(1000.0), 1.0)
    k_speed: float = param("1/s", "manoeuvre 3: rate of the speed hold, U' = k_speed (U0 - U)", positive(100.0), 5.0)
    h_max: float = param("s", "largest integration sub-step (RK4)", Range(1e-6, 0.1), 1e-3)
