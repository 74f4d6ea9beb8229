"""The tyre-model benchmark: table, JSON, plots, CLI (small resolution)."""

from __future__ import annotations

import json
import math
import re

import numpy as np

import pytest

from towedwheel.cli import main
from towedwheel.linear.roots import n_unstable as linear_n_unstable
from towedwheel.linear.roots import rightmost as linear_rightmost
from towedwheel.params import load_params, to_dimensionless
from towedwheel.tyres import analysis, benchmark
from towedwheel.tyres.benchmark import BenchmarkConfig, markdown, run, write_outputs


@pytest.fixture(scope="module")
def small_run(tmp_path_factory, request):
    """The benchmark of both sets at a small resolution.  The sets are independent
    (benchmark.run takes them one after the other, nothing shared between them): each
    runs in its own spawned process, and the rows and charts are joined in the order
    run gives them.  Measured against run(files, cfg) in one process: every row and
    every chart equal (all but the wall-clock times), 18.7 s instead of 35.9 s."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from pathlib import Path
    root = Path(__file__).resolve().parents[1] / "scenarios" / "params"
    files = {"table1": root / "table1_point_M.toml", "table2": root / "table2_rig.toml"}
    cfg = BenchmarkConfig(n_V=14, n_L=10, point_refine=2, n_L_hopf=24, n_V_line=80,
                          n_v_sweep=160, sim_t_end=4.0, nonlinear_t_end=6.0,
                          string_nonlinear_t_end=0.0)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        parts = list(pool.map(run, [{k: v} for k, v in files.items()], [cfg] * len(files)))
    rows = [r for part_rows, _ in parts for r in part_rows]
    charts = {k: v for _, part_charts in parts for k, v in part_charts.items()}
    assert [r["params"] for r in rows][::len(rows) // 2] == list(files)
    out = tmp_path_factory.mktemp("bench")
    paths = write_outputs(rows, charts, out, cfg, 0.0)
    return rows, out, paths, files


def test_json_rows(small_run):
    rows, out, paths, files = small_run
    data = json.loads((out / "benchmark.json").read_text())
    from towedwheel.tyres import MODELS
    assert isinstance(data, list) and len(data) == len(MODELS) * 2
    for r in data:
        for key in ("model", "params", "finds_long_caster_island", "critical_speeds_m_s",
                    "unstable_speed_ranges_m_s", "crossing_frequencies_hz"):
            assert key in r
        assert isinstance(r["finds_long_caster_island"], bool)
    assert {r["model"] for r in data} == set(analysis.POINT_MODELS + analysis.DELAY_MODELS)
    for p in paths["png"]:
        assert p.stat().st_size > 10_000


def test_mode_check_errors_are_the_rows_own_numbers(small_run):
    """Each row's check of the model's own simulation against its rightmost root: the
    relative errors are |simulated - linear| / |linear| of the rate and of the angular
    frequency from the row's own numbers (1e-12: the same operations, the frequency in
    Hz converted back), and both simulations and roots are in the row."""
    rows = small_run[0]
    for r in rows:
        g, gs = r["growth_rate_per_s"], r["sim_growth_rate_per_s"]
        assert r["growth_rel_error"] == pytest.approx(abs(gs - g) / abs(g), rel=1e-12)
        f, fs = r["frequency_hz"], r["sim_frequency_hz"]
        if r["frequency_rel_error"] is not None:
            assert r["frequency_rel_error"] == pytest.approx(abs(fs - f) / abs(f), rel=1e-9)
        else:
            assert fs == 0.0


def test_chart_cells_are_sampled_at_their_centres_and_split_at_1_plus_sigma():
    """The benchmark's (V, L) chart: n_V x n_L cells, each sampled at its centre (V at
    (j + 1/2) V_max / n_V; L at the centre of equal cells in the chart coordinate u,
    linear up to L_log and logarithmic above); the island is counted in the cells above
    L = 1 + Sigma only: a count that is unstable exactly below that line has no unstable
    fraction above it.  Exact (the same operations) but for the u round trip (1e-12)."""
    from towedwheel.linear.dsubdivision import L_to_u
    from towedwheel.tyres.benchmark import _grid, _island
    cfg = BenchmarkConfig(n_V=14, n_L=60)
    gV, gL = _grid(cfg)
    assert np.allclose(gV, (np.arange(14) + 0.5) * cfg.V_max / 14, rtol=1e-14, atol=0)
    u0, u1 = (float(L_to_u(x, cfg.L_log)) for x in cfg.L_range)
    assert np.allclose(L_to_u(gL, cfg.L_log), u0 + (np.arange(60) + 0.5) * (u1 - u0) / 60,
                       rtol=1e-12, atol=1e-12)
    d = to_dimensionless(load_params(
        __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios" / "params"
        / "table1_point_M.toml"))
    counts = np.zeros((gL.size, gV.size), dtype=int)
    counts[gL <= 1.0 + d.Sigma, :] = 1
    # cells just below the line (within half of 1 + Sigma) are there to be told apart
    assert ((gL > 0.5 * (1.0 + d.Sigma)) & (gL <= 1.0 + d.Sigma)).sum() >= 2
    isl = _island(analysis.POINT_MODELS[0], d, counts, gV, gL, cfg)
    assert isl["unstable_fraction_above"] == 0.0 and isl["unstable_fraction_below"] == 1.0


def test_exact_string_rig_speeds_are_the_papers(small_run):
    rows = small_run[0]
    r = next(r for r in rows if r["model"] == "stretched_string" and r["params"] == "table2")
    assert r["finds_long_caster_island"]
    (lo, hi), = r["unstable_speed_ranges_m_s"]
    # paper, section 7 / Fig. 8b: linearly unstable for 0.44-0.75 m/s (two digits given)
    assert abs(lo - 0.44) <= 0.01 and abs(hi - 0.75) <= 0.01
    # the crossing frequencies are near f_n = omega_n/(2 pi) (paper, section 5)
    fn = r["omega_n_rad_s"] / (2 * np.pi)
    assert all(abs(f - fn) < 0.1 * fn for f in r["crossing_frequencies_hz"])


def test_table_states_which_models_find_the_island_at_the_rig(small_run):
    rows, out, _, files = small_run
    md = (out / "benchmark.md").read_text()
    rig = [r for r in rows if r["params"] == "table2"]
    for r in rig:
        line = next(l for l in md.splitlines() if l.startswith(f"- {r['label']}"))
        # a row whose cornering stiffness is not the string's says so
        assert ("not comparable as printed" in line) == (r["model"] == "brush")
        if r["unstable_speed_ranges_m_s"]:
            assert "predicts a long-caster instability" in line
            nums = [float(x) for x in re.findall(r"(\d+\.\d+)-(\d+\.\d+)", line)[0]]
            assert np.allclose(nums, r["unstable_speed_ranges_m_s"][0], atol=5e-4)  # 3 decimals
        else:
            assert "does not predict it" in line
    # the statement agrees with an independent check at the rig's point: a certified
    # count at the middle of each stated unstable speed range is > 0
    p = load_params(files["table2"])
    for r in rig:
        for lo, hi in r["unstable_speed_ranges_m_s"]:
            d = to_dimensionless(p.replace(v=0.5 * (lo + hi)))
            assert analysis.n_unstable(r["model"], d.V, d.L, d.Sigma, d.zeta, d.B) > 0


def test_point_models_have_no_undamped_long_caster_island():
    # Routh-Hurwitz, zeta = 0: a1 a2 - a0 a3 = 4 K V^2 (L - 1 - Sigma) > 0 for L > 1 + Sigma
    for model in analysis.POINT_MODELS:
        for S in (0.5, 2.0, 3.29):
            for L in (1.01 * (1 + S), 2 * (1 + S), 20 * (1 + S)):
                for V in np.linspace(0.02, 1.0, 15):
                    assert analysis.n_unstable(model, V, L, S, 0.0, 0.0) == 0


def test_markdown_has_one_row_per_model_and_set(small_run):
    rows = small_run[0]
    md = markdown(rows)
    table = [l for l in md.splitlines() if l.startswith("| table")]
    assert len(table) == len(rows)


def test_cli_benchmark_tyres(tmp_path, capsys):
    rc = main(["benchmark-tyres", "--out", str(tmp_path), "--models", "pacejka_relaxation",
               "--grid", "6", "5", "--no-progress", "--string-nonlinear-t-end", "0"])
    assert rc == 0
    data = json.loads((tmp_path / "benchmark.json").read_text())
    assert [r["model"] for r in data] == ["stretched_string", "pacejka_relaxation"] * 2
    assert (tmp_path / "overlay_table2.png").is_file()
    # probe21b: docs/cli.md's --out table named benchmark.md, benchmark.json and
    # overlay_SET.png; dimensional_SET.png and benchmark_config.json are written too
    import re
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    (row,) = [r for r in doc.splitlines() if r.startswith("| `benchmark-tyres` |")]
    named = set(re.findall(r"`([A-Za-z_.0-9]+)`", row.split("|")[2].replace("SET", "table1")))
    named |= {n.replace("table1", "table2") for n in named}
    assert {f.name for f in tmp_path.iterdir()} == named
    # the "wrote ..." line names every file written (probe22a: benchmark_config.json was
    # left out of it)
    (wrote,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("wrote ")]
    assert {Path(w).name for w in wrote[len("wrote "):].split(", ")} == named, wrote
    assert main(["benchmark-tyres", "--out", str(tmp_path), "--set", "tm_sS_rel=0.5"]) == 2
    assert "tm_sS_rel" in capsys.readouterr().err


def test_nonlinear_string_adapter(table1_path):
    from towedwheel.tyres.stretched_string import nonlinear_available, simulate_nonlinear
    p = load_params(table1_path)
    res = simulate_nonlinear(p, sliding=True)  # default 60 s, settled orbit (~1 s)
    if not nonlinear_available():
        assert res == {"available": False, "reason": "towedwheel.nonlinear is not installed"}
        pytest.skip("towedwheel.nonlinear not installed: the benchmark row says 'not available'")
    assert res["available"]
    assert 0.0 < res["amplitude_rad"] < 0.016                  # paper, Fig. 5b: < 0.016 rad
    # the solver's own run at M (tests/reference/pinned_physics.json), to round-off
    import json
    from pathlib import Path
    ref = json.loads((Path(__file__).resolve().parent / "reference" /
                      "pinned_physics.json").read_text())["cases"]["M"]["default_mesh"]
    assert res["amplitude_rad"] == pytest.approx(ref["amplitude_rad"], rel=1e-6)
    assert res["frequency_hz"] == pytest.approx(ref["frequency_hz"], rel=1e-6)
    assert abs(res["frequency_hz"] - p.f_n) < 0.05 * p.f_n     # Fig. 5c: near f_n = 2 Hz


def test_nonlinear_string_adapter_without_sliding_runs_without_sliding(table1_path):
    """The benchmark row's "no sliding" run is the run without sliding: Fig. 5a's large
    orbit, no slip power.  Until probe24e it was the run with sliding (the options were
    looked up where they no longer live and fell back to the defaults), and the row
    printed the micro-shimmy twice, 0.0143 rad and 0.0702 W for both."""
    from towedwheel.tyres.stretched_string import nonlinear_available, simulate_nonlinear
    if not nonlinear_available():
        pytest.skip("towedwheel.nonlinear not installed")
    p = load_params(table1_path)
    res = simulate_nonlinear(p, sliding=False)  # default 60 s (~0.4 s)
    assert res["available"]
    # Fig. 5a: about 0.7 rad without sliding, below pi/4; with sliding 0.0143 rad, so
    # 0.5 separates the two runs by a factor of 35 either way
    assert 0.5 < res["amplitude_rad"] < math.pi / 4
    # nothing slides: the slip power is exactly zero, not small
    assert res["mean_slip_power_w"] == 0.0


def test_narrow_brush_windows_at_table1_are_found(table1_path):
    """The brush at Table 1 is unstable in four windows below 0.11 m/s, the first only
    0.0007 m/s wide (0.0217-0.0224 m/s), which a 300-point count scan misses; the
    crossing candidates (D-subdivision up to the root radius) find all of them.  Checked
    independently: certified counts inside each window > 0, just outside 0."""
    from towedwheel.tyres.benchmark import _speeds
    p = load_params(table1_path)
    d = to_dimensionless(p)
    cfg = BenchmarkConfig()
    r = _speeds("brush", p, d, cfg)
    ranges = r["unstable_speed_ranges_m_s"]
    assert len(ranges) == 4
    (lo, hi) = ranges[0]
    assert abs(lo - 0.02171) < 5e-5 and abs(hi - 0.02241) < 5e-5
    vfac = 2 * p.a * p.omega_n
    for lo, hi in ranges:
        w = hi - lo
        for v, stable in ((lo - 0.05 * w, True), (0.5 * (lo + hi), False), (hi + 0.05 * w, True)):
            n = analysis.n_unstable("brush", v / vfac, d.L, d.Sigma, d.zeta, d.B)
            assert (n == 0) == stable, (v, n)


def test_matched_brush_has_the_strings_cornering_stiffness(table2_path):
    """brush_matched: k_b = (1 + Sigma)^2 k, so C_alpha = 2 k_b a^2 = 2 k (a + sigma)^2;
    at the rig (l = 0.3 m) its island moves to 0.54-0.68 m/s, near the string's
    0.44-0.76 m/s (the unmatched brush: 0.127-0.159 m/s)."""
    from towedwheel.tyres import MODELS
    from towedwheel.tyres.base import cornering_stiffness
    from towedwheel.tyres.benchmark import _speeds
    p = load_params(table2_path)
    bm = MODELS["brush_matched"](p)
    assert cornering_stiffness(bm.wheel) == pytest.approx(cornering_stiffness(p), rel=1e-14)
    br = MODELS["brush"](p)
    assert cornering_stiffness(br.wheel) == pytest.approx(
        cornering_stiffness(p) * p.a ** 2 / (p.a + p.sigma) ** 2, rel=1e-14)
    d = to_dimensionless(p)
    rm = _speeds("brush_matched", p, d, BenchmarkConfig())["unstable_speed_ranges_m_s"]
    assert [round(x, 3) for x in rm[-1]] == [0.542, 0.683]
    rb = _speeds("brush", p, d, BenchmarkConfig())["unstable_speed_ranges_m_s"]
    assert [round(x, 3) for x in rb[0]] == [0.127, 0.159]


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_unstable_ranges_and_probe_speed_of_a_known_growth_curve(sign):
    """pipeline.unstable_ranges and probe_speed on a growth rate with known roots,
    g(v) = -sign (v - 0.2)(v - 0.5)(v - 0.9) on (0, 1.2]: unstable from v = 0 (sign 1)
    or up to the end of the line (sign -1).  The ranges from the stability changes
    (v, to_unstable) must be where g > 0 on a fine grid (0.001 m/s: its spacing); the
    nonlinear run's speed, the set's v (0.3 or 0.7 m/s) being stable, is the middle of the first
    unstable range (equidistant from its ends; 1e-12: rounding), where g > 0; a set's v that is
    unstable is kept."""
    from towedwheel.tyres.pipeline import probe_speed, unstable_ranges

    def g(v):
        return -sign * (v - 0.2) * (v - 0.5) * (v - 0.9)
    roots, end = (0.2, 0.5, 0.9), 1.2
    changes = [(r, bool(g(r + 1e-9) > 0)) for r in roots]
    ranges = unstable_ranges(changes, bool(g(1e-9) > 0), end)
    grid = np.arange(0.0005, end, 0.001)
    inside = np.zeros(grid.size, bool)
    for lo, hi in ranges:
        inside |= (grid > lo) & (grid < hi)
    assert np.array_equal(inside, g(grid) > 0), ranges
    v_set = 0.3 if sign > 0 else 0.7      # stable there: g(0.3) < 0 (sign 1), g(0.7) < 0
    assert g(v_set) < 0
    for n in (0, None):
        r = {"n_unstable": n, "growth_rate_per_s": g(v_set), "v_m_s": v_set,
             "unstable_speed_ranges_m_s": ranges}
        v = probe_speed(r)
        lo, hi = ranges[0]
        assert g(v) > 0 and v - lo == pytest.approx(hi - v, rel=1e-12), (v, ranges)
    assert probe_speed({"n_unstable": 1, "growth_rate_per_s": -1.0, "v_m_s": 0.25,
                        "unstable_speed_ranges_m_s": ranges}) == 0.25
    assert probe_speed({"n_unstable": None, "growth_rate_per_s": 0.1, "v_m_s": 0.25,
                        "unstable_speed_ranges_m_s": ranges}) == 0.25


def test_chart_data_of_the_exact_string_are_eq14_at_each_v_and_l(table2_path):
    """The benchmark's chart data of the exact string (``_along_v``, ``_vl_counts``)
    against eq. (14) itself (towedwheel.linear, not the tyre models' characteristic
    functions), each point at the rig with its own v and l (to_dimensionless): along v,
    the rightmost root's Re in 1/s and Im in Hz (lambda v/(2a), over 2 pi); in the (v, l)
    plane each cell's count is n_unstable there.  rel 1e-9: both polish the same root of
    the same function to ~1e-13; the counts are certified integers.  The grid's l from
    0.1 to 0.6 m crosses the rig's island, so that the counts vary with l."""
    p = load_params(table2_path)
    cfg = BenchmarkConfig(n_v_plot=4, vl_grid=(6, 5), v_sweep_max=1.5, l_max=0.6)
    d = to_dimensionless(p)
    a = benchmark._along_v("stretched_string", p, d, cfg)
    assert not a["missing"]
    for v, re_, f in zip(a["v"], a["re_per_s"], a["f_hz"]):
        lam = linear_rightmost(to_dimensionless(p.replace(v=float(v)))).rightmost
        assert re_ == pytest.approx(lam.real * v / (2 * p.a), rel=1e-9, abs=1e-12), v
        assert f == pytest.approx(lam.imag * v / (2 * p.a) / (2 * np.pi), rel=1e-9), v
    vl = benchmark._vl_counts("stretched_string", p, cfg, None)
    want = np.array([[linear_n_unstable(to_dimensionless(p.replace(v=float(v), l=float(l))))
                      for v in vl["v"]] for l in vl["l"]])
    assert len(set(want.ravel())) > 1        # the grid sees more than one domain
    assert np.array_equal(vl["counts"], want), (vl["counts"], want)


