"""Scenarios: short versions of each, through the CLI's functions; outputs checked
against the paper where it gives numbers; scenario-file validation; Dask and resume."""

import dataclasses
import fnmatch
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from towedwheel.params import ParameterError, TowedWheelParams
from towedwheel.scenarios import list_scenarios, load_scenario, run_scenario, scenario_dir
from towedwheel.scenarios.fmu_runner import run_fmu
from towedwheel.scenarios.fmu_vs_native import compare
from towedwheel.sweep import SweepOptions

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fmu(built):
    return str(built.fmu("TowedWheel"))


def not_blank(png: Path) -> bool:
    import matplotlib.image as mpimg
    img = mpimg.imread(str(png))
    return png.stat().st_size > 10_000 and float(np.std(img[..., :3])) > 0.02


def test_list_has_all_five():
    names = set(list_scenarios())
    assert {"micro_shimmy_M", "rig_speed_sweep", "stability_charts", "hitch_excitation",
            "fmu_vs_native"} <= names


def test_fmu_and_sweep_options_where_a_scenario_uses_them():
    """probe21b: `scenario run` refuses --fmu for a kind that runs no FMU and
    --workers/--scheduler/--serial for one without a Dask sweep (they were ignored without
    a word); USES_FMU and USES_SWEEP are what the kinds' modules read from their
    RunContext."""
    import importlib
    import inspect
    from towedwheel.scenarios import KINDS, USES_FMU, USES_SWEEP
    for kind, (mod, _) in KINDS.items():
        src = inspect.getsource(importlib.import_module(f"towedwheel.scenarios.{mod}"))
        assert ("ctx.fmu" in src) == (kind in USES_FMU), kind
        assert ("ctx.sweep" in src) == (kind in USES_SWEEP), kind


def test_micro_shimmy_M(fmu, tmp_path):
    """Fig. 5 at M: amplitude bounds of the paper, peaks near f_n, sliding lower."""
    s = run_scenario("micro_shimmy_M", tmp_path, fmu=fmu)
    assert (tmp_path / "summary.json").exists() and not_blank(tmp_path / "fig5.png")
    for f in ("micro_shimmy_sliding.csv", "micro_shimmy_no_sliding.csv",
              "deformation_t_star.csv", "spectra.csv"):
        assert (tmp_path / f).stat().st_size > 100
    fn = s["f_n_hz"]
    assert s["no_sliding"]["amplitude_rad"] < np.pi / 4        # paper: somewhat below pi/4
    assert s["no_sliding"]["amplitude_rad"] > 0.3              # a large orbit, not decay
    assert s["no_sliding"]["q_max_m"] > 0.05                   # paper: nearly 100 mm
    assert all(s["paper_checks"].values())
    assert s["sliding"]["amplitude_rad"] < 0.016               # paper: below 0.016 rad
    # the FMU run equals the native solver's pinned run (tests/reference): the FMU
    # samples psi and P_slip at its 1 ms communication points, the native run on its own
    # grid; measured differences 1.4e-5 (sliding) and 2.2e-5 (no sliding) in amplitude,
    # 3.2e-4 in mean slip power, 1e-8 in frequency
    pinned = json.loads((ROOT / "tests" / "reference" / "pinned_physics.json").read_text())
    for case, key in (("sliding", "M"), ("no_sliding", "M_no_sliding")):
        ref = pinned["cases"][key]["default_mesh"]
        assert s[case]["amplitude_rad"] == pytest.approx(ref["amplitude_rad"], rel=1e-4)
        assert s[case]["frequency_hz"] == pytest.approx(ref["frequency_hz"], rel=1e-6)
    ref = pinned["cases"]["M"]["default_mesh"]
    assert s["sliding"]["mean_slip_power_w"] == pytest.approx(ref["mean_slip_power_w"],
                                                              rel=2e-3)
    assert s["sliding"]["amplitude_rad"] < 0.1 * s["no_sliding"]["amplitude_rad"]
    for case in ("sliding", "no_sliding"):
        assert abs(s[case]["frequency_hz"] / fn - 1) < 0.1     # peaks near f_n = 2 Hz
    assert s["sliding"]["frequency_hz"] < s["no_sliding"]["frequency_hz"]
    assert s["sliding"]["mean_slip_power_w"] > 0
    # which column is which in the written files: spectra.csv's columns against the
    # runs' amplitudes (a Hann-windowed sine of amplitude A peaks at A, minus at most
    # 1.4 dB of scalloping: within 20 %; the no-sliding orbit is 30 times the sliding
    # one, so a swap cannot pass), at the runs' frequencies (within one bin)
    spec = np.genfromtxt(tmp_path / "spectra.csv", delimiter=",", names=True)
    df = spec["f_hz"][1] - spec["f_hz"][0]
    for case in ("sliding", "no_sliding"):
        col = spec[f"psi_amp_{case}_rad"]
        assert np.max(col) == pytest.approx(s[case]["amplitude_rad"], rel=0.2), case
        assert abs(spec["f_hz"][np.argmax(col)] - s[case]["frequency_hz"]) <= df, case
    # deformation_t_star.csv: its edge rows (x = -a, +a) are q_R, q_L of each run's
    # time series at t_star (the same FMU outputs, written twice: equal to print
    # precision, 1e-12 m)
    q = np.genfromtxt(tmp_path / "deformation_t_star.csv", delimiter=",", names=True)
    for case in ("sliding", "no_sliding"):
        ts = np.genfromtxt(tmp_path / f"micro_shimmy_{case}.csv", delimiter=",", names=True)
        i = int(np.argmin(np.abs(ts["time"] - s["t_star_s"])))
        assert q["x_m"][0] < 0.0 < q["x_m"][-1]
        assert q[f"q_{case}_m"][0] == pytest.approx(ts["q_R"][i], abs=1e-12), case
        assert q[f"q_{case}_m"][-1] == pytest.approx(ts["q_L"][i], abs=1e-12), case


def test_fig5_states_the_runs_sliding_amplitude(fmu, tmp_path, monkeypatch):
    """probe21b: fig5.png's note said "the motion is a micro-shimmy (below 0.016 rad)"
    whatever the run: a 14 s run at 0.035 rad said so too. Now it gives the run's own
    amplitude (the summary's) beside the paper's bound; every text inside the figure."""
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    s = run_scenario("micro_shimmy_M", tmp_path, fmu=fmu,
                     settings={"t_end": 6.0, "t_star": 5.0, "window": 4.0})
    (saved,) = [f for f in figs if f.path.endswith("fig5.png")]
    note = " ".join(t.get_text() for ax in saved.fig.axes for t in ax.texts)
    amp = s["sliding"]["amplitude_rad"]
    assert amp > 0.016                          # not settled: above the paper's bound
    assert f"amplitude in the last 4 s is {amp:.3g} rad" in note, note
    assert "micro-shimmy (below 0.016 rad)" not in note
    assert saved.inside, saved.outside


