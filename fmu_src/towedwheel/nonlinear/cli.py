"""``towedwheel simulate``: run the nonlinear solver, write DIR/result.csv and
DIR/summary.json.

    towedwheel simulate --params FILE|NAME [--set NAME=VALUE ...] [--no-sliding]
        [--scheme fast|reference] [--sliding-rule kinetic|paper] --t-end T
        [--psidot0=X] [--n N] [--dt DT] [--setting NAME=VALUE ...] --out DIR [--plot]
        [--progress|--no-progress]

Defaults are the library's (``SolverOptions``); ``--set`` takes physical parameters by
name (``--set k=1e6``), ``--setting`` the solver's settings (``--setting cfl=0.5
--setting n=200``), applied over the flags of their own.

DIR/result.csv: a ``time`` column (s) and one column per output, named as the FMU names
them (see ``towedwheel.nonlinear.model.OUTPUT_NAMES`` for units and meanings).
DIR/summary.json: amplitude_rad, frequency_hz, q_max_m, growth_rate_per_s,
mean_slip_power_w, energy_residual, wall_s, realtime_factor, run details, the
parameters and the solver options that ran (``options``).  ``--plot``: DIR/result.png.
"""

from __future__ import annotations

import dataclasses
import json
import math
from argparse import Namespace
from pathlib import Path
from typing import Any

import numpy as np

from ..cli_common import (PARAMS_HELP, Given, OutputFolder, ParamsFile, add_progress_arg,
                          add_set_arg, add_settings_arg, refuse_given)
from ..params import ParameterError, TowedWheelParams, apply_overrides, load_params
from .base import MAX_STEPS_PER_S
from .model import OUTPUT_NAMES, UNITS
from .options import SCHEMES, SIGMA_RANGE, SLIDING_RULES, SolverOptions
from .simulate import SimulationResult

_D = SolverOptions()      # the defaults: one per setting, the library's

# runs expected to take longer than this many steps show a progress bar
PROGRESS_STEPS = 200_000


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "simulate", help="simulate the nonlinear towed wheel (sections 2, 4, 5)",
        description="Simulate the towed wheel with the stretched-string tyre and partial "
                    "sliding; write the time series (DIR/result.csv) and a summary "
                    "(DIR/summary.json) into --out DIR.")
    p.add_argument("--params", required=True, metavar="FILE|NAME", action=ParamsFile,
                   help=PARAMS_HELP)
    add_set_arg(p, elsewhere=(("--setting", (SolverOptions,)),), ranges={"sigma": SIGMA_RANGE})
    add_settings_arg(p, (SolverOptions,), "a setting of the solver by name (repeatable), "
                     "over the flags: " + ", ".join(SolverOptions.__dataclass_fields__),
                     elsewhere=(("--set", (TowedWheelParams,)),))
    p.add_argument("--no-sliding", action="store_true",
                   help="switch partial sliding off (pure rolling, mu_s -> infinity)")
    p.add_argument("--scheme", choices=SCHEMES, default=_D.scheme,
                   help=f"time-stepping scheme (default: {_D.scheme})")
    p.add_argument("--sliding-rule", choices=SLIDING_RULES, default=_D.sliding_rule,
                   action=Given,
                   help=f"when a node slides, not with --no-sliding (default: "
                        f"{_D.sliding_rule}; "
                        f"docs/nonlinear_model.md)")
    p.add_argument("--t-end", type=float, required=True, metavar="T",
                   help="simulated time, s")
    p.add_argument("--psidot0", type=float, default=-2.0, metavar="X",
                   help="initial caster angular velocity, rad/s (default -2, Fig. 5)")
    p.add_argument("--psi0", type=float, default=0.0, metavar="X",
                   help="initial caster angle, rad (default 0)")
    p.add_argument("--n", type=int, default=_D.n,
                   help=f"mesh points (default {_D.n}: chosen by the mesh-and-step rule from "
                        f"--accuracy)")
    p.add_argument("--accuracy", type=float, default=_D.accuracy,
                   help=f"relative accuracy asked for (default {_D.accuracy:g}): it chooses "
                        f"n and dt where they are 0, and the error estimate warns above it")
    p.add_argument("--dt", type=float, default=_D.dt,
                   help="fixed internal time step, s (default 0: the step rule)")
    p.add_argument("--out", required=True, metavar="DIR", action=OutputFolder,
                   help="output folder: result.csv (a time column, s, and one column per "
                        "output, SI) and summary.json (amplitude, frequency, energy "
                        "residual, the parameters and solver options that ran); the "
                        "summary is also printed as one line")
    p.add_argument("--refine", type=int, default=0, metavar="K",
                   help="while the run warns (the error estimate above --accuracy, or "
                        "the energy residual above its tolerance), run it again at a finer "
                        "step (or mesh), at most K times, K in [0, 6] (default 0: one "
                        "run); the summary lists every run (docs/nonlinear_model.md, "
                        "refinement)")
    p.add_argument("--plot", action="store_true",
                   help="also plot psi(t), q(x), spectrum: DIR/result.png")
    add_progress_arg(p, default=None, what="progress bar on stderr")
    p.set_defaults(func=run)


