"""Scenario rig_speed_sweep: Fig. 8b-e of the paper (Table 2 rig, l = 0.3 m).

- Fig. 8b: real part of the rightmost characteristic root against v (linear analysis).
- Fig. 8c: bifurcation diagram. At every speed one FMU run from a tiny and one from a
  large initial disturbance (independent tasks on the Dask cluster), and two sequential
  sweeps, up from v_min and down from v_max, each carrying the final FMU state of one
  speed into the next (fmi2GetFMUstate/serialise at every speed; a resumed sweep
  restores the serialised state from its cache). Coexisting stable rolling and
  micro-shimmy and the hysteresis show as different amplitudes at the same speed.
- Fig. 8d-e counterpart: mean micro-slip power against v, the model's measure of the
  extra rolling resistance (belt current) and tyre heating (temperature).
Summary: the speed range of stable periodic motion, the linear island, the speed of peak
slip power.
"""

from __future__ import annotations

import base64
import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..params import ParameterError, TowedWheelParams
from .spec import RunContext
from ..fields import Range, check_integer, param, validate
from ..sweep import run_tasks, task_key
from .analysis import SETTLED_CHANGE, unsettled_speeds, window_summary
from ..importer import FmuLog, fmu2_slave, unzipped
from ..fmu_build import ensure_fmu
from .fmu_runner import accuracy_warnings, run_fmu
from ..params import fmu_start_values
from .spec import check_points, check_window

__all__ = ["RigSweepSettings", "run", "single_run", "sequential_sweep", "speeds"]


@dataclass(frozen=True)
class RigSweepSettings:
    """rig_speed_sweep: Fig. 8b-e at the rig's caster length."""

    l: float = param("m", "caster length of the sweep", Range(0.01, 10.0), 0.3)
    v_min: float = param("m/s", "lowest towing speed", Range(0.001, 100.0), 0.1)
    v_max: float = param("m/s", "highest towing speed", Range(0.001, 100.0), 1.0)
    n_speeds: float = param("1", "number of speeds", Range(2, 1000), 40)
    t_end: float = param("s", "simulated time at each speed", Range(1.0, 1e5), 120.0)
    h: float = param("s", "communication step", Range(1e-4, 1.0), 1e-2)
    window: float = param("s", "final window for amplitude and mean slip power",
                          Range(0.1, 1e5), 20.0)
    psidot_small: float = param("rad/s", "tiny initial disturbance psidot(0)",
                                Range(-100.0, 100.0), -1e-4)
    psidot_large: float = param("rad/s", "large initial disturbance psidot(0)",
                                Range(-100.0, 100.0), -0.5)
    amp_threshold: float = param("rad", "amplitude above which a run counts as oscillating",
                                 Range(0.0, 1.0), 1e-4)
    kick_w: float = param("m/s", "up-sweep: lateral hitch velocity held over the first "
                          "communication step of every speed (a tiny kick; 0: none)",
                          Range(0.0, 1.0), 1e-3)

    def __post_init__(self) -> None:
        validate(self)
        check_window(self)
        check_points(self)
        check_integer(self, "n_speeds")
        if not self.v_max > self.v_min:
            raise ParameterError(
                f"setting 'v_max' = {self.v_max:g} is out of range: v_max (highest towing "
                f"speed, m/s) must be in (v_min, 100] = ({self.v_min:g}, 100]")

_OUT = ("psi", "P_slip", "P_tow", "q_absmax")


def linear_island(lin: dict[str, Any]) -> tuple[float, float] | None:
    """The speed range where (14) has unstable roots (the linear island)."""
    u = lin["v"][lin["n_unstable"] > 0]
    return (float(u.min()), float(u.max())) if u.size else None


def speeds(s: RigSweepSettings) -> np.ndarray:
    return np.linspace(s.v_min, s.v_max, int(s.n_speeds))


