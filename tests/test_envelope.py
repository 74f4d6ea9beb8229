"""The parameter envelope beyond the paper's two points (issue 18, item 5).

The scenario ``envelope`` (towedwheel.scenarios.envelope) on Table 1, Table 2 at
0.6 m/s, a caravan at 25 m/s, a light-aircraft nose gear at 20 m/s and a wheelchair
castor at 2 m/s, all at the library's defaults: the linear analysis (14) against a
small-disturbance run without sliding, a sliding run against its converged value
(Richardson), the error estimate, the energy residual.  The bands are next to each assertion, with the measured values.
"""

from __future__ import annotations

import json

import pytest

from towedwheel.scenarios import run_scenario
from towedwheel.scenarios.envelope import POINTS


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    """The scenario's run.  Its rows (check_point of each set, independent of one
    another) are computed first in two spawned processes, with the scenario file's
    settings; the scenario then runs with check_point answering from them, so that
    its loop, its JSON and its table are the ones tested.  Measured against the
    scenario run in one process: envelope.json and envelope.md equal in every value but
    the wall-clock ones (the real-time factor); the fixture 16.4 s instead of 22.1 s."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from towedwheel.scenarios import envelope, load_scenario, scenario_file
    settings = load_scenario(scenario_file("envelope")).settings
    names = list(POINTS)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        done = dict(zip(names, pool.map(envelope.check_point, names,
                                        [settings] * len(names))))

    def check_point(name, s=None):
        assert s == settings, s          # the run's settings are the ones computed with
        return done.pop(name)

    out = tmp_path_factory.mktemp("envelope")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(envelope, "check_point", check_point)
        run_scenario("envelope", out)
    assert not done                      # every set's row went into the scenario's output
    assert (out / "envelope.md").read_text().count("\n") == len(POINTS) + 2
    return {r["set"]: r for r in json.loads((out / "envelope.json").read_text())}


def test_every_set_is_checked(rows):
    assert set(rows) == set(POINTS) and len(POINTS) >= 5


@pytest.mark.parametrize("name", sorted(POINTS))
def test_linear_analysis_against_the_solver_without_sliding(rows, name):
    r = rows[name]
    assert r["nonlinear_small"]["fit_r2"] > 0.9999          # one clean exponential mode
    # growth rate: the mesh error of n = 150 (measured 2.6e-7 .. 5.3e-4, the castor's
    # the largest: its delay 2a/v is 12 ms, 1.5 periods); frequency likewise (2e-7 ..
    # 3.1e-5)
    assert r["growth_rate_rel_error"] < 2e-3
    assert r["frequency_rel_error"] < 2e-4
    # the errors are relative to the linear analysis's values (eq. (14) the reference),
    # from the row's own numbers (1e-12: round-off)
    lin, fit = r["linear"], r["nonlinear_small"]
    for k, err in (("growth_rate_per_s", "growth_rate_rel_error"),
                   ("frequency_hz", "frequency_rel_error")):
        assert r[err] == pytest.approx(abs(fit[k] - lin[k]) / abs(lin[k]), rel=1e-12), k


@pytest.mark.parametrize("name", sorted(POINTS))
def test_sliding_run_at_the_defaults_within_2_percent_of_the_converged_value(rows, name):
    """The default run (the mesh-and-step rule) against the Richardson limit of the mesh
    and step refined by 2 and 4 together.  Measured (twelfth session): amplitude -0.59 ..
    +0.17 %, slip power -1.61 .. +0.30 %; the rig's reference is uncertain by 0.74 % in
    slip power (its three levels do not converge monotonically: the stick-slip decisions
    jitter at the 1 % level; the reference is then its finest level, richardson_limit):
    band 2 % plus the reference's uncertainty."""
    r = rows[name]
    unc = r["sliding"]["converged_uncertainty"]
    assert abs(r["amplitude_rel_diff"]) < 0.02 + unc["amplitude_rel"]
    assert abs(r["slip_power_rel_diff"]) < 0.02 + unc["slip_power_rel"]
    assert r["sliding"]["mean_slip_power_w"] > 0              # the runs do slide
    # the error estimate is below the accuracy and silent (measured 0.55 .. 1.06 %; the
    # caravan's the largest, with its low-order allowance K(V = 12) = 1.56)
    assert 0.0 < r["sliding"]["error_estimate"] < 0.02
    assert r["sliding"]["accuracy_warning"] is False
    # the monitor's default tolerance (measured 1e-6 .. 8.5e-4)
    assert r["sliding"]["energy_residual"] < 1e-3


def test_the_rule_picks_mesh_and_step_by_V(rows):
    """97 nodes and 1500 steps per natural period where V < 1 (M, the rig, the castor:
    the step's splitting error against the period limits); where V >> 1 (the caravan at
    V = 12, the nose gear at V = 4.4) 49 nodes (55 at the nose gear, where the period's
    step binds and the Courant floor asks for more) and v dt/(2a) = 0.04, or the period's
    limit where it is shorter."""
    import math
    for name in ("point_M", "rig_0.6", "wheelchair_castor"):
        sl = rows[name]["sliding"]
        T = 2 * math.pi / rows[name]["omega_n_rad_s"]
        assert sl["n"] == 97 and sl["dt_s"] == pytest.approx(T / 1500, rel=1e-12)
    for name in ("caravan", "nose_gear"):
        sl = rows[name]["sliding"]
        T = 2 * math.pi / rows[name]["omega_n_rad_s"]
        # 49 nodes, or the Courant floor's min(1, V/4)/theta (the nose gear: 55)
        assert sl["n"] == (49 if name == "caravan" else 55)
        # v dt/(2a) = Courant/(n - 1), the Courant number v dt/h on h = 2a/(n - 1): 0.04
        # at the caravan; the nose gear's period (0.11 s) binds first (0.028)
        theta = sl["courant"] / (sl["n"] - 1)
        assert min(theta, 0.04) == pytest.approx(0.04 if name == "caravan" else theta)
        assert sl["dt_s"] == pytest.approx(min(T / 1500, sl["dt_s"] * 0.04 / theta),
                                           rel=1e-12)


def test_the_table_writes_each_runs_values_under_their_headers(rows):
    """envelope.md (markdown): every cell under its header, read back against the row's
    own values and an identity between them: the amplitude and the slip power are the
    default run's (not the converged ones), and each "vs converged" cell is 100 (run /
    converged - 1) of the values beside it and in the row."""
    from towedwheel.scenarios.envelope import markdown
    lines = markdown(list(rows.values())).splitlines()
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    ia, ip = head.index("amplitude [rad]"), head.index("slip power [W]")
    assert head[ia + 1] == head[ip + 1] == "vs converged"
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        sl = rows[cells[0]]["sliding"]
        for i, run, conv in ((ia, sl["amplitude_rad"], sl["converged_amplitude_rad"]),
                             (ip, sl["mean_slip_power_w"],
                              sl["converged_mean_slip_power_w"])):
            # 5e-4 relative: the cell's 4 significant digits
            assert float(cells[i]) == pytest.approx(run, rel=5e-4), (cells[0], head[i])
            # 0.006: the percentage's 2 decimals (0.005) and the 4 digits of the values
            assert float(cells[i + 1].rstrip(" %")) == pytest.approx(
                100.0 * (run / conv - 1.0), abs=0.006), (cells[0], head[i])