def test_limit_cycle_of_a_known_sinusoid():
    """caster.limit_cycle (the nonlinear columns of the benchmark and the harness) on
    psi = 0.02 + 0.013 sin(2 pi 1.7 t + 0.3), P_slip = 4 + cos(2 pi 1.7 t) over the last
    5 s of 20 s sampled at 1 ms: amplitude 0.013 rad (half the peak-to-peak), 1.7 Hz
    (two crossings of the mean per period), mean slip power 4 W.  Tolerances: 1e-5 rad,
    the sampled peak (at most 0.013 (1 - cos(2 pi 1.7 * 5e-4)) = 1e-6; measured 6e-10);
    1e-3 relative, the crossing times rounded to the sample before (1 ms over 8 periods;
    measured 2.5e-5); 2e-3 W, the cosine's mean over the window (8.5 periods from
    t = 15 s: 0 exactly, plus the rectangle rule's rounding; measured 0)."""
    from types import SimpleNamespace

    from towedwheel.tyres.caster import limit_cycle
    t = np.arange(0.0, 20.0 + 5e-4, 1e-3)
    w = 2 * np.pi * 1.7
    r = SimpleNamespace(t=t, psi=0.02 + 0.013 * np.sin(w * t + 0.3),
                        P_slip=4.0 + np.cos(w * t))
    lc = limit_cycle(r, window=5.0)
    assert lc["amplitude_rad"] == pytest.approx(0.013, abs=1e-5)
    assert lc["frequency_hz"] == pytest.approx(1.7, rel=1e-3)
    assert lc["mean_slip_power_w"] == pytest.approx(4.0, abs=2e-3)
    assert lc["window_s"] == 5.0