def single_run(fmu_dir: str, params: dict[str, Any], v: float, psidot0: float, t_end: float,
               h: float,
               window: float) -> dict[str, Any]:
    """One FMU run at constant speed; the summary of its last window."""
    p = TowedWheelParams(**dict(params, v=v))
    r = run_fmu(fmu_dir, p, t_end=t_end, h=h, psidot0=psidot0, outputs=list(_OUT))
    out = window_summary(r["time"], r, window)
    out.update(v=v, psidot0=psidot0)
    return out


def sequential_sweep(fmu_dir: str, params: dict[str, Any], vs: list[Any], psidot0: float,
                     t_end: float,
                     h: float, window: float, cache_dir: str | None = None,
                     kick_w: float = 0.0, n: int | None = None) -> list[Any]:
    """Speeds in the given order in one FMU instance, the state carried from speed to speed.

    ``kick_w`` (m/s): a lateral hitch velocity w held over the first communication step
    of every speed, with the matching acceleration (+kick_w/h over that step, -kick_w/h
    over the next: a consistent pair; a small kick, the rig's ever-present disturbance), so that a sweep
    on stable rolling does not decay to a state of 1e-200 rad that no instability can
    lift within a run; 0: none.  The internal step follows the speed (the core
    re-chooses dt at every speed change), so every speed runs at its own resolution.
    After each speed the FMU state is serialised into ``cache_dir`` (with that speed's
    summary), so an interrupted sweep restarts from the last finished speed.
    """
    from fmpy.model_description import read_model_description

    md = read_model_description(fmu_dir)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    types = {v.name: v.type for v in md.modelVariables}
    fmu = fmu2_slave(guid=md.guid, unzipDirectory=fmu_dir,
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="sweep")
    log = FmuLog("TowedWheel FMU (sweep)")     # its messages; warnings go to stderr
    fmu.instantiate(callbacks=log.callbacks())
    p = TowedWheelParams(**dict(params, v=vs[0]))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for name, val in fmu_start_values(p, psidot0=psidot0).items():
        if types.get(name) == "Real":
            fmu.setReal([vr[name]], [float(val)])
    if n is not None:      # mesh points (the FMU's default otherwise)
        if types.get("n") == "Integer":
            fmu.setInteger([vr["n"]], [int(n)])
        else:
            fmu.setReal([vr["n"]], [float(n)])
    fmu.exitInitializationMode()
    cache = Path(cache_dir) if cache_dir else None
    results = []
    t = 0.0
    start = 0
    if cache is not None:
        for k in range(len(vs) - 1, -1, -1):
            f = cache / f"speed{k:04d}.json"
            if f.exists():
                saved = json.loads(f.read_text())
                state = fmu.deSerializeFMUstate(base64.b64decode(saved["state"]))
                fmu.setFMUstate(state)
                fmu.freeFMUstate(state)
                results = saved["results"]
                t = saved["t"]
                start = k + 1
                break
    # the accuracy monitor's output too (the window block's energy_residual; it was null
    # for every speed of a sweep), when the FMU has it
    names = list(_OUT) + [x for x in ("energy_residual",) if x in vr]
    ids = [vr[n] for n in names]
    n = int(round(t_end / h))
    for k in range(start, len(vs)):
        fmu.setReal([vr["v_hitch_x"]], [float(vs[k])])
        rows = np.empty((n, len(names)))
        times = np.empty(n)
        logged = len(log.messages)
        for i in range(n):
            if kick_w and i < 2:
                # the kick as a consistent pair (docs/bifurcation.md, section 4): the
                # hitch moves sideways by kick_w h, its velocity held at kick_w over
                # step 0 and at 0 over step 1, the acceleration the mean over each step
                # of that velocity's change, +kick_w/h then -kick_w/h (what the FMU's
                # differentiate_velocity would compute from the velocities)
                fmu.setReal([vr["v_hitch_y"], vr["a_hitch_y"]],
                            [float(kick_w), float(kick_w) / h] if i == 0
                            else [0.0, -float(kick_w) / h])
            elif kick_w and i == 2:
                fmu.setReal([vr["a_hitch_y"]], [0.0])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t = t + h
            times[i] = t
            rows[i] = fmu.getReal(ids)
        r: dict[str, Any] = {name: rows[:, j] for j, name in enumerate(names)}
        # the warnings logged at this speed (accuracy_warning was false at every speed:
        # the sweep kept none); the FMU warns once per instance, so in a sweep at the
        # speed where a warning first fires
        r["accuracy_warnings"] = accuracy_warnings(log.messages[logged:])
        summ = window_summary(times, r, window)
        summ.update(v=float(vs[k]))
        results.append(summ)
        if cache is not None:
            cache.mkdir(parents=True, exist_ok=True)
            st = fmu.getFMUstate()
            blob = base64.b64encode(bytes(fmu.serializeFMUstate(st))).decode()
            fmu.freeFMUstate(st)
            (cache / f"speed{k:04d}.json").write_text(
                json.dumps({"state": blob, "results": results, "t": t}))
    fmu.terminate()
    fmu.freeInstance()
    return results


