"""One failure convention (issue 26, docs/architecture.md "Failures"): ParameterError for
a refused value (nothing changed), SolverFailure for a solver whose state became
non-finite; the co-simulation driver's two back-ends (classes on one base) answer alike.
Also the helpers that became the one home of what several modules did: the solver's
``set_inputs`` and ``params.fmu_start_values``, eq. (8)'s stiffness integral."""

from __future__ import annotations

import math

import numpy as np
import pytest

from towedwheel import ParameterError, SolverFailure, TowedWheelParams
from towedwheel.cosim import CoSimDriver, NativeDriver, PythonDriver
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.params import (fmu_start_values, load_params, natural_frequency, stiffness_integral,
                               stiffness_integral_dimless, to_dimensionless)

M = TowedWheelParams()
SCHEMES = ["fast", "reference"]


def _solver(scheme: str):
    if scheme == "reference":
        pytest.importorskip("numba")
    return make_solver(M, SolverOptions(scheme=scheme, n=21), psidot0=-2.0)


def _poison(s) -> None:
    """A non-finite caster angle: the next step's state is non-finite."""
    s.y[0] = math.nan
    if hasattr(s, "core"):
        s.core.state_changed()


@pytest.mark.parametrize("scheme", SCHEMES)
def test_step_advance_and_run_raise_solver_failure(scheme):
    for call in (lambda s: s.step(), lambda s: s.advance(0.01, M.v), lambda s: s.run(10)):
        s = _solver(scheme)
        s.step()
        _poison(s)
        with pytest.raises(SolverFailure, match="non-finite"):
            call(s)
        assert s.status == "failed"
        # a failed solver refuses to go on, with the same exception, until set_state
        with pytest.raises(SolverFailure, match="failed solver"):
            s.step()


@pytest.mark.parametrize("scheme", SCHEMES)
def test_driver_back_ends_are_classes_on_one_base(scheme):
    s = _solver(scheme)
    d = CoSimDriver(s, 0.0)
    assert isinstance(d, CoSimDriver)
    assert type(d) is (NativeDriver if scheme == "fast" else PythonDriver)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_driver_rejects_a_runaway_step_and_keeps_the_state(scheme):
    s = _solver(scheme)
    d = CoSimDriver(s, 0.0)
    assert d.do_step(0.0, 0.01, M.v) is None
    t_comm, y = d.t_comm, d.y.copy()
    _poison(s)
    with pytest.raises(ParameterError, match="non-finite"):
        d.do_step(0.01, 0.01, M.v)
    # the step was not taken: the communication time and the outputs are those before it
    assert d.t_comm == t_comm
    np.testing.assert_array_equal(d.y, y)
    assert s.status == "running"


@pytest.mark.parametrize("scheme", SCHEMES)
def test_driver_on_a_failed_solver_raises_solver_failure(scheme):
    s = _solver(scheme)
    d = CoSimDriver(s, 0.0)
    d.do_step(0.0, 0.01, M.v)
    s.status = "failed"
    with pytest.raises(SolverFailure):
        d.do_step(0.01, 0.01, M.v)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_driver_bad_inputs_are_parameter_errors(scheme):
    d = CoSimDriver(_solver(scheme), 0.0)
    for args, word in (((0.0, 0.01, math.nan), "v"), ((0.0, -1.0, M.v), "h"),
                       ((0.5, 0.01, M.v), "time"), ((0.0, 0.01, "fast"), "v")):
        with pytest.raises(ParameterError, match=word):
            d.do_step(*args)
    assert d.t_comm == 0.0


@pytest.mark.parametrize("scheme", SCHEMES)
def test_set_inputs_validates_before_it_changes(scheme):
    s = _solver(scheme)
    with pytest.raises(ParameterError, match="'v'"):
        s.set_inputs(v=math.nan, w=1.0)
    assert s.inputs_at(s.t) == (M.v, 0.0, 0.0, 0.0)      # w not changed either
    s.set_inputs(v=lambda t: 2.0 + t, wdot=0.5)
    assert s.inputs_at(1.0) == (3.0, 0.0, 0.5, 0.0)


def test_fmu_start_values_from_a_set_and_from_its_file(tmp_path):
    from towedwheel.params import dump_params_toml
    p = M.replace(v=3.25, l=0.21)
    f = tmp_path / "p.toml"
    f.write_text(dump_params_toml(p))
    a, b = fmu_start_values(p), fmu_start_values(f)
    assert a == b
    assert a["v_hitch_x"] == 3.25 and "v" not in a and a["l"] == 0.21
    assert fmu_start_values(p, psidot0=0.0, sliding=False)["sliding"] is False
    with pytest.raises(ParameterError, match="psidot0"):
        fmu_start_values(p, psidot0=math.inf)


def test_stiffness_integral_is_eq8_in_both_units():
    """S (m^3) against omega_n^2 J_A / (2k) (eq. (8)) and N = S/a^3 against the
    dimensionless parameters (L, Sigma), on random sets; 1e-14: rounding only."""
    rng = np.random.default_rng(8)
    for _ in range(50):
        a = float(rng.uniform(0.005, 0.15))
        p = M.replace(a=a, l=float(rng.uniform(0.02, 5.0)),
                      sigma=float(a * rng.uniform(0.0, 8.0)), k=float(10 ** rng.uniform(4, 8)))
        S = stiffness_integral(p.a, p.l, p.sigma)
        assert S == pytest.approx(natural_frequency(p) ** 2 * p.J_A / (2.0 * p.k), rel=1e-14)
        d = to_dimensionless(p)
        assert stiffness_integral_dimless(d.L, d.Sigma) == pytest.approx(S / a ** 3, rel=1e-14)
        assert d.N == stiffness_integral_dimless(d.L, d.Sigma)


