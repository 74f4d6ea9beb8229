"""CLI: ``towedwheel benchmark-tyres --out DIR`` (the tyre-model benchmark, issue 6)."""

from __future__ import annotations

import sys
import time
from argparse import Namespace
from pathlib import Path
from typing import Any

from ..cli_common import (PARAMS_HELP, Given, InputFmu, OutputFolder, ParamsFile,
                          add_progress_arg, add_set_arg, add_settings_arg, refuse_given)
from ..params import ParameterError, apply_overrides
from .params import BenchmarkConfig, TyreHarnessParams, TyreModelParams

__all__ = ["register"]

_CFG = BenchmarkConfig()      # the defaults of the options below


#: the help of the two NAME=VALUE flags (physical parameters; the harness's settings)
_SET_HELP = ("a physical parameter of the reference tyre models (TyreModelParams: TMeasy's "
             "curve), e.g. tm_sM_rel=0.5; repeatable")
_SETTING_HELP = ("with --fmu: a setting of the harness (TyreHarnessParams), e.g. n_comm=40, "
                 "n_scan=12, v_tol=1e-3, nonlinear_t_end=20; repeatable")


def register(sub: Any) -> None:
    b = sub.add_parser("benchmark-tyres", help="benchmark the reference tyre models on the "
                       "caster wheel (Tables 1-2, (V, L) charts, critical speeds)",
                       description="Run every reference tyre model (stretched string, brush, "
                                   "von Schlippe-Dietrich, straight tangent, Pacejka "
                                   "relaxation, TMeasy) on the caster wheel at Table 1 and "
                                   "Table 2 and over the (V, L) plane; write benchmark.md, "
                                   "benchmark.json, overlay_<set>.png, dimensional_<set>.png "
                                   "and benchmark_config.json to --out (with --fmu: "
                                   "benchmark.md and benchmark.json).")
    b.add_argument("--out", required=True, metavar="DIR", action=OutputFolder,
                   help="output folder")
    b.add_argument("--params", metavar="FILE|NAME", action=_ParamsFiles, default=None,
                   help=PARAMS_HELP + "; repeatable: one row per set, named by the file's "
                        "stem (default table1 = table1_point_M and table2 = table2_rig)")
    b.add_argument("--models", nargs="+", default=None, action=Given,
                   help="subset of the models (not with --fmu)")
    b.add_argument("--grid", type=int, nargs=2, default=(_CFG.n_V, _CFG.n_L), action=Given,
                   metavar=("NV", "NL"), help=f"(V, L) grid of certified counts (default "
                                              f"{_CFG.n_V} {_CFG.n_L}; not with --fmu)")
    b.add_argument("--workers", type=int, default=_CFG.workers, action=Given,
                   help="not with --fmu: Dask LocalCluster workers for the grids "
                        "(default 1: in this process; 2 on a 2-core machine about halves "
                        "the grids' time)")
    add_set_arg(b, (TyreModelParams,), _SET_HELP, elsewhere=(("--setting", (TyreHarnessParams,)),))
    b.add_argument("--string-nonlinear-t-end", type=float, action=Given,
                   default=_CFG.string_nonlinear_t_end, metavar="S",
                   help="not with --fmu (there: --setting nonlinear_t_end=S): simulated "
                        "time of the nonlinear stretched string (with and without "
                        "sliding), s; its summary is that of the last 12 s, which lie on "
                        "the settled orbit from 60 s on (default 60); 0 skips it")
    b.add_argument("--fmu", metavar="PATH", default=None, action=InputFmu,
                   help="benchmark a tyre given as an FMU (FMI 2.0 co-simulation) with the "
                        "caster-wheel tyre interface (inputs u, v_y, r, psi, y_c, ydot_c; "
                        "outputs F_y, M_z; docs/tyre_models.md) in the caster-wheel harness "
                        "under fmpy, instead of the native models")
    b.add_argument("--fmu-model", metavar="NAME", default=None,
                   help="with --fmu: value of the FMU's String parameter 'model' (the "
                        "TyreModels FMU: stretched_string, brush, von_schlippe, "
                        "straight_tangent, pacejka_relaxation, tmeasy)")
    b.add_argument("--start", metavar="NAME=VALUE", action="append", default=[],
                   help="with --fmu: the start value of another variable of the FMU "
                        "(repeatable)")
    add_settings_arg(b, (TyreHarnessParams,), _SETTING_HELP,
                     elsewhere=(("--set", (TyreModelParams,)),))
    add_progress_arg(b, what="progress messages on stderr")
    b.set_defaults(func=cmd_benchmark)


