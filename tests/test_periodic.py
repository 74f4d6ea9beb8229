"""Periodic orbits by shooting, continuation through the fold, and the true sweeps
(issue 12): against long simulations (the orbit is the attractor's period; an unstable
orbit separates decay from growth), the linear island of (14), and the FMU sweeps.

Short versions: one orbit at n = 100, the fold bracket on a coarse mesh (n = 100, below
the default 150), a three-point CLI continuation; the full branch is ``scenario run
rig_bifurcation``.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import periodic_options
from towedwheel.nonlinear.periodic import (ShootingError, continue_branch, find_orbit,
                                           orbit_guess_from_simulation)
from towedwheel.params import load_params

ROOT = Path(__file__).resolve().parents[1]
RIG = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml")


def _maxima(solver, t_run):
    """Times and values of the maxima of psi over t_run s of stepping."""
    ts, vals = [], []
    prev_om, prev_psi = solver.y[1], solver.y[0]
    t_end = solver.t + t_run
    while solver.t < t_end:
        solver.step()
        om = solver.y[1]
        if prev_om > 0.0 >= om:
            th = prev_om / (prev_om - om)
            ts.append(solver.t - solver.dt + th * solver.dt)
            vals.append(max(prev_psi, solver.y[0]))
        prev_om, prev_psi = om, solver.y[0]
    return np.array(ts), np.array(vals)


@pytest.fixture(scope="module")
def orbit_06():
    """The orbit at v = 0.6 m/s (inside the island: one attracting orbit), n = 100, found
    once for the two tests that check it against simulations (neither changes it)."""
    return find_orbit(RIG.replace(v=0.6), periodic_options(100), psidot0=0.05,
                      t_settle=30.0)


def test_orbit_at_the_rig_is_the_period_of_a_long_simulation(orbit_06):
    """v = 0.6 m/s (inside the island: one attracting orbit), n = 100."""
    p = RIG.replace(v=0.6)
    o = orbit_06
    # a long simulation: 150 s, then the last 20 s
    s = make_solver(p, periodic_options(100), psidot0=0.05)
    s.run(int(round(130.0 / s.dt)))
    W0 = s.acc[2]
    t0 = s.t
    ts, vals = _maxima(s, 20.0)
    sim_T = float(np.mean(np.diff(ts)))
    sim_P = (s.acc[2] - W0) / (s.t - t0)
    # 1e-3: the simulation's step is Courant 1 exactly, the orbit's T/m at most 1 +
    # 1/m (m = 204); measured 2e-5
    assert o.period_s == pytest.approx(sim_T, rel=1e-3)
    # 2e-3: the orbit's psi at the section is the exact maximum, the simulation's a
    # sampled one with a linear crossing time; measured 7e-4
    assert o.amplitude_rad == pytest.approx(float(np.mean(vals)), rel=2e-3)
    # 1 %: the 20-s mean of the settling simulation moves by 0.3 % between 60 and 150 s
    # (docs/bifurcation.md); measured 0.1 %
    assert o.mean_slip_power_w == pytest.approx(sim_P, rel=1e-2)
    assert o.stable and np.max(np.abs(o.multipliers)) < 1.0
    # the shift along the orbit: 1 for the exact flow, 1 + O(discretisation) for the
    # scheme's map; measured 1.015 (3 % band)
    assert abs(o.trivial_multiplier - 1.0) < 0.03
    # Newton converged or stalled at the map's non-smooth floor (periodic.FLOOR; measured
    # 1e-12 .. 6e-6 at this speed, by the guess): far below the discretisation error
    assert o.residual < 1e-4


def test_largest_floquet_multiplier_is_the_simulated_rate_of_approach(orbit_06):
    """The orbit at 0.6 m/s perturbed (psi at the section + 5 %): the deviation of the
    psi maxima from the orbit's falls per period by the largest multiplier."""
    p = RIG.replace(v=0.6)
    o = orbit_06
    mu = float(np.max(np.abs(o.multipliers)))
    # the map's own step T/m, so that the simulation iterates the same map
    s = make_solver(p, periodic_options(100, dt=o.period_s / o.m), psi0=1.05 * o.psi0,
                    q0=1.05 * o.q0)
    ts, vals = _maxima(s, 12.0)
    dev = np.abs(vals - o.amplitude_rad)
    k = np.arange(len(dev))
    sel = (k >= 5) & (dev > 1e-3 * dev[0])     # after the fast modes (0.54^5 = 0.05)
    rate = math.exp(np.polyfit(k[sel], np.log(dev[sel]), 1)[0])
    # 1 %: the fit over ~35 periods of a sampled maximum; the multiplier is 0.94
    assert rate == pytest.approx(mu, abs=0.01)


