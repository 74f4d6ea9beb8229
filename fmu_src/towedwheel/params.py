"""Parameters of the towed wheel and their dimensionless form.

Reference: "Micro-shimmy of towed structures in experimentally uncharted unstable
parameter domain", section 2.3, eqs. (8)-(10); Tables 1 and 2.

This module is the *one* place where parameters are validated.  Every other part of
the project (linear analysis, solvers, FMU, scenarios) receives instances of the frozen
dataclasses below and trusts them.  Each field carries its unit, a description and its
valid range in ``field(metadata=...)``; parameter files, CLI help and FMU variable
descriptions are generated from that metadata.

Units: SI throughout (k in N/m^2, not the kN/m^2 of the paper's tables).

Sign conventions (Figure 1 of the paper): x points forward along the caster from the
wheel centre (leading edge L at x = +a, trailing edge R at x = -a); the king pin A sits
at x = l ahead of the wheel centre; psi is the caster angle about the vertical axis
through A; q(x, t) is the lateral deformation of the tyre centre line in the frame
moving with the caster.  Negative l (the king pin behind the wheel: a pushed wheel) is
allowed in the linear analysis, as in the paper's Fig. 2.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "ParameterError",
    "TYRE_MODEL_NAMES",
    "TyreFmuOptions",
    "PlanarCarParams",
    "TyreHarnessParams",
    "Range",
    "TowedWheelParams",
    "DimensionlessParams",
    "to_dimensionless",
    "from_dimensionless",
    "natural_frequency",
    "load_params",
    "dump_params_toml",
    "apply_overrides",
    "describe_fields",
    "validate",
    "SolverOptions",
    "SCHEMES",
    "check_inputs",
    "check_solver_params",
    "TyreModelParams",
    "check_tyre_model_inputs",
]


class ParameterError(ValueError):
    """A parameter is missing, misspelled, non-finite or outside its valid range.

    The message always names the parameter and its valid range, on one line.
    """


@dataclass(frozen=True)
class Range:
    """A real interval; ``lo_open``/``hi_open`` make the ends exclusive."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, x: float) -> bool:
        if self.lo_open:
            ok_lo = x > self.lo
        else:
            ok_lo = x >= self.lo
        if self.hi_open:
            ok_hi = x < self.hi
        else:
            ok_hi = x <= self.hi
        return ok_lo and ok_hi

    def __str__(self) -> str:
        lb = "(" if (self.lo_open or math.isinf(self.lo)) else "["
        rb = ")" if (self.hi_open or math.isinf(self.hi)) else "]"
        return f"{lb}{_fmt(self.lo)}, {_fmt(self.hi)}{rb}"


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"


def positive(hi: float = math.inf) -> Range:
    return Range(0.0, hi, lo_open=True)


def nonnegative(hi: float = math.inf) -> Range:
    return Range(0.0, hi)


def _p(unit: str, description: str, rng: Range, default: float | None = None, *,
       symbol: str | None = None):
    """A parameter field with unit, description and valid range in its metadata."""
    md = {"unit": unit, "description": description, "range": rng, "symbol": symbol}
    if default is None:
        return field(metadata=md)
    return field(default=default, metadata=md)


def describe_fields(cls) -> list[dict[str, Any]]:
    """Name, unit, description, range and default of every field of a parameter class."""
    out = []
    for f in dataclasses.fields(cls):
        md = f.metadata
        default = None if f.default is dataclasses.MISSING else f.default
        out.append({
            "name": f.name,
            "unit": md.get("unit", ""),
            "description": md.get("description", ""),
            "range": md.get("range", Range()),
            "default": default,
        })
    return out


def _check_value(cls_name: str, f: dataclasses.Field, value: Any) -> float:
    md = f.metadata
    if "range" not in md:  # a non-numeric field: booleans may come as 0/1 or true/false
        if isinstance(f.default, bool):
            if isinstance(value, bool):
                return value
            if isinstance(value, (int, float)) and value in (0, 1):
                return bool(value)
            if isinstance(value, str) and value.lower() in ("true", "false"):
                return value.lower() == "true"
            raise ParameterError(f"'{f.name}' = {value!r} is not valid: {f.name} "
                                 f"({md.get('description', '')}) must be true or false")
        return value
    rng: Range = md.get("range", Range())
    unit = md.get("unit", "")
    what = f"{f.name} ({md.get('description', '')}, {unit})" if unit else f.name
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ParameterError(
                f"parameter '{f.name}' = {value!r} is not a number: {what} must be a real "
                f"number in {rng}") from None
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(
            f"parameter '{f.name}' = {value} is not finite: {what} must be in {rng}")
    if not rng.contains(value):
        raise ParameterError(
            f"parameter '{f.name}' = {value:g} is out of range: {what} must be in {rng}")
    return value


def validate(obj) -> None:
    """Check every field of a parameter dataclass against its metadata range.

    Called from ``__post_init__``; coerces ints to floats in place.
    """
    for f in dataclasses.fields(obj):
        if "range" not in f.metadata:
            continue
        v = _check_value(type(obj).__name__, f, getattr(obj, f.name))
        object.__setattr__(obj, f.name, v)


