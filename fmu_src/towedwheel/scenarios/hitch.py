"""Scenario hitch_excitation: the towing vehicle moves the hitch laterally.

Two manoeuvres of the king pin, each at a towing speed inside and one outside the
unstable island: a lane change (quintic lateral displacement y(t), smooth velocity and
acceleration) and a linear sine sweep. Inputs w = dy/dt and wdot = d2y/dt2 go to the FMU
(fmpy). Writes the time responses and the frequency responses (H1 estimate from the
sweep) from hitch displacement to caster angle and to lateral hitch force.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..params import ParameterError, TowedWheelParams
from .spec import RunContext, check_points
from ..fields import Range, param, validate
from ..fmu_build import ensure_fmu
from .fmu_runner import run_fmu
from ..importer import unzipped


__all__ = ["HitchSettings", "run", "lane_change", "sine_sweep"]


#: the start of the lane change (s) and the sweep's fewest communication points per period
LANE_START = 1.0
POINTS_PER_PERIOD = 8


@dataclass(frozen=True)
class HitchSettings:
    """hitch_excitation: lane change and sine sweep of the hitch."""

    v_inside: float = param("m/s", "towing speed inside the unstable island", Range(0.001, 100.0),
                            0.6)
    v_outside: float = param("m/s", "towing speed outside the island", Range(0.001, 100.0), 0.3)
    lane_offset: float = param("m", "lateral offset of the lane change", Range(-10.0, 10.0), 0.05)
    lane_duration: float = param("s", "duration of the lane change", Range(0.01, 100.0), 1.0)
    sweep_amplitude: float = param("m", "lateral amplitude of the sine sweep", Range(0.0, 1.0),
                                   0.002)
    f_start: float = param("Hz", "sine sweep start frequency", Range(0.01, 100.0), 0.5)
    f_end: float = param("Hz", "sine sweep end frequency", Range(0.01, 100.0), 8.0)
    t_end: float = param("s", "simulated time of each run", Range(1.0, 1e4), 40.0)
    h: float = param("s", "communication step", Range(1e-4, 0.1), 2e-3)

    def __post_init__(self) -> None:
        validate(self)
        check_points(self)
        # the sweep's highest frequency has at least POINTS_PER_PERIOD communication
        # points per period (f_end = 100 Hz at h = 0.1 s was aliased to nonsense, silently)
        f_top = 1.0 / (POINTS_PER_PERIOD * self.h)
        for name in ("f_start", "f_end"):
            if getattr(self, name) > f_top:
                raise ParameterError(
                    f"setting '{name}' = {getattr(self, name):g} Hz is out of range "
                    f"together with 'h' = {self.h:g} s: a sweep frequency must be at most "
                    f"1/({POINTS_PER_PERIOD} h) = {f_top:.4g} Hz ({POINTS_PER_PERIOD} "
                    f"communication points per period); lower it or h")
        # the lane change starts at LANE_START s and ends inside the run (at t_end = 1 s
        # the run ended as it began, with no lane change)
        if LANE_START + self.lane_duration > self.t_end:
            raise ParameterError(
                f"setting 'lane_duration' = {self.lane_duration:g} s is out of range "
                f"together with 't_end' = {self.t_end:g} s: the lane change starts at "
                f"{LANE_START:g} s and must end by t_end (lane_duration at most t_end - "
                f"{LANE_START:g} s, or t_end at least "
                f"{LANE_START + self.lane_duration:g} s)")


def lane_change(t: Any, Y: float, T: float, t0: float = LANE_START) -> tuple[Any, Any, Any]:
    """Quintic lane change of the hitch: offset Y over T seconds starting at t0."""
    s = np.clip((t - t0) / T, 0.0, 1.0)
    inside = (t > t0) & (t < t0 + T)
    y = Y * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    w = np.where(inside, Y * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / T, 0.0)
    wd = np.where(inside, Y * (60 * s - 180 * s ** 2 + 120 * s ** 3) / T ** 2, 0.0)
    return y, w, wd


def sine_sweep(t: Any, A: float, f0: float, f1: float, T: float) -> tuple[Any, Any, Any]:
    """Linear sine sweep y = A sin(2 pi (f0 t + (f1 - f0) t^2/(2T)))."""
    k = (f1 - f0) / T
    ph = 2 * math.pi * (f0 * t + 0.5 * k * t * t)
    om = 2 * math.pi * (f0 + k * t)
    y = A * np.sin(ph)
    w = A * om * np.cos(ph)
    wd = A * (2 * math.pi * k * np.cos(ph) - om * om * np.sin(ph))
    return y, w, wd


def _frf(t, u, y, fmax, nseg: int=8):
    """H1 = S_uy/S_uu with Welch averaging (Hann, 50 % overlap)."""
    from scipy.signal import csd, welch

    fs = 1.0 / (t[1] - t[0])
    nper = max(256, len(t) // nseg)
    f, Suu = welch(u, fs=fs, nperseg=nper)
    _, Suy = csd(u, y, fs=fs, nperseg=nper)
    sel = (f > 0) & (f <= fmax)
    return f[sel], Suy[sel] / Suu[sel]


def _peak(f, mag):
    """(frequency, magnitude) of the largest peak of a sampled FRF magnitude: parabolic
    interpolation of log|H| through the largest bin and its neighbours (the Welch bins
    are 8/T apart, 0.2 Hz for the shipped 40 s sweep; the interpolated peak resolves
    changes far below a bin)."""
    j = int(np.argmax(mag))
    if not 0 < j < len(mag) - 1:
        return float(f[j]), float(mag[j])
    a, b, c = np.log(mag[j - 1]), np.log(mag[j]), np.log(mag[j + 1])
    den = a - 2.0 * b + c
    d = 0.5 * (a - c) / den if den != 0 else 0.0
    return float(f[j] + d * (f[j + 1] - f[j])), float(np.exp(b - 0.25 * (a - c) * d))


def run(p: TowedWheelParams, s: HitchSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    fdir = unzipped(ensure_fmu(ctx.fmu))
    t = np.round(np.arange(0.0, s.t_end + s.h / 2, s.h), 12)
    cases = {"lane_change": lane_change(t, s.lane_offset, s.lane_duration),
             "sine_sweep": sine_sweep(t, s.sweep_amplitude, s.f_start, s.f_end, s.t_end)}
    summary: dict[str, Any] = {"scenario": "hitch_excitation", "runs": {}}
    results: dict[Any, Any] = {}
    for man, (y, w, wd) in cases.items():
        for where, v in (("inside", s.v_inside), ("outside", s.v_outside)):
            inp = np.stack([t, np.full_like(t, v), w, wd], axis=1)
            r = run_fmu(fdir, p.replace(v=v), t_end=s.t_end, h=s.h, inputs=inp,
                        outputs=["psi", "F_hitch_y", "F_hitch_x", "P_slip", "P_tow"])
            r["y_hitch"] = np.interp(r["time"], t, y)
            results[(man, where)] = r
            name = f"{man}_{where}"
            with (out / f"{name}.csv").open("w", newline="") as fh:
                wr = csv.writer(fh)
                cols = ["time", "y_hitch", "psi", "F_hitch_y", "F_hitch_x", "P_slip"]
                wr.writerow(cols)
                wr.writerows(zip(*[r[c] for c in cols]))
            entry = {"v_m_s": v, "max_abs_psi_rad": float(np.max(np.abs(r["psi"]))),
                     "max_abs_hitch_force_y_n": float(np.max(np.abs(r["F_hitch_y"]))),
                     "mean_slip_power_w": float(np.mean(r["P_slip"]))}
            if man == "sine_sweep":
                f, Hpsi = _frf(r["time"], r["y_hitch"], r["psi"], s.f_end)
                _, HF = _frf(r["time"], r["y_hitch"], r["F_hitch_y"], s.f_end)
                with (out / f"frf_{where}.csv").open("w", newline="") as fh:
                    wr = csv.writer(fh)
                    wr.writerow(["f_hz", "abs_psi_per_m", "phase_psi_deg", "abs_Fy_N_per_m",
                                 "phase_Fy_deg"])
                    wr.writerows(zip(f, np.abs(Hpsi), np.degrees(np.angle(Hpsi)), np.abs(HF),
                                     np.degrees(np.angle(HF))))
                results[("frf", where)] = (f, Hpsi, HF)
                fpk, apk = _peak(f, np.abs(Hpsi))
                entry["frf_peak_hz"] = fpk
                entry["frf_peak_rad_per_m"] = apk
            summary["runs"][name] = entry
    _figure(out / "hitch_excitation.png", results, p, s)
    return summary


def _figure(path, results, p, s) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speed = {"inside": s.v_inside, "outside": s.v_outside}
    lab = {w: f"v = {speed[w]:g} m/s, {w} the linear island" for w in speed}
    fig, ax = plt.subplots(3, 2, figsize=(11, 9.5))
    for j, man in enumerate(("lane_change", "sine_sweep")):
        for where in ("inside", "outside"):
            r = results[(man, where)]
            ax[0, j].plot(r["time"], r["psi"], lw=0.7, label=lab[where])
            ax[1, j].plot(r["time"], r["F_hitch_y"], lw=0.7, label=lab[where])
        what = (f"hitch lane change, {s.lane_offset:g} m in {s.lane_duration:g} s"
                if man == "lane_change" else
                f"hitch sine sweep, {s.sweep_amplitude * 1e3:g} mm, "
                f"{s.f_start:g}-{s.f_end:g} Hz")
        ax[0, j].set_title(f"({'ab'[j]}) {what}", fontsize=9)
        ax[0, j].set_ylabel("psi [rad]")
        ax[1, j].set_ylabel("F_hitch_y [N]")
        ax[0, j].set_xlabel("t [s]")     # the top row's time axis had no label
        ax[1, j].set_xlabel("t [s]")
        ax[0, j].legend(fontsize=7)
        ax[1, j].legend(fontsize=7)
    for where in ("inside", "outside"):
        f, Hpsi, HF = results[("frf", where)]
        short = (f"{where}, v = {speed[where]:g} m/s"
                 + (" (self-oscillating)" if where == "inside" else ""))
        ax[2, 0].semilogy(f, np.abs(Hpsi), label=short)
        ax[2, 1].semilogy(f, np.abs(HF), label=short)
    for a in ax[2]:
        a.axvline(p.f_n, color="0.5", ls="--", lw=0.8, label=f"f_n = {p.f_n:.2f} Hz")
    ax[2, 0].set_ylabel("|psi / y_hitch| [rad/m]")
    ax[2, 1].set_ylabel("|F_hitch_y / y_hitch| [N/m]")
    ax[2, 0].set_title("(c) sine sweep: caster angle per hitch displacement", fontsize=9)
    ax[2, 1].set_title("(d) sine sweep: hitch force per hitch displacement", fontsize=9)
    for a, loc in zip(ax[2], ("lower left", "upper right")):
        a.set_xlabel("f [Hz]")
        a.legend(fontsize=7, loc=loc, framealpha=0.9)
    # two lines: on one it was as wide as the figure (cut at its edges at 100 dpi), and
    # the wheel's values beside the table's name
    fig.suptitle(f"Hitch motion at the Table 1 wheel (l = {p.l:g} m, a = {p.a:g} m, sigma = "
                 f"{p.sigma:g} m, h = {s.h:g} s): inside the linear island the wheel\n"
                 "oscillates by itself (micro-shimmy), so the ratio there mixes the "
                 "response with the self-excited motion", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