def test_rig_speed_sweep_on_local_dask_cluster(fmu, tmp_path):
    """Short sweep on a LocalCluster (loopback, 2 workers): the linear island, periodic
    micro-shimmy below it from the large disturbance or the down-sweep, slip-power peak."""
    settings = dict(v_min=0.36, v_max=0.96, n_speeds=6, t_end=30.0, window=8.0)
    s = run_scenario("rig_speed_sweep", tmp_path, settings=settings, fmu=fmu,
                     sweep=SweepOptions(workers=2, progress=False))
    lo, hi = s["linear_island_m_s"]
    assert abs(lo - 0.44) <= 0.01 and abs(hi - 0.75) <= 0.01   # paper: 0.44-0.75 m/s
    assert s["stable_periodic_range_m_s"][0] < 0.44            # micro-shimmy below island
    assert 0.25 <= s["peak_slip_power_speed_m_s"] <= 0.75      # paper: heating 0.25-0.6
    # on this grid (0.36, 0.48, ... m/s) the peak is at 0.48 m/s, the first speed inside
    # the island; 0.6 m/s dissipates much less (measured 0.117 against 0.343 W at the
    # mesh-and-step rule's defaults): band 0.6 of the peak.  At 0.36 m/s, just above the
    # fold's mesh limit (0.355 m/s, docs/bifurcation.md), the large orbit lives on at the
    # defaults (0.282 W); on the former n = 150 and its coarser step the fold was at
    # 0.366 m/s and the run decayed (0.167 W): asserted as half the peak or more
    assert s["peak_slip_power_speed_m_s"] == pytest.approx(0.48)
    # the speeds a longer t_end could turn are grid speeds, with their note exactly when
    # there are any (analysis.unsettled_speeds; the rule itself: test_periodic.py)
    assert set(s["unsettled_m_s"]) <= set(s["speeds_m_s"])
    assert ("unsettled_note" in s) == bool(s["unsettled_m_s"])
    # the accuracy flags of the runs reach the summary: the speeds of the cached runs'
    # window blocks that warned (probe22c: no flag reached it)
    blocks = []
    for f in (tmp_path / "cache").glob("*.json"):
        r = json.loads(f.read_text())
        blocks += r if isinstance(r, list) else [r]
    warned = sorted({b["v"] for b in blocks if isinstance(b, dict) and b.get("accuracy_warning")})
    assert s["accuracy_warning_m_s"] == warned
    rows = np.genfromtxt(tmp_path / "bifurcation.csv", delimiter=",", names=True)
    slip = dict(zip(np.round(rows["v_m_s"], 6), rows["slip_large_w"]))
    assert slip[0.6] < 0.6 * slip[0.48] and slip[0.36] > 0.5 * slip[0.48]
    # the large-disturbance orbit at 0.6 m/s (30 s run, last 8 s) against the settled
    # native orbit (120 s, last 20 s; tests/reference): 0.65 % apart, band 2 %
    pinned = json.loads((ROOT / "tests" / "reference" / "pinned_physics.json").read_text())
    amp = dict(zip(np.round(rows["v_m_s"], 6), rows["amp_large_rad"]))
    ref = pinned["cases"]["rig_v0.60"]["default_mesh"]["amplitude_rad"]
    assert amp[0.6] == pytest.approx(ref, rel=0.02)
    assert not_blank(tmp_path / "fig8bcde.png")
    rows = (tmp_path / "bifurcation.csv").read_text().splitlines()
    assert len(rows) == 7
    # resume: a second run reuses every cached task (no recomputation, same numbers)
    cache = tmp_path / "cache"
    n_cached = len(list(cache.glob("*.json")))
    assert n_cached == 6 * 2 + 2
    s2 = run_scenario("rig_speed_sweep", tmp_path, settings=settings, fmu=fmu,
                      sweep=SweepOptions(serial=True, progress=False))
    assert s2["stable_periodic_range_m_s"] == s["stable_periodic_range_m_s"]
    assert s2["wall_s"] < s["wall_s"]


def _snapshot(folder: Path) -> dict:
    """{relative path: (bytes, mtime_ns)} of every file below folder."""
    return {f.relative_to(folder).as_posix(): (f.read_bytes(), f.stat().st_mtime_ns)
            for f in sorted(folder.rglob("*")) if f.is_file()}


def test_interrupted_sweep_resumes(fmu, tmp_path):
    """Resume after an interruption: the same results byte for byte, the finished cache
    files are not rewritten, and the state-carrying sweep restarts from the serialised
    FMU state of its last finished speed (an off-by-one resume recomputes a finished
    speed and fails both checks)."""
    settings = dict(v_min=0.5, v_max=0.6, n_speeds=3, t_end=3.0, window=1.0)
    opts = SweepOptions(serial=True, progress=False)
    run_scenario("rig_speed_sweep", tmp_path, settings=settings, fmu=fmu, sweep=opts)
    first_csv = (tmp_path / "bifurcation.csv").read_bytes()
    cache = tmp_path / "cache"
    before = _snapshot(cache)
    # as if interrupted: one independent run and the down-sweep's last two speeds missing
    victim = sorted(cache.glob("run-large-*.json"))[0]
    victim.unlink()
    sweep_dir = [d for d in cache.iterdir() if d.is_dir() and d.name.startswith("sweep-down")][0]
    (cache / f"{sweep_dir.name}.json").unlink()
    for k in (1, 2):
        (sweep_dir / f"speed{k:04d}.json").unlink()
    removed = {victim.relative_to(cache).as_posix(), f"{sweep_dir.name}.json",
               f"{sweep_dir.name}/speed0001.json", f"{sweep_dir.name}/speed0002.json"}
    run_scenario("rig_speed_sweep", tmp_path, settings=settings, fmu=fmu, sweep=opts)
    after = _snapshot(cache)
    assert set(after) == set(before)
    for name, (data, mtime) in before.items():
        assert after[name][0] == data, f"{name} differs after the resume"
        if name not in removed:
            assert after[name][1] == mtime, f"{name} was rewritten by the resume"
    assert (tmp_path / "bifurcation.csv").read_bytes() == first_csv


