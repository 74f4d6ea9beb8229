"""Solver interface: state roll-back, advance(h), inputs, errors, hitch motion, CLI."""

import argparse
import json
import math

import numpy as np
import pytest
from towedwheel.nonlinear import cli as nlcli
from towedwheel.nonlinear import make_solver, simulate
from towedwheel.nonlinear.model import OUTPUT_NAMES
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import ParameterError, TowedWheelParams, load_params

M = TowedWheelParams()


@pytest.mark.parametrize("scheme", ["fast", "reference"])
def test_get_set_state_rolls_back_bitwise(scheme):
    s = make_solver(M, SolverOptions(scheme=scheme, n=40), psidot0=-2.0)
    for _ in range(50):
        s.step()
    st = json.loads(json.dumps(s.get_state()))          # plain JSON round trip
    for _ in range(30):
        s.step()
    y1, out1, acc1, t1 = s.y.copy(), s.out.copy(), s.acc.copy(), s.t
    s.set_state(st)
    for _ in range(30):
        s.step()
    assert np.array_equal(s.y, y1) and np.array_equal(s.out, out1)   # bitwise
    assert np.array_equal(s.acc, acc1) and s.t == t1


def test_time_is_step_counter_times_dt_and_advance_is_exact():
    s = make_solver(M, SolverOptions(n=40), psidot0=-2.0)
    for _ in range(7):
        s.step()
    assert s.t == 7 * s.dt                                  # t = t0 + i dt exactly
    t0 = s.t
    k0 = s.nsteps
    s.advance(0.01, M.v)
    assert s.t == t0 + 0.01                                 # exact interval
    # in equal sub-steps no longer than the rule's step, as few as that allows
    m = s.nsteps - k0
    assert 0.01 / m <= s.dt * (1 + 1e-12) and (m == 1 or 0.01 / (m - 1) > s.dt), (m, s.dt)
    s.advance(0.0123, M.v, 0.0, 0.0)
    assert abs(s.t - (t0 + 0.0223)) < 1e-15


def test_batch_run_equals_single_steps():
    a = make_solver(M, SolverOptions(n=40), psidot0=-2.0)
    b = make_solver(M, SolverOptions(n=40), psidot0=-2.0)
    a.run(100)
    for _ in range(100):
        b.step()
    assert np.array_equal(a.y, b.y) and np.array_equal(a.out, b.out)


