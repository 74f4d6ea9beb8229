#!/usr/bin/env python3
"""Convergence study of the sliding results that the tests pin (issues 14, 25).

    python benchmarks/study_convergence.py [--levels 1,2,4,8] [--cases M,rig_v0.60]
        [--json OUT.json]
    python benchmarks/study_convergence.py --write-reference tests/reference/pinned_physics.json

Protocol of the tests: point M (Table 1), Fig. 5 initial condition (psidot0 = -2 rad/s),
60 s, summary of the last 12 s; the rig (Table 2, l = 0.3 m) at v = 0.6 m/s (inside the
linear island) and 0.40 m/s (below it), large disturbance psidot0 = -0.5 rad/s, 120 s,
last 20 s.  Level r = 1 is the library's defaults (the mesh-and-step rule: n and dt
chosen from the accuracy asked for); level r refines the mesh and the step together,
n_r - 1 = r (n - 1), dt_r = dt/r (the refinement in which the errors are first order,
docs/nonlinear_model.md).  Prints one row per level: amplitude, frequency, mean slip
power, viscous and friction work over the run, energy residual, and the relative change
against the converged value (Richardson from the three finest levels, observed order
clamped to [0.5, 3]; the finest level where the differences change sign).

``--write-reference FILE`` stores, for every case, the values at the defaults (pinned to
round-off by tests/test_pinned_physics.py), at every level, and the converged values
the tests' convergence bands are measured against.  Regenerate it only for a deliberate
change of the numerics, and say so in the commit.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # no BLAS threads spinning beside it

from towedwheel.nonlinear import simulate
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import summarize
from towedwheel.params import load_params

CASES = {
    "M": dict(params="scenarios/params/table1_point_M.toml", set={}, psidot0=-2.0,
              t_end=60.0, window=12.0),
    "M_no_sliding": dict(params="scenarios/params/table1_point_M.toml", set={},
                         psidot0=-2.0, t_end=60.0, window=12.0, sliding=False),
    "rig_v0.60": dict(params="scenarios/params/table2_rig.toml", set=dict(v=0.6),
                      psidot0=-0.5, t_end=120.0, window=20.0),
    "rig_v0.40": dict(params="scenarios/params/table2_rig.toml", set=dict(v=0.40),
                      psidot0=-0.5, t_end=120.0, window=20.0),
}


KEYS = ("amplitude_rad", "frequency_hz", "mean_slip_power_w", "W_visc_J", "W_slip_J",
        "energy_residual")


def default_mesh(name: str) -> tuple[int, float]:
    """The rule's (n, dt) of a case at its speed (the library's defaults)."""
    from towedwheel.nonlinear.solver import make_solver
    c = CASES[name]
    p = load_params(c["params"]).replace(**c["set"])
    s = make_solver(p, SolverOptions(sliding=c.get("sliding", True)))
    return s.n, s.dt


def run_case(name: str, r: int = 1) -> dict:
    """Level r of a case: the defaults (r = 1), or n - 1 and 1/dt refined by r."""
    c = CASES[name]
    p = load_params(c["params"]).replace(**c["set"])
    if r == 1:
        o = SolverOptions(sliding=c.get("sliding", True))
    else:
        n, dt = default_mesh(name)
        o = SolverOptions(n=r * (n - 1) + 1, dt=dt / r, sliding=c.get("sliding", True),
                          error_estimate=False)
    t0 = time.perf_counter()
    res = simulate(p, o, t_end=c["t_end"], initial=dict(psi0=0.0, psidot0=c["psidot0"]),
                   keep_solver=True)
    s = summarize(res.time, res.outputs, res.energy, 1.0, c["t_end"], window=c["window"])
    return dict(case=name, level=r, n=res.solver.n, dt=res.solver.dt,
                amplitude_rad=s["amplitude_rad"], frequency_hz=s["frequency_hz"],
                mean_slip_power_w=s["mean_slip_power_w"], W_visc_J=res.energy["W_visc"],
                W_slip_J=res.energy["W_slip"], energy_residual=s["energy_residual"],
                wall_s=time.perf_counter() - t0)


def limit(q1: float, q2: float, q3: float) -> float:
    """Richardson limit of three levels refined by 2 (towedwheel.nonlinear.verdict)."""
    from towedwheel.nonlinear.verdict import richardson_limit
    return richardson_limit(q1, q2, q3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="1,2,4,8",
                    help="comma-separated refinement levels r (powers of 2; default 1,2,4,8)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated cases")
    ap.add_argument("--json", default=None, help="write all rows to this JSON file")
    ap.add_argument("--write-reference", default=None, metavar="FILE",
                    help="write the tests' stored references")
    a = ap.parse_args()
    levels = [int(s) for s in a.levels.split(",")]
    if a.write_reference and (levels[0] != 1 or len(levels) < 4):
        ap.error("--write-reference needs the levels 1 and at least three refinements")
    rows, ref = [], {"generated_by": "benchmarks/study_convergence.py --write-reference",
                     "cases": {}}
    import platform
    ref["machine"] = platform.machine()
    for name in a.cases.split(","):
        cr = [run_case(name, r) for r in levels]
        conv = {k: (limit(*(x[k] for x in cr[-3:])) if cr[-1][k] is not None else None)
                for k in KEYS if k != "energy_residual"}
        print(f"\n{name}  (levels {levels}; relative change against the converged value)")
        print(f"{'r':>3} {'n':>5} {'dt s':>9} {'amp rad':>10} {'d%':>7} {'f Hz':>8} "
              f"{'d%':>7} {'P_slip W':>9} {'d%':>7} {'W_visc J':>9} {'W_slip J':>9} "
              f"{'resid':>8} {'wall s':>7}")
        for r in cr:
            d = lambda k: 100 * (r[k] / conv[k] - 1) if conv[k] else float("nan")
            print(f"{r['level']:3d} {r['n']:5d} {r['dt']:9.3g} {r['amplitude_rad']:10.6f} "
                  f"{d('amplitude_rad'):7.2f} {r['frequency_hz']:8.5f} "
                  f"{d('frequency_hz'):7.3f} {r['mean_slip_power_w']:9.5f} "
                  f"{d('mean_slip_power_w'):7.2f} {r['W_visc_J']:9.4f} {r['W_slip_J']:9.4f} "
                  f"{r['energy_residual'] or 0:8.1e} {r['wall_s']:7.1f}", flush=True)
        rows += cr
        by = {str(r["level"]): {k: r[k] for k in KEYS + ("n", "dt")} for r in cr}
        ref["cases"][name] = dict(CASES[name], default_n=cr[0]["n"], default_dt=cr[0]["dt"],
                                  default_mesh=by["1"], levels=by, converged=conv)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    if a.write_reference:
        with open(a.write_reference, "w") as f:
            json.dump(ref, f, indent=1)
            f.write("\n")
        print(f"\nwrote {a.write_reference}")


if __name__ == "__main__":
    main()
