"""Scenario fmu_vs_native: the FMU through fmpy against the native solver.

Same parameters, same initial state, same (constant) inputs; the native solver runs on
its own time grid and is sampled at the communication points exactly as the FMU samples
itself (``cosim.native_zoh_run``).  Every output of the FMU that the native solver also
gives is compared and judged, each against its own scale:

- at every communication point, the 35 driver outputs of ``cosim.ALL_NAMES`` (psi, the
  forces, the powers, the works, the profile, psi_rel; the driver's stored energy ``E`` is
  the FMU's ``E_stored``, already among them, so the FMU's ``E_dissipated`` is compared in
  its place, against W_visc + W_slip), and ``energy_residual`` (from the native run's
  interpolated energies, as ``CoSimDriver.energy_residual``);
- at the end, the error estimate (``error_max``, ``error_psi``, ``error_F_y``,
  ``error_P_slip`` against ``solver.error_estimate()``), ``n_mesh`` and ``dt_step``.

An output agrees when its largest |FMU - native| is at most ``tolerance`` times its
largest |native| value over the run (a relative band: the outputs differ in unit and
size; an output that is zero throughout must be zero in the FMU too).  ``agree`` is true
when every output agrees; the summary names the worst one and those that do not agree.
Both run the same compiled core on the same grid, so the differences are zero in
practice.  Plots psi of both and the difference.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..cosim import ALL_NAMES, ENERGY_NAMES, energy_residual_of, native_zoh_run
from ..nonlinear.options import SolverOptions
from ..nonlinear.solver import make_solver
from ..params import TowedWheelParams, to_dimensionless
from .spec import RunContext, check_points
from ..fields import Range, param, validate
from ..fmu_build import ensure_fmu
from .fmu_runner import run_fmu
from ..importer import unzipped


__all__ = ["FmuVsNativeSettings", "compare", "run"]


@dataclass(frozen=True)
class FmuVsNativeSettings:
    """fmu_vs_native: the FMU through fmpy against the native solver."""

    t_end: float = param("s", "simulated time", Range(0.1, 1e4), 20.0)
    h: float = param("s", "communication step", Range(1e-5, 1.0), 1e-3)
    psidot0: float = param("rad/s", "initial caster angular velocity", Range(-100.0, 100.0), -2.0)
    tolerance: float = param("1", "largest allowed |FMU - native| of every output, relative "
                             "to its largest |native| value", Range(0.0, 1.0), 1e-9)

    def __post_init__(self) -> None:
        validate(self)
        check_points(self)


#: the FMU's name of a driver output where the two differ (the driver's E is the stored
#: energy, which the FMU gives once, as E_stored; its E_dissipated is compared instead)
_FMU_NAME = {"E": "E_dissipated"}


def _native_columns(ref: np.ndarray, E0: float) -> dict[str, np.ndarray]:
    """The native run's columns under the FMU's names: ALL_NAMES, E_dissipated for E, and
    energy_residual (the closure error of the interpolated energies relative to the
    dissipated energy, 0 while nothing is dissipated: CoSimDriver.energy_residual)."""
    col = {name: ref[:, i] for i, name in enumerate(ALL_NAMES)}
    cols = {_FMU_NAME.get(name, name): c for name, c in col.items()}
    cols["E_dissipated"] = col["W_visc"] + col["W_slip"]
    cols["energy_residual"] = energy_residual_of([col[n] for n in ENERGY_NAMES], E0)
    return cols


def compare(fmu: dict[str, np.ndarray], native: dict[str, np.ndarray],
            tolerance: float) -> dict[str, Any]:
    """Each output's largest |FMU - native| and its scale (largest |native|); agree per
    output when the difference is at most tolerance x scale.  ``native`` holds the time
    series or final values to compare, ``fmu`` the FMU's columns (a final value is
    compared with the FMU's last row)."""
    per: dict[str, dict[str, float | bool]] = {}
    for name, ref in native.items():
        ref = np.asarray(ref, dtype=float)
        got = np.asarray(fmu[name], dtype=float)
        if ref.ndim == 0:
            got = got[-1:]
        d = float(np.max(np.abs(got - ref)))
        scale = float(np.max(np.abs(ref)))
        per[name] = {"max_abs_diff": d, "scale": scale,
                     "relative_diff": d / scale if scale > 0.0 else (0.0 if d == 0.0
                                                                     else float("inf")),
                     "agree": bool(d <= tolerance * scale)}   # NaN fails
    worst = max(per, key=lambda k: per[k]["relative_diff"])
    return {"outputs": per, "outputs_compared": len(per), "worst_output": worst,
            "max_relative_diff": per[worst]["relative_diff"],
            "disagree": [k for k, v in per.items() if not v["agree"]],
            "agree": all(v["agree"] for v in per.values())}


