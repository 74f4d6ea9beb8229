"""Scenario envelope: the model beyond the paper's two points (issue 18, item 5).

For realistic parameter sets (``scenarios/params/``: Table 1 and Table 2 of the paper, a
caravan at 25 m/s, a light-aircraft nose gear at 20 m/s, a wheelchair castor at 2 m/s;
their sources are cited in each file) the scenario checks, with the library's default
settings (n = 150, the step rule, the kinetic sliding rule):

- the linear analysis against the nonlinear solver: the growth rate and frequency of the
  rightmost root of eq. (14) at the set's point against those fitted (``fit_envelope``)
  to a small-disturbance run of the solver without sliding;
- a sliding run from the set's disturbance at the defaults (the mesh-and-step rule)
  against the converged values (Richardson from the default run's n and dt refined by 2
  and 4 together, ``towedwheel.nonlinear.verdict.converged``): amplitude and mean slip
  power over the set's window, the run's error estimate, the energy residual, the mesh,
  the step, its Courant number and the real-time factor of the default run.

Writes ``envelope.json`` and ``envelope.md`` (the table of docs/envelope.md).
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..linear.roots import rightmost
from ..nonlinear.options import SolverOptions
from ..nonlinear.simulate import fit_envelope, simulate
from ..nonlinear.verdict import converged
from ..params import TowedWheelParams, load_params, natural_frequency, to_dimensionless
from .spec import RunContext
from ..fields import Range, param, validate
from ..resources import params_dir


__all__ = ["EnvelopeSettings", "POINTS", "run", "check_point", "markdown"]


@dataclass(frozen=True)
class EnvelopePoint:
    """One set of the envelope: its file, the disturbance of the sliding run, the run and
    window lengths (s), the fit window of the small-disturbance run (s)."""
    file: str
    psi0: float
    psidot0: float
    t_end: float
    window: float
    fit: tuple[float, float]


#: the sets (name -> point); the sliding runs start from a disturbance typical of each
POINTS = {
    "point_M": EnvelopePoint("table1_point_M.toml", 0.0, -2.0, 30.0, 6.0, (6.0, 24.0)),
    "rig_0.6": EnvelopePoint("table2_rig.toml", 0.0, -0.5, 20.0, 5.0, (4.0, 20.0)),
    "caravan": EnvelopePoint("caravan_25ms.toml", 0.02, 0.0, 4.0, 4.0, (0.5, 5.0)),
    "nose_gear": EnvelopePoint("nose_gear_20ms.toml", 0.0, 2.0, 1.0, 1.0, (0.05, 0.5)),
    "wheelchair_castor": EnvelopePoint("wheelchair_castor_2ms.toml", 0.0, -5.0, 2.0, 0.5,
                                       (0.2, 1.0)),
}
_SPEED = {"rig_0.6": 0.6}          # the rig at the top of its island (Fig. 8b)


@dataclass(frozen=True)
class EnvelopeSettings:
    """envelope: the model beyond the paper's two points."""

    psidot_small: float = param("rad/s", "disturbance of the linear check (no sliding)",
                                Range(1e-8, 1e-2), 1e-4)

    def __post_init__(self) -> None:
        validate(self)


def envelope_params(name: str) -> TowedWheelParams:
    p = load_params(params_dir() / POINTS[name].file)
    return p.replace(v=_SPEED[name]) if name in _SPEED else p


def _window(r, window: float) -> tuple[float, float]:
    sel = r.time >= r.time[-1] - window - 1e-12
    psi = r.outputs["psi"][sel]
    return float(0.5 * (psi.max() - psi.min())), float(np.mean(r.outputs["P_slip"][sel]))


