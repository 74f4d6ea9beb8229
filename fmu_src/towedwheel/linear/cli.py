"""CLI commands of the linear analysis: ``roots``, ``chart``, ``vcr``."""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from argparse import Namespace
from pathlib import Path
from typing import Any

import numpy as np

from ..cli_common import (Given, OutputFolder, add_dimensionless_args, add_params_args,
                          add_progress_arg, check_flags, point_from_args, refuse_given,
                          refuse_set_of)
from ..params import ParameterError

__all__ = ["register"]


#: the chart command's numeric options: flag, default, what
_CHART_NUMBERS = [
    ("Sigma", 2.0, "custom chart: relaxation length / half contact length, sigma/a "
                   "(2: point M)"),
    ("zeta", 0.01, "custom chart: damping ratio of the tyre, eq. (9)"),
    ("B", 0.0, "custom chart: torsional damping b_t/(2 a^3 b)"),
    ("V-max", 1.0, "largest dimensionless speed V = v/(2 a omega_n) on the chart"),
    ("L-min", -1.0, "smallest dimensionless caster length L = l/a (negative: pushed "
                    "wheel)"),
    ("L-max", 300.0, "largest dimensionless caster length L = l/a"),
    ("L-log", 10.0, "logarithmic L axis above this value"),
    ("omega-max", 8 * math.pi, "largest dimensionless frequency scanned for Hopf "
                               "boundaries (imaginary part of lambda, time scaled by "
                               "v/(2a))"),
    ("v-max", 1.2, "fig8a/8b: largest v [m/s]"),
    ("l-max", 1.0, "fig8a: largest l [m]"),
]


def _fmt_default(x: float) -> str:
    return "8 pi" if x == 8 * math.pi else f"{x:g}"


