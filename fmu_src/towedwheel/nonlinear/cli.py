"""``towedwheel simulate``: run the nonlinear solver, write RESULT.csv and SUMMARY.json.

    towedwheel simulate --params FILE [--set NAME=VALUE ...] [--no-sliding]
        [--scheme fast|reference] --t-end T [--psidot0 X] --out RESULT.csv
        [--summary SUMMARY.json] [--plot FIG.png]

RESULT.csv: a ``time`` column (s) and one column per output, named as the FMU names
them (see ``towedwheel.nonlinear.model.OUTPUT_NAMES`` for units and meanings).
SUMMARY.json: amplitude_rad, frequency_hz, q_max_m, growth_rate_per_s,
mean_slip_power_w, energy_residual, wall_s, realtime_factor, and run details.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from ..params import SCHEMES, ParameterError, SolverOptions, apply_overrides, load_params
from .model import OUTPUT_NAMES, UNITS

# runs expected to take longer than this many steps show a progress bar
PROGRESS_STEPS = 200_000


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate", help="simulate the nonlinear towed wheel (sections 2, 4, 5)",
        description="Simulate the towed wheel with the stretched-string tyre and partial "
                    "sliding; write the time series (CSV) and a summary (JSON).")
    p.add_argument("--params", required=True, metavar="FILE",
                   help="parameter file (TOML, SI units)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter (SI units); repeatable")
    p.add_argument("--no-sliding", action="store_true",
                   help="switch partial sliding off (pure rolling, mu_s -> infinity)")
    p.add_argument("--scheme", choices=SCHEMES, default="fast",
                   help="time-stepping scheme (default: fast)")
    p.add_argument("--t-end", type=float, required=True, metavar="T",
                   help="simulated time, s")
    p.add_argument("--psidot0", type=float, default=-2.0, metavar="X",
                   help="initial caster angular velocity, rad/s (default -2, Fig. 5)")
    p.add_argument("--psi0", type=float, default=0.0, metavar="X",
                   help="initial caster angle, rad (default 0)")
    p.add_argument("--n", type=int, default=100, help="mesh points (default 100)")
    p.add_argument("--dt", type=float, default=0.0,
                   help="time step override, s (default: the scheme's)")
    p.add_argument("--out", required=True, metavar="RESULT.csv",
                   help="time series: a time column (s) and one column per output (SI)")
    p.add_argument("--summary", default=None, metavar="SUMMARY.json",
                   help="also write the summary (amplitude, frequency, energy residual, "
                        "...) as JSON; it is printed as one line in any case")
    p.add_argument("--plot", metavar="FIG.png", help="also plot psi(t), q(x), spectrum")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: on for long runs)")
    p.set_defaults(func=run)


def run(args) -> int:
    from .simulate import simulate
    params = load_params(args.params)
    if args.set:
        params = apply_overrides(params, args.set)
    opts = SolverOptions(n=args.n, scheme=args.scheme, sliding=not args.no_sliding,
                         dt=args.dt)
    for name in ("t_end", "psidot0", "psi0"):
        val = getattr(args, name)
        if not math.isfinite(val):
            raise ParameterError(f"--{name.replace('_', '-')} = {val} must be finite")
    progress = args.progress
    if progress is None:
        from .solver import make_solver
        dt = make_solver(params, opts).dt
        progress = args.t_end / dt > PROGRESS_STEPS or (
            opts.scheme == "reference" and opts.sliding and args.t_end > 2.0)
    res = simulate(params, opts, t_end=args.t_end,
                   initial=dict(psi0=args.psi0, psidot0=args.psidot0), progress=progress)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cols = ["time"] + list(OUTPUT_NAMES)
    data = np.column_stack([res.time] + [res.outputs[c] for c in OUTPUT_NAMES])
    np.savetxt(out, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    summ = dict(res.summary)
    summ["units"] = {"time": "s", **UNITS}
    summ["params"] = {k: getattr(params, k) for k in params.__dataclass_fields__}
    if args.summary:
        sp = Path(args.summary)
        sp.parent.mkdir(parents=True, exist_ok=True)
        sp.write_text(json.dumps(summ, indent=2) + "\n")
    if args.plot:
        plot_result(res, args.plot)
    s = res.summary
    print(f"amplitude {s['amplitude_rad']:.6g} rad, frequency {s['frequency_hz']} Hz, "
          f"q_max {s['q_max_m']:.4g} m, energy residual {s['energy_residual']}, "
          f"wall {s['wall_s']:.3g} s ({s['realtime_factor']:.4g} x real time)")
    return 0


def plot_result(res, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .simulate import spectral_peak
    fig, ax = plt.subplots(3, 1, figsize=(7, 8))
    ax[0].plot(res.time, res["psi"], lw=0.6)
    ax[0].set_xlabel("t [s]"); ax[0].set_ylabel("psi [rad]")
    ax[1].plot(res.x * 1e3, res.q_final * 1e3)
    ax[1].set_xlabel("x [mm]"); ax[1].set_ylabel("q(x, t_end) [mm]")
    sel = res.time >= res.time[-1] - 12.0
    t, y = res.time[sel], res["psi"][sel]
    dt = (t[-1] - t[0]) / max(len(t) - 1, 1)
    spec = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(len(y))))
    f = np.fft.rfftfreq(len(y), dt)
    ax[2].semilogy(f, spec + 1e-30)
    ax[2].set_xlim(0, 10); ax[2].set_xlabel("f [Hz]"); ax[2].set_ylabel("|PSI(f)|")
    fp = spectral_peak(t, y)
    if fp:
        ax[2].axvline(fp, color="r", lw=0.5)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