@pytest.mark.parametrize("kw, needle", [
    (dict(n_V=0, n_L=0), r"grid \(n_V, n_L\) = \(0, 0\) .* \[1, 1000\]"),
    (dict(n_V=-1), r"grid \(n_V, n_L\) = \(-1, 32\)"),
    (dict(vl_grid=(0, 5)), r"vl_grid = \(0, 5\)"),
    (dict(workers=0), r"'workers' = 0 .* \[1, 256\]"),
    (dict(workers=-5), r"'workers' = -5"),
    (dict(string_nonlinear_t_end=float("nan")), "'string_nonlinear_t_end' = nan is not "
                                                "finite"),
    (dict(string_nonlinear_t_end=-5.0), "'string_nonlinear_t_end' = -5 is out of range"),
])
def test_benchmark_config_refuses_grids_workers_and_times_out_of_range(kw, needle):
    """probe20d: a grid of 0 was a ZeroDivisionError, --workers -5 ran and the report
    said '-5 worker(s)', a NaN or negative time of the nonlinear string was taken."""
    from towedwheel.params import ParameterError
    with pytest.raises(ParameterError, match=needle):
        BenchmarkConfig(**kw)


def test_cli_refuses_two_params_files_of_one_name(tmp_path, capsys, table1_path):
    """Each row is named by its --params file's stem: two files of the same stem (in two
    folders) would be two sets of one name, the second's rows replacing the first's.
    Refused in one line naming it (exit 2), before any work (no benchmark.json)."""
    import shutil
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        shutil.copy(table1_path, tmp_path / d / "x.toml")
    rc = main(["benchmark-tyres", "--out", str(tmp_path / "o"),
               "--params", str(tmp_path / "a" / "x.toml"),
               "--params", str(tmp_path / "b" / "x.toml"), "--models", "pacejka_relaxation",
               "--grid", "2", "2", "--no-progress", "--string-nonlinear-t-end", "0"])
    err = capsys.readouterr().err
    assert rc == 2 and "a second set named 'x'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "benchmark.json").exists()