def register(sub: Any) -> None:
    p = sub.add_parser("roots", help="rightmost characteristic roots and n_unstable",
                       description="Rightmost roots of eq. (14) with the certified number "
                                   "of unstable roots. Give a dimensionless point "
                                   "(--V --L --Sigma --zeta --B) or a dimensional one "
                                   "(--params FILE [--set NAME=VALUE ...]).")
    add_dimensionless_args(p)
    add_params_args(p)
    p.add_argument("--count", type=int, default=6,
                   help="how many roots to print, 1 to 50 (default 6)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_roots)

    c = sub.add_parser("chart", help="stability charts (Figs. 2, 3, 4, 8a, 8b)",
                       description="Draw a stability chart as PNG and write its boundary "
                                   "curves and domain counts as CSV.")
    c.add_argument("--figure", default="custom",
                   choices=["fig2", "fig3", "fig4", "fig8a", "fig8b", "custom"],
                   help="paper figure preset, or custom (uses --Sigma --zeta --B)")
    for flag, default, what in _CHART_NUMBERS:
        c.add_argument(f"--{flag}", type=float, default=default, action=Given,
                       help=f"{what} (default {_fmt_default(default)})")
    c.add_argument("--grid", type=int, nargs=2, default=None, metavar=("NV", "NL"),
                   action=Given,
                   help="grid of certified root counts for the domain labels, each 1 to "
                        "1000")
    c.add_argument("--workers", type=int, default=1, action=Given,
                   help="worker processes for the grid of root counts, 1 to 256 (default 1;"
                        " not fig8b)")
    add_params_args(c)
    c.add_argument("--out", default="out/charts", metavar="DIR", action=OutputFolder,
                   help="output folder (default out/charts)")
    add_progress_arg(c, what="a line on stderr per panel or chart")
    c.set_defaults(func=cmd_chart)

    v = sub.add_parser("vcr", help="V_cr(Sigma) of the first long-caster island (Fig. 3)")
    v.add_argument("--sigma-max", type=float, default=20.0,
                   help="largest Sigma = sigma/a of the curve, in [0.05, 1e6] (default 20)")
    v.add_argument("--n", type=int, default=40,
                   help="number of Sigma values, 0 and n - 1 geometrically spaced from "
                        "0.05 up to --sigma-max (default 40, in [2, 1000])")
    v.add_argument("--out", default=None, metavar="DIR", action=OutputFolder,
                   help="output folder for vcr.png and vcr.csv (default: none, print only)")
    v.set_defaults(func=cmd_vcr)


def cmd_roots(args: Namespace) -> int:
    from ..errors import RootListError
    from .roots import RootOnContourError, n_unstable, rightmost

    from .roots import MAX_ROOTS
    check_flags(args, ranges=(("--count", 1, MAX_ROOTS, "the number of roots"),))
    dl, dim = point_from_args(args)
    t0 = time.perf_counter()
    try:
        res = rightmost(dl, min_roots=args.count)
    except RootOnContourError as exc:
        print(f"towedwheel: {exc}", file=sys.stderr)
        return 3
    except RootListError as exc:
        # the listing failed; the certified count of unstable roots is still known
        try:
            nu = f"n_unstable = {n_unstable(dl)} (certified by the argument principle)"
        except RootOnContourError:
            nu = "n_unstable not certified (a root on the imaginary axis)"
        print(f"towedwheel: roots: {exc}; {nu}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    roots = [r for r in res.roots if r.imag >= -1e-12][: args.count]
    scale = dl.V  # dimensionless omega -> multiples of omega_n: omega V
    out: dict[str, Any] = {
        "V": dl.V, "L": dl.L, "Sigma": dl.Sigma, "zeta": dl.zeta, "B": dl.B,
        "rightmost": [res.rightmost.real, res.rightmost.imag],
        "n_unstable": int(res.n_unstable),
        "roots": [[float(r.real), float(abs(r.imag))] for r in roots],
        "omega": [float(abs(r.imag)) for r in roots],
        "omega_over_omega_n": [float(abs(r.imag)) * scale for r in roots],
        "region": f"Re lambda > {res.x0:g} (complete)",
        "wall_s": wall,
    }
    if dim is not None:
        tscale = dim.v / (2 * dim.a)
        out["omega_n_rad_s"] = dim.omega_n
        out["f_n_hz"] = dim.f_n
        out["frequency_hz"] = [float(abs(r.imag)) * tscale / (2 * math.pi) for r in roots]
        out["growth_rate_per_s"] = [float(r.real) * tscale for r in roots]
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"point: V = {dl.V:.6g}, L = {dl.L:.6g}, Sigma = {dl.Sigma:.6g}, "
          f"zeta = {dl.zeta:.6g}, B = {dl.B:.6g}")
    print(f"n_unstable = {res.n_unstable} (certified; conjugate pairs count 2)")
    hdr = "  Re lambda        Im lambda (omega)   omega/omega_n"
    if dim is not None:
        hdr += "   growth [1/s]   f [Hz]"
    print(hdr)
    for i, r in enumerate(roots):
        line = f"  {r.real:+.10f}  {abs(r.imag):.10f}      {abs(r.imag) * scale:.6f}"
        if dim is not None:
            line += (f"       {out['growth_rate_per_s'][i]:+.5f}      "
                     f"{out['frequency_hz'][i]:.5f}")
        print(line)
    print(f"(all roots with {out['region']}; lambda dimensionless, time scaled by v/(2a))")
    return 0


def _write_csv(path: Path, header, rows) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def _write_chart(ch, out: Path, stem: str) -> None:
    from ..plotting.charts import plot_chart_VL, save
    import matplotlib.pyplot as plt

    _write_csv(out / f"{stem}_hopf.csv", ["omega", "V", "L"],
               zip(ch.hopf.omega, ch.hopf.V, ch.hopf.L))
    _write_csv(out / f"{stem}_saddle_node.csv", ["V", "L"], zip(ch.sn_V, ch.sn_L))
    _write_csv(out / f"{stem}_counts.csv", ["V", "L", "n_unstable"],
               [(V, L, ch.counts[i, j]) for i, L in enumerate(ch.grid_L)
                for j, V in enumerate(ch.grid_V)])
    _write_csv(out / f"{stem}_asymptotes.csv", ["V_cr"], [[v] for v in ch.asymptotes_undamped])
    fig, ax = plt.subplots(figsize=(6, 6))
    plot_chart_VL(ch, ax)
    save(fig, out / f"{stem}.png")


def cmd_chart(args: Namespace) -> int:
    from ..parallel import process_mapper

    from ..parallel import MAX_WORKERS
    check_flags(args, ranges=(("--workers", 1, MAX_WORKERS, "worker processes"),))
    _refuse_unused(args)
    with process_mapper(args.workers) as mapper:
        return _chart(args, mapper)


def _rig_params(args: Namespace):
    """The dimensional charts' parameters: --params (default the rig of Table 2, as the
    paper's Figs. 8a, 8b) with --set applied."""
    from ..params import apply_overrides, load_params
    from ..resources import params_dir
    base = load_params(args.params or params_dir() / "table2_rig.toml")
    return apply_overrides(base, args.set) if args.set else base


#: the options that each --figure uses (beyond --out, --progress; --params and --set:
#: fig8a and fig8b); any other of _CHART_NUMBERS, --grid, --workers given is refused
_CUSTOM = ("--Sigma", "--zeta", "--B", "--V-max", "--L-min", "--L-max", "--L-log",
           "--omega-max")
_FIGURE_USES = {
    "custom": (*_CUSTOM, "--grid", "--workers"),
    "fig2": ("--grid", "--workers"), "fig3": ("--grid", "--workers"),
    "fig4": ("--grid", "--workers"),
    "fig8a": ("--v-max", "--l-max", "--grid", "--workers"),
    "fig8b": ("--v-max",),
}


def _refuse_unused(args: Namespace) -> None:
    """An option that the figure does not use is refused in one line naming the figures
    it applies to (a preset's Sigma, zeta, B and view are the paper's: --Sigma with
    --figure fig2 once drew Sigma = 0 without a word)."""
    if args.figure == "fig8a":        # the chart's own axes
        refuse_set_of(args, {"v": "fig8a's x axis is v (--v-max)",
                             "l": "fig8a's y axis is l (--l-max)"})
    elif args.figure == "fig8b":
        refuse_set_of(args, {"v": "fig8b's x axis is v (--v-max)"})
    uses = _FIGURE_USES[args.figure]
    for flag in (*_CUSTOM, "--v-max", "--l-max", "--grid", "--workers"):
        if flag not in uses:
            where = [f for f, u in _FIGURE_USES.items() if flag in u]
            refuse_given(args, (flag,), f"applies to --figure {', '.join(where)}, not to "
                                        f"--figure {args.figure}")


def _chart(args: Namespace, mapper) -> int:
    from .charts import PRESETS, chart_VL, chart_vl
    from .sweeps import rightmost_along_v

    from .charts import check_chart_VL, check_chart_vl, check_grid
    out = Path(args.out)            # made once the arguments are checked
    grid = check_grid(tuple(args.grid), "--grid") if args.grid else None
    written = []
    if args.figure in ("fig2", "fig3", "fig4", "custom"):
        if args.params or args.set:
            # the dimensionless options are the custom chart's only (a preset refuses
            # them: the message named them for fig2, fig3 and fig4 too)
            hint = ("dimensionless: --Sigma, --zeta, --B" if args.figure == "custom" else
                    "the paper's points; another point: --figure custom with --Sigma, "
                    "--zeta, --B")
            raise ParameterError(f"--params and --set apply to the dimensional charts "
                                 f"fig8a and fig8b, not to --figure {args.figure} ({hint})")
        if args.figure == "custom":
            from ..params import DimensionlessParams
            DimensionlessParams(V=1.0, L=1.0, Sigma=args.Sigma, zeta=args.zeta, B=args.B)
            check_chart_VL(args.V_max, (args.L_min, args.L_max), args.L_log,
                           args.omega_max)
            panels = [dict(Sigma=args.Sigma, zeta=args.zeta, B=args.B,
                           omega_max=args.omega_max, V_range=(0.0, args.V_max),
                           L_range=(args.L_min, args.L_max), L_log=args.L_log)]
        else:
            panels = PRESETS[args.figure]
        out.mkdir(parents=True, exist_ok=True)
        for i, kw in enumerate(panels):
            if grid:
                kw = dict(kw, n_grid=grid)
            # progress on stderr: a panel takes 10-35 s (Hopf scans and certified counts)
            if args.progress:
                print(f"chart {args.figure}: panel {i + 1}/{len(panels)} (Sigma = "
                      f"{kw['Sigma']:g}, zeta = {kw['zeta']:g}, B = {kw['B']:g})",
                      file=sys.stderr, flush=True)
            ch = chart_VL(**kw, mapper=mapper)
            stem = f"{args.figure}_{chr(ord('a') + i)}" if len(panels) > 1 else args.figure
            _write_chart(ch, out, stem)
            written.append(out / f"{stem}.png")
    elif args.figure == "fig8a":
        from ..plotting.charts import plot_chart_vl, save
        import matplotlib.pyplot as plt
        base = _rig_params(args)
        check_chart_vl(args.v_max, (0.01, args.l_max))
        out.mkdir(parents=True, exist_ok=True)
        kwl: dict[str, Any] = {"v_range": (0.0, args.v_max), "l_range": (0.01, args.l_max),
                               "mapper": mapper}
        if args.progress:
            print("chart fig8a: Hopf curves and certified counts in the (v, l) plane",
                  file=sys.stderr, flush=True)
        if grid:
            kwl["n_grid"] = grid
        chv = chart_vl(base, **kwl)
        _write_csv(out / "fig8a_hopf.csv", ["v_m_s", "l_m", "omega", "f_hz"],
                   zip(chv.hopf["v"], chv.hopf["l"], chv.hopf["omega"], chv.hopf["f"]))
        e = chv.estimate
        _write_csv(out / "fig8a_estimate_eq17.csv", ["l_m", "v_lo_m_s", "v_hi_m_s"],
                   zip(e["l"], e["v_lo"], e["v_hi"]))
        fig, ax = plt.subplots(figsize=(6, 6))
        plot_chart_vl(chv, ax)
        save(fig, out / "fig8a.png")
        written.append(out / "fig8a.png")
    elif args.figure == "fig8b":
        from ..plotting.charts import plot_rightmost_vs_v, save
        import matplotlib.pyplot as plt
        base = _rig_params(args)
        check_chart_vl(args.v_max, (0.01, 1.0))
        out.mkdir(parents=True, exist_ok=True)
        if args.progress:           # its line as every chart's (fig8b once printed none)
            print(f"chart fig8b: rightmost root of (14) at 120 speeds up to {args.v_max:g} "
                  f"m/s", file=sys.stderr, flush=True)
        v = np.linspace(args.v_max / 120, args.v_max, 120)
        r = rightmost_along_v(base, v)
        _write_csv(out / "fig8b_rightmost.csv",
                   ["v_m_s", "re_lambda", "im_lambda", "re_per_s", "f_hz", "n_unstable"],
                   zip(r["v"], r["re"], r["im"], r["re_per_s"], r["f_hz"], r["n_unstable"]))
        fig, ax = plt.subplots(figsize=(6, 3.5))
        plot_rightmost_vs_v(r["v"], r["re_per_s"], ax)
        # every parameter of (14) on two lines: on one the title ran past the figure's
        # right edge (cut after J_A) and left b and b_t out
        ax.set_title(f"rightmost root at l = {base.l:g} m: a = {base.a:g} m, sigma = "
                     f"{base.sigma:g} m, k = {base.k:g} N/m^2,\nb = {base.b:g} N s/m^2, "
                     f"J_A = {base.J_A:g} kg m^2, b_t = {base.b_t:g} N m s/rad", fontsize=8)
        save(fig, out / "fig8b.png")
        written.append(out / "fig8b.png")
    for w in written:
        print(w)
    return 0


def cmd_vcr(args: Namespace) -> int:
    from .dsubdivision import VCR_MAX_POINTS, VCR_SIGMA_MIN, vcr_first_island, vcr_sigmas

    check_flags(args, finite=("--sigma-max",),
                ranges=(("--sigma-max", VCR_SIGMA_MIN, 1e6, "the largest Sigma"),
                        ("--n", 2, VCR_MAX_POINTS, "the number of Sigma values")))
    S = vcr_sigmas(args.sigma_max, args.n)
    V = vcr_first_island(S)
    print("Sigma      V_cr")
    for s, vv in zip(S, V):
        print(f"{s:8.4f}  {vv:.6f}")
    print(f"(limits: 1/(2 pi) = {1 / (2 * math.pi):.6f} at Sigma = 0, 1/pi = "
          f"{1 / math.pi:.6f} as Sigma -> inf)")
    if args.out:
        from ..plotting.charts import plot_vcr, save
        import matplotlib.pyplot as plt
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        _write_csv(out / "vcr.csv", ["Sigma", "V_cr"], zip(S, V))
        fig, ax = plt.subplots(figsize=(5, 3.8))
        plot_vcr(S, V, ax)
        save(fig, out / "vcr.png")
        print(out / "vcr.png")
    return 0
