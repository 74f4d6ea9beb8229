"""What step the accuracy asked for needs on random sets (issue 25: why the speed targets
are out of reach of the rule's step).

    python benchmarks/study_step_need.py --regime low  [--count 24] [--seed 101] [--jobs 1]
    python benchmarks/study_step_need.py --regime high [--count 16] [--seed 102] [--jobs 1]
    python benchmarks/study_step_need.py --regime envelope

Draws realistic sets (``towedwheel.nonlinear.verdict.random_set``, the verdict's ranges and
disturbance) and keeps those of one regime:

- ``low``: V < 1.  Each runs at n = 97 (the rule's mesh there) with 150, 300, 600 and
  1500 steps per natural period (1500: the rule's term T_n acc/30 at the default
  accuracy), against the converged value of the verdict's quantities (Richardson of
  ``verdict.converged`` from n = 97 at 3000 steps per period, mesh and step refined
  together).
- ``high``: V >= 3.  Each runs at n = 49 (the rule's mesh there) with theta = v dt/(2a) =
  0.16, 0.08, 0.04 (the rule's term 2 acc) and 0.02 (dt at most T_n/120, as the rule),
  against ``verdict.converged`` from n = 49 at theta = 0.01.

- ``envelope``: point M, the rig and the castor (``towedwheel.scenarios.envelope``: their
  disturbances, run lengths and windows) at n = 25, 49, 97, 193 and 150, 300, 600, 1500
  steps per natural period: amplitude (half the window's peak-to-peak psi) and mean slip
  power against ``verdict.converged`` from n = 97 at 3000 steps per period, and the
  run's estimate (the rule's mesh at V <= 1 against a coarser one).

For each set and level: the true error (the largest relative error of the verdict's
quantities, ``verdict.true_errors``; P_slip against at least 5 % of the dissipated power)
and the run's own error estimate (``error_estimate["max"]``), "R" where its energy
residual exceeds the default tolerance (the run warns on that); at the end, how many sets are
within the default accuracy at each level.  A set whose references disagree with the runs
while the estimate is small is one whose slip sits in the edge nodes: the energy residual
warns there (docs/testing.md, the verdict), not this table's estimate.  Minutes.  Not a
test: the evidence behind docs/nonlinear_model.md, "What the step would need".
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import json
import math
from multiprocessing import Pool

import numpy as np

from towedwheel.nonlinear import verdict as vd
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.params import natural_frequency, to_dimensionless

#: steps per natural period (low) and theta = v dt/(2a) (high) of the levels
LOW = (150, 300, 600, 1500)
HIGH = (0.16, 0.08, 0.04, 0.02)
ACC = 0.02   # the default accuracy (TW_ACC_DEFAULT)
TOL = SolverOptions().energy_tolerance   # the energy residual's default tolerance


def _dt(regime: str, p, level: float) -> float:
    Tn = 2.0 * math.pi / natural_frequency(p)
    if regime == "low":
        return Tn / level
    return min(level * 2.0 * p.a / p.v, Tn / 120.0)


def one(job):
    regime, idx, p, init, t_end = job
    d = to_dimensionless(p)
    n = 97 if regime == "low" else 49
    ref_level = 3000.0 if regime == "low" else 0.01
    ref = vd.converged(p, init, t_end, n, _dt(regime, p, ref_level))
    row = {"draw": idx, "V": d.V, "L": d.L, "Sigma": d.Sigma, "zeta": d.zeta,
           "slip_share": ref["P_slip"] / ref["P_diss"] if ref["P_diss"] > 0 else 0.0,
           "levels": []}
    for lv in (LOW if regime == "low" else HIGH):
        r = simulate(p, SolverOptions(n=n, dt=_dt(regime, p, lv)), t_end=t_end,
                     initial=init)
        e = vd.true_errors(vd.quantities(r), ref, p.mu_s * p.F_z)
        worst = max(e, key=lambda k: e[k])
        row["levels"].append({"level": lv, "true": e[worst], "worst": worst,
                              "estimate": r.summary["error_estimate"]["max"],
                              "residual": r.summary["energy_residual"]})
    return row


def envelope() -> None:
    """The (n, steps per period) grid at the envelope's sets with V < 1."""
    from towedwheel.scenarios.envelope import POINTS, _window, envelope_params
    print("| set | n | " + " | ".join(f"{N} steps per T_n" for N in LOW) + " |")
    print("|---" * (2 + len(LOW)) + "|")
    for name in ("point_M", "rig_0.6", "wheelchair_castor"):
        pt, p = POINTS[name], envelope_params(name)
        init = {"psi0": pt.psi0, "psidot0": pt.psidot0}

        def meas(r, w=pt.window):
            return dict(zip(("amp", "P"), _window(r, w)))
        ref = vd.converged(p, init, pt.t_end, 97, _dt("low", p, 3000.0), measure=meas)
        for n in (25, 49, 97, 193):
            cells = []
            for N in LOW:
                r = simulate(p, SolverOptions(n=n, dt=_dt("low", p, N)), t_end=pt.t_end,
                             initial=init)
                m = meas(r)
                cells.append(f"{(m['amp'] / ref['amp'] - 1) * 100:+.2f} / "
                             f"{(m['P'] / ref['P'] - 1) * 100:+.2f} % e "
                             f"{r.summary['error_estimate']['max'] * 100:.2f} %")
            print(f"| {name} | {n} | " + " | ".join(cells) + " |", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--regime", choices=("low", "high", "envelope"), default="low")
    ap.add_argument("--count", type=int, default=24)
    ap.add_argument("--seed", type=int, default=101)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default="")
    a = ap.parse_args(argv)
    if a.regime == "envelope":
        envelope()
        return 0
    rng = np.random.default_rng(a.seed)
    jobs, draw = [], 0
    while len(jobs) < a.count:
        p, init, t_end = vd.random_set(rng)
        draw += 1
        V = to_dimensionless(p).V
        if (V < 1.0) if a.regime == "low" else (V >= 3.0):
            jobs.append((a.regime, draw, p, init, t_end))
    if a.jobs > 1:
        with Pool(a.jobs) as pool:
            rows = pool.map(one, jobs)
    else:
        rows = [one(j) for j in jobs]
    rows.sort(key=lambda r: r["V"])
    levels = LOW if a.regime == "low" else HIGH
    head = "steps per T_n" if a.regime == "low" else "theta"
    print(f"regime {a.regime}, seed {a.seed}: true error / estimate in % at each level "
          f"({head}), the worst quantity")
    print("| draw | V | L | Sigma | slip share | "
          + " | ".join(f"{head} {lv}" for lv in levels) + " |")
    print("|---" * (5 + len(levels)) + "|")
    for r in rows:
        # "R": the energy residual above its tolerance (the run warns on it)
        cells = [f"{x['true'] * 100:.2f} / {x['estimate'] * 100:.2f} {x['worst']}"
                 + (" R" if x["residual"] > TOL else "") for x in r["levels"]]
        print(f"| {r['draw']} | {r['V']:.3g} | {r['L']:.3g} | {r['Sigma']:.3g} | "
              f"{r['slip_share']:.2f} | " + " | ".join(cells) + " |")
    for i, lv in enumerate(levels):
        ok = sum(r["levels"][i]["true"] <= ACC for r in rows)
        print(f"{head} {lv}: {ok} of {len(rows)} within {ACC:g}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
