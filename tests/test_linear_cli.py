"""The linear-analysis CLI: JSON output, errors as one line with exit 2, files written."""

import json
import subprocess
import sys

import pytest

from towedwheel.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "towedwheel.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_roots_json_dimensionless(capsys):
    assert main(["roots", "--V", "0.3", "--L", "5", "--Sigma", "2", "--zeta", "0.01",
                 "--B", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_unstable"] == 2
    re, im = out["rightmost"]
    assert re > 0 and im > 0
    assert all(len(r) == 2 for r in out["roots"])
    assert out["roots"][0] == [re, im]


def test_roots_json_dimensional(capsys, table2_path):
    assert main(["roots", "--params", str(table2_path), "--set", "v=0.6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_unstable"] == 2
    # frequency of the unstable pair close to the rig's natural frequency (3.76 Hz)
    assert out["frequency_hz"][0] == pytest.approx(out["f_n_hz"], rel=0.05)


def test_roots_text(capsys, table1_path):
    assert main(["roots", "--params", str(table1_path)]) == 0
    text = capsys.readouterr().out
    assert "n_unstable = 2" in text and "f [Hz]" in text


@pytest.mark.parametrize("args,needle", [
    (["roots", "--V", "-0.3", "--L", "5"], "'V'"),
    (["roots", "--params", "scenarios/params/table1_point_M.toml", "--set", "k=0"], "'k'"),
    (["roots", "--params", "scenarios/params/table1_point_M.toml", "--set", "mu_d=2"], "'mu_d'"),
    (["roots", "--params", "scenarios/params/table1_point_M.toml", "--set", "v=0"], "'v'"),
    (["roots", "--params", "scenarios/params/table1_point_M.toml", "--set", "sigmaa=1"],
     "'sigmaa'"),
    (["roots", "--V", "nan", "--L", "5"], "not finite"),
])
def test_bad_input_one_line_exit_2(args, needle):
    r = run(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]
    assert any(w in lines[0] for w in ("range", "finite", "valid names"))
    assert "Traceback" not in r.stderr


def test_chart_custom_writes_png_and_csv(tmp_path):
    assert main(["chart", "--figure", "custom", "--Sigma", "2", "--zeta", "0.01",
                 "--V-max", "0.6", "--L-max", "30", "--grid", "16", "14",
                 "--out", str(tmp_path)]) == 0
    png = tmp_path / "custom.png"
    assert png.stat().st_size > 10_000
    rows = (tmp_path / "custom_hopf.csv").read_text().splitlines()
    assert rows[0] == "omega,V,L" and len(rows) > 100


@pytest.mark.parametrize("figure, extra, flag", [
    ("fig2", ["--Sigma", "2"], "--Sigma"),          # at its default value: still refused
    ("fig3", ["--L-max", "50"], "--L-max"),
    ("fig4", ["--l-max", "0.5"], "--l-max"),
    ("fig8a", ["--omega-max", "10"], "--omega-max"),
    ("fig8b", ["--workers", "1"], "--workers"),
    ("fig8b", ["--l-max", "2"], "--l-max"),
    ("custom", ["--v-max", "1.2"], "--v-max"),
])
def test_chart_refuses_an_option_the_figure_does_not_use(tmp_path, capsys, figure, extra,
                                                         flag):
    """probe21b: each preset fixes its point and view, fig8b has no grid and no workers:
    such an option was ignored without a word (--figure fig2 --Sigma 1 drew Sigma = 0).
    Now one line naming the option and the figures it applies to, exit 2, nothing
    written."""
    out = tmp_path / "o"
    assert main(["chart", "--figure", figure, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"towedwheel: error: {flag} applies to "
                                               "--figure ")
    assert f"not to --figure {figure}" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("figure", ["fig2", "fig3", "fig4", "custom"])
def test_chart_params_on_a_dimensionless_chart_names_what_that_chart_takes(tmp_path, capsys,
                                                                           figure):
    """--set (or --params) with a (V, L) chart: one line, exit 2, nothing written, and the
    way to another point that this chart takes: --Sigma, --zeta, --B for custom; for a
    preset (which refuses them: test above) --figure custom.  Noticed by the mut21d
    helper: the message offered --Sigma, --zeta, --B to fig2, fig3 and fig4 as well."""
    out = tmp_path / "o"
    assert main(["chart", "--figure", figure, "--set", "l=0.3", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"not to --figure {figure}" in err[0], err
    if figure == "custom":
        assert err[0].endswith("(dimensionless: --Sigma, --zeta, --B)"), err[0]
    else:
        assert "--figure custom with --Sigma, --zeta, --B" in err[0], err[0]
    assert not out.exists()


def test_chart_fig8b(tmp_path, table2_path):
    assert main(["chart", "--figure", "fig8b", "--params", str(table2_path), "--v-max", "1.0",
                 "--out", str(tmp_path)]) == 0
    lines = (tmp_path / "fig8b_rightmost.csv").read_text().splitlines()[1:]
    unstable = [float(l.split(",")[0]) for l in lines if int(l.split(",")[-1]) > 0]
    assert 0.43 <= min(unstable) <= 0.46 and 0.73 <= max(unstable) <= 0.76


@pytest.mark.parametrize("figure, extra", [("fig8b", []), ("custom", ["--grid", "4", "4",
                                                                     "--L-max", "20"])])
def test_chart_progress_line_per_chart(tmp_path, capsys, figure, extra):
    """probe21b: --progress (the default) promises 'a line on stderr per panel or chart';
    fig8b printed none. Each figure's chart says what it computes, once; --no-progress
    silences it."""
    assert main(["chart", "--figure", figure, *extra, "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"chart {figure}: "), err
    assert main(["chart", "--figure", figure, *extra, "--no-progress", "--out",
                 str(tmp_path)]) == 0
    assert capsys.readouterr().err == ""


def test_chart_fig8b_title_gives_the_point_and_fits(tmp_path, table2_path, monkeypatch):
    """probe21b: fig8b.png's title ran past the right edge (cut after 'J_A = 3.6132 kg
    m^2') and left b and b_t out; now every parameter of (14), inside the figure."""
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    assert main(["chart", "--figure", "fig8b", "--params", str(table2_path), "--v-max", "1.0",
                 "--no-progress", "--out", str(tmp_path)]) == 0
    (saved,) = figs
    title = saved.fig.axes[0].title.get_text()
    for part in ("l = 0.3 m", "a = 0.0395 m", "sigma = 0.13 m", "k = 62600 N/m^2",
                 "b = 19 N s/m^2", "J_A = 3.6132 kg m^2", "b_t = 0.61 N m s/rad"):
        assert part in title, (part, title)
    assert saved.inside, saved.outside


@pytest.mark.parametrize("argv", [
    ["--figure", "custom", "--V-max", "0.5", "--L-max", "20", "--grid", "4", "4"],
    ["--figure", "fig8b", "--v-max", "1.0"],
])
def test_chart_files_are_the_ones_docs_cli_names(tmp_path, argv):
    """probe21b: docs/cli.md said every chart writes FIGURE_hopf.csv and FIGURE_counts.csv
    ("omega, V, L"); fig8b writes fig8b_rightmost.csv alone and fig8a no counts. Every
    file written and every column of its header is named in docs/cli.md now."""
    from pathlib import Path
    assert main(["chart", *argv, "--no-progress", "--out", str(tmp_path)]) == 0
    doc = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    para = doc[doc.index("`chart` writes"):doc.index("Its values are checked")]
    fig = argv[1]
    for f in sorted(tmp_path.glob("*.csv")):
        generic = "*" + f.name[len(fig):]
        assert f"`{f.name}`" in para or f"`{generic}`" in para, f.name
        for col in f.read_text().splitlines()[0].split(","):
            assert f"`{col}`" in para, (f.name, col)


def test_chart_counts_lie_inside_the_frame(tmp_path, monkeypatch):
    """probe21b: fig8a.png's circled count on the grid's first row (l = 0.01 m, the axis'
    edge) was cut in half by the frame. Every circled count is inside the axes now."""
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    assert main(["chart", "--figure", "fig8a", "--grid", "8", "8", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    (saved,) = figs
    ax = saved.fig.axes[0]
    frame = ax.get_window_extent()
    counts = [t for t in ax.texts if t.get_text().isdigit()]
    assert counts
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "l = 0.3 m: the rig's speed sweeps (Figs. 8b-e)" in legend      # the rig's
    for t in counts:
        b = t.get_window_extent()            # the digit (its circle: a few px more)
        assert (frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0
                and b.y1 <= frame.y1), (t.get_text(), t.xy)


def test_fig8a_draws_the_rigs_sweep_line_for_the_rig_only(tmp_path, monkeypatch):
    """probe21b: fig8a.png drew "l = 0.3 m: the rig's speed sweeps (Figs. 8b-e)" for every
    --params (a caravan's chart too); now for the rig of Table 2 only."""
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    assert main(["chart", "--figure", "fig8a", "--params", "caravan_25ms", "--grid", "4",
                 "4", "--no-progress", "--out", str(tmp_path)]) == 0
    legend = [t.get_text() for t in figs[0].fig.axes[0].get_legend().get_texts()]
    assert not any("speed sweeps" in t for t in legend), legend


def test_vcr(capsys):
    assert main(["vcr", "--sigma-max", "50", "--n", "6"]) == 0
    out = capsys.readouterr().out
    assert "V_cr" in out and "0.159155" in out


def test_vcr_png_title_gives_the_point(tmp_path, monkeypatch):
    """probe21b: vcr.png had no title: nothing said that the curve is the undamped
    long-caster limit (L -> inf, zeta = 0; B drops out). Now its title says so."""
    from _figures import saved_figures
    figs = saved_figures(monkeypatch)
    assert main(["vcr", "--n", "4", "--out", str(tmp_path)]) == 0
    (saved,) = figs
    title = saved.fig.axes[0].title.get_text()
    assert "L -> inf" in title and "zeta = 0" in title and "B" in title
    assert saved.inside, saved.outside
    assert saved.fig.axes[0].get_legend() is not None


def test_dimensional_charts_default_to_the_rig(table2_path):
    """fig8a and fig8b are the paper's rig charts: without --params they use Table 2
    (they used point M's wheel, titled a rig chart), --set applies to it."""
    from towedwheel.cli import build_parser
    from towedwheel.linear.cli import _rig_params
    from towedwheel.params import load_params
    args = build_parser().parse_args(["chart", "--figure", "fig8a"])
    assert _rig_params(args) == load_params(table2_path)
    args = build_parser().parse_args(["chart", "--figure", "fig8b", "--set", "l=0.25"])
    assert _rig_params(args) == load_params(table2_path).replace(l=0.25)


def test_roots_json_dimensional_units(capsys, table2_path):
    """The dimensional fields of `roots --json` from the dimensionless roots by the time
    scale of eq. (10), T = 2a/v, written out here from the parameter file: growth rate
    Re lambda v/(2a) in 1/s, frequency Im lambda v/(2a)/(2 pi) in Hz, omega/omega_n the
    frequency over f_n, and omega_n of eq. (8) by hand.  rel 1e-12: the same products in
    another order."""
    import math

    from towedwheel.params import load_params
    p = load_params(table2_path)
    assert main(["roots", "--params", str(table2_path), "--set", "v=0.6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ts = 0.6 / (2.0 * p.a)
    wn = math.sqrt(2.0 * p.k / p.J_A * (p.a * (p.l ** 2 + p.a ** 2 / 3.0)
                                        + p.sigma * (p.l ** 2 + p.a ** 2 + p.a * p.sigma)))
    assert out["omega_n_rad_s"] == pytest.approx(wn, rel=1e-12)
    assert out["f_n_hz"] == pytest.approx(wn / (2.0 * math.pi), rel=1e-12)
    assert len(out["roots"]) >= 2
    for (re, im), g, f, r in zip(out["roots"], out["growth_rate_per_s"],
                                 out["frequency_hz"], out["omega_over_omega_n"]):
        assert g == pytest.approx(re * ts, rel=1e-12, abs=1e-300)
        assert f == pytest.approx(im * ts / (2.0 * math.pi), rel=1e-12, abs=1e-300)
        assert r == pytest.approx(2.0 * math.pi * f / wn, rel=1e-12, abs=1e-300)


def test_roots_listing_keeps_a_real_rightmost_root(capsys):
    """A pushed wheel (V = 0.3, L = -0.7, Sigma = 2, zeta = 0.01, B = 0): its rightmost
    root is real (the static divergence).  The listing holds the roots of the upper half
    plane with the real axis: the first is the rightmost, and its roots with Re > 0 (a
    complex one counted twice, with its conjugate; a real one once) are the certified
    n_unstable of the argument principle.  1e-12: the listing's own threshold of a real
    root's imaginary part."""
    assert main(["roots", "--V", "0.3", "--L", "-0.7", "--Sigma", "2", "--zeta", "0.01",
                 "--B", "0", "--count", "6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    re, im = out["rightmost"]
    assert re > 0 and abs(im) <= 1e-12
    assert out["roots"][0] == [re, abs(im)]
    unstable = sum(1 if w <= 1e-12 else 2 for r, w in out["roots"] if r > 0)
    assert unstable == out["n_unstable"] == 1


def test_given_records_every_option_taken(tmp_path, capsys):
    """mut21d: cli_common.Given records each option given, not only the last one: --Sigma
    before --grid with the fig2 preset is refused as when it comes alone (docs/cli.md: the
    presets fig2, fig3, fig4 take none of custom's point and view; --grid they take)."""
    import argparse
    from towedwheel.cli_common import Given
    p = argparse.ArgumentParser()
    p.add_argument("--first", type=float, action=Given)
    p.add_argument("--second-one", type=float, action=Given)
    p.add_argument("--third", type=float, action=Given)
    assert p.parse_args(["--first", "1", "--second-one", "2"])._given == {"first",
                                                                           "second_one"}
    assert not hasattr(p.parse_args([]), "_given")
    out = tmp_path / "o"
    assert main(["chart", "--figure", "fig2", "--Sigma", "1", "--grid", "4", "4",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["towedwheel: error: --Sigma applies to --figure custom, not to --figure "
                   "fig2"]
    assert not out.exists()


@pytest.mark.parametrize("flag, extra", [("--grid", ["4", "4"]), ("--workers", ["2"])])
def test_chart_fig8b_refusal_names_every_figure_with_a_grid(tmp_path, capsys, flag, extra):
    """mut21d: docs/cli.md: fig8b has no grid of counts (no --grid, no --workers); every
    other figure has one (custom, the presets fig2, fig3, fig4 and fig8a take --grid and
    --workers). fig8b's refusal names those five figures, in the choices' order."""
    out = tmp_path / "o"
    assert main(["chart", "--figure", "fig8b", flag, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"towedwheel: error: {flag} applies to --figure custom, fig2, fig3, fig4, "
                   f"fig8a, not to --figure fig8b"]


def test_chart_fig8a_refuses_set_of_its_speed_axis(tmp_path, capsys):
    """mut21d: docs/cli.md: --set of a parameter the command sets itself is refused:
    chart fig8a's v and l (its axes). The test of the bad arguments sets l; v too."""
    out = tmp_path / "o"
    assert main(["chart", "--figure", "fig8a", "--grid", "4", "4", "--set", "v=0.5",
                 "--no-progress", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["towedwheel: error: --set v=0.5: fig8a's x axis is v (--v-max), so --set "
                   "v would do nothing"]
    assert not out.exists()


@pytest.mark.parametrize("i, j", [(0, 0), (0, 7), (7, 0), (7, 7), (7, 3), (3, 7)])
def test_a_count_on_any_edge_of_the_grid_lies_inside_the_frame(i, j):
    """mut21d: a circled count on the grid's edge row or column is drawn inside the frame
    (probe21b moved fig8a's bottom row, l = l_min, inside): every edge and corner, the top
    row (l = l_max) and the right column (v = v_max) too. One count on an 8 x 8 grid whose
    ends are the axes' limits: its digit's box lies within the axes' box."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from towedwheel.plotting.charts import _labels
    fig, ax = plt.subplots(figsize=(4.0, 3.0))
    xs, ys = np.linspace(0.1, 1.0, 8), np.linspace(0.01, 1.0, 8)
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    _labels(ax, [(i, j, 3)], xs, ys)
    fig.canvas.draw()
    (t,) = ax.texts
    frame, b = ax.get_window_extent(), t.get_window_extent()
    plt.close(fig)
    assert (frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0
            and b.y1 <= frame.y1), (i, j, b, frame)


def test_roots_exit_statuses_are_the_ones_docs_cli_gives(capsys):
    """probe22a: `roots` at a point on a stability boundary exits with status 3, which
    docs/cli.md did not give ("reported as such"); it gives 3, 1 and 2 now, each
    checked here against the command."""
    import re
    from pathlib import Path
    doc = " ".join((Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
                   .split())
    para = doc[doc.index("How the count is certified"):doc.index("`chart` writes")]
    m = re.search(r"`(--L [^`]+)`: L = 1 \+ Sigma undamped\) is reported as such in one "
                  r"line, exit status (\d)", para)
    assert m, "docs/cli.md: the boundary point and its exit status"
    assert main(["roots", *m.group(1).split()]) == int(m.group(2)) == 3
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "stability boundary" in err
    # exit 1 of a refused listing: test_roots.py, test_a_listing_beyond_the_collocation_cap
    assert "exit status 1" in para and "exit status 2" in para


def _rows(path):
    import csv
    with path.open() as fh:
        r = list(csv.reader(fh))
    return r[0], [[float(x) for x in row] for row in r[1:]]


def test_chart_fig8a_files_hold_what_their_headers_say(tmp_path, table2_path):
    """mut22a: fig8a_hopf.csv (v_m_s, l_m, omega, f_hz) and fig8a_estimate_eq17.csv
    (l_m, v_lo_m_s, v_hi_m_s) checked by value, not only by header.  Each Hopf row is a
    root of (14) on the imaginary axis at its own point: D(i omega) = 0 at
    to_dimensionless(rig at v, l) (charfun's D, not the D-subdivision's quadratic in V
    that found it), to 1e-6 of the sum of the moduli of D's terms (_D_scale; the
    crossing is kept when |Im V| < 1e-7 (1 + |V|)); its f_hz is the dimensional frequency
    omega v/(2a)/(2 pi) (1e-12: one product).  Each estimate row is eq. (17) at its l:
    v_lo = a omega_n(l)/pi, v_hi = 2 v_lo (1e-12)."""
    import math

    import numpy as np

    from towedwheel.linear.charfun import D, coefficients
    from towedwheel.linear.roots import _D_scale
    from towedwheel.params import load_params, natural_frequency, to_dimensionless
    base = load_params(table2_path)
    assert main(["chart", "--figure", "fig8a", "--params", str(table2_path), "--grid", "4",
                 "4", "--v-max", "1.0", "--l-max", "0.6", "--no-progress", "--out",
                 str(tmp_path)]) == 0
    head, rows = _rows(tmp_path / "fig8a_hopf.csv")
    assert head == ["v_m_s", "l_m", "omega", "f_hz"] and len(rows) > 50
    for v, l, w, f in rows[:: max(1, len(rows) // 40)]:
        d = to_dimensionless(base.replace(v=v, l=l))
        c = coefficients(d)
        assert abs(D(1j * w, d)) < 1e-6 * float(_D_scale(c, 0.0, np.array(w))), (v, l, w)
        assert f == pytest.approx(w * v / (2 * base.a) / (2 * math.pi), rel=1e-12)
    head, rows = _rows(tmp_path / "fig8a_estimate_eq17.csv")
    assert head == ["l_m", "v_lo_m_s", "v_hi_m_s"] and rows
    for l, lo, hi in rows:
        wn = natural_frequency(base.replace(l=l))
        assert lo == pytest.approx(base.a * wn / math.pi, rel=1e-12)
        assert hi == pytest.approx(2 * lo, rel=1e-12)


def test_chart_counts_file_holds_the_certified_count_at_each_point(tmp_path):
    """mut22a: FIGURE_counts.csv (V, L, n_unstable) checked by value: each row's V and L
    lie on the chart (0 < V <= V_max, L_min <= L <= L_max) and its n_unstable is the
    certified count at (V, L) recomputed (exact: the same argument principle, an
    integer), so a row with V and L swapped or a count of another cell fails."""
    from towedwheel.linear.roots import n_unstable
    from towedwheel.params import DimensionlessParams as P
    assert main(["chart", "--figure", "custom", "--Sigma", "2", "--zeta", "0.01", "--V-max",
                 "0.5", "--L-max", "20", "--grid", "4", "4", "--no-progress", "--out",
                 str(tmp_path)]) == 0
    head, rows = _rows(tmp_path / "custom_counts.csv")
    assert head == ["V", "L", "n_unstable"] and len(rows) == 16
    for V, L, n in rows:
        assert 0 < V <= 0.5 and -1.0 <= L <= 20.0, (V, L)
        assert n == n_unstable(P(V=V, L=L, Sigma=2.0, zeta=0.01, B=0.0)), (V, L)
