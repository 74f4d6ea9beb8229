"""Scenario vehicle_lane_change: the towing vehicle's double lane change, two-way coupled.

The coupled system is the one described in ``scenarios/vehicle/OspSystemStructure.xml``
(the nonlinear planar vehicle TowingVehicle.fmu, manoeuvre 3: the double lane change at
the held speed U0, behind it TowedWheel with the rig of Table 2 at l = 0.3 m; the hitch
velocity and acceleration in the ground frame go to the trailer, its hitch force comes
back).  At a speed inside and one outside the towed wheel's unstable island it runs in
the project's fmpy master (Jacobi, fixed communication step) and in OSP libcosim;
writes the paths of the vehicle and of the hitch, the caster angle, the hitch force and
the micro-slip power, the agreement of the two masters and the energy bookkeeping
across the hitch:

    int F_hitch . V_hitch dt = W_tow(T) - W_tow(0) + G(T) - G(0),
    G = m |V_hitch|^2 / 2 - m l_c psidot (V_hitch . e_y),   e_y = (-sin psi, cos psi),

(TowedWheel's W_tow is the work in the frame translating with the hitch; G is the
kinetic-energy coupling term between the two frames: docs/vehicle_cosim.md).  The linear
TowingCar.fmu (``vehicle.bicycle``) is no longer part of the scenario; it remains as an
FMU of its own.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..master import run_libcosim_isolated, run_master
from ..system import read_osp, with_overrides
from ..params import TowedWheelParams
from .spec import RunContext, check_points
from ..fields import Range, check_boolean, param, validate
from ..resources import scenario_dir
from ..fmu_build import ensure_fmu

from ..system import SystemStructure

__all__ = ["VehicleLaneChangeSettings", "run", "RECORD", "system_for", "hitch_energy_check", "trailer_value"]


@dataclass(frozen=True)
class VehicleLaneChangeSettings:
    """vehicle_lane_change: the nonlinear planar towing vehicle's double lane change
    (TowingVehicle manoeuvre 3, scenarios/vehicle/OspSystemStructure.xml) with the towed
    wheel, both masters; the speed, the offset and the communication step override the
    description's values."""

    v_inside: float = param("m/s", "speed inside the towed wheel's unstable island (the "
                            "vehicle's held speed U0)",
                            Range(0.01, 100.0), 0.6)
    v_outside: float = param("m/s", "speed outside the island", Range(0.01, 100.0), 0.3)
    t_end: float = param("s", "simulated time at v_inside; the run at v_outside lasts "
                         "t_end v_inside/v_outside, so that both cover the same path",
                         Range(0.1, 1e4), 20.0)
    h: float = param("s", "communication step of both masters", Range(1e-5, 0.1), 1e-3)
    lane_offset: float = param("m", "lateral offset of the double lane change",
                               Range(-20.0, 20.0), 0.3)
    libcosim: bool = field(default=True, metadata={
        "description": "also run the system in OSP libcosim (libcosimpy)"})

    def __post_init__(self) -> None:
        validate(self)
        check_boolean(self, "libcosim")
        # the run at v_outside lasts t_end v_inside / v_outside
        check_points(self, t_value=self.t_end * max(1.0, self.v_inside / self.v_outside))

RECORD = {"car": ["X", "Y", "X_hitch", "Y_hitch", "psi_c", "U", "v_hitch_x", "v_hitch_y",
                  "a_hitch_x", "a_hitch_y", "P_hitch", "delta_applied"],
          "trailer": ["psi", "psidot", "F_hitch_x", "F_hitch_y", "P_slip", "P_tow", "W_tow",
                      "W_slip"]}


def system_for(v: float, s: VehicleLaneChangeSettings, fmu: str | Path | None = None,
               car_fmu: str | Path | None = None, h: float | None = None) -> SystemStructure:
    base = read_osp(scenario_dir() / "vehicle" / "OspSystemStructure.xml")
    base.simulators["trailer"] = ensure_fmu(fmu).resolve()
    base.simulators["car"] = ensure_fmu(car_fmu, "TowingVehicle").resolve()
    return with_overrides(base, {"car": {"U0": v, "lane_offset": s.lane_offset},
                                 "trailer": {"v_hitch_x": v}}, h if h is not None else s.h)


def trailer_value(system: SystemStructure, name: str) -> float:
    """The value the trailer FMU runs with: the system's initial value if it sets one,
    else the start value in the FMU's model description (never a default of our own)."""
    init = system.initial.get("trailer", {})
    if name in init:
        return float(init[name])  # type: ignore[arg-type]  # a Real parameter's value
    from fmpy.model_description import read_model_description
    md = read_model_description(str(system.simulators["trailer"]))
    for var in md.modelVariables:
        if var.name == name:
            return float(var.start)
    raise KeyError(f"the trailer FMU has no variable '{name}'")


