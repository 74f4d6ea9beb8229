"""The harness with tyre FMUs of one's own (probe22d, probe23b): what it accepts and refuses.

The interface checks read a modelDescription.xml written into a tmp_path folder
(``FmuTyre`` takes an unzipped FMU folder), the run-time checks drive ``FmuTyre`` with a
stand-in for fmpy's FMU2Slave, and the growth-rate checks run the harness's caster
(``simulate_fmu``) with a tyre in Python behind the same open / outputs / step / close
calls.  The linearity and sign checks (probe23b) run small pythonfmu tyre FMUs built
into a tmp_path folder (``own_fmu``, 0.2 s each) through fmpy, as a user's would be.
"""

import math
import re

import numpy as np
import pytest

pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402
from towedwheel.params import ParameterError, TowedWheelParams  # noqa: E402
from towedwheel.tyres.harness import FmuTyre, HarnessError, growth  # noqa: E402
from towedwheel.tyres.params import TyreHarnessParams  # noqa: E402

pytestmark = pytest.mark.fmu

SI = {"u": "m/s", "v_y": "m/s", "r": "rad/s", "psi": "rad", "y_c": "m", "ydot_c": "m/s",
      "F_y": "N", "M_z": "N.m", "P_slip": "W"}
INPUTS = ["u", "v_y", "r", "psi", "y_c", "ydot_c"]


def _xml(tmp_path, variables=None, version="2.0", units=None, extra=""):
    """A folder with a valid FMI 2.0 co-simulation modelDescription.xml of ``variables``
    ((name, causality, type, unit or None), default the interface with its SI units)."""
    if variables is None:
        variables = ([(n, "input", "Real", SI[n]) for n in INPUTS]
                     + [(n, "output", "Real", SI[n]) for n in ("F_y", "M_z", "P_slip")])
    rows, outs = [], []
    for i, (name, causality, kind, unit) in enumerate(variables, start=1):
        attrs = f' unit="{unit}"' if unit else ""
        start = ' start="0"' if causality == "input" else ""
        discrete = ' variability="discrete"' if kind != "Real" else ""
        rows.append(f'<ScalarVariable name="{name}" valueReference="{i}" '
                    f'causality="{causality}"{discrete}><{kind}{attrs}{start}/>'
                    f'</ScalarVariable>')
        if causality == "output":
            outs.append(f'<Unknown index="{i}"/>')
    # every unit used is defined (fmpy's validation), ``units`` {name: BaseUnit element}
    used = sorted({u for *_, u in variables if u})
    unit_defs = ("<UnitDefinitions>" + "".join(f'<Unit name="{u}">{(units or {}).get(u, "")}'
                                               f'</Unit>' for u in used)
                 + "</UnitDefinitions>") if used else ""
    text = (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion='
            f'"{version}" modelName="Own" guid="{{0}}"><CoSimulation modelIdentifier="Own"/>'
            f'{unit_defs}{extra}<ModelVariables>{"".join(rows)}</ModelVariables>'
            f'<ModelStructure><Outputs>{"".join(outs)}</Outputs></ModelStructure>'
            f'</fmiModelDescription>')
    (tmp_path / "modelDescription.xml").write_text(text)
    return tmp_path


def _swap(target, change):
    """The interface variables with ``target``'s (name, causality, type, unit) changed."""
    out = []
    for n in INPUTS + ["F_y", "M_z", "P_slip"]:
        row = {"name": n, "causality": "input" if n in INPUTS else "output", "kind": "Real",
               "unit": SI[n]}
        if n == target:
            row.update(change)
        out.append(tuple(row.values()))
    return out


def test_the_interface_with_its_si_units_is_accepted(tmp_path):
    t = FmuTyre(_xml(tmp_path))
    assert t.out_names == ["F_y", "M_z", "P_slip"]


def test_a_unit_defined_as_si_base_units_with_factor_one_is_accepted(tmp_path):
    """A unit of another name whose BaseUnit is rad/s with factor 1 is the SI one."""
    units = {"rps": '<BaseUnit s="-1" rad="1"/>'}
    FmuTyre(_xml(tmp_path, _swap("r", {"unit": "rps"}), units=units))


