"""The fast step's kernel against a lower-bound micro-kernel (issue 25, item 2).

    PYTHONPATH=fmu_src python benchmarks/bench_kernel.py [--reps 5] [--rounds 3]
        [--baseline-src DIR]

ns per node and step of the compiled core (``libtwcore``, as built by setup.py: -O2,
x86-64 baseline, -ffp-contract=off) at point M (Table 1,
``scenarios/params/table1_point_M.toml``) with n = 50, 150, 600, without and with sliding
(the kinetic rule, the Fig. 5 kick psidot(0) = -2 rad/s as in bench_solver.py; with
sliding timed over 6 s of the micro-shimmy orbit after 3 s, without over 0.5-3.5 s of the
growing swing: WINDOWS), each the best of --reps runs of ``FastScheme.run`` (one ctypes
call for all steps).  The time per step is fitted as
a + b n over the three meshes: a is the per-step overhead (the rigid-body step, moment
evaluations, the call), b the cost per node.

The bound: ``benchmarks/bench_kernel_bound.c`` (the same cubic and departure correction,
the stencil offset fixed once per step, a friction clamp, the patch moments), compiled
here with -O3 -march=native -ffp-contract=off and timed in the same run, in each
round beside the trees (the best of all rounds); the ratio is the
core's ns per node and step over the bound's at the same n.

--baseline-src DIR: also time the core of another tree (``DIR`` = its fmu_src, with its
libtwcore built) in a subprocess of this run, for a before/after in one run; the two trees
are timed in turns (``--rounds``, the order alternating) and each keeps its best.

Targets (issue 25): with sliding at n = 150 at most 3x the bound; the per-step overhead
at most 200 ns.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
NS = (50, 150, 600)

_MEASURE = r"""
import json, sys, time
sys.path.insert(0, {src!r})
import towedwheel
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import load_params
p = load_params({params!r})
out = {{"file": towedwheel.__file__}}
# the kernel alone, on the step of issue 18's rule (Courant 1): in a tree with issue 25's
# options, no error estimate beside it and accuracy 0.3 (its terms slack), so that the
# figures compare with the trees before it (the estimate's cost: bench_envelope.py)
extra = ({{"error_estimate": False, "accuracy": 0.3}}
         if "error_estimate" in SolverOptions.__dataclass_fields__ else {{}})
for sl, (warm, window) in (({windows!r})):
    for n in {ns!r}:
        best = 1e30
        for _ in range({reps!r}):
            f = make_solver(p, SolverOptions(n=n, sliding=sl, **extra), psi0=0.0,
                            psidot0=-2.0)
            f.run(max(1, int(round(warm / f.dt))), every=1 << 30)
            k = int(round(window / f.dt))
            t = time.perf_counter()
            f.run(k, every=k)
            best = min(best, (time.perf_counter() - t) / k)
        out[f"{{int(sl)}},{{n}}"] = best * 1e9   # ns per step
