"""FMI 2.0 co-simulation slave ``TyreModels``: the reference tyre models of the caster-wheel
benchmark behind the tyre interface (inputs u, v_y, r, psi, y_c, ydot_c; outputs F_y,
M_z, P_slip; SI), with a model-selection parameter ``model``.

A thin adapter: the variables come from ``towedwheel.tyres.fmu_variables``, the tyre is
built when initialisation ends (``towedwheel.tyres.fmu_adapter.make_stepper``), ``do_step``
advances it with the inputs held.  No physics in this file.

Direct feedthrough: F_y and M_z depend on the current inputs (the damping b acts on
v_y and r), so reading an output after setting inputs evaluates the tyre at its current
state with those inputs (fmi2GetReal), without advancing time.

Errors: no FMI call raises (pythonfmu turns an exception into fmi2Fatal).  Setters only
store values; bad parameters are logged (fmi2Error) when initialisation ends and every
``do_step`` then returns False (fmi2Discard); bad inputs (non-finite, u <= 0) make that
``do_step`` return False with a logged message and leave the state untouched.

``build_fmu.py`` replaces the package name below by a name unique to this build.
"""

import importlib

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

_PKG = "towedwheel"

_vars = importlib.import_module(_PKG + ".tyres.fmu_variables")
_adapter = importlib.import_module(_PKG + ".tyres.fmu_adapter")
_base = importlib.import_module(_PKG + ".tyres.base")
_common = importlib.import_module(_PKG + ".fmu_common")



class TyreModels(Fmi2Slave):
    author = "towedwheel developers"
    description = ("Reference tyre models of the caster-wheel benchmark (stretched string, "
                   "brush, von Schlippe-Dietrich, straight tangent, Pacejka relaxation, "
                   "TMeasy) behind one tyre interface; parameter 'model' selects one")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7.0's wrapper corrupts the heap at process exit unless its
        # global interpreter handle is reset first (towedwheel.fmu_common)
        guard = _common.guard_process_exit(self.resources, type(self).__name__)
        if guard is not None:
            self.log(guard, Fmi2Status.warning)
        self._vars = _vars.TYRE_VARIABLES
        for var in self._vars:
            setattr(self, var.name, var.start)
            self.register_variable(_common.scalar_variable(var))
        self._inputs = [v.name for v in self._vars if v.causality == "input"]
        self._input_vrs = {vr for vr, v in self.vars.items() if v.name in self._inputs}
        self._stepper = None
        self._error = "not initialised"
        self._dirty = False
        self._t0 = 0.0

    # -- life cycle ------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time)

    def exit_initialization_mode(self):
        self._build()

    def _values(self):
        return {v.name: getattr(self, v.name) for v in self._vars}

    def _build(self):
        self._stepper = None
        self._error = None
        try:
            self._stepper = _adapter.make_stepper(self._values(), self._t0)
            self._dirty = True
        except Exception as exc:  # noqa: BLE001 - never let an exception reach FMI
            self._error = f"{type(exc).__name__}: {exc}"
            self.log(f"TyreModels: cannot initialise: {self._error}", Fmi2Status.error)

    def _kin(self):
        return _base.Kinematics(*(float(getattr(self, n)) for n in self._inputs))

    def _publish(self, out):
        self.F_y = float(out.F_y)
        self.M_z = float(out.M_z)
        self.P_slip = float(out.contact.get("P_slip", 0.0))

    # -- direct feedthrough: outputs follow the inputs set since the last call -----------
    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        if any(vr in self._input_vrs for vr in vrs):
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

    def do_step(self, current_time, step_size):
        if self._stepper is None:
            self.log(f"TyreModels: not initialised: {self._error}", Fmi2Status.error)
            return False
        try:
            out = self._stepper.do_step(float(current_time), float(step_size), self._kin())
        except Exception as exc:  # noqa: BLE001
            self.log(f"TyreModels: doStep(t = {current_time}, h = {step_size}) rejected: "
                     f"{exc}", Fmi2Status.discard)
            return False
        self._publish(out)
        self._dirty = False
        return True

    # -- FMU state: the registered variables and the tyre's state and history -----------
    def _get_fmu_state(self):
        return {"vars": self._values(),
                "stepper": None if self._stepper is None else self._stepper.get_state(),
                "error": self._error, "t0": self._t0, "dirty": self._dirty}

    def _set_fmu_state(self, state):
        try:
            for name, val in state["vars"].items():
                setattr(self, name, val)
            self._error = state["error"]
            self._t0 = state["t0"]
            self._dirty = state.get("dirty", True)
            if state["stepper"] is None:
                self._stepper = None
            else:
                if self._stepper is None:
                    self._build()
                self._stepper.set_state(state["stepper"])
        except Exception as exc:  # noqa: BLE001
            self._error = f"{type(exc).__name__}: {exc}"
            self._stepper = None
            self.log(f"TyreModels: cannot restore state: {self._error}", Fmi2Status.error)