def run(p: TowedWheelParams, s: RigSweepSettings, out: Path,
        ctx: RunContext = RunContext()) -> dict[str, Any]:
    from ..linear.sweeps import rightmost_along_v

    out.mkdir(parents=True, exist_ok=True)
    base = p.replace(l=s.l)
    fdir = unzipped(ensure_fmu(ctx.fmu))
    vs = speeds(s)
    lin = rightmost_along_v(base, np.linspace(s.v_min, s.v_max, 200))
    params = {k: getattr(base, k) for k in base.__dataclass_fields__ if k != "v"}
    common = dict(fmu_dir=fdir, params=params, t_end=s.t_end, h=s.h, window=s.window)
    # the cache keys name the FMU by its GUID (the extraction folder is not part of them)
    from fmpy.model_description import read_model_description
    guid = read_model_description(fdir).guid
    cache = out / "cache"
    tasks: list[tuple[str, Callable[..., Any], dict[str, Any]]] = []
    # the up-sweep starts on stable rolling at v_min (tiny disturbance, a tiny kick at
    # every speed); the down-sweep starts on the stable orbit at the top of the linear
    # island (large disturbance at the highest speed inside it) and carries it down
    isl = linear_island(lin)
    inside = vs[(vs >= isl[0]) & (vs <= isl[1])] if isl else vs
    v_top = float(inside.max()) if inside.size else float(vs.max())
    down_vs = vs[vs <= v_top][::-1]
    # longest tasks first (the two sequential sweeps, then the fast speeds), so that the
    # workers finish together
    for tag, order, pd, kick in (("up", vs, s.psidot_small, s.kick_w),
                                 ("down", down_vs, s.psidot_large, 0.0)):
        kw = dict(common, vs=[float(v) for v in order], psidot0=float(pd), kick_w=float(kick))
        key = task_key(f"sweep-{tag}", fmu_guid=guid,
                       **{k: kw[k] for k in kw if k != "fmu_dir"})
        kw["cache_dir"] = str(cache / key)
        tasks.append((key, sequential_sweep, kw))
    for v in vs[::-1]:
        for tag, pd in (("small", s.psidot_small), ("large", s.psidot_large)):
            kw = dict(common, v=float(v), psidot0=float(pd))
            key = task_key(f"run-{tag}", fmu_guid=guid,
                           **{k: kw[k] for k in kw if k != "fmu_dir"})
            tasks.append((key, single_run, kw))
    res = run_tasks(tasks, cache_dir=cache, options=ctx.sweep, desc="rig speed sweep")
    small, large = {}, {}
    for key, r in res.items():
        if key.startswith("run-small"):
            small[r["v"]] = r
        elif key.startswith("run-large"):
            large[r["v"]] = r
    up = [r for k, r in res.items() if k.startswith("sweep-up")][0]
    down = [r for k, r in res.items() if k.startswith("sweep-down")][0]
    nan = {"amplitude_rad": float("nan"), "mean_slip_power_w": float("nan")}
    down_by_v = {r["v"]: r for r in down}
    up_by_v = {r["v"]: r for r in up}
    rows = []
    for v in vs:
        v = float(v)
        rows.append([v, small[v]["amplitude_rad"], large[v]["amplitude_rad"],
                     up_by_v[v]["amplitude_rad"], down_by_v.get(v, nan)["amplitude_rad"],
                     small[v]["mean_slip_power_w"], large[v]["mean_slip_power_w"],
                     up_by_v[v]["mean_slip_power_w"],
                     down_by_v.get(v, nan)["mean_slip_power_w"],
                     large[v]["frequency_hz"]])
    hdr = ["v_m_s", "amp_small_rad", "amp_large_rad", "amp_up_rad", "amp_down_rad",
           "slip_small_w", "slip_large_w", "slip_up_w", "slip_down_w", "freq_large_hz"]
    with (out / "bifurcation.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(hdr)
        w.writerows(rows)
    with (out / "rightmost_root.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["v_m_s", "re_per_s", "f_hz", "n_unstable"])
        w.writerows(zip(lin["v"], lin["re_per_s"], lin["f_hz"], lin["n_unstable"]))
    # the numeric columns (freq_large_hz may be null: a decayed run has no frequency;
    # the CSV leaves that cell empty, docs/outputs.md); a speed a sweep did not reach is nan
    A = np.array([r[:9] for r in rows], dtype=float)
    osc = (np.fmax(A[:, 2], A[:, 4]) > s.amp_threshold)
    unstable_v = lin["v"][lin["n_unstable"] > 0]
    # hysteresis: the down-sweep still on the orbit where the up-sweep is still rolling
    down_osc = np.nan_to_num(A[:, 4], nan=0.0) > s.amp_threshold
    up_osc = A[:, 3] > s.amp_threshold
    both = down_osc & ~up_osc
    down_on = vs[down_osc]
    slip = np.nanmax(A[:, 5:9], axis=1)
    every = [r for rs in (small.values(), large.values(), up, down) for r in rs]
    unsettled = unsettled_speeds(every, s.amp_threshold)
    summary = {
        "scenario": "rig_speed_sweep", "l_m": s.l, "speeds_m_s": [float(v) for v in vs],
        "t_end_s": s.t_end,
        "linear_island_m_s": ([float(unstable_v.min()), float(unstable_v.max())]
                              if unstable_v.size else None),
        "stable_periodic_range_m_s": ([float(vs[osc].min()), float(vs[osc].max())]
                                      if osc.any() else None),
        "periodic_below_island": bool(unstable_v.size and osc.any()
                                      and vs[osc].min() < unstable_v.min()),
        "peak_slip_power_speed_m_s": float(vs[int(np.argmax(slip))]),
        "peak_slip_power_w": float(np.max(slip)),
        "hysteresis": bool(both.any()),
        "coexistence_range_m_s": ([float(vs[both].min()), float(vs[both].max())]
                                  if both.any() else None),
        "down_sweep_start_m_s": v_top,
        "down_sweep_lowest_orbit_m_s": float(down_on.min()) if down_on.size else None,
        "up_sweep_first_orbit_m_s": float(vs[up_osc].min()) if up_osc.any() else None,
        # the speeds whose verdict (orbit or rolling) a longer t_end could turn, in any
        # of the four runs (probe22c: at 40 s per speed the up-sweep was still growing
        # inside the island and up_sweep_first_orbit_m_s was read from it, silently)
        "unsettled_m_s": unsettled,
        # the speeds where a run's FMU warned of its accuracy (the window blocks'
        # accuracy_warning; no flag reached this summary before, probe22c)
        "accuracy_warning_m_s": sorted({float(r["v"]) for r in every
                                        if r.get("accuracy_warning")}),
    }
    if unsettled:
        summary["unsettled_note"] = (
            f"at {len(unsettled)} speed(s) a run's amplitude still changes "
            f"by more than {SETTLED_CHANGE:.0%} between the halves of its window (t_end = "
            f"{s.t_end:g} s per speed): the ranges and speeds above that rest on them may "
            f"move with a longer t_end")
    _figures(out, lin, A, summary, params)
    return summary


#: the runs of bifurcation.csv as drawn: (amplitude column, label, marker, size, fill,
#: colour); the slip-power column of each is 4 further on
_RUN_STYLE = (
    (1, "single run, tiny disturbance", "o", 9, "none", "tab:gray"),
    (2, "single run, large disturbance", "s", 4, "tab:blue", "tab:blue"),
    (3, "up-sweep from rolling (state carried)", "^", 7, "none", "tab:purple"),
    (4, "down-sweep from the orbit (state carried)", "v", 7, "none", "tab:green"))


def _figures(out, lin, A, summary, params) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    ax[0].plot(lin["v"], lin["re_per_s"], "k-")
    ax[0].axhline(0, color="0.5", lw=0.6)
    ax[0].set_ylabel("Re lambda [1/s]")
    ax[0].set_title("(b) rightmost characteristic root", fontsize=9)
    v = A[:, 0]
    # markers told apart: sizes, fills and colours differ, so that none hides another
    for j, lab, m, ms, fill, col in _RUN_STYLE:
        ax[1].plot(v, A[:, j], m, ms=ms, mfc=fill, mec=col, color=col, label=lab)
    isl = summary["linear_island_m_s"]
    for a in ax:
        if isl:
            a.axvspan(isl[0], isl[1], color="tab:red", alpha=0.08)
    ax[1].set_ylabel("amplitude of psi [rad]")
    ax[1].set_title("(c) bifurcation diagram (island shaded)", fontsize=9)
    ax[1].legend(fontsize=8)
    # each run in (d-e) as in (c): its colour and marker (the default colour cycle gave
    # the down-sweep orange and the up-sweep the green of (c)'s down-sweep)
    style = {j: (m, fill, col) for j, _, m, _, fill, col in _RUN_STYLE}
    for j, lab in ((6, "large disturbance"), (8, "down-sweep"), (7, "up-sweep")):
        m, fill, col = style[j - 4]           # slip column j: amplitude column j - 4
        ax[2].plot(v, A[:, j], "-", marker=m, ms=5, mfc=fill, mec=col, color=col, lw=1.2,
                   label=lab)
    ax[2].set_ylabel("mean micro-slip power [W]")
    ax[2].set_xlabel("v [m/s]")
    ax[2].set_title("(d-e) micro-slip dissipation: rolling resistance and heating", fontsize=9)
    ax[2].legend(fontsize=8)
    # the set by its name in the paper, else its values (it said "rig of Table 2" for a
    # scenario file of any other set)
    from ..plotting.labels import set_label, unit_of
    which = set_label(params, ignore=("v", "l"))
    if which is None:
        items = [f"{k} = {params[k]:g}" + ("" if unit_of(k) == "1" else f" {unit_of(k)}")
                 for k in ("a", "sigma", "k", "b", "J_A", "F_z") if k in params]
        # the values on lines of their own, three a line (the figure's 7 in at 10 pt)
        which = "".join(", ".join(items[i:i + 3]) + "\n" for i in range(0, len(items), 3))
    else:
        which += ", "
    fig.suptitle(f"{which}l = {summary['l_m']:g} m, sliding on; "
                 f"{summary['t_end_s']:g} s per speed", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "fig8bcde.png", dpi=110)
    plt.close(fig)
