"""Vehicle-level co-simulation: the coupled system of scenarios/vehicle/
OspSystemStructure.xml (the nonlinear planar TowingVehicle.fmu behind which the towed
wheel runs), two masters, convergence, energy; the linear TowingCar.fmu on its own."""

import math
from pathlib import Path

import numpy as np
import pytest
from towedwheel.master import run_libcosim_isolated, run_master
from towedwheel.system import read_osp, with_overrides, write_osp
from towedwheel.scenarios import run_scenario
from towedwheel.scenarios.vehicle import (RECORD, VehicleLaneChangeSettings,
                                          hitch_energy_check, system_for, trailer_value)
from towedwheel.vehicle.bicycle import BicycleCar, steady_state_cornering
from towedwheel.vehicle.params import CarParams

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fmus(built):
    return tuple(str(built.fmu(m)) for m in ("TowedWheel", "TowingVehicle", "TowingCar"))


@pytest.fixture(scope="module")
def native_fmus(built):
    """The compiled trailer and towing vehicle (conftest's TowedWheelNative and CAR)."""
    return tuple(str(built.fmu(m)) for m in ("TowedWheelNative", "TowingVehicleNative"))


def test_car_steady_cornering_closed_form_native():
    c = CarParams(U=20.0, manoeuvre=2, delta0=0.02)
    car = BicycleCar(c)
    for _ in range(4000):
        car.step(5e-3)
    ss = steady_state_cornering(c, 0.02)
    assert car.out["r"] == pytest.approx(ss["r"], rel=1e-9)
    assert car.out["v_y"] == pytest.approx(ss["v_y"], rel=1e-9)


def test_car_fmu_steady_cornering_without_hitch_force(fmus):
    """Car FMU alone (trailer force off): the closed-form steady-state cornering."""
    import fmpy
    car = fmus[2]
    r = fmpy.simulate_fmu(car, stop_time=20.0, output_interval=5e-3,
                          start_values={"U": 20.0, "manoeuvre": 2, "delta0": 0.02},
                          output=["r", "v_y", "a_y"])
    ss = steady_state_cornering(CarParams(U=20.0, manoeuvre=2, delta0=0.02), 0.02)
    assert r["r"][-1] == pytest.approx(ss["r"], rel=1e-9)       # r = U delta/(L + K U^2)
    assert r["v_y"][-1] == pytest.approx(ss["v_y"], rel=1e-9)
    assert r["a_y"][-1] == pytest.approx(ss["a_y"], rel=1e-9)


def test_osp_file_round_trip(tmp_path):
    s = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    assert set(s.simulators) == {"car", "trailer"} and len(s.connections) == 6
    # all four hitch signals go to the trailer, the hitch force comes back
    assert {(a, o) for a, o, b, i in s.connections if o == i} == {
        ("car", n) for n in ("v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y")} | {
        ("trailer", "F_hitch_x"), ("trailer", "F_hitch_y")}
    t = read_osp(write_osp(s, tmp_path / "o.xml"))
    assert t.connections == s.connections and t.initial == s.initial


def test_with_overrides_updates_a_components_values_and_keeps_the_rest():
    """with_overrides on the system file: an override changes the one value named and
    adds a new one; the component's other initial values, the other component's and the
    system they come from are as they were (exact: nothing computed)."""
    s = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    assert len(s.initial["car"]) >= 2 and "U0" in s.initial["car"]
    before = {k: dict(v) for k, v in s.initial.items()}
    o = with_overrides(s, {"car": {"U0": 1.25, "Y0": 0.5}})
    assert o.initial["car"] == {**before["car"], "U0": 1.25, "Y0": 0.5}
    assert o.initial["trailer"] == before["trailer"]
    assert s.initial == before                                 # the input not modified