def hitch_energy_check(r: dict[str, Any], m: float, l_c: float,
                       velocity: Any = ("car.v_hitch_x", "car.v_hitch_y")) -> dict[str, Any]:
    """Hitch work against W_tow + dG, docs/vehicle_cosim.md; ``velocity`` names the
    recorded columns of the hitch velocity in the ground frame (recorded at every
    communication point of a Jacobi run).

    Three samplings of the hitch work: ``W_hitch_j``, the trapezoid of F . V at the
    communication points; ``W_delivered_j``, what the vehicle delivers (it holds the
    force F_k over step k and moves its hitch by the trapezoid of its velocity);
    ``W_received_j``, what the trailer receives (it holds the velocity V_k over step k,
    the trapezoid of its force).  Their difference ``splitting_j`` is the energy the
    coupling creates (> 0) or destroys at the interface: first order in h.
    ``trailer_residual_j`` = W_received - W_tow - dG (G with the velocity the trailer
    held over the last step) is the trailer's own discretisation error."""
    t = r["time"]
    v, w = r[velocity[0]], r[velocity[1]]
    Fx, Fy = r["trailer.F_hitch_x"], r["trailer.F_hitch_y"]
    dt = np.diff(t)
    P = Fx * v + Fy * w
    W_hitch = float(np.sum(0.5 * (P[1:] + P[:-1]) * dt))
    W_deliv = float(np.sum((Fx[:-1] * (v[1:] + v[:-1]) + Fy[:-1] * (w[1:] + w[:-1]))
                           * 0.5 * dt))
    W_recv = float(np.sum(((Fx[1:] + Fx[:-1]) * v[:-1] + (Fy[1:] + Fy[:-1]) * w[:-1])
                          * 0.5 * dt))
    psi, om = r["trailer.psi"], r["trailer.psidot"]

    def G(k, j):       # velocity sample k, trailer state j
        return (0.5 * m * (v[k] ** 2 + w[k] ** 2)
                - m * l_c * om[j] * (-v[k] * np.sin(psi[j]) + w[k] * np.cos(psi[j])))

    W_tow = float(r["trailer.W_tow"][-1] - r["trailer.W_tow"][0])
    dG = float(G(-1, -1) - G(0, 0))
    dG_held = float(G(-2, -1) - G(0, 0)) if t.size > 1 else dG
    scale = float(np.sum(np.abs(P[1:]) * dt)) or 1.0
    return {"W_hitch_j": W_hitch, "W_tow_j": W_tow, "delta_G_j": dG,
            "residual_j": W_hitch - W_tow - dG,
            "relative_residual": (W_hitch - W_tow - dG) / scale,
            "W_delivered_j": W_deliv, "W_received_j": W_recv,
            "splitting_j": W_deliv - W_recv,
            "trailer_residual_j": W_recv - W_tow - dG_held}


def masters_psi_diff(a: dict[str, Any], b: dict[str, Any]) -> np.ndarray:
    """|psi_a - psi_b| of the trailer in two masters' records (over the common length)."""
    n = min(a["trailer.psi"].size, b["trailer.psi"].size)
    return np.abs(a["trailer.psi"][:n] - b["trailer.psi"][:n])


def write_record_csv(path: Path, r: dict[str, Any], record: dict[str, Any]) -> None:
    """A master's record as CSV: time, then ``instance.variable`` columns."""
    with path.open("w", newline="") as fh:
        wr = csv.writer(fh)
        keys = ["time"] + [f"{a}.{b}" for a, bs in record.items() for b in bs]
        wr.writerow(keys)
        wr.writerows(zip(*[r[k] for k in keys]))