@dataclass(frozen=True)
class TowedWheelParams:
    """Dimensional parameters of the towed wheel (Figure 1, Tables 1 and 2), SI units."""

    v: float = _p("m/s", "towing speed of the king pin", Range(0.0, 1000.0), 0.2978)
    l: float = _p("m", "caster length, king pin to wheel centre (negative: pushed wheel)",
                  Range(-100.0, 100.0), 0.1975)
    sigma: float = _p("m", "relaxation length of the tyre", nonnegative(100.0), 0.079)
    a: float = _p("m", "half length of the contact patch", positive(10.0), 0.0395)
    J_A: float = _p("kg m^2", "mass moment of inertia about the king pin axis",
                    positive(1e6), 3.9742)
    k: float = _p("N/m^2", "lateral tyre stiffness per unit length", positive(1e10), 62.6e3)
    b: float = _p("N s/m^2", "lateral tyre damping per unit length", nonnegative(1e10), 99.63)
    b_t: float = _p("N m s/rad", "torsional viscous damping at the king pin bearing",
                    nonnegative(1e8), 0.0)
    F_z: float = _p("N", "normal load on the tyre", positive(1e7), 200.0)
    mu_s: float = _p("1", "static coefficient of friction", positive(100.0), 1.0)
    mu_d: float = _p("1", "dynamic (sliding) coefficient of friction", positive(100.0), 0.7)
    m: float = _p("kg", "mass of the towed structure (caster and wheel); used only for "
                  "hitch motion", nonnegative(1e6), 10.0)
    l_c: float = _p("m", "distance of the centre of mass from the king pin, along the "
                    "caster; used only for hitch motion", Range(-100.0, 100.0), 0.1)

    def __post_init__(self) -> None:
        validate(self)
        if self.mu_d > self.mu_s:
            raise ParameterError(
                f"parameter 'mu_d' = {self.mu_d:g} is out of range: mu_d (dynamic "
                f"coefficient of friction, 1) must be in (0, mu_s] = (0, {self.mu_s:g}]")
        if self.m * self.l_c ** 2 > self.J_A * (1.0 + 1e-12):
            raise ParameterError(
                f"parameter 'm' = {self.m:g} is out of range: m (mass of the towed "
                f"structure, kg) must be in [0, J_A/l_c^2] = [0, "
                f"{self.J_A / self.l_c ** 2 if self.l_c else math.inf:g}] "
                f"(parallel-axis theorem, J_A >= m l_c^2)")

    # -- derived quantities ---------------------------------------------------------
    @property
    def omega_n(self) -> float:
        """Angular natural frequency at zero speed, eq. (8), rad/s."""
        return natural_frequency(self)

    @property
    def f_n(self) -> float:
        """Natural frequency at zero speed, Hz."""
        return self.omega_n / (2.0 * math.pi)

    def replace(self, **changes: float) -> "TowedWheelParams":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class DimensionlessParams:
    """Dimensionless parameters of eq. (10) and the damping ratio of eq. (9)."""

    V: float = _p("1", "dimensionless towing speed v/(2 a omega_n)", positive(1e6), 0.3)
    L: float = _p("1", "dimensionless caster length l/a", Range(-1e6, 1e6), 5.0)
    Sigma: float = _p("1", "dimensionless relaxation length sigma/a", nonnegative(1e6), 2.0)
    zeta: float = _p("1", "damping ratio, eq. (9)", nonnegative(1e3), 0.01)
    B: float = _p("1", "dimensionless torsional damping b_t/(2 a^3 b)", nonnegative(1e12), 0.0)

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes: float) -> "DimensionlessParams":
        return dataclasses.replace(self, **changes)

    @property
    def N(self) -> float:
        """L^2 + 1/3 + Sigma (L^2 + 1 + Sigma): S/a^3 of eq. (8), denominator in (12), (14)."""
        L, S = self.L, self.Sigma
        return L * L + 1.0 / 3.0 + S * (L * L + 1.0 + S)


def _stiffness_integral(p: TowedWheelParams) -> float:
    """S = a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma), the bracket in eqs. (8), (9).

    It is (1/k) times the restoring moment stiffness of the tyre about the king pin per
    unit angle per unit of 2k: the patch term plus both exponential tails of eq. (5).
    """
    a, l, s = p.a, p.l, p.sigma
    return a * (l * l + a * a / 3.0) + s * (l * l + a * a + a * s)


def natural_frequency(p: TowedWheelParams) -> float:
    """omega_n = sqrt((2k/J_A) (a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma))), eq. (8)."""
    return math.sqrt(2.0 * p.k / p.J_A * _stiffness_integral(p))


def to_dimensionless(p: TowedWheelParams) -> DimensionlessParams:
    """V, L, Sigma, zeta, B from dimensional parameters, eqs. (8)-(10).

    Needs v > 0 (V is proportional to v) and b > 0 when b_t > 0 (B = b_t/(2 a^3 b)).
    """
    if not p.v > 0.0:
        raise ParameterError(
            f"parameter 'v' = {p.v:g} is out of range: v (towing speed, m/s) must be in "
            f"(0, 1000] for the dimensionless parameters V = v/(2 a omega_n) of eq. (10)")
    if p.b == 0.0 and p.b_t > 0.0:
        raise ParameterError(
            f"parameter 'b' = 0 is out of range: b (lateral tyre damping per unit length, "
            f"N s/m^2) must be in (0, 1e10] when b_t > 0, since B = b_t/(2 a^3 b), eq. (10)")
    wn = natural_frequency(p)
    S = _stiffness_integral(p)
    zeta = (2.0 * p.b / p.J_A * S + p.b_t / p.J_A) / (2.0 * wn)  # eq. (9)
    B = p.b_t / (2.0 * p.a ** 3 * p.b) if p.b > 0 else 0.0
    return DimensionlessParams(V=p.v / (wn * 2.0 * p.a), L=p.l / p.a, Sigma=p.sigma / p.a,
                               zeta=zeta, B=B)


def from_dimensionless(d: DimensionlessParams, base: TowedWheelParams) -> TowedWheelParams:
    """Dimensional parameters that realise ``d``, keeping a, J_A, k, F_z, mu of ``base``.

    Inverts eqs. (8)-(10): l = L a, sigma = Sigma a, v = 2 a omega_n V, and b, b_t from
    zeta and B (zeta = b (2 S + 2 a^3 B) / (2 omega_n J_A) with S of eq. (8)).
    """
    a = base.a
    tmp = dataclasses.replace(base, l=d.L * a, sigma=d.Sigma * a, v=base.v)
    wn = natural_frequency(tmp)
    S = _stiffness_integral(tmp)
    b = 2.0 * wn * base.J_A * d.zeta / (2.0 * S + 2.0 * a ** 3 * d.B)
    b_t = 2.0 * a ** 3 * b * d.B
    return dataclasses.replace(tmp, v=2.0 * a * wn * d.V, b=b, b_t=b_t)


# -- files and overrides ---------------------------------------------------------------

_FILE_CLASSES = {"TowedWheelParams": TowedWheelParams}


def _field_map(cls) -> dict[str, dataclasses.Field]:
    cls = getattr(cls, "cls", cls)  # _Partial wraps a dataclass
    return {f.name: f for f in dataclasses.fields(cls)}


