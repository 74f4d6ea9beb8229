"""Declared, validated settings fields: the machinery every parameter and settings class
of the project uses (imported from here; ``towedwheel.params`` builds the wheel's parameters with it).

A field declared with ``param(unit, description, range, default)`` carries its SI unit,
a description and its valid range (``Range``) in the dataclass field's metadata;
``validate(obj)`` (called from ``__post_init__``) checks every such field and coerces
numbers to float; CLI help, parameter files and FMU variable descriptions are generated
from the same metadata (``describe_fields``).  Every error is a ``ParameterError`` whose
one-line message names the parameter and its valid range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from collections.abc import Iterable
from typing import Any

from .errors import ParameterError

__all__ = ["ParameterError", "format_value", "Range", "positive", "nonnegative", "param",
           "describe_fields", "check_value", "check_number", "validate", "field_map",
           "close_names", "check_integer", "check_boolean", "Partial"]


@dataclass(frozen=True)
class Range:
    """A real interval; ``lo_open``/``hi_open`` make the ends exclusive."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, x: float) -> bool:
        ok_lo = x > self.lo if self.lo_open else x >= self.lo
        ok_hi = x < self.hi if self.hi_open else x <= self.hi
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


def param(unit: str, description: str, rng: Range, default: float | None = None, *,
          symbol: str | None = None) -> Any:
    """A parameter field with unit, description and valid range in its metadata."""
    md = {"unit": unit, "description": description, "range": rng, "symbol": symbol}
    if default is None:
        return field(metadata=md)
    return field(default=default, metadata=md)


def describe_fields(cls: Any) -> list[dict[str, Any]]:
    """Name, unit, description, range and default of every field of a parameter class."""
    return [{"name": f.name, "unit": f.metadata.get("unit", ""),
             "description": f.metadata.get("description", ""),
             "range": f.metadata.get("range", Range()),
             "default": None if f.default is dataclasses.MISSING else f.default}
            for f in dataclasses.fields(cls)]


def check_value(cls_name: str, f: dataclasses.Field[Any], value: Any) -> Any:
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
    unit = md.get("unit", "")
    what = f"{f.name} ({md.get('description', '')}, {unit})" if unit else f.name
    return check_number("parameter", f.name, what, value, md.get("range", Range()))


def format_value(x: float) -> str:
    """``x`` as ``%g`` if that reads back to ``x``, else with the fewest more significant
    digits that do (at most 17; the native FMUs' twf_format_value, the same text): a
    value just outside its range is printed as it is, not as the bound (before the
    twenty-first session "'delta' = 0.6 is out of range: ... must be in [-0.6, 0.6]" for
    0.6000000000000001)."""
    for p in range(6, 18):
        s = f"{x:.{p}g}"
        if float(s) == x:
            return s
    return repr(x)


def check_number(kind: str, name: str, what: str, value: Any, rng: Range) -> float:
    """``value`` as a finite float in ``rng``, else a ParameterError naming the ``kind``
    ("parameter", "input") ``name``, described as ``what``, and the range."""
    if isinstance(value, bool):
        # true/false is never a number here (a parameter file's `value = true` read as
        # l = 1 m, silently)
        raise ParameterError(f"{kind} '{name}' = {value!r} is not a number: {what} must be "
                             f"a real number in {rng}")
    if not isinstance(value, (int, float)):
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ParameterError(
                f"{kind} '{name}' = {value!r} is not a number: {what} must be a real "
                f"number in {rng}") from None
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(
            f"{kind} '{name}' = {x} is not finite: {what} must be in {rng}")
    if not rng.contains(x):
        raise ParameterError(
            f"{kind} '{name}' = {format_value(x)} is out of range: {what} must be in {rng}")
    return x


def validate(obj: Any) -> None:
    """Check every field of a parameter dataclass against its metadata range.

    Called from ``__post_init__``; coerces ints to floats in place.
    """
    for f in dataclasses.fields(obj):
        if "range" not in f.metadata:
            continue
        v = check_value(type(obj).__name__, f, getattr(obj, f.name))
        object.__setattr__(obj, f.name, v)


def field_map(cls: Any) -> dict[str, dataclasses.Field[Any]]:
    cls = getattr(cls, "cls", cls)  # Partial wraps a dataclass
    return {f.name: f for f in dataclasses.fields(cls)}


def close_names(name: str, names: Iterable[str]) -> str:
    import difflib
    close = difflib.get_close_matches(name, list(names), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def check_integer(obj: Any, name: str, kind: str = "setting") -> None:
    """An integer-valued field of a frozen dataclass: a whole number, stored as int."""
    val = getattr(obj, name)
    if val != int(val):
        raise ParameterError(
            f"{kind} '{name}' = {val:g} is not valid: {name} must be an integer in "
            f"{field_map(type(obj))[name].metadata['range']}")
    object.__setattr__(obj, name, int(val))


def check_boolean(obj: Any, name: str) -> None:
    """A Boolean setting: true or false, nothing else."""
    val = getattr(obj, name)
    if not isinstance(val, bool):
        raise ParameterError(f"setting '{name}' = {val!r} is not valid: {name} must be true "
                             f"or false")


class Partial:
    """Field lookup of ``cls`` without constructing it (for validated partial overrides)."""

    def __init__(self, cls: type) -> None:
        self.cls = cls
        self.__name__ = cls.__name__

    def __call__(self, **kwargs: Any) -> dict[str, Any]:
        return kwargs
