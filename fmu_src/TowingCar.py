"""FMI 2.0 co-simulation slave ``TowingCar``: the towing vehicle for TowedWheel.

A thin adapter over ``towedwheel.vehicle.BicycleCar`` (linear single-track car with a
hitch behind the rear axle). Its outputs ``v``, ``w``, ``wdot`` connect to TowedWheel's
inputs of the same names, TowedWheel's ``F_hitch_x``, ``F_hitch_y`` to its inputs of the
same names. No physics here; life cycle and statuses as in TowedWheel.py
(``towedwheel.fmu_common.StatusSlave``). ``build_fmu.py`` gives the bundled package its
own name.
"""

import importlib

from pythonfmu.default_experiment import DefaultExperiment

_PKG = "towedwheel"

_common = importlib.import_module(_PKG + ".fmu_common")
_params, _vparams, _car = _common.modules(
    _PKG, "params", "vehicle.params", "vehicle.bicycle")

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


class TowingCar(_common.StatusSlave):
    description = "Linear single-track towing car with a hitch behind the rear axle"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._fields = _common.register_plain(self, _IN, _vparams.CarParams, _car.OUTPUTS,
                                              _DESC, self._output)
        for name in _car.OUTPUTS:
            setattr(self, "_o_" + name, 0.0)
        self._model = None

    def _initialise(self):
        self._model = None
        c = _vparams.CarParams(**{d["name"]: getattr(self, d["name"]) for d in self._fields})
        self._model = _car.BicycleCar(c, self._t0)
        self._publish()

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

    def _step(self, t, h):
        self._model.step(h, self.delta, self.F_hitch_x, self.F_hitch_y)
        self._publish()

    def _after_restore(self):
        self._publish()
