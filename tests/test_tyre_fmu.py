"""The TyreModels FMU and the caster-wheel harness for tyre FMUs (issue 6).

The FMU is built once per session into a temporary folder; every harness run is a
caster-wheel simulation through fmpy (0.3-1.5 s each).
"""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import (Logger, assert_init_error, assert_valid, fmu_fixtures,  # noqa: E402
                  set_values)
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.model_description import read_model_description  # noqa: E402
from towedwheel.params import (ParameterError, TowedWheelParams, load_params,  # noqa: E402
                               to_dimensionless)
from towedwheel.tyres import analysis  # noqa: E402
from towedwheel.tyres.base import aligning_stiffness, cornering_stiffness  # noqa: E402
from towedwheel.tyres.benchmark import (  # noqa: E402
    BenchmarkConfig,
    _grid,
    _island,
    _mode_check,
    _speeds,
)
from towedwheel.tyres.harness import FmuTyre, growth  # noqa: E402
from towedwheel.tyres.params import TyreHarnessParams  # noqa: E402

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
TABLE2 = ROOT / "scenarios" / "params" / "table2_rig.toml"
IN = ["u", "v_y", "r", "psi", "y_c", "ydot_c"]


tyre_fmu, tyre_dir = fmu_fixtures("TyreModels", "tyre_fmu", "tyre_dir")


def test_validate(tyre_fmu):
    md = assert_valid(tyre_fmu)
    v = {x.name: x for x in md.modelVariables}
    assert [n for n in v if v[n].causality == "input"] == IN
    assert {n for n in v if v[n].causality == "output"} == {"F_y", "M_z", "P_slip"}
    assert [v[n].unit for n in IN] == ["m/s", "m/s", "rad/s", "rad", "m", "m/s"]
    assert v["F_y"].unit == "N" and v["M_z"].unit == "N m" and v["k"].unit == "N/m^2"
    assert v["model"].type == "String" and v["model"].start == "pacejka_relaxation"
    assert float(v["k"].min) == 1.0                  # k in [1, 1e10] N/m^2 (issue 18)
    assert v["n_delay"].type == "Integer"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.coSimulation.modelIdentifier == "TyreModels"