@pytest.mark.parametrize("name, change, needle", [
    # another unit: the harness sends SI and converts nothing (before: run silently)
    ("psi", {"unit": "deg"}, "psi has unit 'deg', the interface's is rad"),
    ("u", {"unit": "km/h"}, "u has unit 'km/h', the interface's is m/s"),
    ("M_z", {"unit": "kN.m"}, "M_z has unit 'kN.m', the interface's is N.m"),
    ("P_slip", {"unit": "kW"}, "P_slip has unit 'kW', the interface's is W"),
    # another case or spelling: named (before: only "F_y missing")
    ("F_y", {"name": "Fy"}, "F_y missing (the FMU has Fy; names are matched exactly)"),
    ("v_y", {"name": "V_Y"}, "v_y missing (the FMU has V_Y; names are matched exactly)"),
    # the right name with the wrong causality or type (before: "missing", or accepted)
    ("F_y", {"causality": "local"}, "F_y is local, not output"),
    ("r", {"kind": "Integer", "unit": None}, "r is Integer, not Real"),
])
def test_an_interface_variable_of_another_unit_name_or_type_is_named(tmp_path, name,
                                                                     change, needle):
    with pytest.raises(ParameterError) as e:
        FmuTyre(_xml(tmp_path, _swap(name, change)))
    msg = str(e.value)
    assert needle in msg and "\n" not in msg, msg
    assert "all Real, SI: m/s, rad/s, rad, m, N, N.m, W" in msg   # what it expects


def test_a_scaled_base_unit_is_not_si(tmp_path):
    """A unit whose BaseUnit has the right exponents but factor pi/180 is deg."""
    units = {"grad": '<BaseUnit rad="1" factor="0.017453292519943295"/>'}
    with pytest.raises(ParameterError, match="psi has unit 'grad', the interface's is rad"):
        FmuTyre(_xml(tmp_path, _swap("psi", {"unit": "grad"}), units=units))


def test_an_invalid_model_description_is_one_line(tmp_path):
    """fmpy's schema error was a traceback (ValidationError) out of benchmark-tyres."""
    with pytest.raises(ParameterError) as e:
        FmuTyre(_xml(tmp_path, extra="<Bogus/>"))
    msg = str(e.value)
    assert "modelDescription.xml is not valid FMI" in msg and "Bogus" in msg, msg
    assert "\n" not in msg, msg


def test_an_fmi3_fmu_is_refused_naming_its_version(tmp_path):
    """An FMI 3.0 FMU passed the interface check and failed inside fmpy's FMU2Slave."""
    (tmp_path / "modelDescription.xml").write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="3.0" '
        'modelName="Own3" instantiationToken="{0}"><CoSimulation modelIdentifier="Own3"/>'
        '<ModelVariables><Float64 name="time" valueReference="0" causality="independent" '
        'variability="continuous"/>'
        + "".join(f'<Float64 name="{n}" valueReference="{i}" causality="input" start="0"/>'
                  for i, n in enumerate(INPUTS, start=1))
        + '<Float64 name="F_y" valueReference="7" causality="output"/>'
          '<Float64 name="M_z" valueReference="8" causality="output"/></ModelVariables>'
          '<ModelStructure><Output valueReference="7"/><Output valueReference="8"/>'
          '</ModelStructure></fmiModelDescription>')
    with pytest.raises(ParameterError,
                       match=r"is FMI 3\.0; the harness runs FMI 2\.0 co-simulation FMUs"):
        FmuTyre(tmp_path)


class _Slave:
    """fmpy's FMU2Slave as far as ``FmuTyre.outputs`` / ``step`` use it."""

    def __init__(self, y=(1.0, 2.0, 3.0), fail=None, status=3):
        self.y, self.fail, self.status = list(y), fail, status

    def _maybe(self, fn):
        if self.fail == fn:
            raise FMICallException(fn, self.status)

    def setReal(self, vr, values):          # noqa: N802 - fmpy's name
        self._maybe("fmi2SetReal")

    def getReal(self, vr):                  # noqa: N802
        self._maybe("fmi2GetReal")
        return self.y

    def doStep(self, **kw):                 # noqa: N802
        self._maybe("fmi2DoStep")


KIN = [0.3, -1e-3, 0.0, 0.0, 0.0, -1e-3]


def test_a_non_finite_output_is_the_tyres_not_a_diverged_caster(tmp_path):
    """A NaN F_y was "caster run with the tyre FMU diverged" (a SolverFailure)."""
    t = FmuTyre(_xml(tmp_path))
    t.fmu, t.t = _Slave(y=(math.nan, 0.0, 0.0)), 0.25
    with pytest.raises(HarnessError) as e:
        t.outputs(KIN)
    msg = str(e.value)
    assert "returned F_y = nan after t = 0.25 s" in msg and "u = 0.3" in msg, msg