def check_point(name: str, s: EnvelopeSettings | None = None) -> dict[str, Any]:
    """The envelope's row of one set (module docstring)."""
    s = s or EnvelopeSettings()
    pt, p = POINTS[name], envelope_params(name)
    d = to_dimensionless(p)
    lam = rightmost(d).rightmost
    scale = p.v / (2.0 * p.a)
    rate, freq = lam.real * scale, abs(lam.imag) * scale / (2.0 * math.pi)
    lin = simulate(p, SolverOptions(sliding=False), t_end=pt.fit[1],
                   initial={"psidot0": s.psidot_small})
    g, f, r2 = fit_envelope(lin.time, lin.outputs["psi"], *pt.fit)
    o = SolverOptions()
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    t0 = time.perf_counter()
    base = simulate(p, o, t_end=pt.t_end, initial=init, keep_solver=True)
    wall = time.perf_counter() - t0
    dt, n = base.summary["dt_s"], base.summary["n"]
    # the converged values: Richardson from the default run's (n, dt) refined by 2 and 4
    # in the mesh and the step together (towedwheel.nonlinear.verdict)
    ref = converged(p, init, pt.t_end, n, dt,
                    measure=lambda r: dict(zip(("amplitude", "slip_power"),
                                               _window(r, pt.window))))
    a0, p0 = _window(base, pt.window)
    a1, p1 = ref["amplitude"], ref["slip_power"]
    est = base.summary["error_estimate"]
    return {
        "set": name, "file": pt.file, "v_m_s": p.v, "dimensionless": {
            "V": d.V, "L": d.L, "Sigma": d.Sigma, "zeta": d.zeta, "B": d.B},
        "omega_n_rad_s": natural_frequency(p),
        "linear": {"growth_rate_per_s": rate, "frequency_hz": freq},
        "nonlinear_small": {"growth_rate_per_s": g, "frequency_hz": f, "fit_r2": r2,
                            "fit_window_s": list(pt.fit)},
        "growth_rate_rel_error": abs(g - rate) / abs(rate) if g is not None else None,
        "frequency_rel_error": abs(f - freq) / freq if f is not None else None,
        "sliding": {"psi0_rad": pt.psi0, "psidot0_rad_s": pt.psidot0, "t_end_s": pt.t_end,
                    "window_s": pt.window, "amplitude_rad": a0, "mean_slip_power_w": p0,
                    "converged_amplitude_rad": a1, "converged_mean_slip_power_w": p1,
                    "converged_uncertainty": {
                        "amplitude_rel": ref["uncertainty"]["amplitude"] / abs(a1),
                        "slip_power_rel": ref["uncertainty"]["slip_power"] / abs(p1)},
                    "energy_residual": base.summary["energy_residual"],
                    "error_estimate": est["max"], "accuracy_warning":
                        base.summary["accuracy_warning"],
                    "n": n, "dt_s": dt, "courant": dt * p.v / (2.0 * p.a / (n - 1)),
                    "realtime_factor": pt.t_end / wall},
        "amplitude_rel_diff": a0 / a1 - 1.0,
        "slip_power_rel_diff": p0 / p1 - 1.0 if p1 else None,
    }


def markdown(rows: list[dict]) -> str:
    lines = ["| set | v [m/s] | V | L | Sigma | zeta | growth (14) / fit [1/s] | "
             "f (14) / fit [Hz] | n | dt [s] | Courant | amplitude [rad] | vs converged | "
             "slip power [W] | vs converged | error estimate | energy residual | "
             "x real time |",
             "|" + "---|" * 18]
    for r in rows:
        dm, lin, nl, sl = r["dimensionless"], r["linear"], r["nonlinear_small"], r["sliding"]
        sp = r["slip_power_rel_diff"]
        lines.append(
            f"| {r['set']} | {r['v_m_s']:g} | {dm['V']:.3g} | {dm['L']:.3g} | "
            f"{dm['Sigma']:.3g} | {dm['zeta']:.3g} | {lin['growth_rate_per_s']:+.4g} / "
            f"{nl['growth_rate_per_s']:+.4g} | {lin['frequency_hz']:.4g} / "
            f"{nl['frequency_hz']:.4g} | {sl['n']} | {sl['dt_s']:.3g} | {sl['courant']:.3g} | "
            f"{sl['amplitude_rad']:.4g} | {100 * r['amplitude_rel_diff']:+.2f} % | "
            f"{sl['mean_slip_power_w']:.4g} | "
            f"{'-' if sp is None else f'{100 * sp:+.2f} %'} | "
            f"{sl['error_estimate']:.3g} | {sl['energy_residual']:.2e} | "
            f"{sl['realtime_factor']:.0f} |")
    return "\n".join(lines) + "\n"


def run(p: TowedWheelParams, s: EnvelopeSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for k, name in enumerate(POINTS):
        print(f"envelope: {k + 1}/{len(POINTS)} {name}", file=sys.stderr, flush=True)
        rows.append(check_point(name, s))
    (out / "envelope.json").write_text(json.dumps(rows, indent=1))
    (out / "envelope.md").write_text(markdown(rows))
    return {"scenario": "envelope", "rows": rows}
