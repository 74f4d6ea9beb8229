"""Convenience driver ``simulate`` and the run summary (issue 3's SUMMARY.json).

The summary quantities are defined on the last ``window`` seconds (12 s, as for the
spectra of Fig. 5(c)): amplitude_rad (half the peak-to-peak of psi), frequency_hz
(spectral peak of psi), q_max_m (largest |q| on the patch), mean_slip_power_w; plus
growth_rate_per_s (rate of the exponentially growing envelope, else None),
energy_residual (closure error of the energy balance relative to the energy dissipated,
viscous + friction, in the run), wall_s and realtime_factor; a null value comes with a
``*_note`` key saying why.  All keys, units and definitions: docs/outputs.md.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._native import layout as _L
from ..params import ParameterError, TowedWheelParams, natural_frequency
from .model import OUTPUT_NAMES, friction_exceeded, friction_limit, friction_note
from .options import SolverOptions, check_record, check_refine, check_simulate_arguments
from .base import NonlinearSolver
from .solver import make_solver


@dataclass
class SimulationResult:
    time: np.ndarray                      # s
    outputs: dict[str, np.ndarray]        # OUTPUT_NAMES -> arrays aligned with time
    energy: dict[str, float]
    summary: dict[str, Any]
    q_final: np.ndarray
    x: np.ndarray
    solver: NonlinearSolver | None = field(default=None, repr=False)
    q_time: np.ndarray | None = None      # times of the recorded fields (q_every > 0)
    q_field: np.ndarray | None = None     # q(x_i, t_j), shape (len(q_time), n)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.time if name == "time" else self.outputs[name]


def _extrema(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times and values of the local extrema of y (parabolic refinement)."""
    if len(y) < 3:
        return np.array([]), np.array([])
    dy = np.diff(y)
    idx = np.where((dy[:-1] > 0) & (dy[1:] <= 0) | (dy[:-1] < 0) & (dy[1:] >= 0))[0] + 1
    ts, vs = [], []
    for i in idx:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        s = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        s = max(-1.0, min(1.0, s))
        dt = t[i + 1] - t[i]
        ts.append(t[i] + s * dt)
        vs.append(y1 - 0.25 * (y0 - y2) * s)
    return np.array(ts), np.array(vs)


def fit_envelope(t: np.ndarray, psi: np.ndarray, t_start: float,
                 t_stop: float) -> tuple[float | None, float | None, float]:
    """(growth rate 1/s, frequency Hz, R^2) of psi on [t_start, t_stop] from its extrema:
    log|extremum| regressed on time; frequency from the mean half-period."""
    sel = (t >= t_start) & (t <= t_stop)
    te, ve = _extrema(t[sel], psi[sel])
    keep = np.abs(ve) > 0
    te, ve = te[keep], ve[keep]
    if len(te) < 4:
        return None, None, 0.0
    lg = np.log(np.abs(ve))
    A = np.vstack([te, np.ones_like(te)]).T
    coef, *_ = np.linalg.lstsq(A, lg, rcond=None)
    fit = A @ coef
    ss = np.sum((lg - lg.mean()) ** 2)
    r2 = 1.0 - np.sum((lg - fit) ** 2) / ss if ss > 0 else 0.0
    half = np.diff(te)
    freq = 1.0 / (2.0 * np.mean(half))
    return float(coef[0]), float(freq), float(r2)


# the most fine bins _padded_peak sums directly: a bin costs two passes over the window
# (measured at N = 17857: 55 bins 3 ms, the padded rfft 15 ms); more bins (a spectrum
# without a dominant peak) take the padded transform itself
_PEAK_BINS = 96