class _ParamsFiles(ParamsFile):
    """Repeatable ``--params FILE|NAME``: a list of checked paths."""

    def __call__(self, parser: Any, namespace: Any, values: Any,
                 option_string: str | None = None) -> None:
        path = type(self).check(values, option_string or self.noun)
        setattr(namespace, self.dest, list(getattr(namespace, self.dest, None) or [])
                + [path])


def _row_names(paths) -> dict:
    """{row name: file}: the file's stem, but table1/table2 for the two default files
    (the names the benchmark's rig rows and outputs use), so that giving them is as
    leaving them out."""
    from .pipeline import default_param_files
    try:
        short = {f.name: k for k, f in default_param_files().items()}
    except ParameterError:
        short = {}
    files = {}
    for path in paths:
        name = short.get(path.name, path.stem)
        if name in files:
            raise ParameterError(f"--params {path}: a second set named '{name}' (each row "
                                 f"is named by its file's stem)")
        files[name] = path
    return files


def cmd_benchmark(args: Namespace) -> int:
    from .benchmark import run
    from .pipeline import default_param_files, write_outputs

    files = _row_names(args.params) if args.params else default_param_files()
    if not args.fmu and (args.setting or args.start or args.fmu_model):
        flag = "--setting" if args.setting else "--start" if args.start else "--fmu-model"
        raise ParameterError(f"{flag} applies to a tyre FMU: give it with --fmu PATH")
    if args.fmu and args.set:
        raise ParameterError("--set sets the reference models' parameters "
                             "(TyreModelParams); a tyre FMU's are --start NAME=VALUE")
    if args.fmu:
        # the native models' options do nothing to a tyre FMU's run: refused, not ignored
        refuse_given(args, ("--models",), "selects native models; a tyre FMU runs its own "
                                          "model (--fmu-model NAME for the TyreModels FMU)")
        for flag in ("--grid", "--workers"):
            refuse_given(args, (flag,), "applies to the native models' (V, L) charts, not "
                                        "to --fmu (the harness's settings: --setting "
                                        "NAME=VALUE)")
        refuse_given(args, ("--string-nonlinear-t-end",),
                     "applies to the native stretched string; with --fmu the harness's "
                     "limit-cycle run is --setting nonlinear_t_end=S")
        return _cmd_fmu(args, files)
    extra = apply_overrides(TyreModelParams(), args.set) if args.set else None
    cfg = BenchmarkConfig(n_V=args.grid[0], n_L=args.grid[1], workers=args.workers,
                          models=args.models, extra=extra,
                          string_nonlinear_t_end=args.string_nonlinear_t_end)
    t0 = time.perf_counter()
    prog = None if not args.progress else (lambda s: print(s, file=sys.stderr, flush=True))
    rows, charts = run(files, cfg, progress=prog)
    wall = time.perf_counter() - t0
    paths = write_outputs(rows, charts, Path(args.out), cfg, wall)
    print(Path(paths["markdown"]).read_text())
    # every file written (benchmark_config.json was left out of this line before the
    # twenty-second session)
    print(f"wrote {paths['json']}, {paths['markdown']}, {paths['config']}, "
          + ", ".join(str(p) for p in paths["png"]))
    return 0


def _fmu_value(text: str) -> str:
    """The text of ``--start NAME=VALUE``, stripped and not converted: the harness
    converts it to the FMU variable's declared type (harness._as_type), so a String
    variable gets the text as typed ('1e3' stays '1e3', '3' stays '3') and a Real, an
    Integer or a Boolean its value."""
    return text.strip()


def _cmd_fmu(args: Namespace, files) -> int:
    from .harness import HarnessError, run
    from .pipeline import write_outputs

    start = {}
    for item in args.start:
        if "=" not in item:
            raise ParameterError(f"--start expects NAME=VALUE, got '{item}'")
        k, _, v = item.partition("=")
        if not k.strip():            # '=1' was "has no variable(s) " (an empty name)
            raise ParameterError(f"--start expects NAME=VALUE, got '{item}'")
        start[k.strip()] = _fmu_value(v)
    if args.fmu_model:
        start["model"] = args.fmu_model
    hp = apply_overrides(TyreHarnessParams(), args.setting or {})
    t0 = time.perf_counter()
    prog = None if not args.progress else (lambda s: print(s, file=sys.stderr, flush=True))
    try:
        rows = run(Path(args.fmu), files, hp, start, progress=prog)
    except HarnessError as exc:
        print(f"towedwheel: harness error: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    paths = write_outputs(rows, None, Path(args.out), hp, wall)
    print(Path(paths["markdown"]).read_text())
    print(f"wrote {paths['json']}, {paths['markdown']}")
    return 0
