"""CLI: ``towedwheel benchmark-tyres --out DIR`` (the tyre-model benchmark, issue 6)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..params import ParameterError, TyreModelParams, apply_overrides

__all__ = ["register"]


def register(sub) -> None:
    b = sub.add_parser("benchmark-tyres", help="benchmark the reference tyre models on the "
                       "caster wheel (Tables 1-2, (V, L) charts, critical speeds)",
                       description="Run every reference tyre model (stretched string, brush, "
                                   "von Schlippe-Dietrich, straight tangent, Pacejka "
                                   "relaxation, TMeasy) on the caster wheel at Table 1 and "
                                   "Table 2 and over the (V, L) plane; write benchmark.md, "
                                   "benchmark.json and overlay_<set>.png to --out.")
    b.add_argument("--out", required=True, help="output directory")
    b.add_argument("--params", metavar="NAME=FILE", action="append", default=[],
                   help="parameter set (TOML, SI); default table1 and table2 from "
                        "scenarios/params")
    b.add_argument("--models", nargs="+", default=None, help="subset of the models")
    b.add_argument("--grid", type=int, nargs=2, default=(40, 32), metavar=("NV", "NL"),
                   help="(V, L) grid of certified counts (default 40 32)")
    b.add_argument("--workers", type=int, default=1, help="worker processes for the grids")
    b.add_argument("--tm-set", metavar="NAME=VALUE", action="append", default=[],
                   help="TMeasy curve parameters (TyreModelParams), e.g. tm_sM_rel=0.5")
    b.add_argument("--string-nonlinear-t-end", type=float, default=20.0, metavar="S",
                   help="simulated time of the nonlinear stretched string (with and "
                        "without sliding; needs towedwheel.nonlinear); 0 skips it")
    b.add_argument("--quiet", action="store_true")
    b.set_defaults(func=cmd_benchmark)


def cmd_benchmark(args) -> int:
    from .benchmark import BenchmarkConfig, default_param_files, run, write_outputs

    files = {}
    for item in args.params:
        if "=" not in item:
            raise ParameterError(f"--params expects NAME=FILE, got '{item}'")
        k, _, v = item.partition("=")
        files[k.strip()] = Path(v.strip())
    files = files or default_param_files()
    extra = apply_overrides(TyreModelParams(), args.tm_set) if args.tm_set else None
    cfg = BenchmarkConfig(n_V=args.grid[0], n_L=args.grid[1], workers=args.workers,
                          models=args.models, extra=extra,
                          string_nonlinear_t_end=args.string_nonlinear_t_end)
    t0 = time.perf_counter()
    prog = None if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    rows, charts = run(files, cfg, progress=prog)
    wall = time.perf_counter() - t0
    paths = write_outputs(rows, charts, Path(args.out), cfg, wall)
    print(Path(paths["markdown"]).read_text())
    print(f"wrote {paths['json']}, {paths['markdown']}, "
          + ", ".join(str(p) for p in paths["png"]))
    return 0