def run(p: TowedWheelParams, s: FmuVsNativeSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    fdir = unzipped(ensure_fmu(ctx.fmu))
    t0 = time.perf_counter()
    r = run_fmu(fdir, p, t_end=s.t_end, h=s.h, psidot0=s.psidot0)
    wall_fmu = time.perf_counter() - t0
    t = r["time"]
    t0 = time.perf_counter()
    solver = make_solver(p, SolverOptions(), psidot0=s.psidot0, v=p.v)
    ref = native_zoh_run(solver, t, np.tile([p.v, 0.0, 0.0], (t.size, 1)))
    wall_nat = time.perf_counter() - t0
    native: dict[str, Any] = _native_columns(ref, solver.E0)
    est = solver.error_estimate()
    for key in ("max", "psi", "F_y", "P_slip"):
        # -1: no estimator (the FMU's convention for an estimate that is not made)
        native[f"error_{key}"] = np.float64(est[key] if est.get(key) is not None else -1.0)
    native["n_mesh"] = np.float64(solver.n)
    native["dt_step"] = np.float64(solver.dt)
    cmp = compare(r, native, s.tolerance)
    psi_n = native["psi"]
    d = r["psi"] - psi_n
    with (out / "fmu_vs_native.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "psi_fmu", "psi_native", "difference"])
        w.writerows(zip(t, r["psi"], psi_n, d))
    with (out / "fmu_vs_native_outputs.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["output", "max_abs_diff", "scale", "relative_diff", "agree"])
        for name, v in cmp["outputs"].items():
            w.writerow([name, v["max_abs_diff"], v["scale"], v["relative_diff"], v["agree"]])
    summary = {"scenario": "fmu_vs_native", "t_end_s": s.t_end, "h_s": s.h,
               "max_abs_diff_psi_rad": cmp["outputs"]["psi"]["max_abs_diff"],
               "max_abs_diff_W_slip_j": cmp["outputs"]["W_slip"]["max_abs_diff"],
               "tolerance": s.tolerance,
               "outputs_compared": cmp["outputs_compared"],
               "worst_output": cmp["worst_output"],
               "max_relative_diff": cmp["max_relative_diff"],
               "disagree": cmp["disagree"], "agree": cmp["agree"],
               "wall_fmu_s": wall_fmu, "wall_native_s": wall_nat}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax[0].plot(t, r["psi"], "k-", lw=1.2, label="FMU (fmpy)")
    ax[0].plot(t, psi_n, "--", color="tab:orange", lw=0.8, label="native")
    ax[0].set_ylabel("psi [rad]")
    ax[0].legend(fontsize=8)
    dl = to_dimensionless(p)
    ax[0].set_title(f"FMU against the native solver: v = {p.v:g} m/s, l = {p.l:g} m "
                    f"(V = {dl.V:.3g}, L = {dl.L:.3g}), h = {s.h:g} s", fontsize=9)
    ax[1].plot(t, d, "k-", lw=0.6)
    ax[1].set_ylabel("FMU - native [rad]")
    ax[1].set_xlabel("t [s]")
    verdict = ("all agree" if cmp["agree"]
               else f"{len(cmp['disagree'])} disagree: {', '.join(cmp['disagree'][:4])}")
    ax[1].set_title(f"psi: max |difference| = {summary['max_abs_diff_psi_rad']:.2e} rad; "
                    f"{cmp['outputs_compared']} outputs, largest relative difference "
                    f"{cmp['max_relative_diff']:.2e} ({cmp['worst_output']}), {verdict}",
                    fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fmu_vs_native.png", dpi=110)
    plt.close(fig)
    return summary