def _close_names(name: str, names) -> str:
    import difflib
    close = difflib.get_close_matches(name, list(names), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def params_from_mapping(values: Mapping[str, Any], cls=TowedWheelParams, *,
                        source: str = "parameters", require_units: bool = True,
                        base=None):
    """Build ``cls`` from {name: {value=..., unit=...}} (files) or {name: value}.

    Unknown keys, wrong units and out-of-range values raise ParameterError naming them.
    ``require_units``: a dimensional value (SI unit other than "1") must come as a table
    with its unit (files); the command line gives bare SI numbers (False).  Missing keys
    take the values of ``base`` (an instance of ``cls``) if given, else the field
    defaults (scenario settings; parameter files use ``load_params``, which requires
    every parameter or a base file).
    """
    fields = _field_map(cls)
    kwargs: dict[str, Any] = {}
    for key, raw in values.items():
        if key not in fields:
            raise ParameterError(
                f"unknown parameter '{key}' in {source}{_close_names(key, fields)}; valid "
                f"names: {', '.join(fields)}")
        f = fields[key]
        unit = f.metadata.get("unit", "")
        if (require_units and unit not in ("", "1")
                and not (isinstance(raw, Mapping) and "unit" in raw)):
            shown = raw.get("value", "...") if isinstance(raw, Mapping) else raw
            raise ParameterError(
                f"parameter '{key}' in {source} has no unit: {key} is in {unit} (SI); "
                f"write {key} = {{ value = {shown}, unit = \"{unit}\" }}")
        if isinstance(raw, Mapping):
            extra = set(raw) - {"value", "unit", "description"}
            if extra or "value" not in raw:
                raise ParameterError(
                    f"parameter '{key}' in {source} must be a number or a table "
                    f"{{ value = ..., unit = \"{unit}\" }}; got keys {sorted(raw)}")
            if "unit" in raw and str(raw["unit"]).replace(" ", "") != unit.replace(" ", ""):
                raise ParameterError(
                    f"parameter '{key}' in {source} has unit '{raw['unit']}'; {key} must be "
                    f"given in '{unit}' (SI), valid range {f.metadata['range']}")
            raw = raw["value"]
        kwargs[key] = raw
    # validate each named value before construction so errors name the file's key
    for key, raw in kwargs.items():
        kwargs[key] = _check_value(cls.__name__, fields[key], raw)
    if base is not None:
        return apply_overrides(base, kwargs)
    return cls(**kwargs)


def load_params(path: str | Path, cls=TowedWheelParams, _seen: tuple = ()):
    """Read a parameter file (TOML, SI units, ``[parameters]`` table).

    Format::

        base = "table1_point_M.toml"        # optional: the values not given here
        [parameters]
        v = { value = 0.2978, unit = "m/s" }
        l = { value = 0.1975, unit = "m" }

    Without ``base`` the file must give every parameter; a missing one is an error that
    names it.  ``base`` is a path relative to the file; bases may chain (no cycles).
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"parameter file '{path}' does not exist") from None
    except IsADirectoryError:
        raise ParameterError(f"parameter file '{path}' is a folder, not a file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"parameter file '{path}' is not valid TOML: {exc}") from None
    unknown = set(data) - {"parameters", "meta", "base"}
    if unknown:
        raise ParameterError(
            f"unknown table(s) or key(s) {sorted(unknown)} in parameter file '{path}'; "
            f"expected [parameters], optionally base = \"FILE.toml\" and [meta]")
    if "parameters" not in data:
        raise ParameterError(f"parameter file '{path}' has no [parameters] table")
    base = None
    if "base" in data:
        if not isinstance(data["base"], str):
            raise ParameterError(f"base in '{path}' must be a file name (a string), got "
                                 f"{data['base']!r}")
        bpath = Path(data["base"])
        bpath = bpath if bpath.is_absolute() else path.parent / bpath
        key = str(bpath.resolve())
        if key in _seen or key == str(path.resolve()):
            raise ParameterError(f"base files of '{path}' form a cycle through '{bpath}'")
        base = load_params(bpath, cls, _seen + (str(path.resolve()),))
    else:
        # unknown names, units and ranges first (their messages are the more specific)
        params_from_mapping(data["parameters"], cls, source=f"'{path}'")
        fields = _field_map(cls)
        missing = [n for n in fields if n not in data["parameters"]]
        if missing:
            what = ", ".join(f"{n} ({fields[n].metadata.get('unit', '')})" for n in missing)
            raise ParameterError(
                f"parameter file '{path}' does not give {what}: give every parameter, or "
                f"name the file the others come from, e.g. base = \"table1_point_M.toml\" "
                f"(path relative to the file)")
    return params_from_mapping(data["parameters"], cls, source=f"'{path}'", base=base)


def parse_override(text: str) -> tuple[str, float]:
    """Parse ``NAME=VALUE`` (SI units) as given to ``--set``."""
    if "=" not in text:
        raise ParameterError(f"--set expects NAME=VALUE, got '{text}'")
    name, _, val = text.partition("=")
    name = name.strip()
    if val.strip().lower() in ("true", "false"):
        return name, val.strip().lower() == "true"
    try:
        value = float(val)
    except ValueError:
        raise ParameterError(f"--set {name}: '{val}' is not a number") from None
    return name, value


def apply_overrides(p, overrides: Mapping[str, Any] | list[str]):
    """A copy of ``p`` with ``{name: value}`` or ``["name=value", ...]`` applied and validated."""
    if not isinstance(overrides, Mapping):
        overrides = dict(parse_override(t) for t in overrides)
    fields = _field_map(type(p))
    for key in overrides:
        if key not in fields:
            raise ParameterError(
                f"unknown parameter '{key}'{_close_names(key, fields)}; valid names: "
                f"{', '.join(fields)}")
    merged = {f: getattr(p, f) for f in fields}
    merged.update({k: _check_value(type(p).__name__, fields[k], v)
                   for k, v in overrides.items()})
    return type(p)(**merged)


def dump_params_toml(p, title: str = "") -> str:
    """A parameter file for ``p``, with units and descriptions from the field metadata."""
    lines = []
    if title:
        lines.append(f"# {title}")
    lines.append("[parameters]")
    for d in describe_fields(type(p)):
        val = getattr(p, d["name"])
        lines.append(f'{d["name"]} = {{ value = {val!r}, unit = "{d["unit"]}" }}'
                     f'  # {d["description"]}; range {d["range"]}')
    return "\n".join(lines) + "\n"


# -- nonlinear solver options and time-dependent inputs ---------------------------------

SCHEMES = ("fast", "reference")
SLIDING_RULES = ("paper", "kinetic")
# the default mesh: amplitude, frequency and mean slip power within 1.4 % of n = 1600 at
# point M and at the rig (docs/testing.md; issue 12)
DEFAULT_N = 150


@dataclass(frozen=True)
class SolverOptions:
    """Options of the nonlinear solver (``towedwheel.nonlinear``), validated here.

    ``dt = 0`` means the scheme's default step: ``reference`` uses the paper's
    ``dt = 2a/(20 v (n-1))`` (section 4), ``fast`` uses ``dt = cfl * 2a/(v (n-1))``;
    both are capped by ``dt_max`` (so that v -> 0, standstill, needs no division by v).
    The default step follows the speed: a step taken at a speed other than the one the
    current dt was chosen for re-chooses dt and restarts the time grid there; a step set
    by ``dt`` stays fixed.
    """

    n: float = _p("1", "number of mesh points on the contact patch [-a, a]",
                  Range(10.0, 20000.0), DEFAULT_N)
    scheme: str = field(default="fast", metadata={
        "description": "time-stepping scheme: 'fast' (default) or 'reference' (paper)"})
    sliding: bool = field(default=True, metadata={
        "description": "partial sliding in the contact patch, eqs. (18)-(22)"})
    sliding_rule: str = field(default="kinetic", metadata={
        "description": "when a node slides: 'kinetic' (default: a node that slid in the "
                       "step before keeps sliding while its required force p_req exceeds "
                       "p_d in the same direction, the others slide when it exceeds p_cr), "
                       "'paper' (every node starts a step sticking and slides when p_req "
                       "exceeds p_cr, the paper's section 4; it converges to another limit "
                       "as dt -> 0: docs/nonlinear_model.md)"})
    dt: float = _p("s", "time step override (0: the scheme's default)", nonnegative(1.0), 0.0)
    dt_max: float = _p("s", "largest time step (used when v is small or zero)",
                       positive(1.0), 5e-3)
    cfl: float = _p("1", "Courant number of the fast scheme w.r.t. the towing speed",
                    positive(4.0), 1.0)
    relax_tol: float = _p("1", "reference scheme: relative force residual that ends the "
                          "explicit sliding relaxation", Range(1e-12, 1e-1), 1e-6)
    relax_substeps: float = _p("1", "reference scheme: ratio of the main step to the "
                               "explicit relaxation step (the paper's 1000)",
                               Range(1.0, 1e9), 1000)
    record_every: float = _p("1", "keep every k-th step in the time series", Range(1, 1e9), 1)

    def __post_init__(self) -> None:
        validate(self)
        if self.scheme not in SCHEMES:
            raise ParameterError(
                f"option 'scheme' = {self.scheme!r} is not valid: scheme must be one of "
                f"{', '.join(repr(s) for s in SCHEMES)}")
        if self.sliding_rule not in SLIDING_RULES:
            raise ParameterError(
                f"option 'sliding_rule' = {self.sliding_rule!r} is not valid: sliding_rule "
                f"must be one of {', '.join(repr(s) for s in SLIDING_RULES)}")
        if not isinstance(self.sliding, bool):
            raise ParameterError(
                f"option 'sliding' = {self.sliding!r} is not valid: sliding must be True "
                f"or False")
        for name in ("n", "record_every"):
            val = getattr(self, name)
            if val != int(val):
                raise ParameterError(
                    f"option '{name}' = {val:g} is not valid: {name} must be an integer in "
                    f"{_field_map(SolverOptions)[name].metadata['range']}")
            object.__setattr__(self, name, int(val))

    @property
    def sliding_mode(self) -> int:
        """0 no sliding, 1 the paper's rule, 2 the kinetic rule (twcore.h TW_SLIDING_*)."""
        if not self.sliding:
            return 0
        return 2 if self.sliding_rule == "kinetic" else 1

    def replace(self, **changes: Any) -> "SolverOptions":
        return dataclasses.replace(self, **changes)


def check_solver_params(p: TowedWheelParams) -> None:
    """Extra conditions of the nonlinear solver on otherwise valid parameters."""
    if not p.sigma > 0.0:
        raise ParameterError(
            f"parameter 'sigma' = {p.sigma:g} is out of range: sigma (relaxation length of "
            f"the tyre, m) must be in (0, 100] for the nonlinear solver (the tails (5) and "
            f"the no-kink conditions need sigma > 0)")


_INPUT_RANGES = {
    # the hitch (king pin) velocity and acceleration, ground frame (any heading, any sign)
    "v": ("hitch velocity along ground X (FMU input v_hitch_x), m/s", Range(-1000.0, 1000.0)),
    "w": ("hitch velocity along ground Y (FMU input v_hitch_y), m/s", Range(-1000.0, 1000.0)),
    "wdot": ("hitch acceleration along ground Y (FMU input a_hitch_y), m/s^2", Range(-1e6, 1e6)),
    "vdot": ("hitch acceleration along ground X (FMU input a_hitch_x), m/s^2", Range(-1e6, 1e6)),
}


def check_inputs(v: float, w: float = 0.0, wdot: float = 0.0, vdot: float = 0.0) -> None:
    """Validate the time-dependent inputs of the nonlinear solver at one instant.

    (v, w) is the hitch velocity and (vdot, wdot) its acceleration in the ground frame
    (the FMU's v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y).  Raises ParameterError naming
    the input and its valid range (never lets a NaN into the solver).
    """
    for name, val in (("v", v), ("w", w), ("wdot", wdot), ("vdot", vdot)):
        desc, rng = _INPUT_RANGES[name]
        try:
            x = float(val)
        except (TypeError, ValueError):
            raise ParameterError(
                f"input '{name}' = {val!r} is not a number: {name} ({desc}) must be in "
                f"{rng}") from None
        if not math.isfinite(x):
            raise ParameterError(
                f"input '{name}' = {x} is not finite: {name} ({desc}) must be in {rng}")
        if not rng.contains(x):
            raise ParameterError(
                f"input '{name}' = {x:g} is out of range: {name} ({desc}) must be in {rng}")


# -- scenario files -----------------------------------------------------------------------
#
# A scenario file (TOML) names its kind, a parameter file and its settings:
#
#     [scenario]
#     kind = "micro_shimmy"
#     title = "..."
#     params = "params/table1_point_M.toml"     # relative to the scenario file
#     [settings]
#     t_end = { value = 20.0, unit = "s" }
#     [overrides]                                # optional, SI, TowedWheelParams fields
#     l = { value = 0.3, unit = "m" }
#
# Settings are frozen dataclasses with unit/range metadata like the physical parameters.


@dataclass(frozen=True)
class MicroShimmySettings:
    """micro_shimmy_M: Fig. 5, with and without sliding."""

    t_end: float = _p("s", "simulated time", Range(1.0, 1e5), 60.0)
    h: float = _p("s", "communication step of the FMU run", Range(1e-5, 1.0), 1e-3)
    psi0: float = _p("rad", "initial caster angle", Range(-1.0, 1.0), 0.0)
    psidot0: float = _p("rad/s", "initial caster angular velocity", Range(-100.0, 100.0), -2.0)
    t_star: float = _p("s", "time of the deformation snapshot q*(x) (<= t_end)",
                       Range(0.0, 1e5), 59.0)
    window: float = _p("s", "final window for amplitudes, spectra and mean powers",
                       Range(0.1, 1e5), 12.0)

    def __post_init__(self) -> None:
        validate(self)
        _window_check(self)
        if self.t_star > self.t_end:
            raise ParameterError(
                f"setting 't_star' = {self.t_star:g} is out of range: t_star (time of the "
                f"deformation snapshot, s) must be in [0, t_end] = [0, {self.t_end:g}]")


def _window_check(s) -> None:
    if s.window > s.t_end:
        raise ParameterError(
            f"setting 'window' = {s.window:g} is out of range: window (final window, s) "
            f"must be in (0, t_end] = (0, {s.t_end:g}]")


@dataclass(frozen=True)
class RigSweepSettings:
    """rig_speed_sweep: Fig. 8b-e at the rig's caster length."""

    l: float = _p("m", "caster length of the sweep", Range(0.01, 10.0), 0.3)
    v_min: float = _p("m/s", "lowest towing speed", Range(0.001, 100.0), 0.1)
    v_max: float = _p("m/s", "highest towing speed", Range(0.001, 100.0), 1.0)
    n_speeds: float = _p("1", "number of speeds", Range(2, 1000), 40)
    t_end: float = _p("s", "simulated time at each speed", Range(1.0, 1e5), 120.0)
    h: float = _p("s", "communication step", Range(1e-4, 1.0), 1e-2)
    window: float = _p("s", "final window for amplitude and mean slip power",
                       Range(0.1, 1e5), 20.0)
    psidot_small: float = _p("rad/s", "tiny initial disturbance psidot(0)",
                             Range(-100.0, 100.0), -1e-4)
    psidot_large: float = _p("rad/s", "large initial disturbance psidot(0)",
                             Range(-100.0, 100.0), -0.5)
    amp_threshold: float = _p("rad", "amplitude above which a run counts as oscillating",
                              Range(0.0, 1.0), 1e-4)
    kick_w: float = _p("m/s", "up-sweep: lateral hitch velocity held over the first "
                       "communication step of every speed (a tiny kick; 0: none)",
                       Range(0.0, 1.0), 1e-3)

    def __post_init__(self) -> None:
        validate(self)
        _window_check(self)
        _integer(self, "n_speeds")
        if not self.v_max > self.v_min:
            raise ParameterError(
                f"setting 'v_max' = {self.v_max:g} is out of range: v_max (highest towing "
                f"speed, m/s) must be in (v_min, 100] = ({self.v_min:g}, 100]")


@dataclass(frozen=True)
class RigBifurcationSettings:
    """rig_bifurcation: Fig. 8c by continuation of periodic orbits, with true sweeps."""

    l: float = _p("m", "caster length", Range(0.01, 10.0), 0.3)
    v_from: float = _p("m/s", "start of the continuation (a stable small orbit near the "
                       "supercritical Hopf point)", Range(0.001, 100.0), 0.70)
    v_to: float = _p("m/s", "end of the continuation range (below the fold)",
                     Range(0.001, 100.0), 0.30)
    n: float = _p("1", "mesh points of the continuation and the sweeps", Range(10, 2000),
                  DEFAULT_N)
    max_points: float = _p("1", "largest number of continuation points", Range(3, 10000), 80)
    sweep_v_min: float = _p("m/s", "lowest speed of the sweeps", Range(0.001, 100.0), 0.30)
    sweep_v_max: float = _p("m/s", "highest speed of the sweeps", Range(0.001, 100.0), 0.80)
    sweep_n_speeds: float = _p("1", "speeds of each sweep (0: no sweeps)", Range(0, 1000), 26)
    t_per_speed: float = _p("s", "simulated time at each speed of a sweep", Range(1.0, 1e5),
                            120.0)
    h: float = _p("s", "communication step of the sweeps", Range(1e-4, 1.0), 1e-2)
    window: float = _p("s", "final window of each speed (amplitude, slip power)",
                       Range(0.1, 1e5), 20.0)
    kick_w: float = _p("m/s", "up-sweep: lateral hitch velocity over the first "
                       "communication step of every speed", Range(0.0, 1.0), 1e-3)
    amp_threshold: float = _p("rad", "amplitude above which a sweep speed counts as "
                              "oscillating", Range(0.0, 1.0), 1e-3)

    def __post_init__(self) -> None:
        validate(self)
        _integer(self, "n")
        _integer(self, "max_points")
        _integer(self, "sweep_n_speeds")
        if self.window > self.t_per_speed:
            raise ParameterError(f"setting 'window' = {self.window:g} is out of range: "
                                 f"window must be in (0, t_per_speed] = (0, "
                                 f"{self.t_per_speed:g}]")
        if not self.sweep_v_max > self.sweep_v_min:
            raise ParameterError(
                f"setting 'sweep_v_max' = {self.sweep_v_max:g} is out of range: it must be "
                f"in (sweep_v_min, 100] = ({self.sweep_v_min:g}, 100]")
        if self.v_from == self.v_to:
            raise ParameterError(f"setting 'v_to' = {self.v_to:g} must differ from v_from")


@dataclass(frozen=True)
class ChartsSettings:
    """stability_charts: Figs. 2, 3, 4 and 8a."""

    grid_V: float = _p("1", "root-count grid points along V (domain labels, shading)",
                       Range(4, 1000), 72)
    grid_L: float = _p("1", "root-count grid points along L", Range(4, 1000), 60)
    n_omega: float = _p("1", "frequencies of the Hopf scan", Range(50, 100000), 1600)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("grid_V", "grid_L", "n_omega"):
            _integer(self, name)


@dataclass(frozen=True)
class HitchSettings:
    """hitch_excitation: lane change and sine sweep of the hitch."""

    v_inside: float = _p("m/s", "towing speed inside the unstable island", Range(0.001, 100.0),
                         0.6)
    v_outside: float = _p("m/s", "towing speed outside the island", Range(0.001, 100.0), 0.3)
    lane_offset: float = _p("m", "lateral offset of the lane change", Range(-10.0, 10.0), 0.05)
    lane_duration: float = _p("s", "duration of the lane change", Range(0.01, 100.0), 1.0)
    sweep_amplitude: float = _p("m", "lateral amplitude of the sine sweep", Range(0.0, 1.0),
                                0.002)
    f_start: float = _p("Hz", "sine sweep start frequency", Range(0.01, 100.0), 0.5)
    f_end: float = _p("Hz", "sine sweep end frequency", Range(0.01, 100.0), 8.0)
    t_end: float = _p("s", "simulated time of each run", Range(1.0, 1e4), 40.0)
    h: float = _p("s", "communication step", Range(1e-4, 0.1), 2e-3)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True)
