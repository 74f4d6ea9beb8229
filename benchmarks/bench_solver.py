"""Benchmark of the nonlinear solver at point M (Table 1), issue 3.

    PYTHONPATH=fmu_src python benchmarks/bench_solver.py [--convergence] [--ref-window S]

Speed: 60 s of Fig. 5 (psidot(0) = -2 rad/s) with and without sliding for both schemes,
at the solver's defaults (n = 150, kinetic sliding rule), all measured in this run (compilation excluded by a warm-up; wall time of simulate() itself: set-up, steps and
recording of every step's outputs, without the summary's post-processing).  The reference
scheme with sliding is far too slow for 60 s; it is timed on short windows and scaled:
(a) in the micro-shimmy regime (started from the fast scheme's state at t = 48 s), and
(b) in the initial transient (t = 0 ..), where the explicit relaxation is slowest.

--baseline-src DIR: also time the fast scheme of another source tree (an older checkout,
``--baseline-src /path/to/old/fmu_src``) at its own defaults, and this tree at the same
mesh and sliding rule (n = 100, the paper's rule: the cost of the same physics) and at
its defaults, each in a subprocess of this run; ratios against the baseline.

--convergence: amplitude and frequency (last 12 s) at n = 50, 100, 200, 400 with and
without sliding for both schemes (reference with sliding: started on the fast scheme's
orbit at t = 36 s, see tests/test_nonlinear_fig5.py, and run for 24 s with the last 12 s
analysed, at n = 200 for 8 s with the last 4 s, marked [run/window]; not run at n = 400,
where its explicit relaxation is 64 times dearer than at n = 100).  Takes ~15 minutes.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)
import os

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu_src"))

from towedwheel.nonlinear import make_solver, simulate  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import spectral_peak  # noqa: E402
from towedwheel.params import TowedWheelParams

M = TowedWheelParams()
FIG5 = dict(psi0=0.0, psidot0=-2.0)


def timed(fun):
    t = time.perf_counter()
    out = fun()
    return out, time.perf_counter() - t


def warmup():
    for scheme in ("fast", "reference"):
        for sl in (False, True):
            simulate(M, SolverOptions(scheme=scheme, sliding=sl, n=20), t_end=0.01,
                     initial=FIG5)


def ref_window(t_start: float, window: float, n: int = 100, relax_tol: float = 1e-6):
    """Wall time of the reference with sliding over [t_start, t_start + window]."""
    f = make_solver(M, SolverOptions(n=n), **FIG5)
    if t_start > 0:
        f.run(int(round(t_start / f.dt)))
    r = make_solver(M, SolverOptions(scheme="reference", n=n, relax_tol=relax_tol),
                    psi0=f.psi, psidot0=f.psidot, q0=f.q)
    k = int(round(window / r.dt))
    _, wall = timed(lambda: r.run(k, every=k))
    return wall, k * r.dt


def speed_table(ref_win: float, trans_win: float):
    res = {}
    for scheme in ("fast", "reference"):
        for sl in (False, True):
            if scheme == "reference" and sl:
                continue
            out, wall_total = timed(lambda: simulate(M, SolverOptions(scheme=scheme,
                                                                      sliding=sl),
                                                     t_end=60.0, initial=FIG5))
            # simulate()'s own wall time: set-up, stepping and recording of the outputs
            # (the summary's post-processing, FFT and fits, excluded)
            res[(scheme, sl)] = (out.summary["wall_s"], 60.0, out.summary)
    w1, s1 = ref_window(48.0, ref_win)
    w2, s2 = ref_window(0.0, trans_win)
    res[("reference", True)] = (w1 * 60.0 / s1, s1, None)
    res[("reference-transient", True)] = (w2 * 60.0 / s2, s2, None)
    print(f"\nSpeed at M, n = {SolverOptions().n} ({SolverOptions().sliding_rule} rule), 60 s "
          f"simulated (2-core machine, one process)")
    print(f"{'scheme':<22}{'sliding':<9}{'dt [s]':<11}{'wall [s]':<12}{'x real time':<13}"
          f"{'fast/ref':<10}{'note'}")
    for (scheme, sl), (wall, span, summ) in res.items():
        dt = make_solver(M, SolverOptions(scheme=scheme.split("-")[0], sliding=sl)).dt
        fast_wall = res[("fast", sl)][0]
        ratio = "" if scheme == "fast" else f"{wall / fast_wall:.0f}"
        note = "" if span == 60.0 else f"timed over {span:.3g} s, scaled to 60 s"
        if scheme == "reference" and sl:
            note += " (micro-shimmy regime, from t = 48 s)"
        if scheme == "reference-transient":
            note += " (initial transient from t = 0)"
        print(f"{scheme:<22}{str(sl):<9}{dt:<11.3g}{wall:<12.4g}{60.0 / wall:<13.4g}"
              f"{ratio:<10}{note}")
    return res


_BASELINE = """
import sys, json, time
sys.path.insert(0, {src!r})
from towedwheel.nonlinear import simulate
from towedwheel.params import TowedWheelParams
try:
    from towedwheel.nonlinear.options import SolverOptions
