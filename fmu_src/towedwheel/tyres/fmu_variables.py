"""Variables of the TyreModels FMU (one table: the slave registers them, build_fmu.py
writes their units, min/max and descriptions into modelDescription.xml).

The caster-wheel tyre interface (``docs/tyre_models.md``, "Benchmarking your own tyre
FMU"): inputs u, v_y, r, psi, y_c, ydot_c (SI, the wheel's frame, see
``towedwheel.tyres.base``), outputs F_y, M_z (+ P_slip); parameters: the model
selection, the lag unit of the delay models, the tyre fields of ``TowedWheelParams``
(v = nominal rolling speed: the delay 2a/v) and ``TyreModelParams``.
"""

from __future__ import annotations

from ..fmu_interface import FmuVar
from ..params import TowedWheelParams
from ..fields import describe_fields, positive
from .base import KIN_FIELDS
from .fmu_adapter import INPUT_RANGES, INPUT_UNITS, TYRE_WHEEL_FIELDS
from .params import TYRE_MODEL_NAMES, TyreFmuOptions, TyreModelParams

__all__ = ["TYRE_VARIABLES", "INPUT_UNITS", "OUTPUT_UNITS", "tyre_by_name"]

_INPUT_DESC = {
    "u": "forward speed of the wheel centre along the wheel's x axis (> 0)",
    "v_y": "lateral velocity of the wheel centre along the wheel's y axis (left)",
    "r": "yaw rate of the wheel about the vertical z axis (counter-clockwise)",
    "psi": "heading: angle of the wheel's x axis from the ground X axis",
    "y_c": "lateral ground position Y of the wheel centre",
    "ydot_c": "rate dY/dt of the lateral ground position of the wheel centre",
}
OUTPUT_UNITS = {"F_y": "N", "M_z": "N m", "P_slip": "W"}
_OUTPUT_DESC = {
    "F_y": "lateral force of the ground, through the tyre, on the wheel, along y",
    "M_z": "moment of the tyre force about the vertical through the wheel centre",
    "P_slip": ("slip power -F_y (v_y + dy/dt), y the tyre's lateral deflection (TMeasy's "
               "state, not the input y_c), where the model defines it (TMeasy), else 0"),
}


def _variables() -> list[FmuVar]:
    out: list[FmuVar] = []
    wd = TowedWheelParams()
    fields = {d["name"]: d for d in describe_fields(TowedWheelParams)}
    for name in KIN_FIELDS:
        out.append(FmuVar(name, "Real", "input", "continuous", INPUT_UNITS[name],
                          _INPUT_DESC[name], wd.v if name == "u" else 0.0,
                          INPUT_RANGES[name]))
    opts = {d["name"]: d for d in describe_fields(TyreFmuOptions)}
    out.append(FmuVar("model", "String", "parameter", "fixed", "",
                      "reference tyre model: " + " | ".join(TYRE_MODEL_NAMES),
                      TyreFmuOptions().model))
    d = opts["n_delay"]
    out.append(FmuVar("n_delay", "Integer", "parameter", "fixed", "", d["description"],
                      int(d["default"]), d["range"]))
    for name in TYRE_WHEEL_FIELDS:
        d = fields[name]
        desc = d["description"]
        if name == "v":
            desc = ("nominal rolling speed of the wheel: the delay 2a/v of the delay models "
                    "(the harness sets the towing speed)")
        # v: every reference model refuses v = 0 (the delay 2a/v), so the declared range
        # is (0, v_max] (min 5e-324), not the towed wheel's [0, v_max] (before the
        # probe20c session modelDescription.xml declared min 0, refused at initialisation)
        rng = positive(d["range"].hi) if name == "v" else None
        out.append(FmuVar.real_parameter(d, description=desc, range=rng))
    for d in describe_fields(TyreModelParams):
        out.append(FmuVar.real_parameter(d))
    for name in ("F_y", "M_z", "P_slip"):
        out.append(FmuVar(name, "Real", "output", "continuous", OUTPUT_UNITS[name],
                          _OUTPUT_DESC[name], 0.0))
    return out


TYRE_VARIABLES: list[FmuVar] = _variables()


def tyre_by_name() -> dict[str, FmuVar]:
    return {v.name: v for v in TYRE_VARIABLES}