class FmuVsNativeSettings:
    """fmu_vs_native: the FMU through fmpy against the native solver."""

    t_end: float = _p("s", "simulated time", Range(0.1, 1e4), 20.0)
    h: float = _p("s", "communication step", Range(1e-5, 1.0), 1e-3)
    psidot0: float = _p("rad/s", "initial caster angular velocity", Range(-100.0, 100.0), -2.0)
    tolerance: float = _p("rad", "largest allowed |psi_FMU - psi_native|", Range(0.0, 1.0),
                          1e-9)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True)
class VehicleLaneChangeSettings:
    """vehicle_lane_change: the nonlinear planar towing vehicle's double lane change
    (TowingVehicle manoeuvre 3, scenarios/vehicle/OspSystemStructure.xml) with the towed
    wheel, both masters; the speed, the offset and the communication step override the
    description's values."""

    v_inside: float = _p("m/s", "speed inside the towed wheel's unstable island (the "
                         "vehicle's held speed U0)",
                         Range(0.01, 100.0), 0.6)
    v_outside: float = _p("m/s", "speed outside the island", Range(0.01, 100.0), 0.3)
    t_end: float = _p("s", "simulated time at v_inside; the run at v_outside lasts "
                      "t_end v_inside/v_outside, so that both cover the same path",
                      Range(0.1, 1e4), 20.0)
    h: float = _p("s", "communication step of both masters", Range(1e-5, 0.1), 1e-3)
    lane_offset: float = _p("m", "lateral offset of the double lane change",
                            Range(-20.0, 20.0), 0.3)
    libcosim: bool = field(default=True, metadata={
        "description": "also run the system in OSP libcosim (libcosimpy)"})

    def __post_init__(self) -> None:
        validate(self)
        _boolean(self, "libcosim")


