"""Parallel efficiency of the rig speed sweep on Dask: 2 workers against 1, same run.

    python benchmarks/bench_sweep.py [--n-speeds 40] [--t-end 120]

Each configuration runs the whole sweep (every speed from a tiny and a large
disturbance, plus the up- and down-sweeps) with a fresh cache. Parallel efficiency =
T(1 worker) / (2 T(2 workers)). The FMU is built and its numba cache warmed first, so
neither configuration pays the compilation.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import shutil
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from towedwheel.scenarios import run_scenario  # noqa: E402
from towedwheel.fmu_build import ensure_fmu  # noqa: E402
from towedwheel.importer import unzipped  # noqa: E402
from towedwheel.sweep import SweepOptions  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n-speeds", type=int, default=40)
    ap.add_argument("--t-end", type=float, default=120.0)
    args = ap.parse_args()
    fmu = ensure_fmu()
    unzipped(fmu)
    settings = {"n_speeds": args.n_speeds, "t_end": args.t_end}
    walls = {}
    for workers in (1, 2):
        out = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
        t0 = time.perf_counter()
        s = run_scenario("rig_speed_sweep", out, settings=settings, fmu=str(fmu),
                         sweep=SweepOptions(workers=workers, progress=False))
        walls[workers] = time.perf_counter() - t0
        shutil.rmtree(out, ignore_errors=True)
    n_runs = 2 * args.n_speeds
    sim = (n_runs + 2 * args.n_speeds) * args.t_end
    print(f"rig speed sweep: {args.n_speeds} speeds x {args.t_end:g} s, {n_runs} single runs "
          f"+ 2 state-carrying sweeps ({sim:.0f} s simulated)")
    print(f"{'workers':>8s} {'wall [s]':>10s} {'speed-up':>9s} {'efficiency':>11s} "
          f"{'x real time':>12s}")
    for w in (1, 2):
        sp = walls[1] / walls[w]
        print(f"{w:8d} {walls[w]:10.1f} {sp:9.2f} {sp / w:11.0%} {sim / walls[w]:12.0f}")
    print(f"summary (2 workers): stable periodic range {s['stable_periodic_range_m_s']}, "
          f"linear island {s['linear_island_m_s']}, peak slip power at "
          f"{s['peak_slip_power_speed_m_s']:.3f} m/s")


if __name__ == "__main__":
    main()