class _RecordingSlave:
    """A stand-in for master._Slave: records the doStep calls, outputs 0."""

    calls: list = []

    def __init__(self, name, fmu, start, initial):
        self.name = name

    def do_step(self, t, h):
        _RecordingSlave.calls.append((self.name, t, h))

    def set(self, name, value):
        pass

    def get(self, names):
        return [0.0] * len(names)

    def close(self):
        pass


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_run_master_steps_from_the_start_time_to_t_end(monkeypatch, algorithm):
    """A system from t0 = 2 s with h = 0.1 s run to t_end = 2.3 s (the double
    (2.3 - 2)/0.1 is 2.9999999999999982): 3 steps; every FMU's step i has the
    communication point t0 + i h (FMI 2.0: currentCommunicationPoint is the master's
    time, the end of the previous step) and the step h; the times recorded t0 + i h,
    i = 0..3.  1e-12 s: the rounding of t0 + i h (4e-16)."""
    import towedwheel.master as master
    from towedwheel.system import SystemStructure
    monkeypatch.setattr(master, "_Slave", _RecordingSlave)
    monkeypatch.setattr(_RecordingSlave, "calls", [])
    assert (2.3 - 2.0) / 0.1 < 3.0                             # the case that tells
    s = SystemStructure(base_step=0.1, start_time=2.0,
                        simulators={"car": Path("car.fmu"), "trailer": Path("trailer.fmu")},
                        connections=[("car", "v_hitch_x", "trailer", "v_hitch_x")])
    r = run_master(s, 2.3, algorithm=algorithm)
    assert r["time"] == pytest.approx([2.0, 2.1, 2.2, 2.3], abs=1e-12)
    calls = _RecordingSlave.calls
    assert [(n, h) for n, _, h in calls] == [("car", 0.1), ("trailer", 0.1)] * 3
    assert [t for _, t, _ in calls] == pytest.approx([2.0, 2.0, 2.1, 2.1, 2.2, 2.2],
                                                      abs=1e-12)


def _system(fmus, v=0.6, h=1e-3, **trailer):
    s = VehicleLaneChangeSettings()
    sysm = system_for(v, s, fmu=fmus[0], car_fmu=fmus[1], h=h)
    return with_overrides(sysm, {"trailer": trailer}) if trailer else sysm


def test_two_masters_agree(fmus):
    """libcosim (fixedStep) and the fmpy master (Jacobi) on the same OSP file."""
    sysm = _system(fmus)
    rec = {"car": ["Y", "v_hitch_y"], "trailer": ["psi", "F_hitch_y"]}
    lc = run_libcosim_isolated(sysm, 4.0, record=rec)
    jac = run_master(sysm, 4.0, record=rec)
    n = lc["trailer.psi"].size
    assert n >= 3999
    assert np.max(np.abs(lc["trailer.psi"] - jac["trailer.psi"][:n])) < 1e-10
    assert np.max(np.abs(lc["car.Y"] - jac["car.Y"][:n])) < 1e-12
    # Gauss-Seidel differs from Jacobi only by the splitting error
    gs = run_master(sysm, 4.0, record=rec, algorithm="gauss-seidel")
    d = np.max(np.abs(gs["trailer.psi"] - jac["trailer.psi"]))
    assert 0 < d < 0.02 * np.max(np.abs(jac["trailer.psi"]))


def test_convergence_with_communication_step(fmus, native_fmus):
    """psi(t) converges as the communication step shrinks; the order is about 1 (Jacobi,
    zero-order hold).  Measured against h = 62.5 us (trailer dt = 62.5 us):
    max |psi - psi_ref| = 4.1e-4, 2.4e-4, 1.6e-4, 7.3e-5, 3.1e-5 rad at h = 4, 2, 1, 0.5,
    0.25 ms, orders 0.77, 0.62, 1.10, 1.22: pre-asymptotic above 1 ms, so the test takes
    the last three.

    The reference run (48000 steps) uses the compiled trailer and vehicle
    (TowedWheelNative, TowingVehicleNative) in the same master: measured, its psi(t) is
    bitwise the one of the Python FMUs (max |difference| = 0.0 over the 3 s), in 3.5 s
    instead of 14 s.  The runs whose convergence is tested are the Python FMUs'."""
    T = 3.0
    rec = {"trailer": ["psi"]}
    ref = run_master(_system(native_fmus, h=6.25e-5, dt=6.25e-5), T, record=rec)
    errs = []
    hs = (1e-3, 5e-4, 2.5e-4)
    for h in hs:
        r = run_master(_system(fmus, h=h, dt=6.25e-5), T, record=rec)
        k = int(round(h / 6.25e-5))
        errs.append(np.max(np.abs(r["trailer.psi"] - ref["trailer.psi"][::k])))
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    assert errs[0] > errs[1] > errs[2]
    assert all(0.7 < p < 1.5 for p in orders), (errs, orders)