def _integer(obj, name: str) -> None:
    val = getattr(obj, name)
    if val != int(val):
        raise ParameterError(
            f"setting '{name}' = {val:g} is not valid: {name} must be an integer in "
            f"{_field_map(type(obj))[name].metadata['range']}")
    object.__setattr__(obj, name, int(val))


@dataclass(frozen=True)
class VehicleTurnSettings:
    """vehicle_turn: the towed wheel behind the nonlinear planar vehicle, a turn then a
    braking stop, in both masters."""

    U: float = _p("m/s", "the vehicle's speed (at the scenario's parameter point)",
                  Range(0.01, 50.0), 0.2978)
    delta0: float = _p("rad", "steering angle of the turn", Range(-0.6, 0.6), 0.6)
    turn_angle: float = _p("rad", "heading change of the turn", Range(-7.0, 7.0),
                           math.pi / 2)
    turn_start: float = _p("m", "path length before the turn", nonnegative(1e4), 0.3)
    brake_start: float = _p("s", "time at which braking to a stop starts",
                            nonnegative(1e5), 26.0)
    brake_decel: float = _p("m/s^2", "braking deceleration", positive(20.0), 0.2)
    t_end: float = _p("s", "simulated time", Range(0.1, 1e4), 30.0)
    h: float = _p("s", "communication step of both masters", Range(1e-5, 0.1), 1e-2)
    v_low: float = _p("m/s", "the vehicle's v_low: its axles' low-speed damping acts below "
                      "this speed (1 m/s: at the walking speed of the turn, "
                      "docs/vehicle_cosim.md)", positive(10.0), 1.0)
    libcosim: bool = field(default=True, metadata={
        "description": "also run the system in OSP libcosim (libcosimpy)"})

    def __post_init__(self) -> None:
        validate(self)
        _boolean(self, "libcosim")