def test_rig_sweep_columns_are_the_runs_they_name(fmu, tmp_path):
    """bifurcation.csv's columns against the runs they name (docs/outputs.md): the
    down-sweep starts at the highest speed inside the linear island (0.7 m/s on the grid
    0.6, 0.7, 0.8 m/s; the island ends at 0.75 m/s) from the large disturbance without
    a kick, so its first speed is the single large-disturbance run there, and it goes
    down (0.8 m/s, above its start, is empty: nan); the up-sweep goes up from v_min with
    the tiny disturbance and the kick.  Each sweep column is also the sequential sweep
    run here directly with the speeds in the stated order (bitwise: the same calls)."""
    from towedwheel.fmu_build import ensure_fmu
    from towedwheel.importer import unzipped
    from towedwheel.scenarios.rig_sweep import sequential_sweep, single_run
    settings = dict(v_min=0.6, v_max=0.8, n_speeds=3, t_end=3.0, window=1.0)
    s = run_scenario("rig_speed_sweep", tmp_path, settings=settings, fmu=fmu,
                     sweep=SweepOptions(serial=True, progress=False))
    assert s["down_sweep_start_m_s"] == pytest.approx(0.7)
    rows = np.genfromtxt(tmp_path / "bifurcation.csv", delimiter=",", names=True)
    at = {round(float(v), 6): i for i, v in enumerate(rows["v_m_s"])}
    assert sorted(at) == [0.6, 0.7, 0.8]
    spec = load_scenario(scenario_dir() / "rig_speed_sweep.toml", settings)
    st = spec.settings
    base = spec.params.replace(l=st.l)
    params = {k: getattr(base, k) for k in base.__dataclass_fields__ if k != "v"}
    fdir = unzipped(ensure_fmu(fmu))
    common = dict(t_end=st.t_end, h=st.h, window=st.window)
    # the down-sweep: nan above its start, its first speed the single large run
    for col in ("amp_down_rad", "slip_down_w"):
        assert np.isnan(rows[col][at[0.8]]), col
    # 1e-9 relative: the sweep's communication points are sums t += h, the single run's
    # are i h; they differ in the last bits, and over 3 s of the orbit the outputs by
    # round-off (measured 3.6e-15 in the amplitude, 1.3e-12 in the slip power)
    same = dict(rel=1e-9, abs=0.0)
    large = single_run(fdir, params, 0.7, st.psidot_large, **common)
    assert rows["amp_down_rad"][at[0.7]] == pytest.approx(large["amplitude_rad"], **same)
    assert rows["amp_large_rad"][at[0.7]] == large["amplitude_rad"]
    assert rows["slip_down_w"][at[0.7]] == pytest.approx(large["mean_slip_power_w"], **same)
    assert rows["slip_large_w"][at[0.7]] == large["mean_slip_power_w"]
    assert rows["freq_large_hz"][at[0.7]] == large["frequency_hz"]
    small = single_run(fdir, params, 0.6, st.psidot_small, **common)
    assert rows["amp_small_rad"][at[0.6]] == small["amplitude_rad"]
    assert rows["slip_small_w"][at[0.6]] == small["mean_slip_power_w"]
    # each sweep column is its sweep, in its order
    down = sequential_sweep(fdir, params, [0.7, 0.6], st.psidot_large, kick_w=0.0, **common)
    up = sequential_sweep(fdir, params, [0.6, 0.7, 0.8], st.psidot_small,
                          kick_w=st.kick_w, **common)
    for tag, res in (("down", down), ("up", up)):
        for r in res:
            i = at[round(r["v"], 6)]
            assert rows[f"amp_{tag}_rad"][i] == r["amplitude_rad"], (tag, r["v"])
            assert rows[f"slip_{tag}_w"][i] == r["mean_slip_power_w"], (tag, r["v"])
    # the carried state matters: the down-sweep's second speed is not a fresh run there
    # (else a sweep that restarted at every speed would pass)
    fresh = single_run(fdir, params, 0.6, st.psidot_large, **common)
    assert rows["amp_down_rad"][at[0.6]] != pytest.approx(fresh["amplitude_rad"], rel=1e-6)


def _rig_values():
    """The rig of Table 2's parameters but v (the rig_speed_sweep figure's set)."""
    from towedwheel.params import load_params
    from towedwheel.resources import params_dir
    p = load_params(params_dir() / "table2_rig.toml")
    return {k: getattr(p, k) for k in p.__dataclass_fields__ if k != "v"}


_RIG = _rig_values()


def test_fig8bcde_title_names_the_rig_only_when_it_is_the_rig(tmp_path, monkeypatch):
    """fig8bcde.png's title said "rig of Table 2" for a scenario file of any set (left by
    the reader's probe, fixed in the same session): the rig's values give its name (l
    aside: the figure states it), any other set its values with their units."""
    from _figures import saved_figures
    from towedwheel.scenarios.rig_sweep import _figures
    figs = saved_figures(monkeypatch)
    v = np.linspace(0.1, 1.0, 4)
    A = np.column_stack([v] + [np.full(4, 1e-3 * (k + 1)) for k in range(9)])
    summary = {"linear_island_m_s": [0.44, 0.76], "l_m": 0.3, "t_end_s": 30.0}
    _figures(tmp_path, {"v": v, "re_per_s": -v}, A, summary, dict(_RIG, l=0.5))
    title = figs[-1].fig._suptitle.get_text()
    assert title.startswith("rig of Table 2, l = 0.3 m"), title
    other = dict(_RIG, F_z=2.0 * _RIG["F_z"])
    _figures(tmp_path, {"v": v, "re_per_s": -v}, A, summary, other)
    title = figs[-1].fig._suptitle.get_text()
    assert "Table 2" not in title and f"F_z = {other['F_z']:g} N" in title, title
    assert f"a = {_RIG['a']:g} m" in title and figs[-1].inside, (title, figs[-1].outside)


def test_fig8bcde_draws_each_run_in_one_colour(tmp_path, monkeypatch):
    """probe21b: panel (d-e) of fig8bcde.png took matplotlib's colour cycle, so the
    down-sweep was orange there and the up-sweep green, the colour of (c)'s down-sweep.
    Now each run has the colour (and marker) of (c) in both panels."""
    from _figures import saved_figures
    from matplotlib.colors import to_hex
    from towedwheel.scenarios.rig_sweep import _figures
    figs = saved_figures(monkeypatch)
    v = np.linspace(0.1, 1.0, 4)
    A = np.column_stack([v] + [np.full(4, 1e-3 * (k + 1)) for k in range(9)])
    _figures(tmp_path, {"v": v, "re_per_s": -v}, A,
             {"linear_island_m_s": [0.44, 0.76], "l_m": 0.3, "t_end_s": 30.0}, _RIG)
    ax_c, ax_de = figs[-1].fig.axes[1], figs[-1].fig.axes[2]

    def colours(ax):
        return {ln.get_label(): (to_hex(ln.get_color()), ln.get_marker())
                for ln in ax.get_lines() if not ln.get_label().startswith("_")}
    c, de = colours(ax_c), colours(ax_de)
    for short, long in (("large disturbance", "single run, large disturbance"),
                        ("down-sweep", "down-sweep from the orbit (state carried)"),
                        ("up-sweep", "up-sweep from rolling (state carried)")):
        assert de[short] == c[long], (short, de[short], c[long])
    assert len({col for col, _ in de.values()}) == 3


def test_cache_key_names_code_and_fmu():
    """A cached result is tied to the code version and to the FMU (its GUID)."""
    from towedwheel import sweep
    k = sweep.task_key("run", v=0.5, fmu_guid="{a}")
    assert k == sweep.task_key("run", v=0.5, fmu_guid="{a}")
    assert k != sweep.task_key("run", v=0.5, fmu_guid="{b}")
    saved = sweep._CODE_VERSION[:]
    try:
        sweep._CODE_VERSION[:] = ["0.0.0+other"]
        assert k != sweep.task_key("run", v=0.5, fmu_guid="{a}")
    finally:
        sweep._CODE_VERSION[:] = saved
    assert sweep.code_version().startswith(__import__("towedwheel").__version__ + "+")


