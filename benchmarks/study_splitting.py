"""Does a Strang splitting of the sliding relaxation pay? (issue 25, item 3)

    PYTHONPATH=fmu_src python benchmarks/study_splitting.py [--sets wheelchair_castor,point_M]
        [--levels 5]

For each set (towedwheel.scenarios.envelope.POINTS: its disturbance, run length and
window), with sliding (the kinetic rule), the amplitude (half the peak-to-peak psi over
the window) and the mean slip power (mean P_slip over the window) of

- Lie, the default: the transport and rigid-body step over dt, then the relaxation;
- Strang: half a step, the relaxation, half a step (``tw_set_splitting``, two transports
  per step),

at the default mesh n = 150 and the step dt0 of the step rule, refined in the step only,
dt = dt0 / r, r = 1, 2, 4, ... (the splitting's error is one in dt; the mesh's error is
the same for both and is left out).  The reference: Richardson extrapolation (first
order, the observed order of Lie) of the two finest Lie runs, its uncertainty the
difference to the extrapolation of the two next finer (printed).  Cost: wall time of the
run (best of REPS = 5, this machine, in this run), relative to Lie at r = 1.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import ctypes
import time

import numpy as np

from towedwheel._native import binding
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.model import OUTPUT_NAMES
from towedwheel.scenarios.envelope import POINTS, envelope_params

binding.lib.tw_set_splitting.argtypes = [ctypes.c_void_p, ctypes.c_int]
binding.lib.tw_set_splitting.restype = ctypes.c_int
REPS = 5   # wall time: best of REPS runs
IP = OUTPUT_NAMES.index("psi")
ISL = OUTPUT_NAMES.index("P_slip")


def run(name: str, dt: float, strang: bool, n: int = 150):
    pt, p = POINTS[name], envelope_params(name)
    best = 1e30
    for _ in range(REPS):
        f = make_solver(p, SolverOptions(n=n, dt=dt), psi0=pt.psi0, psidot0=pt.psidot0)
        assert binding.lib.tw_set_splitting(f.core._h, 1 if strang else 0) == 0
        k = int(round(pt.t_end / f.dt))
        t = time.perf_counter()
        rec = f.run(k, every=1)
        best = min(best, time.perf_counter() - t)
    tt = (np.arange(1, k + 1)) * f.dt
    sel = tt >= tt[-1] - pt.window - 1e-12
    psi = rec[sel, IP]
    return 0.5 * (psi.max() - psi.min()), float(np.mean(rec[sel, ISL])), best, f.dt


def study(name: str, levels: int):
    p = envelope_params(name)
    dt0 = make_solver(p, SolverOptions(n=150)).dt
    rs = [2 ** i for i in range(levels)]
    run(name, dt0, False)   # warm-up (the first run of a set pays one-time costs)
    res = {(s, r): run(name, dt0 / r, s) for s in (False, True) for r in rs}
    # reference: Richardson (order 1) of the two finest Lie runs; uncertainty from the
    # next pair
    def rich(i):
        a1, b1 = res[(False, rs[i])][:2]
        a2, b2 = res[(False, rs[i + 1])][:2]
        return 2 * a2 - a1, 2 * b2 - b1
    A, P = rich(levels - 2)
    A2, P2 = rich(levels - 3)
    cost0 = res[(False, 1)][2]
    print(f"\n{name}: n = 150, dt0 = {dt0:.4g} s (step rule), v dt0/(2a) = "
          f"{p.v * dt0 / (2 * p.a):.3f}; reference (Richardson, Lie r = {rs[-2]}, "
          f"{rs[-1]}): amplitude {A:.6g} rad (+- {abs(A - A2):.2g}), mean P_slip "
          f"{P:.6g} W (+- {abs(P - P2):.2g})")
    print(f"{'splitting':<10}{'dt0/dt':>7}{'amplitude err %':>17}{'P_slip err %':>15}"
          f"{'cost':>8}")
    for s in (False, True):
        for r in rs:
            a, pw, w, _ = res[(s, r)]
            print(f"{'Strang' if s else 'Lie':<10}{r:>7}{100 * (a - A) / A:>17.3f}"
                  f"{100 * (pw - P) / P:>15.3f}{w / cost0:>8.2f}")
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default="wheelchair_castor,point_M")
    ap.add_argument("--levels", type=int, default=5)
    args = ap.parse_args(argv)
    for name in args.sets.split(","):
        study(name, args.levels)


if __name__ == "__main__":
    main()