@pytest.fixture(scope="module")
def coarse_branch():
    """n = 100: the stable orbit at 0.40 m/s (large disturbance), continued down through
    the fold and back along the unstable branch for a few points.  (At n = 50 the kinetic
    rule's return map is too rough near the fold: the shift multiplier is 1 +- 0.03 there,
    as far from 1 as the critical one, and the stability verdict flips point by point.)"""
    opts = periodic_options(100)
    start = find_orbit(RIG.replace(v=0.40), opts, psidot0=-0.5, t_settle=40.0)
    pts = continue_branch(start, direction=-1.0, ds=0.04, ds_max=0.2, p_min=0.3,
                          p_max=0.8, max_points=40, stop_amplitude=5e-3, options=opts)
    return start, pts


def test_fold_bracketed_on_a_coarse_mesh(coarse_branch):
    from towedwheel.nonlinear.fold import fold_from_branch
    start, pts = coarse_branch
    assert start.stable
    v = np.array([c.p for c in pts])
    A = np.array([c.orbit.amplitude_rad for c in pts])
    fold = fold_from_branch(v, A, "min")
    # the fold lies below the linear island (0.437 m/s) and above 0.33 m/s (n = 100:
    # 0.3710 m/s by bisection, docs/bifurcation.md); it is passed: the branch turns back
    # up in v
    assert fold is not None and 0.33 < fold < 0.42
    assert v[-1] > fold + 0.005
    # stable before the fold, unstable after it (largest multiplier above 1); right at
    # the fold the critical multiplier is 1 +- the noise of the non-smooth map, so the
    # verdict is asserted 0.003 m/s away from it (measured: it flips there)
    i_f = int(np.argmin(v))
    assert all(c.orbit.stable for c in pts[:i_f] if c.p > fold + 0.003)
    late = [c.orbit for c in pts[i_f + 1:] if c.p > fold + 0.003]
    assert len(late) >= 3 and not any(o.stable for o in late)
    assert all(np.max(np.abs(o.multipliers)) > 1.0 for o in late)


def test_unstable_orbit_separates_decay_from_the_stable_orbit(coarse_branch):
    """An unstable orbit of the branch, scaled by 1.1 and by 0.9 as initial states: the
    first grows to the stable orbit, the second decays to rolling (simulation)."""
    start, pts = coarse_branch
    v = np.array([c.p for c in pts])
    i_f = int(np.argmin(v))
    o = pts[-1].orbit
    assert not o.stable and pts[-1].p > v[i_f]
    p = o.params
    amps = []
    for f in (1.1, 0.9):
        s = make_solver(p, periodic_options(100), psi0=f * o.psi0, q0=f * o.q0)
        s.run(int(round(60.0 / s.dt)))
        _, vals = _maxima(s, 3.0)
        amps.append(float(np.max(np.abs(vals))) if len(vals) else 0.0)
    # above: on the stable orbit (its amplitude at this speed is above the fold's);
    # below: decayed under half the unstable orbit's amplitude in 60 s
    assert amps[0] > o.amplitude_rad * 1.05
    assert amps[1] < 0.5 * o.amplitude_rad


def test_decayed_simulation_is_no_orbit():
    with pytest.raises(ShootingError, match="decayed"):
        orbit_guess_from_simulation(RIG.replace(v=0.2), periodic_options(40), psidot0=-1e-3,
                                    t_settle=20.0)