def test_a_python_driver_copies_as_its_back_end():
    """copy and pickle make the instance of its own class (CoSimDriver.__new__ without a
    solver): a deep copy of a reference-scheme driver runs on bitwise as the original."""
    import copy
    d = CoSimDriver(_solver("reference"), 0.0)
    d.do_step(0.0, 0.01, M.v)
    c = copy.deepcopy(d)
    assert type(c) is PythonDriver and c.t_comm == d.t_comm
    d.do_step(0.01, 0.01, M.v)
    c.do_step(0.01, 0.01, M.v)
    np.testing.assert_array_equal(c.y, d.y)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_driver_zero_step_is_taken_and_changes_nothing(scheme):
    """h = 0 is a valid communication step (FMI 2.0 allows it; the driver's check: finite
    and >= 0): it takes no grid step, so the communication time, the solver's time and
    every output stay bitwise as they were (exact: the same snapshots interpolated at the
    same time)."""
    d = CoSimDriver(_solver(scheme))
    d.do_step(0.0, 0.01, M.v)
    t_solver, y = d.solver.t, [float(x) for x in d.y]
    assert d.do_step(0.01, 0.0, M.v) is None
    assert (d.t_comm, d.solver.t) == (0.01, t_solver)
    assert [float(x) for x in d.y] == y


def test_unzipped_refuses_what_is_not_an_fmu_and_leaves_nothing_beside_it(tmp_path):
    """importer.unzipped (every fmpy run of an FMU file): a text file and a zip without
    modelDescription.xml are FmuErrors that say so, and no .unzip_* folder is left next
    to them (a text file once left one per call, and a BadZipFile traceback)."""
    import zipfile

    from towedwheel.importer import FmuError, unzipped
    txt = tmp_path / "notes.fmu"
    txt.write_text("not a zip\n")
    with pytest.raises(FmuError, match="is not an FMU: not a zip archive"):
        unzipped(txt)
    z = tmp_path / "other.fmu"
    with zipfile.ZipFile(z, "w") as f:
        f.writestr("readme.txt", "x")
    with pytest.raises(FmuError, match="no modelDescription.xml"):
        unzipped(z)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.fmu", "other.fmu"]


# a set far outside realistic ones (b/k = 930 s, at standstill; drawn over the declared
# ranges in the twentieth session): with sliding it diverges at the rule's step (5 ms)
_DIVERGES = dict(v=0.0, l=0.07904, sigma=0.0002073, a=0.001329, J_A=6.672, k=10.04,
                 b=9333.0, b_t=71.54, F_z=812.8, mu_s=11.6, mu_d=4.696, m=0.0, l_c=-0.06186)


def test_a_diverging_run_names_its_mesh_and_step_and_what_may_help(table1_path):
    """A SolverFailure says where (t), at which mesh and step, and that a smaller fixed
    dt may help: on the set above the rule's run fails within 0.05 s naming n = 97 and
    dt = 0.005 s, and the advice holds (dt = 1 ms runs the same 0.05 s, finite)."""
    from towedwheel.nonlinear.simulate import simulate
    p = load_params(table1_path).replace(**_DIVERGES)
    with pytest.raises(SolverFailure, match=r"at t = .* s \(n = 97, dt = 0\.005 s\): the "
                       r"step does not resolve this parameter set; a smaller fixed dt"):
        simulate(p, t_end=0.05, initial={"psidot0": -0.5})
    r = simulate(p, SolverOptions(dt=1e-3), t_end=0.05, initial={"psidot0": -0.5})
    assert all(np.all(np.isfinite(v)) for v in r.outputs.values())


def _broken_copy(built, tmp_path, model):
    """An unzipped FMU of ``model`` whose Linux binary is not a shared library (a
    download cut short): fmpy changes to the binary's folder to load it and, when the
    load fails, raises without changing back (fmpy/fmi1.py _FMU.__init__)."""
    import shutil
    from pathlib import Path
    d = tmp_path / f"broken_{model}"
    shutil.copytree(built.dir(model), d)
    for so in Path(d, "binaries").rglob("*.so"):
        so.write_bytes(b"not an ELF file")
    return str(d)


def test_an_fmu_that_does_not_load_leaves_the_working_directory(built, tmp_path):
    """Every place the package loads an FMU through fmpy keeps the importer's working
    directory when the library does not load (towedwheel.importer.kept_cwd): fmpy's
    FMU2Slave alone leaves the process in the FMU's binaries folder, where a relative
    path then named another file (a CLI test in a later test of the same process found
    no scenarios/params/... there).  The load fails (an exception naming the library)
    and the directory is the one before, exactly."""
    import os
    from fmpy.fmi2 import FMU2Slave
    from fmpy.model_description import read_model_description
    from towedwheel.importer import fmu2_slave
    from towedwheel.scenarios.fmu_runner import run_fmu
    d = _broken_copy(built, tmp_path, "TowedWheelNative")
    md = read_model_description(d)
    kw = dict(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="x")
    cwd = os.getcwd()
    try:
        with pytest.raises(Exception, match="shared library"):
            FMU2Slave(**kw)
        assert os.getcwd() != cwd          # fmpy's own: the defect being guarded against
    finally:
        os.chdir(cwd)
    with pytest.raises(Exception, match="shared library"):
        fmu2_slave(**kw)
    assert os.getcwd() == cwd
    with pytest.raises(Exception, match="shared library"):
        run_fmu(d, M, t_end=0.1, h=0.01)
    assert os.getcwd() == cwd
