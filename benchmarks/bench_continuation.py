"""Cost of the periodic-orbit machinery (issue 12) at the rig, against one simulated
period measured in the same run.

    python benchmarks/bench_continuation.py [--n 100] [--full]

Rows: one period of the return map (m steps of the compiled core), one Newton Jacobian
(two-sided differences, 2 (n + 3) periods), one robust monodromy (4 (n + 2) periods),
an orbit found from a 60-s simulation, ten continuation steps through the fold from
0.40 m/s, and with --full the whole branch of ``scenario run rig_bifurcation``
(no sweeps); plus the simulation-based fold bisection.  Ratios: wall / one period.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions  # noqa: E402
from towedwheel.nonlinear.periodic import ShootingProblem, continue_branch, find_orbit  # noqa: E402
from towedwheel.params import load_params  # noqa: E402
from towedwheel.nonlinear.fold import fold_by_bisection  # noqa: E402
from towedwheel.scenarios.bifurcation import compute_branch  # noqa: E402


def best(f, k=3):
    walls = []
    for _ in range(k):
        t0 = time.perf_counter()
        r = f()
        walls.append(time.perf_counter() - t0)
    return min(walls), r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--full", action="store_true", help="also the whole branch (minutes)")
    args = ap.parse_args()
    rig = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml")
    opts = SolverOptions(n=args.n)
    p = rig.replace(v=0.40)
    t_orbit, o = best(lambda: find_orbit(p, opts, psidot0=-0.5, t_settle=60.0), 1)
    prob = ShootingProblem(p, opts)
    z = np.concatenate([[o.psi0], o.q0, [o.period_s]])
    sh = prob.shooter(0.40)
    t_per, _ = best(lambda: sh.period(o.psi0, 0.0, o.q0, o.period_s, o.m, 0.40), 20)
    t_jac, _ = best(lambda: prob.jacobians(z, 0.40, o.m, True), 2)
    t_mono, _ = best(lambda: prob.monodromy(z, 0.40, o.m), 2)
    t_cont, pts = best(lambda: continue_branch(o, direction=-1.0, ds=0.04, ds_max=0.2,
                                               max_points=11, options=opts), 1)
    t_bis, fb = best(lambda: fold_by_bisection(rig, n=args.n, t_hold=300.0), 1)
    rows = [("one period of the map (m = %d steps)" % o.m, t_per),
            ("Newton Jacobian, 2 (n+3) periods", t_jac),
            ("robust monodromy, 4 (n+2) periods", t_mono),
            ("orbit from a 60-s simulation + Newton", t_orbit),
            ("10 continuation steps through the fold", t_cont),
            ("fold by bisection of 300-s simulations", t_bis)]
    if args.full:
        t_full, br = best(lambda: compute_branch(rig, n=args.n), 1)
        rows.append((f"whole branch ({len(br['points'])} points)", t_full))
    print(f"rig, l = 0.3 m, n = {args.n}, fast scheme (compiled core); baseline: one period")
    print(f"| {'task':44s} | {'wall [s]':>9s} | {'/ one period':>12s} |")
    print(f"|{'-' * 46}|{'-' * 11}|{'-' * 14}|")
    for name, w in rows:
        print(f"| {name:44s} | {w:9.4f} | {w / t_per:12.0f} |")
    print(f"fold (continuation, 10 steps): {min(c.p for c in pts):.4f} m/s; "
          f"fold (bisection): {fb['fold_v']:.4f} m/s")


if __name__ == "__main__":
    main()
