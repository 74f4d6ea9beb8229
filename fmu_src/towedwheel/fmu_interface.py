"""The FMU's variables, generated from the parameter metadata (one table for all uses).

The slave (``fmu_src/TowedWheel.py``) registers these variables, ``build_fmu.py`` writes
their units, min/max and descriptions into modelDescription.xml, and the README's
variable table is generated from the built model description.

Names: the inputs are the hitch's velocity and acceleration in the ground frame,
``v_hitch_x``, ``v_hitch_y``, ``a_hitch_x``, ``a_hitch_y`` (the solver's v, w, vdot,
wdot; before issue 13 they were ``v``, ``w`` and ``wdot``, with no a_hitch_x), the
parameters as the fields of ``TowedWheelParams`` and ``SolverOptions`` (SI units), the
outputs as the columns of ``towedwheel simulate``, plus ``psi_rel``.

INPUTS maps each FMU input to the solver's argument name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .nonlinear.options import INITIAL_RANGES, SIGMA_RANGE, SolverOptions
from .params import SPEED_MAX, TowedWheelParams
from .fields import Range, describe_fields

__all__ = ["FmuVar", "VARIABLES", "INPUTS", "by_name", "build_params", "build_options",
           "check_fmu_inputs", "solver_inputs"]

# FMU input -> argument of the solver and of CoSimDriver.do_step
INPUTS = {"v_hitch_x": "v", "v_hitch_y": "w", "a_hitch_x": "vdot", "a_hitch_y": "wdot"}

_PAIR = ("velocity and acceleration must be a consistent pair (a = dV/dt): the "
         "acceleration enters only through the caster's inertia moment "
         "m l_c (a_y cos psi - a_x sin psi), so a velocity sent without its acceleration "
         "drops that moment")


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
    def min(self) -> float | None:
        """The smallest value initialisation accepts (FMI's min is inclusive: an open
        lower end, such as k > 0, is declared as the next double above it)."""
        r = self.range
        if r is None or math.isinf(r.lo):
            return None
        return math.nextafter(r.lo, math.inf) if r.lo_open else r.lo

    @property
    def max(self) -> float | None:
        """The largest value initialisation accepts (an open upper end likewise)."""
        r = self.range
        if r is None or math.isinf(r.hi):
            return None
        return math.nextafter(r.hi, -math.inf) if r.hi_open else r.hi

    @classmethod
    def real_parameter(cls, d: dict[str, Any], description: str | None = None,
                       range: Range | None = None) -> FmuVar:
        """The fixed Real parameter of a declared field (``d``: its entry in
        ``fields.describe_fields``): its name, unit, description, default and range;
        ``description`` or ``range`` replace the field's."""
        return cls(d["name"], "Real", "parameter", "fixed", d["unit"],
                   d["description"] if description is None else description,
                   float(d["default"]), d["range"] if range is None else range)