def _boolean(obj, name: str) -> None:
    """A Boolean setting: true or false, nothing else."""
    val = getattr(obj, name)
    if not isinstance(val, bool):
        raise ParameterError(f"setting '{name}' = {val!r} is not valid: {name} must be true "
                             f"or false")


SCENARIO_KINDS = {
    "micro_shimmy": MicroShimmySettings,
    "rig_speed_sweep": RigSweepSettings,
    "rig_bifurcation": RigBifurcationSettings,
    "stability_charts": ChartsSettings,
    "hitch_excitation": HitchSettings,
    "fmu_vs_native": FmuVsNativeSettings,
    "vehicle_lane_change": VehicleLaneChangeSettings,
    "vehicle_turn": VehicleTurnSettings,
}


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario file."""

    name: str
    kind: str
    title: str
    params: TowedWheelParams
    settings: Any
    path: Path | None = None


def load_scenario(path: str | Path, settings_overrides: Mapping[str, Any] | None = None
                  ) -> ScenarioSpec:
    """Read and validate a scenario file; ``settings_overrides`` ({name: value}) win."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"scenario file '{path}' does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"scenario file '{path}' is not valid TOML: {exc}") from None
    unknown = set(data) - {"scenario", "settings", "overrides"}
    if unknown:
        raise ParameterError(f"unknown table(s) {sorted(unknown)} in scenario file '{path}'; "
                             f"expected [scenario], [settings], [overrides]")
    head = data.get("scenario", {})
    bad = set(head) - {"kind", "title", "params"}
    if bad:
        key = sorted(bad)[0]
        raise ParameterError(f"unknown key '{key}' in [scenario] of '{path}'"
                             f"{_close_names(key, ['kind', 'title', 'params'])}; valid keys: "
                             f"kind, title, params")
    kind = head.get("kind")
    if kind not in SCENARIO_KINDS:
        raise ParameterError(f"scenario 'kind' = {kind!r} in '{path}' is not valid: kind must "
                             f"be one of {', '.join(SCENARIO_KINDS)}")
    pfile = head.get("params")
    params = TowedWheelParams()
    if pfile is not None:
        params = load_params((path.parent / pfile) if not Path(pfile).is_absolute() else pfile)
    if "overrides" in data:
        over = params_from_mapping(data["overrides"], _Partial(TowedWheelParams),
                                   source=f"[overrides] of '{path}'")
        params = apply_overrides(params, over)
    cls = SCENARIO_KINDS[kind]
    values = dict(data.get("settings", {}))
    settings = params_from_mapping(values, cls, source=f"[settings] of '{path}'")
    if settings_overrides:
        settings = apply_overrides(settings, dict(settings_overrides))
    return ScenarioSpec(name=path.stem, kind=kind, title=str(head.get("title", path.stem)),
                        params=params, settings=settings, path=path)


class _Partial:
    """Field lookup of ``cls`` without constructing it (for validated partial overrides)."""

    def __init__(self, cls):
        self.cls = cls
        self.__name__ = cls.__name__

    def __call__(self, **kwargs):
        return kwargs



# -- towing vehicle (linear single-track model) ---------------------------------------------

