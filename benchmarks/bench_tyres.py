"""Benchmark of the tyre-model benchmark (issue 6): time per model, ratios to the string.

Prints two tables measured in the same run:

1. linear stability at one point (rightmost root + certified n_unstable at Table 2,
   v = 0.6 m/s) for each model, and the ratio to the exact stretched string's
   evaluation (eq. (14), ``towedwheel.linear``) -- the baseline;
2. the whole benchmark (both parameter sets, all models) at the default resolution
   (or --quick), the wall time of each model's rows and its ratio to the string's rows.

    PYTHONPATH=fmu_src python benchmarks/bench_tyres.py [--quick] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

from towedwheel.params import load_params, to_dimensionless  # noqa: E402
from towedwheel.tyres import MODELS, analysis  # noqa: E402
from towedwheel.tyres.benchmark import BenchmarkConfig, run  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def timeit(fn, reps: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t0) / reps


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small grids")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--reps", type=int, default=20)
    args = ap.parse_args()

    p = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml").replace(v=0.6)
    d = to_dimensionless(p)
    print("## Linear stability at one point (Table 2, v = 0.6 m/s): rightmost root + "
          "certified n_unstable")
    print()
    print("| model | time [ms] | ratio to stretched string | n_unstable | rightmost root |")
    print("|---|---|---|---|---|")
    times = {}
    for m in MODELS:
        f = lambda m=m: analysis.rightmost(m, d.V, d.L, d.Sigma, d.zeta, d.B)
        times[m] = timeit(f, args.reps)
        lr = f()
        print(f"| {m} | {1e3 * times[m]:.3f} | {times[m] / times['stretched_string']:.3f} | "
              f"{lr.n_unstable} | {lr.rightmost:.6g} |")
    print()
    cfg = (BenchmarkConfig(n_V=16, n_L=12, n_L_hopf=40, n_V_line=80, workers=args.workers)
           if args.quick else BenchmarkConfig(workers=args.workers))
    t0 = time.perf_counter()
    rows, _ = run(None, cfg)
    wall = time.perf_counter() - t0
    print(f"## Whole benchmark ({'quick' if args.quick else 'default'} resolution: grid "
          f"{cfg.n_V} x {cfg.n_L}, point models x{cfg.point_refine}; {args.workers} "
          f"worker(s)): {wall:.1f} s")
    print()
    print("| model | rows wall [s] (table1 + table2) | ratio to stretched string |")
    print("|---|---|---|")
    per = {}
    for r in rows:
        per[r["model"]] = per.get(r["model"], 0.0) + r["wall_s"]
    for m, t in per.items():
        print(f"| {m} | {t:.2f} | {t / per['stretched_string']:.3f} |")


if __name__ == "__main__":
    main()
