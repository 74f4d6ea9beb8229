"""Where micro-shimmy exists (issue 22): the fold fit, the mesh limit, the unstable
branch's end at the Hopf point with sliding, and the fold-curve output at two caster
lengths.

Short versions on coarse meshes (n = 40 for the curve, n = 100 for the branch end); the
converged fold at l = 0.3 m and the whole region are ``benchmarks/study_fold_mesh.py``
and ``scenario run micro_shimmy_region`` (docs/bifurcation.md section 9).
"""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from towedwheel.nonlinear.fold import (AmplitudeSolver, MeshConvergenceError, branch_to_end,
                                       extrapolate_in_mesh, fold_fit)
from towedwheel.nonlinear.options import periodic_options
from towedwheel.nonlinear.periodic import ShootingProblem, find_orbit
from towedwheel.params import ParameterError, load_params

ROOT = Path(__file__).resolve().parents[1]
RIG = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml")


def test_fold_fit_is_the_vertex_of_the_least_squares_parabola():
    """v = 0.36 + 300 (A - 0.016)^2 + 200 (A - 0.016)^3 sampled over +-12 %: the vertex
    value despite the cubic term (it moves the vertex in A, which changes v at second
    order only), and with a scatter the standard error covers the error."""
    A = 0.016 * (1 + 0.12 * np.linspace(-1, 1, 11))
    v = 0.36 + 300 * (A - 0.016) ** 2 + 200 * (A - 0.016) ** 3
    f = fold_fit(A, v)
    # 1e-7 m/s: the cubic term's effect on the vertex value (second order in its shift)
    assert f["value"] == pytest.approx(0.36, abs=1e-7) and f["inside"]
    rng = np.random.default_rng(1)
    noisy = fold_fit(A, v + 1e-4 * rng.standard_normal(A.size))
    # 3 standard errors: a Gaussian scatter of 1e-4 m/s
    assert abs(noisy["value"] - 0.36) < 3 * noisy["stderr"] and noisy["rms"] < 2e-4
    with pytest.raises(ParameterError, match="no minimum"):
        fold_fit(A, -v)
    with pytest.raises(ParameterError, match="at least three"):
        fold_fit(A[:2], v[:2])


def test_fold_fit_standard_error_is_numpys_covariance_of_the_vertex_value():
    """The vertex value's standard error against numpy.polyfit's covariance (scaled by
    the residuals' sum of squares over n - 3 degrees of freedom, its own formula),
    propagated to the value at the vertex x_v: the gradient of p(x_v) in the coefficients
    is (x_v^2, x_v, 1), the x_v term vanishing there (p'(x_v) = 0).  The stderr of a
    fitted value does not depend on fold_fit's centring and scaling of x.  rel 1e-6: the
    two least-squares solutions differ by rounding (the uncentred Vandermonde matrix in
    metres has a condition number near 1e6)."""
    A = 0.016 * (1 + 0.12 * np.linspace(-1, 1, 11))
    rng = np.random.default_rng(7)
    v = 0.36 + 300 * (A - 0.016) ** 2 + 2e-4 * rng.standard_normal(A.size)
    f = fold_fit(A, v)
    c, C = np.polyfit(A, v, 2, cov=True)
    xv = -c[1] / (2.0 * c[0])
    g = np.array([xv * xv, xv, 1.0])
    assert f["amplitude"] == pytest.approx(xv, rel=1e-9)
    assert f["value"] == pytest.approx(np.polyval(c, xv), rel=1e-9)
    assert f["stderr"] == pytest.approx(float(np.sqrt(g @ C @ g)), rel=1e-6)
    # and the rms of the residuals: sqrt(RSS/n)
    assert f["rms"] == pytest.approx(float(np.sqrt(np.mean((v - np.polyval(c, A)) ** 2))),
                                     rel=1e-6)


