"""The accuracy monitor and runaway steps (issue 18, item 3).

- Both FMUs: a doStep whose energy residual exceeds ``energy_tolerance`` of the
  dissipated energy answers fmi2Warning, once per run, with a logged message naming the
  tolerance; the run goes on (fmi2OK after it).  At the defaults, point M never warns.
- The output ``energy_residual`` is the energy balance's closure error computed from the
  other outputs (an identity, docs/nonlinear_model.md section 6).
- The library's and the CLI's summaries carry the same flag.
- A runaway or non-finite step is fmi2Discard (TW_DISCARD in the core) with a message,
  and the state before the step is kept.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, close, slave  # noqa: E402

from towedwheel._native import binding  # noqa: E402
from towedwheel.nonlinear import make_solver, simulate  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions  # noqa: E402
from towedwheel.params import ParameterError, TowedWheelParams  # noqa: E402

pytestmark = pytest.mark.fmu
M = TowedWheelParams()


@pytest.fixture(params=["TowedWheelNative", "TowedWheel"])
def fmu_dir(request, built):
    return built.dir(request.param)


def _statuses(fmu, vr, n, h, names=()):
    """The status of every doStep (fmpy's doStep drops a warning: the raw call) and the
    outputs ``names`` after it."""
    st, rows = [], []
    for i in range(n):
        st.append(fmu.fmi2DoStep(fmu.component, i * h, h, 1))
        rows.append(fmu.getReal([vr[k] for k in names]) if names else [])
    return st, np.array(rows)


def test_warning_once_when_the_residual_exceeds_the_tolerance(fmu_dir):
    log = Logger()
    fmu, vr = slave(fmu_dir, logger=log, start={"psidot0": -2.0, "energy_tolerance": 1e-9})
    st, _ = _statuses(fmu, vr, 300, 1e-2)
    assert st.count(1) == 1 and set(st) == {0, 1}          # fmi2Warning once, then fmi2OK
    warns = [m for s, m in log.messages if s == 1]
    assert len(warns) == 1 and "energy_tolerance = 1e-09" in warns[0]
    assert "warned once" in warns[0]
    close(fmu)


def test_no_warning_at_the_defaults(fmu_dir):
    log = Logger()
    fmu, vr = slave(fmu_dir, logger=log, start={"psidot0": -2.0})
    st, r = _statuses(fmu, vr, 500, 1e-2, ["energy_residual"])
    assert set(st) == {0} and not [m for s, m in log.messages if s == 1]
    # measured at M: at most 1.9e-4 over the run (its default tolerance: 1e-3)
    assert 0 < r[-1, 0] < 1e-3
    close(fmu)


def test_energy_residual_output_is_the_energy_balance_of_the_outputs(fmu_dir):
    names = ["E_stored", "W_tow", "W_visc", "W_slip", "W_edge", "W_string",
             "energy_residual", "E_dissipated"]
    fmu, vr = slave(fmu_dir, start={"psidot0": -2.0})
    E0 = fmu.getReal([vr["E_stored"]])[0]
    _, r = _statuses(fmu, vr, 200, 1e-2, names)
    E, Wt, Wv, Ws, We, Wst, res, Ed = r.T
    expect = np.abs((E - E0) - (Wt - Wv - Ws - We - Wst)) / (Wv + Ws)
    # 1e-9: the same interpolated values, only the order of the additions differs
    assert np.allclose(res, expect, rtol=1e-9, atol=1e-15)
    assert np.allclose(Ed, Wv + Ws, rtol=1e-14)                # E_dissipated likewise
    close(fmu)


def test_summary_energy_residual_is_the_balance_over_the_dissipated_energy():
    """The library summary's energy_residual (docs/outputs.md): |E - E0 - (W_tow - W_visc
    - W_slip - W_edge - W_string)| / (W_visc + W_slip), from the summary's own energy_J,
    on a sliding run at M, where W_slip is 40 times W_visc (so the scale cannot drop it).
    rel 1e-12 on the ratio, 1e-9 J on the closure (rounding of the sums)."""
    e = simulate(M, SolverOptions(n=60), t_end=0.5, initial={"psidot0": -2.0}).summary
    w = e["energy_J"]
    assert w["W_slip"] > 10.0 * w["W_visc"] > 0.0                 # a sliding run
    closure = (w["E"] - w["E0"]) - (w["W_tow"] - w["W_visc"] - w["W_slip"] - w["W_edge"]
                                     - w["W_string"])
    assert abs(closure) == pytest.approx(abs(w["residual"]), abs=1e-9)
    assert e["energy_residual"] == pytest.approx(abs(w["residual"])
                                                 / (w["W_visc"] + w["W_slip"]), rel=1e-12)


def test_library_and_cli_summaries_carry_the_flag(tmp_path):
    tight = simulate(M, SolverOptions(energy_tolerance=1e-9), t_end=1.0,
                     initial={"psidot0": -2.0}).summary
    assert tight["accuracy_warning"] is True and tight["energy_tolerance"] == 1e-9
    ok = simulate(M, SolverOptions(), t_end=1.0, initial={"psidot0": -2.0}).summary
    assert ok["accuracy_warning"] is False
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "towedwheel", "simulate", "--params",
                        "scenarios/params/table1_point_M.toml", "--setting",
                        "energy_tolerance=1e-9", "--t-end", "1", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=120,
                       cwd=str(Path(__file__).resolve().parents[1]))
    assert r.returncode == 0 and "warning: the energy residual" in r.stderr


def _core_after_a_step():
    c = binding.Core(M, 40, 2)
    c.start(0.0, 0.0, -2.0, None, M.v, 0.0, 0.0, 0.0, c.default_dt(M.v, 1.0, 5e-3))
    c.set_step_rule(1.0, 5e-3)
    c.driver_reset(0.0)
    assert c.driver_do_step(0.0, 0.01, M.v, 0.0, 0.0, 0.0) == binding.OK
    return c


def test_runaway_step_is_discarded_and_the_state_kept():
    c = _core_after_a_step()
    c.acc[3] += 1e6          # an edge flux no physics gives: the balance is off by 1e6 J
    before = c.st.copy()
    assert c.driver_do_step(0.01, 0.01, M.v, 0.0, 0.0, 0.0) == binding.DISCARD
    assert "runaway state" in c.message() and "not taken" in c.message()
    assert np.array_equal(c.st, before)


def test_non_finite_step_is_discarded_and_the_state_kept():
    c = _core_after_a_step()
    c.y[5] = math.inf        # a deformation no step can continue
    before = c.st.copy()
    assert c.driver_do_step(0.01, 0.01, M.v, 0.0, 0.0, 0.0) == binding.DISCARD
    assert "non-finite state" in c.message() and "not taken" in c.message()
    assert np.array_equal(c.st, before, equal_nan=True)


def test_a_finite_but_absurd_deformation_is_a_non_finite_step():
    """A deformation that is finite but absurd (1e160 m at one node): the step's moment
    overflows the caster's state (psi NaN after one grid step; measured from 1e150 m
    up), so the doStep is a non-finite state: discarded, the state kept, as for an
    infinite one."""
    c = _core_after_a_step()
    c.y[5] = 1e160
    before = c.st.copy()
    assert c.driver_do_step(0.01, 0.01, M.v, 0.0, 0.0, 0.0) == binding.DISCARD
    assert "non-finite state" in c.message() and "not taken" in c.message()
    assert np.array_equal(c.st, before)


def test_no_false_alarm_at_the_start_of_a_run():
    """Started from rest into a hitch sway (the README's quick start: the rig, psidot0 =
    0), the first steps dissipate next to nothing (1e-9 J), so the residual's ratio to it
    is large (1e-2) while the residual itself is 1e-11 J.  The monitor measures against
    at least TW_MONITOR_FLOOR = 1e-2 of the tyre's energy at its friction limit, (mu_s
    F_z)^2 / (2 c_y), c_y = 2 k (a + sigma): no warning, in the C driver and in the
    Python driver of the reference scheme; with that floor removed (tolerance scaled
    down by the same factor) the C driver would have warned."""
    from towedwheel.cosim import CoSimDriver
    from towedwheel.nonlinear import make_solver
    from towedwheel.params import load_params
    from conftest import PARAMS
    p = load_params(PARAMS / "table2_rig.toml")
    ref = 1e-2 * (p.mu_s * p.F_z) ** 2 / (4.0 * p.k * (p.a + p.sigma))
    assert binding.lib.tw_monitor_floor() == 1e-2
    h, worst = 0.01, 0.0
    for opts in (SolverOptions(), SolverOptions(scheme="reference", n=30)):
        d = CoSimDriver(make_solver(p, opts, psidot0=0.0, v=0.6))
        for k in range(3 if opts.scheme == "reference" else 100):
            t = k * h
            warn = d.do_step(t, h, 0.6, 0.05 * math.sin(2 * t), 0.1 * math.cos(2 * t))
            assert warn is None, (opts.scheme, t, warn)
            if opts.scheme == "fast":
                worst = max(worst, d.energy_residual)
    assert worst > 1e-3                       # the ratio alone would have flagged it
    assert ref > 1e-3                         # J: the floor, against residuals of 1e-11 J


def test_python_drivers_monitor_measures_against_its_floor(monkeypatch):
    """The reference scheme's driver (cosim.PythonDriver._monitor, the C driver's
    monitor in Python) warns when the residual exceeds energy_tolerance times the larger
    of the dissipated energy D and the floor (TW_MONITOR_FLOOR of the tyre's energy at
    its friction limit), not D alone: with D a hundredth of the floor, a residual of half
    the floored threshold is silent and one of twice it warns, once.  The energies are
    set (the solver's energy() replaced), the rest is the driver's."""
    from towedwheel.cosim import CoSimDriver
    s = make_solver(M, SolverOptions(scheme="reference", n=21), psidot0=-2.0)
    d = CoSimDriver(s, 0.0)
    ref = binding.lib.tw_monitor_floor() * (M.mu_s * M.F_z) ** 2 / (4.0 * M.k * (M.a + M.sigma))
    tol = s.options.energy_tolerance
    D = 0.01 * ref

    def energy(err):
        return dict(E=1.0 + err, E0=1.0, W_tow=0.0, W_visc=D, W_slip=0.0, W_edge=0.0,
                    W_string=0.0, residual=err)
    for err, warns in ((0.5 * tol * ref, False), (2.0 * tol * ref, True),
                       (4.0 * tol * ref, False)):           # the last: warned once
        monkeypatch.setattr(s, "energy", lambda err=err: energy(err))
        msg = d._monitor(0.0, 1e-3, None, 0)
        assert (msg is not None) == warns, (err / (tol * ref), msg)
    assert 0.5 * tol * ref > 10 * tol * D      # D alone would have warned at the first


# -- the sliding relaxation at its cap (eleventh session) -------------------------------
CAP = 1      # tw_set_relax_cap: one sweep and one solve, which cuts most relaxations of
             # the kicked run at M (its relaxations take 5 or so solves)


def _capped_core(n: int = 41, cap: int = CAP):
    c = binding.Core(M, n, 2)
    c.set_relax_cap(cap)
    c.start(0.0, 0.0, -2.0, None, M.v, 0.0, 0.0, 0.0, c.default_dt(M.v, 1.0, 5e-3))
    c.set_step_rule(1.0, 5e-3)
    c.driver_reset(0.0)
    return c


def test_relaxation_at_its_cap_warns_once_in_the_driver():
    """Both FMUs step through the core's driver (tw_driver_do_step, whose warnings they
    pass on as fmi2Warning: the tests above); a relaxation stopped at its cap with nodes
    beyond their friction limits answers TW_WARNING once, with the count and the cap in
    the message.  The transport's states finish within the default cap (n + 1): a cap of
    one solve (tw_set_relax_cap, a test entry) cuts them."""
    n = 41
    c = _capped_core(n)
    st = [c.driver_do_step(0.01 * i, 0.01, M.v, 0.0, 0.0, 0.0) for i in range(20)]
    assert st.count(binding.WARNING) == 1 and st[0] == binding.WARNING, st
    assert set(st[1:]) == {binding.OK}
    capped = c.relax_capped()
    assert capped >= 1
    assert c.relax_capped() == capped         # the count, not changed by reading it
    c2 = _core_after_a_step()                 # the default cap: none
    for i in range(1, 20):
        assert c2.driver_do_step(0.01 * i, 0.01, M.v, 0.0, 0.0, 0.0) == binding.OK
    assert c2.relax_capped() == 0
    c3 = _capped_core(n)                      # the message of the first doStep's warning
    assert c3.driver_do_step(0.0, 0.01, M.v, 0.0, 0.0, 0.0) == binding.WARNING
    msg = c3.message()
    assert f"cap of {CAP} sweeps" in msg and "warned once" in msg
    assert f"in {c3.relax_capped()} step(s)" in msg
    with pytest.raises(ValueError, match="maxit = 0 is not valid"):
        c3.set_relax_cap(0)


def test_discarded_step_takes_back_its_capped_relaxations():
    """A doStep not taken (the state before it kept) does not count the caps of its
    steps: steps whose relaxation is cut, then (psidot = 1e9 rad/s) a non-finite state a
    few grid steps on; and a runaway energy balance (an edge flux no physics gives), found
    by the monitor after all the doStep's steps.  (Measured with the take-back removed:
    caps left counted in each.)"""
    c = _capped_core()
    c.y[1] = 1e9
    assert c.driver_do_step(0.0, 1.0, M.v, 0.0, 0.0, 0.0) == binding.DISCARD
    assert "non-finite state" in c.message() and c.relax_capped() == 0
    c = _capped_core()
    c.acc[3] += 1e6
    assert c.driver_do_step(0.0, 0.01, M.v, 0.0, 0.0, 0.0) == binding.DISCARD
    assert "runaway state" in c.message() and c.relax_capped() == 0


def _rough_q0(n: int, seed: int = 0) -> np.ndarray:
    """A deformation rough from node to node: a wave with 0.1 mm of noise at each node."""
    x = np.linspace(-M.a, M.a, n)
    return 0.003 * np.sin(40 * x) + 1e-4 * np.random.default_rng(seed).standard_normal(n)


def test_summary_counts_capped_relaxations_and_refine_does_not_rerun_for_them(monkeypatch):
    from towedwheel.nonlinear import fast
    # a rough start finishes within the default cap (the stopped nodes do not join again
    # once a relaxation has taken maxit / 4 solves: tw_relax.c TW_REJOIN_AFTER)
    rough = simulate(M, SolverOptions(), t_end=1.0,
                     initial={"psidot0": -2.0, "q0": _rough_q0(97)}).summary
    assert rough["relaxation_capped"] == 0 and "relaxation_capped_note" not in rough
    ok = simulate(M, SolverOptions(), t_end=1.0, initial={"psidot0": -2.0}).summary
    assert ok["relaxation_capped"] == 0 and ok["accuracy_warning"] is False
    setup = fast.FastScheme._setup

    def capped_setup(self, n):
        setup(self, n)
        self.core.set_relax_cap(CAP)
    monkeypatch.setattr(fast.FastScheme, "_setup", capped_setup)
    cut = simulate(M, SolverOptions(), t_end=1.0, initial={"psidot0": -2.0}).summary
    assert cut["n"] == 97 and cut["relaxation_capped"] >= 1
    assert cut["accuracy_warning"] is True
    assert f"in {cut['relaxation_capped']} step(s)" in cut["relaxation_capped_note"]
    # 1 s: shorter than EST_SETTLE natural periods, the estimate not judged; the residual
    # below its tolerance: the cap alone warns, and a finer step would not mend it
    assert cut["energy_residual"] < cut["energy_tolerance"]
    ref = simulate(M, SolverOptions(), t_end=1.0, refine=2,
                   initial={"psidot0": -2.0}).summary
    assert len(ref["refinements"]) == 1 and "not re-run" in ref["refine_note"]
    monkeypatch.undo()
    nosl = simulate(M, SolverOptions(sliding=False), t_end=0.2).summary
    assert nosl["relaxation_capped"] == 0
    refs = simulate(M, SolverOptions(scheme="reference", n=30), t_end=0.02,
                    initial={"psidot0": -2.0}).summary
    assert refs["relaxation_capped"] == 0 and "relaxation_capped_note" not in refs
    assert refs["accuracy_warning"] is False


def test_reference_scheme_counts_relaxations_cut_at_its_sub_step_cap(monkeypatch):
    """The reference's explicit relaxation (the oracle) says when it ran out of
    sub-steps (max_substeps) before its force residual fell below relax_tol: counted per
    step, the same through step() and run(), in the summary with its own cap named."""
    from towedwheel.nonlinear import reference
    o = SolverOptions(scheme="reference", n=30)
    a = make_solver(M, o, psidot0=-2.0)
    a.run(40, every=40)
    # the kick slides nodes in every step, and the explicit relaxation takes many
    # sub-steps: a normal run reaches none of its caps
    assert a.relaxation_capped() == (0, None) and a.nrelax > 40 * 3
    b = make_solver(M, o, psidot0=-2.0)
    b.max_substeps = 3          # every step's relaxation is cut after 3 sub-steps
    b.run(40, every=40)
    c = make_solver(M, o, psidot0=-2.0)
    c.max_substeps = 3
    for _ in range(40):
        c.step()
    assert b.relaxation_capped() == c.relaxation_capped() == (40, None)
    assert b.nrelax == c.nrelax == 40 * 3
    # a cap that a step's relaxation never reaches is not counted (the residual test
    # ends it first): the largest sub-step count of one step as the cap
    d = make_solver(M, o, psidot0=-2.0)
    per_step = []
    for _ in range(40):
        k = d.nrelax
        d.step()
        per_step.append(d.nrelax - k)
    e = make_solver(M, o, psidot0=-2.0)
    e.max_substeps = max(per_step) + 1
    e.run(40, every=40)
    assert e.relaxation_capped() == (0, None) and e.nrelax == d.nrelax
    # the Python driver of the reference scheme (the C driver's monitor): a doStep whose
    # relaxations were cut warns once, with the count; a doStep not taken takes its count
    # back
    from towedwheel.cosim import CoSimDriver
    f = make_solver(M, o, psidot0=-2.0)
    f.max_substeps = 3
    d = CoSimDriver(f)
    warns = [d.do_step(0.005 * i, 0.005, M.v) for i in range(4)]
    assert warns[0] is not None and warns[1:] == [None] * 3, warns
    assert "cap of 3 explicit sub-steps" in warns[0] and "(warned once)" in warns[0]
    assert f"in {round(0.005 / f.dt)} step(s)" in warns[0]
    n_cut = f.ncap
    assert n_cut == f.nsteps
    f.y[1] = 1e9                               # the next step diverges: not taken
    with pytest.raises(ParameterError, match="non-finite"):
        d.do_step(0.02, 0.005, M.v)
    assert f.ncap == n_cut
    g = make_solver(M, o, psidot0=-2.0)        # the default cap: no warning
    dg = CoSimDriver(g)
    assert [dg.do_step(0.005 * i, 0.005, M.v) for i in range(2)] == [None, None]
    monkeypatch.setattr(reference.ReferenceScheme, "max_substeps", 3)
    cut = simulate(M, o, t_end=0.02, initial={"psidot0": -2.0}).summary
    assert cut["relaxation_capped"] == cut["steps"] and cut["accuracy_warning"] is True
    assert "(3 explicit sub-steps)" in cut["relaxation_capped_note"]


# -- beyond the friction limit (docs/nonlinear_model.md, "Beyond the friction limit") ---
from _sets import FAR, NEAR  # noqa: E402  (beyond the friction limit)


def _driver_messages(p, steps, h, **opts):
    from towedwheel.cosim import CoSimDriver
    d = CoSimDriver(make_solver(p, SolverOptions(**opts), psi0=0.05))
    return [m for k in range(steps) if (m := d.do_step(h * k, h, v=p.v))]


@pytest.mark.parametrize("p, ratio", [(FAR, (90.0, 120.0)), (NEAR, (1.3, 1.5))])
def test_beyond_the_friction_limit_the_model_says_so_once(p, ratio):
    """With sliding the ground holds at most mu_s F_z; a run whose |F_y| exceeds it (the
    tails' damping of eq. (1)) warns once through the driver (the FMUs' path), with the
    largest |F_y|, and the library's summary says so; the ratio's band is this set's
    measured value (110 and 1.40) within the rounding of the parameters above."""
    lim = p.mu_s * p.F_z
    r = simulate(p, SolverOptions(), t_end=0.05, initial={"psi0": 0.05})
    s = r.summary
    assert s["friction_exceeded"] is True
    assert ratio[0] < s["F_y_max_N"] / lim < ratio[1]
    assert s["F_y_max_N"] == float(np.abs(r.outputs["F_y"]).max())
    assert "above the friction limit mu_s F_z" in s["friction_note"]
    msgs = _driver_messages(p, 5, 0.01, energy_tolerance=0.0)
    fz = [m for m in msgs if "friction limit" in m]
    assert len(fz) == 1 and "warned once" in fz[0], msgs
    assert f"{lim:.4g} N" in fz[0]
    F = np.abs(r.outputs["F_y"])
    # the |F_y| it reports is the largest of the run up to its time: simulate's steps are
    # the driver's (the rule's step at the same constant speed); 5e-4: printed to 4
    # digits; 1e-5: the time printed to 6
    t_w = float(re.search(r"by t = ([0-9.e+-]+) s", fz[0]).group(1))
    reached = float(re.search(r"reached ([0-9.e+-]+) N", fz[0]).group(1))
    assert reached == pytest.approx(F[r.time <= t_w * (1 + 1e-5)].max(), rel=5e-4), fz[0]
    # the note's first crossing: the first recorded |F_y| above the limit, none before it
    # (the near set crosses 0.4 ms in and peaks at 1.4 ms; the far one starts above it)
    t1 = float(re.search(r"first above the limit at t = ([0-9.e+-]+) s",
                         s["friction_note"]).group(1))
    j = int(np.argmin(np.abs(r.time - t1)))
    assert F[j] > lim * (1 + 1e-9) and np.all(F[:j] <= lim * (1 + 1e-9)), s["friction_note"]


def test_within_the_friction_limit_or_without_sliding_nothing_is_said():
    """Point M at the defaults peaks at 0.74 mu_s F_z (the envelope's five sets at
    0.16-0.74): no friction warning.  Without sliding no friction limit applies: the far
    set exceeds mu_s F_z a hundredfold and nothing is said about it."""
    r = simulate(M, SolverOptions(), t_end=20.0, initial={"psidot0": -2.0})
    assert r.summary["friction_exceeded"] is False
    assert 0.5 < r.summary["F_y_max_N"] / (M.mu_s * M.F_z) < 1.0
    r = simulate(FAR, SolverOptions(sliding=False), t_end=0.05, initial={"psi0": 0.05})
    assert r.summary["friction_exceeded"] is False and "friction_note" not in r.summary
    assert r.summary["F_y_max_N"] > 10 * FAR.mu_s * FAR.F_z
    msgs = _driver_messages(FAR, 5, 0.01, sliding=False, energy_tolerance=0.0)
    assert not [m for m in msgs if "friction limit" in m], msgs


def test_the_python_driver_warns_beyond_the_friction_limit_as_the_core():
    """The reference scheme through the Python driver (the C monitor mirrored) at the near
    set: its initial |F_y| is 0.81 mu_s F_z, the first doStep takes it to 1.40 (the fast
    scheme's 1.40 too): the same warning, once, with the largest |F_y| of the steps."""
    from towedwheel.cosim import PythonDriver
    lim = NEAR.mu_s * NEAR.F_z
    d = PythonDriver(make_solver(NEAR, SolverOptions(scheme="reference", n=21,
                                                     energy_tolerance=0.0), psi0=0.05))
    assert 0.7 < d.f_max / lim < 0.9
    msgs = [d.do_step(0.001 * k, 0.001, v=NEAR.v) for k in range(3)]
    assert msgs[1:] == [None, None] and "friction limit" in msgs[0], msgs
    assert "warned once" in msgs[0] and f"{lim:.4g} N" in msgs[0]
    assert 1.3 < d.f_max / lim < 1.5


def test_the_cli_prints_the_friction_warning(tmp_path):
    """The CLI's summary line is followed by the friction-limit warning (stderr) and the
    summary file carries the flag and the note."""
    import contextlib
    import io
    import json

    from towedwheel.cli import main
    err = io.StringIO()
    sets = sum((["--set", f"{k}={getattr(FAR, k)}"] for k in FAR.__dataclass_fields__), [])
    with contextlib.redirect_stderr(err):
        main(["simulate", "--params", "table1_point_M", *sets, "--t-end", "0.05",
              "--psi0", "0.05", "--psidot0", "0", "--out", str(tmp_path), "--no-progress"])
    lines = [ln for ln in err.getvalue().splitlines() if "friction limit" in ln]
    assert len(lines) == 1 and lines[0].startswith("towedwheel: warning: the lateral force")
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["friction_exceeded"] is True and s["friction_note"] in lines[0]


def test_the_fmus_warn_beyond_the_friction_limit_once(fmu_dir):
    """Both FMUs (the core's driver): fmi2Warning once with the friction-limit message,
    then fmi2OK; the other monitors off or not yet judging (energy_tolerance 0; the
    estimate is judged after ten natural periods, 0.2 s here)."""
    log = Logger()
    start = {k: getattr(FAR, k) for k in FAR.__dataclass_fields__ if k != "v"}
    start.update(v_hitch_x=FAR.v, psi0=0.05, energy_tolerance=0.0)
    fmu, vr = slave(fmu_dir, logger=log, start=start)
    st, _ = _statuses(fmu, vr, 5, 1e-3)
    assert st[0] == 1 and set(st[1:]) == {0}, st          # fmi2Warning, then fmi2OK
    warns = [m for s, m in log.messages if s == 1]
    assert len(warns) == 1 and "above the friction limit mu_s F_z = 464.4 N" in warns[0]
    close(fmu)
