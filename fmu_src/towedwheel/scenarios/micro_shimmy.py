"""Scenario micro_shimmy_M: Fig. 5 of the paper (Table 1, point M), through the FMU.

Two FMU runs via fmpy from psi(0) = 0, q(x, 0) = 0, psidot(0) = -2 rad/s: without and
with partial sliding. Writes the time series, the deformation q*(x) at t*, the spectra
of the last ``window`` seconds, a three-panel figure and the summary (amplitudes,
frequencies, q_max, mean micro-slip power) with the paper's statements checked.
"""

from __future__ import annotations

import csv
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..cosim import PROFILE_NAMES, PROFILE_XI
from ..params import ParameterError, TowedWheelParams
from .spec import RunContext
from ..fields import Range, param, validate
from .analysis import spectrum, window_summary
from ..fmu_build import ensure_fmu
from .fmu_runner import run_fmu
from ..importer import unzipped
from .spec import check_points, check_window


__all__ = ["MicroShimmySettings", "run"]


@dataclass(frozen=True)
class MicroShimmySettings:
    """micro_shimmy_M: Fig. 5, with and without sliding."""

    t_end: float = param("s", "simulated time", Range(1.0, 1e5), 60.0)
    h: float = param("s", "communication step of the FMU run", Range(1e-5, 1.0), 1e-3)
    t_star: float = param("s", "time of the deformation snapshot q*(x) (in [h, t_end])",
                          Range(0.0, 1e5), 59.0)
    window: float = param("s", "final window for amplitudes, spectra and mean powers",
                          Range(0.1, 1e5), 12.0)
    psi0: float = param("rad", "initial caster angle", Range(-1.0, 1.0), 0.0)
    psidot0: float = param("rad/s", "initial caster angular velocity", Range(-100.0, 100.0), -2.0)

    def __post_init__(self) -> None:
        validate(self)
        check_window(self)
        check_points(self)
        # at least one communication step: the snapshot is the nearest communication
        # point, and the solver's run to it needs a positive time (t_star = 0 wrote four
        # files, then failed on "t_end = 0.0")
        if not self.h <= self.t_star <= self.t_end:
            raise ParameterError(
                f"setting 't_star' = {self.t_star:g} is out of range: t_star (time of the "
                f"deformation snapshot, s) must be in [h, t_end] = [{self.h:g}, "
                f"{self.t_end:g}]")

COLS = ["time", "psi", "psidot", "q_L", "q_R", "F_y", "M_z", "F_hitch_x", "F_hitch_y",
        "slide_frac", "P_tow", "P_visc", "P_slip", "E_stored", "q_absmax", "W_slip"]


def _write(path: Path, r: dict[str, Any], cols) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(zip(*[r[c] for c in cols]))