def test_orbit_guess_is_at_a_maximum_of_psi():
    """The simulated start of Newton's method lies on the section the module documents:
    a maximum of psi (psidot = 0, psiddot < 0).  An oscillation about rolling (psi = 0)
    has its maxima at psi > 0, and one step of the scheme from (psi, 0, q) lowers psi
    and makes psidot negative (a minimum would do the opposite).  v = 0.6 m/s (inside
    the island: the disturbance grows), n = 50, 10 s: a few tenths of a second."""
    p = RIG.replace(v=0.6)
    opts = periodic_options(50)
    psi, q, T = orbit_guess_from_simulation(p, opts, psidot0=0.05, t_settle=10.0)
    assert psi > 0.0 and T > 0.0
    s = make_solver(p, opts, psi0=psi, psidot0=0.0, q0=q)
    s.step()
    # the sign of psiddot at the section: one step moves psidot by ~dt psiddot (measured
    # -6.5e-3 rad/s against |psi| = 5.4e-3 rad); psi then falls at second order
    assert s.y[1] < 0.0 and s.y[0] < psi


def test_rolling_growth_rate_in_physical_units():
    """bifurcation.rolling_stability's growth rate of rolling (1/s) at the rig: against
    the root of eq. (14) in dimensional form found by Newton's method from the natural
    frequency (tests/_char14.py, an independent implementation; time scaled by 2a/v),
    inside and outside the island (0.44-0.75 m/s, Fig. 8b).  1e-9 relative: both
    converge to rounding (measured 1e-15); n_unstable is 2 exactly where it grows."""
    from _char14 import root_near_natural

    from towedwheel.scenarios.bifurcation import rolling_stability
    vs = [0.3, 0.6, 0.9]
    st = rolling_stability(RIG, "v", vs)
    for i, v in enumerate(vs):
        rate, _ = root_near_natural(RIG.replace(v=v))
        assert st["re_per_s"][i] == pytest.approx(rate, rel=1e-9), v
        assert st["n_unstable"][i] == (2 if rate > 0 else 0), v


@pytest.mark.parametrize("stable, rolling_unstable, expected", [
    (True, True, "supercritical"), (False, False, "subcritical"),
    (True, False, "undetermined"), (False, True, "undetermined")])
def test_criticality_of_a_branch_end(stable, rolling_unstable, expected):
    """docs/bifurcation.md ("Criticality"): at a supercritical Hopf point a stable small orbit is born
    where rolling has lost stability; at a subcritical one an unstable orbit exists
    where rolling is still stable; the other two combinations say nothing."""
    from towedwheel.scenarios.bifurcation import criticality
    assert criticality({"stable": stable}, rolling_unstable) == expected


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "towedwheel", *args], capture_output=True,
                          text=True, cwd=ROOT)


def test_cli_continuation_writes_branch_csv_and_figure(tmp_path):
    r = _cli("continuation", "--params", "scenarios/params/table2_rig.toml", "--from",
             "0.6", "--to", "0.4", "--n", "40", "--max-points", "3", "--out",
             str(tmp_path))
    assert r.returncode == 0, r.stderr
    b = json.loads((tmp_path / "branch.json").read_text())
    assert {"hopf_v", "fold_v", "points"} <= set(b)
    assert len(b["points"]) >= 3
    for pt in b["points"]:
        assert {"v", "amplitude_rad", "period_s", "mean_slip_power_w", "stable",
                "multipliers"} <= set(pt)
    # the linear island's lower edge from (14) in the widened range (0.35 - 0.65 m/s):
    # 0.437 m/s (README, to 1e-6 of the range by bisection: band 0.001)
    assert [round(h, 3) for h in b["hopf_v"]["linear_eq14"]] == [0.437]
    rows = (tmp_path / "branch.csv").read_text().splitlines()
    assert rows[0].startswith("v,amplitude_rad") and len(rows) == len(b["points"]) + 1
    # each row is its point in branch.json, column by column, to the last digit
    import csv
    with (tmp_path / "branch.csv").open() as fh:
        for row, pt in zip(csv.DictReader(fh), b["points"], strict=True):
            assert set(row) == {"v", "amplitude_rad", "period_s", "mean_slip_power_w",
                                "stable", "max_multiplier_abs"}
            for k in ("v", "amplitude_rad", "period_s", "mean_slip_power_w",
                      "max_multiplier_abs"):
                assert float(row[k]) == pt[k], k
            assert int(row["stable"]) == int(pt["stable"])
            # the largest multiplier's modulus: the first of the stored ones (sorted by
            # modulus), and below 1 exactly when the orbit is stable
            assert pt["max_multiplier_abs"] == pytest.approx(np.hypot(*pt["multipliers"][0]),
                                                             rel=1e-15)
            assert pt["stable"] == (pt["max_multiplier_abs"] < 1.0)
    assert (tmp_path / "fig8c.png").stat().st_size > 10_000