def test_stability_charts(fmu, tmp_path, monkeypatch):
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    settings = dict(grid_V=10, grid_L=8, n_omega=200)
    s = run_scenario("stability_charts", tmp_path, settings=settings, fmu=fmu,
                     sweep=SweepOptions(serial=True, progress=False))
    for f in ("fig2.png", "fig3.png", "fig4.png", "fig3_vcr.png", "fig8a.png"):
        assert not_blank(tmp_path / f), f
    # probe21b: in the four-panel figures each panel's legend ran over its L tick labels;
    # now one legend below the panels, clear of every axes, with every entry once
    for saved in figs:
        if saved.path.endswith(("fig3.png", "fig4.png")):
            f = saved.fig
            assert all(ax.get_legend() is None for ax in f.axes)
            (leg,) = f.legends
            texts = [t.get_text() for t in leg.get_texts()]
            assert len(texts) == len(set(texts)) and "Hopf boundary" in texts
            box = leg.get_window_extent()
            for ax in f.axes:
                assert box.y1 <= ax.get_tightbbox().y0 + 1, saved.path
            assert saved.inside, saved.outside
    assert (tmp_path / "fig4b_hopf.csv").stat().st_size > 1000
    assert s["panels"]["fig2"]["asymptotes_V"][0] == pytest.approx(1 / (2 * np.pi), rel=1e-6)
    assert s["vcr_sigma_50"] == pytest.approx(1 / np.pi, rel=0.03)
    _check_chart_files(tmp_path, s)


def _check_chart_files(out: Path, s: dict) -> None:
    """The stability charts' CSVs are what they name, against eq. (14) itself: every Hopf
    point (omega, V, L) of each panel, with the panel's Sigma, zeta, B, is a root
    D(i omega) = 0 (|D| below 1e-10 of |D| at 1.01 omega; measured at most 4e-12), and
    so is every (v, l, omega) of Fig. 8a at the rig's dimensionless point, with f_hz =
    omega v / (2 a) / (2 pi); each counts cell is n_unstable of its (V, L) (a sample of
    cells); V_cr(Sigma) starts at 1/(2 pi) for Sigma = 0 (the limit of eq. (16), to the
    scan's 1e-4) and rises to the summary's value at Sigma = 50."""
    from towedwheel.linear.charfun import D
    from towedwheel.linear.roots import n_unstable
    from towedwheel.params import DimensionlessParams, load_params, to_dimensionless

    def root_ratio(om, p):
        return abs(D(1j * om, p)) / abs(D(1j * om * 1.01, p))
    for stem, pan in s["panels"].items():
        h = np.genfromtxt(out / f"{stem}_hopf.csv", delimiter=",", names=True)
        assert len(h) == pan["hopf_points"], stem
        for om, V, L in list(zip(h["omega"], h["V"], h["L"]))[::25]:
            p = DimensionlessParams(V=V, L=L, Sigma=pan["Sigma"], zeta=pan["zeta"], B=pan["B"])
            assert root_ratio(om, p) < 1e-10, (stem, om, V, L)
        c = np.genfromtxt(out / f"{stem}_counts.csv", delimiter=",", names=True)
        for V, L, n in list(zip(c["V"], c["L"], c["n_unstable"]))[3::17]:
            p = DimensionlessParams(V=V, L=L, Sigma=pan["Sigma"], zeta=pan["zeta"], B=pan["B"])
            assert n == n_unstable(p), (stem, V, L)
    base = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml")
    h = np.genfromtxt(out / "fig8a_hopf.csv", delimiter=",", names=True)
    for v, l, om, f in list(zip(h["v_m_s"], h["l_m"], h["omega"], h["f_hz"]))[::20]:
        p = base.replace(v=float(v), l=float(l))
        assert root_ratio(om, to_dimensionless(p)) < 1e-10, (v, l, om)
        assert f == pytest.approx(om * v / (2 * p.a) / (2 * np.pi), rel=1e-12)
    vc = np.genfromtxt(out / "fig3_vcr.csv", delimiter=",", names=True)
    assert vc["Sigma"][0] == 0.0 and vc["Sigma"][-1] == pytest.approx(50.0, rel=1e-12)
    assert vc["V_cr"][0] == pytest.approx(1 / (2 * np.pi), abs=1e-4)
    assert vc["V_cr"][-1] == s["vcr_sigma_50"] and np.all(np.diff(vc["V_cr"]) > 0)


# FRF peak of the shipped hitch_excitation settings (40 s sweep 0.5-8 Hz, 2 mm, h = 2 ms),
# interpolated between Welch bins; stored from this code (deterministic: round-off only).
# Issue 13: the internal step follows the hitch speed |V| = hypot(v, w) (before: v), so
# the sweep's lateral hitch velocity re-chooses dt; the peaks moved by 1e-6 to 9e-6 (Hz)
# and 1.4e-5 to 2.9e-4 (rad/m) relative (former: 1.7712925, 1.7486028 Hz; 24.546335,
# 29.879457 rad/m).  Issue 12: the default n = 150 and the kinetic sliding rule moved
# them by -0.04 %, -0.02 % (Hz) and -0.53 %, -0.78 % (rad/m) (former: 1.7712907,
# 1.7486186 Hz; 24.546679, 29.888071 rad/m)
# Issue 25's mesh-and-step rule (n = 97, 1500 steps per natural period) moved them by
# -0.05 %, -0.06 % (Hz) and +0.08 %, -0.14 % (rad/m) (former: 1.7705188, 1.7483249 Hz;
# 24.416535, 29.654339 rad/m)
FRF_PEAK_HZ = {"outside": 1.7695904, "inside": 1.7472038}
FRF_PEAK_RAD_PER_M = {"outside": 24.436531, "inside": 29.611846}


def test_hitch_excitation(fmu, tmp_path):
    from towedwheel.linear.roots import rightmost
    from towedwheel.params import TowedWheelParams, to_dimensionless
    s = run_scenario("hitch_excitation", tmp_path, fmu=fmu)      # the shipped settings
    assert not_blank(tmp_path / "hitch_excitation.png")
    assert (tmp_path / "frf_inside.csv").exists() and (tmp_path / "frf_outside.csv").exists()
    for where in ("inside", "outside"):
        r = s["runs"][f"sine_sweep_{where}"]
        # stored reference, 1e-6 relative (round-off of a deterministic run and estimate)
        assert r["frf_peak_hz"] == pytest.approx(FRF_PEAK_HZ[where], rel=1e-6)
        assert r["frf_peak_rad_per_m"] == pytest.approx(FRF_PEAK_RAD_PER_M[where], rel=1e-6)
    # outside the island the wheel is linearly stable: the resonance lies below the
    # linear mode's frequency (2.105 Hz at 0.5 m/s from (14)) because the 2 mm sweep
    # drives psi to ~0.05 rad, where the tyre slides and softens (16 % lower)
    p = TowedWheelParams(v=0.5)
    lam = rightmost(to_dimensionless(p)).rightmost
    f_lin = lam.imag * p.v / (2 * p.a) / (2 * np.pi)
    assert 0.8 * f_lin < s["runs"]["sine_sweep_outside"]["frf_peak_hz"] < f_lin
    lc = s["runs"]["lane_change_outside"]
    assert lc["max_abs_psi_rad"] > 0 and lc["max_abs_hitch_force_y_n"] > 0
    _check_hitch_files(tmp_path, s)


