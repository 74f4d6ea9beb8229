"""Declared ranges are exactly what initialisation accepts (issue 18, item 4).

For every input and parameter with a declared range, in both towed-wheel FMUs and in
the library (``TowedWheelParams``, ``SolverOptions``, ``make_solver``): the declared
bound itself initialises and runs, the next value beyond it (the next double; the next
integer for ``n``) is refused at initialisation, with a message naming the variable.
A bound that a combination rule limits is set with the partner that admits it (the
parallel-axis rule J_A >= m l_c^2: m = 0 or l_c = 0 beside it; mu_d <= mu_s).
"""

from __future__ import annotations

import math

import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, close, run_steps, slave  # noqa: E402

from towedwheel.fmu_interface import (VARIABLES, build_options, build_params,  # noqa: E402
                                       solver_inputs)
from towedwheel.nonlinear import make_solver  # noqa: E402
from towedwheel.nonlinear.model import OUTPUT_NAMES  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions  # noqa: E402
from towedwheel.params import ParameterError, TowedWheelParams  # noqa: E402

pytestmark = pytest.mark.fmu

# the partner that admits a bound limited by the parallel-axis rule J_A >= m l_c^2
CONTEXT = {"J_A": {"m": 0.0}, "m": {"l_c": 0.0}, "l_c": {"m": 0.0}}
BOUNDS = [(v.name, which) for v in VARIABLES if v.range is not None
          and v.causality != "output" for which in ("min", "max")
          if getattr(v, which) is not None]


def _values(name, which):
    var = {v.name: v for v in VARIABLES}[name]
    bound = getattr(var, which)
    out = math.inf if which == "max" else -math.inf
    beyond = bound + (1 if out > 0 else -1) if var.type == "Integer" else \
        math.nextafter(bound, out)
    return bound, beyond


def _start(name, value):
    start = dict(CONTEXT.get(name, {}))
    start[name] = value
    if name == "mu_d":            # mu_d <= mu_s
        start["mu_s"] = max(min(value, 100.0), 1.0)
    if name == "mu_s":
        start["mu_d"] = min(value, 0.7)
    return start


@pytest.fixture(params=["TowedWheelNative", "TowedWheel"])
def fmu_dir(request, built):
    return built.dir(request.param)


def test_every_declared_range_is_tested():
    assert len(BOUNDS) > 40      # inputs, physical parameters, solver options


@pytest.mark.parametrize("name,which", BOUNDS)
def test_declared_bound_accepted_and_the_next_value_refused(fmu_dir, name, which):
    bound, beyond = _values(name, which)
    fmu, vr = slave(fmu_dir, f"{name}_{which}", start=_start(name, bound))
    run_steps(fmu, vr, 0.0, 0.02, 0.01)          # initialises and steps: fmi2OK
    close(fmu)
    log = Logger()
    with pytest.raises(Exception):
        slave(fmu_dir, f"{name}_beyond", logger=log, start=_start(name, beyond))
    # fmi2Error at fmi2ExitInitializationMode, naming the variable, with its whole
    # description and unit where it has a unit (both FMUs alike: the pythonfmu FMU cut the
    # description at 60 characters, "(negative: pushed wh, m)" for l)
    var = {v.name: v for v in VARIABLES}[name]
    what = f"({var.description}, {var.unit})" if var.unit else ""
    assert any(st == 3 and f"'{name}'" in m and what in m for st, m in log.messages), \
        log.messages


# the combination rules, each broken inside every declared range: the parameter it
# names, and a piece of its message (the library's text)
COMBINATIONS = [({"J_A": 1e-5, "m": 10.0, "l_c": 0.1}, "m", "J_A >= m l_c^2"),
                ({"mu_s": 0.1, "mu_d": 0.15}, "mu_d", "(0, mu_s] = (0, 0.1]")]


@pytest.mark.parametrize("start,name,why", COMBINATIONS)
def test_combination_rules_refused_as_the_library_does(fmu_dir, start, name, why):
    """A set that breaks a combination rule with every value in its declared range is
    refused at initialisation, by both FMUs as by the library, naming the parameter
    and the rule (before probe24d TowedWheelNative ran J_A = 1e-5 kg m^2 with m = 10 kg
    at l_c = 0.1 m, an inertia about the king pin below the mass's own m l_c^2)."""
    import re
    with pytest.raises(ParameterError, match=f"'{name}'.*{re.escape(why)}"):
        TowedWheelParams(**start)
    log = Logger()
    with pytest.raises(Exception):
        slave(fmu_dir, f"combination_{name}", logger=log, start=start)
    assert any(st == 3 and f"'{name}'" in m and why in m for st, m in log.messages), \
        log.messages


_PHYS = {f for f in TowedWheelParams.__dataclass_fields__}
_OPTS = {f for f in SolverOptions.__dataclass_fields__}