@pytest.mark.parametrize("args,needle", [
    (["--from", "nan", "--to", "0.5"], "--from"),
    (["--from", "0.6", "--to", "0.5", "--n", "5"], "--n"),
    (["--from", "0.6", "--to", "0.5", "--parameter", "speed"], "speed"),
])
def test_cli_continuation_bad_input_names_it(tmp_path, args, needle):
    r = _cli("continuation", "--params", "scenarios/params/table2_rig.toml", *args,
             "--out", str(tmp_path))
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr


@pytest.mark.fmu
def test_true_sweeps_show_the_hysteresis_of_the_branch(built):
    """TowedWheelNative through fmpy, n = 100, four speeds: the down-sweep (from the
    orbit at the top of the island) stays on the orbit down to the fold, the up-sweep
    (from rolling, a tiny hitch kick per speed) stays rolling up to the island; the
    coexistence range lies between the fold (bisection of simulations, n = 100) and
    the island's lower edge from (14)."""
    sys.path.insert(0, str(ROOT))
    from towedwheel.nonlinear.fold import fold_by_bisection
    from towedwheel.scenarios.bifurcation import compare, true_sweeps
    from towedwheel.sweep import SweepOptions

    fmu = built.fmu("TowedWheelNative")      # the session's build (build_native)
    base = RIG.replace(l=0.3)
    vs = [0.34, 0.40, 0.46, 0.52]
    sw = true_sweeps(base, vs, fmu=fmu, t_per_speed=60.0, window=10.0, kick_w=1e-3,
                     n=100, sweep=SweepOptions(serial=True, progress=False))
    fold = fold_by_bisection(base, n=100, t_hold=300.0)["fold_v"]
    c = compare({"fold_v": fold}, sw, amp_threshold=1e-3)
    lo_island = sw["island"][0]
    assert sw["down_start_m_s"] == 0.52
    assert c["hysteresis"] and c["coexistence_range_m_s"] == [0.40, 0.40]
    # the down-sweep leaves the orbit at the grid speed below the fold
    assert c["down_sweep_lowest_orbit_m_s"] == 0.40 and 0.34 < fold <= 0.40
    # the up-sweep leaves rolling at the first grid speed above the island's lower edge
    assert c["up_sweep_first_orbit_m_s"] in (0.46, 0.52) and 0.40 < lo_island < 0.46
    # at 0.52 m/s both sweeps are on the one attracting orbit: 2 % (the up-sweep has
    # grown from the kick for 60 s and may still settle; measured below)
    amp = {k: {r["v"]: r["amplitude_rad"] for r in sw[k]} for k in ("up", "down")}
    assert amp["up"][0.52] == pytest.approx(amp["down"][0.52], rel=0.02)


def test_rig_bifurcation_scenario_file_and_bad_settings():
    from towedwheel.params import ParameterError
    from towedwheel.scenarios import load_scenario
    spec = load_scenario(ROOT / "scenarios" / "rig_bifurcation.toml")
    assert spec.kind == "rig_bifurcation" and spec.settings.l == 0.3
    with pytest.raises(ParameterError, match="v_to"):
        load_scenario(ROOT / "scenarios" / "rig_bifurcation.toml", {"v_to": 0.7})
    with pytest.raises(ParameterError, match="sweep_v_max"):
        load_scenario(ROOT / "scenarios" / "rig_bifurcation.toml", {"sweep_v_max": 0.2})


