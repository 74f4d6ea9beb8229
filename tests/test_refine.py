"""Refinement: ``simulate(refine=K)`` and ``towedwheel simulate --refine K`` run again at a
finer step (or mesh) while the run warns (docs/nonlinear_model.md, "Refinement").

The control logic (the step factor from the estimate's first order, the turn to the mesh,
the work bound, the limit K) is checked on scripted runs; the whole path once against a
converged reference (Richardson, towedwheel.nonlinear.verdict) and once through the CLI.
"""

import importlib
import json
import subprocess
import sys

import numpy as np
import pytest
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.options import REFINE_MAX
from towedwheel.nonlinear.simulate import simulate
from towedwheel.nonlinear.verdict import converged, quantities, true_errors
from towedwheel.params import ParameterError
from towedwheel.scenarios.envelope import POINTS, envelope_params

ACC = 0.02
# the module (towedwheel.nonlinear exports the function under the same name)
sim_mod = importlib.import_module("towedwheel.nonlinear.simulate")


class _Scripted:
    """Stands in for one run: the estimate as a function of (n, dt) (None: no estimate),
    a warning above the accuracy or where ``residual_warns``; records every run's n, dt."""

    def __init__(self, estimate, refuse_below=0.0, residual_warns=False):
        self.estimate, self.refuse_below, self.calls = estimate, refuse_below, []
        self.residual_warns = residual_warns

    def __call__(self, params, options, *args):
        n = int(options.n) or 97
        dt = options.dt or 1e-3
        if dt < self.refuse_below:
            raise ParameterError(f"option 'dt' = {dt:g} s refused (scripted)")
        self.calls.append((n, dt))
        e = self.estimate(n, dt)
        warn = (e is not None and e > options.accuracy) or (
            self.residual_warns and len(self.calls) == 1)

        class R:
            summary = {"n": n, "dt_s": dt, "error_estimate": {"max": e},
                       "energy_residual": 1e-5, "accuracy_warning": warn, "wall_s": 0.01}
        return R()


def _run(monkeypatch, script, refine=REFINE_MAX, dt=0.0):
    monkeypatch.setattr(sim_mod, "_simulate_once", script)
    return simulate(envelope_params("point_M"), SolverOptions(dt=dt), t_end=1.0,
                    refine=refine)


def test_step_factor_is_the_estimates_first_order_with_a_margin(monkeypatch):
    """Estimate 0.05 at dt = 1e-3, first order: half of accuracy/estimate, dt * 0.2; the
    second run (0.01) is silent and is the result.  Exact (the documented factor)."""
    s = _Scripted(lambda n, dt: 50.0 * dt)
    r = _run(monkeypatch, s)
    assert s.calls == [(97, 1e-3), (97, pytest.approx(1e-3 * 0.5 * ACC / 0.05, rel=1e-12))]
    assert [x["accuracy_warning"] for x in r.summary["refinements"]] == [True, False]
    assert "refine_note" not in r.summary
    assert r.summary["wall_total_s"] == pytest.approx(0.02)


@pytest.mark.parametrize("est, factor", [(10.0, 0.125),    # far above: 1/8 at most
                                         (0.01, 0.5),      # the residual warned: a halving
                                         (None, 0.5)])     # no estimate: a halving
def test_step_factor_is_clamped_to_a_halving_and_an_eighth(monkeypatch, est, factor):
    s = _Scripted(lambda n, dt: est if dt == 1e-3 else (None if est is None else 0.0),
                  residual_warns=True)
    _run(monkeypatch, s)
    assert s.calls[1] == (97, pytest.approx(1e-3 * factor, rel=1e-12))


def test_a_re_run_without_gain_turns_to_the_mesh_and_back(monkeypatch):
    """The mesh's share of the estimate 0.1 at n = 97 and 0.015 from n = 193 on, the
    step's 3000 dt.  Each re-run that lowers the estimate by less than 1.5x turns the next
    to the other one (n - 1 doubled at the same step, or the step again); the step stops
    at the work bound's 1e-6 s.  The exact sequence of the documented rules."""
    s = _Scripted(lambda n, dt: (0.1 if n < 193 else 0.015) + 3000.0 * dt)
    r = _run(monkeypatch, s)
    ns = [c[0] for c in s.calls]
    dts = [c[1] for c in s.calls]
    assert ns == [97, 97, 97, 97, 193, 385, 385]
    d3 = 1e-3 / 8 ** 3
    assert dts == [pytest.approx(x, rel=1e-12)
                   for x in (1e-3, 1e-3 / 8, 1e-3 / 64, d3, d3, d3, 1e-6)]
    assert not r.summary["accuracy_warning"] and "refine_note" not in r.summary


def test_refinement_stops_at_the_work_bound_and_says_so(monkeypatch):
    """The step is floored at 1/MAX_STEPS_PER_S (1e-6 s); at the floor, the mesh no help
    and still warning, it stops with a note naming the bound; the result is the last run,
    still warned."""
    s = _Scripted(lambda n, dt: 0.05)
    r = _run(monkeypatch, s, dt=4e-6)
    assert s.calls == [(97, 4e-6), (97, pytest.approx(1e-6, rel=1e-12)),
                       (193, pytest.approx(1e-6, rel=1e-12))]
    assert r.summary["accuracy_warning"]
    assert "work bound of 1e+06 steps per simulated second" in r.summary["refine_note"]


def test_refinement_stops_after_K_re_runs_and_says_so(monkeypatch):
    s = _Scripted(lambda n, dt: 0.05 + 1e3 * dt)
    r = _run(monkeypatch, s, refine=2)
    assert len(s.calls) == 3 and len(r.summary["refinements"]) == 3
    assert r.summary["refine_note"] == "refine = 2 re-runs made; the last still warns"