def _variables() -> list[FmuVar]:
    out: list[FmuVar] = []
    defaults = TowedWheelParams()
    fields = {d["name"]: d for d in describe_fields(TowedWheelParams)}
    # ranges: those of nonlinear.options.check_inputs (the solver's validation)
    out.append(FmuVar("v_hitch_x", "Real", "input", "continuous", "m/s",
                      "velocity of the king pin (hitch) along ground X (any sign; the "
                      "paper's straight towing: v_hitch = (v, 0))", defaults.v,
                      Range(-SPEED_MAX, SPEED_MAX)))
    out.append(FmuVar("v_hitch_y", "Real", "input", "continuous", "m/s",
                      "velocity of the king pin (hitch) along ground Y", 0.0,
                      Range(-SPEED_MAX, SPEED_MAX)))
    out.append(FmuVar("a_hitch_x", "Real", "input", "continuous", "m/s^2",
                      "acceleration of the king pin along ground X, d v_hitch_x/dt; "
                      + _PAIR, 0.0, Range(-1e6, 1e6)))
    out.append(FmuVar("a_hitch_y", "Real", "input", "continuous", "m/s^2",
                      "acceleration of the king pin along ground Y, d v_hitch_y/dt; "
                      + _PAIR, 0.0, Range(-1e6, 1e6)))
    for name, d in fields.items():
        if name == "v":
            continue
        # the range the nonlinear solver accepts (sigma > 0; the others as declared)
        rng = SIGMA_RANGE if name == "sigma" else d["range"]
        out.append(FmuVar.real_parameter(d, range=rng))
    out.append(FmuVar("psi0", "Real", "parameter", "fixed", "rad",
                      "initial caster angle psi(0), ground frame (from ground X, "
                      "counter-clockwise)", 0.0, INITIAL_RANGES["psi0"][1]))
    # default -2 rad/s: with the other defaults (Table 1, point M, sliding) the FMU's
    # default experiment is the paper's Fig. 5 case
    out.append(FmuVar("psidot0", "Real", "parameter", "fixed", "rad/s",
                      "initial caster angular velocity psidot(0) (default: the paper's "
                      "Fig. 5 disturbance)", -2.0, INITIAL_RANGES["psidot0"][1]))
    out.append(FmuVar("differentiate_velocity", "Boolean", "parameter", "fixed", "",
                      "for masters that send no acceleration: true ignores a_hitch_x, "
                      "a_hitch_y and uses the difference quotient of the velocities held "
                      "over consecutive communication steps (lags by about one step; "
                      "0 at the first step); false (default): the accelerations as given",
                      False))
    for d in describe_fields(SolverOptions):
        name = d["name"]
        if name in ("record_every", "sliding_rule", "energy_tolerance", "accuracy",
                    "error_estimate", "v_min"):
            continue   # appended at the end (value references kept)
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
            out.append(FmuVar.real_parameter(d))
    from .nonlinear.model import OUTPUT_NAMES, UNITS
    desc = {
        "psi": "caster angle (yaw), ground frame: from ground X, counter-clockwise, "
               "continuous (not wrapped)",
        "psidot": "caster angular velocity",
        "q_L": "lateral tyre deformation at the leading edge L (x = +a)",
        "q_R": "lateral tyre deformation at the trailing edge R (x = -a)",
        "F_y": "lateral tyre force on the wheel (caster y axis), tails included",
        "M_z": "aligning moment of the tyre force about the wheel centre",
        "F_hitch_x": "force of the king pin on the towed structure, ground X",
        "F_hitch_y": "force of the king pin on the towed structure, ground Y",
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
    for name, unit, text in (
            ("W_tow", "J", "work delivered through the hitch since the start"),
            ("W_visc", "J", "viscous dissipation since the start"),
            ("W_slip", "J", "micro-slip (friction) dissipation since the start"),
            ("W_edge", "J", "energy released at the patch edges since the start"),
            ("W_string", "J", "string strain energy taken up in sliding since the start"),
            ("E_dissipated", "J", "dissipated energy since the start: W_visc + W_slip")):
        out.append(FmuVar(name, "Real", "output", "continuous", unit, text, 0.0))
    from .cosim import PROFILE_NAMES, PROFILE_XI
    for name, xi in zip(PROFILE_NAMES, PROFILE_XI):
        out.append(FmuVar(name, "Real", "output", "continuous", "m",
                          f"lateral tyre deformation q at x = {xi:+.1f} a", 0.0))
    out.append(FmuVar("psi_rel", "Real", "output", "continuous", "rad",
                      "caster angle relative to the direction of the hitch velocity, "
                      "psi - atan2(v_hitch_y, v_hitch_x) wrapped to (-pi, pi]; at "
                      "standstill (hitch speed below 1 cm/s) relative to the last "
                      "direction of motion (ground X before any motion)", 0.0))
    opts = {x["name"]: x for x in describe_fields(SolverOptions)}
    d = opts["sliding_rule"]
    out.append(FmuVar("sliding_rule", "String", "parameter", "fixed", "", d["description"],
                      d["default"]))
    d = opts["energy_tolerance"]
    out.append(FmuVar.real_parameter(d))
    out.append(FmuVar("energy_residual", "Real", "output", "continuous", "1",
                      "accuracy monitor: |E - E0 - (W_tow - W_visc - W_slip - W_edge - "
                      "W_string)| / (W_visc + W_slip), the energy balance's closure error "
                      "relative to the dissipated energy (0 while nothing is dissipated)",
                      0.0))
    # the mesh-and-step rule and the error estimate (issue 25; appended: value
    # references kept)
    for name in ("accuracy", "v_min"):
        d = opts[name]
        out.append(FmuVar.real_parameter(d))
    d = opts["error_estimate"]
    out.append(FmuVar("error_estimate", "Boolean", "parameter", "fixed", "",
                      d["description"], bool(d["default"])))
    for name, what in (("error_max", "the largest of error_psi, error_F_y, error_P_slip"),
                       ("error_psi", "of psi over the run (its largest |psi| and its rms)"),
                       ("error_F_y", "of the lateral tyre force over the run (largest and "
                                     "rms)"),
                       ("error_P_slip", "of the mean slip power over the run")):
        # the slip power's estimate is at least the unresolved share (twcore.c
        # slip_unresolved; docs/nonlinear_model.md, "Slip the mesh does not resolve")
        extra = (", and at least the share of the slip power from steps in which only "
                 "the patch's edge nodes slid (slip the mesh does not resolve)"
                 if name == "error_P_slip" else "")
        out.append(FmuVar(name, "Real", "output", "continuous", "1",
                          f"error estimate, relative, {what}: the companion on the mesh "
                          f"(n-1)/2+1 with twice the step against the run, first order, "
                          f"times 1 + V/(V + 9.55) for the patch transit's lower order"
                          f"{extra} (-1: no estimator)", 0.0))
    out.append(FmuVar("n_mesh", "Real", "output", "continuous", "1",
                      "mesh points in use (n, or the rule's choice when n = 0)", 0.0))
    out.append(FmuVar("dt_step", "Real", "output", "continuous", "s",
                      "internal time step in use (it follows the speed with dt = 0)", 0.0))
    return out


VARIABLES: list[FmuVar] = _variables()


def by_name() -> dict[str, FmuVar]:
    return {v.name: v for v in VARIABLES}


_PHYS = [d["name"] for d in describe_fields(TowedWheelParams)]


def build_params(values: dict[str, Any]) -> TowedWheelParams:
    """TowedWheelParams from the FMU's variable values (every input and parameter checked
    against its declared range first, ``check_ranges``); its speed v is the hitch speed
    |V| at initialisation (the inputs carry the motion), at most SPEED_MAX: each input
    is in its declared range [-SPEED_MAX, SPEED_MAX], so that both FMUs accept the same
    (the native core, like the solver, checks the inputs one by one)."""
    check_ranges(values)
    vals = dict(values)
    vals["v"] = min(math.hypot(float(values["v_hitch_x"]), float(values["v_hitch_y"])),
                    SPEED_MAX)
    return TowedWheelParams(**{k: vals[k] for k in _PHYS})


def check_ranges(values: dict[str, Any]) -> None:
    """ParameterError naming the variable and its declared range if the value of an FMU
    input or Real parameter is not a finite number in it (the declared min/max are
    exactly what initialisation accepts, as the native FMU's build)."""
    from .fields import check_number
    for var in VARIABLES:
        if var.range is None or var.causality == "output" or var.type != "Real":
            continue
        kind = "input" if var.causality == "input" else "parameter"
        # the whole description, as the library's (fields.py) and the native FMU's
        # messages (cut at 60 characters it read "(negative: pushed wh, m)" for l)
        what = f"{var.name} ({var.description}, {var.unit})" if var.unit else var.name
        check_number(kind, var.name, what, values[var.name], var.range)


def check_fmu_inputs(values: dict[str, Any]) -> None:
    """ParameterError naming the FMU input and its range if an input value is bad."""
    from .fields import check_number
    table = by_name()
    for name in INPUTS:
        var = table[name]
        assert var.range is not None      # every input declares its range
        check_number("input", name, f"{name} ({var.unit})", values[name], var.range)


def solver_inputs(values: dict[str, Any]) -> dict[str, Any]:
    """The solver's input arguments (v, w, vdot, wdot) from the FMU's input values."""
    return {arg: float(values[name]) for name, arg in INPUTS.items()}


def build_options(values: dict[str, Any]) -> SolverOptions:
    names = [d["name"] for d in describe_fields(SolverOptions) if d["name"] != "record_every"]
    values = dict(values)
    values["error_estimate"] = bool(values["error_estimate"])
    return SolverOptions(**{k: values[k] for k in names})
