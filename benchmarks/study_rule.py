"""Evidence for the mesh-and-step rule (issue 25, item 1): errors on an (n, dt) grid.

    python benchmarks/study_rule.py [--sets point_M,castor] [--levels 5] [--out FILE.json]

For every set of the envelope (``towedwheel.scenarios.envelope.POINTS``: its disturbance,
run length and window) the sliding run on the grid n - 1 = 24 * 2^i, dt = dt0 / 2^j
(i, j = 0 .. levels-1; dt0 = min(T_n/50, 2 g(V) h0/v, dt_stab/2) with h0 the coarsest
mesh), the kinetic rule.  Per run: the window's amplitude and mean slip power (as the
envelope scenario), the largest |psi| of the run and its slip work W_slip.  The
converged value of each quantity is the Richardson limit of the diagonal (both n - 1 and
1/dt doubled) from its three finest levels, with the observed order; the table gives each
run's error against it.  Writes JSON (the raw numbers) and prints Markdown.  Not a test:
it takes minutes (docs/nonlinear_model.md, "The mesh-and-step rule").
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import json
import math
import time

import numpy as np

from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.params import natural_frequency, to_dimensionless
from towedwheel.scenarios.envelope import POINTS, envelope_params

QUANTITIES = ("amplitude", "slip_power", "psi_max", "W_slip")


def metrics(r, window: float) -> dict:
    sel = r.time >= r.time[-1] - window - 1e-12
    psi = r.outputs["psi"]
    return {"amplitude": float(0.5 * (psi[sel].max() - psi[sel].min())),
            "slip_power": float(np.mean(r.outputs["P_slip"][sel])),
            "psi_max": float(np.abs(psi).max()),
            "W_slip": float(r.energy["W_slip"])}


def richardson(q1: float, q2: float, q3: float) -> tuple[float, float]:
    """Limit and observed order from three levels refined by 2 (q3 the finest): the
    verdict's limit (towedwheel.nonlinear.verdict.richardson_limit: levels that do not
    converge monotonically are not extrapolated), the order log2(d1/d2) where they do
    (nan otherwise).  Until the twelfth session this study clamped the order to [0.3, 4]
    and extrapolated growing differences too (the rig's table: docs/nonlinear_model.md)."""
    from towedwheel.nonlinear.verdict import converges_monotonically, richardson_limit
    d1, d2 = q2 - q1, q3 - q2
    order = math.log2(abs(d1 / d2)) if converges_monotonically(d1, d2) else float("nan")
    return richardson_limit(q1, q2, q3), order


def study(name: str, levels: int) -> dict:
    pt, p = POINTS[name], envelope_params(name)
    d = to_dimensionless(p)
    wn = natural_frequency(p)
    V = d.V
    g = min(max(1.0, V / 3.0), 4.0)
    h0 = 2.0 * p.a / 24.0
    dt0 = min(2.0 * math.pi / wn / 50.0, 2.0 * g * h0 / p.v)
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    runs = []
    for i in range(levels):
        for j in range(levels):
            n = 24 * 2 ** i + 1
            dt = dt0 / 2 ** j
            t0 = time.perf_counter()
            try:
                r = simulate(p, SolverOptions(n=n, dt=dt), t_end=pt.t_end, initial=init)
            except Exception as e:      # a refused setting (unstable dt): recorded
                runs.append({"n": n, "dt": dt, "error": str(e)[:120]})
                continue
            m = metrics(r, pt.window)
            m.update(n=n, dt=dt, wall_s=time.perf_counter() - t0)
            runs.append(m)
    diag = [r for r in runs if "error" not in r and
            round(math.log2((r["n"] - 1) / 24)) == round(math.log2(dt0 / r["dt"]))]
    ref = {}
    for q in QUANTITIES:
        vals = [r[q] for r in sorted(diag, key=lambda r: r["n"])]
        ref[q] = richardson(*vals[-3:]) if len(vals) >= 3 else (vals[-1], float("nan"))
    return {"set": name, "V": V, "Sigma": d.Sigma, "L": d.L, "omega_n": wn, "v": p.v,
            "a": p.a, "dt0": dt0, "runs": runs,
            "reference": {q: {"value": v, "order": o} for q, (v, o) in ref.items()}}


def markdown(res: dict) -> str:
    ref = res["reference"]
    lines = [f"### {res['set']} (V = {res['V']:.3g}, Sigma = {res['Sigma']:.3g}, L = "
             f"{res['L']:.3g}; T_n = {2 * math.pi / res['omega_n']:.4g} s, 2a/v = "
             f"{2 * res['a'] / res['v']:.3g} s)", "",
             "converged (Richardson, observed order): " + ", ".join(
                 f"{q} {ref[q]['value']:.6g} (p = {ref[q]['order']:.2f})" for q in QUANTITIES),
             "", "| n | dt [s] | steps/period | v dt/2a | " + " | ".join(QUANTITIES)
             + " | wall [s] |", "|" + "---|" * (6 + len(QUANTITIES) - 1)]
    T = 2 * math.pi / res["omega_n"]
    for r in res["runs"]:
        if "error" in r:
            lines.append(f"| {r['n']} | {r['dt']:.3g} | refused: {r['error'][:60]} |")
            continue
        errs = []
        for q in QUANTITIES:
            v = ref[q]["value"]
            errs.append(f"{100 * (r[q] / v - 1):+.2f} %" if v else "-")
        lines.append(f"| {r['n']} | {r['dt']:.3g} | {T / r['dt']:.0f} | "
                     f"{res['v'] * r['dt'] / (2 * res['a']):.3g} | " + " | ".join(errs)
                     + f" | {r['wall_s']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sets", default=",".join(POINTS))
    ap.add_argument("--levels", type=int, default=5)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    allres = []
    for name in a.sets.split(","):
        res = study(name, a.levels)
        allres.append(res)
        print(markdown(res), flush=True)
    if a.out:
        with open(a.out, "w") as f:
            json.dump(allres, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