def test_tiny_disturbance_with_sliding_tends_to_eq14_as_n_grows():
    """Issue item 6: the edge nodes always slide (p_cr = 0 there), an O(h) change of the
    contact: the rate of a tiny disturbance with sliding approaches the root of (14)
    as the mesh is refined (docs/bifurcation.md section 6)."""
    from towedwheel.linear.roots import rightmost
    from towedwheel.params import to_dimensionless
    from towedwheel.scenarios.bifurcation import tiny_growth_rate
    p = RIG.replace(v=0.35)
    lam = rightmost(to_dimensionless(p)).rightmost.real * p.v / (2 * p.a)
    err = {n: tiny_growth_rate(RIG, 0.35, n, t_end=20.0) / lam - 1 for n in (50, 100, 200)}
    # measured -9.4 %, -4.2 %, -1.6 %: the error at least halves with each doubling
    assert err[50] < err[100] < err[200] < 0
    assert abs(err[100]) < 0.6 * abs(err[50]) and abs(err[200]) < 0.6 * abs(err[100])


def test_hopf_points_with_sliding_approach_eq14_with_n():
    """The lower Hopf point of the model with sliding (tiny-disturbance rate 0): below
    (14)'s 0.4368 m/s, closer at n = 200 than at n = 100 (measured 0.4334, 0.4355)."""
    from towedwheel.scenarios.bifurcation import linear_hopf_points, hopf_with_sliding
    lin = linear_hopf_points(RIG, "v", 0.40, 0.48)
    h = {n: hopf_with_sliding(RIG, "v", 0.40, 0.48, n, n_grid=3) for n in (100, 200)}
    assert len(lin) == 1 and len(h[100]) == 1 and len(h[200]) == 1
    # 2e-4 m/s: Brent's tolerance; the shift at n = 100 is 3.4e-3 m/s
    assert h[100][0] < h[200][0] < lin[0] + 2e-4
    assert lin[0] - h[200][0] < 0.6 * (lin[0] - h[100][0])


def test_compare_of_made_up_sweeps():
    """compare() on made-up sweeps over 0.34-0.58 m/s (amplitude 0.02 rad on the orbit,
    0 rolling; threshold 1e-3 rad): the down-sweep is on the orbit from 0.58 down to
    0.40, the up-sweep rolls up to 0.46 and is on the orbit from 0.52.  By hand: the
    down-sweep's lowest orbit 0.40, the up-sweep's first orbit the lowest speed at which
    it is on the orbit, 0.52 (not its highest, 0.58), hysteresis where the down-sweep is
    on the orbit and the up-sweep rolls: 0.40 and 0.46.  Exact: nothing computed."""
    from towedwheel.scenarios.bifurcation import compare
    orbit = {0.34: (0.0, 0.0), 0.40: (0.02, 0.0), 0.46: (0.02, 0.0), 0.52: (0.02, 0.02),
             0.58: (0.02, 0.02)}
    sw = {"island": (0.47, 0.8),
          "down": [{"v": v, "amplitude_rad": a[0]} for v, a in sorted(orbit.items())[::-1]],
          "up": [{"v": v, "amplitude_rad": a[1]} for v, a in orbit.items()]}
    assert compare({"fold_v": 0.37}, sw, amp_threshold=1e-3) == {
        "down_sweep_lowest_orbit_m_s": 0.40, "up_sweep_first_orbit_m_s": 0.52,
        "hysteresis": True, "coexistence_range_m_s": [0.40, 0.46], "fold_v": 0.37,
        "linear_island_m_s": [0.47, 0.8], "unsettled_m_s": []}
    # the up-sweep at 0.46 still growing (+30 % between its window's halves, below the
    # threshold) and the down-sweep at 0.40 still decaying (-10 %, above it): their
    # verdicts a longer run could turn, listed with a note; a decaying roll (0.34) or a
    # growing orbit (0.52) keeps its verdict, not listed
    change = {("up", 0.46): 0.3, ("down", 0.40): -0.1, ("up", 0.34): -0.5,
              ("up", 0.52): 0.2}
    for tag in ("up", "down"):
        for r in sw[tag]:
            r["amplitude_change"] = change.get((tag, r["v"]), 0.0)
    c = compare({"fold_v": 0.37}, sw, amp_threshold=1e-3)
    assert c["unsettled_m_s"] == [0.40, 0.46] and "at 2 speed(s)" in c["unsettled_note"]


