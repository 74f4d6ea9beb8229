"""Scenarios: how users meet the project. Each runs the FMU through fmpy (or, for the
charts, the linear analysis), reproduces a piece of the paper and writes result CSVs, PNG
figures and ``summary.json`` into its output folder.

Scenario files live in the project's ``scenarios/`` folder (TOML, read by
``towedwheel.scenarios.spec``; in an installed wheel, the copy shipped inside the
package: ``towedwheel.resources``); ``run_scenario(name)`` is what the CLI and the tests
call.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from collections.abc import Mapping
from typing import Any

from ..params import ParameterError
from ..resources import scenario_dir
from ..sweep import SweepOptions
from .spec import RunContext, ScenarioSpec, read_scenario

__all__ = ["scenario_dir", "scenario_file", "list_scenarios", "load_scenario",
           "run_scenario", "KINDS",
           "SCENARIO_KINDS", "ScenarioSpec"]

#: scenario kind -> (module of this package, its settings class); the module's ``run``
#: runs it
KINDS = {
    "micro_shimmy": ("micro_shimmy", "MicroShimmySettings"),
    "rig_speed_sweep": ("rig_sweep", "RigSweepSettings"),
    "rig_bifurcation": ("bifurcation", "RigBifurcationSettings"),
    "stability_charts": ("charts_scenario", "ChartsSettings"),
    "hitch_excitation": ("hitch", "HitchSettings"),
    "fmu_vs_native": ("fmu_vs_native", "FmuVsNativeSettings"),
    "vehicle_lane_change": ("vehicle", "VehicleLaneChangeSettings"),
    "vehicle_turn": ("vehicle_turn", "VehicleTurnSettings"),
    "envelope": ("envelope", "EnvelopeSettings"),
    "micro_shimmy_region": ("micro_shimmy_region", "MicroShimmyRegionSettings"),
}


#: the kinds that run a towed-wheel FMU (``--fmu`` of ``scenario run``) and those that
#: run a Dask sweep (``--workers``, ``--scheduler``, ``--serial``); the CLI refuses these
#: options for the others, which would ignore them
USES_FMU = frozenset({"micro_shimmy", "rig_speed_sweep", "rig_bifurcation",
                      "hitch_excitation", "fmu_vs_native", "vehicle_lane_change",
                      "vehicle_turn"})
USES_SWEEP = frozenset({"rig_speed_sweep", "rig_bifurcation", "stability_charts",
                        "micro_shimmy_region"})


def _module(kind: str):
    import importlib
    return importlib.import_module(f"{__name__}.{KINDS[kind][0]}")


class _Kinds(Mapping):
    """kind -> settings class, imported when asked for (SCENARIO_KINDS)."""

    def __getitem__(self, kind):
        if kind not in KINDS:
            raise KeyError(kind)
        return getattr(_module(kind), KINDS[kind][1])

    def __iter__(self):
        return iter(KINDS)

    def __len__(self) -> int:
        return len(KINDS)


SCENARIO_KINDS = _Kinds()


def load_scenario(path: str | Path, settings_overrides: Mapping[str, Any] | None = None
                  ) -> ScenarioSpec:
    """Read and validate a scenario file; ``settings_overrides`` ({name: value}) win."""
    return read_scenario(path, SCENARIO_KINDS, settings_overrides)


def list_scenarios() -> dict[str, str]:
    """{name: title} of the scenario files."""
    out = {}
    for f in sorted(scenario_dir().glob("*.toml")):
        out[f.stem] = load_scenario(f).title
    return out


def scenario_file(name: str) -> Path:
    """The scenario file of ``name``: a bundled scenario's name ('scenario list') or a
    path to a .toml file; a ParameterError that names it when there is none."""
    p = Path(name)
    if p.suffix == ".toml" or len(p.parts) > 1:
        if not p.is_file():
            raise ParameterError(f"scenario file '{name}' does not exist" if not p.exists()
                                 else f"scenario file '{name}' is not a file")
        return p
    f = scenario_dir() / f"{name}.toml"
    if not f.exists():
        import difflib
        names = [g.stem for g in scenario_dir().glob("*.toml")]
        close = difflib.get_close_matches(name, names, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise ParameterError(f"unknown scenario '{name}'{hint}; available: {', '.join(names)}")
    return f


def run_scenario(name: str, out: str | Path | None = None,
                 settings: Mapping[str, Any] | None = None,
                 sweep: SweepOptions | None = None, fmu: str | Path | None = None) -> dict[str, Any]:
    """Run a scenario by name (or path); returns and writes its summary.json."""
    spec = load_scenario(scenario_file(name), settings)
    out = Path(out) if out else Path("out") / spec.name
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    summary = _module(spec.kind).run(spec.params, spec.settings, out,
                                     RunContext(fmu=fmu, sweep=sweep))
    summary["wall_s"] = time.perf_counter() - t0
    summary["settings"] = {k: getattr(spec.settings, k)
                           for k in spec.settings.__dataclass_fields__}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary
