"""``towedwheel scenario list`` and ``towedwheel scenario run NAME [--out DIR]
[--setting NAME=VALUE ...]``."""

from __future__ import annotations

import argparse
import json
from argparse import Namespace
from typing import Any

from ..cli_common import (InputFmu, OutputFolder, add_settings_arg, add_sweep_args, heartbeat,
                          sweep_from_args)

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser("scenario", help="run the paper's scenarios (FMU through fmpy)")
    ss = p.add_subparsers(dest="scenario_cmd", metavar="CMD")
    ss.required = True
    ls = ss.add_parser("list", help="list the scenario files")
    ls.set_defaults(func=cmd_list)
    r = ss.add_parser("run", help="run one scenario")
    r.add_argument("name", help="scenario name (see 'scenario list') or a .toml file")
    r.add_argument("--out", default=None, metavar="DIR", action=OutputFolder,
                   help="output folder (default out/NAME)")
    add_settings_arg(r, (), "a setting of the scenario, over its file's [settings] (SI "
                            "units; repeatable); the names: the scenario file")
    r.add_argument("--fmu", default=None, action=InputFmu,
                   help="towed-wheel FMU to use: dist/TowedWheelNative.fmu (default, built "
                        "if missing) or dist/TowedWheel.fmu (pythonfmu)")
    r.add_argument("--set", action=_NoParameters, help=argparse.SUPPRESS)
    add_sweep_args(r)
    r.set_defaults(func=cmd_run)


class _NoParameters(argparse.Action):
    """``scenario run --set``: refused with the way to do it (the wheel's parameters are
    the scenario file's; a setting is ``--setting``)."""

    def __call__(self, parser: Any, namespace: Any, values: Any,
                 option_string: str | None = None):
        from ..params import ParameterError
        raise ParameterError(
            f"--set {values}: scenario run takes no physical parameters (they are the "
            f"scenario file's: [scenario] params and [overrides]); a setting of the "
            f"scenario is --setting NAME=VALUE")


def cmd_list(args: Namespace) -> int:
    from . import list_scenarios
    for name, title in list_scenarios().items():
        print(f"{name:20s} {title}")
    return 0


def _refuse_unused(args: Namespace, spec: Any) -> None:
    """--fmu for a scenario that runs no FMU, --workers/--scheduler/--serial for one
    without a Dask sweep: one line naming the option and the scenarios it applies to
    (they were ignored without a word)."""
    from . import USES_FMU, USES_SWEEP, list_scenarios, load_scenario, scenario_file
    from ..params import ParameterError

    def names(kinds: frozenset[str]) -> str:
        return ", ".join(n for n in list_scenarios()
                         if load_scenario(scenario_file(n)).kind in kinds)
    if args.fmu and spec.kind not in USES_FMU:
        raise ParameterError(f"--fmu: scenario '{spec.name}' runs no towed-wheel FMU "
                             f"(--fmu applies to {names(USES_FMU)})")
    if spec.kind not in USES_SWEEP:
        given: set[str] = getattr(args, "_given", set())
        for flag, on in (("--workers", "workers" in given),
                         ("--scheduler", args.scheduler is not None),
                         ("--serial", args.serial)):
            if on:
                raise ParameterError(f"{flag}: scenario '{spec.name}' runs no Dask sweep "
                                     f"({flag} applies to {names(USES_SWEEP)})")


def cmd_run(args: Namespace) -> int:
    from . import load_scenario, run_scenario, scenario_file
    from ..params import ParameterError
    settings = args.setting or {}
    path = scenario_file(args.name)                     # a bad name or setting: said first
    spec = load_scenario(path)
    try:
        load_scenario(path, settings)
    except ParameterError as exc:
        raise ParameterError(f"--setting of scenario '{spec.name}': {exc}") from None
    _refuse_unused(args, spec)
    sweep = sweep_from_args(args)
    with heartbeat(f"scenario {args.name}", quiet=not args.progress):
        summary = run_scenario(args.name, args.out, settings=settings, sweep=sweep,
                               fmu=args.fmu)
    print(json.dumps(summary, indent=2, default=float))
    return 0
