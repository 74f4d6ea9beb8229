"""FMU overhead: the 20 s micro-shimmy run at M through fmpy against the native solver.

Prints wall times and ratios measured in the same run (the machine is noisy: read the
ratios). Rows:
- native, batch: the solver's compiled batch runner over the whole run (no communication);
- native, driver: the same solver through ``CoSimDriver`` at the communication step h
  (what a Python master does without FMI);
- FMU via fmpy: ``fmpy.simulate_fmu`` with output_interval h, recording 3 outputs, and
  recording all of them (fmpy's default);
- the floor: an empty pythonfmu FMU (doStep does nothing) through the same fmpy loop,
  i.e. the cost of fmpy + pythonfmu per communication step that no FMU can avoid.

    python benchmarks/bench_fmu.py [--t-end 20]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fmpy  # noqa: E402

import build_fmu  # noqa: E402
from towedwheel.cosim import CoSimDriver  # noqa: E402
from towedwheel.nonlinear.solver import make_solver  # noqa: E402
from towedwheel.params import SolverOptions, TowedWheelParams  # noqa: E402


def best_of(fn, reps=3):
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    p = TowedWheelParams()
    T = args.t_end
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmu.build(Path(tmp))
        unz = Path(tmp) / "unz"
        fmpy.extract(str(fmu), str(unz))

        def native_batch():
            s = make_solver(p, SolverOptions(), psidot0=-2.0)
            s.run(int(np.ceil(T / s.dt)), every=10)

        def native_driver(h):
            s = make_solver(p, SolverOptions(), psidot0=-2.0)
            d = CoSimDriver(s)
            n = int(round(T / h))
            for i in range(n):
                d.do_step(i * h, h, p.v, 0.0, 0.0)

        def via_fmpy(h, output=("psi", "P_slip", "W_slip")):
            fmpy.simulate_fmu(str(unz), stop_time=T, output_interval=h,
                              start_values={"psidot0": -2.0},
                              output=None if output is None else list(output))

        # the floor: a pythonfmu FMU whose doStep does nothing, through the same fmpy loop
        floor_dir = Path(tmp) / "floor"
        floor_dir.mkdir()
        (floor_dir / "NullSlave.py").write_text(
            "from pythonfmu import Fmi2Slave, Fmi2Causality, Real\n"
            "class NullSlave(Fmi2Slave):\n"
            "    def __init__(self, **kw):\n"
            "        super().__init__(**kw)\n"
            "        for n in ('psi', 'P_slip', 'W_slip'):\n"
            "            setattr(self, n, 0.0)\n"
            "            self.register_variable(Real(n, causality=Fmi2Causality.output))\n"
            "    def do_step(self, t, h):\n"
            "        return True\n")
        from pythonfmu import FmuBuilder
        null_fmu = FmuBuilder.build_FMU(floor_dir / "NullSlave.py", dest=floor_dir)

        def null_fmpy(h):
            fmpy.simulate_fmu(str(null_fmu), stop_time=T, output_interval=h,
                              output=["psi", "P_slip", "W_slip"])

        native_batch()
        via_fmpy(0.1)  # warm-up: compiles the bundled kernels once per process
        tb = best_of(native_batch, args.reps)
        print(f"20 s at M with sliding (t_end = {T:g} s), best of {args.reps}")
        print(f"{'run':28s} {'h [ms]':>7s} {'wall [s]':>9s} {'x real time':>12s} "
              f"{'/ native driver':>16s} {'/ native batch':>15s}")
        print(f"{'native, batch':28s} {'-':>7s} {tb:9.3f} {T / tb:12.0f} {'':>16s} {1.0:15.2f}")
        for h in (1e-3, 1e-2):
            td = best_of(lambda: native_driver(h), args.reps)
            tf = best_of(lambda: via_fmpy(h), args.reps)
            ta = best_of(lambda: via_fmpy(h, None), args.reps)
            t0 = best_of(lambda: null_fmpy(h), args.reps)
            print(f"{'native, CoSimDriver':28s} {h * 1e3:7.0f} {td:9.3f} {T / td:12.0f} "
                  f"{1.0:16.2f} {td / tb:15.2f}")
            print(f"{'FMU via fmpy (3 outputs)':28s} {h * 1e3:7.0f} {tf:9.3f} {T / tf:12.0f} "
                  f"{tf / td:16.2f} {tf / tb:15.2f}")
            print(f"{'FMU via fmpy (all outputs)':28s} {h * 1e3:7.0f} {ta:9.3f} {T / ta:12.0f} "
                  f"{ta / td:16.2f} {ta / tb:15.2f}")
            print(f"{'empty pythonfmu FMU, fmpy':28s} {h * 1e3:7.0f} {t0:9.3f} {T / t0:12.0f} "
                  f"{t0 / td:16.2f} {t0 / tb:15.2f}")


if __name__ == "__main__":
    main()