@pytest.mark.parametrize("fail, status, needle", [
    ("fmi2GetReal", 4, "refused fmi2GetReal after t = 0 s (fmi2Fatal)"),   # was a traceback
    ("fmi2SetReal", 3, "refused fmi2SetReal after t = 0 s (fmi2Error)"),   # was a traceback
])
def test_an_fmu_failing_to_set_or_get_is_a_harness_error(tmp_path, fail, status, needle):
    t = FmuTyre(_xml(tmp_path))
    t.fmu = _Slave(fail=fail, status=status)
    with pytest.raises(HarnessError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        t.outputs(KIN)


@pytest.mark.parametrize("status, name", [(2, "fmi2Discard"), (3, "fmi2Error"),
                                          (4, "fmi2Fatal")])
def test_a_refused_step_names_the_status_and_keeps_one_line(tmp_path, status, name):
    """The status was a bare number ("status 2"); a Python slave's multi-line message
    is joined onto one line."""
    t = FmuTyre(_xml(tmp_path))
    t.fmu = _Slave(fail="fmi2DoStep", status=status)
    t.log.messages.append((status, "Fatal py exception\nRuntimeError('no')"))
    with pytest.raises(HarnessError) as e:
        t.step(0.5, 0.01, KIN)
    msg = str(e.value)
    assert f"refused doStep(t = 0.5, h = 0.01) ({name})" in msg, msg
    assert "Fatal py exception RuntimeError('no')" in msg and "\n" not in msg, msg


class _PointTyre:
    """A linear point tyre F_y = s C alpha, alpha = -v_y/u, M_z = 0, behind the calls
    ``simulate_fmu`` makes; s = -1 is the opposite sign convention."""

    def __init__(self, C, sign=1.0):
        self.C, self.sign, self.kin = C, sign, None
        self.out_names = ["F_y", "M_z"]

    def open(self, p):
        pass

    def outputs(self, kin):
        return [-self.sign * self.C * kin[1] / kin[0], 0.0]

    def step(self, t, h, kin):
        pass

    def close(self):
        pass


P1 = TowedWheelParams()      # the library's default wheel: Table 1 (l = 0.1975 m, b_t = 0)


def test_the_linear_point_tyre_gives_its_closed_form_growth_rate():
    """J psi'' + (b_t + C l^2/v) psi' + l C psi = 0 (F_y = C (psi + l psi'/v) linearised):
    at C = 100 N the roots are -1.648 +- 1.501i 1/s at Table 1's v = 0.2978 m/s."""
    p, C = P1, 100.0
    c = (p.b_t + C * p.l ** 2 / p.v) / p.J_A
    w = math.sqrt(p.l * C / p.J_A - 0.25 * c * c)
    g = growth(_PointTyre(C), p, TyreHarnessParams(t_end=20.0, h_max=0.01, n_comm=20))
    # the harness's splitting error omega^4 h^3/8 = 6e-7 1/s at h = 6.6 ms: 1e-4 relative
    # is the fit's margin, still 1e4 below the sign-flipped tyre's difference
    assert g["growth_rate_per_s"] == pytest.approx(-0.5 * c, rel=1e-4)
    assert g["frequency_hz"] == pytest.approx(w / (2 * math.pi), rel=1e-4)


def test_a_tyre_of_the_opposite_sign_is_refused_not_told_to_run_longer():
    """F_y = -C alpha makes the caster diverge and flip round (psi -> pi): the fit
    failed with "run longer (t_end)", advice that cannot help; now the run is refused
    as having left the linear regime, naming the sign convention."""
    with pytest.raises(HarnessError) as e:
        growth(_PointTyre(100.0, sign=-1.0), P1,
               TyreHarnessParams(t_end=20.0, h_max=0.01, n_comm=20))
    msg = str(e.value)
    assert "left the linear regime" in msg and "opposite sign" in msg, msg
    assert "run longer" not in msg, msg


def test_a_fit_beyond_small_angles_is_refused(monkeypatch):
    """A run whose psi reaches 0.5 rad (beyond LINEAR_PSI_MAX = 0.1 rad) is not fitted:
    a decaying oscillation there would otherwise be reported as the linear growth."""
    from towedwheel.tyres import harness
    t = np.linspace(0.0, 6.0, 2401)

    def big(tyre, p, t_end, psidot0, hp):
        return {"t": t, "psi": 0.5 * np.exp(-0.1 * t) * np.sin(2 * math.pi * t),
                "h": 2.5e-3, "wall_s": 0.0}
    monkeypatch.setattr(harness, "simulate_fmu", big)
    with pytest.raises(HarnessError, match=r"\|psi\| reached 0\.488 rad > 0\.1 rad"):
        growth(None, P1, TyreHarnessParams())


# The interface's SI dimensions (kg, m, s, rad), written from the physics, not from the
# harness's table (mut22e): speeds m/s, the yaw rate rad/s, an angle, a length, a force
# (kg m s^-2), a moment (kg m^2 s^-2) and a power (kg m^2 s^-3).
SI_DIMENSIONS = {"u": (0, 1, -1, 0), "v_y": (0, 1, -1, 0), "r": (0, 0, -1, 1),
                 "psi": (0, 0, 0, 1), "y_c": (0, 1, 0, 0), "ydot_c": (0, 1, -1, 0),
                 "F_y": (1, 1, -2, 0), "M_z": (1, 2, -2, 0), "P_slip": (1, 2, -3, 0)}


def _base_unit(exps, **more):
    attrs = {k: e for k, e in zip(("kg", "m", "s", "rad"), exps) if e}
    attrs.update(more)
    return "<BaseUnit " + " ".join(f'{k}="{e}"' for k, e in attrs.items()) + "/>"


@pytest.mark.parametrize("name", sorted(SI_DIMENSIONS))
def test_a_unit_of_its_own_name_is_judged_by_its_dimension(tmp_path, name):
    """Each interface variable in a unit named 'mine' is accepted when its BaseUnit is the
    variable's SI dimension with factor 1 (the harness converts nothing, so it is SI), and
    refused when one exponent is off (P_slip in J, r in Hz, a force in kg m/s ...)."""
    exps = SI_DIMENSIONS[name]
    ok = tmp_path / "ok"
    ok.mkdir()
    FmuTyre(_xml(ok, _swap(name, {"unit": "mine"}), units={"mine": _base_unit(exps)}))
    for i in range(4):
        wrong = list(exps)
        wrong[i] += 1
        d = tmp_path / f"wrong{i}"
        d.mkdir()
        with pytest.raises(ParameterError, match=f"{name} has unit 'mine'"):
            FmuTyre(_xml(d, _swap(name, {"unit": "mine"}),
                         units={"mine": _base_unit(wrong)}))


@pytest.mark.parametrize("more", [{"offset": "1"}, {"offset": "-273.15"}, {"K": "1"},
                                  {"A": "1"}, {"mol": "1"}, {"cd": "-1"}])
def test_a_unit_with_an_offset_or_another_base_unit_is_not_si(tmp_path, more):
    """The right kg, m, s, rad exponents with factor 1 are not enough: an offset shifts
    the value (the harness would send SI numbers into it), and a unit with a kelvin,
    ampere, mole or candela exponent is another quantity."""
    units = {"mine": _base_unit(SI_DIMENSIONS["psi"], **more)}
    with pytest.raises(ParameterError, match="psi has unit 'mine', the interface's is rad"):
        FmuTyre(_xml(tmp_path, _swap("psi", {"unit": "mine"}), units=units))


def _with_declared_type(folder, unit, factor):
    """The interface with psi's unit given by its declaredType 'Angle' (a TypeDefinition
    in ``unit``, whose BaseUnit is rad with ``factor``), not on the variable."""
    _xml(folder, _swap("psi", {"unit": None}))
    md = folder / "modelDescription.xml"
    text = md.read_text()
    text = text.replace("</UnitDefinitions>",
                        f'<Unit name="{unit}"><BaseUnit rad="1" factor="{factor}"/></Unit>'
                        f'</UnitDefinitions><TypeDefinitions><SimpleType name="Angle">'
                        f'<Real unit="{unit}"/></SimpleType></TypeDefinitions>')
    old = '<ScalarVariable name="psi" valueReference="4" causality="input"><Real start="0"/>'
    assert old in text
    text = text.replace(old, old.replace("<Real ", '<Real declaredType="Angle" '))
    md.write_text(text)
    return folder


def test_the_unit_of_a_declared_type_is_checked(tmp_path):
    """psi of a type in deg (factor pi/180) is refused like psi in deg; of a type in an
    SI angle of another name (factor 1) accepted."""
    (tmp_path / "deg").mkdir()
    (tmp_path / "si").mkdir()
    with pytest.raises(ParameterError, match="psi has unit 'deg', the interface's is rad"):
        FmuTyre(_with_declared_type(tmp_path / "deg", "deg", math.pi / 180))
    FmuTyre(_with_declared_type(tmp_path / "si", "radian", 1.0))


def test_a_unit_is_judged_by_its_own_definition_not_another(tmp_path):
    """psi in deg is refused even when the FMU also defines an SI angle ('radian', used by
    a local variable): only the definition of the declared unit's name counts."""
    variables = _swap("psi", {"unit": "deg"}) + [("angle", "local", "Real", "radian")]
    units = {"deg": '<BaseUnit rad="1" factor="0.017453292519943295"/>',
             "radian": '<BaseUnit rad="1"/>'}
    with pytest.raises(ParameterError, match="psi has unit 'deg', the interface's is rad"):
        FmuTyre(_xml(tmp_path, variables, units=units))


def test_a_tyre_without_p_slip_is_accepted(tmp_path):
    """P_slip is optional (docs/tyre_models.md): the interface without it is accepted
    and reads F_y, M_z only; a P_slip that is not an output is not the interface's."""
    rows = [r for r in _swap("u", {}) if r[0] != "P_slip"]
    t = FmuTyre(_xml(tmp_path, rows))
    assert t.out_names == ["F_y", "M_z"]
    (tmp_path / "local").mkdir()
    t = FmuTyre(_xml(tmp_path / "local", rows + [("P_slip", "local", "Real", "W")]))
    assert t.out_names == ["F_y", "M_z"]


def test_a_fit_beyond_small_angles_is_refused_on_either_side(monkeypatch):
    """|psi| is what leaves the linear regime: a run whose positive side stays at 0.05 rad
    but whose negative side reaches -0.5 e^(-0.1 * 0.75) = -0.464 rad (the first trough of
    the sine, at t = 0.75 s, a sample) is refused."""
    from towedwheel.tyres import harness
    t = np.linspace(0.0, 6.0, 2401)

    def big(tyre, p, t_end, psidot0, hp):
        psi = 0.5 * np.exp(-0.1 * t) * np.sin(2 * math.pi * t)
        return {"t": t, "psi": np.minimum(psi, 0.05), "h": 2.5e-3, "wall_s": 0.0}
    monkeypatch.setattr(harness, "simulate_fmu", big)
    with pytest.raises(HarnessError, match=r"\|psi\| reached 0\.464 rad > 0\.1 rad"):
        growth(None, P1, TyreHarnessParams())
    assert f"{0.5 * math.exp(-0.075):.3g}" == "0.464"


# -- the linearity and sign checks (probe23b), with small pythonfmu tyre FMUs -----------

_SLAVE = '''
import math
import re
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {name}(Fmi2Slave):
    """A probe tyre: the interface, parameters C (N), D (N m s), sigma (m)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.u, self.v_y, self.r, self.psi, self.y_c, self.ydot_c = 1.0, 0.0, 0.0, 0.0, 0.0, 0.0
        for n in ("u", "v_y", "r", "psi", "y_c", "ydot_c"):
            self.register_variable(Real(n, causality=Fmi2Causality.input))
        self.F_y = self.M_z = self.F_state = 0.0
        for n in ("F_y", "M_z"):
            self.register_variable(Real(n, causality=Fmi2Causality.output))
        self.C, self.D, self.sigma = 100.0, 0.0, 0.079
        for n in ("C", "D", "sigma"):
            self.register_variable(Real(n, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))

    def get_real(self, vrs):
        {outputs}
        return super().get_real(vrs)

    def do_step(self, t, dt):
        {step}
        return True
'''

#: (outputs, do_step) of each probe tyre; each has its own class name, since a pythonfmu
#: FMU's slave module stays imported in the process under that name
_TYRES = {
    # the linear point tyre F_y = C alpha, alpha = -v_y/u
    "OwnPoint": ("self.F_y, self.M_z = -self.C * self.v_y / self.u, 0.0", "pass"),
    # probe22d's saturating tyre: a negative yaw damping D r saturating at r ~ 0.01 rad/s
    "OwnSat": ("self.F_y = -self.C * self.v_y / self.u; "
               "self.M_z = self.D * 0.01 * math.tanh(self.r / 0.01)", "pass"),
    # F_y of the opposite sign convention
    "OwnFlip": ("self.F_y, self.M_z = self.C * self.v_y / self.u, 0.0", "pass"),
    # a relaxation length: sigma dF/dx = C alpha - F, F_y = 0 at the start (builds up)
    "OwnRelax": ("self.F_y, self.M_z = self.F_state, 0.0",
                 "self.F_state += dt * self.u / self.sigma * "
                 "(-self.C * self.v_y / self.u - self.F_state)"),
}


@pytest.fixture(scope="module")
def own_fmu(tmp_path_factory):
    """own_fmu(name): the probe tyre ``name`` of _TYRES built with pythonfmu (once)."""
    pytest.importorskip("pythonfmu")
    from pythonfmu.builder import FmuBuilder
    built = {}

    def get(name):
        if name not in built:
            d = tmp_path_factory.mktemp(name)
            out, step = _TYRES[name]
            script = d / f"{name}.py"
            script.write_text(_SLAVE.format(name=name, outputs=out, step=step))
            built[name] = FmuBuilder.build_FMU(script, dest=d)
        return built[name]
    return get


HP20 = TyreHarnessParams(t_end=20.0, h_max=0.01, n_comm=20)     # probe22d's settings


def _point(fmu, start, hp=HP20, p=P1):
    from towedwheel.params import to_dimensionless
    from towedwheel.tyres.harness import FmuBackend
    return FmuBackend(FmuTyre(fmu, start), hp).point(p, to_dimensionless(p))


def test_a_saturating_tyre_is_refused_not_fitted_as_a_limit_cycle(own_fmu):
    """M_z = D 0.01 tanh(r/0.01), C = 100 N, D = 40 N m s: linear growth +5.9 1/s at
    Table 1 (the root of J s^2 + (C l^2/v - D) s + l C), but the run settles into a limit
    cycle of |psi| 1.9e-2 rad (< LINEAR_PSI_MAX) that was fitted as +0.0006 1/s, without
    a word (probe22d).  Now the run from psidot0/10 does not scale to it (psi/0.1 is
    about 10 x psi: a deviation of 9.5) and the point is refused, naming what to change."""
    with pytest.raises(HarnessError) as e:
        _point(own_fmu("OwnSat"), {"D": 40.0})
    msg = str(e.value)
    assert "at l = 0.1975 m, v = 0.2978 m/s" in msg and "not in the tyre's linear range" in msg
    # the measured deviation (9.48: both runs at the same limit cycle), to 2 digits
    assert re.search(r"differs by 9\.[3-6]\d* of its amplitude", msg), msg
    assert "lower --setting psidot0 or t_end" in msg and "\n" not in msg, msg


def test_the_linearity_check_passes_the_linear_point_tyre_at_one_extra_run(own_fmu):
    """The linear point tyre is fitted as before (the closed form, -1.648 1/s at Table 1,
    ``test_the_linear_point_tyre_gives_its_closed_form_growth_rate``), at the cost of one
    extra run at the point; its deviation is rounding (1e-12)."""
    row = _point(own_fmu("OwnPoint"), {"C": 100.0})
    p, C = P1, 100.0
    assert row["growth_rate_per_s"] == pytest.approx(-0.5 * (C * p.l ** 2 / p.v) / p.J_A,
                                                     rel=1e-4)   # as the stand-in's test
    lin = row["harness"]["linearity_check"]
    assert lin["runs"] == 1 and lin["largest_deviation"] < 1e-9, lin


def test_a_run_within_the_shown_linear_range_is_not_run_twice():
    """The check's cost: a growth run whose amplitudes are within LINEAR_RANGE_MARGIN
    of those already shown linear is not checked again (the same point: no extra run);
    one that goes beyond (psidot0 x 3) is."""
    from towedwheel.tyres.harness import LINEAR_RANGE_MARGIN, LinearRange
    lin = LinearRange()
    growth(_PointTyre(100.0), P1, HP20, lin)
    growth(_PointTyre(100.0), P1, HP20, lin)
    assert lin.summary["runs"] == 1
    assert LINEAR_RANGE_MARGIN < 3.0
    growth(_PointTyre(100.0), P1, HP20.replace(psidot0=3 * HP20.psidot0), lin)
    assert lin.summary["runs"] == 2


def test_a_tyre_of_the_opposite_sign_is_refused_before_any_growth_run(own_fmu, monkeypatch):
    """F_y = -C alpha: refused by the upfront sign check in one line naming the
    interface's convention, before any growth run (before probe23b: after a whole run
    in which the caster flipped round, "left the linear regime ... or the tyre's F_y
    has the opposite sign")."""
    from towedwheel.tyres import harness

    def no_run(*a, **kw):
        raise AssertionError("a growth run was started")
    monkeypatch.setattr(harness, "simulate_fmu", no_run)
    with pytest.raises(HarnessError) as e:
        _point(own_fmu("OwnFlip"), {})
    msg = str(e.value)
    assert "F_y has the opposite sign to the interface's convention" in msg, msg
    assert "alpha = -v_y/u > 0 gives F_y = C_alpha alpha > 0" in msg, msg
    # what it saw: F_y = -C tan(1e-3) = -0.1 N at the default C = 100 N
    assert "gives F_y = -0.1 N" in msg and "\n" not in msg, msg
    # (mut23a) the slip angle it names is alpha = -v_y/u = tan(psi) = +1e-3 rad, the
    # convention's positive one; the distance rolled is 5 (a + sigma) = 0.5925 m at
    # Table 1, rounded up to whole steps of v h = 2 a / n_comm (3.95 mm at n_comm = 20)
    assert "at alpha = 0.001 rad (" in msg, msg
    rolled = float(re.search(r"after rolling ([0-9.e+-]+) m at v", msg).group(1))
    dist, vh = 5 * (P1.a + P1.sigma), 2 * P1.a / HP20.n_comm
    assert dist - 1e-3 <= rolled <= dist + vh + 1e-3, (rolled, dist)   # 3 digits printed


def test_a_tyre_whose_force_builds_up_passes_the_sign_check(own_fmu):
    """A tyre with relaxation length sigma (F_y = 0 at the start, C alpha after a few
    sigma) passes: the check rolls 5 (a + sigma) = 0.59 m at Table 1 (7.5 sigma) before
    it reads F_y; the point's growth run follows."""
    from towedwheel.tyres.harness import SIGN_CHECK_PSI, sign_check
    F = sign_check(FmuTyre(own_fmu("OwnRelax")), P1, HP20)
    # C alpha (1 - e^(-7.5)) with a first-order (Euler) build-up at h = 6.6 ms: 0.1 %
    assert F == pytest.approx(100.0 * math.tan(SIGN_CHECK_PSI), rel=2e-3)
    row = _point(own_fmu("OwnRelax"), {})
    assert row["harness"]["sign_check"]["F_y_N"] == pytest.approx(F)
    # (mut23a) the row's record names the slip it was taken at: F_y = C tan(psi_rad)
    rec = row["harness"]["sign_check"]
    assert rec["F_y_N"] == pytest.approx(100.0 * math.tan(rec["psi_rad"]), rel=2e-3), rec


# -- mut23a: the checks' contracts, with tyres in Python behind the calls the harness makes --

class _SatYawTyre:
    """The linear point tyre F_y = C alpha with a yaw moment M_z = D eps tanh(r / eps):
    a negative yaw damping D (N m s) that saturates at |r| ~ eps rad/s (probe22d's
    saturating tyre with its scale eps a parameter); eps = None is its linearisation
    M_z = D r."""

    out_names = ["F_y", "M_z"]

    def __init__(self, C, D, eps):
        self.C, self.D, self.eps = C, D, eps

    def open(self, p):
        pass

    def outputs(self, kin):
        r = kin[2]
        M = self.D * r if self.eps is None else self.D * self.eps * math.tanh(r / self.eps)
        return [-self.C * kin[1] / kin[0], M]

    def step(self, t, h, kin):
        pass

    def close(self):
        pass


def test_a_run_whose_fit_is_off_its_linearisations_by_a_nonlinearity_is_refused():
    """M_z = D eps tanh(r/eps) at Table 1 (C = 100 N, D = 40 N m s, eps = 0.1 rad/s; the
    linearisation grows at +5.93 1/s, real roots) run for t_end = 1.4 s: |r| reaches
    ~0.04 rad/s, where tanh has curved by ~5 %.  Fitted without the check, the run gives
    a rate 0.30 % below that of its linearisation M_z = D r fitted at the same settings
    (the same harness, so the fit's own bias from the slower root cancels), 30 x the
    fit's margin on a linear tyre (1e-4, the point tyre's closed-form test).  The check
    sees the 10 x smaller kick deviate by 2.2e-2 of the window's amplitude and refuses
    the run; a tolerance loose enough to pass it (1e-1) would write the wrong rate."""
    from towedwheel.tyres.harness import LINEARITY_TOL, LinearRange
    hp = TyreHarnessParams(t_end=1.4, h_max=0.01, n_comm=20)
    plain = growth(_SatYawTyre(100.0, 40.0, 0.1), P1, hp)["growth_rate_per_s"]
    lin_rate = growth(_SatYawTyre(100.0, 40.0, None), P1, hp)["growth_rate_per_s"]
    # the nonlinearity's effect on the fitted rate: measured -3.0e-3 relative
    assert plain / lin_rate - 1.0 < -1e-3, (plain, lin_rate)
    lin = LinearRange()
    with pytest.raises(HarnessError, match="not in the tyre's linear range"):
        growth(_SatYawTyre(100.0, 40.0, 0.1), P1, hp, lin)
    # the deviation measured, 2.2e-2 (above the tolerance by more than 10 x)
    assert lin.summary["largest_deviation"] > 10 * LINEARITY_TOL
    assert 1.5e-2 < lin.summary["largest_deviation"] < 3e-2, lin.summary
    # and its linearisation passes the same check at these settings: measured 3.8e-6, the
    # caster's own kinematics (sin psi = psi (1 - psi^2/6): 1.1e-5 at |psi| 8.2e-3 rad)
    lin = LinearRange()
    growth(_SatYawTyre(100.0, 40.0, None), P1, hp, lin)
    assert lin.psi ** 2 / 6 < 2e-5 and lin.summary["largest_deviation"] < 2e-5, lin.summary


def test_the_shown_linear_range_is_the_union_of_both_amplitudes_of_checked_runs():
    """LinearRange skips a run only when both its largest |psi| and |psidot| are within
    LINEAR_RANGE_MARGIN of the largest shown linear (its docstring), and what it has shown
    stays shown.  The check reads the run's |psidot| only as that amplitude, so the run
    given here is the point tyre's real run with its psidot scaled (a run at another
    speed of the same set can reach a larger |psidot| at a similar |psi|)."""
    from towedwheel.tyres.harness import LINEAR_RANGE_MARGIN, LinearRange
    from towedwheel.tyres.harness_checks import simulate_fmu
    tyre = _PointTyre(100.0)
    r = simulate_fmu(tyre, P1, HP20.t_end, psidot0=HP20.psidot0, hp=HP20)
    psi, rate = float(np.max(np.abs(r["psi"]))), float(np.max(np.abs(r["psidot"])))
    lin = LinearRange()
    lin.check(tyre, P1, HP20, r)
    assert lin.summary["runs"] == 1 and (lin.psi, lin.rate) == (psi, rate)
    # a run from a 10 x smaller kick (|psi| psi/10) at 3 x the |psidot|: beyond the
    # margin in |psidot|, so checked though its |psi| is well within it
    hp10 = HP20.replace(psidot0=0.1 * HP20.psidot0)
    r10 = simulate_fmu(tyre, P1, hp10.t_end, psidot0=hp10.psidot0, hp=hp10)
    fast = dict(r10, psidot=1.5 * LINEAR_RANGE_MARGIN * rate / float(
        np.max(np.abs(r10["psidot"]))) * r10["psidot"])
    lin.check(tyre, P1, hp10, fast)
    assert lin.summary["runs"] == 2
    # shown now: |psi| up to psi (the first run's, not the smaller second's), |psidot|
    # up to 3 rate (the second's): neither run needs checking again
    assert lin.psi == psi and lin.rate == pytest.approx(1.5 * LINEAR_RANGE_MARGIN * rate)
    lin.check(tyre, P1, HP20, r)
    lin.check(tyre, P1, hp10, fast)
    assert lin.summary["runs"] == 2


class _FrictionYawTyre(_SatYawTyre):
    """_SatYawTyre with its saturation scale from the parameter set, eps = 2 mu_s rad/s
    (a yaw moment limited by friction; set at ``open``, as an FMU's parameters are from
    the set), behind the calls ``FmuBackend`` makes."""

    model_label, path, start = "friction-limited yaw moment (stand-in)", "stand-in", {}

    def open(self, p):
        self.eps = 2.0 * p.mu_s


def test_each_parameter_set_is_checked_for_linearity_on_its_own():
    """A set's verdict does not depend on the sets run before it (FmuBackend.point shows
    the linear range anew per set: the set's parameters are the tyre's, and with them its
    linear range).  At Table 1 with t_end = 1.4 s both sets grow at about +5.9 1/s to
    |psi| ~ 8e-3 rad, |r| ~ 0.05 rad/s: at mu_s = 1 (eps = 2 rad/s) linear to 1e-4
    (tanh's curvature (r/eps)^2/3 ~ 2e-4 at most), at mu_s = 0.05 (eps = 0.1 rad/s) the
    run of ``test_a_run_whose_fit_is_off_its_linearisations_by_a_nonlinearity_is_refused``
    (deviation 2.2e-2, its fit 0.3 % off the linearisation's), of smaller amplitudes than
    the first set's.  It is refused whether it is the backend's first set or follows the
    linear one."""
    from towedwheel.params import to_dimensionless
    from towedwheel.tyres.harness import LINEARITY_TOL, FmuBackend
    hp = TyreHarnessParams(t_end=1.4, h_max=0.01, n_comm=20)
    slides = P1.replace(mu_s=0.05, mu_d=0.035)
    alone = FmuBackend(_FrictionYawTyre(100.0, 40.0, None), hp)
    with pytest.raises(HarnessError, match="not in the tyre's linear range") as e_alone:
        alone.point(slides, to_dimensionless(slides))
    after = FmuBackend(_FrictionYawTyre(100.0, 40.0, None), hp)
    row = after.point(P1, to_dimensionless(P1))
    assert row["harness"]["linearity_check"]["largest_deviation"] < 0.1 * LINEARITY_TOL
    with pytest.raises(HarnessError, match="not in the tyre's linear range") as e_after:
        after.point(slides, to_dimensionless(slides))
    assert str(e_after.value) == str(e_alone.value)


def test_the_speed_scan_checks_its_runs_for_linearity():
    """The unstable speed ranges come from growth runs along v (FmuBackend.speeds), each
    checked as the point's: the saturating tyre (M_z = D 0.01 tanh(r/0.01), D = 40 N m s)
    is unstable above v = C l^2 / D = 0.098 m/s (the linearisation's damping C l^2/v - D
    changes sign) and saturates into its limit cycle there, so the scan's first speed,
    0.75 m/s (linear growth +8.1 1/s), is refused, not fitted as ~0."""
    from towedwheel.params import to_dimensionless
    from towedwheel.tyres.harness import FmuBackend

    class Sat(_SatYawTyre):
        model_label, path, start = "saturating (stand-in)", "stand-in", {}
    backend = FmuBackend(Sat(100.0, 40.0, 0.01), HP20.replace(n_scan=2, v_max=1.5))
    with pytest.raises(HarnessError, match=r"v = 0\.75 m/s: the growth-rate run is not in "
                                           r"the tyre's linear range"):
        backend.speeds(P1, to_dimensionless(P1))