def run(args: Namespace) -> int:
    from .simulate import simulate
    if args.no_sliding:                  # nothing slides: the rule would do nothing
        refuse_given(args, ("--sliding-rule",), "applies with sliding; --no-sliding "
                                                "switches sliding off")
    params = load_params(args.params)
    if args.set:
        params = apply_overrides(params, args.set)
    opts = SolverOptions(n=args.n, scheme=args.scheme, sliding=not args.no_sliding,
                         dt=args.dt, sliding_rule=args.sliding_rule, accuracy=args.accuracy)
    if args.setting:                     # --setting cfl=0.5 etc.: over the flags
        opts = apply_overrides(opts, args.setting)
    if not math.isfinite(args.t_end):
        raise ParameterError(f"--t-end = {args.t_end} must be finite")
    # psi0 and psidot0: the library's check (simulate, check_initial), whose message names
    # the range also for inf and nan (a check here said only "--psi0 = inf must be finite")
    from .options import check_refine
    check_refine(args.refine, "--refine")            # before any work
    progress = args.progress
    if progress is None:
        from .solver import make_solver
        dt = make_solver(params, opts).dt
        progress = args.t_end / dt > PROGRESS_STEPS or (
            opts.scheme == "reference" and opts.sliding and args.t_end > 2.0)
    res = simulate(params, opts, t_end=args.t_end,
                   initial=dict(psi0=args.psi0, psidot0=args.psidot0), progress=progress,
                   keep_solver=bool(args.plot), refine=args.refine)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["time"] + list(OUTPUT_NAMES)
    data = np.column_stack([res.time] + [res.outputs[c] for c in OUTPUT_NAMES])
    np.savetxt(out / "result.csv", data, delimiter=",", header=",".join(cols), comments="",
               fmt="%.10g")
    summ = dict(res.summary)
    summ["units"] = {"time": "s", **UNITS}
    summ["params"] = {k: getattr(params, k) for k in params.__dataclass_fields__}
    ran = opts
    if len(summ.get("refinements", [])) > 1:        # the last run's mesh and step
        ran = opts.replace(n=summ["n"], dt=summ["dt_s"])
    summ["options"] = dataclasses.asdict(ran)       # the solver options that ran
    (out / "summary.json").write_text(json.dumps(summ, indent=2) + "\n")
    if args.plot:
        plot_result(res, out / "result.png", params)
    s = res.summary
    est = s["error_estimate"]
    est_txt = (f"error estimate {est['max']:.3g}" if est["max"] is not None
               else f"no error estimate ({est['note']})")
    # frequency_hz and energy_residual are null with a note (docs/outputs.md): printed
    # raw they read "frequency None Hz" and "energy residual 1.0644983713982251e-05"
    freq_txt = (f"frequency {s['frequency_hz']:.6g} Hz" if s["frequency_hz"] is not None
                else f"no frequency ({s.get('frequency_note', 'none')})")
    res_txt = (f"energy residual {s['energy_residual']:.3g}"
               if s["energy_residual"] is not None
               else f"no energy residual ({s.get('energy_residual_note', 'none')})")
    print(f"amplitude {s['amplitude_rad']:.6g} rad, {freq_txt}, "
          f"q_max {s['q_max_m']:.4g} m, {est_txt} (accuracy {s['accuracy']:g}), "
          f"{res_txt}, n = {s['n']}"
          f"{' (the rule)' if s['n_chosen'] else ''}, dt = {s['dt_s']:.4g} s, wall "
          f"{s['wall_s']:.3g} s ({s['realtime_factor']:.4g} x real time)"
          + (f"; {len(s['refinements'])} runs (refine), {s['wall_total_s']:.3g} s in all"
             if len(s.get("refinements", [])) > 1 else ""))
    import sys
    for i, run_ in enumerate(s.get("refinements", [])[:-1]):
        nxt = s["refinements"][i + 1]
        est_i, res_i = run_["error_estimate"], run_["energy_residual"]
        print(f"towedwheel: refine: run {i + 1} (n = {run_['n']}, dt = {run_['dt_s']:.4g} s) "
              f"warned (error estimate "
              f"{'none' if est_i is None else format(est_i, '.3g')}, energy residual "
              f"{'none' if res_i is None else format(res_i, '.3g')}); run {i + 2} at n = "
              f"{nxt['n']}, dt = {nxt['dt_s']:.4g} s", file=sys.stderr)
    if s.get("refine_note"):
        print(f"towedwheel: refine: {s['refine_note']}", file=sys.stderr)
    if s["accuracy_warning"]:
        res_bad = (s["energy_residual"] is not None
                   and s["energy_residual"] > s["energy_tolerance"] > 0)
        why = (f"the error estimate {est['max']:.3g} exceeds accuracy = {s['accuracy']:g}"
               if est["max"] is not None and est["max"] > s["accuracy"] else "")
        if res_bad:
            why += (" and " if why else "") + (
                f"the energy residual {s['energy_residual']:.3g} exceeds energy_tolerance = "
                f"{s['energy_tolerance']:g} of the dissipated energy")
        if why:
            est_bad = est["max"] is not None and est["max"] > s["accuracy"]
            # the splitting's error is first order in the step (docs/nonlinear_model.md,
            # section 5): the step that brings the estimate to half the accuracy at that
            # order (as the core's warning)
            dt_half = 0.5 * s["dt_s"] * s["accuracy"] / est["max"] if est_bad else 0.0
            dt_floor = 1.0 / MAX_STEPS_PER_S
            # a step below the work bound is refused (--dt, the FMUs' dt): not a remedy
            # to name (the trolley castor at V = 0.32: 2.9e-07 s); the mesh is the lever
            # left there, and at V < 1 the one that counts (a step 8x finer raised its
            # estimate from 0.46 to 0.93, the mesh 8x finer at the rule's step to 0.0011)
            below = est_bad and dt_half < dt_floor
            dt_fo = (f"at first order in the step, dt = {dt_half:.2g} s would bring the "
                     f"estimate to half the accuracy"
                     + (f", below the smallest step allowed, {dt_floor:g} s "
                        f"({MAX_STEPS_PER_S:g} steps per simulated second)" if below
                        else "") if est_bad else "")
            if s.get("slip_unresolved_note"):
                hint = (f"{s['slip_unresolved_note']}"
                        + ("; --refine 4 refines the mesh first here" if s["n_chosen"]
                           and opts.dt == 0.0 and not args.refine else ""))
            elif s["n_chosen"] and opts.dt == 0.0:
                hint = (f"{'raise --refine' if args.refine else 're-run with --refine 4'}"
                        f", which refines the step (or the mesh) until the estimate is "
                        f"within the accuracy, or {'raise --n' if below else 'set --dt'}"
                        + (f" ({dt_fo})" if dt_fo else ""))
            elif below:
                hint = (f"raise --n ({dt_fo}); or leave n and dt to the rule (0) with "
                        f"--refine 4")
            else:
                hint = ("lower --dt" + (f" ({dt_fo})" if dt_fo else "")
                        + " or raise --n; or leave n and dt to the rule (0) with --refine 4")
            print(f"towedwheel: warning: {why}: the results are less accurate than asked "
                  f"for; {hint}", file=sys.stderr)
        if s.get("relaxation_capped"):
            print(f"towedwheel: warning: {s['relaxation_capped_note']}", file=sys.stderr)
        if s.get("speed_range_note"):
            print(f"towedwheel: warning: {s['speed_range_note']}", file=sys.stderr)
    if s.get("friction_exceeded"):
        print(f"towedwheel: warning: {s['friction_note']}", file=sys.stderr)
    return 0


