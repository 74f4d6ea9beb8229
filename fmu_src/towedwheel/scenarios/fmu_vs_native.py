"""Scenario fmu_vs_native: the FMU through fmpy against the native solver.

Same parameters, same initial state, same (constant) inputs; the native solver runs on
its own time grid and is sampled at the communication points exactly as the FMU samples
itself (``cosim.native_zoh_run``). Reports the largest difference in psi and the wall
times; plots both and their difference.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..cosim import ALL_NAMES, native_zoh_run
from ..nonlinear.options import SolverOptions
from ..nonlinear.solver import make_solver
from ..params import TowedWheelParams
from .spec import RunContext
from ..fields import Range, param, validate
from ..fmu_build import ensure_fmu
from .fmu_runner import run_fmu
from ..importer import unzipped


__all__ = ["FmuVsNativeSettings", "run"]


@dataclass(frozen=True)
class FmuVsNativeSettings:
    """fmu_vs_native: the FMU through fmpy against the native solver."""

    t_end: float = param("s", "simulated time", Range(0.1, 1e4), 20.0)
    h: float = param("s", "communication step", Range(1e-5, 1.0), 1e-3)
    psidot0: float = param("rad/s", "initial caster angular velocity", Range(-100.0, 100.0), -2.0)
    tolerance: float = param("rad", "largest allowed |psi_FMU - psi_native|", Range(0.0, 1.0),
                             1e-9)

    def __post_init__(self) -> None:
        validate(self)


def run(p: TowedWheelParams, s: FmuVsNativeSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    fdir = unzipped(ensure_fmu(ctx.fmu))
    t0 = time.perf_counter()
    r = run_fmu(fdir, p, t_end=s.t_end, h=s.h, psidot0=s.psidot0,
                outputs=["psi", "psidot", "W_slip", "P_slip"])
    wall_fmu = time.perf_counter() - t0
    t = r["time"]
    t0 = time.perf_counter()
    solver = make_solver(p, SolverOptions(), psidot0=s.psidot0, v=p.v)
    ref = native_zoh_run(solver, t, np.tile([p.v, 0.0, 0.0], (t.size, 1)))
    wall_nat = time.perf_counter() - t0
    psi_n = ref[:, ALL_NAMES.index("psi")]
    d = r["psi"] - psi_n
    with (out / "fmu_vs_native.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "psi_fmu", "psi_native", "difference"])
        w.writerows(zip(t, r["psi"], psi_n, d))
    summary = {"scenario": "fmu_vs_native", "t_end_s": s.t_end, "h_s": s.h,
               "max_abs_diff_psi_rad": float(np.max(np.abs(d))),
               "max_abs_diff_W_slip_j": float(np.max(np.abs(
                   r["W_slip"] - ref[:, ALL_NAMES.index("W_slip")]))),
               "tolerance_rad": s.tolerance,
               "agree": bool(np.max(np.abs(d)) <= s.tolerance),
               "wall_fmu_s": wall_fmu, "wall_native_s": wall_nat}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax[0].plot(t, r["psi"], "k-", lw=1.2, label="FMU (fmpy)")
    ax[0].plot(t, psi_n, "--", color="tab:orange", lw=0.8, label="native")
    ax[0].set_ylabel("psi [rad]")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, d, "k-", lw=0.6)
    ax[1].set_ylabel("FMU - native [rad]")
    ax[1].set_xlabel("t [s]")
    ax[1].set_title(f"max |difference| = {summary['max_abs_diff_psi_rad']:.2e} rad", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "fmu_vs_native.png", dpi=110)
    plt.close(fig)
    return summary
