#!/usr/bin/env python3
"""The fold of periodic orbits and the end of the unstable branch under mesh refinement
(issue 22, items 3 and 4): the rig of Table 2 at l = 0.3 m.

    python benchmarks/study_fold_mesh.py [--l 0.3] [--n 150] [--meshes 100,150,200,300,400]
        [--end-meshes 100,150,300] [--json OUT.json]

Protocol: the stable orbit at 0.37 m/s (100-s simulation from psidot0 = -0.5 rad/s,
Newton), pseudo-arclength continuation down through the fold at ``--n``, the fold fit at
fixed amplitudes (``nonlinear.fold.locate_fold``, the one used by ``continuation``,
``fold-curve`` and the scenarios), then the fold at every mesh of ``--meshes``
(``fold_in_mesh``: each started from the nearest mesh's fold orbit) and the mesh limit
(``extrapolate_in_mesh``) from all meshes and from subsets.  At every mesh of
``--end-meshes``: the branch continued from the fold down the unstable side and stepped
in amplitude to its end (``branch_to_end``), against the Hopf point with sliding
(``hopf_with_sliding``, the zero of a tiny disturbance's growth rate).  Prints the
tables of docs/bifurcation.md section 9; wall times are of this run on the shared
machine.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import json
import time
from pathlib import Path

import numpy as np
from towedwheel.nonlinear.fold import (branch_to_end, extrapolate_in_mesh, fold_in_mesh,
                                       locate_fold, remesh)
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.periodic import ShootingProblem, continue_branch, find_orbit
from towedwheel.params import load_params
from towedwheel.scenarios.bifurcation import hopf_with_sliding
from towedwheel.scenarios.micro_shimmy_region import parse_meshes

ROOT = Path(__file__).resolve().parents[1]


def _z(c):
    return np.concatenate([[c.orbit.psi0], c.orbit.q0, [c.orbit.period_s]])


def fold_at(base, n):
    """The branch through the fold at mesh n and the fold fit; returns (fold, points)."""
    opts = SolverOptions(n=n)
    o = find_orbit(base.replace(v=0.37), opts, psidot0=-0.5, t_settle=100.0)
    pts = continue_branch(o, direction=-1.0, ds=0.1, ds_max=0.4, max_points=10,
                          options=opts)
    ps = [c.p for c in pts]
    i = int(np.argmin(ps))
    prob = ShootingProblem(base.replace(v=pts[i].p), opts, "v")
    f = locate_fold(prob, [(_z(c), c.p) for c in pts[max(i - 1, 0):i + 2]])
    return f, pts


def end_at(base, fold, n):
    """From the fold orbit (carried to mesh n): the orbit at 0.85 times its amplitude (on
    the unstable side), then the amplitude steps to the end."""
    opts = SolverOptions(n=n)
    z0 = remesh(np.array(fold["orbit"]["z"]), fold["n"], n)
    p0 = fold["orbit"]["v"]
    prob = ShootingProblem(base.replace(v=p0), opts, "v")
    from towedwheel.nonlinear.fold import AmplitudeSolver
    sol = AmplitudeSolver(prob, prob.shooter(p0).steps_for(z0[n + 1], p0))
    z, p, _, _ = sol.solve(z0, p0, z0[0] * 0.85)          # onto the unstable side
    t0 = time.perf_counter()
    e = branch_to_end(prob, z, p, max_points=80)
    e["wall_s"] = time.perf_counter() - t0
    e["hopf_with_sliding"] = hopf_with_sliding(base, "v", 0.40, 0.48, n, n_grid=5,
                                               xtol=2e-5)
    return e


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--l", type=float, default=0.3)
    ap.add_argument("--n", type=int, default=150)
    ap.add_argument("--meshes", default="100,150,200,300,400")
    ap.add_argument("--end-meshes", default="100,150,300")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    base = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml").replace(l=args.l)
    t0 = time.perf_counter()
    fold, _ = fold_at(base, args.n)
    print(f"rig, l = {args.l} m; fold at n = {args.n}: {fold['fold_v']:.5f} m/s "
          f"({time.perf_counter() - t0:.0f} s with the branch)", flush=True)
    print("Floquet multipliers in the fold fit's window (critical: nearest +1 besides the "
          "shift's; pair: product of the two nearest +1):")
    for q in fold["floquet"]:
        print(f"  psi0 {q['psi0_rad']:.5f} rad  v {q['v']:.5f}  stable {q['stable']}  "
              f"critical {q['critical'][0]:.4f}{q['critical'][1]:+.4f}i  shift "
              f"{q['shift'][0]:.4f}{q['shift'][1]:+.4f}i  pair {q['pair_product']:.4f}")

    def prog(r):
        print(f"  n = {r['n']}: fold {r['fold_v']:.5f} m/s (fit rms {r['fit_rms']:.1e}, "
              f"stderr {r['fit_stderr']:.1e}; {r['jacobians']} Jacobians, "
              f"{r['periods']} periods, {r['wall_s']:.0f} s)", flush=True)

    meshes = parse_meshes(args.meshes, args.n)
    folds = fold_in_mesh(base, fold, meshes, progress=prog)
    print("| n | fold (m/s) | fit rms (m/s) | fit stderr (m/s) | psi at the fold (rad) | "
          "wall (s) |")
    print("|---|---|---|---|---|---|")
    for r in folds:
        print(f"| {r['n']} | {r['fold_v']:.5f} | {r['fit_rms']:.1e} | {r['fit_stderr']:.1e} "
              f"| {r['psi_fold_rad']:.5f} | {r['wall_s']:.0f} |")
    ns = [r["n"] for r in folds]
    fs = [r["fold_v"] for r in folds]
    se = [r["fit_stderr"] for r in folds]
    lims = {}
    for k in range(len(ns) - 2):
        sub = slice(k, None)
        key = ",".join(str(x) for x in ns[sub])
        try:
            lims[key] = extrapolate_in_mesh(ns[sub], fs[sub], stderr=se[sub])
        except ValueError as exc:
            lims[key] = {"error": str(exc)}
    for key in [",".join(str(x) for x in ns[:j]) for j in range(3, len(ns))]:
        j = key.count(",") + 1
        try:
            lims[key] = extrapolate_in_mesh(ns[:j], fs[:j], stderr=se[:j])
        except ValueError as exc:
            lims[key] = {"error": str(exc)}
    print("| meshes | limit (m/s) | uncertainty (m/s) | order | formal order 1 | "
          "without coarsest |")
    print("|---|---|---|---|---|---|")
    for key, L in lims.items():
        if "error" in L:
            print(f"| {key} | refused: {L['error']} |")
            continue
        o = L["others"]
        print(f"| {key} | {L['limit']:.5f} | {L['uncertainty']:.5f} | {L['order']:.2f} | "
              f"{o['formal_order']:.5f} | {o.get('without_coarsest', float('nan')):.5f} |")
    ends = {}
    for n in parse_meshes(args.end_meshes):
        src = min(folds, key=lambda r: abs(r["n"] - n))
        e = end_at(base, src, n)
        ends[n] = e
        last = e["end"]
        print(f"branch end, n = {n}: v {last['v']:.6f} m/s at amplitude "
              f"{last['amplitude_rad']:.2e} rad ({e['reason']}); Hopf with sliding "
              f"{e['hopf_with_sliding']} m/s; {e['wall_s']:.0f} s", flush=True)
        for r in e["points"]:
            print(f"    A {r['amplitude_rad']:.3e}  v {r['v']:.6f}")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"l": args.l, "n": args.n, "fold": fold, "folds": folds, "limits": lims,
             "ends": {str(k): v for k, v in ends.items()}}, indent=1, default=float))


if __name__ == "__main__":
    main()
