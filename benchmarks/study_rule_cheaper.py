"""Cheaper settings than the mesh-and-step rule's at V >= 3, against converged references.

    python benchmarks/study_rule_cheaper.py [--seeds 1,5] [--count 20] [--vmin 3]
        [--grid 21:0.05,25:0.06,33:0.04,33:0.06,33:0.08,49:0.04,49:0.06] [--out FILE.md]

The question of issue 25's speed targets at vehicle speeds: is the rule's (n, dt) more
than the accuracy needs where the hitch is fast (V >= 3, eq. (10))?  For the envelope's
two fast sets (the caravan at 25 m/s, the nose gear at 20 m/s: their disturbance and run
length) and every random realistic set with V >= ``--vmin`` among the first ``--count``
draws of each seed (``towedwheel.nonlinear.verdict.random_set``), the default run and the
runs on the grid ``n:theta`` (n nodes, a fixed step dt = theta 2a/v, at most T_n/120),
each with the error estimate beside it.  Errors: the largest relative error of largest
|psi|, rms psi, largest |F_y|, rms F_y and mean slip power (the verdict's quantities)
against the converged reference (Richardson from the rule's (n, dt/2) refined twice by 2
in both; its uncertainty, relative, in the header line of each set).  Prints Markdown;
minutes (the references cost about 40 default runs per set).  Not a test.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import math

import numpy as np

from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.nonlinear.verdict import converged, quantities, random_set, true_errors
from towedwheel.params import natural_frequency, to_dimensionless
from towedwheel.scenarios.envelope import POINTS, envelope_params


def sets(seeds, count, vmin):
    for name in ("caravan", "nose_gear"):
        pt = POINTS[name]
        yield name, envelope_params(name), {"psi0": pt.psi0, "psidot0": pt.psidot0}, pt.t_end
    for s in seeds:
        rng = np.random.default_rng(s)
        for k in range(count):
            p, init, t_end = random_set(rng)
            if to_dimensionless(p).V >= vmin:
                yield f"seed {s} #{k}", p, init, t_end


def row(label, p, opts, init, t_end, ref):
    r = simulate(p, opts, t_end=t_end, initial=init, keep_solver=True)
    e = true_errors(quantities(r), ref, p.mu_s * p.F_z)
    w = max(e, key=lambda q: e[q])
    est = r.summary["error_estimate"]["max"]
    theta = p.v * r.solver.dt / (2 * p.a)
    return (f"| {label} | {r.solver.n} | {theta:.3g} | {e[w] * 100:.2f} % ({w}) | "
            f"{'-' if est is None else f'{est * 100:.2f} %'} | "
            f"{'yes' if r.summary['accuracy_warning'] else 'no'} | "
            f"{r.summary['realtime_factor']:.0f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1,5")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--vmin", type=float, default=3.0)
    ap.add_argument("--grid", default="21:0.05,25:0.06,33:0.04,33:0.06,33:0.08,49:0.04,49:0.06")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    grid = [(int(n), float(t)) for n, t in (g.split(":") for g in a.grid.split(","))]
    seeds = [int(s) for s in a.seeds.split(",") if s]
    lines = []

    def out(s):
        print(s, flush=True)
        lines.append(s)
    for name, p, init, t_end in sets(seeds, a.count, a.vmin):
        d = to_dimensionless(p)
        T = 2 * math.pi / natural_frequency(p)
        r0 = simulate(p, SolverOptions(), t_end=t_end, initial=init, keep_solver=True)
        n0, dt0 = r0.solver.n, r0.solver.dt
        ref = converged(p, init, t_end, n0, dt0 / 2)
        unc = max(ref["uncertainty"][q] / max(abs(ref[q]), 1e-300) for q in
                  ("psi_max", "psi_rms", "F_max", "F_rms"))
        out(f"\n**{name}** (V = {d.V:.3g}, L = {d.L:.3g}, Sigma = {d.Sigma:.3g}; the rule: "
            f"n = {n0}, dt = {dt0:.3g} s = T_n/{T / dt0:.0f}; reference uncertainty "
            f"{unc * 100:.2g} % in psi and F_y)\n")
        out("| run | n | v dt/(2a) | error vs converged | estimate | warned | x real time |")
        out("|---|---|---|---|---|---|---|")
        out(row("the rule", p, SolverOptions(), init, t_end, ref))
        for n, th in grid:
            dt = min(th * 2 * p.a / p.v, T / 120)
            out(row("grid", p, SolverOptions(n=n, dt=dt), init, t_end, ref))
    if a.out:
        with open(a.out, "w") as f:
            f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
