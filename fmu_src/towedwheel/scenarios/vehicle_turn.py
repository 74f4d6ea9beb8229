"""Scenario vehicle_turn: the towed wheel behind the nonlinear planar towing vehicle.

TowingVehicle.fmu (``towedwheel.vehicle.planar``, manoeuvre 1: straight, a turn by
``turn_angle`` with steering ``delta0``, straight, then braking at ``brake_decel`` to a
stop) sends the hitch velocity and acceleration in the ground frame (a consistent pair)
to the towed wheel (the scenario's parameter file; by default Table 1, whose point M
speed lies inside the micro-shimmy island); the trailer's hitch force goes back.  Runs in
the project's fmpy master (Jacobi) and in OSP libcosim; writes the paths of the vehicle
and the hitch, the caster angle in the ground frame and relative to the hitch velocity,
the hitch force and the micro-slip power, the agreement of the masters and the energy
bookkeeping across the hitch (hitch work = W_tow + dG, docs/vehicle_cosim.md).

After the stop the vehicle's low-speed damping (planar.py) lets its sway decay; what is
left is the caster's own decaying standstill oscillation (about 2 Hz), which sways the
stopped vehicle on its axles and moves the hitch back and forth at a few mm/s (2.3 mm/s
just after the stop, 0.2 mm/s 2.5 s later).  Below the hold speed of 1 cm/s (twcore.h
``TW_V_HOLD``) the FMUs keep the last direction of motion for psi_rel, so it stays the
caster's angle to the direction the vehicle last drove (docs/vehicle_cosim.md); the
figure's caption says so.  The summary's ``max_abs_psi_rel_moving_rad`` covers the time
the vehicle moves (U > 1 mm/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..master import run_libcosim_isolated, run_master
from ..system import SystemStructure
from ..params import TowedWheelParams
from .spec import RunContext, check_points
from ..fields import Range, check_boolean, nonnegative, param, positive, validate
from ..fmu_build import ensure_fmu
from ..params import fmu_start_values
from .vehicle import hitch_energy_check, masters_psi_diff, write_record_csv


__all__ = ["VehicleTurnSettings", "run", "system_for", "RECORD"]


@dataclass(frozen=True)
class VehicleTurnSettings:
    """vehicle_turn: the towed wheel behind the nonlinear planar vehicle, a turn then a
    braking stop, in both masters."""

    U: float = param("m/s", "the vehicle's speed (at the scenario's parameter point)",
                     Range(0.01, 50.0), 0.2978)
    delta0: float = param("rad", "steering angle of the turn", Range(-0.6, 0.6), 0.6)
    turn_angle: float = param("rad", "heading change of the turn", Range(-7.0, 7.0),
                              math.pi / 2)
    turn_start: float = param("m", "path length before the turn", nonnegative(1e4), 0.3)
    brake_start: float = param("s", "time at which braking to a stop starts",
                               nonnegative(1e5), 26.0)
    brake_decel: float = param("m/s^2", "braking deceleration", positive(20.0), 0.2)
    t_end: float = param("s", "simulated time", Range(0.1, 1e4), 30.0)
    h: float = param("s", "communication step of both masters", Range(1e-5, 0.1), 1e-2)
    v_low: float = param("m/s", "the vehicle's v_low: its axles' low-speed damping acts below "
                         "this speed (1 m/s: at the walking speed of the turn, "
                         "docs/vehicle_cosim.md)", positive(10.0), 1.0)
    libcosim: bool = field(default=True, metadata={
        "description": "also run the system in OSP libcosim (libcosimpy)"})

    def __post_init__(self) -> None:
        validate(self)
        check_boolean(self, "libcosim")
        check_points(self)

RECORD = {"car": ["X", "Y", "psi_c", "U", "v_hitch_x", "v_hitch_y", "a_hitch_x",
                  "a_hitch_y"],
          "trailer": ["psi", "psidot", "psi_rel", "F_hitch_x", "F_hitch_y", "P_slip",
                      "W_tow", "W_slip", "error_max"]}
_HITCH = ("v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y")


def system_for(p: TowedWheelParams, s: VehicleTurnSettings, fmu: str | Path | None = None,
               car_fmu: str | Path | None = None) -> SystemStructure:
    trailer = ensure_fmu(fmu).resolve()
    car = ensure_fmu(car_fmu, "TowingVehicle").resolve()
    conns = [("car", n, "trailer", n) for n in _HITCH]
    conns += [("trailer", n, "car", n) for n in ("F_hitch_x", "F_hitch_y")]
    tr: dict[str, object] = {k: float(v) for k, v in fmu_start_values(p.replace(v=s.U),
                                                                       psidot0=0.0).items()
          if isinstance(v, (int, float)) and not isinstance(v, bool)}
    init: dict[str, dict[str, object]] = {"car": {"manoeuvre": 1.0, "U0": s.U, "delta0": s.delta0,
                    "turn_angle": s.turn_angle, "turn_start": s.turn_start,
                    "brake_start": s.brake_start, "brake_decel": s.brake_decel,
                    "h_max": min(s.h, 1e-2), "v_low": s.v_low},
            "trailer": tr}
    return SystemStructure(base_step=s.h, start_time=0.0,
                           simulators={"car": car, "trailer": trailer},
                           initial=init, connections=conns)


def run(p: TowedWheelParams, s: VehicleTurnSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    system = system_for(p, s, ctx.fmu, ctx.car_fmu)
    r = run_master(system, s.t_end, record=RECORD)
    results = {"fmpy": r}
    t = r["time"]
    moving = r["car.U"] > 1e-3
    summary = {"scenario": "vehicle_turn", "U_m_s": s.U,
               "final_heading_rad": float(r["car.psi_c"][-1]),
               "final_caster_psi_rad": float(r["trailer.psi"][-1]),
               "max_abs_psi_rel_moving_rad": float(np.max(np.abs(
                   r["trailer.psi_rel"][moving]))) if moving.any() else None,
               "stop_time_s": (float(t[np.argmax(~moving & (t > s.brake_start))])
                               if np.any(~moving & (t > s.brake_start)) else None),
               "max_abs_hitch_force_y_n": float(np.max(np.abs(r["trailer.F_hitch_y"]))),
               "W_slip_j": float(r["trailer.W_slip"][-1]),
               # the trailer FMU's error estimate at the end (its warning, if any, is
               # logged once when the estimate first exceeds its accuracy)
               "trailer_error_estimate": float(r["trailer.error_max"][-1]),
               "energy": hitch_energy_check(r, p.m, p.l_c,
                                            velocity=("car.v_hitch_x", "car.v_hitch_y"))}
    if s.libcosim:
        lc = run_libcosim_isolated(system, s.t_end, record=RECORD)
        results["libcosim"] = lc
        diff = masters_psi_diff(lc, r)
        n = diff.size
        summary["max_abs_diff_psi_masters_rad"] = float(np.max(diff))
        # before the braking: the stop is an event (the speed clamps at 0), which a
        # round-off difference between the masters can move by one step
        before = r["time"][:n] < s.brake_start
        summary["max_abs_diff_psi_masters_before_braking_rad"] = float(np.max(diff[before]))
    write_record_csv(out / "vehicle_turn.csv", r, RECORD)
    _figure(out / "vehicle_turn.png", results, p, s)
    return summary


def _figure(path, results, p, s) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..vehicle.params import PlanarCarParams

    r = results["fmpy"]
    car = PlanarCarParams()           # the scenario keeps the vehicle's geometry defaults
    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    a = ax[0, 0]
    a.plot(r["car.X"], r["car.Y"], "-", color="tab:blue", label="vehicle CG")
    # the hitch path from the hitch velocity (the vehicle's own geometry is in its FMU)
    t = r["time"]
    hx = np.concatenate([[0.0], np.cumsum(0.5 * (r["car.v_hitch_x"][1:] +
                                                 r["car.v_hitch_x"][:-1]) * np.diff(t))])
    hy = np.concatenate([[0.0], np.cumsum(0.5 * (r["car.v_hitch_y"][1:] +
                                                 r["car.v_hitch_y"][:-1]) * np.diff(t))])
    x0 = r["car.X"][0] - (car.b_r + car.d_hitch)    # the hitch, behind the CG at t = 0
    a.plot(x0 + hx, hy, ":", color="tab:red", label="hitch (integrated hitch velocity)")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("X [m]")
    a.set_ylabel("Y [m]")
    a.set_title("paths in the ground frame", fontsize=9)
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(t, r["car.psi_c"], "-", color="tab:blue", label="vehicle heading psi_c")
    a.plot(t, r["trailer.psi"], "-", color="k", lw=0.8, label="caster yaw psi (ground)")
    a.plot(t, r["trailer.psi_rel"], "-", color="tab:orange", lw=0.8,
           label="caster angle psi_rel (to the hitch velocity; held below 1 cm/s)")
    if "libcosim" in results:
        a.plot(results["libcosim"]["time"], results["libcosim"]["trailer.psi"], "--",
               color="0.5", lw=0.8, label="caster yaw psi, libcosim")
    a.axvline(s.brake_start, color="0.6", ls=":", lw=0.8)
    a.set_xlabel("t [s]")
    a.set_ylabel("angle [rad]")
    a.set_title("angles (dotted: braking starts); after the stop the hitch sways at a "
                "few mm/s\nwith the caster's decaying oscillation: psi_rel keeps the last "
                "direction of motion", fontsize=8)
    a.legend(fontsize=7)
    a = ax[1, 0]
    a.plot(t, r["trailer.F_hitch_x"], "-", lw=0.8, label="F_hitch_x")
    a.plot(t, r["trailer.F_hitch_y"], "-", lw=0.8, label="F_hitch_y")
    a.set_xlabel("t [s]")
    a.set_ylabel("hitch force on the towed structure [N] (ground frame)")
    a.legend(fontsize=8)
    a = ax[1, 1]
    a.plot(t, r["trailer.P_slip"], "-", lw=0.8, color="tab:purple")
    a.set_xlabel("t [s]")
    a.set_ylabel("micro-slip power P_slip [W]")
    fig.suptitle(f"vehicle_turn: {math.degrees(s.turn_angle):.0f} deg turn at U = "
                 f"{s.U:g} m/s (steering {s.delta0:g} rad), braking {s.brake_decel:g} "
                 f"m/s^2 from {s.brake_start:g} s, vehicle's v_low = {s.v_low:g} m/s;\n"
                 f"towed wheel l = {p.l:g} m, "
                 f"a = {p.a:g} m, sigma = {p.sigma:g} m, sliding on", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