def test_amplitude_change_is_the_windows_halves():
    """analysis.amplitude_change: a sine of amplitude A e^(s t) over a window of 8 s has
    (a2 - a1)/a2 = 1 - e^(-4 s) between its halves (the half peak-to-peak of each half,
    to the sampling's resolution: 1e-3 relative at 2 Hz sampled every 0.5 ms); a steady
    sine 0, a decaying one negative, a constant 0."""
    from towedwheel.scenarios.analysis import amplitude_change
    t = np.arange(0.0, 20.0, 5e-4)
    for s_rate in (0.05, 0.0, -0.05):
        psi = 0.01 * np.exp(s_rate * t) * np.sin(2 * np.pi * 2.0 * t)
        got = amplitude_change(t, psi, 8.0)
        want = (1 - math.exp(-4 * s_rate)) if s_rate >= 0 else -(1 - math.exp(4 * s_rate))
        assert got == pytest.approx(want, abs=1e-3), (s_rate, got, want)
    assert amplitude_change(t, np.full_like(t, 0.3), 8.0) == 0.0


def _branch(parameter, params, ps, hopf):
    """A branch.json as draw_fig8c reads it: a stable orbit shrinking to the Hopf points,
    the parameter's values ``ps`` (synthetic amplitudes; the figure is what is tested)."""
    ps = np.asarray(ps, dtype=float)
    amp = 0.01 * np.sin(np.linspace(0.2, 3.0, ps.size))
    return {"parameter": parameter, "n": 60, "sliding_rule": "kinetic",
            "p_from": float(ps[0]), "p_to": float(ps[-1]),
            "params": {k: float(getattr(params, k)) for k in params.__dataclass_fields__
                       if k != parameter},
            "points": [{parameter: float(p), "amplitude_rad": float(a),
                        "mean_slip_power_w": float(10 * a), "stable": True}
                       for p, a in zip(ps, amp)],
            "hopf_v": {"linear_eq14": hopf, "with_sliding": hopf}, "fold_v": None}


def test_fig8c_axis_title_and_island_as_read(tmp_path, monkeypatch):
    """probe21b: fig8c.png said "rig of Table 2" for every --params, labelled an axis
    "[SI]" for a parameter other than v and l, and shaded the linear island only as far
    as its speed grid reached (0.734 m/s for --from 0.7: the island ends at 0.756)."""
    from _figures import saved_figures
    from towedwheel.scenarios.bifurcation import draw_fig8c
    figs = saved_figures(monkeypatch)
    draw_fig8c(tmp_path / "a.png", _branch("v", RIG, np.linspace(0.713, 0.41, 12),
                                           [0.4368, 0.7563]))
    fig = figs[-1].fig
    ax = fig.axes[0]
    assert "rig of Table 2, l = 0.3 m" in ax.title.get_text()
    spans = [p for p in ax.patches if p.get_label() == "linear island (14)"]
    x1 = max(ax.transData.inverted().transform(p.get_window_extent())[:, 0].max()
             for p in spans)
    assert x1 == pytest.approx(0.7563, abs=0.005)        # the island's edge, one grid step
    caravan = load_params(ROOT / "scenarios" / "params" / "caravan_25ms.toml")
    draw_fig8c(tmp_path / "b.png", _branch("sigma", caravan, np.linspace(0.3, 0.2, 8), []))
    fig = figs[-1].fig
    title = fig.axes[0].title.get_text()
    assert "Table 2" not in title and f"a = {caravan.a:g} m" in title, title
    assert fig.axes[1].get_xlabel() == "sigma [m]"
    draw_fig8c(tmp_path / "c.png", _branch("mu_s", RIG, np.linspace(1.5, 1.2, 8), []))
    assert figs[-1].fig.axes[1].get_xlabel() == "mu_s"          # dimensionless
    # the rolling line reaches the sweeps' speeds too (it stopped short of an up-sweep
    # marker at 0.8 m/s)
    sweep = {"v": 0.8, "amplitude_rad": 0.0, "mean_slip_power_w": 0.0}
    draw_fig8c(tmp_path / "d.png", _branch("v", RIG, np.linspace(0.713, 0.41, 12),
                                           [0.4368, 0.7563]),
               {"down": [dict(sweep, v=0.3)], "up": [sweep], "t_per_speed": 20.0})
    ax = figs[-1].fig.axes[0]
    rolling = [ln for ln in ax.get_lines() if ln.get_color() == "k"
               and ln.get_linestyle() in ("-", "--") and not np.any(ln.get_ydata())]
    assert max(ln.get_xdata().max() for ln in rolling) >= 0.8


