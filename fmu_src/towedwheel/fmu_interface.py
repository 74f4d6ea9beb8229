"""The FMU's variables, generated from the parameter metadata (one table for all uses).

The slave (``fmu_src/TowedWheel.py``) registers these variables, ``build_fmu.py`` writes
their units, min/max and descriptions into modelDescription.xml, and the README's
variable table is generated from the built model description.

Names: the inputs are named as the solver's inputs (``v``, ``w``, ``wdot``), the
parameters as the fields of ``TowedWheelParams`` and ``SolverOptions`` (SI units), the
outputs as the columns of ``towedwheel simulate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import Range, SolverOptions, TowedWheelParams, describe_fields

__all__ = ["FmuVar", "VARIABLES", "by_name", "build_params", "build_options"]


@dataclass(frozen=True)
class FmuVar:
    name: str
    type: str            # "Real" | "Integer" | "Boolean" | "String"
    causality: str       # "input" | "parameter" | "output"
    variability: str     # "continuous" | "fixed" | "tunable" | "discrete"
    unit: str
    description: str
    start: object
    range: Range | None = None

    @property
    def min(self):
        """The smallest value initialisation accepts (FMI's min is inclusive: an open
        lower end, such as k > 0, is declared as the next double above it)."""
        r = self.range
        if r is None or math.isinf(r.lo):
            return None
        return math.nextafter(r.lo, math.inf) if r.lo_open else r.lo

    @property
    def max(self):
        """The largest value initialisation accepts (an open upper end likewise)."""
        r = self.range
        if r is None or math.isinf(r.hi):
            return None
        return math.nextafter(r.hi, -math.inf) if r.hi_open else r.hi


def _variables() -> list[FmuVar]:
    out: list[FmuVar] = []
    defaults = TowedWheelParams()
    fields = {d["name"]: d for d in describe_fields(TowedWheelParams)}
    v = fields["v"]
    out.append(FmuVar("v", "Real", "input", "continuous", "m/s",
                      "towing speed of the king pin (>= 0)", defaults.v, v["range"]))
    out.append(FmuVar("w", "Real", "input", "continuous", "m/s",
                      "lateral velocity of the king pin (hitch), ground frame, "
                      "positive to the left of the towing direction", 0.0,
                      Range(-1000.0, 1000.0)))
    out.append(FmuVar("wdot", "Real", "input", "continuous", "m/s^2",
                      "lateral acceleration of the king pin (hitch), ground frame", 0.0,
                      Range(-1e6, 1e6)))
    for name, d in fields.items():
        if name == "v":
            continue
        out.append(FmuVar(name, "Real", "parameter", "fixed", d["unit"], d["description"],
                          d["default"], d["range"]))
    out.append(FmuVar("psi0", "Real", "parameter", "fixed", "rad",
                      "initial caster angle psi(0)", 0.0, Range(-math.pi, math.pi)))
    # default -2 rad/s: with the other defaults (Table 1, point M, sliding) the FMU's
    # default experiment is the paper's Fig. 5 case
    out.append(FmuVar("psidot0", "Real", "parameter", "fixed", "rad/s",
                      "initial caster angular velocity psidot(0) (default: the paper's "
                      "Fig. 5 disturbance)", -2.0, Range(-1e3, 1e3)))
    for d in describe_fields(SolverOptions):
        name = d["name"]
        if name == "record_every":
            continue
        if name == "n":
            out.append(FmuVar("n", "Integer", "parameter", "fixed", "",
                              d["description"], int(d["default"]), d["range"]))
        elif name == "scheme":
            out.append(FmuVar("scheme", "String", "parameter", "fixed", "",
                              d["description"], d["default"]))
        elif name == "sliding":
            out.append(FmuVar("sliding", "Boolean", "parameter", "fixed", "",
                              d["description"], bool(d["default"])))
        else:
            out.append(FmuVar(name, "Real", "parameter", "fixed", d["unit"],
                              d["description"], float(d["default"]), d["range"]))
    from .nonlinear.model import OUTPUT_NAMES, UNITS
    desc = {
        "psi": "caster angle", "psidot": "caster angular velocity",
        "q_L": "lateral tyre deformation at the leading edge L (x = +a)",
        "q_R": "lateral tyre deformation at the trailing edge R (x = -a)",
        "F_y": "lateral tyre force on the wheel (caster y axis), tails included",
        "M_z": "aligning moment of the tyre force about the wheel centre",
        "F_hitch_x": "force of the king pin on the towed structure, towing direction",
        "F_hitch_y": "force of the king pin on the towed structure, lateral (ground)",
        "slide_frac": "fraction of the contact patch relaxed by sliding in the last step",
        "P_tow": "power delivered through the hitch",
        "P_visc": "viscous dissipation (b, b_t)",
        "P_slip": "friction (micro-slip) dissipation in the contact patch",
        "P_edge": "energy released at the patch edges (imposed tail shapes)",
        "P_string": "power taken up by the string strain during sliding relaxation",
        "E_stored": "stored energy: kinetic + elastic",
        "q_absmax": "largest |q| on the contact patch",
        "psiddot": "caster angular acceleration",
    }
    for name in OUTPUT_NAMES:
        out.append(FmuVar(name, "Real", "output", "continuous", UNITS[name],
                          desc.get(name, name), 0.0))
    # (the driver's E, identical to the output E_stored, is not exposed twice)
    for name, unit, d in (
            ("W_tow", "J", "work delivered through the hitch since the start"),
            ("W_visc", "J", "viscous dissipation since the start"),
            ("W_slip", "J", "micro-slip (friction) dissipation since the start"),
            ("W_edge", "J", "energy released at the patch edges since the start"),
            ("W_string", "J", "string strain energy taken up in sliding since the start"),
            ("E_dissipated", "J", "dissipated energy since the start: W_visc + W_slip")):
        out.append(FmuVar(name, "Real", "output", "continuous", unit, d, 0.0))
    from .cosim import PROFILE_NAMES, PROFILE_XI
    for name, xi in zip(PROFILE_NAMES, PROFILE_XI):
        out.append(FmuVar(name, "Real", "output", "continuous", "m",
                          f"lateral tyre deformation q at x = {xi:+.1f} a", 0.0))
    return out


VARIABLES: list[FmuVar] = _variables()


def by_name() -> dict[str, FmuVar]:
    return {v.name: v for v in VARIABLES}


_PHYS = [d["name"] for d in describe_fields(TowedWheelParams)]


def build_params(values: dict) -> TowedWheelParams:
    """TowedWheelParams from the FMU's variable values (validated by the params module)."""
    return TowedWheelParams(**{k: values[k] for k in _PHYS})


def build_options(values: dict) -> SolverOptions:
    names = [d["name"] for d in describe_fields(SolverOptions) if d["name"] != "record_every"]
    return SolverOptions(**{k: values[k] for k in names})