@pytest.mark.parametrize("name,which", [b for b in BOUNDS if b[0] in _PHYS | _OPTS])
def test_library_accepts_the_same_ranges(name, which):
    """The library's make_solver takes what the FMUs take (sigma: the nonlinear solver's
    range; the speed v is the FMUs' input pair)."""
    bound, beyond = _values(name, which)
    start = _start(name, bound)
    p = TowedWheelParams(**{k: v for k, v in start.items() if k in _PHYS})
    o = SolverOptions(**{k: v for k, v in start.items() if k in _OPTS})
    make_solver(p, o, psidot0=-2.0).run(2)
    with pytest.raises(ParameterError, match=f"'{name}'"):
        bad = _start(name, beyond)
        make_solver(TowedWheelParams(**{k: v for k, v in bad.items() if k in _PHYS}),
                    SolverOptions(**{k: v for k, v in bad.items() if k in _OPTS}))


def test_one_speed_range_everywhere():
    """The towing speed has one range, defined once (``params.SPEED_MAX``, realistic: an
    aircraft lands at under 100 m/s): the parameter v, the FMUs' hitch velocity inputs
    (and so the generated C table), the solver's input check and the CLI's --set."""
    from pathlib import Path

    from towedwheel.cli import main
    from towedwheel.fields import field_map
    from towedwheel.nonlinear.options import _INPUT_RANGES
    from towedwheel.params import SPEED_MAX

    assert SPEED_MAX == 150.0
    r = field_map(TowedWheelParams)["v"].metadata["range"]
    assert (r.lo, r.hi) == (0.0, SPEED_MAX)
    var = {v.name: v for v in VARIABLES}
    for name in ("v_hitch_x", "v_hitch_y"):
        assert (var[name].min, var[name].max) == (-SPEED_MAX, SPEED_MAX), name
    for name in ("v", "w"):
        rng = _INPUT_RANGES[name][1]
        assert (rng.lo, rng.hi) == (-SPEED_MAX, SPEED_MAX), name
    header = (Path(__file__).resolve().parents[1] / "fmu_src" / "native" /
              "tw_vars.h").read_text()
    assert "{\"v_hitch_x\", 0, 'R', 'i', -150.0, 150.0," in header
    make_solver(TowedWheelParams(v=SPEED_MAX), SolverOptions(n=40))
    with pytest.raises(ParameterError, match="'v'"):
        TowedWheelParams(v=math.nextafter(SPEED_MAX, math.inf))
    with pytest.raises(ParameterError, match="'v'.*-150, 150"):
        make_solver(TowedWheelParams(), SolverOptions(n=40), v=-150.5)
    assert main(["roots", "--params", "table2_rig", "--set", "v=150.5"]) == 2


def _fmu_start_values() -> dict:
    """Every FMU input and parameter at its declared start value."""
    return {v.name: v.start for v in VARIABLES if v.causality != "output"}


@pytest.mark.parametrize("vx,vy", [(0.0, 0.3), (-0.2, 0.3), (120.0, -120.0)])
def test_fmu_parameter_v_is_the_hitch_speed_at_initialisation(vx, vy):
    """build_params: the parameter v is the hitch speed |V| = hypot(v_hitch_x, v_hitch_y)
    at initialisation, at most SPEED_MAX (150 m/s; each input is within +-150, their
    norm may not be): a hitch moving along ground Y or backwards has the speed of its
    velocity vector.  rel 1e-15: math.hypot is correctly rounded to within an ulp."""
    vals = dict(_fmu_start_values(), v_hitch_x=vx, v_hitch_y=vy)
    assert build_params(vals).v == pytest.approx(min(math.hypot(vx, vy), 150.0), rel=1e-15)


def test_fmu_accelerations_reach_the_solver_as_named():
    """The FMU inputs become the solver's inputs by their meaning: a_hitch_x is
    d v_hitch_x/dt (the solver's vdot), a_hitch_y is d v_hitch_y/dt (wdot).  From rest
    (psi0 = 0 along the hitch velocity, psidot0 = 0, q = 0: no tyre force, no damping),
    psiddot(0) is the hitch inertia moment's alone, m l_c (a_y cos psi - a_x sin psi)/J_A
    = m l_c a_y / J_A (rel 1e-12: one division and two products; swapped it is 4 times
    that here)."""
    vals = dict(_fmu_start_values(), a_hitch_x=2.0, a_hitch_y=0.5, psi0=0.0, psidot0=0.0)
    p = build_params(vals)
    s = make_solver(p, build_options(vals), psi0=0.0, psidot0=0.0, **solver_inputs(vals))
    assert solver_inputs(vals)["vdot"] == 2.0 and solver_inputs(vals)["wdot"] == 0.5
    psiddot = float(s.out[OUTPUT_NAMES.index("psiddot")])
    assert psiddot == pytest.approx(p.m * p.l_c * 0.5 / p.J_A, rel=1e-12)