def test_cli_continuation_refuses_set_of_its_parameter_whichever_it_is(tmp_path):
    """mut21d: docs/cli.md: `--set` of continuation's `--parameter` is refused (its range
    is --from, --to), whichever parameter that is: l here (the bad-argument table has the
    default v only)."""
    r = _cli("continuation", "--params", "scenarios/params/table2_rig.toml", "--parameter",
             "l", "--from", "0.3", "--to", "0.28", "--n", "10", "--max-points", "3",
             "--set", "l=0.25", "--no-progress", "--out", str(tmp_path / "o"))
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [
        "towedwheel: error: --set l=0.25: l is the continuation parameter (--parameter), "
        "its range --from and --to, so --set l would do nothing"]
    assert not (tmp_path / "o").exists()


def test_fig8c_title_gives_each_value_in_its_own_unit(tmp_path, monkeypatch):
    """mut21d: fig8c.png's title for a set other than the paper's gives its values, each
    in the unit of the paper's Table 2 (a, sigma m; k N/m^2; b N s/m^2; J_A kg m^2; b_t
    N m s/rad; F_z N; mu_s, mu_d bare), not in the continuation parameter's unit."""
    from _figures import saved_figures
    from towedwheel.scenarios.bifurcation import draw_fig8c
    figs = saved_figures(monkeypatch)
    caravan = load_params(ROOT / "scenarios" / "params" / "caravan_25ms.toml")
    draw_fig8c(tmp_path / "b.png", _branch("sigma", caravan, np.linspace(0.3, 0.2, 8), []))
    title = figs[-1].fig.axes[0].title.get_text()
    c = caravan
    for part in (f"a = {c.a:g} m,", f"k = {c.k:g} N/m^2,", f"b = {c.b:g} N s/m^2,",
                 f"J_A = {c.J_A:g} kg m^2,", f"b_t = {c.b_t:g} N m s/rad,",
                 f"F_z = {c.F_z:g} N,", f"mu_s = {c.mu_s:g},", f"mu_d = {c.mu_d:g}\n"):
        assert part in title, (part, title)


def test_unsettled_speeds_at_the_rules_edges():
    """analysis.unsettled_speeds at its edges (docs/outputs.md: growing by more than 5 %
    between the window's halves at or below amp_threshold, or decaying by more than that
    above it).  A change of +-4 % is settled, +-6 % is not; a run exactly at the
    threshold rolls (compare's and rig_sweep's verdict is amp > threshold for the orbit),
    so a growing one there is listed and a decaying one is not."""
    from towedwheel.scenarios.analysis import SETTLED_CHANGE, unsettled_speeds
    assert SETTLED_CHANGE == pytest.approx(0.05)         # the documented 5 %
    th = 1e-3

    def rec(v, amp, ch):
        return {"v": v, "amplitude_rad": amp, "amplitude_change": ch}
    records = [rec(0.30, 0.5 * th, 0.04), rec(0.31, 0.5 * th, 0.06),     # rolling
               rec(0.32, 20 * th, -0.04), rec(0.33, 20 * th, -0.06),     # on the orbit
               rec(0.34, 0.5 * th, -0.5), rec(0.35, 20 * th, 0.5),       # keep verdicts
               rec(0.36, th, 0.3), rec(0.37, th, -0.3),                  # at the threshold
               {"v": 0.38, "amplitude_rad": 0.5 * th}]                   # an older cache
    assert unsettled_speeds(records, th) == [0.31, 0.33, 0.36]
    # a speed listed by two runs (an up- and a down-sweep) is listed once
    assert unsettled_speeds(records + [rec(0.31, 20 * th, -0.2)], th) == [0.31, 0.33, 0.36]