def run(p: TowedWheelParams, s: MicroShimmySettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    fdir = unzipped(ensure_fmu(ctx.fmu))
    runs = {}
    for k, (label, sliding) in enumerate((("no_sliding", False), ("sliding", True))):
        # progress on stderr: each run is a few seconds, the whole scenario ~30 s
        print(f"micro_shimmy: FMU run {k + 1}/2 ({label.replace('_', ' ')}, "
              f"{s.t_end:g} s at h = {s.h:g} s)", file=sys.stderr, flush=True)
        r = run_fmu(fdir, p, t_end=s.t_end, h=s.h, psi0=s.psi0, psidot0=s.psidot0,
                    sliding=sliding)
        runs[label] = r
        _write(out / f"micro_shimmy_{label}.csv", r, COLS)
    t = runs["sliding"]["time"]
    i_star = int(np.argmin(np.abs(t - s.t_star)))
    x = PROFILE_XI * p.a
    with (out / "deformation_t_star.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x_m", "q_no_sliding_m", "q_sliding_m"])
        for j, name in enumerate(PROFILE_NAMES):
            w.writerow([x[j], runs["no_sliding"][name][i_star], runs["sliding"][name][i_star]])
    sel = t >= t[-1] - s.window - 1e-12
    spec = {k: spectrum(t[sel], r["psi"][sel]) for k, r in runs.items()}
    with (out / "spectra.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["f_hz", "psi_amp_no_sliding_rad", "psi_amp_sliding_rad"])
        w.writerows(zip(spec["sliding"][0], spec["no_sliding"][1], spec["sliding"][1]))
    summ = {k: window_summary(t, r, s.window) for k, r in runs.items()}
    fn = p.f_n
    print("micro_shimmy: q*(x) on the whole mesh (native solver to t*), figure",
          file=sys.stderr, flush=True)
    full = _full_state_at(p, s, float(t[i_star]))
    with (out / "deformation_t_star_full.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x_m", "q_no_sliding_m", "q_sliding_m", "sliding_node"])
        xs = full["sliding"]["x"]
        w.writerows(zip(xs, full["no_sliding"]["q"], full["sliding"]["q"],
                        full["sliding"]["slides"].astype(int)))
    summary = {
        "scenario": "micro_shimmy_M", "f_n_hz": fn, "t_end_s": s.t_end, "h_s": s.h,
        "t_star_s": float(t[i_star]), "window_s": s.window,
        "no_sliding": summ["no_sliding"], "sliding": summ["sliding"],
        "paper_checks": {
            "no_sliding_amplitude_below_pi_over_4":
                summ["no_sliding"]["amplitude_rad"] < math.pi / 4,
            "sliding_amplitude_below_0.016_rad": summ["sliding"]["amplitude_rad"] < 0.016,
            "peaks_near_f_n_within_15_percent": all(
                v["frequency_hz"] is not None and abs(v["frequency_hz"] / fn - 1) < 0.15
                for v in summ.values()),
            # null (not false) when a run has no frequency: the check cannot be made
            "sliding_peak_lower": (None if None in (summ["sliding"]["frequency_hz"],
                                                    summ["no_sliding"]["frequency_hz"])
                                   else summ["sliding"]["frequency_hz"]
                                   < summ["no_sliding"]["frequency_hz"]),
        },
    }
    _figure(out / "fig5.png", runs, x, i_star, spec, fn, full, p, s,
            summ["sliding"]["amplitude_rad"])
    return summary


def _full_state_at(p: TowedWheelParams, s: MicroShimmySettings,
                   t_star: float) -> dict[str, Any]:
    """q(x) on the whole mesh and the sliding nodes at t* (the native solver, the same
    code the FMU runs; the FMU itself exposes q at 11 points only)."""
    from ..nonlinear.options import SolverOptions
    from ..nonlinear.simulate import simulate

    out = {}
    for label, sliding in (("no_sliding", False), ("sliding", True)):
        res = simulate(p, SolverOptions(sliding=sliding), t_end=t_star,
                       initial=dict(psi0=s.psi0, psidot0=s.psidot0), keep_solver=True)
        assert res.solver is not None       # keep_solver=True
        st = res.solver.get_state()
        out[label] = {"x": np.asarray(res.x), "q": np.asarray(st["q"]),
                      "slides": np.asarray(st["sliding"], dtype=bool),
                      "t": float(res.time[-1])}
    return out