def test_a_refused_re_run_keeps_the_last_run_and_says_why(monkeypatch):
    s = _Scripted(lambda n, dt: 0.05, refuse_below=5e-4)
    r = _run(monkeypatch, s)
    assert s.calls == [(97, 1e-3)]
    assert "refused (scripted)" in r.summary["refine_note"]
    assert r.summary["refinements"][0]["dt_s"] == 1e-3


@pytest.mark.parametrize("bad", [-1, REFINE_MAX + 1, 2.5, True, "2"])
def test_bad_refine_is_refused_naming_it(bad):
    with pytest.raises(ParameterError, match=r"refine .* must be an integer in \[0, 6\]"):
        simulate(envelope_params("point_M"), t_end=0.01, refine=bad)


def test_refine_needs_constant_inputs():
    with pytest.raises(ParameterError, match="refine = 1 needs constant inputs"):
        simulate(envelope_params("point_M"), t_end=0.01, inputs={"v": lambda t: 3.0},
                 refine=1)


def test_refine_zero_is_one_run_bitwise():
    """refine = 0 (the default) is the plain run: the same outputs, no refinement keys."""
    p = envelope_params("point_M")
    a = simulate(p, t_end=2.0)
    b = simulate(p, t_end=2.0, refine=0)
    assert "refinements" not in b.summary
    for k in a.outputs:
        np.testing.assert_array_equal(a.outputs[k], b.outputs[k])


def test_a_forced_coarse_run_refined_is_accurate_against_the_converged_reference():
    """Point M (the envelope's disturbance and run) at six times the rule's step: 3.4 % off
    (psi rms) and warned.  refine = 3 re-runs it once, silent, and every quantity of the
    estimate is within the accuracy of its converged value (Richardson of three runs
    refined by 2 together from the last run's n and dt; measured 1.1 % at most)."""
    pt, p = POINTS["point_M"], envelope_params("point_M")
    init = {"psi0": pt.psi0, "psidot0": pt.psidot0}
    dt0 = simulate(p, t_end=0.01, keep_solver=True).solver.dt
    coarse = simulate(p, SolverOptions(dt=6 * dt0), t_end=pt.t_end, initial=init)
    assert coarse.summary["accuracy_warning"]
    ref = converged(p, init, pt.t_end, coarse.summary["n"], coarse.summary["dt_s"])
    e = true_errors(quantities(coarse), ref, p.mu_s * p.F_z)
    assert max(e.values()) > ACC                      # the test can fail: it is off
    r = simulate(p, SolverOptions(dt=6 * dt0), t_end=pt.t_end, initial=init, refine=3)
    runs = r.summary["refinements"]
    assert len(runs) == 2 and not r.summary["accuracy_warning"]
    assert runs[1]["dt_s"] < runs[0]["dt_s"] and runs[1]["n"] == runs[0]["n"]
    ref = converged(p, init, pt.t_end, r.summary["n"], r.summary["dt_s"])
    e = true_errors(quantities(r), ref, p.mu_s * p.F_z)
    assert max(e.values()) <= ACC, e


def test_cli_refine_records_every_run_and_the_options_that_ran(tmp_path):
    """`towedwheel simulate --refine 2` at a coarse --dt: exit 0, one stderr line per
    re-run, the summary's refinements, and its options the last run's n and dt."""
    cmd = [sys.executable, "-m", "towedwheel", "simulate", "--params", "table1_point_M",
           "--t-end", "30", "--dt", "0.002", "--refine", "2", "--no-progress", "--out",
           str(tmp_path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    runs = s["refinements"]
    assert len(runs) == 2 and runs[0]["dt_s"] == 0.002 and runs[0]["accuracy_warning"]
    assert s["options"]["dt"] == runs[-1]["dt_s"] == s["dt_s"]
    assert "refine: run 1 (n = 97, dt = 0.002 s) warned" in p.stderr
    assert "2 runs (refine)" in p.stdout


def test_after_unresolved_slip_a_larger_force_estimate_turns_to_the_step(monkeypatch):
    """Scripted: the first run's slip estimate is the unresolved share (1.0, its note),
    so the re-run doubles the mesh; that re-run's largest estimate is the force's (0.8,
    the slip's 0.1), above the first's 1.0 / 1.5: the mesh did not pay for the force, so
    the next re-run refines the step (the stay-on-the-mesh branch holds only while the
    slip's estimate is the largest).  Exact runs."""
    calls = []

    def script(params, options, *args):
        n, dt = int(options.n) or 97, options.dt or 1e-3
        calls.append((n, dt))
        first = len(calls) == 1
        e = ({"max": 1.0, "psi": 0.0, "F_y": 0.1, "P_slip": 1.0} if first else
             {"max": 0.8, "psi": 0.0, "F_y": 0.8, "P_slip": 0.1} if len(calls) == 2 else
             {"max": 0.01, "psi": 0.0, "F_y": 0.01, "P_slip": 0.01})

        class R:
            summary = {"n": n, "dt_s": dt, "error_estimate": e, "energy_residual": 1e-5,
                       "accuracy_warning": e["max"] > options.accuracy, "wall_s": 0.01}
        if first:
            R.summary["slip_unresolved_note"] = "raise n (scripted)"
        return R()
    _run(monkeypatch, script)
    assert [c[0] for c in calls] == [97, 193, 193]
    assert calls[2][1] < calls[1][1] == calls[0][1]