def run(p: TowedWheelParams, s: VehicleLaneChangeSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    results: dict[Any, Any] = {}
    summary: dict[str, Any] = {"scenario": "vehicle_lane_change", "runs": {}}
    for where, v in (("inside", s.v_inside), ("outside", s.v_outside)):
        system = system_for(v, s, ctx.fmu, ctx.car_fmu)
        m, l_c = (trailer_value(system, k) for k in ("m", "l_c"))
        wheel: dict[str, Any] = {k: trailer_value(system, k) for k in ("l", "a", "sigma")}
        wheel["v_low"] = system.initial.get("car", {}).get("v_low")
        t_end = s.t_end * s.v_inside / v          # the same path length at both speeds
        r = run_master(system, t_end, record=RECORD)
        results[(where, "fmpy")] = r
        entry = {"v_m_s": v, "t_end_s": t_end,
                 "max_abs_Y_hitch_m": float(np.max(np.abs(r["car.Y_hitch"]))),
                 "max_abs_psi_rad": float(np.max(np.abs(r["trailer.psi"]))),
                 "max_abs_hitch_force_y_n": float(np.max(np.abs(r["trailer.F_hitch_y"]))),
                 "mean_slip_power_w": float(np.mean(r["trailer.P_slip"])),
                 "energy": hitch_energy_check(r, m, l_c)}
        if s.libcosim:
            lc = run_libcosim_isolated(system, t_end, record=RECORD)
            results[(where, "libcosim")] = lc
            entry["max_abs_diff_psi_masters_rad"] = float(np.max(masters_psi_diff(lc, r)))
        summary["runs"][where] = entry
        write_record_csv(out / f"lane_change_{where}.csv", r, RECORD)
    _figure(out / "vehicle_lane_change.png", results, s, wheel)
    return summary


def _figure(path, results, s, wheel) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..vehicle.bicycle import lane_path
    from ..vehicle.params import PlanarCarParams

    fig, ax = plt.subplots(4, 1, figsize=(8.5, 12.5))
    colour = {"inside": "tab:blue", "outside": "tab:green"}
    dark = {"inside": "navy", "outside": "darkgreen"}      # libcosim, dashed on top
    for (where, master), r in results.items():
        v = r["car.U"][0]
        col = colour[where]
        if master == "fmpy":
            wide = dict(lw=1.6) if where == "inside" else dict(lw=3.0, alpha=0.45)
            ax[0].plot(r["car.X"], r["car.Y"], "-", color=col, **wide,
                       label=f"vehicle CG, {where} the island (v = {v:.2g} m/s)")
            ax[0].plot(r["car.X_hitch"], r["car.Y_hitch"], ":", color=col, **wide,
                       label=f"hitch, {where} the island (v = {v:.2g} m/s)")
            style = dict(ls="-", lw=1.6, color=col)
        else:
            style = dict(ls="--", lw=0.9, color=dark[where])
        lab = f"{where} the island, v = {v:.2g} m/s, {master}"
        ax[1].plot(r["time"], r["trailer.psi"], label=lab, **style)
        ax[2].plot(r["time"], r["trailer.F_hitch_y"], label=lab, **style)
        ax[3].plot(r["time"], r["trailer.P_slip"], label=lab, **style)
    car = PlanarCarParams(lane_offset=s.lane_offset)     # the description keeps its geometry
    Xs = np.linspace(0.0, max(r["car.X"][-1] for r in results.values()), 600)
    # the steering's reference path over the CG's path length s; the rear axle (b_r
    # behind the CG, path length ~ s) follows it, at X = s - b_r
    ax[0].plot(Xs - car.b_r, lane_path(Xs, car)[0], "k--", lw=0.8,
               label="reference path of the steering, as the rear axle follows it")
    ax[0].set_xlabel("X [m]")
    ax[0].set_ylabel("Y [m]")
    ax[0].set_title("paths of the vehicle's CG and of the hitch (both speeds nearly "
                    "coincide)", fontsize=9)
    ax[0].text(0.01, 0.03, "Steering: the feed-forward of the path's curvature (no path "
               "feedback); at this walking speed\nthe vehicle moves kinematically, its CG "
               "runs outside the path by about b psi_c (b = 1.5 m).",
               transform=ax[0].transAxes, fontsize=7, va="bottom")
    # room below the paths for the note and above them for the legend: the hitch's paths
    # too (from the CG's alone, the hitch's dip ran through the note)
    lo = min(float(np.min(r[k])) for r in results.values() for k in ("car.Y", "car.Y_hitch"))
    hi = max(float(np.max(r[k])) for r in results.values() for k in ("car.Y", "car.Y_hitch"))
    # (0.3 below and 0.35 above once: the legend's five rows covered the top of the paths)
    ax[0].set_ylim(lo - 0.45 * (hi - lo), hi + 0.85 * (hi - lo))
    ax[1].set_ylabel("caster angle psi [rad] (ground frame)")
    ax[2].set_ylabel("hitch force F_hitch_y [N] (ground frame)")
    ax[3].set_ylabel("micro-slip power P_slip [W]")
    for a in ax[1:]:
        a.set_xlabel("t [s] (the slower run lasts longer: same path)")
    ax[0].legend(fontsize=7, loc="upper right")
    for a in ax[1:]:
        a.legend(fontsize=7)
    fig.suptitle(f"vehicle_lane_change: {s.lane_offset:g} m double lane change, "
                 f"TowingVehicle (planar, Magic-Formula axles)\n+ towed wheel l = "
                 f"{wheel['l']:g} m, a = {wheel['a']:g} m, sigma = {wheel['sigma']:g} m "
                 f"(Table 2 rig), h = {s.h:g} s"
                 + (f", vehicle's v_low = {wheel['v_low']:g} m/s" if wheel["v_low"] else ""),
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
