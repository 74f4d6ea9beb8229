"""The verdict on random realistic sets (issue 25, item 4): accurate, or it warns.

    python benchmarks/study_verdict.py [--count 30] [--seed 1] [--accuracy 0.02]
                                       [--reference-step 1] [--refine 0] [--hitch-sway 0]
                                       [--psi0 X] [--speed-profile accel|brake|stopgo]
                                       [--declare-v-min] [--mesh-check] [--out FILE.json]

Draws ``--count`` parameter sets (``towedwheel.nonlinear.verdict.random_set``: v 0.2-40
m/s, l 0.02-5 m, a 0.005-0.15 m, sigma 1-8 a, k 1e4-1e8 N/m^2, F_z 50-3e4 N, caster
frequency 1-30 Hz, b = 1.6 ms k, a disturbance of 0.05 rad), runs each at the library's
defaults (the mesh-and-step rule, the error estimate beside it) and against the converged
value of every quantity the estimate covers (Richardson from three runs refined by 2 in
the mesh and the step together, starting at the default run's n and dt), and classifies:

- accurate and silent (as it should be);
- warned and inaccurate (as it should be);
- warned but accurate (a false alarm);
- silent but inaccurate (a miss: the estimate failed).

``--hitch-sway A``: each set starts at rest (psi = 0) and its hitch sways laterally,
w(t) = A v sin(0.8 omega_n t) (``verdict.hitch_sway``; the run and its reference alike):
the estimate under hitch motion, the FMUs' other input.

``--speed-profile P``: the towing speed varies in the run as a towing vehicle makes it
(``verdict.speed_profile``: held until 0.2 t_end, then a cosine ramp over min(3 s, 0.3
t_end): "accel" 0.3 v to v, "brake" v to 0.2 v, "stopgo" v to rest, held min(1 s, 0.1
t_end), and back; the run and its reference alike, the reference's fixed step from the
run's smallest).  ``--declare-v-min``: with it, v_min is the profile's slowest speed
(``verdict.profile_v_min``), so the mesh is chosen for it.  The column "range" says
whether the run's summary has ``speed_range_note`` (the hitch below the mesh's range;
"alone": the only warning of the run).

``--mesh-check``: each run is also compared with the same step on a mesh 4x finer
(``verdict.mesh_alone``) and is inaccurate where it differs from that by more than the
accuracy: the diagonal reference is blind to slip the mesh does not resolve (small
disturbances, ``--psi0``, ``--hitch-sway``).  The column "mesh alone" is that difference;
the counts say how many verdicts it changed.

``--refine K``: each run is ``simulate(refine=K)`` (re-runs at a finer step while it
warns) and is judged at its last run's n and dt; a set whose reference would need a step
below the work bound is listed as "no reference".  Prints the table and the counts;
``--out`` writes the raw rows.  The last column: the run's largest |F_y| over the
friction limit mu_s F_z ("beyond": the model is outside its range there, whatever the
verdict; docs/nonlinear_model.md, "Beyond the friction limit").  Minutes: the converged references cost 21 default runs
each.  Not a test (tests/test_error_estimate.py runs a
small sample of its own).
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import json
import time

import numpy as np

from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.verdict import (CATEGORIES, SPEED_PROFILES, check_set, hitch_sway,
                                          profile_v_min, random_set, speed_profile)
from towedwheel.params import ParameterError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--accuracy", type=float, default=0.02)
    ap.add_argument("--reference-step", type=float, default=1.0,
                    help="the reference's coarsest step as a fraction of the run's (0.5: "
                         "one level further converged, twice the cost)")
    ap.add_argument("--refine", type=int, default=0,
                    help="simulate(refine=K): re-runs at a finer step while the run warns "
                         "(the verdict is of the last run)")
    ap.add_argument("--hitch-sway", type=float, default=0.0,
                    help="instead of the disturbance psi(0) = 0.05 rad, a lateral hitch sway "
                         "from rest: w(t) = A v sin(0.8 omega_n t), A this fraction "
                         "(verdict.hitch_sway; 0: off)")
    ap.add_argument("--psi0", type=float, default=None,
                    help="the disturbance psi(0) in rad instead of the sets' 0.05 (a small "
                         "one: the sliding zones at the patch's edges narrower than a cell)")
    ap.add_argument("--speed-profile", choices=SPEED_PROFILES, default=None,
                    help="the towing speed varies in the run (verdict.speed_profile): accel "
                         "0.3 v -> v, brake v -> 0.2 v, stopgo v -> 0 -> v")
    ap.add_argument("--declare-v-min", action="store_true",
                    help="with --speed-profile: declare the profile's slowest speed in v_min")
    ap.add_argument("--mesh-check", action="store_true",
                    help="also judge each run against the same step on a 4x finer mesh "
                         "(verdict.mesh_alone; one more run per set at 4x the run's work)")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.declare_v_min and not a.speed_profile:
        ap.error("--declare-v-min needs --speed-profile (a constant speed is its own range)")
    if a.speed_profile and (a.hitch_sway or a.refine):
        ap.error("--speed-profile takes neither --hitch-sway nor --refine (a re-run needs "
                 "constant inputs)")
    rng = np.random.default_rng(a.seed)
    rows = []
    mc = " mesh alone |" if a.mesh_check else ""
    print("| # | V | L | Sigma | n | dt [s] | estimate | true error | worst quantity |" + mc
          + " verdict | x real time | max abs F_y / (mu_s F_z) | range |")
    print("|" + "---|" * (14 if a.mesh_check else 13))
    for k in range(a.count):
        p, init, t_end = random_set(rng)
        inputs = None
        if a.psi0 is not None:
            init = dict(init, psi0=a.psi0)
        if a.hitch_sway:
            init, inputs = {"psi0": 0.0, "psidot0": 0.0}, hitch_sway(p, a.hitch_sway)
        options = None
        if a.speed_profile:
            inputs = speed_profile(p, a.speed_profile, t_end)
            options = SolverOptions(accuracy=a.accuracy, v_min=profile_v_min(
                p, a.speed_profile) if a.declare_v_min else 0.0)
        t0 = time.perf_counter()
        try:
            r = check_set(p, init, t_end, accuracy=a.accuracy, options=options,
                          reference_step=a.reference_step, refine=a.refine, inputs=inputs,
                          mesh_check=a.mesh_check)
        except ParameterError as e:
            # the run was accepted; its converged reference (dt/4) is beyond the work
            # bound (a refined run at the 1e-6 s floor): no verdict for this set
            print(f"| {k} | | | | | | | | |{' |' if a.mesh_check else ''} no reference: {e} "
                  f"| | | |", flush=True)
            continue
        r["wall_s"] = time.perf_counter() - t0
        r["set"] = k
        rows.append(r)
        runs = f" ({r['runs']} runs)" if r.get("runs", 1) > 1 else ""
        print(f"| {k} | {r['V']:.3g} | {r['L']:.3g} | {r['Sigma']:.3g} | {r['n']} | "
              f"{r['dt']:.3g} | {r['estimate']:.3g} | {r['true_error']:.3g} | "
              f"{r['worst']} |"
              + (f" {r['mesh_error']:.3g} ({r['mesh_worst']}) |" if a.mesh_check else "")
              + f" {r['category']}{runs} |"
              f" {r['realtime_factor']:.0f} | "
              f"{r.get('friction_ratio', 0.0):.3g}"
              f"{' (beyond)' if r.get('friction_exceeded') else ''} | "
              f"{('below, alone' if r.get('range_only') else 'below') if r.get('speed_range') else ''} |", flush=True)
    counts = {c: sum(r["category"] == c for r in rows) for c in CATEGORIES}
    print("\n" + ", ".join(f"{c}: {v}" for c, v in counts.items())
          + f"; beyond the friction limit: {sum(bool(r.get('friction_exceeded')) for r in rows)}"
          f" of {len(rows)}")
    if a.mesh_check:
        changed = [r for r in rows if r["diagonal_accurate"] and r["mesh_error"] > a.accuracy]
        print(f"the mesh-alone check made {len(changed)} of the diagonal's accurate runs "
              f"inaccurate: " + (", ".join(f"#{r['set']} ({r['category']})"
                                           for r in changed) or "none"))
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"rows": rows, "counts": counts}, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
