"""The fast scheme in the compiled core (``fmu_src/native``, the native FMU's code):
semi-Lagrangian transport, the sliding relaxation solved directly, the error
estimator's companion; see ``towedwheel.nonlinear.solver`` for the interface."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .._native import layout as _L
from ..params import ParameterError, TowedWheelParams
from .base import Arr, NonlinearSolver, no_estimate
from .options import SolverOptions, check_solver_params

__all__ = ["FastScheme"]


def _state_field(idx: int, kind: Callable[[float], Any] = float, doc: str = "") -> Any:
    """A solver attribute stored in the C core's state array (see twcore.h)."""
    def get(self: FastScheme) -> Any:
        return kind(self.core.st[idx])

    def set(self: FastScheme, val: float) -> None:
        self.core.st[idx] = float(val)
    return property(get, set, doc=doc)


def _get_status(self: FastScheme) -> str:
    return "running" if self.core.st[_L.ST_STATUS] == 0.0 else "failed"


def _set_status(self: FastScheme, val: str) -> None:
    if val not in ("running", "failed"):
        raise ParameterError(f"solver status {val!r} is not valid: 'running' or 'failed'")
    self.core.st[_L.ST_STATUS] = 0.0 if val == "running" else 1.0


class FastScheme(NonlinearSolver):
    """Semi-Lagrangian transport + direct sliding relaxation; see the module docstring.

    The steps run in the compiled core (``fmu_src/native/twcore.c`` through
    ``towedwheel._native``), the same code as the native FMU: ``y``, ``out``, ``acc`` are
    views of the core's state array, and the counters live there too."""

    name = "fast"

    def __init__(self, params: TowedWheelParams, options: SolverOptions | None = None,
                 **kwargs: Any) -> None:
        if options is None:
            options = SolverOptions(scheme=self.name)
        check_solver_params(params)
        super().__init__(params, options, **kwargs)

    def _setup(self, n: int) -> None:
        from .._native import binding  # the compiled core: ImportError if not built
        o = self.options
        self.core = binding.Core(self.params, n, o.sliding_mode)
        self.core.set_accuracy(o.accuracy, o.error_estimate, self.auto_mesh, self.v_mesh)

    def error_estimate(self) -> dict[str, Any]:
        if not self.options.error_estimate:
            return no_estimate("error_estimate = false: no estimate")
        if self.n < _L.COMP_MIN_N:
            return no_estimate(f"n = {self.n} < {_L.COMP_MIN_N}: no companion, no estimate")
        worst, (ep, eF, eS) = self.core.error_estimate()
        return {"max": worst, "psi": ep, "F_y": eF, "P_slip": eS}

    def slip_unresolved(self) -> float | None:
        return self.core.slip_unresolved() if self.options.sliding else None

    def relaxation_capped(self) -> tuple[int | None, str | None]:
        return self.core.relax_capped(), None

    @property
    def relaxation_cap(self) -> str:
        return "n + 1 sweeps"

    i = _state_field(_L.ST_I, int, "step counter since t_base")
    t_base = _state_field(_L.ST_TBASE, float, "start of the time grid, s")
    dt = _state_field(_L.ST_DT, float, "grid step, s")
    nsteps = _state_field(_L.ST_NSTEPS, int, "steps taken")
    E0 = _state_field(_L.ST_E0, float, "stored energy at the start, J")
    v_dt = _state_field(_L.ST_VDT, float, "the speed |V| the current dt was chosen for, m/s")
    status = property(_get_status, _set_status)

    def _default_dt(self, v: float) -> float:
        return self.core.default_dt(v, self.options.cfl, self.options.dt_max)

    def _check_step(self, v: float) -> None:
        o = self.options
        self.core.check_step(v, o.dt, o.cfl, o.dt_max)

    def _init_state(self, t0: float, psi0: float, psidot0: float, q0: Arr | None, v: float,
                    w: float, wdot: float, vdot: float, dt: float) -> None:
        c = self.core
        c.set_energy_tolerance(self.options.energy_tolerance)
        c.start(t0, psi0, psidot0, q0, v, w, wdot, vdot, dt)
        if self.options.dt == 0.0:    # the default step follows the speed (in the core)
            c.set_step_rule(self.options.cfl, self.options.dt_max)
        self.y, self.acc, self.out, self.w_S, self.w_cache = c.y, c.acc, c.out, c.S, c.cache

    def _stored_energy(self) -> float:
        return float(self.core.stored_energy())

    def _step_impl(self, v: float, w: float, wdot: float, vdot: float, dt: float) -> None:
        self.nrelax += self.core.step_impl(v, w, wdot, vdot, dt)
        self.nfev += 3

    def _speed(self, v: float, w: float) -> float:
        # the core's hypot: the FMUs choose their step from it (math.hypot may differ by
        # an ulp, and so would the grid)
        return self.core.speed(v, w)

    def _refuse_costly_speed(self, v: float) -> None:
        """A new speed whose rule step needs too much work is refused."""
        if self.options.dt == 0.0 and v != self.v_dt:
            self._check_step(v)

    def _follow_speed(self, v: float) -> bool:
        self._refuse_costly_speed(v)
        return self.core.follow_speed(v)

    def _grid_step(self, v: float, w: float, wdot: float, vdot: float) -> bool:
        """One grid step in the core (``tw_grid_step``: as the base class's, and the
        run's statistics and the error estimator's companion advance with it)."""
        self._refuse_costly_speed(self._speed(v, w))
        return self.core.grid_step(v, w, wdot, vdot) == _L.OK

    def _run_batch(self, nsteps: int, every: int, rec: Arr, v: float, w: float, wdot: float,
                   vdot: float) -> int:
        # the core advances the step counters of the steps it took (tw_run)
        done, nrel = self.core.run(nsteps, every, rec, v, w, wdot, vdot)
        self.nrelax += nrel
        if done < 0:          # the failed step counts as taken
            self.i += 1
            self.nsteps += 1
        return done

    def get_state(self) -> dict[str, Any]:
        st = super().get_state()
        # the run's statistics, the estimator's control block and its companion's state
        st["estimator"] = [float(v) for v in self.core.tail]
        return st

    def set_state(self, st: dict[str, Any]) -> None:
        tail = st.get("estimator")
        if tail is None or len(tail) != len(self.core.tail):
            raise ParameterError(f"state has no estimator part of {len(self.core.tail)} "
                                 f"values (statistics, companion): saved by another version "
                                 f"or for another n; save it again with this version")
        super().set_state(st)
        self.core.tail[:] = np.asarray(tail, dtype=float)
        self.core.state_changed()


