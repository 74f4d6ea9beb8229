"""Words of the figures about the parameters (probe21b): a parameter's unit for an axis
label, and the name of a bundled set in the paper's words where the values are that set's
(a title once said "rig of Table 2" for every --params, an axis "[SI]")."""

from __future__ import annotations

import math
from typing import Mapping

from ..params import ParameterError, TowedWheelParams, load_params
from ..fields import field_map

__all__ = ["unit_of", "axis_label", "set_label"]


def unit_of(name: str) -> str:
    """The SI unit of the parameter ``name`` (a field of TowedWheelParams), "1" when it is
    dimensionless: for an axis label ("sigma [m]"; "[SI]" once stood there)."""
    return field_map(TowedWheelParams)[name].metadata.get("unit", "1") or "1"


def axis_label(name: str) -> str:
    """``name [unit]``, or the bare name of a dimensionless parameter (mu_s)."""
    u = unit_of(name)
    return name if u == "1" else f"{name} [{u}]"


#: the bundled sets that a figure names by what they are in the paper
_PAPER_SETS = {"table2_rig": "rig of Table 2", "table1_point_M": "point M of Table 1"}


def set_label(values: Mapping[str, float], ignore: tuple[str, ...] = ()) -> str | None:
    """"rig of Table 2" or "point M of Table 1" when ``values`` (parameter: value) are that
    set's, the parameters in ``ignore`` (those a figure varies or states) aside; None for
    any other set, whose values the figure must then give itself (a title once said "rig
    of Table 2" for every --params)."""
    from ..resources import params_dir
    for stem, label in _PAPER_SETS.items():
        try:
            ref = load_params(params_dir() / f"{stem}.toml")
        except (OSError, ParameterError):
            continue
        if all(math.isclose(float(v), float(getattr(ref, k)), rel_tol=1e-12, abs_tol=0.0)
               for k, v in values.items() if k not in ignore and hasattr(ref, k)):
            return label
    return None
