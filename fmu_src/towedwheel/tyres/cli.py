"""CLI: ``towedwheel benchmark-tyres --out DIR`` (the tyre-model benchmark, issue 6)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .. import resources
from ..cli_common import InputFile, OutputFolder
from ..params import ParameterError, apply_overrides
from .params import BenchmarkConfig, TyreModelParams

__all__ = ["register"]

_CFG = BenchmarkConfig()      # the defaults of the options below


def register(sub) -> None:
    b = sub.add_parser("benchmark-tyres", help="benchmark the reference tyre models on the "
                       "caster wheel (Tables 1-2, (V, L) charts, critical speeds)",
                       description="Run every reference tyre model (stretched string, brush, "
                                   "von Schlippe-Dietrich, straight tangent, Pacejka "
                                   "relaxation, TMeasy) on the caster wheel at Table 1 and "
                                   "Table 2 and over the (V, L) plane; write benchmark.md, "
                                   "benchmark.json and overlay_<set>.png to --out.")
    b.add_argument("--out", required=True, action=OutputFolder, help="output directory")
    b.add_argument("--params", metavar="NAME=FILE", action="append", default=[],
                   help="parameter set (TOML, SI) under a row name; FILE may be a bundled "
                        "set's name ('towedwheel params list'); default table1 and table2 "
                        "from scenarios/params")
    b.add_argument("--models", nargs="+", default=None, help="subset of the models")
    b.add_argument("--grid", type=int, nargs=2, default=(_CFG.n_V, _CFG.n_L),
                   metavar=("NV", "NL"), help=f"(V, L) grid of certified counts (default "
                                              f"{_CFG.n_V} {_CFG.n_L})")
    b.add_argument("--workers", type=int, default=_CFG.workers,
                   help="Dask LocalCluster workers for the grids (default 1: in this "
                        "process; 2 on a 2-core machine about halves the grids' time)")
    b.add_argument("--tm-set", metavar="NAME=VALUE", action="append", default=[],
                   help="TMeasy curve parameters (TyreModelParams), e.g. tm_sM_rel=0.5")
    b.add_argument("--string-nonlinear-t-end", type=float,
                   default=_CFG.string_nonlinear_t_end, metavar="S",
                   help="simulated time of the nonlinear stretched string (with and "
                        "without sliding), s; its summary is that of the last 12 s, which "
                        "lie on the settled orbit from 60 s on (default 60); 0 skips it")
    b.add_argument("--fmu", metavar="PATH", default=None, action=InputFile,
                   help="benchmark a tyre given as an FMU (FMI 2.0 co-simulation) with the "
                        "caster-wheel tyre interface (inputs u, v_y, r, psi, y_c, ydot_c; "
                        "outputs F_y, M_z; docs/tyre_models.md) in the caster-wheel harness "
                        "under fmpy, instead of the native models")
    b.add_argument("--fmu-model", metavar="NAME", default=None,
                   help="with --fmu: value of the FMU's String parameter 'model' (the "
                        "TyreModels FMU: stretched_string, brush, von_schlippe, "
                        "straight_tangent, pacejka_relaxation, tmeasy)")
    b.add_argument("--fmu-set", metavar="NAME=VALUE", action="append", default=[],
                   help="with --fmu: start value of another FMU variable")
    b.add_argument("--harness-set", metavar="NAME=VALUE", action="append", default=[],
                   help="with --fmu: harness settings (TyreHarnessParams), e.g. n_comm=40, "
                        "n_scan=12, v_tol=1e-3, nonlinear_t_end=20")
    b.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
    b.set_defaults(func=cmd_benchmark)


def cmd_benchmark(args) -> int:
    from .benchmark import run
    from .pipeline import default_param_files, write_outputs

    files = {}
    for item in args.params:
        if "=" not in item:
            raise ParameterError(f"--params expects NAME=FILE, got '{item}'")
        k, _, v = item.partition("=")
        files[k.strip()] = resources.params_file(v.strip(), f"--params {k.strip()}")
    files = files or default_param_files()
    if args.fmu:
        return _cmd_fmu(args, files)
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


def _fmu_value(text: str):
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def _cmd_fmu(args, files) -> int:
    from .harness import HarnessError, run
    from .params import TyreHarnessParams
    from .pipeline import write_outputs

    start = {}
    for item in args.fmu_set:
        if "=" not in item:
            raise ParameterError(f"--fmu-set expects NAME=VALUE, got '{item}'")
        k, _, v = item.partition("=")
        start[k.strip()] = _fmu_value(v)
    if args.fmu_model:
        start["model"] = args.fmu_model
    hp = apply_overrides(TyreHarnessParams(), args.harness_set)
    t0 = time.perf_counter()
    prog = None if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    try:
        rows = run(Path(args.fmu), files, hp, start, progress=prog)
    except HarnessError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    paths = write_outputs(rows, None, Path(args.out), hp, wall)
    print(Path(paths["markdown"]).read_text())
    print(f"wrote {paths['json']}, {paths['markdown']}")
    return 0