def test_hitch_energy_bookkeeping(fmus):
    """Power through the hitch = the trailer's towing power + dG/dt (frame change); the
    residual is the splitting error: it falls with the communication step."""
    res, split = [], []
    for h in (1e-3, 2.5e-4):
        system = _system(fmus, h=h, dt=min(h, 2.5e-4))
        r = run_master(system, 4.0, record=RECORD)
        m, l_c = trailer_value(system, "m"), trailer_value(system, "l_c")
        e = hitch_energy_check(r, m, l_c)
        print(h, e)
        res.append(abs(e["relative_residual"]))
        split.append(e["splitting_j"])
    # measured relative residual 7.1e-3, 4.0e-3 (9.6e-3, 4.0e-3 with the paper's sliding
    # rule): it holds the trailer's own discretisation error (1.0e-3, 7.6e-4 J), which
    # does not fall with h, beside the splitting error, which does (next assertion)
    assert res[0] < 0.05 and res[1] < 0.7 * res[0]
    # the energy the coupling creates at the interface, first order in h: measured
    # 1.15e-3, 2.9e-4 J (ratio 0.250 for h / 4)
    assert 0.15 < split[1] / split[0] < 0.35


def test_hitch_energy_check_on_a_record_with_closed_forms():
    """hitch_energy_check's numbers on a synthetic record whose works have closed forms:
    the hitch velocity and the force both linear in t, V = (1 + 2t, 0.5 - t) m/s,
    F = (2 - t, 1 + 3t) N, sampled every 0.1 s over 1 s.  What the vehicle delivers (it
    holds F_k over step k while its hitch moves by the exact displacement of V) and what
    the trailer receives (it holds V_k, the force's exact integral over the step) from
    these closed forms; G from the kinematics of the structure's centre of mass, l_c
    behind the hitch: its kinetic energy m |V - l_c psidot e_y|^2/2 less the rotational
    part m l_c^2 psidot^2/2 that E_stored holds.  1e-12 relative: sums of ten terms."""
    t = np.linspace(0.0, 1.0, 11)
    psi, om = 0.3 * np.sin(2 * t), 0.6 * np.cos(2 * t)
    W_tow = 0.25 * t
    r = {"time": t, "car.v_hitch_x": 1 + 2 * t, "car.v_hitch_y": 0.5 - t,
         "trailer.F_hitch_x": 2 - t, "trailer.F_hitch_y": 1 + 3 * t,
         "trailer.psi": psi, "trailer.psidot": om, "trailer.W_tow": W_tow}
    m, l_c = 7.0, 0.4
    X, Y = t + t ** 2, 0.5 * t - 0.5 * t ** 2                  # the hitch's displacement
    Ix, Iy = 2 * t - 0.5 * t ** 2, t + 1.5 * t ** 2             # the force's integral
    vx, vy, Fx, Fy = (r[k] for k in ("car.v_hitch_x", "car.v_hitch_y", "trailer.F_hitch_x",
                                     "trailer.F_hitch_y"))
    delivered = np.sum(Fx[:-1] * np.diff(X) + Fy[:-1] * np.diff(Y))
    received = np.sum(vx[:-1] * np.diff(Ix) + vy[:-1] * np.diff(Iy))

    def G(k):
        cx = vx[k] + l_c * om[k] * np.sin(psi[k])             # V - l_c psidot e_y
        cy = vy[k] - l_c * om[k] * np.cos(psi[k])
        return 0.5 * m * (cx ** 2 + cy ** 2) - 0.5 * m * l_c ** 2 * om[k] ** 2
    e = hitch_energy_check(r, m, l_c)
    assert e["W_delivered_j"] == pytest.approx(delivered, rel=1e-12)
    assert e["W_received_j"] == pytest.approx(received, rel=1e-12)
    assert e["splitting_j"] == pytest.approx(delivered - received, rel=1e-12)
    assert e["delta_G_j"] == pytest.approx(G(-1) - G(0), rel=1e-12)
    assert e["W_tow_j"] == pytest.approx(0.25, rel=1e-12)
    assert e["residual_j"] == pytest.approx(e["W_hitch_j"] - 0.25 - (G(-1) - G(0)),
                                            rel=1e-12)


def test_vehicle_lane_change_scenario(fmus, tmp_path):
    s = run_scenario("vehicle_lane_change", tmp_path, settings={"t_end": 4.0}, fmu=fmus[0])
    for where in ("inside", "outside"):
        run = s["runs"][where]
        assert run["max_abs_diff_psi_masters_rad"] < 1e-10
        assert run["max_abs_psi_rad"] > 0 and run["max_abs_hitch_force_y_n"] > 0
        assert (tmp_path / f"lane_change_{where}.csv").exists()
    import matplotlib.image as mpimg
    img = mpimg.imread(str(tmp_path / "vehicle_lane_change.png"))
    assert float(np.std(img[..., :3])) > 0.02


def test_trailer_inertia_comes_from_the_system_or_the_fmu(fmus):
    """The energy check uses the m and l_c the trailer runs with: the system's initial
    values (OspSystemStructure.xml: Table 2's 10 kg, 0.15 m), else the FMU's start
    values (0.1 m), never a default of the scenario's own."""
    from towedwheel.system import with_overrides
    from towedwheel.params import TowedWheelParams
    system = _system(fmus)
    assert trailer_value(system, "m") == 10.0 and trailer_value(system, "l_c") == 0.15
    bare = with_overrides(system)
    bare.initial["trailer"].pop("l_c")
    assert trailer_value(bare, "l_c") == TowedWheelParams().l_c
    with pytest.raises(KeyError, match="no variable 'l_cc'"):
        trailer_value(bare, "l_cc")


def test_car_fmu_refuses_a_step_with_a_non_finite_result(built):
    """TowingCar.fmu (the linear car, stepped exactly by the matrix exponential): a step
    whose result is not finite (h = 1e300 s) is fmi2Discard with a message naming h and
    the inputs, the state and outputs kept, and the run goes on.  Found by probing
    (session probe20c): before, the step answered OK with the outputs NaN; BicycleCar
    the same (StepRejected)."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _fmi import close, slave
    from fmpy.fmi1 import FMICallException
    from towedwheel.errors import StepRejected
    fmu, vr = slave(built.dir("TowingCar"), "car")
    outs = [vr[k] for k in ("X", "Y", "psi_c", "r", "w", "wdot", "P_hitch")]
    try:
        fmu.doStep(0.0, 0.01)
        before = fmu.getReal(outs)
        with pytest.raises(FMICallException) as e:
            fmu.doStep(0.01, 1e300)
        assert e.value.status == 2                                      # fmi2Discard
        assert fmu._log.has(2, "non-finite car state after the step h = 1e+300 s",
                            "the state before it is kept"), fmu._log.messages
        assert fmu.getReal(outs) == before
        fmu.doStep(0.01, 0.01)
    finally:
        close(fmu)
    car = BicycleCar(CarParams())
    car.step(0.01)
    st = car.get_state()
    with pytest.raises(StepRejected, match="non-finite car state"):
        car.step(1e300)
    assert car.get_state() == st


def test_run_master_refuses_a_run_without_a_step_and_unknown_components(monkeypatch):
    """t_end before the start (or less than half a step after it), a step of 1e300 s, an
    override or a connection naming a component the system does not have: a
    ParameterError naming it, nothing instantiated (before the twentieth session a
    numpy ValueError, a run of no step returning the initial sample, overrides of an
    unknown component ignored, a KeyError in the first transfer)."""
    import towedwheel.master as master
    from towedwheel.params import ParameterError
    from towedwheel.system import SystemStructure
    monkeypatch.setattr(master, "_Slave", _RecordingSlave)
    monkeypatch.setattr(_RecordingSlave, "calls", [])
    sims = {"car": Path("car.fmu"), "trailer": Path("trailer.fmu")}
    s = SystemStructure(base_step=0.1, start_time=2.0, simulators=sims)
    for t_end in (1.0, 2.04, float("nan")):
        with pytest.raises(ParameterError, match=r"t_end = .* is out of range: .*"
                                                 r"\[2.05, 10000002.0\]"):
            run_master(s, t_end)
    with pytest.raises(ParameterError, match=r"t_end = 3.0 is out of range"):
        run_master(with_overrides(s, None, 1e300), 3.0)
    with pytest.raises(ParameterError, match="initial_overrides: component 'lorry' is not "
                                             "in the system"):
        run_master(s, 3.0, initial_overrides={"lorry": {"m": 1.0}})
    bad = SystemStructure(base_step=0.1, start_time=2.0, simulators=sims,
                          connections=[("car", "v_hitch_x", "lorry", "v_hitch_x")])
    with pytest.raises(ParameterError, match=r"connection car.v_hitch_x -> lorry.v_hitch_x: "
                                             r"component 'lorry' is not in the system"):
        run_master(bad, 3.0)
    assert _RecordingSlave.calls == []


def test_run_master_refuses_a_connection_from_a_variable_the_fmu_lacks(built):
    """A connection whose source is a variable the FMU does not have (two
    TowedWheelNative instances, "a.nope" -> "b.v_hitch_y"): a ParameterError naming the
    connection, the variable and the component, raised by the check of the names against
    the FMUs' model descriptions before the first transfer (not fmpy's KeyError there);
    the destination checked alike."""
    from towedwheel.params import ParameterError
    from towedwheel.system import SystemStructure
    fmu = built.fmu("TowedWheelNative")
    for conn, c, v in ((("a", "nope", "b", "v_hitch_y"), "a", "nope"),
                       (("a", "psi", "b", "nope"), "b", "nope")):
        s = SystemStructure(base_step=1e-3, start_time=0.0, simulators={"a": fmu, "b": fmu},
                            connections=[conn])
        with pytest.raises(ParameterError, match=(
                rf"connection {conn[0]}.{conn[1]} -> {conn[2]}.{conn[3]}: variable '{v}' "
                rf"does not exist in component '{c}'")):
            run_master(s, 2e-3)


def test_lane_change_figure_note_and_legend_clear_of_the_paths(tmp_path, monkeypatch):
    """probe21b: the note under the paths of vehicle_lane_change.png sat on the hitch's
    dotted paths (the room below was taken from the CG's path alone; the hitch dips below
    it as the vehicle turns), and the legend above them covered the top of the CG's path.
    Neither box now holds a point of any path drawn."""
    from _figures import saved_figures
    from towedwheel.scenarios.vehicle import _figure
    figs = saved_figures(monkeypatch)
    t = np.linspace(0.0, 6.0, 400)
    results = {}
    for where, U in (("inside", 0.6), ("outside", 0.3)):
        X = U * t
        Y = 0.3 / (1.0 + np.exp(-(X - 2.0) * 4.0))
        results[(where, "fmpy")] = {
            "time": t, "car.U": np.full_like(t, U), "car.X": X, "car.Y": Y,
            "car.X_hitch": X - 2.4, "car.Y_hitch": Y - 0.12 * np.sin(np.pi * X / 3.6) ** 2,
            "trailer.psi": 0.1 * np.sin(t), "trailer.F_hitch_y": np.sin(t),
            "trailer.P_slip": np.abs(np.sin(t))}
    _figure(tmp_path / "v.png", results, VehicleLaneChangeSettings(),
            {"l": 0.3, "a": 0.0395, "sigma": 0.13, "v_low": 1.0})
    (saved,) = figs
    ax = saved.fig.axes[0]
    (note,) = ax.texts
    for box in (note.get_window_extent(), ax.get_legend().get_window_extent()):
        for line in ax.get_lines():
            xy = ax.transData.transform(np.column_stack(line.get_data()))
            inside = ((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1)
                      & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1))
            assert not inside.any(), line.get_label()
    assert saved.inside, saved.outside
