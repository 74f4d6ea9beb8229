"""``towedwheel scenario list`` and ``towedwheel scenario run NAME [--out DIR]``."""

from __future__ import annotations

import json

from ..cli_common import InputFile, OutputFolder, add_sweep_args, heartbeat, sweep_from_args
from ..params import parse_override

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("scenario", help="run the paper's scenarios (FMU through fmpy)")
    ss = p.add_subparsers(dest="scenario_cmd", metavar="CMD")
    ss.required = True
    ls = ss.add_parser("list", help="list the scenario files")
    ls.set_defaults(func=cmd_list)
    r = ss.add_parser("run", help="run one scenario")
    r.add_argument("name", help="scenario name (see 'scenario list') or a .toml file")
    r.add_argument("--out", default=None, action=OutputFolder,
                   help="output folder (default out/NAME)")
    r.add_argument("--set", metavar="NAME=VALUE", action="append", default=[],
                   help="override a setting of the scenario file (SI units)")
    r.add_argument("--fmu", default=None, action=InputFile,
                   help="towed-wheel FMU to use: dist/TowedWheelNative.fmu (default, built "
                        "if missing) or dist/TowedWheel.fmu (pythonfmu)")
    add_sweep_args(r)
    r.set_defaults(func=cmd_run)


def cmd_list(args) -> int:
    from . import list_scenarios
    for name, title in list_scenarios().items():
        print(f"{name:20s} {title}")
    return 0


def cmd_run(args) -> int:
    from . import load_scenario, run_scenario, scenario_file
    settings = dict(parse_override(s) for s in args.set)
    load_scenario(scenario_file(args.name), settings)   # a bad name or setting: said first
    sweep = sweep_from_args(args)
    with heartbeat(f"scenario {args.name}", quiet=args.no_progress):
        summary = run_scenario(args.name, args.out, settings=settings, sweep=sweep,
                               fmu=args.fmu)
    print(json.dumps(summary, indent=2, default=float))
    return 0
