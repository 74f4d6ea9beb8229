"""The accuracy asked for against the speed it costs, at the envelope's five sets.

    PYTHONPATH=fmu_src python benchmarks/study_accuracy.py [--accuracies 0.02,0.05,0.1]
        [--sets point_M,rig_0.6,...] [--repeat 3]

For each set of ``towedwheel.scenarios.envelope.POINTS`` (its parameter file, disturbance,
run length and window) and each accuracy: the sliding run at the library's defaults with
that ``accuracy`` (the mesh-and-step rule chooses n and dt from it; the error estimate
beside it, as in every run), against the set's converged values, the envelope scenario's
reference (``verdict.converged``: Richardson from the default run's n and dt at the
default accuracy 0.02, refined by 2 and 4 together).  Printed per row: the rule's n and
dt, the amplitude (half the window's peak-to-peak psi) and the mean slip power over the
window against the converged values, the run's error estimate and whether it warned,
and the x real time (best of ``--repeat``) with its ratio to the default accuracy's,
measured in the same run.  What a user gets by asking for less: the speed and the error.
Minutes (the references).  Not a test.
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import os
import time

from towedwheel.nonlinear.options import DEFAULT_ACCURACY, SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.nonlinear.verdict import converged
from towedwheel.scenarios.envelope import POINTS, _window, envelope_params


def row(name: str, accuracy: float, ref: dict, repeat: int) -> dict:
    """One set at one accuracy: the run's n, dt, window values, estimate, verdict, speed."""
    pt, p = POINTS[name], envelope_params(name)
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    best, r = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = simulate(p, SolverOptions(accuracy=accuracy), t_end=pt.t_end, initial=init)
        best = min(best, time.perf_counter() - t0)
    assert r is not None
    amp, ps = _window(r, pt.window)
    return {"set": name, "accuracy": accuracy, "n": r.summary["n"], "dt": r.summary["dt_s"],
            "amp_err": amp / ref["amplitude"] - 1.0, "ps_err": ps / ref["slip_power"] - 1.0,
            "estimate": r.summary["error_estimate"]["max"],
            "warned": bool(r.summary["accuracy_warning"]), "xrt": pt.t_end / best}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--accuracies", default="0.02,0.05,0.1")
    ap.add_argument("--sets", default=",".join(POINTS))
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    accs = [float(x) for x in a.accuracies.split(",")]
    if DEFAULT_ACCURACY not in accs:
        accs.insert(0, DEFAULT_ACCURACY)     # the baseline of the speed ratios
    print("| set | accuracy | n | dt [s] | amplitude vs converged | slip power vs converged "
          "| estimate | warned | x real time | vs accuracy 0.02 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in a.sets.split(","):
        pt, p = POINTS[name], envelope_params(name)
        init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
        base = simulate(p, SolverOptions(), t_end=pt.t_end, initial=init)
        ref = converged(p, init, pt.t_end, base.summary["n"], base.summary["dt_s"],
                        measure=lambda r: dict(zip(("amplitude", "slip_power"),
                                                   _window(r, pt.window))))
        rows = [row(name, acc, ref, a.repeat) for acc in accs]
        x0 = next(r["xrt"] for r in rows if r["accuracy"] == DEFAULT_ACCURACY)
        for r in rows:
            print(f"| {name} | {r['accuracy']:g} | {r['n']} | {r['dt']:.3g} | "
                  f"{100 * r['amp_err']:+.2f} % | {100 * r['ps_err']:+.2f} % | "
                  f"{r['estimate']:.3g} | {'yes' if r['warned'] else 'no'} | "
                  f"{r['xrt']:.0f} | {r['xrt'] / x0:.2f} |", flush=True)
    print(f"\n(load average at the end: {os.getloadavg()[0]:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
