"""Scenario files: their format, the validated ``ScenarioSpec`` and what the settings
classes of the scenarios share.

A scenario file (TOML) names its kind, a parameter file and its settings::

    [scenario]
    kind = "micro_shimmy"
    title = "..."
    params = "params/table1_point_M.toml"     # relative to the scenario file
    [settings]
    t_end = { value = 20.0, unit = "s" }
    [overrides]                                # optional, SI, TowedWheelParams fields
    l = { value = 0.3, unit = "m" }

Settings are frozen dataclasses with unit/range metadata like the physical parameters;
each lives in its scenario's module (``towedwheel.scenarios.KINDS`` names them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..params import (ParameterError, TowedWheelParams, apply_overrides, load_params,
                      params_from_mapping, read_toml)
from ..fields import Partial, close_names
from ..sweep import SweepOptions

__all__ = ["RunContext", "ScenarioSpec", "read_scenario", "check_window"]


@dataclass(frozen=True)
class RunContext:
    """What a scenario's ``run(p, s, out, ctx)`` takes beside its parameters, settings and
    output folder: the FMUs it runs (None: the ones built from this tree,
    ``fmu_build.ensure_fmu``; ``car_fmu`` only for the vehicle scenarios) and how its
    independent runs are spread (``sweep``: the Dask options, None for the defaults)."""

    fmu: str | Path | None = None
    car_fmu: str | Path | None = None
    sweep: SweepOptions | None = None


#: the most communication points of one FMU run in a scenario: each keeps a row of
#: outputs (about 16 doubles), so 1e7 points are about 1.3 GB; the settings' ranges alone
#: allowed t_end = 1e5 s at h = 1e-5 s, 1e10 points (hours of stepping, then no memory)
MAX_COMM_POINTS = 10**7


def check_points(s: Any, t_name: str = "t_end", t_value: float | None = None) -> None:
    """One run's communication points, t / h (t the setting ``t_name``, or ``t_value``
    where a run lasts longer than it), at most MAX_COMM_POINTS; else a ParameterError
    naming both settings and the smallest h that fits."""
    t = getattr(s, t_name) if t_value is None else t_value
    if t / s.h <= MAX_COMM_POINTS:
        return
    raise ParameterError(
        f"settings '{t_name}' = {getattr(s, t_name):g} s and 'h' = {s.h:g} s are out of "
        f"range together: a run of {t:g} s has {t / s.h:.3g} communication points, at "
        f"most {MAX_COMM_POINTS:.0e} (each keeps a row of outputs): raise h to at least "
        f"{t / MAX_COMM_POINTS:.3g} s or shorten {t_name}")


def check_window(s: Any) -> None:
    """The final window of a run lies inside it: window <= t_end."""
    if s.window > s.t_end:
        raise ParameterError(
            f"setting 'window' = {s.window:g} is out of range: window (final window, s) "
            f"must be in (0, t_end] = (0, {s.t_end:g}]")


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario file."""

    name: str
    kind: str
    title: str
    params: TowedWheelParams
    settings: Any
    path: Path | None = None


def read_scenario(path: str | Path, kinds: Mapping[str, type],
                  settings_overrides: Mapping[str, Any] | None = None) -> ScenarioSpec:
    """Read and validate a scenario file; ``kinds`` maps each kind to its settings class;
    ``settings_overrides`` ({name: value}) win."""
    path = Path(path)
    data = read_toml(path, "scenario file")
    unknown = set(data) - {"scenario", "settings", "overrides"}
    if unknown:
        raise ParameterError(f"unknown table(s) {sorted(unknown)} in scenario file '{path}'; "
                             f"expected [scenario], [settings], [overrides]")
    head = data.get("scenario", {})
    bad = set(head) - {"kind", "title", "params"}
    if bad:
        key = sorted(bad)[0]
        raise ParameterError(f"unknown key '{key}' in [scenario] of '{path}'"
                             f"{close_names(key, ['kind', 'title', 'params'])}; valid keys: "
                             f"kind, title, params")
    kind = head.get("kind")
    if kind not in kinds:
        raise ParameterError(f"scenario 'kind' = {kind!r} in '{path}' is not valid: kind must "
                             f"be one of {', '.join(kinds)}")
    pfile = head.get("params")
    params = TowedWheelParams()
    if pfile is not None:
        params = load_params((path.parent / pfile) if not Path(pfile).is_absolute() else pfile)
    if "overrides" in data:
        over = params_from_mapping(data["overrides"], Partial(TowedWheelParams),
                                   source=f"[overrides] of '{path}'")
        params = apply_overrides(params, over)
    cls = kinds[kind]
    values = dict(data.get("settings", {}))
    settings = params_from_mapping(values, cls, source=f"[settings] of '{path}'")
    if settings_overrides:
        settings = apply_overrides(settings, dict(settings_overrides))
    return ScenarioSpec(name=path.stem, kind=kind, title=str(head.get("title", path.stem)),
                        params=params, settings=settings, path=path)