def _check_hitch_files(out: Path, s: dict) -> None:
    """The hitch_excitation files against what they name: each run's y_hitch is the
    closed-form manoeuvre at its times, its summary the CSV's own maxima and mean, and the
    FRF files are H1 = S_uy / S_uu (Welch, Hann, 50 % overlap) of the run's y_hitch and
    psi, F_hitch_y, recomputed here with scipy from the CSV (1e-9: the CSV's 17 digits)."""
    from scipy.signal import csd, welch
    from towedwheel.scenarios.hitch import HitchSettings, lane_change, sine_sweep
    st = HitchSettings()
    for man in ("lane_change", "sine_sweep"):
        for where in ("inside", "outside"):
            r = np.genfromtxt(out / f"{man}_{where}.csv", delimiter=",", names=True)
            t = r["time"]
            y = (lane_change(t, st.lane_offset, st.lane_duration)[0] if man == "lane_change"
                 else sine_sweep(t, st.sweep_amplitude, st.f_start, st.f_end, st.t_end)[0])
            assert np.max(np.abs(r["y_hitch"] - y)) <= 1e-12, (man, where)
            e = s["runs"][f"{man}_{where}"]
            assert e["max_abs_psi_rad"] == pytest.approx(np.max(np.abs(r["psi"])), rel=1e-12)
            assert e["max_abs_hitch_force_y_n"] == pytest.approx(
                np.max(np.abs(r["F_hitch_y"])), rel=1e-12)
            assert e["mean_slip_power_w"] == pytest.approx(np.mean(r["P_slip"]), rel=1e-9)
            if man != "sine_sweep":
                continue
            fs = 1.0 / (t[1] - t[0])
            nper = max(256, len(t) // 8)
            f, Suu = welch(r["y_hitch"], fs=fs, nperseg=nper)
            frf = np.genfromtxt(out / f"frf_{where}.csv", delimiter=",", names=True)
            sel = (f > 0) & (f <= st.f_end)
            assert np.allclose(frf["f_hz"], f[sel], rtol=1e-12, atol=0)
            for col, sig in (("psi", "psi"), ("Fy", "F_hitch_y")):
                H = csd(r["y_hitch"], r[sig], fs=fs, nperseg=nper)[1][sel] / Suu[sel]
                unit = "per_m" if col == "psi" else "N_per_m"
                assert np.allclose(frf[f"abs_{col}_{unit}"], np.abs(H), rtol=1e-9, atol=0), col
                dphi = np.angle(np.exp(1j * np.radians(frf[f"phase_{col}_deg"])) / H)
                assert np.max(np.abs(dphi)) <= 1e-9, col


@pytest.mark.parametrize("man", ["lane_change", "sine_sweep"])
def test_hitch_manoeuvres_are_consistent(man):
    """The hitch inputs of hitch_excitation: the velocity w is dy/dt and the acceleration
    wd is dw/dt (central differences on a 1e-4 s grid; band 1e-3 of each signal's peak:
    the lane change's jerk jumps at its ends, where the difference is off by about h
    times the jerk, 2e-4 of the peak acceleration; elsewhere below 1e-6), and the manoeuvres' ends: the lane
    change holds 0 before t0 and the offset after t0 + T; the sweep's instantaneous
    frequency runs linearly from f_start at 0 to f_end at T (the zero crossings' spacing)."""
    from towedwheel.scenarios.hitch import lane_change, sine_sweep
    t = np.arange(0.0, 4.0 + 1e-9, 1e-4)
    if man == "lane_change":
        y, w, wd = lane_change(t, 0.05, 1.3, t0=1.0)
        assert np.all(y[t <= 1.0] == 0.0) and np.allclose(y[t >= 2.3], 0.05, rtol=1e-12)
    else:
        y, w, wd = sine_sweep(t, 0.002, 0.5, 8.0, 4.0)
        # the phase is quadratic in t, so between two zero crossings (a phase step of pi)
        # 1 / (2 dz) is exactly the instantaneous frequency f0 + (f1 - f0) t / T at their
        # midpoint; crossings interpolated linearly on the grid (error ~1e-6 relative)
        i = np.flatnonzero((y[:-1] > 0) != (y[1:] > 0))[1:]
        z = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
        f_mid = 0.5 + 7.5 / 4.0 * 0.5 * (z[1:] + z[:-1])
        assert np.allclose(1.0 / (2.0 * np.diff(z)), f_mid, rtol=1e-4, atol=0)
        assert z[0] < 0.6 and z[-1] > 3.9          # the line checked over the sweep
    for f, df in ((y, w), (w, wd)):
        fd = np.gradient(f, t)
        inner = slice(2, -2)
        assert np.max(np.abs(fd[inner] - df[inner])) <= 1e-3 * np.max(np.abs(df)), man


def test_fmu_vs_native(fmu, tmp_path):
    """The FMU through fmpy against the native solver: the same core on the same time
    grid, so every one of the FMU's outputs agrees with the native run's (psi, the
    forces, the powers, the works, the profile, psi_rel, E_dissipated and
    energy_residual at every communication point; the error estimate, n_mesh and dt_step
    at the end), to 1e-9 of its scale (the scenario's own tolerance): bitwise in practice
    (0.0 measured).  W_slip reaches 12 J in these 3 s, and another column, P_slip up to
    54 W, is tens of units off, so a column taken for another fails."""
    import fmpy
    from towedwheel.importer import unzipped
    s = run_scenario("fmu_vs_native", tmp_path, settings=dict(t_end=3.0), fmu=fmu)
    assert s["agree"] and s["max_abs_diff_psi_rad"] < 1e-9 and s["disagree"] == []
    assert s["max_abs_diff_W_slip_j"] < 1e-9 and s["max_relative_diff"] < 1e-9
    md = fmpy.read_model_description(unzipped(fmu))
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    rows = (tmp_path / "fmu_vs_native_outputs.csv").read_text().splitlines()[1:]
    assert {r.split(",")[0] for r in rows} == outputs       # every output, none twice
    assert s["outputs_compared"] == len(rows) == len(outputs) == 42
    scale = {r.split(",")[0]: float(r.split(",")[2]) for r in rows}
    # the scales are the native run's: psi's first swing, the estimate's last value
    assert 0.29 < scale["psi"] < 0.31 and scale["n_mesh"] == 97.0
    assert 0.0 < scale["error_max"] < 0.02 and scale["W_slip"] > 1.0
    assert not_blank(tmp_path / "fmu_vs_native.png")


@pytest.mark.parametrize("name,factor", [("F_y", 1.0 + 1e-7), ("error_P_slip", 1.0 + 1e-7),
                                         ("energy_residual", 1.0 + 1e-6)])
def test_fmu_vs_native_names_an_output_off_by_a_wrong_coefficient(fmu, tmp_path,
                                                                   monkeypatch, name, factor):
    """The scenario's judgement end to end: one FMU output scaled by a factor 1e-7 (or
    1e-6) off, as a wrong coefficient in the FMU would make it, and the scenario no
    longer agrees and names that output, and only that one."""
    from towedwheel.scenarios import fmu_vs_native
    real = fmu_vs_native.run_fmu

    def off(*a, **k):
        r = real(*a, **k)
        r[name] = r[name] * factor
        return r
    monkeypatch.setattr(fmu_vs_native, "run_fmu", off)
    s = run_scenario("fmu_vs_native", tmp_path, settings=dict(t_end=1.0), fmu=fmu)
    assert not s["agree"] and s["disagree"] == [name] and s["worst_output"] == name


def test_fmu_vs_native_compare_judges_each_output_on_its_own_scale():
    """compare(): relative to each output's largest |native| value (1e-9 of 0.3 rad for
    psi, of 5000 N for a force); a zero column must stay zero; a NaN never agrees; a
    final value is compared with the FMU's last row."""
    from towedwheel.scenarios.fmu_vs_native import compare
    t = np.linspace(0.0, 1.0, 11)
    native = {"psi": 0.3 * np.sin(0.5 * np.pi * t), "F_y": 5000.0 * np.cos(t), "P_string": 0.0 * t,
              "n_mesh": np.float64(97.0)}
    fmu = {k: np.array(v, dtype=float) * np.ones_like(t) for k, v in native.items()}
    fmu["n_mesh"] = np.r_[np.zeros(10), 97.0]     # only the last row counts
    c = compare(fmu, native, 1e-9)
    assert c["agree"] and c["outputs_compared"] == 4 and c["max_relative_diff"] == 0.0
    fmu["F_y"] = fmu["F_y"] + 4e-6             # 4e-6 N: 8e-10 of 5000 N, within 1e-9
    fmu["psi"] = fmu["psi"] + 4e-10            # 4e-10 rad: 1.5e-9 of 0.3 rad, beyond
    c = compare(fmu, native, 1e-9)
    assert c["disagree"] == ["psi"] and c["worst_output"] == "psi"
    assert c["outputs"]["psi"]["relative_diff"] == pytest.approx(4e-10 / 0.3, rel=1e-3)
    assert c["outputs"]["F_y"]["agree"]
    fmu["psi"] = native["psi"].copy()
    fmu["P_string"] = fmu["P_string"] + 1e-300     # a zero column: any difference fails
    fmu["n_mesh"] = np.r_[np.zeros(10), 49.0]
    assert compare(fmu, native, 1e-9)["disagree"] == ["P_string", "n_mesh"]
    fmu["P_string"] = 0.0 * t
    fmu["n_mesh"] = np.r_[np.zeros(10), np.nan]
    assert compare(fmu, native, 1e-9)["disagree"] == ["n_mesh"]



def test_window_summary_reads_the_final_window_and_the_last_residual():
    """window_summary on made-up series (10 s at 10 ms): a transient of q_absmax = 0.09 m
    before the window and 0.02 m in it, an energy residual that grows from 0 to 1e-3; a
    2 Hz psi of 0.01 rad.  q_max is the window's (0.02 m), the energy residual the last
    sample's, the mean powers the window's, the amplitude half psi's peak-to-peak there
    (exact up to the sine's sampling: 1e-12)."""
    from towedwheel.scenarios.analysis import window_summary
    t = np.round(np.arange(0.0, 10.0 + 5e-3, 1e-2), 12)
    late = t >= 6.0 - 1e-12
    r = {"psi": 0.01 * np.sin(2 * np.pi * 2.0 * t + 0.3),
         "q_absmax": np.where(late, 0.02, 0.09), "P_slip": np.where(late, 0.5, 3.0),
         "P_tow": np.where(late, 0.7, 4.0), "energy_residual": 1e-4 * t,
         "accuracy_warnings": []}
    s = window_summary(t, r, 4.0)
    assert s["q_max_m"] == 0.02
    assert s["energy_residual"] == pytest.approx(1e-3, rel=1e-12)
    assert s["mean_slip_power_w"] == 0.5 and s["mean_tow_power_w"] == 0.7
    sel = r["psi"][late]
    assert s["amplitude_rad"] == pytest.approx(0.5 * (sel.max() - sel.min()), rel=1e-12)
    assert s["frequency_hz"] == pytest.approx(2.0, rel=0.05) and not s["accuracy_warning"]
    r["accuracy_warnings"] = ["energy_tolerance exceeded"]
    assert window_summary(t, r, 4.0)["accuracy_warning"] is True


def test_final_window_may_be_the_whole_run():
    """check_window: window in (0, t_end], the whole run included (its message says so);
    a window beyond t_end refused by name."""
    from towedwheel.scenarios.micro_shimmy import MicroShimmySettings
    from towedwheel.scenarios.rig_sweep import RigSweepSettings
    assert MicroShimmySettings(t_end=5.0, t_star=5.0, window=5.0).window == 5.0
    assert RigSweepSettings(t_end=5.0, window=5.0).window == 5.0
    for cls, kw in ((MicroShimmySettings, {"t_star": 5.0}), (RigSweepSettings, {})):
        with pytest.raises(ParameterError, match=r"'window' = 5\.5 .*\(0, 5\]"):
            cls(t_end=5.0, window=5.5, **kw)

@pytest.mark.parametrize("kind,t_name", [("micro_shimmy", "t_end"),
                                          ("rig_speed_sweep", "t_end"),
                                          ("rig_bifurcation", "t_per_speed"),
                                          ("hitch_excitation", "t_end"),
                                          ("fmu_vs_native", "t_end"),
                                          ("vehicle_lane_change", "t_end"),
                                          ("vehicle_turn", "t_end")])
def test_a_run_of_too_many_communication_points_is_refused(kind, t_name):
    """check_points (twentieth session; t_end = 1e5 s at h = 1e-5 s, each in its range,
    started a micro_shimmy run of 1e10 points): every scenario kind whose runs step an FMU
    refuses t / h above MAX_COMM_POINTS, naming both settings and the h that fits, and
    accepts that h (the range's ends chosen so that the product alone decides)."""
    import re

    from towedwheel.scenarios import SCENARIO_KINDS
    from towedwheel.scenarios.spec import MAX_COMM_POINTS
    cls = SCENARIO_KINDS[kind]
    h_lo = {f.name: f for f in dataclasses.fields(cls)}["h"].metadata["range"].lo
    extra = {"t_star": 1.0, "window": 1.0} if kind == "micro_shimmy" else (
        {"window": 1.0} if kind in ("rig_speed_sweep", "rig_bifurcation") else {})
    if kind == "vehicle_lane_change":     # the longer run, at v_outside, counts
        extra = {"v_inside": 0.3, "v_outside": 0.3}
    t = MAX_COMM_POINTS * h_lo * 1.5
    with pytest.raises(ParameterError, match=rf"'{t_name}' = .* and 'h' = .* out of range "
                       r"together.*raise h to at least") as e:
        cls(**{t_name: t, "h": h_lo}, **extra)
    h_fit = float(re.search(r"at least (\S+) s", str(e.value)).group(1))
    assert h_fit == pytest.approx(1.5 * h_lo, rel=1e-2)     # %.3g in the message
    cls(**{t_name: t, "h": h_fit * 1.001}, **extra)
    cls(**{t_name: MAX_COMM_POINTS * h_lo, "h": h_lo}, **extra)   # the limit itself
    if kind == "vehicle_lane_change":
        # the run at v_outside lasts t_end v_inside / v_outside: at twice the speed
        # inside, half the points of t_end alone are the limit
        fast = {"v_inside": 0.6, "v_outside": 0.3}
        cls(t_end=0.5 * MAX_COMM_POINTS * h_lo, h=h_lo, **fast)
        with pytest.raises(ParameterError, match="a run of .* communication points"):
            cls(t_end=0.75 * MAX_COMM_POINTS * h_lo, h=h_lo, **fast)


@pytest.mark.parametrize("text,needle", [
    ('[scenario]\nkind = "micro_shimmy"\n[settings]\nt_endd = { value = 1, unit = "s" }\n',
     "unknown parameter 't_endd'"),
    ('[scenario]\nkind = "micro_shimmy"\n[settings]\nt_end = { value = 1, unit = "ms" }\n',
     "'t_end'"),
    ('[scenario]\nkind = "micro_shimmy"\n[settings]\nh = { value = 5.0, unit = "s" }\n',
     "'h' = 5 is out of range"),
    ('[scenario]\nkind = "micro_shim"\n', "kind"),
    ('[scenario]\nkind = "rig_speed_sweep"\n[settings]\nn_speeds = { value = 2.5, unit = "1" }\n',
     "'n_speeds'"),
    ('[scenario]\nkind = "micro_shimmy"\nparams = "nope.toml"\n', "does not exist"),
    ('[scenario]\nkind = "micro_shimmy"\n[overrides]\nk = { value = -1, unit = "N/m^2" }\n', "'k'"),
    ('[scenarios]\nkind = "micro_shimmy"\n', "unknown table"),
])
def test_scenario_file_validation(tmp_path, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as e:
        load_scenario(f)
    assert needle in str(e.value)


def test_shipped_scenario_files_are_valid():
    for f in scenario_dir().glob("*.toml"):
        load_scenario(f)


def test_cli_bad_scenario_exit_2():
    r = subprocess.run([sys.executable, "-m", "towedwheel", "scenario", "run", "micro_shimy"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "did you mean 'micro_shimmy_M'" in r.stderr
    r = subprocess.run([sys.executable, "-m", "towedwheel", "scenario", "run", "micro_shimmy_M",
                        "--setting", "h=-1"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "'h'" in r.stderr


def test_fmu_vs_native_compare_a_zero_column_missed_is_infinitely_off():
    """compare(): an output that is zero throughout the native run has no scale; any
    |FMU - native| > 0 there is infinitely many times it, so its relative difference is
    inf and it is the worst output, ahead of a finite miss (psi off by 1e-3 of 0.3 rad:
    relative 3.3e-3)."""
    t = np.linspace(0.0, 1.0, 11)
    native = {"psi": 0.3 * np.sin(0.5 * np.pi * t), "P_string": 0.0 * t}
    fmu = {"psi": native["psi"] + 1e-3, "P_string": 0.0 * t + 1e-12}
    c = compare(fmu, native, 1e-9)
    assert c["outputs"]["P_string"]["relative_diff"] == math.inf
    assert c["worst_output"] == "P_string" and c["max_relative_diff"] == math.inf
    assert c["disagree"] == ["psi", "P_string"]


def test_run_fmu_starts_at_the_given_psi0(built):
    """run_fmu(psi0=..., psidot0=...): the FMU's first row is the initial state, psi(0) =
    psi0 and psidot(0) = psidot0 (start values returned as given: rel 1e-15)."""
    r = run_fmu(built.dir("TowedWheelNative"), TowedWheelParams(), t_end=0.02, h=0.01,
                psi0=0.05, psidot0=-0.1)
    assert r["psi"][0] == pytest.approx(0.05, rel=1e-15)
    assert r["psidot"][0] == pytest.approx(-0.1, rel=1e-15)


def test_scenario_file_takes_a_toml_file_of_the_current_folder(tmp_path, monkeypatch):
    """scenario_file: a name ending in .toml is a file, also without a folder part
    ('mine.toml' in the current folder; 'towedwheel scenario run mine.toml'), and one
    that is missing is named as a missing file; a bundled scenario's name has neither a
    suffix nor a folder part."""
    from towedwheel.scenarios import scenario_file
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.toml").write_text("")
    assert scenario_file("mine.toml") == Path("mine.toml")
    with pytest.raises(ParameterError, match="scenario file 'gone.toml' does not exist"):
        scenario_file("gone.toml")
    assert scenario_file("envelope") == scenario_dir() / "envelope.toml"


def test_hitch_excitation_figure_fits(fmu, tmp_path, monkeypatch):
    """probe21b: hitch_excitation.png's one-line title was as wide as the figure: at
    100 dpi it ran past both edges; the top row's time axes had no label. Two lines now,
    with the wheel's l, a, sigma, and every axis labelled."""
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    run_scenario("hitch_excitation", tmp_path, fmu=fmu, settings={"t_end": 4.0,
                                                                  "f_end": 2.0})
    (saved,) = figs
    assert saved.inside, saved.outside
    assert "l = 0.1975 m" in saved.fig._suptitle.get_text()
    for ax in saved.fig.axes:                 # every axis labelled (the top row's t too)
        assert ax.get_xlabel() and ax.get_ylabel(), ax.get_title()


_SUFFIXES = ("_m", "_s", "_hz", "_rad", "_w", "_j", "_per_s", "_m_s", "_n", "_deg")


@pytest.mark.parametrize("name, settings", [
    ("fmu_vs_native", {"t_end": 1.0}),
    ("hitch_excitation", {"t_end": 4.0, "f_end": 2.0}),
    ("micro_shimmy_M", {"t_end": 3.0, "t_star": 2.0, "window": 2.0}),
])
def test_scenario_csv_columns_have_their_units_in_docs_outputs(fmu, tmp_path, name,
                                                               settings):
    """probe21b: the scenarios' time series (psi, F_hitch_y, y_hitch, difference, ...)
    had no unit in their header nor in docs/outputs.md. Every column of every CSV file
    is now either named with a unit suffix or named in docs/outputs.md's CSV section."""
    run_scenario(name, tmp_path, fmu=fmu, settings=settings)
    doc = (ROOT / "docs" / "outputs.md").read_text()
    sec = doc[doc.index("## The CSV files"):doc.index("## FMU outputs")]
    files = sorted(tmp_path.glob("*.csv"))
    assert files
    for f in files:
        for col in f.read_text().splitlines()[0].split(","):
            assert col.endswith(_SUFFIXES) or f"`{col}`" in sec, (f.name, col)
    # probe22a: micro_shimmy_M wrote deformation_t_star_full.csv, which docs/cli.md's
    # table did not name; every file a scenario writes is named in its row now
    row = _scenario_row(name)
    names = re.findall(r"`([^`]+\.(?:csv|png|json|md))`", row.split(" | ")[-1])
    for f in tmp_path.iterdir():
        if f.is_file() and f.name != "summary.json":
            assert any(fnmatch.fnmatch(f.name, pat) for pat in names), (name, f.name)


def _scenario_row(name):
    doc = (ROOT / "docs" / "cli.md").read_text()
    rows = [r for r in doc.splitlines() if r.startswith(f"| `{name}` |")]
    assert len(rows) == 1, f"docs/cli.md: the scenario table's row of {name}"
    return rows[0]


def test_every_scenario_has_its_row_in_docs_cli():
    """probe22a: the scenario `envelope` had no row in docs/cli.md's scenario table."""
    for name in list_scenarios():
        _scenario_row(name)


@pytest.mark.parametrize("flag", [["--workers", "2"], ["--scheduler", "127.0.0.1:8786"],
                                  ["--serial"]])
def test_scenario_run_refuses_sweep_options_naming_the_sweep_scenarios(fmu, tmp_path,
                                                                       capsys, flag):
    """mut21d: docs/cli.md ("Scenarios"): --workers, --scheduler and --serial apply to
    the scenarios with a Dask sweep (rig_speed_sweep, rig_bifurcation, stability_charts,
    micro_shimmy_region); given to another each is refused in one line naming those,
    exit 2. --scheduler too (the bad-argument table has --workers and --serial), and the
    names are those four, not the scenarios that run an FMU."""
    from towedwheel.cli import main
    out = tmp_path / "o"
    rc = main(["scenario", "run", "micro_shimmy_M", *flag, "--fmu", str(fmu), "--setting",
               "t_end=3", "--setting", "t_star=2", "--setting", "window=2", "--no-progress",
               "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    head = (f"towedwheel: error: {flag[0]}: scenario 'micro_shimmy_M' runs no Dask sweep "
            f"({flag[0]} applies to ")
    assert err[0].startswith(head) and err[0].endswith(")"), err[0]
    named = set(err[0][len(head):-1].split(", "))
    assert named == {"rig_speed_sweep", "rig_bifurcation", "stability_charts",
                     "micro_shimmy_region"}
    assert not out.exists()


def test_fig8bcde_slip_panel_draws_the_slip_columns(tmp_path, monkeypatch):
    """mut21d: panel (d-e) of fig8bcde.png is the mean micro-slip power of the large
    disturbance, the down-sweep and the up-sweep: bifurcation.csv's columns slip_large_w,
    slip_down_w and slip_up_w (6, 8, 7 of v_m_s, amp_small_rad, amp_large_rad, amp_up_rad,
    amp_down_rad, slip_small_w, slip_large_w, slip_up_w, slip_down_w), not the runs'
    amplitudes. Each column a different constant here, so each line is told by its values
    exactly."""
    from _figures import saved_figures
    from towedwheel.scenarios.rig_sweep import _figures
    figs = saved_figures(monkeypatch)
    v = np.linspace(0.1, 1.0, 4)
    A = np.column_stack([v] + [np.full(4, float(k)) for k in range(1, 10)])
    _figures(tmp_path, {"v": v, "re_per_s": -v}, A,
             {"linear_island_m_s": [0.44, 0.76], "l_m": 0.3, "t_end_s": 30.0}, _RIG)
    ax_de = figs[-1].fig.axes[2]
    drawn = {ln.get_label(): list(ln.get_ydata()) for ln in ax_de.get_lines()
             if not ln.get_label().startswith("_")}
    assert drawn == {"large disturbance": [6.0] * 4, "down-sweep": [8.0] * 4,
                     "up-sweep": [7.0] * 4}


def test_a_sweep_reports_the_accuracy_monitor_of_each_speed(built):
    """probe22c: the state-carrying sweeps (rig_speed_sweep's, rig_bifurcation's
    sweeps.json) kept no FMU output energy_residual (null at every speed, though the FMU
    has it) and no warning (accuracy_warning false at every speed), and run_fmu counted
    only the energy residual's warning: at the rig of Table 2 (l = 0.3 m) at 0.1 m/s the
    FMU warns at 2.65 s that the error estimate of the slip power (0.55) is above
    accuracy, and the window block said accuracy_warning false.  Now each speed's block
    has the FMU's energy_residual (finite) and its accuracy warnings: the first speed's,
    not the second's (the FMU warns once per instance)."""
    from towedwheel.importer import unzipped
    from towedwheel.params import load_params
    from towedwheel.scenarios.rig_sweep import sequential_sweep
    p = load_params(ROOT / "scenarios/params/table2_rig.toml").replace(l=0.3)
    params = {k: getattr(p, k) for k in p.__dataclass_fields__ if k != "v"}
    d = unzipped(built.fmu(), warm=False)
    res = sequential_sweep(d, params, [0.1, 0.2], psidot0=-1e-4, t_end=3.0, h=0.01,
                           window=1.0, kick_w=1e-3)
    assert [r["accuracy_warning"] for r in res] == [True, False]
    assert all(isinstance(r["energy_residual"], float)
               and math.isfinite(r["energy_residual"]) for r in res)


def test_every_accuracy_warning_of_the_core_is_one():
    """probe22c: the scenarios' accuracy_warning is any of the accuracy monitor's
    warnings (twcore.c's texts: error estimate above accuracy, energy residual above
    energy_tolerance, the companion diverged, the relaxation at its cap, a speed below
    v_min's mesh), not only the energy residual's; the friction-limit warning (the
    model's range) and a message of another status are not."""
    from towedwheel.scenarios.fmu_runner import accuracy_warnings
    core = ["error estimate 0.545 of the mean slip power at t = 2.66 s is above accuracy "
            "= 0.02 (...): the results are less accurate than asked for (warned once)",
            "energy residual 1e-3 J at t = 5 s is 0.01 of the dissipated energy 0.1 J, "
            "above energy_tolerance = 0.005: the results are less accurate than asked "
            "for; lower dt or cfl, or raise n (warned once)",
            "error estimate: the companion run (n = 300, dt = 1e-5 s) diverged at t = 1 s "
            "while this run (n = 150) did not: the results are not converged",
            "the sliding relaxation stopped at its cap of 151 sweeps before the friction "
            "equilibrium in 3 step(s) by t = 2 s",
            "the hitch speed 0.05 m/s at t = 1 s is below the speed range the mesh was "
            "chosen for (...): the results may be less accurate than asked for"]
    other = [(1, "the lateral force |F_y| reached 3 N by t = 1 s, above the friction "
                 "limit mu_s F_z = 2 N that the contact patch can hold"),
             (3, core[0])]
    assert accuracy_warnings([(1, m) for m in core] + other) == core
