"""Scenarios: how users meet the project. Each runs the FMU through fmpy (or, for the
charts, the linear analysis), reproduces a piece of the paper and writes result CSVs, PNG
figures and ``summary.json`` into its output folder.

Scenario files live in the project's ``scenarios/`` folder (TOML, validated by
``towedwheel.params.load_scenario``); ``run_scenario(name)`` is what the CLI and the
tests call.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Mapping

from ..params import ParameterError, load_scenario
from ..sweep import SweepOptions
from .fmu_runner import repo_root

__all__ = ["scenario_dir", "list_scenarios", "run_scenario", "RUNNERS"]


def _runners():
    from . import (bifurcation, charts_scenario, fmu_vs_native, hitch, micro_shimmy,
                   rig_sweep, vehicle, vehicle_turn)
    return {"micro_shimmy": micro_shimmy.run, "rig_speed_sweep": rig_sweep.run,
            "rig_bifurcation": bifurcation.run,
            "stability_charts": charts_scenario.run, "hitch_excitation": hitch.run,
            "fmu_vs_native": fmu_vs_native.run, "vehicle_lane_change": vehicle.run,
            "vehicle_turn": vehicle_turn.run}


RUNNERS = _runners


def scenario_dir() -> Path:
    return repo_root() / "scenarios"


def list_scenarios() -> dict[str, str]:
    """{name: title} of the scenario files."""
    out = {}
    for f in sorted(scenario_dir().glob("*.toml")):
        out[f.stem] = load_scenario(f).title
    return out


def _resolve(name: str) -> Path:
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
                 sweep: SweepOptions | None = None, fmu: str | Path | None = None) -> dict:
    """Run a scenario by name (or path); returns and writes its summary.json."""
    spec = load_scenario(_resolve(name), settings)
    out = Path(out) if out else Path("out") / spec.name
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    summary = RUNNERS()[spec.kind](spec.params, spec.settings, out, fmu=fmu, sweep=sweep)
    summary["wall_s"] = time.perf_counter() - t0
    summary["settings"] = {k: getattr(spec.settings, k)
                           for k in spec.settings.__dataclass_fields__}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary
