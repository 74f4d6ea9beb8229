"""Every output of the towed wheel checked by an identity or an independent computation
(issue 18, item 7).

The outputs that do not feed back into the motion (the hitch force, the powers, the
stored energy, the largest deformation, the sliding fraction, the profile, psi_rel) could
be wrong with every trajectory test passing.  Here each one is recomputed from the
solver's state (psi, psidot, q on the mesh, the sliding flags) and the step's inputs by
the formulas of docs/nonlinear_model.md, written again with numpy: the patch integrals
by ``numpy.trapezoid``, the one-sided edge derivatives by the derivative at the edge of
the polynomial through the edge nodes (quadratic for the reference scheme's 2nd order,
quartic for the fast scheme's 4th order; in P_edge's tail term the slope of the scheme's
transport at the edge: the cubic through the four edge nodes, which the fast scheme's
semi-Lagrangian transport interpolates there, docs/nonlinear_model.md section 6), the
hitch force by finite differences of the
centre of mass' position.  The integrator's own identities (the Taylor predictor /
Hermite corrector of psi, the trapezoidal energy accumulators, the jump energies per
step) tie psidot, psiddot and the accumulated works to the outputs.  Finally both FMUs'
outputs, every one of them, are the driver's at every communication point.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from towedwheel.cosim import ALL_NAMES, PROFILE_NAMES, PROFILE_XI, native_zoh_run
from towedwheel.nonlinear.model import OUTPUT_NAMES
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.solver import make_solver
from towedwheel.params import TowedWheelParams, stiffness_integral

M = TowedWheelParams()          # point M (Table 1), m = 10 kg, l_c = 0.1 m
OUT = {name: j for j, name in enumerate(OUTPUT_NAMES)}
W_HITCH, A_HITCH = 2.0 * math.pi * 1.3, 0.02     # lateral hitch sine: rad/s, m


def hitch(t: float, v0: float = M.v) -> tuple[float, float, float, float]:
    """(v, w, wdot, vdot): a speed ramp of 0.3 m/s^2 and a lateral sine of the hitch."""
    return (v0 + 0.3 * t, A_HITCH * W_HITCH * math.cos(W_HITCH * t),
            -A_HITCH * W_HITCH ** 2 * math.sin(W_HITCH * t), 0.3)


def edge_derivatives(x, q, order, sig, xd_R, xd_L):
    """dq/dx at R and L: the no-kink value at an inflow edge (xdot > 0 at R, < 0 at L),
    else the derivative at the edge of the polynomial through the order + 1 edge nodes."""
    m = order + 1
    h = x[1] - x[0]
    s = np.arange(m)
    dR = np.polynomial.polynomial.polyfit(s, q[:m], order)[1] / h
    dL = -np.polynomial.polynomial.polyfit(s, q[::-1][:m], order)[1] / h
    return (q[0] / sig if xd_R > 0.0 else dR), (-q[-1] / sig if xd_L < 0.0 else dL)


def independent_outputs(p, x, psi, om, q, v, w, wdot, vdot, order):
    """The outputs of docs/nonlinear_model.md sections 1, 2 and 6 from the state.  order:
    the one-sided edge derivative's (2 reference, 4 fast); the transport's slope in
    P_edge's tail term is of order 2 (reference: its upwind difference) or 3 (fast: its
    cubic)."""
    l, sig, a, J, k, b, bt, m, lc = p.l, p.sigma, p.a, p.J_A, p.k, p.b, p.b_t, p.m, p.l_c
    sp, cp = math.sin(psi), math.cos(psi)
    u, c = v * sp - w * cp, v * cp + w * sp
    Dq = u + (l - x) * om                         # (2'), sticking
    f = k * q + b * Dq                            # foundation force per unit length
    qR, qL = q[0], q[-1]
    xd_R, xd_L = -c + qR * om, -c + qL * om       # (3') at the edges
    dR, dL = edge_derivatives(x, q, order, sig, xd_R, xd_L)
    sR, sL = edge_derivatives(x, q, 2 if order == 2 else 3, sig, xd_R, xd_L)
    DqR, DqL = u + (l + a) * om, u + (l - a) * om
    wR = DqR - xd_R * (dR - qR / sig)             # material derivative of the tails
    wL = DqL - xd_L * (dL + qL / sig)
    T = np.trapezoid
    Fy = T(f, x) + k * sig * (qR + qL) + b * sig * (wR + wL)
    M_tyre = (T((l - x) * f, x) + k * sig * ((l + a + sig) * qR + (l - a - sig) * qL)
              + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL))
    Mz = T(x * f, x) + sig * (a + sig) * (k * (qL - qR) + b * (wL - wR))
    Mi = m * lc * (wdot * cp - vdot * sp)         # inertia moment of the pin's acceleration
    psiddot = (-bt * om - M_tyre + Mi) / J        # (1')
    e_x, e_y = np.array([cp, sp]), np.array([-sp, cp])
    a_C = np.array([vdot, wdot]) - lc * (psiddot * e_y - om * om * e_x)
    F_A = m * a_C - Fy * e_y                      # m a_C = F_A + F_y e_y
    P_edge = (0.5 * k * (qL ** 2 * xd_L - qR ** 2 * xd_R) - k * om * (qL ** 3 - qR ** 3) / 6.0
              + k * sig * (qR * xd_R * sR + qL * xd_L * sL) + k * sig ** 2 * om * (qR - qL)
              + b * sig ** 2 * om * (wR - wL) + b * sig * (wR * DqR + wL * DqL)
              - 0.5 * b * sig * (wR ** 2 + wL ** 2))
    return {
        "psi": psi, "psidot": om, "q_L": qL, "q_R": qR, "F_y": Fy, "M_z": Mz,
        "F_hitch_x": F_A[0], "F_hitch_y": F_A[1], "P_tow": u * Fy + Mi * om,
        "P_visc": bt * om ** 2 + b * T(Dq ** 2, x) + 0.5 * b * sig * (wR ** 2 + wL ** 2),
        "P_edge": P_edge,
        "E_stored": 0.5 * J * om ** 2 + 0.5 * k * T(q ** 2, x) + 0.5 * k * sig * (qR ** 2 + qL ** 2),
        "q_absmax": float(np.max(np.abs(q))), "psiddot": psiddot,
        "M_tyre_identity": l * Fy - Mz - M_tyre,  # M_tyre = l F_y - M_z (section 2)
    }


def run_recorded(scheme, sliding, n, steps, inputs=hitch, p=M, psidot0=-2.0):
    """Step the solver with the inputs of ``inputs(t)``; per step the state, the sliding
    flags, the outputs, the accumulators and the step's inputs (row 0: the initial
    state, whose inputs are those at t = 0)."""
    s = make_solver(p, SolverOptions(scheme=scheme, n=n, sliding=sliding), psidot0=psidot0,
                    v=inputs(0.0)[0], w=inputs(0.0)[1], wdot=inputs(0.0)[2],
                    vdot=inputs(0.0)[3])
    rec = {"t": [s.t], "y": [s.y.copy()], "S": [np.array(s.w_S, float)],
           "out": [s.out.copy()], "acc": [s.acc.copy()], "u": [inputs(0.0)], "dt": [math.nan]}
    for _ in range(steps):
        u = inputs(s.t)
        s.step(*u)
        for key, val in (("t", s.t), ("y", s.y.copy()), ("S", np.array(s.w_S, float)),
                         ("out", s.out.copy()), ("acc", s.acc.copy()), ("u", u),
                         ("dt", s.dt)):     # the step follows the speed: dt varies
            rec[key].append(val)
    rec = {key: np.array(val) for key, val in rec.items()}
    rec["x"], rec["E0"] = s.mesh.x, s.E0
    return rec


CASES = {   # (scheme, sliding, n, steps): the reference's explicit relaxation is slow
    "fast": ("fast", False, 60, 400), "fast_sliding": ("fast", True, 60, 400),
    "reference": ("reference", False, 30, 400),
    "reference_sliding": ("reference", True, 30, 400),
    # a torsional damper b_t at the king pin: its power b_t psidot^2 is part of P_visc
    # (and of P_tow's balance), which point M (b_t = 0) cannot see
    "fast_torsion": ("fast", True, 60, 400),
    "reference_torsion": ("reference", False, 30, 400),
}
#: the parameter set of a case (point M unless named here); b_t = 2 b S doubles the
#: damping rate of eq. (9) (S the bracket of eq. (8))
TORSION = TowedWheelParams(b_t=2.0 * M.b * stiffness_integral(M.a, M.l, M.sigma))
CASE_PARAMS = {"fast_torsion": TORSION, "reference_torsion": TORSION}


@pytest.fixture(scope="module", params=list(CASES))
def recorded(request):
    return request.param, run_recorded(*CASES[request.param],
                                       p=CASE_PARAMS.get(request.param, M))


def test_outputs_recomputed_from_the_state(recorded):
    """psi .. psiddot, F_hitch, P_tow, P_visc (steps without a sliding jump), P_edge,
    E_stored, q_absmax from the state and the step's inputs; slide_frac from the flags.
    Tolerance 1e-9 of each output's largest magnitude in the run: the same sums in a
    different order (measured 2e-11 at most, P_edge, whose terms cancel)."""
    case, r = recorded
    scheme, sliding, n, _ = CASES[case]
    p = CASE_PARAMS.get(case, M)
    x = np.linspace(-p.a, p.a, n)
    assert np.allclose(r["x"], x, rtol=0.0, atol=1e-15 * p.a)
    order = 2 if scheme == "reference" else 4
    jumped = np.any(r["S"] != 0.0, axis=1)
    ind = [independent_outputs(p, x, y[0], y[1], y[2:], *u, order)
           for y, u in zip(r["y"], r["u"])]
    for name in ("psi", "psidot", "q_L", "q_R", "F_y", "M_z", "F_hitch_x", "F_hitch_y",
                 "P_tow", "P_visc", "P_edge", "E_stored", "q_absmax", "psiddot"):
        want = np.array([d[name] for d in ind])
        got = r["out"][:, OUT[name]]
        keep = ~jumped if name == "P_visc" else np.ones(want.size, bool)
        # the viscous work of a jump is added to P_visc (per step): checked below
        scale = np.max(np.abs(want))
        assert scale > 0.0, name
        err = np.max(np.abs(got - want)[keep]) / scale
        assert err < 1e-9, (case, name, err)
    tyre = np.array([d["M_tyre_identity"] for d in ind])
    assert np.max(np.abs(tyre)) < 1e-9 * np.max(np.abs(r["out"][:, OUT["M_z"]])) + 1e-9
    # slide_frac: the share of the patch length (trapezoidal weights) of the sliding nodes
    frac = np.array([np.trapezoid((S != 0.0).astype(float), x) / (2.0 * p.a) for S in r["S"]])
    assert np.allclose(r["out"][:, OUT["slide_frac"]], frac, rtol=0.0, atol=1e-14)
    if sliding:
        assert jumped.sum() > 50 and np.max(frac) > 0.5      # the run slid
        assert np.all(r["out"][:, OUT["P_slip"]] >= 0.0)     # friction only dissipates
    else:
        assert not jumped.any()
        for name in ("P_slip", "P_string", "slide_frac"):
            assert np.all(r["out"][:, OUT[name]] == 0.0), name


def test_jump_energies_are_the_accumulated_works(recorded):
    """W_slip and W_string grow by P_slip dt and P_string dt in each step exactly (the
    jump's energies per step); W_visc by the trapezoidal viscous power of the step plus
    the jump's viscous work (P_visc - the sticking P_visc, times dt); 1e-12 J is the
    rounding of the sums."""
    case, r = recorded
    sliding = CASES[case][1]
    dt = r["dt"][1:]
    dacc = np.diff(r["acc"], axis=0)
    for j, name in ((2, "P_slip"), (4, "P_string")):
        assert np.allclose(dacc[:, j], dt * r["out"][1:, OUT[name]], rtol=1e-12, atol=1e-15), name
    if sliding:
        assert np.sum(dacc[:, 2]) > 0.1 and np.any(dacc[:, 4] != 0.0)     # J


def test_fast_integrator_identities():
    """The fast scheme's rigid-body step (docs/nonlinear_model.md section 4): psi +=
    dt psidot + dt^2 (psiddot_0/3 + psiddot_1/6), psidot += dt (psiddot_0 + psiddot_1)/2,
    with psiddot_0, psiddot_1 the outputs at the step's ends (no sliding, constant
    inputs, so the right-hand side at a step's start is the last step's output): to 2e-6
    (psi) and 1e-4 (psidot) of the increments, since the corrector takes psiddot_1 at the
    predicted state, not at the corrected one of the output (measured 2.5e-7 and 1.4e-5;
    1 % off in psiddot moves them by 9e-5 and 5e-3).  W_tow and W_visc grow by the
    trapezoidal rule of the outputs P_tow, P_visc (1e-12 of the increments: rounding);
    W_edge by Simpson's rule with a mid-step value, over the run within 3e-4 of the
    trapezoidal rule of P_edge (measured 3.6e-5)."""
    const = (M.v, 0.05, 0.2, 0.1)
    r = run_recorded("fast", False, 60, 400, inputs=lambda t: const)
    o = r["out"]
    dt = r["dt"][1]
    assert np.all(r["dt"][1:] == dt)
    psi, om, pdd = o[:, OUT["psi"]], o[:, OUT["psidot"]], o[:, OUT["psiddot"]]
    dpsi = dt * om[:-1] + dt ** 2 * (pdd[:-1] / 3.0 + pdd[1:] / 6.0)
    assert np.allclose(np.diff(psi), dpsi, rtol=0.0, atol=2e-6 * np.max(np.abs(dpsi)))
    dom = 0.5 * dt * (pdd[:-1] + pdd[1:])
    assert np.allclose(np.diff(om), dom, rtol=0.0, atol=1e-4 * np.max(np.abs(dom)))
    dacc = np.diff(r["acc"], axis=0)
    for j, name in ((0, "P_tow"), (1, "P_visc")):
        trap = 0.5 * dt * (o[:-1, OUT[name]] + o[1:, OUT[name]])
        assert np.allclose(dacc[:, j], trap, rtol=0.0, atol=1e-12 * np.max(np.abs(trap))), name
    trap = 0.5 * dt * (o[:-1, OUT["P_edge"]] + o[1:, OUT["P_edge"]])
    assert abs(np.sum(dacc[:, 3]) - np.sum(trap)) < 3e-4 * np.sum(np.abs(trap))


def test_hitch_force_is_the_momentum_balance_by_finite_differences():
    """m a_C = F_A + F_y e_y with the centre of mass at r_A - l_c e_x(psi): the rotational
    part of the hitch force, F_A + F_y e_y - m a_A, against m times the second central
    difference of -l_c e_x(psi) over the recorded psi (no sliding, so psi is smooth).
    Tolerance 2e-3 of m l_c max|psiddot|: the difference quotient's O(dt^2) error and the
    inputs' zero-order hold (measured 3.9e-4; the centripetal part is 0.36 of it)."""
    r = run_recorded("fast", False, 60, 400)
    o, t = r["out"], r["t"]
    psi = o[:, OUT["psi"]]
    e_y = np.column_stack([-np.sin(psi), np.cos(psi)])
    F = np.column_stack([o[:, OUT["F_hitch_x"]], o[:, OUT["F_hitch_y"]]])
    a_A = r["u"][:, [3, 2]]                                   # (vdot, wdot)
    rot = F + o[:, [OUT["F_y"]]] * e_y - M.m * a_A
    rel = -M.l_c * np.column_stack([np.cos(psi), np.sin(psi)])
    h0, h1 = (t[1:-1] - t[:-2])[:, None], (t[2:] - t[1:-1])[:, None]   # dt follows v
    fd = 2.0 * M.m * ((rel[2:] - rel[1:-1]) / h1 - (rel[1:-1] - rel[:-2]) / h0) / (h0 + h1)
    scale = M.m * M.l_c * np.max(np.abs(o[:, OUT["psiddot"]]))
    assert np.max(np.abs(rot[1:-1] - fd)) < 2e-3 * scale
    # the centripetal part alone is well above the tolerance (the check can fail)
    assert M.m * M.l_c * np.max(o[:, OUT["psidot"]] ** 2) > 0.05 * scale


def test_profile_edges_and_energies_at_grid_points():
    """At a communication point on the solver's grid the driver's outputs are that grid
    point's: q_pXX = q linearly interpolated on the mesh at x = xi a (q_p00 = q_R, q_p10 =
    q_L), the works W_* the accumulators, E the stored energy; E_dissipated = W_visc +
    W_slip; energy_residual the balance's closure error over W_visc + W_slip."""
    s = make_solver(M, SolverOptions(n=61), psidot0=-2.0)
    from towedwheel.cosim import CoSimDriver
    d = CoSimDriver(s)
    t, u = 0.0, (M.v, 0.05, 0.2, 0.1)      # constant: the grid step stays put
    for i in range(300):
        h = s.dt
        d.do_step(t, h, u[0], u[1], u[2], u[3])
        t += h
        if i % 50 != 49:
            continue
        assert abs(s.t - t) < 1e-12
        q = s.y[2:]
        prof = np.interp(PROFILE_XI * M.a, np.linspace(-M.a, M.a, 61), q)
        got = np.array([d.value(nm) for nm in PROFILE_NAMES])
        # 1e-11: the communication time (a sum of steps) is an ulp off the grid's k dt,
        # so the outputs are interpolated a hair before the grid point
        assert np.allclose(got, prof, rtol=0.0, atol=1e-11 * np.max(np.abs(q)))
        assert d.value("q_p00") == d.value("q_R") and d.value("q_p10") == d.value("q_L")
        assert d.value("q_p05") == pytest.approx(q[30], rel=1e-9)     # x = 0: node 30 of 61
        e = s.energy()
        for nm in ("W_tow", "W_visc", "W_slip", "W_edge", "W_string", "E"):
            assert d.value(nm) == pytest.approx(e[nm], rel=1e-11, abs=1e-15), nm
        assert d.value("E") == pytest.approx(d.value("E_stored"), rel=1e-14)
        psi_rel = (d.value("psi") - math.atan2(u[1], u[0]) + math.pi) % (2 * math.pi) - math.pi
        assert d.value("psi_rel") == pytest.approx(psi_rel, abs=1e-12)
        diss = e["W_visc"] + e["W_slip"]
        assert d.energy_residual == pytest.approx(abs(e["residual"]) / diss, rel=1e-9)


fmpy = pytest.importorskip("fmpy")


@pytest.mark.fmu
@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheel"])
def test_every_fmu_output_is_the_drivers(built, model):
    """1.5 s at M with sliding and all four hitch inputs varying, h = 5 ms: every output
    of the FMU (the driver's outputs, E_dissipated, energy_residual) equals the native
    solver's run with the same inputs (bitwise: the same C code); E_dissipated = W_visc
    + W_slip; energy_residual from the outputs; psi_rel from psi and the inputs."""
    from _fmi import close, slave
    h, steps = 5e-3, 300
    tc = np.round(np.arange(steps + 1) * h, 12)
    u = np.array([hitch(t) for t in tc])                     # (v, w, wdot, vdot)
    fmu, vr = slave(built.dir(model), "ident", start={"psidot0": -2.0, "v_hitch_x": u[0, 0],
                                                      "v_hitch_y": u[0, 1]})
    from fmpy.model_description import read_model_description
    md = read_model_description(built.dir(model))
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    # every output is checked below: the driver's (its E is exposed once, as E_stored)
    # and the two formed from them
    est_names = {"error_max", "error_psi", "error_F_y", "error_P_slip", "n_mesh", "dt_step"}
    assert set(names) == (set(ALL_NAMES) - {"E"}) | {"E_dissipated", "energy_residual"} \
        | est_names
    rows = []
    for k in range(steps):
        fmu.setReal([vr["v_hitch_x"], vr["v_hitch_y"], vr["a_hitch_y"], vr["a_hitch_x"]],
                    list(u[k]))
        fmu.doStep(currentCommunicationPoint=tc[k], communicationStepSize=h)   # raises if not OK
        rows.append(fmu.getReal([vr[nm] for nm in names]))
    close(fmu)
    got = np.array(rows)
    s = make_solver(M, SolverOptions(), psidot0=-2.0, v=u[0, 0], w=u[0, 1], wdot=u[0, 2],
                    vdot=u[0, 3])
    E0 = s.energy()["E"]
    # the FMU's clock after doStep(t_k, h) is t_k + h (the master's sum, not t_{k+1})
    ref = native_zoh_run(s, np.concatenate([[0.0], tc[:-1] + h]), u)[1:]
    g = {nm: got[:, j] for j, nm in enumerate(names)}
    for j, nm in enumerate(ALL_NAMES):
        if nm != "E":
            assert np.array_equal(g[nm], ref[:, j]), nm
    assert np.max(g["W_slip"]) > 0.1                          # J: the run slid
    # the error estimate, the mesh and the step: the same solver's after the same grid
    # steps (bitwise: the same C code), error_max the largest of the three at every row
    est = s.error_estimate()
    for nm, key in (("error_max", "max"), ("error_psi", "psi"), ("error_F_y", "F_y"),
                    ("error_P_slip", "P_slip")):
        assert g[nm][-1] == est[key], nm
    assert np.array_equal(g["error_max"], np.maximum(np.maximum(g["error_psi"], g["error_F_y"]),
                                                     g["error_P_slip"]))
    assert np.all(g["n_mesh"] == s.n) and g["dt_step"][-1] == s.dt
    assert np.array_equal(g["E_dissipated"], g["W_visc"] + g["W_slip"])
    bal = g["E_stored"] - E0 - (g["W_tow"] - g["W_visc"] - g["W_slip"] - g["W_edge"]
                                - g["W_string"])
    assert np.allclose(g["energy_residual"], np.abs(bal) / g["E_dissipated"], rtol=1e-9,
                       atol=1e-15)
    wrap = (g["psi"] - np.arctan2(u[:-1, 1], u[:-1, 0]) + np.pi) % (2 * np.pi) - np.pi
    assert np.allclose(g["psi_rel"], wrap, rtol=0.0, atol=1e-12)


def test_viscous_power_carries_the_jumps_viscous_work(recorded):
    """P_visc on the steps with a sliding jump (which the test above skips): W_visc grows
    over a step by the viscous power of the sticking motion, integrated (the trapezoid
    of the independent P_visc at the step's ends, the formula above), plus the jump's
    viscous work, which P_visc reports as (P_visc - the sticking P_visc) dt.  So
    dW_visc - trapezoid - (P_visc - sticking) dt is the trapezoid's error alone: 2e-5 J
    per step (measured 1.6e-6 J at most, the integrator's quadrature against the
    trapezoid), where the jumps' viscous works reach 1.6e-3 J in a step."""
    case, r = recorded
    scheme, sliding, n, _ = CASES[case]
    p = CASE_PARAMS.get(case, M)
    x = np.linspace(-p.a, p.a, n)
    order = 2 if scheme == "reference" else 4
    stick = np.array([independent_outputs(p, x, y[0], y[1], y[2:], *u, order)["P_visc"]
                      for y, u in zip(r["y"], r["u"])])
    dt = r["dt"][1:]
    jump = (r["out"][1:, OUT["P_visc"]] - stick[1:]) * dt
    res = np.diff(r["acc"][:, 1]) - 0.5 * dt * (stick[:-1] + stick[1:]) - jump
    assert np.max(np.abs(res)) < 2e-5, (case, np.max(np.abs(res)))
    if sliding:
        assert np.max(np.abs(jump)) > 1e-4, case       # the jumps did viscous work
