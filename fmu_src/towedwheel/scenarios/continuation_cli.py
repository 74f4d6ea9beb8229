"""``towedwheel continuation``: the branch of periodic orbits (Fig. 8c) by shooting and
pseudo-arclength continuation, a thin layer over ``towedwheel.scenarios.bifurcation``.

    towedwheel continuation --params FILE|NAME [--set NAME=VALUE ...] --from A --to B
        --out DIR [--parameter NAME] [--n N] [--progress|--no-progress]

writes DIR/branch.json (hopf_v, fold_v, points: v, amplitude_rad, period_s,
mean_slip_power_w, stable, multipliers, ...), DIR/branch.csv and DIR/fig8c.png.
"""

from __future__ import annotations

import json
import sys
from argparse import Namespace
from pathlib import Path
from typing import Any

from ..cli_common import (check_flags, OutputFolder, add_params_args, add_progress_arg, add_range_args,
                          params_from_args, refuse_set_of)
from ..nonlinear.options import PERIODIC_N, SIGMA_RANGE

__all__ = ["register"]

HELP = ("periodic orbits by shooting and pseudo-arclength continuation: the bifurcation "
        "diagram of Fig. 8c")
DESCRIPTION = ("Start on the stable small orbit at --from (found by simulation), follow the "
               "branch of periodic orbits toward --to through the fold and back along the "
               "unstable branch; write branch.json, branch.csv and fig8c.png into --out.")


def register(sub: Any) -> None:
    p = sub.add_parser("continuation", help=HELP, description=DESCRIPTION)
    add_params_args(p, required=True, ranges={"sigma": SIGMA_RANGE})
    add_range_args(p, "start value of the continuation parameter (SI; a speed in m/s for "
                      "the default --parameter v), where a stable orbit exists",
                   "the other end of the parameter range (SI)")
    p.add_argument("--parameter", default="v", metavar="NAME",
                   help="the continuation parameter (any parameter by name, e.g. l for a "
                        "(v, l) picture; default v)")
    p.add_argument("--n", type=int, default=PERIODIC_N,
                   help=f"mesh points (default {PERIODIC_N}, the solver's)")
    p.add_argument("--max-points", type=int, default=80,
                   help="largest number of continuation points (default 80)")
    p.add_argument("--out", required=True, metavar="DIR", action=OutputFolder,
                   help="output folder")
    add_progress_arg(p, what="a line on stderr per continuation point")
    p.set_defaults(func=run)


def run(args: Namespace) -> int:
    from .bifurcation import compute_branch, write_branch
    check_flags(args, finite=("--from", "--to"),
                ranges=(("--n", 10, 2000, "mesh points"), ("--max-points", 3, 10000, "")))
    refuse_set_of(args, {args.parameter: f"{args.parameter} is the continuation parameter "
                                         f"(--parameter), its range --from and --to"})
    base = params_from_args(args)

    def progress(pt) -> None:
        o = pt.orbit
        print(f"  {args.parameter} = {pt.p:.5f}  amplitude {o.amplitude_rad:.5f} rad  "
              f"{'stable' if o.stable else 'unstable'}", file=sys.stderr, flush=True)

    branch = compute_branch(base, parameter=args.parameter, p_from=args.p_from,
                            p_to=args.p_to, n=args.n, max_points=args.max_points,
                            progress=progress if args.progress else None)
    summary = write_branch(Path(args.out), branch)
    print(json.dumps(summary, default=float))
    return 0