def test_the_brush_rows_c_alpha_share_is_in_percent(small_run, table2_path):
    """mut22d: the rig's statement says of the brush row '[not comparable as printed: its
    C_alpha is X % of the string's]'.  The brush is the string's bristles without the
    tails (sigma = 0, the table's mapping note): C_alpha = 2 k a^2 against the string's
    2 k (a + sigma)^2, so X = 100 (a / (a + sigma))^2 = 5.4 at the rig of Table 2 (a =
    0.0395 m, sigma = 0.130 m); printed to one decimal (0.05: its rounding)."""
    rows, out, _, _ = small_run
    md = (out / "benchmark.md").read_text()
    r = next(r for r in rows if r["params"] == "table2" and r["model"] == "brush")
    line = next(ln for ln in md.splitlines() if ln.startswith(f"- {r['label']}"))
    got = float(re.search(r"its C_alpha is (\d+\.\d) % of the string's", line).group(1))
    p = load_params(table2_path)
    assert got == pytest.approx(100.0 * (p.a / (p.a + p.sigma)) ** 2, abs=0.05)


def test_a_line_unstable_throughout_is_one_range_to_its_end():
    """mut22d: unstable_ranges of a line with no stability change: unstable from v = 0
    (unstable_first) to the end of the sweep, one range [0, end] (the docstring: 'unstable
    from 0 if unstable_first, up to end if unstable at the end'); stable throughout, none.
    Exact (no arithmetic)."""
    from towedwheel.tyres.pipeline import unstable_ranges
    assert unstable_ranges([], True, 1.2) == [[0.0, 1.2]]
    assert unstable_ranges([], False, 1.2) == []
    assert unstable_ranges([(0.4, False), (0.7, True)], True, 1.2) == [[0.0, 0.4],
                                                                        [0.7, 1.2]]


