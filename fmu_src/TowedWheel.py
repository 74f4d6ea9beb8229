"""FMI 2.0 co-simulation slave ``TowedWheel``: a thin adapter over towedwheel's solver.

Like Chrono's tyre FMU over its ChTire: register the variables (from
``towedwheel.fmu_interface``), build the native model when initialisation ends, sub-step
it in ``do_step`` (``towedwheel.cosim.CoSimDriver``).  No physics in this file.

Life cycle and statuses: ``towedwheel.fmu_common.StatusSlave`` (a bad parameter makes
fmi2ExitInitializationMode answer fmi2Error with the message; a bad input makes that
doStep answer fmi2Discard and leaves the state untouched, so the importer can restore a
saved state and go on; nothing raises into FMI, which pythonfmu would turn into fmi2Fatal).

``build_fmu.py`` replaces the package name below by a name unique to this build so that
several FMUs built with pythonfmu can live in one process.
"""

import importlib

from pythonfmu.default_experiment import DefaultExperiment

_PKG = "towedwheel"

_common = importlib.import_module(_PKG + ".fmu_common")
_iface, _cosim, _nl = _common.modules(_PKG, "fmu_interface", "cosim", "nonlinear.solver")


# the error-estimate outputs and their keys in the solver's error_estimate()
_ERRORS = {"error_max": "max", "error_psi": "psi", "error_F_y": "F_y",
           "error_P_slip": "P_slip"}


class TowedWheel(_common.StatusSlave):
    description = ("Towed caster wheel with the exact stretched-string (delayed) tyre "
                   "model and partial sliding in the contact patch")
    # with the default start values: the paper's Fig. 5 case (Table 1, point M, sliding,
    # psidot(0) = -2 rad/s); 20 s is the transient of Fig. 5 (a)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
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
        self._ivisc = index["W_visc"]
        self._islip = index["W_slip"]
        self._driver = None

    def _initialise(self):
        self._driver = None
        vals = self._values()
        params = _iface.build_params(vals)
        options = _iface.build_options(vals)
        solver = _nl.make_solver(params, options, t0=self._t0, psi0=vals["psi0"],
                                 psidot0=vals["psidot0"], **_iface.solver_inputs(vals))
        self._driver = _cosim.CoSimDriver(
            solver, self._t0, differentiate_velocity=bool(vals["differentiate_velocity"]))

    def _output(self, name, i):
        d = self._driver
        if d is None:
            return 0.0
        if name == "energy_residual":
            return float(d.energy_residual)
        if name in _ERRORS:
            e = d.solver.error_estimate()
            v = e[_ERRORS[name]]
            return -1.0 if v is None else float(v)
        if name == "n_mesh":
            return float(d.solver.n)
        if name == "dt_step":
            return float(d.solver.dt)
        if i is None:  # E_dissipated
            return float(d.y[self._ivisc] + d.y[self._islip])
        return float(d.y[i])

    def _step(self, t, h):
        warning = self._driver.do_step(t, h, v=self.v_hitch_x, w=self.v_hitch_y,
                                       wdot=self.a_hitch_y, vdot=self.a_hitch_x)
        if warning:
            self.refuse(f"doStep(t = {t!r}, h = {h!r}): {warning}", _common.WARNING)

    # FMU state: the whole solver state (JSON-able, pythonfmu's default serialisation),
    # by StatusSlave's defaults on the driver
    _model_attr = "_driver"
