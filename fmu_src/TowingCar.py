"""FMI 2.0 co-simulation slave ``TowingCar``: the towing vehicle for TowedWheel.

A thin adapter over ``towedwheel.vehicle.BicycleCar`` (linear single-track car with a
hitch behind the rear axle). Its outputs ``v``, ``w``, ``wdot`` connect to TowedWheel's
inputs of the same names, TowedWheel's ``F_hitch_x``, ``F_hitch_y`` to its inputs of the
same names. No physics here; errors are logged and answered with fmi2Discard, never
raised (see TowedWheel.py). ``build_fmu.py`` gives the bundled package its own name.
"""

import importlib

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Real

_PKG = "towedwheel"

_params = importlib.import_module(_PKG + ".params")
_car = importlib.import_module(_PKG + ".vehicle.bicycle")
_common = importlib.import_module(_PKG + ".fmu_common")

_IN = (("delta", "rad", "steering angle (manoeuvre 0), positive to the left"),
       ("F_hitch_x", "N", "TowedWheel's F_hitch_x: force of the king pin on the towed "
                          "structure along X (the car receives its negative)"),
       ("F_hitch_y", "N", "TowedWheel's F_hitch_y: force of the king pin on the towed "
                          "structure along Y (the car receives its negative)"))
_DESC = {"v": "hitch velocity along the ground X axis (TowedWheel input v)",
         "w": "hitch velocity along the ground Y axis (TowedWheel input w)",
         "wdot": "hitch acceleration along Y (TowedWheel input wdot)",
         "X": "position of the car's centre of mass along X",
         "Y": "position of the car's centre of mass along Y",
         "psi_c": "heading angle of the car", "r": "yaw rate of the car",
         "v_y": "lateral velocity of the centre of mass in the car frame",
         "delta_applied": "steering angle applied", "Y_hitch": "lateral position of the hitch point",
         "P_hitch": "power the car delivers to the trailer through the hitch",
         "P_drive": "drive power needed for the trailer's longitudinal hitch force",
         "a_y": "lateral acceleration of the centre of mass"}


class TowingCar(Fmi2Slave):
    author = "towedwheel developers"
    description = "Linear single-track towing car with a hitch behind the rear axle"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7.0's wrapper corrupts the heap at process exit unless its
        # global interpreter handle is reset first (towedwheel.fmu_common)
        guard = _common.guard_process_exit(self.resources, type(self).__name__)
        if guard is not None:
            self.log(guard, Fmi2Status.warning)
        for name, unit, desc in _IN:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=desc))
        self._fields = _params.describe_fields(_params.CarParams)
        for d in self._fields:
            setattr(self, d["name"], float(d["default"]))
            self.register_variable(Real(d["name"], causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed,
                                        description=d["description"]))
        for name in _car.OUTPUTS:
            setattr(self, "_o_" + name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        description=_DESC[name],
                                        getter=(lambda n=name: self._output(n))))
        self._model = None
        self._error = None
        self._t0 = 0.0

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time)

    def exit_initialization_mode(self):
        self._model = None
        try:
            c = _params.CarParams(**{d["name"]: getattr(self, d["name"]) for d in self._fields})
            self._model = _car.BicycleCar(c, self._t0)
            self._publish()
        except Exception as exc:  # noqa: BLE001
            self._error = f"{type(exc).__name__}: {exc}"
            self.log(f"TowingCar: cannot initialise: {self._error}", Fmi2Status.error)

    def _output(self, name):
        # before initialisation ends the outputs are those of the car at rest on its
        # path (v = U), so that a master transferring values in initialisation mode
        # (libcosim does) hands the trailer the right towing speed
        if self._model is None:
            return float(self.U) if name == "v" else 0.0
        return float(getattr(self, "_o_" + name))

    def _publish(self):
        for k, v in self._model.out.items():
            setattr(self, "_o_" + k, float(v))

    def do_step(self, current_time, step_size):
        if self._model is None:
            self.log(f"TowingCar: not initialised: {self._error}", Fmi2Status.error)
            return False
        try:
            self._model.step(step_size, self.delta, self.F_hitch_x, self.F_hitch_y)
        except Exception as exc:  # noqa: BLE001
            self.log(f"TowingCar: doStep rejected: {exc}", Fmi2Status.discard)
            return False
        self._publish()
        return True

    def _get_fmu_state(self):
        vals = {n: getattr(self, n) for n, _, _ in _IN}
        vals.update({d["name"]: getattr(self, d["name"]) for d in self._fields})
        return {"vars": vals, "model": None if self._model is None else self._model.get_state()}

    def _set_fmu_state(self, state):
        try:
            for k, v in state["vars"].items():
                setattr(self, k, v)
            if state["model"] is not None:
                if self._model is None:
                    self.exit_initialization_mode()
                self._model.set_state(state["model"])
                self._publish()
        except Exception as exc:  # noqa: BLE001
            self.log(f"TowingCar: cannot restore state: {exc}", Fmi2Status.error)