@dataclass(frozen=True)
class CarParams:
    """Linear single-track (bicycle) towing car; defaults: a small passenger car.

    The hitch point sits on the car's centre line ``d_hitch`` behind the rear axle.
    Manoeuvres: 0 = steering angle from the input ``delta``; 1 = built-in ISO-style
    double lane change of the car's path (steering from the path curvature); 2 =
    constant steering angle ``delta0``.
    """

    m_car: float = _p("kg", "mass of the car", positive(1e5), 1300.0)
    I_z: float = _p("kg m^2", "yaw moment of inertia of the car", positive(1e6), 2000.0)
    a_f: float = _p("m", "distance from the centre of mass to the front axle", positive(10.0), 1.1)
    b_r: float = _p("m", "distance from the centre of mass to the rear axle", positive(10.0), 1.5)
    C_f: float = _p("N/rad", "cornering stiffness of the front axle", positive(1e7), 80e3)
    C_r: float = _p("N/rad", "cornering stiffness of the rear axle", positive(1e7), 90e3)
    d_hitch: float = _p("m", "distance from the rear axle back to the hitch point",
                        nonnegative(10.0), 0.9)
    U: float = _p("m/s", "forward speed of the car (held by its drive)", positive(100.0), 0.6)
    manoeuvre: float = _p("1", "0: steering from input delta; 1: double lane change; "
                          "2: constant steering delta0", Range(0, 2), 1)
    delta0: float = _p("rad", "steering angle of manoeuvre 2", Range(-0.6, 0.6), 0.0)
    lane_offset: float = _p("m", "lateral offset of the double lane change", Range(-20.0, 20.0),
                            0.5)
    lane_change_length: float = _p("m", "path length of each lane change", positive(1000.0),
                                   3.0)
    lane_hold_length: float = _p("m", "path length driven in the offset lane",
                                 nonnegative(1000.0), 2.0)
    lane_start: float = _p("m", "path length before the first lane change",
                           nonnegative(1000.0), 1.0)

    def __post_init__(self) -> None:
        validate(self)
        _integer(self, "manoeuvre")

    def replace(self, **changes: Any) -> "CarParams":
        return dataclasses.replace(self, **changes)

@dataclass(frozen=True)
class PlanarCarParams:
    """Nonlinear planar single-track towing vehicle (``towedwheel.vehicle.planar``):
    Magic-Formula axles with relaxed slip angles, any heading, drive/brake demand,
    standstill; defaults: a small passenger car at the rig's walking speeds.

    Manoeuvres: 0 = steering ``delta`` and drive/brake ``a_cmd`` from the inputs; 1 = a
    turn by ``turn_angle`` with steering ``delta0`` after ``turn_start`` m, then braking at
    ``brake_decel`` to a stop from ``brake_start`` s on; 2 = constant ``delta0``, ``a_cmd0``;
    3 = the double lane change (``lane_*``) at the speed U0 held by the drive.
    """

    m_car: float = _p("kg", "mass of the car", positive(1e5), 1300.0)
    I_z: float = _p("kg m^2", "yaw moment of inertia of the car", positive(1e6), 2000.0)
    a_f: float = _p("m", "distance from the centre of mass to the front axle", positive(10.0), 1.1)
    b_r: float = _p("m", "distance from the centre of mass to the rear axle", positive(10.0), 1.5)
    C_f: float = _p("N/rad", "cornering stiffness of the front axle", positive(1e7), 80e3)
    C_r: float = _p("N/rad", "cornering stiffness of the rear axle", positive(1e7), 90e3)
    mu: float = _p("1", "friction coefficient of the axles (peak lateral force mu F_z)",
                   positive(5.0), 0.9)
    mf_C: float = _p("1", "Magic Formula shape factor C", Range(1.0, 2.0), 1.3)
    mf_E: float = _p("1", "Magic Formula curvature factor E", Range(-10.0, 1.0), 0.0)
    sigma_alpha: float = _p("m", "relaxation length of the axles' slip angles",
                            positive(10.0), 0.5)
    c_vlow: float = _p("N s/m", "low-speed damping of each axle's lateral slip velocity "
                       "at standstill (faded out by |U| = v_low; 0: none)", nonnegative(1e6),
                       2.0e4)
    v_low: float = _p("m/s", "forward speed above which the low-speed damping is off",
                      positive(10.0), 0.1)
    d_hitch: float = _p("m", "distance from the rear axle back to the hitch point",
                        nonnegative(10.0), 0.9)
    U0: float = _p("m/s", "initial forward speed (0: start from rest)", nonnegative(100.0), 0.6)
    X0: float = _p("m", "initial X of the centre of mass", Range(-1e6, 1e6), 0.0)
    Y0: float = _p("m", "initial Y of the centre of mass", Range(-1e6, 1e6), 0.0)
    psi_c0: float = _p("rad", "initial heading (any angle)", Range(-100.0, 100.0), 0.0)
    manoeuvre: float = _p("1", "0: steering and drive from the inputs; 1: turn, then braking "
                          "stop; 2: constant delta0 and a_cmd0; 3: double lane change at "
                          "the held speed U0", Range(0, 3), 0)
    delta0: float = _p("rad", "steering angle of manoeuvres 1 and 2", Range(-0.6, 0.6), 0.2)
    a_cmd0: float = _p("m/s^2", "drive (> 0) or brake (< 0) demand of manoeuvre 2",
                       Range(-20.0, 20.0), 0.0)
    turn_start: float = _p("m", "manoeuvre 1: path length before the turn", nonnegative(1e4), 1.0)
    turn_angle: float = _p("rad", "manoeuvre 1: heading change of the turn",
                           Range(-7.0, 7.0), math.pi / 2)
    brake_start: float = _p("s", "manoeuvre 1: time at which braking to a stop starts",
                            nonnegative(1e5), 30.0)
    brake_decel: float = _p("m/s^2", "manoeuvre 1: braking deceleration", nonnegative(20.0), 0.2)
    lane_offset: float = _p("m", "manoeuvre 3: lateral offset of the double lane change",
                            Range(-20.0, 20.0), 0.3)
    lane_change_length: float = _p("m", "manoeuvre 3: path length of each lane change",
                                   positive(1000.0), 3.0)
    lane_hold_length: float = _p("m", "manoeuvre 3: path length driven in the offset lane",
                                 nonnegative(1000.0), 2.0)
    lane_start: float = _p("m", "manoeuvre 3: path length before the first lane change",
                           nonnegative(1000.0), 1.0)
    k_speed: float = _p("1/s", "manoeuvre 3: rate of the speed hold, U' = k_speed (U0 - U)", positive(100.0), 5.0)
    h_max: float = _p("s", "largest integration sub-step (RK4)", Range(1e-6, 0.1), 1e-3)

    def __post_init__(self) -> None:
        validate(self)
        _integer(self, "manoeuvre")

    def replace(self, **changes: Any) -> "PlanarCarParams":
        return dataclasses.replace(self, **changes)


# -- tyre-model benchmark (towedwheel.tyres) -------------------------------------------