def _slave(d, start=None, logger=None, name="tyre", init=True):
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(d)
    vr = {x.name: x.valueReference for x in md.modelVariables}
    typ = {x.name: x.type for x in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="TyreModels",
                    instanceName=name)
    fmu.instantiate(callbacks=None if logger is None else logger.cb, loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    set_values(fmu, vr, typ, start or {})
    if init:
        fmu.exitInitializationMode()
    return fmu, vr


@pytest.mark.parametrize("model", ["pacejka_relaxation", "von_schlippe", "stretched_string"])
def test_steady_cornering_and_state_rollback(tyre_dir, model):
    """Held slip angle: F_y -> C_alpha alpha, M_z -> -C_M alpha (the string's, b = 0);
    get/set FMU state reproduces the steps bit for bit; outputs follow the inputs."""
    v, alpha, h = 0.5, 1e-3, 2e-3
    fmu, vr = _slave(tyre_dir, {"model": model, "v": v, "b": 0.0})
    vy = -v * alpha                     # psi = 0: the centre drifts, y_c = vy t
    out = [vr["F_y"], vr["M_z"]]
    for i in range(1500):                                       # 3 s >> sigma/v, 2a/v
        fmu.setReal([vr[n] for n in IN], [v, vy, 0.0, 0.0, vy * (i + 0.5) * h, vy])
        fmu.doStep(i * h, h)
    fmu.setReal([vr["y_c"]], [vy * 1500 * h])   # the inputs at t (feedthrough), not held
    F, M = fmu.getReal(out)
    p = TowedWheelParams(b=0.0, v=v)
    # transients e^{-t v/(a + sigma)} = 3e-6 after 3 s (Pacejka's, the slowest)
    assert F == pytest.approx(cornering_stiffness(p) * alpha, rel=1e-5)
    assert M == pytest.approx(-aligning_stiffness(p) * alpha, rel=1e-5)
    st = fmu.getFMUstate()
    t = 1500 * h

    def steps(n):
        res = []
        for i in range(n):
            fmu.setReal([vr[n_] for n_ in IN], [v, vy, 1e-3 * i, 0.0, vy * (t + i * h), vy])
            fmu.doStep(t + i * h, h)
            res.append(fmu.getReal(out))
        return res

    a = steps(20)
    fmu.setFMUstate(st)
    assert steps(20) == a
    blob = fmu.serializeFMUstate(st)
    fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
    assert steps(20) == a
    # direct feedthrough: a lateral velocity changes F_y at once (damping b = 0 here:
    # only Pacejka's F = c_y y + d_y dy/dt has none; set b > 0 in a fresh instance)
    fmu.freeInstance()
    fmu, vr = _slave(tyre_dir, {"model": model, "v": v})
    fmu.setReal([vr[n] for n in IN], [v, 0.0, 0.0, 0.0, 0.0, 0.0])
    F0 = fmu.getReal([vr["F_y"]])[0]
    fmu.setReal([vr["v_y"]], [-1e-3])
    F1 = fmu.getReal([vr["F_y"]])[0]
    assert F0 == 0.0 and F1 > 0.0                               # b > 0: damping force at once
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("start,needle", [({"model": "magic"}, "'model'"),
                                          ({"model": "von_schlippe", "sigma": 0.0}, "'sigma'"),
                                          ({"k": -5.0}, "'k'"), ({"n_delay": 7}, "'n_delay'"),
                                          ({"mu_d": 2.0}, "'mu_d'"), ({"v": 0.0}, "'v'")])
def test_bad_parameters_error_at_initialisation(tyre_dir, start, needle):
    log = Logger()
    fmu, vr = _slave(tyre_dir, start, log, init=False)
    assert_init_error(fmu, log, needle)
    ok, vr = _slave(tyre_dir, {"model": "tmeasy"}, name="ok")  # the importer goes on
    ok.doStep(0.0, 1e-3)
    assert math.isfinite(ok.getReal([vr["F_y"]])[0])
    ok.terminate()
    ok.freeInstance()


@pytest.mark.parametrize("name,value,needle", [("v_y", math.nan, "'v_y' = nan is not finite"),
                                               ("u", 0.0, "'u' = 0 is out of range"),
                                               ("psi", math.inf, "'psi' = inf is not finite"),
                                               ("u", -1.0, "'u' = -1 is out of range")])
def test_bad_input_discarded_state_untouched(tyre_dir, name, value, needle):
    log = Logger()
    fmu, vr = _slave(tyre_dir, {"model": "von_schlippe", "v": 0.5}, log)
    h = 2e-3

    def run(t0, n, r=1e-3):
        res = []
        for i in range(n):
            fmu.setReal([vr[x] for x in IN], [0.5, -1e-4 * i, r, 1e-4 * i, -1e-4 * i, 0.0])
            fmu.doStep(t0 + i * h, h)
            res.append(fmu.getReal([vr["F_y"], vr["M_z"]]))
        return res

    run(0.0, 50)
    st = fmu.getFMUstate()
    good = run(0.1, 10)
    fmu.setFMUstate(st)
    fmu.setReal([vr[name]], [value])
    with pytest.raises(FMICallException) as e:
        fmu.doStep(0.1, h)
    assert e.value.status == 2                                  # fmi2Discard
    assert any(needle in m for _, m in log.messages), log.messages
    assert run(0.1, 10) == good                 # the refused step left the state untouched
    fmu.terminate()
    fmu.freeInstance()


def test_harness_rejects_an_fmu_without_the_interface(built):
    wheel = built.fmu("TowedWheel")
    with pytest.raises(ParameterError, match="lacks the caster-wheel tyre interface"):
        FmuTyre(wheel)


# -- the acceptance: the harness on the reference FMU gives the native row -------------

def _native_row(model, p, cfg):
    """The native benchmark's fields for one model at p (benchmark.run's helpers)."""
    d = to_dimensionless(p)
    lr = analysis.rightmost(model, d.V, d.L, d.Sigma, d.zeta, d.B, cfg.extra)
    row = {"growth_root": lr.rightmost.real * p.v / (2 * p.a)}
    row.update(_speeds(model, p, d, cfg))
    row.update(_mode_check(model, p, cfg, lr.rightmost))
    gV, gL = _grid(cfg)
    counts = analysis.count_grid(model, gV, gL, d.Sigma, d.zeta, d.B, extra=cfg.extra)
    row.update(_island(model, d, counts, gV, gL, cfg))
    return row


# Scan 0.25, 0.5, 0.75, 1.0 m/s (native: von Schlippe unstable 0.449-0.786 m/s at the
# rig), bisection to 2 mm/s; 3 speeds per island probe line; 4 s runs (the fit over the
# last 2 s, 7 periods of the 3.8 Hz mode).
HP = TyreHarnessParams(v_max=1.0, n_scan=4, v_tol=2e-3, n_island=3, t_end=4.0)


def _compare(row, nat):
    # growth rate at the set's point (v = 0.145 m/s): the harness's own splitting error
    # is ~ omega^4 h^3/8 = 7e-4 1/s (h = 2.5 ms, omega = 24 rad/s), the native run's
    # (RK4, h = 2a/v/40) 6e-4 1/s against the root: 1 % is 10x that
    assert row["growth_rate_per_s"] == pytest.approx(nat["sim_growth_rate_per_s"], rel=1e-2)
    assert row["frequency_hz"] == pytest.approx(nat["sim_frequency_hz"], rel=1e-3)
    assert row["finds_long_caster_island"] == nat["finds_long_caster_island"]
    # critical speeds: bisection to v_tol = 2 mm/s plus the growth error near the
    # crossing (1e-3 1/s over a slope of ~4 (1/s)/(m/s): 2.5e-4 m/s); the native ones
    # are bisected certified counts (1e-6): 3 mm/s, 0.7 % of the speed
    assert len(row["critical_speeds_m_s"]) == len(nat["critical_speeds_m_s"])
    for a, b in zip(row["critical_speeds_m_s"], nat["critical_speeds_m_s"]):
        assert abs(a - b) < 3e-3, (a, b)
    for a, b in zip(row["crossing_frequencies_hz"], nat["crossing_frequencies_hz"]):
        assert a == pytest.approx(b, rel=1e-2)
    assert len(row["unstable_speed_ranges_m_s"]) == len(nat["unstable_speed_ranges_m_s"])


def test_harness_row_von_schlippe_matches_native(tyre_fmu):
    """The delay model that finds the island: speed range, crossings, growth, island."""
    p = load_params(TABLE2)
    cfg = BenchmarkConfig(n_V=10, n_L=8, n_v_sweep=60, v_sweep_max=HP.v_max, n_V_line=40)
    nat = _native_row("von_schlippe", p, cfg)
    from towedwheel.tyres.harness import benchmark_row
    row = benchmark_row(FmuTyre(tyre_fmu, {"model": "von_schlippe"}), p, "table2", HP)
    assert nat["finds_long_caster_island"] and len(nat["critical_speeds_m_s"]) == 2
    _compare(row, nat)
    assert row["island_V_range"][0] == pytest.approx(nat["island_V_range"][0], rel=2e-2)


def test_cli_harness_pacejka_matches_native(tyre_fmu, tmp_path):
    """`towedwheel benchmark-tyres --fmu ... --fmu-model pacejka_relaxation`: the row of
    a point model that misses the island (stable at the rig's l for v <= 1 m/s)."""
    from towedwheel.cli import main
    out = tmp_path / "out"
    rc = main(["benchmark-tyres", "--fmu", tyre_fmu, "--fmu-model", "pacejka_relaxation",
               "--params", str(TABLE2), "--out", str(out), "--no-progress"]
              + [f"--setting={k}={v}" for k, v in
                 (("v_max", HP.v_max), ("n_scan", HP.n_scan), ("v_tol", HP.v_tol),
                  ("n_island", HP.n_island))])
    assert rc == 0
    rows = json.loads((out / "benchmark.json").read_text())
    assert len(rows) == 1 and rows[0]["params"] == "table2" and rows[0]["source"] == "fmu"
    md = (out / "benchmark.md").read_text()
    assert "pacejka_relaxation" in md and "| no |" in md
    p = load_params(TABLE2)
    cfg = BenchmarkConfig(n_V=10, n_L=8, n_v_sweep=60, v_sweep_max=HP.v_max, n_V_line=40)
    nat = _native_row("pacejka_relaxation", p, cfg)
    assert not nat["finds_long_caster_island"] and not nat["critical_speeds_m_s"]
    _compare(rows[0], nat)
    assert rows[0]["growth_rate_per_s"] == pytest.approx(nat["growth_root"], rel=5e-3)
    # every scan speed's growth rate against the model's rightmost root (1 %)
    d = to_dimensionless(p)
    for g in rows[0]["scan"]:
        pv = p.replace(v=g["v"])
        dv = to_dimensionless(pv)
        lr = analysis.rightmost("pacejka_relaxation", dv.V, dv.L, d.Sigma, dv.zeta, dv.B)
        assert g["growth_rate_per_s"] == pytest.approx(lr.rightmost.real * pv.v / (2 * p.a),
                                                       rel=1e-2)


def test_harness_growth_at_one_speed_tmeasy_and_straight_tangent(tyre_fmu):
    """One speed (v = 0.6 m/s, rig) for the other reference models: growth within 1 %
    of each model's own native simulation."""
    from towedwheel.tyres import MODELS
    from towedwheel.tyres.caster import fit_mode, simulate
    p = load_params(TABLE2).replace(v=0.6)
    hp = TyreHarnessParams(t_end=4.0)
    for model in ("tmeasy", "straight_tangent"):
        r = simulate(MODELS[model](p), p, t_end=4.0, psidot0=1e-5)
        fm = fit_mode(r.t, r.psi)
        g = growth(FmuTyre(tyre_fmu, {"model": model}), p, hp)
        assert g["growth_rate_per_s"] == pytest.approx(fm["growth_rate"], rel=1e-2), model
        assert g["frequency_hz"] == pytest.approx(fm["frequency_hz"], rel=1e-3), model
        assert np.isfinite(g["growth_rate_per_s"])


@pytest.mark.parametrize("kw,needle", [({"n_comm": 40.5}, "'n_comm'"), ({"n_comm": 2}, "'n_comm'"),
                                       ({"h_max": 0.0}, "'h_max'"), ({"v_tol": -1.0}, "'v_tol'"),
                                       ({"n_scan": 1}, "'n_scan'")])
def test_harness_settings_validated_in_params(kw, needle):
    with pytest.raises(ParameterError, match=needle):
        TyreHarnessParams(**kw)


@pytest.mark.parametrize("setting,rc,needle", [
    ("k=abc", 2, "'k' = 'abc' is not a valid Real"),
    ("nosuch=1", 2, "has no variable(s) nosuch"),
    ("model=1.5", 1, "refused its initialisation (fmi2ExitInitializationMode, status 3): "
                     "TyreModels: cannot initialise: ParameterError: parameter 'model'"),
])
def test_cli_bad_fmu_start_value_is_one_line(tyre_fmu, tmp_path, setting, rc, needle):
    """`--start` with a value its variable cannot take (a word for a Real, an unknown
    name): exit 2 and one line naming the variable, before any run; a value of the right
    type that the FMU itself refuses at initialisation (an unknown model name): exit 1
    (the harness's error) with the FMU's own message on one line.  Never a traceback."""
    r = subprocess.run([sys.executable, "-m", "towedwheel", "benchmark-tyres", "--fmu",
                        tyre_fmu, "--start", setting, "--out", str(tmp_path / "o"),
                        "--no-progress"], capture_output=True, text=True, timeout=120)
    assert r.returncode == rc, (r.returncode, r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr, r.stderr


def test_start_values_take_their_variables_types():
    """The harness's conversion of a start value to its variable's FMI type: the strings
    a command line gives, numbers, booleans; wrong ones refused (a bool is no number, a
    fraction no Integer, 'maybe' no Boolean)."""
    from towedwheel.params import ParameterError
    from towedwheel.tyres.harness import _as_type
    assert _as_type("x", "Real", "2.5") == 2.5 and _as_type("x", "Integer", 3.0) == 3
    assert _as_type("x", "Boolean", "false") is False and _as_type("x", "Boolean", 1) is True
    assert _as_type("x", "String", 5) == "5"
    for kind, v in (("Real", "abc"), ("Real", True), ("Integer", 3.5),
                    ("Integer", float("nan")), ("Integer", 1e300), ("Boolean", "maybe")):
        with pytest.raises(ParameterError, match=f"'x' = .* is not a valid {kind}"):
            _as_type("x", kind, v)


def test_cli_start_text_keeps_its_literal():
    """``--start NAME=VALUE`` text (tyres.cli._fmu_value) is passed on as text, stripped,
    and converted only to the FMU variable's declared type (harness._as_type): a String
    variable gets the characters as typed ('1e3' stays '1e3', not '1000.0'; '3' not
    '3.0'; 'TRUE' not 'True'), a Real, an Integer or a Boolean its value.  Exact values
    and types."""
    from towedwheel.tyres.cli import _fmu_value
    from towedwheel.tyres.harness import _as_type
    assert _fmu_value(" 1e3 ") == "1e3" and _fmu_value("brush") == "brush"
    for text, kind, want in (("3", "String", "3"), ("1e3", "String", "1e3"),
                             ("2.50", "String", "2.50"), ("TRUE", "String", "TRUE"),
                             ("3", "Integer", 3), ("1e3", "Integer", 1000),
                             ("2.5", "Real", 2.5), ("1e3", "Real", 1000.0),
                             ("brush", "String", "brush"), ("false", "Boolean", False),
                             (" TRUE ", "Boolean", True)):
        got = _as_type("x", kind, _fmu_value(text))
        assert got == want and type(got) is type(want), (text, kind, got)


def _synthetic_growth(monkeypatch, g_of):
    """Replace the harness's FMU runs (harness.growth) by a known growth rate g_of(p)
    (1/s), recording every wheel it is asked about: the harness's logic alone, fast."""
    from towedwheel.tyres import harness
    asked = []

    def fake(tyre, p, hp, linear=None):
        asked.append(p)
        return {"v": p.v, "l": p.l, "growth_rate_per_s": g_of(p), "frequency_hz": 1.0,
                "relative_rms_residual": 0.0, "mode": "oscillatory", "h": 1e-3,
                "wall_s": 0.0}
    monkeypatch.setattr(harness, "growth", fake)
    return harness, asked


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_harness_speed_scan_finds_the_ranges_of_a_known_growth_curve(monkeypatch, sign):
    """The speed scan (harness._scan: sign changes on the scan, refined by regula falsi)
    on g(v) = -sign (v - 0.33)(v - 0.71)(v - 1.27) 1/s: the critical speeds are the roots
    to v_tol, the unstable ranges are where g > 0 (unstable from 0 for sign 1, up to the
    scan's end for sign -1), checked on a fine grid away from the roots (by 2 v_tol)."""
    roots = (0.33, 0.71, 1.27)

    def g(v):
        return -sign * (v - roots[0]) * (v - roots[1]) * (v - roots[2])
    harness, _ = _synthetic_growth(monkeypatch, lambda p: g(p.v))
    p = load_params(TABLE2)
    hp = TyreHarnessParams()
    res = harness.FmuBackend(_FakeTyre(), hp).speeds(p, to_dimensionless(p))
    assert res["critical_speeds_m_s"] == pytest.approx(list(roots), abs=hp.v_tol)
    end = res["speed_sweep_max_m_s"]
    grid = np.linspace(1e-3, end, 3000)
    far = np.min(np.abs(grid[:, None] - np.array(roots)[None, :]), axis=1) > 2 * hp.v_tol
    inside = np.zeros(grid.size, bool)
    for lo, hi in res["unstable_speed_ranges_m_s"]:
        inside |= (grid >= lo) & (grid <= hi)
    assert np.array_equal(inside[far], (g(grid) > 0)[far]), res["unstable_speed_ranges_m_s"]


def test_harness_island_probes_lie_beyond_one_plus_sigma(monkeypatch):
    """The long-caster island (FmuBackend.island): with the set's own caster short, the
    probe lines must have L = l/a > 1 + Sigma (docs: l = f (a + sigma), f = 1.5, 2, 3).
    A tyre unstable only on short casters (g > 0 for l < a + sigma) has no island: the
    harness must report none, and every wheel it ran had l > a + sigma."""
    p = load_params(TABLE2)
    p = p.replace(l=0.5 * (p.a + p.sigma))
    harness, asked = _synthetic_growth(
        monkeypatch, lambda q: 1.0 if q.l < q.a + q.sigma else -1.0)
    d = to_dimensionless(p)
    assert d.L < 1 + d.Sigma
    row = {"unstable_speed_ranges_m_s": [[0.1, 0.4]]}
    res = harness.FmuBackend(_FakeTyre(), TyreHarnessParams()).island(p, d, row)
    assert asked and all(q.l > q.a + q.sigma for q in asked), [q.l for q in asked]
    assert res["finds_long_caster_island"] is False and res["island_V_range"] is None


def test_harness_speed_scan_grid_is_the_documented_one(monkeypatch):
    """The speed scan runs n_scan speeds v_max/n_scan, 2 v_max/n_scan, .., v_max
    (TyreHarnessParams.n_scan: "speeds of the scan (v_max/n_scan .. v_max)"): with a
    growth rate negative everywhere (no crossing to refine) the wheels asked about are
    exactly those, at the set's l, and the sweep's end is v_max.  1e-12 relative:
    rounding of the grid."""
    p = load_params(TABLE2)
    harness, asked = _synthetic_growth(monkeypatch, lambda q: -1.0)
    for n_scan, v_max in ((12, 1.5), (5, 0.8)):
        asked.clear()
        hp = TyreHarnessParams(n_scan=n_scan, v_max=v_max)
        res = harness.FmuBackend(_FakeTyre(), hp).speeds(p, to_dimensionless(p))
        expected = v_max * np.arange(1, n_scan + 1) / n_scan
        assert [q.v for q in asked] == pytest.approx(list(expected), rel=1e-12)
        assert all(q.l == p.l for q in asked)
        assert len(res["scan"]) == n_scan and res["speed_sweep_max_m_s"] == v_max
        assert res["unstable_speed_ranges_m_s"] == [] and res["critical_speeds_m_s"] == []


def test_harness_passes_every_wheel_parameter_to_the_fmu(tyre_fmu):
    """FmuTyre.open sets every Real parameter of the tyre FMU named like a
    TowedWheelParams field from the run's parameter set (the harness's header): with
    each of them moved off the FMU's start value (F_z, the normal load, among them),
    the FMU reads back the set's values exactly (a double passed through)."""
    tyre = FmuTyre(tyre_fmu)
    names = [n for n, v in tyre.vars.items() if v.causality == "parameter"
             and v.type == "Real" and n in TowedWheelParams.__dataclass_fields__]
    assert "F_z" in names and "k" in names
    p = load_params(TABLE2)
    moved = {}
    for n in names:
        start = float(tyre.vars[n].start)
        val = float(getattr(p, n))
        moved[n] = val if val != start else val * 1.1
    moved["mu_s"], moved["mu_d"] = 1.05 * p.mu_s, 0.95 * p.mu_d   # keeps mu_d <= mu_s
    p = p.replace(**moved)
    assert all(getattr(p, n) != float(tyre.vars[n].start) for n in names)
    tyre.open(p)
    try:
        got = tyre.fmu.getReal([tyre.vars[n].valueReference for n in names])
    finally:
        tyre.close()
    assert dict(zip(names, got)) == {n: float(getattr(p, n)) for n in names}


def test_harness_frees_a_tyre_fmu_that_failed_to_initialise_without_terminating(
        tyre_fmu):
    """FmuTyre.close after an open whose fmi2ExitInitializationMode failed (the FMU
    refused a start value): fmi2FreeInstance only, no fmi2Terminate (FMI 2.0.4's table
    has none in the state error; this project's FMUs answer it with fmi2Error since the
    probe24c session, and before it the harness terminated there and ignored the
    answer).  An initialised FMU is still terminated before it is freed."""
    from towedwheel.tyres.harness import HarnessError
    calls = []

    def traced(tyre):
        for name in ("terminate", "freeInstance"):
            real = getattr(tyre.fmu, name)
            setattr(tyre.fmu, name, lambda real=real, name=name: (calls.append(name),
                                                                    real())[1])

    bad = FmuTyre(tyre_fmu, {"model": "no_such_model"})
    with pytest.raises(HarnessError, match="refused its initialisation"):
        bad.open(TowedWheelParams())
    traced(bad)
    bad.close()
    assert calls == ["freeInstance"] and bad.fmu is None
    assert not any("Terminate" in m for _, m in bad.log.messages), bad.log.messages
    calls.clear()
    good = FmuTyre(tyre_fmu)
    good.open(TowedWheelParams())
    traced(good)
    good.close()
    assert calls == ["terminate", "freeInstance"]


class _FakeTyre:
    """What FmuBackend reads of a tyre besides the runs (the runs are replaced)."""
    model_label = "synthetic"
    path = Path("synthetic.fmu")
    start: dict = {}


def test_a_harness_run_of_too_many_steps_is_refused_before_it_starts():
    """probe20d: ``--setting h_max=1e-300`` asked for 1e303 rows and numpy's
    "Maximum allowed dimension exceeded" escaped as a traceback; h_max is now at least
    1e-6 s, and a run of more than MAX_HARNESS_STEPS steps (h_max = 1e-6 s over
    nonlinear_t_end = 1e4 s) is refused before the tyre is touched."""
    from towedwheel.params import TowedWheelParams
    from towedwheel.tyres.caster import MAX_HARNESS_STEPS, simulate_fmu
    with pytest.raises(ParameterError, match=r"'h_max' = 1e-300 .* \[1e-06, 1\]"):
        TyreHarnessParams(h_max=1e-300)
    hp = TyreHarnessParams(h_max=1e-6)
    with pytest.raises(ParameterError, match=r"'h_max' = 1e-06 s and a run of 10000 s .* "
                                             r"at most " + re.escape(f"{MAX_HARNESS_STEPS:.0e}")):
        simulate_fmu(None, TowedWheelParams(), 1e4, hp=hp)


@pytest.mark.parametrize("model", ["pacejka_relaxation", "von_schlippe", "straight_tangent"])
def test_inputs_outside_their_declared_range_are_refused_naming_them(tyre_dir, model, recwarn):
    """Every kinematic input has a declared range (modelDescription.xml's min/max, the
    adapter's INPUT_RANGES: speeds within +-150 m/s as the towed wheel's hitch
    velocities, u > 0, the yaw rate within +-1000 rad/s as its psidot0; heading and
    position any finite value).  Direct feedthrough (fmi2GetReal after fmi2SetReal) with
    an input outside keeps the outputs' last values and warns naming the input and its
    range; the doStep is fmi2Discard, the outputs still the last ones, and a step with
    the inputs back in range continues.  Found in the twenty-first session's notes: the
    inputs had no range, so v_y = 1e308 was stepped into overflowing outputs (then
    refused as non-finite; km/h or deg/s sent by mistake were stepped silently).
    Nothing reaches the importer's stderr (numpy warnings fail the test)."""
    md = read_model_description(tyre_dir)
    declared = {x.name: (x.min, x.max) for x in md.modelVariables if x.causality == "input"}
    assert declared == {"u": ("5e-324", "150.0"), "v_y": ("-150.0", "150.0"),
                        "r": ("-1000.0", "1000.0"), "psi": (None, None),
                        "y_c": (None, None), "ydot_c": ("-150.0", "150.0")}, declared
    cases = (("v_y", 1e308, r"\[-150, 150\]"), ("u", 150.5, r"\(0, 150\]"),
             ("u", 0.0, r"\(0, 150\].*rolling forward"), ("r", -1000.5, r"\[-1000, 1000\]"),
             ("ydot_c", 151.0, r"\[-150, 150\]"))
    for name, bad, rng in cases:
        log = Logger()
        fmu, vr = _slave(tyre_dir, {"model": model}, log)
        fmu.doStep(0.0, 1e-3)
        out = [vr["F_y"], vr["M_z"], vr["P_slip"]]
        before = fmu.getReal(out)
        good = fmu.getReal([vr[name]])[0]
        fmu.setReal([vr[name]], [bad])
        assert fmu.getReal(out) == before
        msg = f"input '{name}' = {re.escape(f'{bad:g}')} is out of range: {name} \\[.*\\] must be in " + rng
        assert any(lvl == 1 and "outputs not updated" in m and re.search(msg, m)
                   for lvl, m in log.messages), (msg, log.messages)
        with pytest.raises(FMICallException) as e:
            fmu.doStep(1e-3, 1e-3)
        assert e.value.status == 2                                  # fmi2Discard
        assert fmu.getReal(out) == before and all(math.isfinite(x) for x in before)
        assert any(re.search(msg, m) for _, m in log.messages), log.messages
        fmu.setReal([vr[name]], [good])
        fmu.doStep(1e-3, 1e-3)                                      # the state was kept
        fmu.terminate()
        fmu.freeInstance()
    for name, lo, hi in (("u", 5e-324, 150.0), ("v_y", -150.0, 150.0), ("r", -1e3, 1e3)):
        for x in (lo, hi):                                # the declared ends are accepted
            fmu, vr = _slave(tyre_dir, {"model": model})
            fmu.setReal([vr[name]], [x])
            if x >= 1e-3 or name != "u":
                fmu.doStep(0.0, 1e-3)
            fmu.terminate()
            fmu.freeInstance()
    noise = [str(w.message) for w in recwarn if issubclass(w.category, RuntimeWarning)]
    assert not noise, noise


def test_non_finite_outputs_of_a_model_are_refused_not_published():
    """The guard behind the ranges: a tyre whose force comes out non-finite for inputs in
    range (a model fault) makes ``outputs`` and ``do_step`` raise StepRejected naming the
    output and the inputs, the stepper's state unchanged (probe20c found fmi2GetReal
    returning inf with fmi2OK before the guard)."""
    from towedwheel.tyres.base import Kinematics, TyreOutputs
    from towedwheel.tyres.fmu_adapter import StepRejected, make_stepper
    st = make_stepper({"model": "straight_tangent"})
    kin = Kinematics(0.3, -1e-3, 0.0)
    st.do_step(0.0, 1e-3, kin)
    z0, t0 = st.z.copy(), st.t
    rates = st.tyre.rates

    def broken(t, z, k, past):
        zd, out = rates(t, z, k, past)
        return zd, TyreOutputs(F_y=math.inf, M_z=out.M_z, contact=out.contact)
    st.tyre.rates = broken
    with pytest.raises(StepRejected, match=r"output\(s\) F_y not finite for the inputs "
                                           r"u = 0\.3, v_y = -0\.001"):
        st.outputs(kin)
    with pytest.raises(StepRejected, match="non-finite tyre state"):
        st.do_step(t0, 1e-3, kin)
    assert st.t == t0 and np.array_equal(st.z, z0)
    st.tyre.rates = rates
    st.do_step(t0, 1e-3, kin)                        # continues from the kept state


def test_declared_range_of_v_is_what_initialisation_accepts(tyre_dir):
    """The nominal rolling speed v: every reference model refuses v = 0 (the delay
    2a/v), so modelDescription.xml declares (0, 150] (min 5e-324, the next double above
    0); v = 0 is fmi2Error naming the range; the declared min and max initialise.  Found
    by probing (session probe20c): before, the FMU declared min 0 (the towed wheel's
    [0, 150]) and refused it at initialisation."""
    md = read_model_description(tyre_dir)
    v = next(x for x in md.modelVariables if x.name == "v")
    assert float(v.min) == 5e-324 and float(v.max) == 150.0
    log = Logger()
    fmu, vr = _slave(tyre_dir, {"v": 0.0}, log, init=False)
    assert_init_error(fmu, log, "parameter 'v' = 0 is out of range")
    assert any("(0, 150]" in m for _, m in log.messages), log.messages
    for x in (float(v.min), float(v.max)):
        fmu, vr = _slave(tyre_dir, {"v": x, "model": "brush"})
        fmu.terminate()
        fmu.freeInstance()


@pytest.mark.parametrize("model", ["stretched_string", "brush", "brush_matched",
                                   "von_schlippe", "straight_tangent",
                                   "pacejka_relaxation", "tmeasy"])
def test_every_model_keeps_the_documented_signs_in_steady_cornering(tyre_dir, model):
    """The README's convention (Quick start 3) for every model of the FMU: steady
    cornering at slip angle alpha = -v_y/u > 0 gives F_y > 0 and M_z < 0, and -alpha the
    opposite (odd in alpha); the brushes' cornering stiffness is their closed form,
    2 k a^2 (brush) and 2 k (a + sigma)^2 (brush_matched, the string's)."""
    v, h, n = 0.5, 2e-3, 1500                                   # 3 s >> sigma/v, 2a/v
    p = TowedWheelParams(b=0.0, v=v)
    got = {}
    for alpha in (1e-3, -1e-3):
        fmu, vr = _slave(tyre_dir, {"model": model, "v": v, "b": 0.0})
        vy = -v * alpha
        try:
            for i in range(n):
                fmu.setReal([vr[x] for x in IN], [v, vy, 0.0, 0.0, vy * (i + 0.5) * h, vy])
                fmu.doStep(i * h, h)
            fmu.setReal([vr["y_c"]], [vy * n * h])
            got[alpha] = fmu.getReal([vr["F_y"], vr["M_z"]])
        finally:
            fmu.terminate()
            fmu.freeInstance()
    (F, M), (Fn, Mn) = got[1e-3], got[-1e-3]
    assert F > 0.0 and M < 0.0, (F, M)
    assert Fn == pytest.approx(-F, rel=1e-6) and Mn == pytest.approx(-M, rel=1e-6)
    closed = {"brush": 2 * p.k * p.a ** 2, "brush_matched": 2 * p.k * (p.a + p.sigma) ** 2}
    if model in closed:
        assert F == pytest.approx(closed[model] * 1e-3, rel=2e-3)


def test_a_failed_growth_fit_names_the_point_and_the_setting(monkeypatch):
    """A harness run whose psi neither oscillates twice in the window nor keeps one sign
    (what the brush at Table 1, l = 0.1975 m, v = 0.375 m/s gives with the default
    t_end = 6 s) is a HarnessError that names the wheel's l and v, the run's t_end and
    the CLI's setting to change it.  Before the twenty-first session it said only "run
    longer (t_end)", and benchmark-tyres printed it without the point."""
    from towedwheel.tyres import harness
    t = np.linspace(0.0, 6.0, 2401)

    def one_period(tyre, p, t_end, psidot0, hp):
        return {"t": t, "psi": 1e-3 * np.sin(2 * math.pi * 0.25 * t), "h": 2.5e-3,
                "wall_s": 0.0}
    monkeypatch.setattr(harness, "simulate_fmu", one_period)
    p = load_params(ROOT / "scenarios" / "params" / "table1_point_M.toml").replace(v=0.375)
    with pytest.raises(harness.HarnessError,
                       match=r"at l = 0\.1975 m, v = 0\.375 m/s, t_end = 6 s \(the CLI's "
                             r"--setting t_end=S\): no growth rate: .*run longer"):
        growth(None, p, TyreHarnessParams())


@pytest.mark.parametrize("model", ["stretched_string", "brush", "brush_matched",
                                   "von_schlippe", "straight_tangent",
                                   "pacejka_relaxation", "tmeasy"])
def test_the_harness_sign_check_passes_every_reference_model(tyre_fmu, model):
    """The harness's upfront F_y check (harness.sign_check, probe23b: steady cornering at
    psi = 1e-3 rad, rolled 5 (a + sigma)) passes each model of the TyreModels FMU at
    Table 1 and Table 2, the delay and relaxation models' F_y having built up by then."""
    from towedwheel.tyres.harness import SIGN_CHECK_PSI, sign_check
    for name in ("table1_point_M.toml", "table2_rig.toml"):
        p = load_params(ROOT / "scenarios" / "params" / name)
        F = sign_check(FmuTyre(tyre_fmu, {"model": model}), p, TyreHarnessParams())
        # the model's own C_alpha alpha (the brush's C_alpha is 2 k a^2, 1/(1 + Sigma)^2
        # of the string's): measured 0.07 % (string, von Schlippe) to 1.1 % (TMeasy, its
        # curve at 1e-3 rad and its relaxation) below it; a relaxation length a + sigma
        # leaves e^-5 = 0.7 % after 5 (a + sigma): 2 % below, 0.1 % above
        C_a = 2 * p.k * p.a ** 2 if model == "brush" else cornering_stiffness(p)
        C = C_a * math.tan(SIGN_CHECK_PSI)
        assert 0.98 * C < F < 1.001 * C, (name, F, C)


def test_the_linearity_check_is_silent_on_tmeasy(tyre_fmu):
    """TMeasy, the reference model whose F_y curves at the smallest slip (its quadratic
    term), deviates from a linear scaling by 1.1e-5 at the rig's point: well inside
    LINEARITY_TOL = 1e-3, so its growth run is fitted (one extra run)."""
    from towedwheel.tyres.harness import LINEARITY_TOL, LinearRange
    lin = LinearRange()
    g = growth(FmuTyre(tyre_fmu, {"model": "tmeasy"}), load_params(TABLE2),
               TyreHarnessParams(), lin)
    # the fit of the plain run, unchanged by the check (docs/tyre_models.md: -0.3590)
    assert g["growth_rate_per_s"] == pytest.approx(-0.3590, abs=2e-4)
    assert lin.summary["runs"] == 1
    assert lin.summary["largest_deviation"] < 0.1 * LINEARITY_TOL