def plot_result(res: SimulationResult, path: str | Path,
                params: TowedWheelParams | None = None,
                window: float = 12.0) -> None:
    """psi(t), q(x) at the end with the sliding nodes, and the amplitude spectrum of the
    last ``window`` seconds (same scales as the scenario's fig5.png)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .simulate import amplitude_spectrum, window_frequency
    fig, ax = plt.subplots(3, 1, figsize=(7, 8.5))
    t_end = float(res.time[-1])
    t0 = max(float(res.time[0]), t_end - window)
    ax[0].plot(res.time, res["psi"], "k-", lw=0.6, label="psi(t)")
    ax[0].axvspan(t0, t_end, color="0.9", zorder=0, label=f"last {t_end - t0:g} s: spectrum")
    ax[0].set_xlabel("t [s]"); ax[0].set_ylabel("psi [rad]")
    ax[0].legend(fontsize=7, loc="lower right")
    ax[1].plot(res.x * 1e3, res.q_final * 1e3, "-", color="tab:blue",
               label=f"q(x, t = {t_end:g} s)")
    if res.solver is not None:
        slides = np.asarray(res.solver.get_state()["sliding"], dtype=bool)
        if slides.any():
            ax[1].plot(res.x[slides] * 1e3, res.q_final[slides] * 1e3, "s", ms=3,
                       color="tab:red", label="sliding nodes")
    ax[1].set_xlabel("x [mm] (R at -a, L at +a)"); ax[1].set_ylabel("q [mm]")
    ax[1].legend(fontsize=7)
    sel = res.time >= t0
    f, amp = amplitude_spectrum(res.time[sel], res["psi"][sel])
    ax[2].semilogy(f, amp + 1e-12, color="tab:orange", label="amplitude spectrum of psi")
    fp, note = window_frequency(res.time, res["psi"], window)
    if fp:
        ax[2].axvline(fp, color="tab:red", lw=0.6, ls=":", label=f"peak {fp:.3f} Hz")
    fn = params.f_n if params is not None else None
    if fn:
        ax[2].axvline(fn, color="0.5", ls="--", lw=0.8, label=f"f_n = {fn:.2f} Hz, eq. (8)")
    ax[2].set_xlim(0, 6 * fn if fn else 10.0)
    ax[2].set_xlabel("f [Hz]"); ax[2].set_ylabel("amplitude of psi [rad]")
    ax[2].set_title(f"spectrum of the last {t_end - t0:g} s (Hann window)"
                    + ("" if fp else f": {note}"), fontsize=8)
    ax[2].legend(fontsize=7)
    if params is not None:
        from ..params import to_dimensionless
        d = to_dimensionless(params)
        fig.suptitle(f"V = {d.V:.3g}, L = {d.L:.3g}, Sigma = {d.Sigma:.3g}, "
                     f"zeta = {d.zeta:.3g}, B = {d.B:.3g}; v = {params.v:g} m/s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