def test_mesh_limit_of_a_known_sequence():
    """f = 0.35 + 1.5 h + C2 h^2, h = 1/(n - 1): exact first order is extrapolated to
    round-off; with the second-order term the stated uncertainty covers the error."""
    ns = np.array([100, 150, 200, 300, 400])
    h = 1.0 / (ns - 1)
    exact = extrapolate_in_mesh(ns, 0.35 + 1.5 * h)
    # 1e-10: round-off of a least-squares fit at the fitted order 1
    assert exact["limit"] == pytest.approx(0.35, abs=1e-10)
    assert exact["order"] == pytest.approx(1.0, abs=1e-3)
    for c2 in (20.0, -20.0, 60.0):
        r = extrapolate_in_mesh(ns, 0.35 + 1.5 * h + c2 * h ** 2)
        assert abs(r["limit"] - 0.35) <= r["uncertainty"]
        assert r["uncertainty"] < 0.003          # the target, reached here
    # the stated noise of the values enters the uncertainty
    noisy = extrapolate_in_mesh(ns, 0.35 + 1.5 * h, stderr=np.full(5, 3e-4))
    assert noisy["uncertainty"] >= noisy["stat"] > 3e-4


@pytest.mark.parametrize("ns,values,needle", [
    ([100, 200], [0.37, 0.36], "at least three"),
    ([100, 150, 200, 300], [0.371, 0.366, 0.367, 0.361], "monotonically"),
    ([100, 200, 400], [0.37, 0.36, 0.36 - 1e-9], "order"),
    ([100, 200, 400], [0.37, np.nan, 0.35], "non-finite"),
])
def test_mesh_limit_refuses_what_does_not_converge(ns, values, needle):
    with pytest.raises(MeshConvergenceError, match=needle):
        extrapolate_in_mesh(ns, values)


