"""Speed where vehicles drive (issues 18, 25): the envelope's sets with sliding.

    python benchmarks/bench_envelope.py [--repeat 3] [--out FILE.md]

For every set of the envelope (``towedwheel.scenarios.envelope.POINTS``: Table 1's point
M, the rig at 0.6 m/s, a caravan at 25 m/s, a nose gear at 20 m/s, a wheelchair castor
at 2 m/s) the sliding run of the envelope (its disturbance and length) at the library's
defaults: the mesh-and-step rule at the default accuracy, with the error estimate
running beside it (its cost is part of the figure).  Baselines measured in the same
run: the same run without the estimator (the estimate's cost), and the former defaults
(n = 150, the step rule of issue 18: accuracy 0.3 leaves the rule's accuracy terms
slack, no estimator).  Wall time of ``simulate()`` (set-up, steps, recording of every
step), best of ``--repeat`` rounds in which the three are timed in turns; the real-time
factor is the simulated time over it.
Targets of issue 25: M >= 1000x, the rig >= 500x, the caravan and the nose gear >= 300x,
the castor >= 100x.  The last columns say whether a kernel could reach the target at the
rule's n and dt at all: the x real time these runs would have if every node and step cost
what the lower-bound micro-kernel of ``bench_kernel.py`` costs (compiled and timed in
this run at the run's and the companion's n, -O3 -march=native) and every step 200 ns more
(issue 25's per-step target), the companion with its half mesh and half the steps
included; and the same with the kernel at issue 25's kernel targets (3x the bound per
node, 200 ns per step).  Where the ceiling is below the target, only fewer nodes or
steps (the rule, a higher-order scheme) can meet it, not the kernel.  Run on a quiet
machine: a second job on the 2-core machine halves the numbers.  The accuracy of the default runs against converged values is the envelope
scenario's (docs/envelope.md).
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import os
import time

from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel._native.layout import comp_n
from towedwheel.params import ParameterError
from towedwheel.scenarios.envelope import POINTS, envelope_params

from bench_kernel import bound

# issue 25's per-step overhead target [ns]: the ceiling's fixed cost per step
STEP_NS = 200.0
# ... and its per-node target: at most this many times the bound
KERNEL_X = 3.0

TARGET = {"point_M": 1000.0, "rig_0.6": 500.0, "caravan": 300.0, "nose_gear": 300.0,
          "wheelchair_castor": 100.0}


def best_wall(p, opts, pt, repeat: int) -> tuple[float, dict]:
    best, summary = float("inf"), {}
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = simulate(p, opts, t_end=pt.t_end, initial={"psi0": pt.psi0, "psidot0": pt.psidot0})
        best = min(best, time.perf_counter() - t0)
        summary = r.summary
    return best, summary


def ceiling(t_end: float, dt: float, n: int, n_comp: int, bnd: dict,
            factor: float = 1.0) -> float:
    """x real time at ``factor`` times the bound's cost per node and step plus STEP_NS per
    step, the companion (n_comp nodes, twice the step; none if n_comp == 0) included"""
    steps = t_end / dt
    ns = steps * (factor * n * bnd[n][1] + STEP_NS)
    if n_comp:
        ns += 0.5 * steps * (factor * n_comp * bnd[n_comp][1] + STEP_NS)
    return t_end / (ns * 1e-9)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=None, help="also write the table (Markdown) here")
    a = ap.parse_args(argv)
    # warm-up: the library's first call loads the core
    simulate(envelope_params("point_M"), SolverOptions(n=20), t_end=0.01)
    rows = ["| set | v [m/s] | n | dt [s] | x real time | without the estimate | "
            "estimate's cost | former defaults (n = 150) | vs former | target | met | "
            "ceiling at the bound | target within it | at the kernel's targets |",
            "|" + "---|" * 14]
    # every set's three configurations timed in turns, --repeat rounds of one run each,
    # the best of the rounds: a drift of the machine (this kind moved the figures by up
    # to 70 % within minutes) then reaches the three alike, and their ratios hold
    configs = {}
    for name in POINTS:
        o = SolverOptions()
        configs[name] = [o, o.replace(error_estimate=False),
                         o.replace(n=150, accuracy=0.3, error_estimate=False)]
    best: dict = {}
    refused: dict = {}
    for _ in range(a.repeat):
        for name, pt in POINTS.items():
            p = envelope_params(name)
            for j, o in enumerate(configs[name]):
                if (name, j) in refused:
                    continue
                try:
                    w, summ = best_wall(p, o, pt, 1)
                except ParameterError as e:
                    refused[(name, j)] = str(e)
                    continue
                old = best.get((name, j))
                if old is None or w < old[0]:
                    best[(name, j)] = (w, summ if j == 0 else {})
    found = []
    for name, pt in POINTS.items():
        p = envelope_params(name)
        wall, s = best[(name, 0)]
        wall0 = best[(name, 1)][0]
        if (name, 2) in refused:
            base, ratio = f"refused ({refused[(name, 2)][:60]}...)", "-"
        else:
            wall1 = best[(name, 2)][0]
            base, ratio = f"{pt.t_end / wall1:.0f}", f"{wall1 / wall:.2f}"
        found.append((name, p, pt, s, wall, wall0, base, ratio))
    # the bound at every run's and companion's mesh, timed after the runs (one compile)
    summaries = [row[3] for row in found]
    meshes = sorted({s["n"] for s in summaries} | {comp_n(s["n"]) for s in summaries} - {0})
    bnd = bound(a.repeat, meshes)
    for name, p, pt, s, wall, wall0, base, ratio in found:
        rt = pt.t_end / wall
        target = TARGET[name]
        top = ceiling(pt.t_end, s["dt_s"], s["n"], comp_n(s["n"]), bnd)
        top3 = ceiling(pt.t_end, s["dt_s"], s["n"], comp_n(s["n"]), bnd, KERNEL_X)
        rows.append(f"| {name} | {p.v:g} | {s['n']} | {s['dt_s']:.3g} | {rt:.0f} | "
                    f"{pt.t_end / wall0:.0f} | {wall / wall0:.2f}x | {base} | {ratio} | "
                    f"{target:.0f} | {'yes' if rt >= target else 'no'} | {top:.0f} | "
                    f"{'yes' if top >= target else 'no'} | "
                    f"{top3:.0f} |")
    load = os.getloadavg()[0]
    text = (_common.machine() + "\n\n" + "\n".join(rows) + "\n\nThe bound's ns per node and step (with its clamp; -O3 "
            "-march=native): " + ", ".join(f"n = {m}: {bnd[m][1]:.2f}" for m in meshes)
            + f"; per step {STEP_NS:.0f} ns.\n\n(load average at the end: {load:.2f})\n")
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