def _padded_peak(yy: np.ndarray, nfft: int) -> tuple[int, np.ndarray]:
    """(j, |X| at j-1, j, j+1, NaN where not defined) for the largest |X_j|, j >= 1, of
    X = rfft(yy, nfft) with nfft >= 16 len(yy), without that transform (its cost is
    memory-bound: 120 ms for the castor's 2 s window).

    An rfft 4x coarser (nc = nfft/4 >= 4 N points, N = len(yy)) finds the candidates, and
    the fine bins around them are summed directly.  Why no bin is missed: X(w) is
    e^(-i w (N-1)/2) times a trigonometric polynomial in w/2 of degree N - 1, so by
    Bernstein's inequality |X| changes by at most (N - 1)/2 |X|_max per radian, at most
    pi/8 of |X|_max over half a coarse spacing (pi/nc).  The coarse sample nearest to the
    largest fine bin j* is therefore at least 1 - pi/8 = 0.607 of |X(j*)|, which is at
    least the largest coarse value: every coarse sample above 0.6 of it is a candidate,
    and the fine bins within 2 of it (j* is within 2 of its nearest coarse sample) and
    one more on each side (the parabola's neighbours) are evaluated."""
    n_y, half = len(yy), nfft // 2
    coarse = np.abs(np.fft.rfft(yy, nfft // 4))
    coarse[0] = 0.0
    cand = np.flatnonzero(coarse >= 0.6 * coarse.max())
    # the fine intervals [4c - 3, 4c + 3] of the candidates, merged where they touch
    runs: list[list[int]] = []
    for c in cand:
        lo, hi = max(0, 4 * int(c) - 3), min(half, 4 * int(c) + 3)
        if runs and lo <= runs[-1][1] + 1:
            runs[-1][1] = hi
        else:
            runs.append([lo, hi])
    if not runs or sum(hi - lo + 1 for lo, hi in runs) > _PEAK_BINS:
        # a spectrum without one dominant peak (noise): the padded transform itself
        spec = np.abs(np.fft.rfft(yy, nfft))
        spec[0] = 0.0
        j = int(np.argmax(spec))
        return j, np.array([spec[j + d] if 0 <= j + d <= half else np.nan
                            for d in (-1, 0, 1)])
    m = np.arange(n_y)
    step = np.exp(-2j * np.pi / nfft * m)
    idx, val = [], []
    for lo, hi in runs:
        # X_j = sum yy_m e^(-2 pi i j m / nfft), j = lo ... hi, the phasors by recurrence
        term = yy * np.exp(-2j * np.pi * lo / nfft * m)
        for j in range(lo, hi + 1):
            idx.append(j)
            val.append(abs(term.sum()) if j > 0 else 0.0)
            term *= step
    k = int(np.argmax(val))
    j = idx[k]
    # bin 0 (the mean, removed) counts as 0, as in the padded transform
    nb = [0.0 if j + d == 0 else val[k + d] if 0 <= k + d < len(idx) and idx[k + d] == j + d
          else np.nan for d in (-1, 0, 1)]
    return j, np.array(nb)


def spectral_peak(t: np.ndarray, y: np.ndarray) -> float | None:
    """Frequency (Hz) of the largest spectral peak of y (Hann window, zero padding x16,
    parabolic interpolation of the log magnitude; the padded transform's bins near the
    peak only, ``_padded_peak``)."""
    if len(t) < 16:
        return None
    if not np.all(np.isfinite(y)):
        raise ValueError(f"spectral_peak: y has {int(np.sum(~np.isfinite(y)))} non-finite "
                         f"sample(s): a spectrum needs finite values")
    dt = (t[-1] - t[0]) / (len(t) - 1)
    yy = (y - np.mean(y)) * np.hanning(len(y))
    nfft = 1 << int(math.ceil(math.log2(16 * len(y))))
    j, (sa, sb, sc) = _padded_peak(yy, nfft)
    if sb == 0.0:
        return None
    if 0 < j < nfft // 2:
        a, b, c = np.log(sa + 1e-300), np.log(sb), np.log(sc + 1e-300)
        den = a - 2 * b + c
        s = 0.5 * (a - c) / den if den != 0 else 0.0
    else:
        s = 0.0
    return float((j + s) / (nfft * dt))


def growth_rate(t: np.ndarray, psi: np.ndarray, t_skip: float = 2.0) -> float | None:
    """Rate of the envelope while it grows exponentially (before it saturates), else None
    (``growth_rate_note`` says why)."""
    return growth_rate_note(t, psi, t_skip)[0]


def growth_rate_note(t: np.ndarray, psi: np.ndarray, t_skip: float = 2.0
                     ) -> tuple[float | None, str | None]:
    """(rate 1/s, None) of the exponentially growing envelope, or (None, the reason).

    Uses the extrema after ``t_skip`` up to the first one above 30 % of the largest;
    accepted if there are at least 6 extrema, the rate is positive and R^2 > 0.98."""
    te, ve = _extrema(t, psi)
    sel = te >= t_skip
    te, ve = te[sel], np.abs(ve[sel])
    if len(te) < 6:
        return None, (f"fewer than 6 extrema of psi after t = {t_skip:g} s: no oscillation "
                      f"to fit")
    jmax = int(np.argmax(ve))
    stop = np.argmax(ve >= 0.3 * ve[jmax]) if jmax < len(ve) - 1 else len(ve) - 1
    stop = max(stop, 0)
    te, ve = te[:stop + 1], ve[:stop + 1]
    if len(te) < 6 or np.any(ve <= 0):
        return None, ("no exponential growth phase: the envelope reaches 30 % of its "
                      "largest value within 6 extrema (already large at the start, or "
                      "decaying)")
    lg = np.log(ve)
    A = np.vstack([te, np.ones_like(te)]).T
    coef, *_ = np.linalg.lstsq(A, lg, rcond=None)
    ss = np.sum((lg - lg.mean()) ** 2)
    r2 = 1.0 - np.sum((lg - A @ coef) ** 2) / ss if ss > 0 else 0.0
    if coef[0] <= 0:
        return None, f"the envelope does not grow (fitted rate {coef[0]:.3g} 1/s <= 0)"
    if r2 <= 0.98:
        return None, f"the growing envelope is not exponential (R^2 = {r2:.3f} <= 0.98)"
    return float(coef[0]), None


def amplitude_spectrum(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum (Hann window) of y: (f in Hz, |Y| in the unit of y;
    a sine of amplitude A shows a peak of height A)."""
    dt = (t[-1] - t[0]) / (len(t) - 1)
    w = np.hanning(len(y))
    Y = np.fft.rfft((y - y.mean()) * w)
    f = np.fft.rfftfreq(len(y), dt)
    return f, 2.0 * np.abs(Y) / w.sum()


# a window whose amplitude is below this fraction of the run's largest |psi| has decayed
# to the level where its spectrum is that of round-off, not of the wheel (double
# precision: 1e-16 relative; margin for accumulated round-off of the solver)
DECAYED = 1e-8


def window_frequency(t: np.ndarray, psi: np.ndarray, window: float
                     ) -> tuple[float | None, str | None]:
    """(spectral peak Hz of psi in the last ``window`` s, None), or (None, the reason).

    None when the window holds fewer than two periods of oscillation (fewer than 4
    extrema) or when psi there has decayed below DECAYED times its largest |psi| in the
    run (the peak would be that of noise)."""
    sel = t >= t[-1] - window - 1e-12
    tw, pw = t[sel], psi[sel]
    amp = 0.5 * float(np.ptp(pw)) if len(pw) else 0.0
    peak = float(np.max(np.abs(psi))) if len(psi) else 0.0
    if not peak > 0.0:
        # psi = 0 throughout (no disturbance, no hitch motion): nothing decayed (probe22a
        # found this run's note saying "decayed")
        return None, "no oscillation: psi is 0 throughout the run"
    if not amp > DECAYED * peak:
        return None, (f"decayed: the amplitude in the window, {amp:.3g} rad, is below "
                      f"{DECAYED:g} of the run's largest |psi|, {peak:.3g} rad")
    te, _ = _extrema(tw, pw)
    if len(te) < 4:
        return None, "fewer than two periods of oscillation in the window"
    f = spectral_peak(tw, pw)
    return (f, None) if f is not None else (None, "no spectral peak in the window")


def summarize(time: np.ndarray, out: dict[str, np.ndarray], energy: dict[str, float],
              wall_s: float, t_span: float, window: float = 12.0) -> dict[str, Any]:
    sel = time >= time[-1] - window
    psi = out["psi"][sel]
    dissipated = energy["W_visc"] + energy["W_slip"]
    freq, freq_note = window_frequency(time, out["psi"], window)
    rate, rate_note = growth_rate_note(time, out["psi"])
    summ: dict[str, Any] = {
        "amplitude_rad": float(0.5 * (psi.max() - psi.min())),
        "frequency_hz": freq,
        "q_max_m": float(np.max(out["q_absmax"][sel])),
        "growth_rate_per_s": rate,
        "mean_slip_power_w": float(np.mean(out["P_slip"][sel])),
        # docs/outputs.md: |energy_J.residual| / (W_visc + W_slip), dimensionless
        "energy_residual": (float(abs(energy["residual"]) / dissipated)
                            if dissipated > 0 else None),
        "wall_s": float(wall_s),
        "realtime_factor": float(t_span / wall_s) if wall_s > 0 else None,
        "window_s": float(min(window, time[-1] - time[0])),
        "energy_J": {k: float(v) for k, v in energy.items()},
    }
    if freq_note:
        summ["frequency_note"] = freq_note
    if rate_note:
        summ["growth_rate_note"] = rate_note
    if summ["energy_residual"] is None:
        summ["energy_residual_note"] = "nothing dissipated: no scale for the residual"
    return summ


def _refine_factor(estimate: float | None, accuracy: float) -> float:
    """The step factor of a re-run: the error estimate is first order in the step
    (docs/nonlinear_model.md, the error estimate), so ``accuracy / estimate`` would just
    meet the accuracy; half of it, for the margin an estimate needs where the observed
    order is below one (docs/nonlinear_model.md: 0.5-0.9 at V >> 1, and 0.6 at M between
    six and 2.6 times the rule's step); at least a halving, at most 1/8 per re-run.
    Without an estimate (the energy residual warned alone: also first order) a halving."""
    if estimate is None or not estimate > 0.0:
        return 0.5
    return min(0.5, max(0.125, 0.5 * accuracy / estimate))


def _settled(t_span: float, params: TowedWheelParams) -> bool:
    """The run has lasted EST_SETTLE natural periods: its estimate is judged (as the
    FMUs' monitor: twcore.c)."""
    return t_span >= _L.EST_SETTLE * 2.0 * math.pi / natural_frequency(params)


def estimate_or_residual_warns(summ: dict[str, Any], params: TowedWheelParams) -> bool:
    """The energy residual above its tolerance, or the error estimate above the accuracy
    asked for (judged once the run has settled, ``_settled``)."""
    tol, est = summ["energy_tolerance"], summ["error_estimate"]["max"]
    return bool((tol > 0 and summ["energy_residual"] is not None
                 and summ["energy_residual"] > tol)
                or (est is not None and est > summ["accuracy"]
                    and _settled(summ["t_end_s"], params)))


def _run_record(res: SimulationResult) -> dict[str, Any]:
    s = res.summary
    return {"n": s["n"], "dt_s": s["dt_s"], "error_estimate": s["error_estimate"]["max"],
            "energy_residual": s["energy_residual"], "accuracy_warning": s["accuracy_warning"],
            "wall_s": s["wall_s"]}


def simulate(params: TowedWheelParams, options: SolverOptions | None = None,
             t_end: float = 60.0, inputs: dict[str, Any] | None = None,
             initial: dict[str, Any] | None = None, *, progress: bool = False,
             chunk_s: float = 1.0, keep_solver: bool = False,
             q_every: int = 0, refine: int = 0) -> SimulationResult:
    """Simulate from t = 0 to t_end (s).

    inputs: {'v': float | callable(t), 'w': ..., 'wdot': ..., 'vdot': ...}: the hitch
    velocity (v, w) and acceleration (vdot, wdot) along ground X, Y (default: v =
    params.v, no other hitch motion).  initial: {'psi0', 'psidot0', 'q0'} (default zero).  With
    constant inputs the steps run in compiled chunks; callables are sampled per step.
    q_every > 0 also records the whole deformation q(x) every q_every steps.

    refine = K > 0 (constant inputs): while the run warns (``accuracy_warning``: the
    error estimate above ``accuracy`` or the energy residual above its tolerance), run
    it again from the start with a finer fixed step, at most K times.  The factor comes
    from the estimate's first order (``_refine_factor``); where a re-run lowered the
    estimate by less than 1.5x, the next re-run refines the other one: the mesh (n - 1
    doubled, the step kept) instead of the step, or back.  The step stops at the work
    bound (1e6 steps per simulated second).  The result is the last run;
    ``summary["refinements"]`` lists every run (n, dt, estimate, residual, warning, wall
    time), ``summary["wall_total_s"]`` their wall time, and ``summary["refine_note"]``
    says why it stopped where the last run still warns (K re-runs made, the work bound,
    a re-run refused).  docs/nonlinear_model.md, "Refinement".
    """
    check_simulate_arguments(params, options, inputs, initial, progress, keep_solver)
    check_refine(refine)
    if refine and any(callable((inputs or {}).get(k)) for k in ("v", "w", "wdot", "vdot")):
        raise ParameterError("refine = %d needs constant inputs: with time-varying inputs "
                             "the step follows the speed and a re-run's fixed step would "
                             "not; lower accuracy instead" % refine)
    options = options or SolverOptions()

    def once(o: SolverOptions) -> SimulationResult:
        return _simulate_once(params, o, t_end, inputs, initial, progress, chunk_s,
                              keep_solver, q_every)
    res = once(options)
    if not refine:
        return res
    runs = [_run_record(res)]
    note = None
    opts = options
    kind = "step"         # what the next re-run refines: the step, or the mesh
    noted = False         # the run before this one refined the mesh for unresolved slip
    dt_floor = 1.0 / _L.MAX_STEPS_PER_S      # the work bound (docs: the step rule)
    while res.summary["accuracy_warning"]:
        if res.summary.get("relaxation_capped") and not estimate_or_residual_warns(
                res.summary, params):
            note = ("not re-run: the run warns because its sliding relaxation stopped at "
                    "its cap (relaxation_capped_note), which a finer step does not mend")
            break
        if (res.summary.get("speed_range_note") and not res.summary.get("relaxation_capped")
                and not estimate_or_residual_warns(res.summary, params)):
            note = ("not re-run: the run warns because the hitch was slower than the speed "
                    "range its mesh was chosen for (speed_range_note); declare the slowest "
                    "speed in v_min")
            break
        if len(runs) > refine:
            note = f"refine = {refine} re-runs made; the last still warns"
            break
        est = res.summary["error_estimate"]["max"]
        n, dt = int(res.summary["n"]), float(res.summary["dt_s"])
        prev = runs[-2]["error_estimate"] if len(runs) >= 2 else None
        e_slip = res.summary["error_estimate"].get("P_slip")
        after_noted, noted = noted, False
        if res.summary.get("slip_unresolved_note"):
            # the slip of edge zones narrower than a cell: only a finer mesh resolves it (a
            # finer step lowers the edge nodes' jump loss, further from the converged slip)
            kind, noted = "mesh", True
        elif (after_noted and est is not None and prev is not None and est < prev
              and e_slip == est):
            # the re-run after that: its companion is on the previous run's mesh, whose
            # unresolved slip the companion's difference repeats; it falls with the mesh,
            # not the step, however little (the rig at 0.1 m/s from psi(0) = 3e-4 rad: 1.0
            # at n = 97, 0.73 at 193; the step refined then, 0.97; the mesh, 0.21)
            kind = "mesh"
        elif est is not None and prev is not None and est > prev / 1.5:
            # the last re-run did not lower the estimate by 1.5x: the other one limits it
            # (a finer mesh at the same step: the semi-Lagrangian transport takes any
            # Courant number)
            kind = "mesh" if kind == "step" else "step"
        if kind == "mesh":
            n = 2 * (n - 1) + 1
        else:
            if dt <= dt_floor * (1.0 + 1e-12):
                note = (f"stopped before re-run {len(runs)}: the step dt = {dt:.4g} s is "
                        f"at the work bound of {_L.MAX_STEPS_PER_S:g} steps per simulated "
                        f"second; the last run still warns")
                break
            dt = max(dt * _refine_factor(est, opts.accuracy), dt_floor)
        try:
            opts = opts.replace(n=n, dt=dt)
            nxt = once(opts)
        except ParameterError as e:
            note = f"stopped before re-run {len(runs)} (n = {n}, dt = {dt:.4g} s): {e}"
            break
        res = nxt
        runs.append(_run_record(res))
    res.summary["refinements"] = runs
    res.summary["wall_total_s"] = float(sum(r["wall_s"] for r in runs))
    if note is not None:
        res.summary["refine_note"] = note
    return res


# rows of outputs per call of the core in simulate(): 1024 x 17 doubles (139 kB) stay in
# the cache for their transpose; the call's own cost (about 10 us) is then below 1 %
_RUN_BLOCK = 1024


def _simulate_once(params: TowedWheelParams, options: SolverOptions, t_end: float,
                   inputs: dict[str, Any] | None, initial: dict[str, Any] | None,
                   progress: bool, chunk_s: float, keep_solver: bool,
                   q_every: int) -> SimulationResult:
    """One run of ``simulate`` (its docstring)."""
    inputs = dict(inputs or {})
    initial = dict(initial or {})
    unknown = set(inputs) - {"v", "w", "wdot", "vdot"}
    if unknown:
        raise ParameterError(f"unknown input(s) {sorted(unknown)}; valid: v, w, wdot, vdot")
    unknown = set(initial) - {"psi0", "psidot0", "q0"}
    if unknown:
        raise ParameterError(f"unknown initial value(s) {sorted(unknown)}; valid: psi0, "
                             f"psidot0, q0")
    if isinstance(t_end, bool) or not isinstance(t_end, (int, float)) or not (
            math.isfinite(t_end) and t_end > 0):
        raise ParameterError(f"t_end = {t_end!r} must be a finite positive time (s)")
    # the keywords of simulate() (q_every = -3 looped for ever; chunk_s = nan crashed)
    if isinstance(q_every, bool) or not isinstance(q_every, (int, np.integer)) or q_every < 0:
        raise ParameterError(f"q_every = {q_every!r} must be an integer >= 0 (0: no q(x) "
                             f"frames; k: q(x) every k-th step)")
    if isinstance(chunk_s, bool) or not isinstance(chunk_s, (int, float)) or not (
            math.isfinite(chunk_s) and chunk_s > 0):
        raise ParameterError(f"chunk_s = {chunk_s!r} must be a finite positive time (s): "
                             f"the simulated time per compiled chunk")
    wall0 = _time.perf_counter()
    solver = make_solver(params, options, v=inputs.get("v"), w=inputs.get("w", 0.0),
                         wdot=inputs.get("wdot", 0.0), vdot=inputs.get("vdot", 0.0),
                         **initial)
    dt = solver.dt
    nsteps = int(round(t_end / dt))
    if abs(nsteps * dt - t_end) > 1e-9 * t_end:
        nsteps = int(math.ceil(t_end / dt))
    every = int(options.record_every)
    nrec = nsteps // every
    nout = len(OUTPUT_NAMES)
    check_record(t_end, dt, nsteps, every, nout, solver.n, int(q_every))
    # the outputs by column (each a contiguous array), filled block by block: the core
    # writes its rows into a block small enough for the cache, whose transpose is then
    # cheap (a transpose of the whole record, or a strided copy per column, cost 10x more)
    cols = np.empty((nout, nrec + 1))
    cols[:, 0] = solver.out
    const = not any(callable(inputs.get(k)) for k in ("v", "w", "wdot", "vdot"))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=nsteps, unit="step", desc=f"simulate ({options.scheme})",
                   leave=False)
    r = 1
    done = 0
    q_t, q_f = [], []
    if q_every:
        q_t.append(0.0)
        q_f.append(solver.q)
    if const:
        per = max(every, int(round((chunk_s if progress else 10.0 * chunk_s) / dt))
                  // every * every)
        if q_every:
            per = int(q_every)
            if per % every:
                raise ParameterError(f"q_every = {q_every} must be a multiple of "
                                     f"record_every = {every}")
        block = np.empty((_RUN_BLOCK, nout))
        while done < nsteps:
            k = min(per, nsteps - done)
            k -= k % every if k >= every else 0
            if k == 0:
                k = nsteps - done
            left = k
            while left > 0:
                kb = min(left, _RUN_BLOCK * every)    # a multiple of every but the last
                m = kb // every
                solver.run(kb, every, rec=block)
                cols[:, r:r + m] = block[:m].T
                r += m
                left -= kb
            done += k
            if q_every:
                q_t.append(done * dt)
                q_f.append(solver.q)
            if bar is not None:
                bar.update(k)
    else:
        # time-varying inputs: the step follows the speed (dt may change from step to
        # step), so the steps run to t_end and every record keeps the time it was taken
        rows, times = [cols[:, 0].copy()], [solver.t]
        k = 0
        while solver.t < t_end - 1e-9 * t_end:      # as nsteps above: ceil(t_end/dt)
            solver.step()       # SolverFailure if the state becomes non-finite
            k += 1
            if k % every == 0:
                rows.append(solver.out.copy())
                times.append(solver.t)
            if q_every and k % q_every == 0:
                q_t.append(solver.t)
                q_f.append(solver.q)
            if bar is not None and k % 1000 == 0:
                bar.update(1000)
        nsteps = k
        cols = np.array(rows).T.copy()
        r = len(rows)
    if bar is not None:
        bar.close()
    wall = _time.perf_counter() - wall0
    time = np.arange(r) * dt * every if const else np.array(times)
    out = {name: cols[j, :r] for j, name in enumerate(OUTPUT_NAMES)}
    energy = solver.energy()
    t_span = nsteps * dt if const else float(time[-1] - time[0])
    summ = summarize(time, out, energy, wall, t_span)
    summ.update(scheme=options.scheme, n=solver.n, n_chosen=solver.auto_mesh,
                sliding=options.sliding, sliding_rule=options.sliding_rule, cfl=options.cfl,
                dt_s=dt, steps=nsteps, t_end_s=t_span)
    # the accuracy monitor's flag (as the FMUs' warning): the error estimate above the
    # accuracy asked for, the energy residual above its tolerance, or a sliding
    # relaxation stopped at its cap
    summ["energy_tolerance"] = options.energy_tolerance
    summ["accuracy"] = options.accuracy
    summ["error_estimate"] = solver.error_estimate()
    # the slip the mesh does not resolve (the estimate's slip power is at least it)
    summ["slip_unresolved"] = solver.slip_unresolved()
    note = solver.slip_unresolved_note(summ["error_estimate"], options.accuracy)
    if note:
        summ["slip_unresolved_note"] = note
    capped, capped_note = solver.relaxation_capped() if options.sliding else (0, None)
    summ["relaxation_capped"] = capped
    if capped:
        capped_note = (f"the sliding relaxation stopped at its cap ({solver.relaxation_cap}) "
                       f"before the friction equilibrium in {capped} step(s): nodes are "
                       f"left beyond their friction limits there; the results near those "
                       f"steps are not the model's")
    if capped_note:
        summ["relaxation_capped_note"] = capped_note
    # the hitch below the speed range the mesh was chosen for (the FMUs' monitor warns
    # once there; a braking run at the caravan, 25 to 5 m/s, was silent here while the
    # driver warned: probe24a)
    range_note = solver.speed_range_note()
    if range_note:
        summ["speed_range_note"] = range_note
    summ["accuracy_warning"] = bool(estimate_or_residual_warns(summ, params)
                                    or (capped or 0) > 0 or range_note is not None)
    # beyond the friction limit (as the FMUs' warning): the largest recorded |F_y| (every
    # step at the default record_every = 1) above mu_s F_z, with sliding
    F_abs = np.abs(out["F_y"])
    f_max = float(F_abs.max()) if F_abs.size else 0.0
    summ["F_y_max_N"] = f_max
    summ["friction_exceeded"] = bool(options.sliding and friction_exceeded(f_max, params))
    if summ["friction_exceeded"]:
        first = int(np.argmax(F_abs > friction_limit(params)))
        summ["friction_note"] = friction_note(f_max, float(time[-1]), params) + (
            f" (first above the limit at t = {float(time[first]):g} s)")
    # a short run's estimate is reported, not judged; where there is no estimate (no
    # companion below its smallest mesh, the estimate switched off) its own note says why
    if not _settled(t_span, params) and summ["error_estimate"]["max"] is not None:
        summ["error_estimate"]["note"] = (
            f"the run is shorter than {_L.EST_SETTLE:g} natural periods: the estimate is "
            f"reported, not judged")
    return SimulationResult(time=time, outputs=out, energy=energy, summary=summ,
                            q_final=solver.q, x=solver.mesh.x.copy(),
                            solver=solver if keep_solver else None,
                            q_time=np.array(q_t) if q_every else None,
                            q_field=np.array(q_f) if q_every else None)