def test_unstable_branch_ends_at_the_hopf_point_with_sliding():
    """n = 100: an unstable orbit (the stable orbit near the fold solved at 0.8 of its
    amplitude), stepped in amplitude down to its end.  The end lies within 0.003 m/s of
    the Hopf point with sliding (the zero of a tiny disturbance's growth rate) at an
    amplitude below 2e-4 rad (the issue's criterion); v rises monotonically toward it
    (the branch arrives from below: subcritical); at the end v stops changing (only the
    edge nodes slide: the map is linear in the amplitude)."""
    from towedwheel.scenarios.bifurcation import hopf_with_sliding
    opts = periodic_options(100)
    o = find_orbit(RIG.replace(v=0.38), opts, psidot0=-0.5, t_settle=60.0)
    prob = ShootingProblem(o.params, opts, "v")
    z0 = np.concatenate([[o.psi0], o.q0, [o.period_s]])
    sol = AmplitudeSolver(prob, o.m)
    z, v, res, _ = sol.solve(z0, o.v, 0.8 * o.psi0)
    # 1e-4: the map's non-smooth floor is accepted (periodic.FLOOR); measured 1e-10
    assert res < 1e-4 and v > 0.37
    e = branch_to_end(prob, z, v)
    hopf = hopf_with_sliding(RIG, "v", 0.42, 0.45, 100, n_grid=3, xtol=2e-5)
    assert len(hopf) == 1
    end = e["end"]
    assert e["reason"] == "linear regime"
    # the criterion: amplitude <= 2e-4 rad and within 0.003 m/s of the Hopf point
    # (measured at n = 150: 1.8e-6 m/s at 6.7e-6 rad; Brent's tolerance here is 2e-5)
    assert end["amplitude_rad"] <= 2e-4 and abs(end["v"] - hopf[0]) <= 0.003
    assert abs(end["v"] - hopf[0]) < 1e-4
    vs = [r["v"] for r in e["points"]]
    assert all(b >= a - 1e-6 for a, b in zip(vs, vs[1:]))
    # each point's amplitude, half the peak-to-peak of psi over its recorded period, is
    # the psi prescribed at the section (psidot = 0: an extremum of psi; the orbit is
    # symmetric under psi -> -psi): 2e-3, the period's sampling of the other extremum
    # (measured 3.4e-4 at most)
    for r in e["points"]:
        assert r["amplitude_rad"] == pytest.approx(abs(r["psi0_rad"]), rel=2e-3), r


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "towedwheel", *args], capture_output=True,
                          text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def curve(tmp_path_factory):
    """fold-curve at l = 0.3 and 0.4 m, n = 40 (coarse: ~15 s per caster length), meshes
    30, 40, 60, two Dask workers, a coarse Fig. 8a background."""
    out = tmp_path_factory.mktemp("fold_curve")
    r = _cli("fold-curve", "--params", "scenarios/params/table2_rig.toml", "--parameter", "l",
             "--from", "0.3", "--to", "0.4", "--points", "2", "--n", "40", "--meshes",
             "30,60", "--chart-grid", "16", "12", "--workers", "2", "--no-progress",
             "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out, json.loads((out / "fold_curve.json").read_text())


def test_fold_curve_output_at_two_caster_lengths(curve):
    out, c = curve
    assert c["parameter"] == "l" and [p["l"] for p in c["points"]] == [0.3, 0.4]
    keys = {"l", "fold_v", "fold_v_converged", "fold_v_uncertainty", "hopf_v_linear",
            "hopf_v_sliding", "micro_shimmy_v_range", "max_amplitude_rad",
            "max_mean_slip_power_w", "n"}
    for p in c["points"]:
        assert keys <= set(p)
        assert p["n"] == [30, 40, 60]
        lin, sl = p["hopf_v_linear"], p["hopf_v_sliding"]
        assert len(lin) == 2 and len(sl) == 2
        # below the island: the fold, then the lower Hopf point with sliding (O(h) below
        # (14)'s: 2.4 % at n = 40, measured), then (14)'s lower edge
        assert p["fold_v"] < sl[0] < lin[0] and sl[1] < lin[1]
        assert p["micro_shimmy_v_range"] == [p["fold_v"], sl[1]]
        assert p["coexistence_v_range"] == [p["fold_v"], sl[0]]
        # the stable branch: amplitudes of ~0.02 rad, slip power of ~0.3 W at the rig
        # (n = 150: 0.0201 rad, 0.363 W at l = 0.3 m); 40 % bands for n = 40
        assert 0.012 < p["max_amplitude_rad"] < 0.028
        assert 0.2 < p["max_mean_slip_power_w"] < 0.5
        # the mesh limit is given with its uncertainty, or refused with the reason (at
        # n = 30, 40, 60 the fold does not move monotonically: refused, measured)
        lim = p["mesh_limit"]
        assert (p["fold_v_converged"] is not None and p["fold_v_uncertainty"] > 0) or (
            p["fold_v_converged"] is None and "monoton" in lim["error"])
        assert p["branch_end"]["amplitude_rad"] <= 2e-4
        assert abs(p["branch_end"]["v"] - sl[0]) <= 0.003
    # a longer caster: the island and the fold at higher speeds (Fig. 8a); n = 40:
    # 0.372 and 0.490 m/s (measured)
    f3, f4 = (p["fold_v"] for p in c["points"])
    assert 0.34 < f3 < 0.40 and f4 > f3 + 0.08
    rows = list(csv.reader((out / "fold_curve.csv").open()))
    assert rows[0][:2] == ["l", "fold_v"] and len(rows) == 3
    # every cell is its point's value in fold_curve.json (lists joined by ';', None
    # empty, numbers to 6 significant digits, integers whole: docs/outputs.md)
    def cell(x):
        if x is None:
            return ""
        if isinstance(x, list):
            return ";".join(cell(y) for y in x)
        return f"{x:.6g}" if isinstance(x, float) else str(x)
    for row, p in zip(rows[1:], c["points"]):
        got = dict(zip(rows[0], row))
        for k in rows[0][:-2]:
            assert got[k] == cell(p.get(k)), k
        end = p.get("branch_end") or {}
        assert got["branch_end_v"] == cell(end.get("v"))
        assert got["branch_end_amplitude_rad"] == cell(end.get("amplitude_rad"))
    png = out / "fold_curve.png"
    import matplotlib.image as mpimg
    img = mpimg.imread(str(png))
    assert png.stat().st_size > 30_000 and float(np.std(img[..., :3])) > 0.02



def test_region_plot_draws_the_fold_in_v_against_the_parameter():
    """plot_region on a curve of two caster lengths (values made up, no chart): the fold
    is the line of circles at x = fold_v, y = l; the region where micro-shimmy exists
    spans its v range at each l; the paper's measured range is the line at l = 0.3 m.
    Exact: the points' values passed through."""
    import matplotlib.pyplot as plt

    from towedwheel.plotting.region import MEASURED_L03, plot_region
    pts = [{"l": 0.4, "fold_v": 0.49, "micro_shimmy_v_range": [0.49, 0.62],
            "hopf_v_linear": [0.52, 0.70], "n_run": 40},
           {"l": 0.3, "fold_v": 0.37, "micro_shimmy_v_range": [0.37, 0.55],
            "hopf_v_linear": [0.41, 0.60], "n_run": 40}]
    fig, ax = plt.subplots()
    try:
        plot_region({"parameter": "l", "points": pts}, ax)
        fold = [ln for ln in ax.lines if ln.get_marker() == "o"]
        assert len(fold) == 1                                   # sorted by l
        assert list(fold[0].get_xdata()) == [0.37, 0.49]
        assert list(fold[0].get_ydata()) == [0.3, 0.4]
        meas = [ln for ln in ax.lines if list(ln.get_ydata()) == [0.3, 0.3]]
        assert meas and all(list(ln.get_xdata()) == list(MEASURED_L03) for ln in meas)
        assert ax.get_xlabel().startswith("towing speed v") and ax.get_ylabel() == "l [m]"
    finally:
        plt.close(fig)


def test_region_plot_draws_the_folds_uncertainty_along_v():
    """plot_region: the fold in the mesh limit is a square at (fold_v_converged, l) with
    its uncertainty, a speed, as a horizontal error bar from v - u to v + u at that l (no
    vertical bar).  Values made up; exact: the points' values passed through."""
    import matplotlib.pyplot as plt
    from matplotlib.container import ErrorbarContainer

    from towedwheel.plotting.region import plot_region
    pts = [{"l": 0.4, "fold_v": 0.49, "micro_shimmy_v_range": [0.49, 0.62],
            "fold_v_converged": 0.5, "fold_v_uncertainty": 0.25, "n_run": 40},
           {"l": 0.3, "fold_v": 0.37, "micro_shimmy_v_range": [0.37, 0.55],
            "fold_v_converged": 0.375, "fold_v_uncertainty": 0.125, "n_run": 40}]
    fig, ax = plt.subplots()
    try:
        plot_region({"parameter": "l", "points": pts}, ax)
        bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
        assert len(bars) == 1 and bars[0].has_xerr and not bars[0].has_yerr
        segs = [s.tolist() for s in bars[0].lines[2][0].get_segments()]
        assert segs == [[[0.25, 0.3], [0.5, 0.3]], [[0.25, 0.4], [0.75, 0.4]]]
    finally:
        plt.close(fig)


@pytest.mark.parametrize("args,needle", [
    (["--parameter", "v"], "--parameter 'v'"),
    (["--parameter", "speed"], "speed"),
    (["--points", "1"], "--points = 1 is out of range: [2, 200]"),
    (["--meshes", "5,100"], "meshes"),
    (["--from", "200"], "'l' = 200 is out of range"),
    (["--to", "-200"], "'l' = -200 is out of range"),
    (["--from", "0.4", "--to", "0.3"], "--from must be below --to"),
    (["--from", "nan"], "--from = nan must be a finite number"),
])
def test_fold_curve_bad_input_names_it(tmp_path, args, needle):
    base = {"--parameter": "l", "--from": "0.3", "--to": "0.4", "--points": "2"}
    for k, v in zip(args[::2], args[1::2]):
        base[k] = v
    flat = [x for kv in base.items() for x in kv]
    r = _cli("fold-curve", "--params", "scenarios/params/table2_rig.toml", *flat, "--serial",
             "--out", str(tmp_path))
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1      # one line, no heartbeat yet


def test_micro_shimmy_region_scenario_file_and_bad_settings():
    from towedwheel.scenarios import load_scenario
    spec = load_scenario(ROOT / "scenarios" / "micro_shimmy_region.toml")
    assert spec.kind == "micro_shimmy_region"
    assert (spec.settings.l_from, spec.settings.l_to) == (0.2, 0.6)
    with pytest.raises(ParameterError, match="meshes"):
        load_scenario(ROOT / "scenarios" / "micro_shimmy_region.toml", {"meshes": "a,b"})
    with pytest.raises(ParameterError, match="l_to"):
        load_scenario(ROOT / "scenarios" / "micro_shimmy_region.toml", {"l_to": 0.1})


def test_mesh_limit_standard_error_is_the_intercepts():
    """The fit's standard error of the limit (``stat``) is the intercept's of the weighted
    straight line f = f_inf + C h^p: with equal stated errors s and values on the line
    (p = 1, no scatter to widen it), s^2 sum(h^2) / (N sum(h^2) - (sum h)^2), the
    textbook variance of a regression intercept (not the slope's, N s^2 / (N sum(h^2) -
    (sum h)^2))."""
    ns = np.array([100, 150, 200, 300, 400])
    h = 1.0 / (ns - 1)
    s = 3e-4
    r = extrapolate_in_mesh(ns, 0.35 + 1.5 * h, stderr=np.full(ns.size, s))
    N, S1, S2 = ns.size, float(h.sum()), float((h * h).sum())
    se = s * np.sqrt(S2 / (N * S2 - S1 * S1))
    # 1e-3: the fitted order is 1 to the golden search's 1e-3 (the test above), and the
    # intercept's error moves with it by less than that; the slope's is ~100x larger
    assert r["stat"] == pytest.approx(se, rel=1e-3)


def test_fold_floquet_critical_multiplier_is_the_one_at_plus_one(curve):
    """At the fold the branch's orbits change stability through a multiplier at +1 (a
    saddle-node of cycles): with the shift's trivial multiplier it forms a Jordan block
    at +1, which the map's non-smoothness splits into a pair 1 +- sqrt(eps)
    (docs/bifurcation.md section 9).  So for the orbit nearest the vertex, the
    ``critical`` multiplier (the one nearest +1 besides the shift's) is within 0.1 of +1
    (measured 0.032-0.039 at n = 40; a multiplier of the damped tyre is far from it), and
    it and the shift's are the two nearest +1: their product is the reported
    ``pair_product`` (the same two numbers multiplied: 1e-12)."""
    _, c = curve
    for p in c["points"]:
        fl = p["fold"]["floquet"]
        psi_v = p["fold"]["psi_fold_rad"]
        v = min(fl, key=lambda f: abs(f["psi0_rad"] - psi_v))     # nearest the vertex
        crit, shift = complex(*v["critical"]), complex(*v["shift"])
        assert abs(crit - 1.0) < 0.1, (p["l"], v)
        assert (crit * shift).real == pytest.approx(v["pair_product"], rel=1e-12), (p["l"], v)


def test_fold_curve_refuses_repeated_values_before_any_task(tmp_path):
    """probe20d: micro_shimmy_region with l_from = l_to and points = 3 gave three equal
    caster lengths, and run_tasks' ValueError ('task keys must be unique') escaped as a
    traceback; the settings refuse it too (l_to in (l_from, 10] for points > 1)."""
    from towedwheel.scenarios.micro_shimmy_region import (MicroShimmyRegionSettings,
                                                          fold_curve)
    from towedwheel.sweep import SweepOptions
    with pytest.raises(ParameterError, match="values of 'l' must differ .* 0.2, 0.2"):
        fold_curve(RIG, "l", [0.2, 0.2, 0.3], sweep=SweepOptions(serial=True),
                   cache=tmp_path)
    assert not any(tmp_path.iterdir())
    with pytest.raises(ParameterError, match=r"'l_to' = 0.2 .* points = 3 .* \(0.2, 10\]"):
        MicroShimmyRegionSettings(l_from=0.2, l_to=0.2, points=3)
    assert MicroShimmyRegionSettings(l_from=0.2, l_to=0.2, points=1).points == 1


@pytest.mark.parametrize("text", ["100.5", "100,150.25"])
def test_meshes_are_whole_numbers_of_points(text):
    """A mesh is a number of points: a mesh of 100.5 is refused naming the setting (not
    taken as 100); whole numbers written with a decimal point are meshes, and the run's
    n is added."""
    from towedwheel.scenarios.micro_shimmy_region import parse_meshes
    with pytest.raises(ParameterError, match=r"setting 'meshes' = .* every mesh must be "
                                             r"an integer"):
        parse_meshes(text)
    assert parse_meshes("150.0,100", 40) == [40, 100, 150]


def _curve(parameter, params, values, converged=None):
    """A fold_curve.json as write_fold_curve reads it (synthetic values: the figure's
    words are what is tested)."""
    pts = []
    for i, x in enumerate(values):
        f = 0.37 + 0.05 * i
        pts.append({parameter: float(x), "fold_v": f, "fold_v_converged": converged,
                    "fold_v_uncertainty": None if converged is None else 0.002,
                    "hopf_v_linear": [f + 0.06, f + 0.38], "hopf_v_sliding": [f + 0.05, f + 0.37],
                    "micro_shimmy_v_range": [f, f + 0.37], "coexistence_v_range": [f, f + 0.05],
                    "n_run": 60})
    return {"parameter": parameter, "n_run": 60, "meshes": [60, 80],
            "params": {k: float(getattr(params, k)) for k in params.__dataclass_fields__
                       if k != parameter}, "points": pts}


def test_fold_curve_png_names_the_set_axis_and_mesh_limit_as_they_are(tmp_path, monkeypatch):
    """probe21b: fold_curve.png said "rig of Table 2" and drew the paper's measured range
    at l = 0.3 m for every --params, labelled the axis "[SI]" for a parameter such as b_t,
    and said "mesh limit from n = 60, 80" where no mesh limit was found (two meshes)."""
    from _figures import saved_figures
    from towedwheel.scenarios.micro_shimmy_region import write_fold_curve
    figs = saved_figures(monkeypatch)

    def drawn(curve, name):
        out = tmp_path / name
        out.mkdir()
        write_fold_curve(out, curve)
        ax = figs[-1].fig.axes[0]
        return ax.get_title(), [t.get_text() for t in ax.get_legend().get_texts()], ax

    title, legend, ax = drawn(_curve("l", RIG, [0.3, 0.35]), "rig")
    assert "rig of Table 2 (a = 0.0395 m" in title and "no mesh limit found" in title
    assert "mesh limit from" not in title
    assert any(t.startswith("measured at l = 0.3 m (paper)") for t in legend)
    assert ax.get_ylabel() == "l [m]" and figs[-1].inside, figs[-1].outside
    title, legend, _ = drawn(_curve("l", RIG, [0.3, 0.35], converged=0.371), "limit")
    assert "mesh limit from n = 60, 80" in title
    caravan = load_params(ROOT / "scenarios" / "params" / "caravan_25ms.toml")
    title, legend, _ = drawn(_curve("l", caravan, [0.3, 0.35]), "caravan")
    assert "Table 2" not in title and f"a = {caravan.a:g} m" in title
    assert not any("measured" in t for t in legend)
    _, _, ax = drawn(_curve("b_t", RIG, [0.5, 0.7]), "b_t")
    assert ax.get_ylabel() == "b_t [N m s/rad]"


def test_set_label_names_a_bundled_set_at_its_values_only():
    """mut21d: a figure names the set "rig of Table 2" or "point M of Table 1" only when
    the values are that file's (to rounding, rel 1e-12): a rig with b_t 0.5 % off (0.61 ->
    0.61305 N m s/rad) is another set, whose values the figure gives; the parameters a
    figure varies (ignore) aside."""
    from towedwheel.plotting.labels import set_label
    rig = {k: float(getattr(RIG, k)) for k in RIG.__dataclass_fields__}
    m = load_params(ROOT / "scenarios" / "params" / "table1_point_M.toml")
    assert set_label(rig) == "rig of Table 2"
    assert set_label({k: float(getattr(m, k)) for k in m.__dataclass_fields__}) == \
        "point M of Table 1"
    assert set_label(dict(rig, b_t=rig["b_t"] * 1.005)) is None
    assert set_label(dict(rig, mu_s=rig["mu_s"] * 0.995)) is None
    assert set_label(dict(rig, l=0.2)) is None
    assert set_label(dict(rig, l=0.2), ignore=("v", "l")) == "rig of Table 2"


def test_region_mesh_limit_takes_each_folds_standard_error():
    """mut22a: micro_shimmy_region's mesh limit passes each fold's fit standard error to
    extrapolate_in_mesh (floored at 1e-6, which only keeps the weights finite): with
    folds on the line f = 0.35 + 1.5 h (h = 1/(n - 1), no scatter) and equal stated
    errors s, the fit's error of the limit (``stat``, the uncertainty when it exceeds the
    spread of the other limits) is the textbook intercept error s sqrt(S2/(N S2 - S1^2))
    (1e-3: the fitted order is 1 to the golden search's tolerance, as in
    test_mesh_limit_standard_error_is_the_intercepts); a fold without fold_v is left
    out, and a zero stated error becomes the floor's 1e-6 (the same closed form)."""
    from towedwheel.scenarios.micro_shimmy_region import _mesh_limit
    ns = np.array([100, 150, 200, 300, 400])
    h = 1.0 / (ns - 1)
    N, S1, S2 = ns.size, float(h.sum()), float((h * h).sum())
    for s, floor in ((3e-4, 3e-4), (0.0, 1e-6)):
        folds = [{"n": int(n), "fold_v": 0.35 + 1.5 * hh, "fit_stderr": s}
                 for n, hh in zip(ns, h)] + [{"n": 60, "error": "no fold"}]
        lim = _mesh_limit(folds)
        assert lim["n"] == ns.tolist()
        assert lim["limit"] == pytest.approx(0.35, abs=1e-9)
        se = floor * np.sqrt(S2 / (N * S2 - S1 * S1))
        assert lim["stat"] == pytest.approx(se, rel=1e-3), s
        if s > 0:
            assert lim["uncertainty"] == pytest.approx(se, rel=1e-3)


def test_a_null_fold_in_the_summary_says_why(tmp_path):
    """probe22c: micro_shimmy_region's summary.json gave fold_v_converged null at
    l = 0.4 m (meshes 100, 150, 200: observed order 0.175, refused) without a word; the
    reason was only in fold_curve.json's mesh_limit.error (docs/outputs.md: every null has
    a note).  Now the summary's point carries fold_v_converged_note (the refusal's text),
    and a point without a fold its note; a converged point has no note."""
    from towedwheel.scenarios.micro_shimmy_region import write_fold_curve
    curve = _curve("l", RIG, [0.3, 0.35, 0.4])
    why = "observed order 0.175 outside [0.3, 4.0]: not in the asymptotic range"
    curve["points"][0].update(fold_v_converged=0.356, fold_v_uncertainty=7e-4)
    curve["points"][1]["mesh_limit"] = {"limit": None, "uncertainty": None, "error": why}
    curve["points"][2].update(fold_v=None, micro_shimmy_v_range=None,
                              coexistence_v_range=None,
                              note="the branch passed no fold in the range")
    pts = write_fold_curve(tmp_path, curve)["points"]
    assert "fold_v_converged_note" not in pts[0] and "note" not in pts[0]
    assert pts[1]["fold_v_converged"] is None and pts[1]["fold_v_converged_note"] == why
    assert pts[2]["note"] == "the branch passed no fold in the range"
    assert pts[2]["fold_v_converged_note"] == pts[2]["note"]


def test_the_summary_at_l_0_3_has_the_keys_of_every_point(tmp_path):
    """docs/outputs.md: micro_shimmy_region's ``at_l_0.3`` holds "the same" keys as the
    points and coexistence_v_range, branch_end; probe22c found hopf_v_sliding missing.
    Its values are the l = 0.3 point's; no block where 0.3 m is not a grid value."""
    from towedwheel.scenarios.micro_shimmy_region import at_l_03, write_fold_curve
    curve = _curve("l", RIG, [0.3, 0.35, 0.4])
    pt = write_fold_curve(tmp_path, curve)["points"][0]
    at = at_l_03(curve)
    assert at is not None and set(at) == set(pt) - {"l"} | {"coexistence_v_range",
                                                             "branch_end"}
    assert all(at[k] == pt[k] for k in pt if k != "l")
    assert at["hopf_v_sliding"] == curve["points"][0]["hopf_v_sliding"]
    assert at_l_03(_curve("l", RIG, [0.35, 0.4])) is None


def test_a_fold_whose_other_meshes_failed_says_why_in_the_summary(tmp_path):
    """mut22d: when the fold at the other meshes fails (region_point's mesh_note, 'fold at
    the other meshes failed: ...'), the mesh limit has the run's mesh alone and refuses
    (_mesh_limit's own refusal on one fold: 'needs at least three different meshes').
    null_notes took mesh_limit.error first, which is always there then, so the summary's
    fold_v_converged_note said only that and never why the meshes were missing (its
    mesh_note branch was dead).  Now the note is the failure, then the refusal, in the
    point and in at_l_0.3; exact strings (the note is the two texts joined)."""
    from towedwheel.scenarios.micro_shimmy_region import _mesh_limit, at_l_03, write_fold_curve
    curve = _curve("l", RIG, [0.3, 0.35])
    fail = "fold at the other meshes failed: the shooting did not converge at n = 80"
    lim = _mesh_limit([{"n": 60, "fold_v": 0.37, "fit_stderr": 1e-4}])
    assert lim["limit"] is None and "at least three different meshes" in lim["error"]
    curve["points"][0].update(mesh_note=fail, mesh_limit=lim)
    pt = write_fold_curve(tmp_path, curve)["points"][0]
    assert pt["fold_v_converged"] is None
    assert pt["fold_v_converged_note"] == f"{fail}; {lim['error']}"
    at = at_l_03(curve)
    assert at is not None and at["fold_v_converged_note"] == pt["fold_v_converged_note"]