print(json.dumps(out))
"""
# (warm-up, timed window) in s of simulated time.  With sliding: the micro-shimmy orbit
# (established after 3 s).  Without: point M is unstable, the kick grows; the window
# ends before the swing is large (psi about 0.1 rad at 3.5 s), where every node departs
# from about the same stencil offset as in normal running.
WINDOWS = ((False, (0.5, 3.0)), (True, (3.0, 6.0)))


def measure(src: str, reps: int) -> dict:
    """ns per step of the core of the tree ``src`` (its fmu_src), at each (sliding, n)."""
    code = _MEASURE.format(src=src, params=str(HERE.parent / "scenarios" / "params"
                                               / "table1_point_M.toml"),
                           ns=NS, windows=WINDOWS, reps=reps)
    env = dict(os.environ, PYTHONPATH=src, OPENBLAS_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=env, check=True)
    return json.loads(r.stdout.splitlines()[-1])


def bound(reps: int, ns=NS) -> dict:
    """ns per node and step of the micro-kernel at the meshes ``ns``: {n: (transport,
    total)}."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise SystemExit("bench_kernel: no C compiler (gcc/cc) for the bound micro-kernel")
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "bound"
        subprocess.run([cc, "-std=c99", "-O3", "-march=native", "-ffp-contract=off",
                        str(HERE / "bench_kernel_bound.c"), "-lm", "-o", str(exe)],
                       check=True)
        best: dict = {}
        for _ in range(max(1, reps // 2)):
            r = subprocess.run([str(exe), *map(str, ns)], capture_output=True, text=True,
                               check=True)
            for line in r.stdout.splitlines():
                n, tr, tot, _ = line.split()
                old = best.get(int(n), (1e30, 1e30))
                best[int(n)] = (min(old[0], float(tr)), min(old[1], float(tot)))
    return best


def fit(ns, t):
    """least squares t = a + b n: (a, b)"""
    m = len(ns)
    sx, sy = sum(ns), sum(t)
    sxx = sum(x * x for x in ns)
    sxy = sum(x * y for x, y in zip(ns, t))
    b = (m * sxy - sx * sy) / (m * sxx - sx * sx)
    return (sy - b * sx) / m, b


def table(tag: str, res: dict, bnd: dict) -> None:
    print(f"\n{tag}  ({res['file']})")
    # also the time per step itself: with sliding the relaxation's cost per node falls
    # with n (a run's bookkeeping is per run), and the fit's a then says little
    print(f"{'sliding':<9}" + "".join(f"{'n = ' + str(n):>12}" for n in NS)
          + f"{'a [ns/step]':>14}{'b [ns/node]':>13}" + "".join(
              f"{'/bound ' + str(n):>12}" for n in NS)
          + "".join(f"{'step ' + str(n) + ' [ns]':>16}" for n in NS))
    for sl in (0, 1):
        t = [res[f"{sl},{n}"] for n in NS]
        a, b = fit(NS, t)
        per = [ti / n for ti, n in zip(t, NS)]
        print(f"{str(bool(sl)):<9}" + "".join(f"{x:>12.2f}" for x in per)
              + f"{a:>14.0f}{b:>13.2f}"
              + "".join(f"{x / bnd[n][1]:>12.2f}" for x, n in zip(per, NS))
              + "".join(f"{ti:>16.0f}" for ti in t))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3,
                    help="the trees are timed in turns, in this many rounds")
    ap.add_argument("--baseline-src", default=None,
                    help="fmu_src folder of another tree (its libtwcore built)")
    args = ap.parse_args(argv)
    runs = [("this tree", str(HERE.parent / "fmu_src"))]
    if args.baseline_src:
        runs.insert(0, ("baseline", str(Path(args.baseline_src).resolve())))
    # the trees and the bound in turns (rounds of a few repetitions each, the order
    # alternating), the best of all rounds: a drift of the machine (a job starting or
    # ending, the clock; this kind of machine moved every figure by up to 40 % within a
    # few minutes) then reaches the trees and the bound alike instead of the one timed last
    rounds = min(args.rounds, args.reps)
    per = -(-args.reps // rounds)
    res: dict = {}
    bnd: dict = {}
    for k in range(rounds):
        for n, (tr, tot) in bound(2 * per).items():
            old_b = bnd.get(n, (1e30, 1e30))
            bnd[n] = (min(old_b[0], tr), min(old_b[1], tot))
        for tag, src in (runs if k % 2 == 0 else runs[::-1]):
            got = measure(src, per)
            old = res.setdefault(tag, got)
            for key, val in got.items():
                if key != "file":
                    old[key] = min(old[key], val)
    print(_common.machine())
    print("ns per node and step at point M (best of %d, in %d rounds of the trees and "
          "the bound in turns), the fit time/step = a + b n; /bound: ratio to the micro-kernel at the "
          "same n" % (per * rounds, rounds))
    print("bound (bench_kernel_bound.c, -O3 -march=native): "
          + ", ".join(f"n = {n}: {bnd[n][1]:.2f} ({bnd[n][0]:.2f} transport)" for n in NS))
    for tag, _ in runs:
        table(tag, res[tag], bnd)
    if args.baseline_src:
        b, h = res["baseline"], res["this tree"]
        print("\nthis tree / baseline (time per step): " + ", ".join(
            f"{'slide' if sl else 'no slide'} n = {n}: {h[f'{sl},{n}'] / b[f'{sl},{n}']:.2f}"
            for sl in (0, 1) for n in NS))
    print("\ntargets: with sliding at n = 150 <= 3x the bound; a <= 200 ns per step")


if __name__ == "__main__":
    main()