@dataclass(frozen=True)
class TyreModelParams:
    """Extra parameters of the reference tyre models of the benchmark (``towedwheel.tyres``).

    Only TMeasy (Rill) needs parameters beyond the wheel's k, b, a, sigma, F_z, mu_s,
    mu_d: the shape of its steady-state lateral force curve and of its pneumatic trail.
    Slips are dimensionless (s_y = -v_y/|u|, about tan of the slip angle) and given
    relative to physical references so that the defaults follow the wheel:

    - s_M = tm_sM_rel * 3 mu_s F_z / C_alpha: slip at the force maximum F_M = mu_s F_z
      (3 mu F_z / C_alpha is the full-sliding slip of the brush model with the parabolic
      pressure of eq. (18); C_alpha = 2 k (a + sigma)^2);
    - s_S = tm_sS_rel * s_M: slip where full sliding begins, F_S = mu_d F_z beyond;
    - n_0 = tm_n0_rel * t_p: pneumatic trail at zero slip relative to the stretched
      string's t_p = a (a^2/3 + a sigma + sigma^2)/(a + sigma)^2;
    - s_0 = tm_s0_rel * s_S: slip where the trail has fallen (linearly) to zero;
    - tm_v_N: Rill's regularising speed in the slip denominator |u| + v_N (0: none; the
      linear analysis assumes 0).
    """

    tm_sM_rel: float = _p("1", "TMeasy: slip at the force maximum / brush full-sliding "
                          "slip 3 mu_s F_z / C_alpha", positive(100.0), 1.0)
    tm_sS_rel: float = _p("1", "TMeasy: slip of full sliding / slip at the maximum",
                          Range(1.0, 1000.0, lo_open=True), 2.0)
    tm_n0_rel: float = _p("1", "TMeasy: pneumatic trail at zero slip / stretched-string "
                          "trail t_p", nonnegative(10.0), 1.0)
    tm_s0_rel: float = _p("1", "TMeasy: slip where the trail vanishes / slip of full "
                          "sliding", positive(100.0), 1.0)
    tm_v_N: float = _p("m/s", "TMeasy: regularising speed in the slip denominator",
                       nonnegative(10.0), 0.0)

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes: float) -> "TyreModelParams":
        return dataclasses.replace(self, **changes)


def check_tyre_model_inputs(p: TowedWheelParams, model: str, needs_sigma: bool,
                            needs_speed: bool = True) -> None:
    """Applicability of a reference tyre model to the wheel ``p`` (``towedwheel.tyres``).

    Models built on the leading-edge relaxation q' = -q/sigma (von Schlippe, straight
    tangent) need sigma > 0; every rolling tyre model needs v > 0 (its delay 2a/v, its
    relaxation time sigma/v and the slip -v_y/v are undefined at standstill).
    """
    if needs_sigma and not p.sigma > 0.0:
        raise ParameterError(
            f"parameter 'sigma' = {p.sigma:g} is out of range: sigma (relaxation length of "
            f"the tyre, m) must be in (0, 100] for the {model} tyre model")
    if needs_speed and not p.v > 0.0:
        raise ParameterError(
            f"parameter 'v' = {p.v:g} is out of range: v (towing speed, m/s) must be in "
            f"(0, 1000] for the {model} tyre model")


# -- the tyre FMU and its caster-wheel harness (issue 6) --------------------------------

#: reference tyre models the TyreModels FMU can run (``towedwheel.tyres.MODELS``)
TYRE_MODEL_NAMES = ("stretched_string", "brush", "brush_matched", "von_schlippe",
                    "straight_tangent",
                    "pacejka_relaxation", "tmeasy")


@dataclass(frozen=True)
class TyreFmuOptions:
    """Settings of the TyreModels FMU (``fmu_src/TyreModels.py``) besides the tyre's own
    parameters: the model selection and the lag unit of the delay models' input history
    (``towedwheel.tyres.fmu_adapter``)."""

    model: str = field(default="pacejka_relaxation", metadata={
        "description": "reference tyre model: " + " | ".join(TYRE_MODEL_NAMES)})
    n_delay: float = _p("1", "steps per delay 2a/v of the delay models' history (lag unit "
                        "2a/(v n_delay); keep the communication step at most that long; "
                        "even)", Range(2.0, 10000.0), 40)

    def __post_init__(self) -> None:
        validate(self)
        if not isinstance(self.model, str) or self.model not in TYRE_MODEL_NAMES:
            raise ParameterError(
                f"parameter 'model' = {self.model!r} is not valid: model must be one of "
                f"{', '.join(repr(m) for m in TYRE_MODEL_NAMES)}")
        if self.n_delay != int(self.n_delay) or int(self.n_delay) % 2:
            raise ParameterError(
                f"parameter 'n_delay' = {self.n_delay:g} is not valid: n_delay must be an "
                f"even integer in {_field_map(TyreFmuOptions)['n_delay'].metadata['range']}")
        object.__setattr__(self, "n_delay", int(self.n_delay))


@dataclass(frozen=True)
class TyreHarnessParams:
    """Settings of the tyre-FMU harness on the caster wheel (``towedwheel.tyres.harness``).

    The communication step is h = (2a/v)/n_comm, capped by h_max (so that it stays small
    against the oscillation period when 2a/v is long, at low speed): every run uses a
    whole number of steps per delay 2a/v.
    """

    n_comm: float = _p("1", "communication steps per delay 2a/v", Range(4.0, 10000.0), 40)
    h_max: float = _p("s", "largest communication step", positive(1.0), 2.5e-3)
    t_end: float = _p("s", "simulated time of one growth-rate run (fit over the second "
                      "half)", positive(1e4), 6.0)
    psidot0: float = _p("rad/s", "initial caster rate of the linear-regime runs",
                        Range(-10.0, 10.0), 1e-5)
    v_max: float = _p("m/s", "largest towing speed of the speed scan", positive(1000.0), 1.5)
    n_scan: float = _p("1", "speeds of the scan (v_max/n_scan .. v_max)", Range(2, 1000), 12)
    v_tol: float = _p("m/s", "bisection tolerance of the critical speeds", positive(1.0),
                      1e-3)
    n_island: float = _p("1", "speeds probed on each long-caster line L = f (1 + Sigma)",
                         Range(0, 1000), 6)
    nonlinear_t_end: float = _p("s", "simulated time of the limit-cycle run (0: none)",
                                nonnegative(1e4), 0.0)
    nonlinear_v: float = _p("m/s", "towing speed of the limit-cycle run (0: the set's v if "
                            "unstable there, else the middle of the first unstable range)",
                            nonnegative(1000.0), 0.0)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("n_comm", "n_scan", "n_island"):
            val = getattr(self, name)
            if val != int(val):
                raise ParameterError(
                    f"option '{name}' = {val:g} is not valid: {name} must be an integer in "
                    f"{_field_map(TyreHarnessParams)[name].metadata['range']}")
            object.__setattr__(self, name, int(val))

    def replace(self, **changes) -> "TyreHarnessParams":
        return dataclasses.replace(self, **changes)
