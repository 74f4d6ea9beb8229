"""``towedwheel fold-curve``: the fold of periodic orbits in (v, a second parameter), where
micro-shimmy exists; a thin layer over ``towedwheel.scenarios.micro_shimmy_region``.

    towedwheel fold-curve --params FILE|NAME [--set NAME=VALUE ...] --parameter l
        --from A --to B --points N [--n N] [--meshes 100,150,200,300] --out DIR
        [--workers W | --scheduler ADDRESS | --serial] [--progress|--no-progress]

writes DIR/fold_curve.json ({"parameter": "l", "points": [...]}), DIR/fold_curve.csv and
DIR/fold_curve.png (over the linear chart of Fig. 8a when the parameter is l).
"""

from __future__ import annotations

import json
import sys
from argparse import Namespace
from pathlib import Path
from typing import Any

from ..cli_common import (Given, check_flags, OutputFolder, add_params_args, add_range_args,
                          add_sweep_args, heartbeat, params_from_args, refuse_given,
                          refuse_set_of, sweep_from_args)
from ..nonlinear.options import SIGMA_RANGE
from ..params import ParameterError
from .micro_shimmy_region import MicroShimmyRegionSettings

#: the defaults are the scenario's settings (one default per setting)
_S = MicroShimmyRegionSettings()

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "fold-curve", help="the fold of periodic orbits in (v, a second parameter): where "
                           "micro-shimmy exists (the nonlinear chart in (v, l))",
        description="At each value of --parameter: the branch of periodic orbits in v from "
                    "the stable orbit near the top of the linear island of (14), through "
                    "the fold to the unstable branch's end; the fold at --n and at the "
                    "--meshes, and its mesh limit.  One task per value on a Dask cluster.")
    add_params_args(p, required=True, ranges={"sigma": SIGMA_RANGE})
    p.add_argument("--parameter", default="l", metavar="NAME",
                   help="the second parameter by name (default l, the caster length)")
    add_range_args(p, "first value of the parameter (SI)", "last value of the parameter (SI)")
    p.add_argument("--points", type=int, required=True, metavar="N",
                   help="number of values, evenly spaced from A to B")
    p.add_argument("--n", type=int, default=int(_S.n),
                   help=f"mesh points of the branches (default {int(_S.n)}, the solver's)")
    p.add_argument("--meshes", default=_S.meshes,
                   help=f"meshes of the fold's mesh limit, comma separated (default "
                        f"{_S.meshes}; --n is added)")
    p.add_argument("--max-points", type=int, default=int(_S.max_points),
                   help=f"largest number of continuation points per branch (default "
                        f"{int(_S.max_points)})")
    p.add_argument("--v-max", type=float, default=_S.v_max,
                   help=f"highest speed of the island search by (14), m/s (default "
                        f"{_S.v_max:g})")
    p.add_argument("--chart-grid", type=int, nargs=2, action=Given,
                   default=(int(_S.chart_grid_v), int(_S.chart_grid_l)), metavar=("NV", "NL"),
                   help=f"root-count grid of the Fig. 8a background, with --parameter l "
                        f"(default {int(_S.chart_grid_v)} {int(_S.chart_grid_l)})")
    p.add_argument("--out", required=True, metavar="DIR", action=OutputFolder,
                   help="output folder")
    add_sweep_args(p)
    p.set_defaults(func=run)


def run(args: Namespace) -> int:
    import numpy as np

    from .micro_shimmy_region import (check_values, fold_curve, parse_meshes, region_chart,
                                      write_fold_curve)
    check_flags(args, finite=("--from", "--to", "--v-max"),
                ranges=(("--points", 2, 200, ""), ("--n", 10, 2000, "mesh points"),
                        ("--max-points", 3, 10000, ""), ("--v-max", 0.01, 100, "m/s"),
                        ("--chart-grid", 4, 1000, "each")))
    if args.parameter != "l":          # no Fig. 8a background: the grid would do nothing
        refuse_given(args, ("--chart-grid",), f"applies to --parameter l (the Fig. 8a "
                                              f"background in (v, l)), not to --parameter "
                                              f"{args.parameter}")
    meshes = parse_meshes(args.meshes, args.n)
    refuse_set_of(args, {"v": "every branch is continued in v from the linear island of "
                              "(14)",
                         args.parameter: f"{args.parameter} is --parameter, its values "
                                         f"--from, --to and --points"})
    base = params_from_args(args)
    check_values(base, args.parameter, (args.p_from, args.p_to))
    if not args.p_from < args.p_to:
        raise ParameterError(f"--from = {args.p_from:g} and --to = {args.p_to:g} of "
                             f"--parameter {args.parameter!r}: --from must be below --to")
    sweep = sweep_from_args(args)
    values = np.linspace(args.p_from, args.p_to, args.points)
    out = Path(args.out)
    with heartbeat("fold-curve", quiet=not args.progress):
        curve = fold_curve(base, args.parameter, values, n=args.n, meshes=meshes,
                           v_max=args.v_max, max_points=args.max_points, sweep=sweep,
                           cache=out / "cache")
        chart = None
        if args.parameter == "l":
            chart = region_chart(base, curve, args.chart_grid, sweep)
        summary = write_fold_curve(out, curve, chart)
    print(json.dumps(summary, default=float))
    print(f"fold curve: {out / 'fold_curve.json'}", file=sys.stderr)
    return 0