@pytest.mark.parametrize("ratio, decays", [(5e-3, False), (5e-4, True)])
def test_settled_decays_below_a_thousandth_of_the_kick(ratio, decays):
    """mut22d: caster.settled says a kicked run 'decays' when its final amplitude (the
    last w = min(5 s, t_end/4)) is below 1e-3 of its initial one (largest |psi| over the
    first w).  A made-up run psi = A(t) sin(2 pi 2 t) sampled at 1 ms over 40 s (w = 5 s),
    A = 0.1 rad up to 20 s and 0.1 ratio after: the initial amplitude is 0.1 (a crest at
    t = 0.125 s, a sample), the final one 0.1 ratio (1e-9: the crests are samples), so
    5e-3 of the kick does not decay and 5e-4 does."""
    from types import SimpleNamespace

    from towedwheel.tyres.caster import settled
    t = np.arange(0, 40001) * 1e-3
    psi = np.where(t <= 20.0, 0.1, 0.1 * ratio) * np.sin(2 * np.pi * 2.0 * t)
    lc = settled(SimpleNamespace(t=t, psi=psi, P_slip=np.zeros_like(t)), 40.0)
    assert lc["initial_amplitude_rad"] == pytest.approx(0.1, rel=1e-9)
    assert lc["amplitude_rad"] == pytest.approx(0.1 * ratio, rel=1e-9)
    assert lc["decays"] is decays
