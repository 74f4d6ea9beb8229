"""FMI 2.0 co-simulation slave ``TowingVehicle``: the nonlinear planar towing vehicle.

A thin adapter over ``towedwheel.vehicle.planar.PlanarCar`` (single track, Magic-Formula
axles, any heading, drive/brake demand, standstill; hitch point behind the rear axle).
Inputs: steering ``delta``, drive/brake demand ``a_cmd`` and the trailer's ``F_hitch_x``,
``F_hitch_y`` (ground frame).  Outputs: the hitch velocity and acceleration in the ground
frame (``v_hitch_x``, ``v_hitch_y``, ``a_hitch_x``, ``a_hitch_y``, a consistent pair),
which connect to TowedWheel's inputs of the same names, and ``v``, ``w``, ``wdot``
(aliases of three of them under the linear TowingCar's output names).  No physics here; life cycle and statuses as in
TowedWheel.py (``towedwheel.fmu_common.StatusSlave``).
"""

import importlib

from pythonfmu.default_experiment import DefaultExperiment

_PKG = "towedwheel"

_common = importlib.import_module(_PKG + ".fmu_common")
_params, _vparams, _veh, _vtable = _common.modules(
    _PKG, "params", "vehicle.params", "vehicle.planar", "vehicle.fmu_variables")

# the one table of the vehicle FMUs' variables (TowingVehicleNative.fmu's tv_vars.h too)
_IN, _DESC = _vtable.INPUTS, _vtable.DESCRIPTIONS


class TowingVehicle(_common.StatusSlave):
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=1e-3)
    description = ("Nonlinear planar single-track towing vehicle (Magic-Formula axles, any "
                   "heading, drive and brake) with a hitch behind the rear axle")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._fields = _common.register_plain(self, _IN, _vparams.PlanarCarParams,
                                              _veh.OUTPUTS, _DESC, self._output)
        self._model = None

    def _initialise(self):
        self._model = None
        c = _vparams.PlanarCarParams(**{d["name"]: getattr(self, d["name"])
                                       for d in self._fields})
        self._model = _veh.PlanarCar(c, self._t0)

    def _output(self, name):
        # before initialisation ends: the vehicle at its initial state (so that a master
        # transferring values in initialisation mode hands the trailer the right speed)
        if self._model is None:
            try:
                c = _vparams.PlanarCarParams(**{d["name"]: getattr(self, d["name"])
                                               for d in self._fields})
            except _params.ParameterError:
                return 0.0
            return float(_veh.PlanarCar(c, self._t0).out[name])
        return float(self._model.out[name])

    def _step(self, t, h):
        self._model.step(h, self.delta, self.a_cmd, self.F_hitch_x, self.F_hitch_y)

