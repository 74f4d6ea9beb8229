"""FMI 2.0 co-simulation slave ``TowedWheel``: a thin adapter over towedwheel's solver.

Like Chrono's tyre FMU over its ChTire: register the variables (from
``towedwheel.fmu_interface``), build the native model when initialisation ends, sub-step
it in ``do_step`` (``towedwheel.cosim.CoSimDriver``).  No physics in this file.

Errors: no FMI call raises (pythonfmu turns an exception into fmi2Fatal).  Setters only
store values; bad parameters are reported (logged, fmi2Error category) when
initialisation ends and every ``do_step`` then returns False (fmi2Discard); bad inputs
(NaN, inf, negative speed, ...) make that ``do_step`` return False with a logged message
and leave the state untouched, so the importer can restore a saved state and go on.

``build_fmu.py`` replaces the package name below by a name unique to this build so that
several FMUs built with pythonfmu can live in one process.
"""

import importlib

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

_PKG = "towedwheel"

_iface = importlib.import_module(_PKG + ".fmu_interface")
_cosim = importlib.import_module(_PKG + ".cosim")
_nl = importlib.import_module(_PKG + ".nonlinear.solver")
_common = importlib.import_module(_PKG + ".fmu_common")



class TowedWheel(Fmi2Slave):
    author = "towedwheel developers"
    description = ("Towed caster wheel with the exact stretched-string (delayed) tyre "
                   "model and partial sliding in the contact patch")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7.0's wrapper corrupts the heap at process exit unless its
        # global interpreter handle is reset first (towedwheel.fmu_common)
        guard = _common.guard_process_exit(self.resources, type(self).__name__)
        if guard is not None:
            self.log(guard, Fmi2Status.warning)
        self._vars = _iface.VARIABLES
        index = _cosim.CoSimDriver._index
        for var in self._vars:
            getter = None
            if var.causality != "output":
                setattr(self, var.name, var.start)
            else:
                # outputs are read straight from the driver when the importer asks
                getter = (lambda n=var.name, i=index.get(var.name): self._output(n, i))
            self.register_variable(_common.scalar_variable(var, getter))
        self._outputs = [v.name for v in self._vars if v.causality == "output"]
        self._ivisc = index["W_visc"]
        self._islip = index["W_slip"]
        self._driver = None
        self._error = None
        self._t0 = 0.0

    # -- life cycle ------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time)

    def exit_initialization_mode(self):
        self._build()

    def _values(self):
        return {v.name: getattr(self, v.name) for v in self._vars if v.causality != "output"}

    def _build(self):
        self._driver = None
        self._error = None
        try:
            vals = self._values()
            params = _iface.build_params(vals)
            options = _iface.build_options(vals)
            solver = _nl.make_solver(params, options, t0=self._t0, psi0=vals["psi0"],
                                     psidot0=vals["psidot0"], v=vals["v"], w=vals["w"],
                                     wdot=vals["wdot"])
            self._driver = _cosim.CoSimDriver(solver, self._t0)
            self._publish()
        except Exception as exc:  # noqa: BLE001 - never let an exception reach FMI
            self._error = f"{type(exc).__name__}: {exc}"
            self.log(f"TowedWheel: cannot initialise: {self._error}", Fmi2Status.error)

    def _output(self, name, i):
        d = self._driver
        if d is None:
            return 0.0
        if i is None:  # E_dissipated
            return float(d.y[self._ivisc] + d.y[self._islip])
        return float(d.y[i])

    def _publish(self):
        pass  # outputs are computed on demand (see _output)


    def do_step(self, current_time, step_size):
        if self._driver is None:
            self.log(f"TowedWheel: not initialised: {self._error}", Fmi2Status.error)
            return False
        try:
            self._driver.do_step(current_time, step_size, self.v, self.w, self.wdot)
        except Exception as exc:  # noqa: BLE001
            self.log(f"TowedWheel: doStep(t = {current_time}, h = {step_size}) rejected: "
                     f"{exc}", Fmi2Status.discard)
            return False
        self._publish()
        return True

    # -- FMU state: the registered variables and the whole solver state ----------------
    # (a JSON-able dict, so pythonfmu's default JSON serialisation applies)
    def _get_fmu_state(self):
        return {"vars": self._values(),
                "driver": None if self._driver is None else self._driver.get_state(),
                "error": self._error, "t0": self._t0}

    def _set_fmu_state(self, state):
        try:
            for name, val in state["vars"].items():
                setattr(self, name, val)
            self._error = state["error"]
            self._t0 = state["t0"]
            if state["driver"] is None:
                self._driver = None
            else:
                if self._driver is None:
                    self._build()
                self._driver.set_state(state["driver"])
        except Exception as exc:  # noqa: BLE001
            self._error = f"{type(exc).__name__}: {exc}"
            self._driver = None
            self.log(f"TowedWheel: cannot restore state: {self._error}", Fmi2Status.error)
