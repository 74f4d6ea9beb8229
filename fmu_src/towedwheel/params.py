"""Parameters of the towed wheel and their dimensionless form.

Reference: "Micro-shimmy of towed structures in experimentally uncharted unstable
parameter domain", section 2.3, eqs. (8)-(10); Tables 1 and 2.

This module holds the physical parameters, their metadata and validation, and the file
loader (``load_params``, ``params_from_mapping``: files and tables with units).  The
machinery of declared, validated fields (``param``, ``Range``, ``validate``, ...) is in
``towedwheel.fields`` and re-exported here.  Parameter files, CLI help and FMU variable descriptions are
generated from that metadata.  The settings themselves live beside the rooms that use
them: ``nonlinear.options`` (the solver), ``tyres.params``, ``vehicle.params`` and each
scenario's module.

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
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, TypeVar

from .errors import ParameterError
from .fields import (Range, check_number, check_value, close_names,
                     describe_fields, field_map, nonnegative, param, positive, validate)

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "ParameterError", "TowedWheelParams", "DimensionlessParams",
    "to_dimensionless", "from_dimensionless", "natural_frequency", "damping_rate",
    "load_params", "params_meta", "read_toml", "params_from_mapping", "dump_params_toml", "apply_overrides",
    "parse_override", "fmu_start_values", "SPEED_MAX", "INITIAL_RANGES", "stiffness_integral", "stiffness_integral_dimless",
]


#: the largest towing speed, m/s: one range per quantity, used by the parameter v
#: ([0, SPEED_MAX]), the FMUs' hitch velocity inputs and the solver's input check (each
#: in [-SPEED_MAX, SPEED_MAX]); realistic: an aircraft lands at under 100 m/s
SPEED_MAX = 150.0

#: the initial caster state's ranges (the FMUs declare the same for psi0 and psidot0):
#: psi0 in the ground frame, any heading once (beyond it a large angle swallows the
#: step's increments in rounding: psi0 = 1e300 ran with psi constant), psidot0 far above
#: any caster's shimmy rate (10 Hz at 0.5 rad is 31 rad/s)
INITIAL_RANGES = {
    "psi0": ("initial caster angle psi(0), ground frame, rad", Range(-math.pi, math.pi)),
    "psidot0": ("initial caster angular velocity psidot(0), rad/s", Range(-1e3, 1e3)),
}


@dataclass(frozen=True)
class TowedWheelParams:
    """Dimensional parameters of the towed wheel (Figure 1, Tables 1 and 2), SI units."""

    v: float = param("m/s", "towing speed of the king pin (the hitch speed |V| of the "
                     f"FMUs' velocity inputs, each in [-{SPEED_MAX:g}, {SPEED_MAX:g}])",
                     Range(0.0, SPEED_MAX), 0.2978)
    l: float = param("m", "caster length, king pin to wheel centre (negative: pushed wheel)",
                     Range(-100.0, 100.0), 0.1975)
    sigma: float = param("m", "relaxation length of the tyre", nonnegative(100.0), 0.079)
    a: float = param("m", "half length of the contact patch", Range(1e-4, 10.0), 0.0395)
    J_A: float = param("kg m^2", "mass moment of inertia about the king pin axis",
                       Range(1e-6, 1e6), 3.9742)
    k: float = param("N/m^2", "lateral tyre stiffness per unit length", Range(1.0, 1e10),
                     62.6e3)
    b: float = param("N s/m^2", "lateral tyre damping per unit length", nonnegative(1e6), 99.63)
    b_t: float = param("N m s/rad", "torsional viscous damping at the king pin bearing",
                       nonnegative(1e4), 0.0)
    F_z: float = param("N", "normal load on the tyre", positive(1e7), 200.0)
    mu_s: float = param("1", "static coefficient of friction", positive(100.0), 1.0)
    mu_d: float = param("1", "dynamic (sliding) coefficient of friction", positive(100.0), 0.7)
    m: float = param("kg", "mass of the towed structure (caster and wheel); used only for "
                     "hitch motion", nonnegative(1e6), 10.0)
    l_c: float = param("m", "distance of the centre of mass from the king pin, along the "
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

    V: float = param("1", "dimensionless towing speed v/(2 a omega_n)", positive(1e6), 0.3)
    L: float = param("1", "dimensionless caster length l/a", Range(-1e6, 1e6), 5.0)
    Sigma: float = param("1", "dimensionless relaxation length sigma/a", nonnegative(1e6), 2.0)
    zeta: float = param("1", "damping ratio, eq. (9)", nonnegative(1e3), 0.01)
    B: float = param("1", "dimensionless torsional damping b_t/(2 a^3 b)", nonnegative(1e12), 0.0)

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes: float) -> "DimensionlessParams":
        return dataclasses.replace(self, **changes)

    @property
    def N(self) -> float:
        """L^2 + 1/3 + Sigma (L^2 + 1 + Sigma): S/a^3 of eq. (8), denominator in (12), (14)."""
        return stiffness_integral_dimless(self.L, self.Sigma)


#: a number or a numpy array (the formulas below serve both)
_F = TypeVar("_F", float, "NDArray[np.float64]")


def stiffness_integral(a: _F, l: _F, sigma: _F) -> _F:
    """S = a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma), the bracket in eqs. (8), (9), m^3
    (numbers or numpy arrays).  The one home of this formula in Python; the C core's
    (twcore) is checked against it by a test.

    It is (1/k) times the restoring moment stiffness of the tyre about the king pin per
    unit angle per unit of 2k: the patch term plus both exponential tails of eq. (5).
    """
    return a * (l * l + a * a / 3.0) + sigma * (l * l + a * a + a * sigma)


def stiffness_integral_dimless(L: _F, Sigma: _F) -> _F:
    """N = S / a^3 = L^2 + 1/3 + Sigma (L^2 + 1 + Sigma) (eq. (8) in the units of a; the
    denominator in (12), (14)); numbers or numpy arrays."""
    return L * L + 1.0 / 3.0 + Sigma * (L * L + 1.0 + Sigma)


def natural_frequency(p: TowedWheelParams) -> float:
    """omega_n = sqrt((2k/J_A) (a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma))), eq. (8)."""
    return math.sqrt(2.0 * p.k / p.J_A * stiffness_integral(p.a, p.l, p.sigma))


def damping_rate(p: TowedWheelParams) -> float:
    """2 zeta omega_n = (2 b S + b_t)/J_A, eq. (9) (1/s), S the bracket of eq. (8)."""
    return (2.0 * p.b * stiffness_integral(p.a, p.l, p.sigma) + p.b_t) / p.J_A


def to_dimensionless(p: TowedWheelParams) -> DimensionlessParams:
    """V, L, Sigma, zeta, B from dimensional parameters, eqs. (8)-(10).

    Needs v > 0 (V is proportional to v) and b > 0 when b_t > 0 (B = b_t/(2 a^3 b)).
    """
    if not isinstance(p, TowedWheelParams):
        # to_dimensionless("x") was an AttributeError
        raise ParameterError(f"{p!r:.60} is not a TowedWheelParams: load_params(path) "
                             f"reads a parameter file")
    if not p.v > 0.0:
        raise ParameterError(
            f"parameter 'v' = {p.v:g} is out of range: v (towing speed, m/s) must be in "
            f"(0, {SPEED_MAX:g}] for the dimensionless parameters V = v/(2 a omega_n) of "
            f"eq. (10)")
    if p.b == 0.0 and p.b_t > 0.0:
        raise ParameterError(
            "parameter 'b' = 0 is out of range: b (lateral tyre damping per unit length, "
            "N s/m^2) must be in (0, 1e6] when b_t > 0, since B = b_t/(2 a^3 b), eq. (10)")
    wn = natural_frequency(p)
    S = stiffness_integral(p.a, p.l, p.sigma)
    zeta = (2.0 * p.b / p.J_A * S + p.b_t / p.J_A) / (2.0 * wn)  # eq. (9)
    B = p.b_t / (2.0 * p.a ** 3 * p.b) if p.b > 0 else 0.0
    return DimensionlessParams(V=p.v / (wn * 2.0 * p.a), L=p.l / p.a, Sigma=p.sigma / p.a,
                               zeta=zeta, B=B)


def from_dimensionless(d: DimensionlessParams, base: TowedWheelParams) -> TowedWheelParams:
    """Dimensional parameters that realise ``d``, keeping a, J_A, k, F_z, mu of ``base``.

    Inverts eqs. (8)-(10): l = L a, sigma = Sigma a, v = 2 a omega_n V, and b, b_t from
    zeta and B (zeta = b (2 S + 2 a^3 B) / (2 omega_n J_A) with S of eq. (8)).
    """
    # from_dimensionless(d, "x") was an AttributeError on 'a'
    if not isinstance(d, DimensionlessParams):
        raise ParameterError(f"d = {d!r:.60} is not a DimensionlessParams")
    if not isinstance(base, TowedWheelParams):
        raise ParameterError(f"base = {base!r:.60} is not a TowedWheelParams: "
                             f"load_params(path) reads a parameter file")
    a = base.a
    tmp = dataclasses.replace(base, l=d.L * a, sigma=d.Sigma * a, v=base.v)
    wn = natural_frequency(tmp)
    S = stiffness_integral(tmp.a, tmp.l, tmp.sigma)
    b = 2.0 * wn * base.J_A * d.zeta / (2.0 * S + 2.0 * a ** 3 * d.B)
    b_t = 2.0 * a ** 3 * b * d.B
    return dataclasses.replace(tmp, v=2.0 * a * wn * d.V, b=b, b_t=b_t)


# -- files and overrides ---------------------------------------------------------------

def params_from_mapping(values: Mapping[str, Any], cls: Any = TowedWheelParams, *,
                        source: str = "parameters", require_units: bool = True,
                        base: Any = None) -> Any:
    """Build ``cls`` from {name: {value=..., unit=...}} (files) or {name: value}.

    Unknown keys, wrong units and out-of-range values raise ParameterError naming them.
    ``require_units``: a dimensional value (SI unit other than "1") must come as a table
    with its unit (files); the command line gives bare SI numbers (False).  Missing keys
    take the values of ``base`` (an instance of ``cls``) if given, else the field
    defaults (scenario settings; parameter files use ``load_params``, which requires
    every parameter or a base file).
    """
    fields = field_map(cls)
    kwargs: dict[str, Any] = {}
    for key, raw in values.items():
        if key not in fields:
            raise ParameterError(
                f"unknown parameter '{key}' in {source}{close_names(key, fields)}; valid "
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
        if require_units and isinstance(raw, str) and "range" in f.metadata:
            # a file's number in quotes is text: said, not converted (TOML has numbers)
            raise ParameterError(
                f"parameter '{key}' in {source} is the text {raw!r}, not a number: write "
                f"{key} = {{ value = {raw.strip()}, unit = \"{unit}\" }} (no quotes), "
                f"valid range {f.metadata['range']}")
        kwargs[key] = raw
    # validate each named value before construction so errors name the file's key
    for key, raw in kwargs.items():
        kwargs[key] = check_value(cls.__name__, fields[key], raw)
    if base is not None:
        return apply_overrides(base, kwargs)
    return cls(**kwargs)


def params_meta(path: str | Path) -> dict[str, Any]:
    """The ``[meta]`` table of a parameter file (title, source), {} when it has none."""
    meta = read_toml(Path(path), "parameter file").get("meta", {})
    return meta if isinstance(meta, dict) else {}


def load_params(path: str | Path, cls: type[Any] = TowedWheelParams,
                _seen: tuple[str, ...] = ()) -> Any:
    """Read a parameter file (TOML, SI units, ``[parameters]`` table).

    Format::

        base = "table1_point_M.toml"        # optional: the values not given here
        [parameters]
        v = { value = 0.2978, unit = "m/s" }
        l = { value = 0.1975, unit = "m" }

    Without ``base`` the file must give every parameter; a missing one is an error that
    names it.  ``base`` is a path relative to the file; bases may chain (no cycles).
    ``path`` may also be the name of a bundled set (``"table2_rig"``, ``"table2_rig.toml"``;
    ``towedwheel params list``), as the CLI's ``--params`` takes it: a file of that name
    in the current folder wins.
    """
    if not isinstance(path, (str, os.PathLike)):
        # load_params(5) was a TypeError of Path()
        raise ParameterError(f"parameter file {path!r} is not a path: give the file's "
                             f"path as a str or Path")
    path = Path(path)
    if not path.exists() and len(path.parts) == 1:
        from .resources import bundled_params
        sets = bundled_params()
        name = path.name[:-5] if path.name.endswith(".toml") else path.name
        if name in sets:
            # the name of a bundled set reads it, as the CLI's --params does (the rule of
            # resources.params_file: a file of that name in the current folder wins);
            # before the twenty-second session "'table2_rig' does not exist"
            path = sets[name]
    data = read_toml(path, "parameter file")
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
        fields = field_map(cls)
        missing = [n for n in fields if n not in data["parameters"]]
        if missing:
            what = ", ".join(f"{n} ({fields[n].metadata.get('unit', '')})" for n in missing)
            raise ParameterError(
                f"parameter file '{path}' does not give {what}: give every parameter, or "
                f"name the file the others come from, e.g. base = \"table1_point_M.toml\" "
                f"(path relative to the file)")
    return params_from_mapping(data["parameters"], cls, source=f"'{path}'", base=base)


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """A TOML file as a dict; a missing, unreadable or invalid file is a ParameterError
    that names it (``what``: "parameter file", "scenario file")."""
    try:
        with Path(path).open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"{what} '{path}' does not exist") from None
    except IsADirectoryError:
        raise ParameterError(f"{what} '{path}' is a folder, not a file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{what} '{path}' is not valid TOML: {exc}") from None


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


def apply_overrides(p: Any, overrides: Mapping[str, Any] | list[str]) -> Any:
    """A copy of ``p`` with ``{name: value}`` or ``["name=value", ...]`` applied and validated."""
    if not isinstance(overrides, Mapping):
        overrides = dict(parse_override(t) for t in overrides)
    fields = field_map(type(p))
    for key in overrides:
        if key not in fields:
            raise ParameterError(
                f"unknown parameter '{key}'{close_names(key, fields)}; valid names: "
                f"{', '.join(fields)}")
    merged = {f: getattr(p, f) for f in fields}
    merged.update({k: check_value(type(p).__name__, fields[k], v)
                   for k, v in overrides.items()})
    return type(p)(**merged)


def dump_params_toml(p: Any, title: str = "") -> str:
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




def fmu_start_values(source: str | Path | TowedWheelParams, *, psidot0: float | None = None,
                     **extra: Any) -> dict[str, Any]:
    """Start values of the towed-wheel FMUs (TowedWheel, TowedWheelNative) from a
    parameter set or a parameter file: {FMU variable name: value}, SI.  The one place
    where parameters become FMU variables (the scenarios, ``params export``, the tests).

    Every field of ``TowedWheelParams`` is an FMU parameter of the same name, except the
    towing speed ``v``: the FMUs take the hitch motion as inputs, so ``v`` becomes the
    start value of the input ``v_hitch_x`` (towing along ground X; ``v_hitch_y`` and the
    accelerations start at 0).  The initial caster rate is not a parameter of the file:
    the FMUs' default ``psidot0`` is -2 rad/s (the kick of the paper's Fig. 5); pass
    ``psidot0=0.0`` to start from rest inside a vehicle model.  A file is validated
    (ranges, units, every parameter or a base file) by ``load_params``.  ``extra``: more
    start values by FMU variable name (the solver's options, ``psi0``), passed as given.
    """
    p = source if isinstance(source, TowedWheelParams) else load_params(source)
    out: dict[str, Any] = {("v_hitch_x" if d["name"] == "v" else d["name"]):
                           float(getattr(p, d["name"])) for d in describe_fields(TowedWheelParams)}
    if psidot0 is not None:
        # the FMUs' declared range (INITIAL_RANGES; 1e9 was written, and refused only by
        # the FMU that read it)
        desc, rng = INITIAL_RANGES["psidot0"]
        out["psidot0"] = check_number("start value", "psidot0", f"psidot0 ({desc})",
                                      psidot0, rng)
    out.update(extra)
    return out