except ImportError:  # a baseline tree from before the house move (issue 19)
    from towedwheel.params import SolverOptions
M = TowedWheelParams()
opts = {opts!r}
out = {{}}
for sl in (False, True):
    simulate(M, SolverOptions(sliding=sl, n=20), t_end=0.01, initial=dict(psidot0=-2.0))
    best = min(simulate(M, SolverOptions(sliding=sl, **opts), t_end=60.0,
                        initial=dict(psidot0=-2.0)).summary["wall_s"] for _ in range({reps}))
    out[str(sl)] = best
print(json.dumps(out))
"""


def baseline_table(src: str, reps: int = 3):
    """The fast scheme of this tree against that of ``src``, same machine, same run."""
    import json
    import subprocess
    here = str(Path(__file__).resolve().parents[1] / "fmu_src")
    runs = (("baseline, its defaults", src, {}),
            ("this tree, n = 100, paper rule", here, {"n": 100, "sliding_rule": "paper"}),
            (f"this tree, its defaults (n = {SolverOptions().n}, "
             f"{SolverOptions().sliding_rule})", here, {}))
    res = {}
    for tag, tree, opts in runs:
        env = dict(os.environ, PYTHONPATH=tree)
        r = subprocess.run([sys.executable, "-c",
                            _BASELINE.format(src=tree, reps=reps, opts=opts)],
                           capture_output=True, text=True, env=env, check=True)
        res[tag] = json.loads(r.stdout.splitlines()[-1])
    print(f"\nFast scheme, 60 s at M, best of {reps} (subprocesses of this run)")
    print(f"{'run':<44}{'sliding':<9}{'wall [s]':<11}{'x real time':<13}{'/ baseline':<10}")
    base = res[runs[0][0]]
    for tag, _, _ in runs:
        for sl in ("False", "True"):
            w = res[tag][sl]
            print(f"{tag:<44}{sl:<9}{w:<11.4g}{60.0 / w:<13.4g}{w / base[sl]:<10.2f}")
    print(f"baseline: {src}")
    return res


REF_SLIDING_RUN = {50: (24.0, 12.0), 100: (24.0, 12.0), 200: (8.0, 4.0)}  # (run, window) s


def convergence_table(ns=(50, 100, 200, 400), ref_sliding_max_n=200):
    print("\nConvergence at M (amplitude_rad, frequency_hz over the last 12 s)")
    print(f"{'n':<6}{'fast no-slide':<24}{'ref no-slide':<24}{'fast slide':<24}"
          f"{'ref slide (orbit start)':<24}")
    for n in ns:
        cells = []
        for scheme in ("fast", "reference"):
            r = simulate(M, SolverOptions(scheme=scheme, sliding=False, n=n), t_end=60.0,
                         initial=FIG5)
            cells.append(f"{r.summary['amplitude_rad']:.5f} {r.summary['frequency_hz']:.4f}")
        r = simulate(M, SolverOptions(n=n), t_end=60.0, initial=FIG5)
        cells.append(f"{r.summary['amplitude_rad']:.6f} {r.summary['frequency_hz']:.4f}")
        if n <= ref_sliding_max_n:
            f = make_solver(M, SolverOptions(n=n), **FIG5)
            f.run(int(round(36.0 / f.dt)))
            rr = make_solver(M, SolverOptions(scheme="reference", n=n, relax_tol=1e-4),
                             psi0=f.psi, psidot0=f.psidot, q0=f.q)
            t_run, win = REF_SLIDING_RUN.get(n, (8.0, 4.0))
            rec = rr.run(int(round(t_run / rr.dt)), every=10)
            t = np.arange(1, len(rec) + 1) * 10 * rr.dt
            sel = t >= t[-1] - win
            cells.append(f"{0.5 * np.ptp(rec[sel, 0]):.6f} "
                         f"{spectral_peak(t[sel], rec[sel, 0]):.4f}"
                         + ("" if win == 12.0 else f" [{t_run:g}s/{win:g}s]"))
        else:
            cells.append("(not run)")
        print(f"{n:<6}" + "".join(f"{c:<24}" for c in cells[:3]) + cells[3], flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--ref-window", type=float, default=2.0,
                    help="reference-with-sliding window in the micro-shimmy regime, s")
    ap.add_argument("--transient-window", type=float, default=0.05,
                    help="reference-with-sliding window in the initial transient, s")
    ap.add_argument("--ref-sliding-max-n", type=int, default=200)
    ap.add_argument("--baseline-src", default=None,
                    help="fmu_src folder of another checkout: time its fast scheme too")
    args = ap.parse_args(argv)
    warmup()
    speed_table(args.ref_window, args.transient_window)
    if args.baseline_src:
        baseline_table(args.baseline_src)
    if args.convergence:
        convergence_table(ref_sliding_max_n=args.ref_sliding_max_n)


if __name__ == "__main__":
    main()