def test_core_run_refuses_a_record_buffer_that_is_too_short():
    """The compiled core's batch run (binding.Core.run, tw_run) writes one row of outputs
    every ``every`` steps, nsteps // every rows: a buffer one row short is a ValueError
    before the C code is called (it would write past the buffer's end), nothing written;
    a buffer of the right size is filled, its last row the outputs after the last step
    (exact: a copy)."""
    from towedwheel._native import binding
    c = binding.Core(M, 40, 2)
    x = np.linspace(-M.a, M.a, 40)
    c.start(0.0, 0.01, -2.0, (M.l - x) * 0.01, M.v, 0.0, 0.0, 0.0, 1e-4)
    nsteps, every = 30, 3
    # the short buffer a view of a longer array: a write past its end lands in memory
    # this test owns (and is seen there), not in the heap's bookkeeping
    room = np.zeros((nsteps // every + 1, binding.NOUT))
    with pytest.raises(ValueError, match="rec must be"):
        c.run(nsteps, every, room[:nsteps // every - 1], M.v, 0.0, 0.0, 0.0)
    assert not room.any()                   # refused before anything was written
    rec = np.full((nsteps // every, binding.NOUT), np.nan)
    done, _ = c.run(nsteps, every, rec, M.v, 0.0, 0.0, 0.0)
    assert done == nsteps and np.isfinite(rec).all()
    assert np.array_equal(rec[-1], c.out)


@pytest.mark.parametrize("bad", [dict(v=-2000.0), dict(v=float("nan")), dict(w=float("inf")),
                                 dict(wdot=float("nan"))])
def test_bad_inputs_raise_parameter_error(bad):
    inputs = dict(v=M.v, w=0.0, wdot=0.0)
    inputs.update(bad)
    with pytest.raises(ParameterError) as e:
        simulate(M, SolverOptions(n=20), t_end=0.1, inputs=inputs)
    assert list(bad)[0] in str(e.value)                     # names the input


def test_bad_input_later_in_time_raises_not_nan():
    vfun = lambda t: M.v if t < 0.05 else -2000.0
    with pytest.raises(ParameterError, match="input 'v'"):
        simulate(M, SolverOptions(n=20), t_end=0.2, inputs=dict(v=vfun))
    s = make_solver(M, SolverOptions(n=20))
    with pytest.raises(ParameterError, match="input 'v'"):
        s.advance(0.01, float("nan"))
    assert np.all(np.isfinite(s.y))


@pytest.mark.parametrize("kw,name", [(dict(n=5), "n"), (dict(scheme="rk4"), "scheme"),
                                     (dict(n=10.5), "n"), (dict(dt=-1.0), "dt"),
                                     (dict(sliding="yes"), "sliding")])
def test_bad_options(kw, name):
    with pytest.raises(ParameterError, match=name):
        SolverOptions(**kw)


def test_bad_parameters():
    with pytest.raises(ParameterError, match="sigma"):
        make_solver(M.replace(sigma=0.0))
    with pytest.raises(ParameterError, match="psidot0"):
        make_solver(M, psidot0=float("nan"))


@pytest.mark.parametrize("scheme", ["fast", "reference"])
def test_standstill_with_sliding_is_finite(scheme):
    # the reference's explicit relaxation is slow at large slip: short, coarse run
    n, t_end = (100, 0.5) if scheme == "fast" else (20, 0.05)
    res = simulate(M.replace(v=0.0), SolverOptions(scheme=scheme, n=n), t_end=t_end,
                   initial=dict(psidot0=-2.0))
    assert all(np.all(np.isfinite(res[k])) for k in OUTPUT_NAMES)


def test_zero_hitch_motion_is_the_paper_model():
    a = simulate(M, SolverOptions(n=50), t_end=1.0, initial=dict(psidot0=-2.0))
    b = simulate(M, SolverOptions(n=50), t_end=1.0, initial=dict(psidot0=-2.0),
                 inputs=dict(v=M.v, w=0.0, wdot=0.0))
    assert np.array_equal(a["psi"], b["psi"])


def test_constant_hitch_velocity_aligns_caster_with_pin_velocity():
    """Steady pin velocity (v, w): stationary rolling has tan psi = w / v, q = 0.
    At l = 0.3 m (linearly stable) the motion settles there."""
    p = M.replace(l=0.3)
    w = 0.03
    res = simulate(p, SolverOptions(sliding=False), t_end=20.0,
                   inputs=dict(v=p.v, w=w, wdot=0.0))
    assert abs(res["psi"][-1] - math.atan2(w, p.v)) < 1e-4   # rad
    assert abs(res["q_L"][-1]) < 1e-5                         # m


@pytest.mark.parametrize("sliding", [False, True])
def test_energy_balance_with_hitch_motion(sliding):
    A, f = 0.01, 1.5       # pin lateral oscillation: w = A 2 pi f cos(2 pi f t)
    om = 2 * math.pi * f
    # n = 200: at n = 100 without sliding this forced run closes to 1.2e-3 only
    res = simulate(M, SolverOptions(sliding=sliding, n=200), t_end=10.0,
                   inputs=dict(v=M.v, w=lambda t: A * om * math.cos(om * t),
                               wdot=lambda t: -A * om * om * math.sin(om * t)))
    e = res.energy
    assert abs(e["residual"]) < 1e-3 * (e["W_visc"] + e["W_slip"])   # < 1e-3 of dissipation



def test_energy_balance_with_hitch_motion_without_sliding_converges_with_the_mesh():
    """The forced run of test_energy_balance_with_hitch_motion without sliding, at n =
    200 and 400 (the rule's dt): within a step the outflow edge node's slope is the start
    cubic's at the characteristic's foot rotated by the step's psi increment dp
    (tw_step.c foot_slopes, W_edge's Simpson end node).  Measured: residual 2.9e-5 and
    2.2e-5 of the dissipation; with the end's slope rotated by the mid-step increment
    dm ~ dp/2, 2.0e-4 at both (not converging with the mesh).  The band 1e-4 is 3.4x and
    4.5x above the measurements and 2x below that defect."""
    A, f = 0.01, 1.5
    om = 2 * math.pi * f
    for n in (200, 400):
        res = simulate(M, SolverOptions(sliding=False, n=n), t_end=10.0,
                       inputs=dict(v=M.v, w=lambda t: A * om * math.cos(om * t),
                                   wdot=lambda t: -A * om * om * math.sin(om * t)))
        e = res.energy
        assert abs(e["residual"]) < 1e-4 * (e["W_visc"] + e["W_slip"]), (n, e)


def test_energy_balance_closes_at_a_small_amplitude_where_only_the_edges_slide():
    """The rig (Table 2) at 0.1 m/s from psi(0) = 1e-5 rad at rest, 1 s: only the two edge
    nodes slide (p_cr = 0 there), every step, and the relaxation leaves a kink at each.
    P_edge's tail term must take q' from the transport's cubic at the outflow edge (the
    rate at which the tails' energy k sigma q_e^2/2 changes in the scheme): with the
    forces' 4th-order slope the balance missed 8.1 % of the towing work at every mesh and
    step (n = 97 ... 385, dt down to dt/16: -2.07e-11 ... -2.24e-11 J of 2.56e-10 J).
    Measured now: 1.7e-3, 7.1e-4 of W_tow (the rule's n and dt; dt/4), so the bands, 5e-3
    and 2.5e-3, are 3x above the measurements and 16x and 32x below the defect.  Linear
    in the amplitude squared: the same fractions at any smaller psi(0)."""
    p = load_params("table2_rig").replace(v=0.1)
    fractions = []
    for div in (1, 4):
        base = make_solver(p, SolverOptions(error_estimate=False), psi0=1e-5, psidot0=0.0)
        s = make_solver(p, SolverOptions(n=base.n, dt=base.dt / div, error_estimate=False),
                        psi0=1e-5, psidot0=0.0)
        k = int(round(1.0 / s.dt))
        s.run(k, every=k)
        e = s.energy()
        assert np.max(np.abs(s.out[8])) > 0.0       # slide_frac: the edges slide
        fractions.append(abs(e["residual"]) / e["W_tow"])
    assert fractions[0] < 5e-3 and fractions[1] < 2.5e-3, fractions


def test_energy_balance_of_the_castor_without_sliding_is_within_the_tolerance():
    """The wheelchair castor at its defaults without sliding, the envelope's kick
    (psidot(0) = -5 rad/s, 2 s): an accurate run (estimate 2.3e-3) whose residual was
    1.27e-2 with the 4th-order edge slope in P_edge, above the tolerance 5e-3: a false
    alarm.  Measured with the transport's slope: 1.26e-4; the band 1e-3 is 8x above it
    and 13x below the defect."""
    p = load_params("wheelchair_castor_2ms")
    r = simulate(p, SolverOptions(sliding=False), t_end=2.0, initial={"psidot0": -5.0})
    assert r.summary["energy_residual"] < 1e-3
    assert not r.summary["accuracy_warning"]

def test_cli_simulate_writes_csv_and_summary(tmp_path, table1_path):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    nlcli.register(sub)
    out, summ, fig = tmp_path / "result.csv", tmp_path / "summary.json", tmp_path / "result.png"
    args = parser.parse_args(["simulate", "--params", str(table1_path), "--set", "b=99.63",
                              "--t-end", "2", "--out", str(tmp_path), "--plot"])
    assert args.func(args) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "time"
    for name in ("psi", "psidot", "q_L", "q_R", "F_y", "M_z", "F_hitch_x", "F_hitch_y",
                 "slide_frac", "P_tow", "P_visc", "P_slip", "E_stored"):
        assert name in header
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape[1] == len(header) and np.all(np.isfinite(data))
    s = json.loads(summ.read_text())
    for key in ("amplitude_rad", "frequency_hz", "q_max_m", "growth_rate_per_s",
                "mean_slip_power_w", "energy_residual", "wall_s", "realtime_factor"):
        assert key in s
    assert fig.stat().st_size > 0


def test_simulate_summary_keys_are_in_docs_outputs(tmp_path, table1_path):
    """probe21b: summary.json held keys that docs/outputs.md's table for `simulate --out`
    did not list (scheme, sliding, sliding_rule, cfl, t_end_s): every top-level key, and
    its note keys (<name>_note), is a row of that table now; result.csv's header is
    summary.json's `units`, every column with its unit."""
    import re
    from pathlib import Path
    from towedwheel.cli import main
    assert main(["simulate", "--params", str(table1_path), "--t-end", "1", "--out",
                 str(tmp_path), "--no-progress"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    doc = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    table = doc[doc.index("## `towedwheel simulate --out DIR`"):
                doc.index("## `towedwheel scenario run NAME`")]
    documented = {k for row in table.splitlines() if row.startswith("| `")
                  for k in re.findall(r"`([A-Za-z_0-9]+)`", row.split("|")[1])}
    missing = [k for k in s if k not in documented
               and not (k.endswith("_note") and f"`{k}`" in table)]
    assert not missing, f"summary.json keys not in docs/outputs.md: {missing}"
    header = (tmp_path / "result.csv").read_text().splitlines()[0].split(",")
    assert header == list(s["units"])


def test_cli_parameter_error_exit_code(tmp_path, table1_path, capsys):
    from towedwheel.cli import main
    pytest.importorskip("towedwheel.linear.cli")
    rc = main(["simulate", "--params", str(table1_path), "--set=v=-1", "--t-end", "1",
               "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "'v'" in capsys.readouterr().err


def test_summary_is_the_recorded_outputs_over_its_window():
    """The summary's window numbers are the recorded outputs' over the last 12 s (or the
    whole run where it is shorter, which window_s then says): the amplitude (half the
    peak-to-peak psi), q_max_m (largest q_absmax), mean_slip_power_w (the mean of P_slip);
    energy_residual = |residual| / (W_visc + W_slip).  Exact (the same operations).  The
    caravan's caster decays from psi = 0.02 rad to rest within 8 s, so over 20 s the
    window's values differ from the whole run's by orders of magnitude."""
    from towedwheel.scenarios.envelope import envelope_params
    p = envelope_params("caravan")
    for t_end in (20.0, 3.0):
        r = simulate(p, SolverOptions(), t_end=t_end, initial={"psi0": 0.02})
        s, o = r.summary, r.outputs
        sel = r.time >= r.time[-1] - 12.0
        assert s["window_s"] == min(12.0, r.time[-1] - r.time[0])
        assert s["amplitude_rad"] == 0.5 * (o["psi"][sel].max() - o["psi"][sel].min())
        assert s["q_max_m"] == np.max(o["q_absmax"][sel])
        assert s["mean_slip_power_w"] == np.mean(o["P_slip"][sel])
        e = s["energy_J"]
        assert s["energy_residual"] == abs(e["residual"]) / (e["W_visc"] + e["W_slip"])
        if t_end == 20.0:
            assert s["q_max_m"] < 1e-6 * np.max(o["q_absmax"])
            assert s["mean_slip_power_w"] < 1e-6 * np.mean(o["P_slip"])
        else:
            assert s["window_s"] < 3.1


def test_mean_hitch_power_equals_towing_power_on_periodic_orbit():
    """F_hitch . v_A and P_tow differ by a time derivative: equal means over periods."""
    r = simulate(M, SolverOptions(sliding=False), t_end=40.0, initial=dict(psidot0=-2.0))
    T = 1.0 / r.summary["frequency_hz"]
    sel = r.time > r.time[-1] - 16 * T
    p_hitch = np.mean(r["F_hitch_x"][sel] * M.v)
    p_tow = np.mean(r["P_tow"][sel])
    assert abs(p_hitch - p_tow) < 1e-3 * abs(p_tow)            # 0.1 %
    p_out = np.mean(r["P_visc"][sel] + r["P_edge"][sel])
    assert abs(p_out - p_tow) < 1e-2 * abs(p_tow)              # balance on the orbit, 1 %


def test_q_field_recording():
    r = simulate(M, SolverOptions(n=30), t_end=0.5, initial=dict(psidot0=-2.0), q_every=5)
    assert r.q_field.shape == (len(r.q_time), 30)
    assert np.array_equal(r.q_field[-1], r.q_final)
    j = 7                                           # row j is the state after 5 j steps
    assert abs(r.q_time[j] - r.time[5 * j]) < 1e-12
    assert r.q_field[j][0] == r["q_R"][5 * j] and r.q_field[j][-1] == r["q_L"][5 * j]


@pytest.mark.parametrize("n", [30, 100])
@pytest.mark.parametrize("shape", ["wave", "ramp_to_L"])
def test_direct_relaxation_properties(shape, n):
    """After the relaxation: moving nodes have p_req = sign p_d, sticking ones
    |p_req| <= p_cr, the moving nodes' net moves go against their friction force (to
    3e-5 m, below), and the jump's energy identity holds to rounding.  Two families of
    smooth profiles, ten of each: a wave with a tilt (runs inside the patch and at both
    edges), and a ramp rising towards L (the run at L grows to the left node by node:
    grow_left; the mutation c_grow_left_subst fails all four cases).  (Profiles rough
    from node to node, 1e-4 m of noise at each, can reach the solve cap of n + 1 before
    the equilibrium, before the kernel's fourth round as after it: not a state the
    transport produces.)"""
    from towedwheel._native import binding
    from towedwheel.nonlinear import _kernels as K  # energies: the reference's
    from towedwheel.nonlinear.model import Mesh
    m = Mesh(M, n)
    pi = lambda q: K.stored_energy(0.0, q, m.W, m.par) + K.string_energy(q, m.par)
    solves = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        if shape == "wave":
            q = 0.003 * np.sin(40 * m.x + seed) + 0.002 * rng.standard_normal() * m.x / M.a
        else:
            q = 0.004 * rng.uniform(0.5, 2) * np.clip(
                m.x / M.a - rng.uniform(-0.5, 0.8), 0, None) ** rng.uniform(1, 3)
        Dq = 0.05 * rng.standard_normal() * (1 + m.x)
        q1 = q.copy()
        Wsl, Wjv, dEs, nsolve, A, S, sgn, capped = binding.relax_direct(
            q1, Dq, m.W, m.pcr, m.pd, m.par, 1e-9 * m.pscale, n + 1)
        assert nsolve <= n and not capped, (seed, nsolve)   # finished, not at the cap
        solves += int(nsolve)
        preq = np.array([K.grad_pi(q1, i, m.W, m.par) / m.W[i] for i in range(n)]) + M.b * Dq
        assert abs(pi(q) - pi(q1) - (Wjv + Wsl)) < 1e-12 * max(1.0, pi(q))  # energy identity
        assert abs(dEs - (K.string_energy(q1, m.par) - K.string_energy(q, m.par))) < 1e-14
        moving = A
        assert np.allclose(preq[moving], sgn[moving] * m.pd[moving], rtol=1e-9, atol=1e-6)
        assert np.all(np.abs(preq[~S]) <= m.pcr[~S] * (1 + 1e-9) + 1e-6)  # N/m
        # each solve's nodes move against their friction force (checked per solve); the
        # net move of a node that several solves moved can end slightly the other way:
        # measured at 3 of these 40 profiles, at most 2.2e-5 m (the relaxation before the
        # kernel's fourth round the same, to the last digits; docs/nonlinear_model.md)
        assert np.all((q - q1)[moving] * sgn[moving] >= -3e-5)     # m
    # the work (a count, not a time): solves and growth steps over the ten profiles, at
    # most 1.5 times the measured (wave / ramp: 51 / 45 at n = 30, 52 / 66 at n = 100);
    # the relaxation before the left growth (a full solve for each node joining on the
    # left) took 104 / 101 and 281 / 307
    measured = {("wave", 30): 51, ("ramp_to_L", 30): 45, ("wave", 100): 52,
                ("ramp_to_L", 100): 66}
    assert solves <= 1.5 * measured[shape, n], solves


def test_direct_relaxation_entry_refuses_a_non_uniform_mesh_by_name():
    """The test entry tw_relax_direct builds its pivots for a uniform mesh: weights of
    another mesh are refused as such (ValueError naming W), not reported as out of
    memory, and q is left as it was."""
    from towedwheel._native import binding
    from towedwheel.nonlinear.model import Mesh
    m = Mesh(M, 30)
    W = m.W.copy()
    W[7] *= 1.01
    q = 0.003 * np.sin(40 * m.x)
    q1 = q.copy()
    with pytest.raises(ValueError, match="uniform mesh"):
        binding.relax_direct(q1, np.zeros(30), W, m.pcr, m.pd, m.par, 1e-9 * m.pscale, 31)
    assert np.array_equal(q1, q)


@pytest.mark.parametrize("n", [30, 100])
def test_direct_relaxation_finishes_rough_profiles_and_says_when_it_is_cut(n):
    """Waves with noise at each node (0, 1e-6, 1e-5, 1e-4 m), with the production cap
    n + 1 and with caps of 1 to 10 solves.

    - The flag ``capped`` (tw_relax.c: the iteration cut at its cap, nsolve >= maxit, and
      q not its fixed point) is set exactly when the result is not the friction
      equilibrium: a moving node off sign p_d, or a node that did not slide above p_cr
      (to 1e-9 of the force scale, as the relaxation's own onset test).  Small caps cut
      the noisy profiles, some at their fixed point by chance.
    - With the cap n + 1 every profile finishes at its fixed point.  Before the rule that
      a node stopped (moving against its friction force) does not join again once the
      relaxation has taken maxit / 4 solves (TW_REJOIN_AFTER), the active set cycled on
      the rough ones, and no cap helped: with 1e-4 m, 37 / 36 / 36 of 40 waves capped at
      n = 30 with caps of n + 1, 4n + 4, 50n sweeps, 40 / 40 / 40 at n = 100; with 1e-5 m
      11 of 20 over both meshes.  Now (measured): at most 25 solves at n = 30, 78 at
      n = 100 for the rough ones.  The run's count and warning of caps:
      tests/test_accuracy_monitor.py."""
    from towedwheel._native import binding
    from towedwheel.nonlinear import _kernels as K
    from towedwheel.nonlinear.model import Mesh
    m = Mesh(M, n)
    tiny = 1e-9 * m.pscale                                        # N/m
    count: dict = {}
    worst = cut_fixed = 0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        noise = (0.0, 1e-6, 1e-5, 1e-4)[seed % 4]                 # m
        q = 0.003 * np.sin(40 * m.x + seed) + noise * rng.standard_normal(n)
        Dq = 0.05 * rng.standard_normal() * (1 + m.x)
        for cap in (1, 3, 10, n + 1):
            q1 = q.copy()
            *_, nsolve, A, S, sgn, capped = binding.relax_direct(
                q1, Dq, m.W, m.pcr, m.pd, m.par, tiny, cap)
            preq = (np.array([K.grad_pi(q1, i, m.W, m.par) / m.W[i] for i in range(n)])
                    + M.b * Dq)
            off = bool(np.any(np.abs(preq[A] - sgn[A] * m.pd[A]) > tiny)
                       or np.any(np.abs(preq[~S]) > m.pcr[~S] + tiny))
            assert capped == off, (seed, noise, cap, capped, off)
            count[noise, cap, capped] = count.get((noise, cap, capped), 0) + 1
            cut_fixed += nsolve >= cap and not capped      # cut, at its fixed point
            if cap == n + 1 and noise >= 1e-5:
                worst = max(worst, nsolve)
    for noise in (0.0, 1e-6, 1e-5, 1e-4):
        assert count.get((noise, n + 1, True), 0) == 0, noise      # all finish
    assert sum(v for (_, c, k), v in count.items() if c < n + 1 and k) > 0  # some cut
    assert cut_fixed > 0
    # the work (a count): at most 1.5x the measured solves of the rough ones
    assert worst <= 1.5 * {30: 25, 100: 78}[n], worst


# -- summary: no frequency of noise, reasons for null values (issue 10) ------------------
def test_window_frequency_null_for_decayed_run_with_reason():
    from towedwheel.nonlinear.simulate import DECAYED, window_frequency
    t = np.arange(0.0, 60.0, 1e-3)
    f0 = 2.0
    live = np.exp(-0.05 * t) * np.sin(2 * np.pi * f0 * t)
    f, note = window_frequency(t, live, 12.0)
    assert note is None and abs(f - f0) < 1e-3      # 12 s window: peak within 1 mHz
    dead = np.exp(-1.0 * t) * np.sin(2 * np.pi * f0 * t)   # e^-48 ~ 1e-21 in the window
    f, note = window_frequency(t, dead, 12.0)
    assert f is None and note.startswith("decayed") and f"{DECAYED:g}" in note
    # a run that never moved (psi = 0 throughout) did not decay: it says so (probe22a
    # found it called "decayed")
    f, note = window_frequency(t, np.zeros_like(t), 12.0)
    assert f is None and note == "no oscillation: psi is 0 throughout the run"


def test_growth_rate_null_comes_with_a_reason():
    from towedwheel.nonlinear.simulate import growth_rate_note
    t = np.arange(0.0, 30.0, 1e-3)
    rate, note = growth_rate_note(t, np.exp(0.1 * t) * np.sin(2 * np.pi * 2.0 * t))
    assert note is None and abs(rate - 0.1) < 2e-3  # extrema-based fit of e^{0.1 t}
    rate, note = growth_rate_note(t, np.exp(-0.1 * t) * np.sin(2 * np.pi * 2.0 * t))
    assert rate is None and note


def test_mesh_bound_is_ten_points():
    """n is 0 (the rule) or an integer in [10, 5000] (SolverOptions' documented range):
    the bound n = 10 itself is accepted and steps, the next integer below it, n = 9, is
    refused with a message naming n (as test_declared_ranges does for the declared
    ranges; integers, so no tolerance)."""
    s = make_solver(M, SolverOptions(n=10), psidot0=-2.0)
    s.advance(0.01, M.v)
    assert s.n == 10 and np.all(np.isfinite(s.y))
    with pytest.raises(ParameterError, match="'n' = 9 is out of range"):
        SolverOptions(n=9)


def test_set_state_refuses_an_estimator_part_of_another_length():
    """A state whose estimator part (the run's statistics and the companion's state) is
    not this solver's length, as one saved for another n or by another version, is
    refused with a ParameterError that says which part, and the solver is left as it was
    (bitwise: the fast scheme's set_state checks before it sets anything)."""
    s = make_solver(M, SolverOptions(n=40), psidot0=-2.0)
    for _ in range(50):
        s.step()
    st = json.loads(json.dumps(s.get_state()))
    for _ in range(30):
        s.step()
    y1, t1 = s.y.copy(), s.t
    for tail in (st["estimator"][:-1], st["estimator"] + [0.0]):
        with pytest.raises(ParameterError, match="estimator part"):
            s.set_state(dict(st, estimator=tail))
        assert np.array_equal(s.y, y1) and s.t == t1


@pytest.mark.parametrize("kw, needle", [
    (dict(params="table1_point_M"), "params = 'table1_point_M' is not valid: a "
                                    "TowedWheelParams"),
    (dict(options={"n": 50}), "options = {'n': 50} is not valid: a SolverOptions"),
    (dict(inputs=[1, 2]), r"inputs = \[1, 2\] is not valid: a dict"),
    (dict(initial=[0.1]), r"initial = \[0.1\] is not valid: a dict"),
    (dict(progress="yes"), "progress = 'yes' is not valid: True or False"),
    (dict(keep_solver="no"), "keep_solver = 'no' is not valid: True or False"),
])
def test_simulate_refuses_arguments_of_the_wrong_type(kw, needle):
    """probe20d: a parameter file's name for params and a dict for options were
    AttributeErrors deep in the solver ('str' object has no attribute 'sigma'), a list
    for inputs a TypeError of dict(); each now one ParameterError naming the argument."""
    args = dict(params=M, t_end=0.01) | kw
    with pytest.raises(ParameterError, match=needle):
        simulate(args.pop("params"), **args)


def test_energy_balance_converges_at_point_m_at_a_small_amplitude():
    """Point M from psi(0) = 1e-4 rad, 1 s: only the two edge nodes slide at n = 97, and
    after each relaxation the edge node sits at a kink.  Within the step the edge node's
    value is the START nodes' cubic at its characteristic's foot, so W_edge's Simpson
    nodes at mid-step and the end must take that cubic's slope there (rotated by the psi
    increment), not the slope of the cubic through the transported nodes: with the
    latter the residual was 4.1e-2 of W_tow at n = 97 and -4.3e-2 at n = 385 (the rule's
    dt), not converging with the mesh.  Measured now: 3.1e-3 and 1.5e-4, so the bands,
    1e-2 and 1e-3, are 3x and 7x above them and 4x and 43x below the defect."""
    for n, band in ((97, 1e-2), (385, 1e-3)):
        base = make_solver(M, SolverOptions(n=n, error_estimate=False), psi0=1e-4)
        s = make_solver(M, SolverOptions(n=n, dt=base.dt, error_estimate=False), psi0=1e-4)
        k = int(round(1.0 / s.dt))
        s.run(k, every=k)
        e = s.energy()
        assert abs(e["residual"]) / e["W_tow"] < band, (n, e["residual"] / e["W_tow"])


def test_energy_balance_at_an_edge_courant_number_above_two():
    """The caravan (25 m/s) from psi(0) = 1e-4 rad, 1 s, at n = 193 and the rule's dt:
    the edge node's characteristic foot lies 4 cells inside the patch, where the
    transport interpolates on the cubic of nodes 2..5 (tw_transport.c), so W_edge's
    Simpson nodes must take the slope of that cubic, not of the one through the four
    edge nodes (the foot slope's stencil, tw_step.c foot_slope).  Measured: residual
    -3.3e-2 of the dissipation; 0.185 with the four edge nodes' cubic, 7.0e-2 with the
    transported nodes' slope (before the foot slope).  The band 6e-2 is 1.8x above the
    measurement and 3x below the four-node cubic's."""
    p = load_params("caravan_25ms")
    s = make_solver(p, SolverOptions(n=193, error_estimate=False), psi0=1e-4)
    assert p.v * s.dt / s.mesh.h > 3.5          # the foot beyond two cells
    k = int(round(1.0 / s.dt))
    s.run(k, every=k)
    e = s.energy()
    assert abs(e["residual"]) / (e["W_visc"] + e["W_slip"]) < 6e-2, e