def _figure(path, runs, x, i_star, spec, fn, full, p, s, amp_sliding: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..params import to_dimensionless

    d = to_dimensionless(p)
    fig, ax = plt.subplots(3, 2, figsize=(11, 9.5), gridspec_kw={"width_ratios": [3, 1.3]})
    t_star = runs["sliding"]["time"][i_star]
    for row, label in enumerate(("no_sliding", "sliding")):
        r = runs[label]
        ax[row, 0].plot(r["time"], r["psi"], "k-", lw=0.6, label="psi(t), FMU")
        ax[row, 0].axvline(t_star, color="tab:red", lw=0.8, ls=":",
                           label=f"t* = {t_star:.2f} s (q* snapshot)")
        ax[row, 0].axvspan(r["time"][-1] - s.window, r["time"][-1], color="0.9", zorder=0,
                           label=f"last {s.window:g} s: spectra (c)")
        ax[row, 0].set_xlabel("t [s]")
        ax[row, 0].set_ylabel("psi [rad]")
        ax[row, 0].set_title(f"({'ab'[row]}) {label.replace('_', ' ')}: caster angle",
                             fontsize=9, loc="left")
        ax[row, 0].legend(fontsize=7, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3,
                          frameon=False, borderaxespad=0.1)
        fs = full[label]
        a = ax[row, 1]
        a.plot(fs["x"] * 1e3, fs["q"] * 1e3, "-", color="tab:blue",
               label=f"whole mesh (n = {fs['x'].size}), solver step t = {fs['t']:.4f} s")
        q11 = np.array([r[n][i_star] for n in PROFILE_NAMES])
        a.plot(x * 1e3, q11 * 1e3, "o", color="tab:blue", mfc="none", ms=4,
               label=f"FMU outputs q_p00..q_p10 at t* = {t_star:.4f} s")
        if fs["slides"].any():
            a.plot(fs["x"][fs["slides"]] * 1e3, fs["q"][fs["slides"]] * 1e3, "s",
                   color="tab:red", ms=3, label="sliding nodes")
        a.set_xlabel("x [mm] (R at -a, L at +a)")
        a.set_ylabel("q* [mm]")
        a.set_title(f"({'ab'[row]}') deformation q*(x) at t*", fontsize=9)
        a.legend(fontsize=6)
    f, a0 = spec["no_sliding"]
    _, a1 = spec["sliding"]
    ax[2, 0].semilogy(f, a0 + 1e-12, label="no sliding")
    ax[2, 0].semilogy(f, a1 + 1e-12, label="sliding")
    ax[2, 0].axvline(fn, color="0.5", ls="--", lw=0.8, label=f"f_n = {fn:.2f} Hz, eq. (8)")
    ax[2, 0].set_xlim(0, 6 * fn)
    ax[2, 0].set_xlabel("f [Hz]")
    ax[2, 0].set_ylabel("amplitude of psi [rad]")
    t_end = runs["sliding"]["time"][-1]
    ax[2, 0].set_title(f"(c) amplitude spectra of psi over the last {s.window:g} s "
                       f"({t_end - s.window:g}-{t_end:g} s, Hann window)", fontsize=9)
    ax[2, 0].legend(fontsize=8)
    ax[2, 1].axis("off")
    qmax = {k: 1e3 * float(np.max(np.abs(v["q"]))) for k, v in full.items()}
    ax[2, 1].text(0.0, 1.0,
                  "Without sliding the whole patch sticks:\n"
                  f"|q*| reaches {qmax['no_sliding']:.0f} mm (the paper: nearly\n"
                  "100 mm), far beyond a real tyre, since\n"
                  "the string model has no force limit.\n"
                  "With sliding the friction limit\n"
                  "(mu_s, mu_d, F_z) caps the force, the\n"
                  f"edges slide, |q*| <= {qmax['sliding']:.1f} mm, and the\n"
                  # the run's amplitude, not the paper's claim: a short run that has not
                  # settled was labelled 'below 0.016 rad' at 0.035 rad
                  f"amplitude in the last {s.window:g} s is {amp_sliding:.3g} rad\n"
                  f"(the paper's micro-shimmy: below 0.016 rad).\n\n"
                  "The whole-mesh curve is the solver state\n"
                  "at its grid step just after t*; the FMU\n"
                  "outputs are interpolated to t* itself.",
                  va="top", fontsize=8, transform=ax[2, 1].transAxes)
    fig.suptitle(f"Fig. 5: point M (Table 1): V = {d.V:.2f}, L = {d.L:.2f}, "
                 f"Sigma = {d.Sigma:.2f}, zeta = {d.zeta:.3f}, B = {d.B:g}; "
                 f"v = {p.v:g} m/s, psi(0) = {s.psi0:g} rad, psidot(0) = {s.psidot0:g} rad/s",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
