"""FMI 2.0 co-simulation slave ``TyreModels``: the reference tyre models of the caster-wheel
benchmark behind the tyre interface (inputs u, v_y, r, psi, y_c, ydot_c; outputs F_y,
M_z, P_slip; SI), with a model-selection parameter ``model``.

A thin adapter: the variables come from ``towedwheel.tyres.fmu_variables``, the tyre is
built when initialisation ends (``towedwheel.tyres.fmu_adapter.make_stepper``), ``do_step``
advances it with the inputs held.  No physics in this file.

Direct feedthrough: F_y and M_z depend on the current inputs (the damping b acts on
v_y and r), so reading an output after setting inputs evaluates the tyre at its current
state with those inputs (fmi2GetReal), without advancing time.

Life cycle and statuses: ``towedwheel.fmu_common.StatusSlave`` (a bad parameter makes
fmi2ExitInitializationMode answer fmi2Error with the message; bad inputs (non-finite,
u <= 0) make that doStep answer fmi2Discard with a logged message and leave the state
untouched; nothing raises into FMI, which pythonfmu would turn into fmi2Fatal).

``build_fmu.py`` replaces the package name below by a name unique to this build.
"""

import importlib

from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

_PKG = "towedwheel"

_common = importlib.import_module(_PKG + ".fmu_common")
_vars, _adapter, _base = _common.modules(
    _PKG, "tyres.fmu_variables", "tyres.fmu_adapter", "tyres.base")



class TyreModels(_common.StatusSlave):
    description = ("Reference tyre models of the caster-wheel benchmark (stretched string, "
                   "brush, von Schlippe-Dietrich, straight tangent, Pacejka relaxation, "
                   "TMeasy) behind one tyre interface; parameter 'model' selects one")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._vars = _vars.TYRE_VARIABLES
        for var in self._vars:
            setattr(self, var.name, var.start)
            self.register_variable(_common.scalar_variable(var))
        self._inputs = [v.name for v in self._vars if v.causality == "input"]
        self._input_vrs = {vr for vr, v in self.vars.items() if v.name in self._inputs}
        self._stepper = None
        self._dirty = False

    def _initialise(self):
        self._stepper = None
        vals = {v.name: getattr(self, v.name) for v in self._vars}
        self._stepper = _adapter.make_stepper(vals, self._t0)
        self._dirty = True

    def _kin(self):
        return _base.Kinematics(*(float(getattr(self, n)) for n in self._inputs))

    def _publish(self, out):
        self.F_y = float(out.F_y)
        self.M_z = float(out.M_z)
        self.P_slip = float(out.contact.get("P_slip", 0.0))

    # -- direct feedthrough: outputs follow the inputs set since the last call -----------
    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        if self._verdict == 0 and any(vr in self._input_vrs for vr in vrs):
            self._dirty = True

    def get_real(self, vrs):
        if self._dirty and self._stepper is not None:
            self._dirty = False
            try:
                self._publish(self._stepper.outputs(self._kin()))
            except Exception as exc:  # noqa: BLE001
                self.log(f"TyreModels: outputs not updated for the inputs set: {exc}",
                         Fmi2Status.warning)
        return super().get_real(vrs)

    def _step(self, t, h):
        out = self._stepper.do_step(t, h, self._kin())
        self._publish(out)
        self._dirty = False

    # -- FMU state: the tyre's state and history ------------------------------------------
    def _model_ready(self):
        return self._stepper is not None

    def _model_state(self):
        return {"stepper": self._stepper.get_state(), "dirty": self._dirty,
                "outputs": [self.F_y, self.M_z, self.P_slip]}

    def _restore_model(self, state):
        if state is None:
            self._stepper = None
            return
        if self._stepper is None:
            self._initialise()
        self._stepper.set_state(state["stepper"])
        self._dirty = state["dirty"]
        self.F_y, self.M_z, self.P_slip = state["outputs"]
