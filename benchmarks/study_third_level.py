"""Would a third level, or a closer companion, cut the error estimate's false alarms?
(issue 25, item 4)

    python benchmarks/study_third_level.py ROWS.json [ROWS.json ...] [--hitch-sway A]
                                           [--accuracy 0.02]

The estimate is a first-order embedded pair (docs/nonlinear_model.md, "The error
estimate"): the run's quantities against its companion's (half the nodes, twice the
step), with an allowance for an order below one at V >> 1 (est_low_order).  A third
level (the companion's own companion) would observe the order: r = e2 / e1, the
companion's estimate over the run's, is about 2^p, and the run's error would be
e1 / (r - 1) with the allowance dropped.  This study takes the rows of
``study_verdict.py --out`` (their parameter sets, disturbances, n, dt and true errors
against the converged references), runs each set at the run's n and dt and at the
companion's ((n + 1) / 2 nodes, 2 dt), each with its own estimate, and counts the
verdicts (accurate and silent / inaccurate and warned / false alarm / miss) of the
two-level estimate and of three-level ones with the observed ratio clamped to
[r_min, r_max], with and without the allowance; and of an estimate from a companion
closer to the run (the mesh and the step refined by rho = 4/3 instead of 2: 3 (n - 1)/4
+ 1 nodes, 4 dt / 3; sets whose n - 1 is not a multiple of 4 are left out of that row),
|Q_run - Q_closer| / (rho - 1) times the allowance, with the core's floors (verdict.
true_errors).  ``--hitch-sway A``: the rows came from
``study_verdict.py --hitch-sway A`` (the same hitch motion is applied).  Minutes: two
runs per set, the second a quarter of the first.  Not a test.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import json

from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.nonlinear.verdict import hitch_sway, quantities, true_errors
from towedwheel.params import TowedWheelParams

KEYS = ("psi", "F_y", "P_slip")
#: the allowance of the C core's est_low_order: 1 + (TW_EST_LOW_ORDER - 1) V / (V + V_T)
V_T, LOW_ORDER = 9.55, 2.0
#: (r_min, r_max, drop the allowance): r = 2^p, so (2, 4) trusts orders 1 to 2 only
RULES = ((None, None, False), (1.41, 4.0, False), (2.0, 4.0, False), (1.41, 4.0, True),
         (2.0, 4.0, True), (2.0, 8.0, True))


def levels(row: dict, sway: float) -> dict | None:
    """The run's and the companion's estimates per quantity for one verdict row."""
    if row["category"] == "refused":
        return None
    p = TowedWheelParams(**row["params"])
    inputs = hitch_sway(p, sway) if sway else None
    n, dt = row["n"], row["dt"]
    runs = [simulate(p, SolverOptions(n=m, dt=h), t_end=row["t_end"], initial=row["init"],
                     inputs=inputs).summary for m, h in ((n, dt), ((n + 1) // 2, 2 * dt))]
    e1, e2 = runs[0]["error_estimate"], runs[1]["error_estimate"]
    if e1["max"] is None:
        return None
    closer = None
    if (n - 1) % 4 == 0:
        q = [quantities(simulate(p, SolverOptions(n=m, dt=h, error_estimate=False),
                                 t_end=row["t_end"], initial=row["init"], inputs=inputs))
             for m, h in ((n, dt), (3 * (n - 1) // 4 + 1, 4.0 * dt / 3.0))]
        closer = max(true_errors(q[1], q[0], p.mu_s * p.F_z).values()) / (4.0 / 3.0 - 1.0)
    return {"V": row["V"], "true": row["true_error"],
            "other": bool(runs[0]["accuracy_warning"]) and e1["max"] <= ACC[0],
            "e1": {k: e1[k] for k in KEYS},
            "e2": None if e2["max"] is None else {k: e2[k] for k in KEYS},
            "closer": closer}


ACC = [0.02]


def estimate(lv: dict, rule: tuple) -> float:
    """The largest estimate of one set under ``rule`` (RULES)."""
    r_min, r_max, drop = rule
    allow = 1.0 + (LOW_ORDER - 1.0) * lv["V"] / (lv["V"] + V_T)
    out = []
    for k in KEYS:
        a = lv["e1"][k]
        if r_min is None or lv["e2"] is None or not a > 0.0:
            out.append(a)
            continue
        r = min(max(lv["e2"][k] / a, r_min), r_max)
        out.append((a / allow if drop else a) / (r - 1.0))
    return max(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rows", nargs="+", help="study_verdict.py --out files")
    ap.add_argument("--hitch-sway", type=float, default=0.0)
    ap.add_argument("--accuracy", type=float, default=0.02)
    a = ap.parse_args(argv)
    ACC[0] = a.accuracy
    sets = []
    for f in a.rows:
        for row in json.loads(open(f).read())["rows"]:
            lv = levels(row, a.hitch_sway)
            if lv is not None:
                sets.append(lv)
    print(f"{len(sets)} sets; accuracy {a.accuracy:g}")
    print("| estimate | r_min | r_max | allowance | accurate, silent | inaccurate, warned | "
          "false alarm | miss |")
    print("|" + "---|" * 8)
    for rule in RULES:
        cnt = [0, 0, 0, 0]
        for lv in sets:
            warned = estimate(lv, rule) > a.accuracy or lv["other"]
            accurate = lv["true"] <= a.accuracy
            cnt[0 if accurate and not warned else 1 if warned and not accurate
                else 2 if warned else 3] += 1
        name = "two levels (the product)" if rule[0] is None else "three levels"
        print(f"| {name} | {rule[0] or '-'} | {rule[1] or '-'} | "
              f"{'-' if rule[0] is None else ('dropped' if rule[2] else 'kept')} | "
              + " | ".join(str(c) for c in cnt) + " |")
    for which in ("two levels (the product), the same sets", "a closer companion, rho = 4/3"):
        cnt = [0, 0, 0, 0]
        for lv in sets:
            if lv["closer"] is None:
                continue
            allow = 1.0 + (LOW_ORDER - 1.0) * lv["V"] / (lv["V"] + V_T)
            e = estimate(lv, RULES[0]) if which.startswith("two") else lv["closer"] * allow
            warned = e > a.accuracy or lv["other"]
            accurate = lv["true"] <= a.accuracy
            cnt[0 if accurate and not warned else 1 if warned and not accurate
                else 2 if warned else 3] += 1
        print(f"| {which} | - | - | kept | " + " | ".join(str(c) for c in cnt) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
