"""Communication-point driver: a fixed-grid solver seen through doStep(t, h).

No physics here: this is the time management that the FMU slave (and any co-simulation
master written in Python) puts over a ``towedwheel.nonlinear`` solver.

Design (why the result does not depend on the communication step h):

- The solver keeps its own grid t_k = t0 + k dt (integer step counter) whatever the
  communication steps are.  ``do_step(t, h, inputs)`` takes every grid step that *starts*
  before t + h, with the inputs given for [t, t + h) held constant; the last of them may
  end after t + h.  The state therefore runs ahead of the communication time by less
  than one grid step; an input change takes effect at the next grid point (at most dt
  late), which is the effect of holding inputs constant over a step.
- Outputs at t + h are interpolated between the two grid points around it: cubic
  Hermite for psi (with psidot) and psidot (with psiddot), linear for the others and for
  the accumulated energies.
- With constant inputs the grid trajectory is bitwise that of the solver run on its own,
  for every h (1e-5 s to 1 s and beyond: for h < dt most calls only interpolate).
- ``psi_rel`` (last driver output) is the caster angle relative to the direction of the
  hitch velocity held over the step just taken, wrap(psi - atan2(w, v)) in (-pi, pi];
  at standstill (v = w = 0) the last defined direction is kept (the ground X axis before
  any motion).  It is computed at the communication point from the interpolated psi.
- ``differentiate_velocity`` (for masters that send no acceleration): the accelerations
  given to do_step are ignored and replaced by the difference quotient of the velocities
  of consecutive do_steps, (V_k - V_{k-1}) / (t_k - t_{k-1}) (0 at the first step); it
  lags the true acceleration by about one communication step.
- ``get_state``/``set_state`` cover the solver state, the communication time, the two
  bracketing snapshots, that direction and the differentiation's last sample, so a
  roll-back repeats the run bitwise.

Implementation: for the ``fast`` scheme the whole doStep runs in the compiled core
(``tw_driver_do_step`` in ``fmu_src/native/twcore.c``, the same code as the native FMU's
doStep), whose state array holds the communication time and the snapshots.  For the
``reference`` scheme (the oracle) the loop below steps the Python solver, with the same
C snapshot and interpolation functions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .nonlinear.model import OUTPUT_NAMES, friction_exceeded, friction_note
from .nonlinear.options import check_inputs
from ._native import layout as _L
from .errors import ParameterError, SolverFailure

from .nonlinear.base import NonlinearSolver

__all__ = ["CoSimDriver", "NativeDriver", "PythonDriver", "energy_residual_of", "ENERGY_NAMES", "PROFILE_NAMES", "PROFILE_XI", "ALL_NAMES",
           "hermite_outputs", "native_zoh_run"]

ENERGY_NAMES = ("W_tow", "W_visc", "W_slip", "W_edge", "W_string", "E")
# the deformation profile q(x) at x = xi a, xi = -1, -0.8, ..., 1 (R to L)
PROFILE_XI = np.linspace(-1.0, 1.0, 11)
PROFILE_NAMES = tuple(f"q_p{i:02d}" for i in range(PROFILE_XI.size))
ALL_NAMES = OUTPUT_NAMES + ENERGY_NAMES + PROFILE_NAMES + ("psi_rel",)
_IPSIREL = len(ALL_NAMES) - 1
_IFY = OUTPUT_NAMES.index("F_y")


def energy_residual_of(W: Any, E0: float) -> Any:
    """|E - E0 - (W_tow - W_visc - W_slip - W_edge - W_string)| / (W_visc + W_slip), 0
    while nothing is dissipated, of W = (W_tow, W_visc, W_slip, W_edge, W_string, E) in
    the order of ENERGY_NAMES: the FMUs' output energy_residual (twcore.c
    tw_driver_energy_residual, the same operations in the same order, so the same bits),
    of scalars or of arrays (a run's columns)."""
    W_tow, W_visc, W_slip, W_edge, W_string, E = W
    err = np.abs((E - E0) - (W_tow - W_visc - W_slip - W_edge - W_string))
    D = W_visc + W_slip
    return np.where(D > 0.0, err / np.where(D > 0.0, D, 1.0), 0.0)


def wrap_pi(x: float) -> float:
    """x wrapped to (-pi, pi] (as twcore.c wrap_pi: IEEE remainder, bitwise equal)."""
    r = math.remainder(x, 2.0 * math.pi)
    return r + 2.0 * math.pi if r <= -math.pi else r


def hitch_direction(v: float, w: float, prev: float, v_hold: float | None = None) -> float:
    """Direction of the hitch velocity (v, w) in the ground frame; prev at standstill.

    ``v_hold`` (m/s): the speed below which the hitch counts as standing (prev kept);
    default the core's TW_V_HOLD = 1 cm/s, as both FMUs (twcore.c ``hitch_dir``), so that
    a decaying sway after a stop does not flip psi_rel (docs/vehicle_cosim.md); 0: only
    exact standstill.  The speed is the core's (tw_speed), as the FMUs'."""
    b = _binding()
    if v_hold is None:
        v_hold = b.lib.tw_v_hold()
    if v_hold > 0.0:
        return math.atan2(w, v) if b.lib.tw_speed(v, w) >= v_hold else prev
    return math.atan2(w, v) if (v != 0.0 or w != 0.0) else prev


def _binding():
    from ._native import binding
    return binding


def _snapshot(solver, buf: np.ndarray | None = None) -> np.ndarray:
    """[t, outputs..., energies..., profile...] of the solver's current grid point."""
    if buf is None:
        buf = np.empty(1 + len(ALL_NAMES))
    _binding().snapshot(buf, solver.t, solver.out, solver.acc, solver.y[2:], solver.mesh.x)
    return buf


def hermite_outputs(s0: np.ndarray, s1: np.ndarray, t: float) -> np.ndarray:
    """Outputs and energies at t between snapshots s0 (t0) and s1 (t1), t0 <= t <= t1:
    cubic Hermite for psi (with psidot) and psidot (with psiddot), linear otherwise."""
    y = np.empty(s0.size - 1)
    _binding().hermite(y, np.ascontiguousarray(s0, dtype=float),
                       np.ascontiguousarray(s1, dtype=float), float(t))
    return y


class CoSimDriver:
    """doStep semantics over a fixed-grid solver (see the module docstring).

    The base of the two back-ends, as the solver's schemes are classes on one base:
    ``CoSimDriver(solver, ...)`` makes a ``NativeDriver`` for a solver on the compiled
    core (the ``fast`` scheme: the whole doStep in ``tw_driver_do_step``) and a
    ``PythonDriver`` for the Python-stepped ``reference`` scheme.  The base owns the
    public interface (``do_step``, the outputs, the state); each back-end implements
    ``_do_step`` and keeps the communication time, the hitch direction, the monitor's
    flag and the differentiation's sample where its stepping code needs them.

    Failures (docs/architecture.md): ``do_step`` raises ParameterError for a rejected
    input or call, and for a step not taken because it would run away (the state before
    the call is kept: fmi2Discard); SolverFailure if the solver had failed before.
    """

    names = ALL_NAMES
    _index = {n: i for i, n in enumerate(ALL_NAMES)}

    def __new__(cls: Any, solver: NonlinearSolver | None = None, *args: Any,
                **kwargs: Any) -> CoSimDriver:
        # (solver None: copy and pickle make the instance of its own class, a back-end)
        if cls is CoSimDriver:
            cls = NativeDriver if getattr(solver, "core", None) is not None else PythonDriver
        return super().__new__(cls)

    def __init__(self, solver: NonlinearSolver, t0: float | None = None,
                 differentiate_velocity: bool = False) -> None:
        self.solver = solver
        self.differentiate_velocity = bool(differentiate_velocity)
        self._start(float(solver.t if t0 is None else t0))

    # -- what each back-end implements ---------------------------------------------------
    def _start(self, t_comm: float) -> None:
        raise NotImplementedError

    def _do_step(self, t: float, h: float, v: float, w: float, wdot: float,
                 vdot: float) -> str | None:
        raise NotImplementedError

    s_prev: np.ndarray      # the snapshots of the two grid points around t_comm
    s_curr: np.ndarray
    y: np.ndarray           # the outputs at t_comm (ALL_NAMES)
    t_comm: float           # the communication time (s)
    hitch_dir: float        # the direction psi_rel refers to (rad, ground frame)
    warned: bool            # the accuracy monitor has warned (once per run; in the state)
    diff_state: list[float]  # differentiation: [mode (TW_ST_DIFF), v, w, t, ax, ay]

    # -- the public interface --------------------------------------------------------------
    def value(self, name: str) -> float:
        return float(self.y[self._index[name]])

    def do_step(self, t: float, h: float, v: float, w: float = 0.0, wdot: float = 0.0,
                vdot: float = 0.0) -> str | None:
        """Advance the communication time from t to t + h with inputs held constant:
        the hitch velocity (v, w) and acceleration (vdot, wdot), ground frame.

        Returns None, or the accuracy monitor's warning (once per run: the energy
        residual exceeded ``energy_tolerance`` of the dissipated energy; the step is
        done).  Raises ParameterError for bad inputs, a step that does not start at the
        current communication time, or a step that ran away (non-finite, or an energy
        error above all the energy in play): nothing is changed then, the state before
        the call is kept.  Raises SolverFailure if the solver had failed before.
        """
        try:
            args = (float(t), float(h), float(v), float(w), float(wdot), float(vdot))
        except (TypeError, ValueError):
            check_inputs(v, w, wdot, vdot)     # names the input that is not a number
            raise ParameterError(f"doStep time t = {t!r} and step h = {h!r} must be "
                                 f"numbers") from None
        return self._do_step(*args)

    @property
    def energy_residual(self) -> float:
        """The energy balance's closure error at the communication time relative to the
        dissipated energy (the FMUs' output energy_residual; 0 while nothing is
        dissipated), from the interpolated energies (twcore.c tw_driver_energy_residual)."""
        i = self._index
        W = [float(self.y[i[n]]) for n in ENERGY_NAMES]     # W_tow .. W_string, E
        return float(energy_residual_of(W, self.solver.E0))

    def get_state(self) -> dict[str, Any]:
        return {"solver": self.solver.get_state(), "t_comm": self.t_comm,
                "s_prev": [float(x) for x in self.s_prev],
                "s_curr": [float(x) for x in self.s_curr],
                "y": [float(x) for x in self.y], "hitch_dir": self.hitch_dir,
                "diff": list(self.diff_state), "warned": self.warned}

    def set_state(self, st: dict[str, Any]) -> None:
        """Restore a state from ``get_state`` (bitwise); written in place."""
        if len(st.get("diff", ())) != 6 or "hitch_dir" not in st:
            raise ParameterError("driver state has no 'hitch_dir' and 6 'diff' values: it was "
                                 "saved before issue 13's planar hitch; save it again")
        for key, arr in (("s_prev", self.s_prev), ("s_curr", self.s_curr), ("y", self.y)):
            if len(st[key]) != arr.size:
                raise ParameterError(f"driver state '{key}' has {len(st[key])} values; "
                                     f"this driver has {arr.size}")
        self.solver.set_state(st["solver"])
        self.t_comm = float(st["t_comm"])
        self.s_prev[:] = st["s_prev"]
        self.s_curr[:] = st["s_curr"]
        self.y[:] = st["y"]
        self.hitch_dir = float(st["hitch_dir"])
        self.warned = bool(st.get("warned", False))
        self.diff_state = [float(x) for x in st["diff"]]


class _CoreSlot:
    """A driver attribute stored in the compiled core's state array (twcore.h TW_ST_*)."""

    def __init__(self, index: str, kind: type = float) -> None:
        self.index, self.kind = index, kind

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return self.kind(obj.solver.core.st[getattr(_binding(), self.index)])

    def __set__(self, obj, val) -> None:
        obj.solver.core.st[getattr(_binding(), self.index)] = float(val)


_DIFF_SLOTS = ("ST_DIFF", "ST_VPX", "ST_VPY", "ST_TPREV", "ST_AEX", "ST_AEY")


class NativeDriver(CoSimDriver):
    """The compiled driver (``tw_driver_do_step``, the native FMU's doStep): its state
    lives in the core's state array, so the solver's state carries it."""

    t_comm = _CoreSlot("ST_TCOMM")
    hitch_dir = _CoreSlot("ST_HDIR")
    warned = _CoreSlot("ST_WARNED", bool)

    @property
    def core(self) -> Any:
        """The solver's compiled core (``binding.Core``): the fast scheme's."""
        return getattr(self.solver, "core")

    def _start(self, t_comm: float) -> None:
        core = self.core
        core.driver_reset(t_comm)
        core.driver_differentiate(self.differentiate_velocity)
        self.s_prev, self.s_curr, self.y = core.s_prev, core.s_curr, core.yout

    @property
    def diff_state(self) -> list[float]:
        st, B = self.core.st, _binding()
        return [float(st[getattr(B, k)]) for k in _DIFF_SLOTS]

    @diff_state.setter
    def diff_state(self, vals: list[float]) -> None:
        st, B = self.core.st, _binding()
        for k, x in zip(_DIFF_SLOTS, vals):
            st[getattr(B, k)] = float(x)

    def _do_step(self, t, h, v, w, wdot, vdot) -> str | None:
        B, core = _binding(), self.core
        rc = core.driver_do_step(t, h, v, w, wdot, vdot)
        if rc == B.OK:
            return None
        msg = core.message()
        if rc == B.WARNING:
            return msg
        if rc == B.DISCARD:
            raise ParameterError(msg)
        raise SolverFailure(f"solver failed: {msg}")


class PythonDriver(CoSimDriver):
    """The same loop as ``tw_driver_do_step`` over a Python-stepped solver (the
    reference scheme, the oracle), with the C snapshot and interpolation functions."""

    def _start(self, t_comm: float) -> None:
        s = self.solver
        self.t_comm = t_comm
        self.diff_state = [1.0 if self.differentiate_velocity else 0.0, 0.0, 0.0, 0.0,
                           0.0, 0.0]
        self.hitch_dir = hitch_direction(s.v_fun(t_comm), s.w_fun(t_comm), 0.0)
        self.s_prev = _snapshot(s)
        self.s_curr = self.s_prev.copy()
        self.y = self.s_curr[1:].copy()
        self.y[_IPSIREL] = wrap_pi(self.y[0] - self.hitch_dir)
        self.warned = False
        self.cap_warned = False
        # the largest |F_y| so far (as the core's statistics, from the initial state) and
        # the friction limit's warning (once per instance, as cap_warned)
        self.f_max = abs(float(s.out[_IFY]))
        self.fz_warned = False

    def _do_step(self, t, h, v, w, wdot, vdot) -> str | None:
        check_inputs(v, w, wdot, vdot)
        if not (math.isfinite(h) and h >= 0.0):
            raise ParameterError(f"communication step size h = {h} must be finite and >= 0")
        tol = 1e-9 * max(1.0, abs(self.t_comm))
        if not (math.isfinite(t) and abs(t - self.t_comm) <= max(tol, 1e-9 * h)):
            raise ParameterError(
                f"doStep current time t = {t!r} does not match the FMU's time "
                f"{self.t_comm!r} (set a saved state to go back in time)")
        s = self.solver
        if s.status != "running":
            raise SolverFailure(f"solver failed: the solver failed before (status "
                                f"{s.status}): set a saved state")
        if not h / s.dt <= _L.MAX_STEPS_PER_DOSTEP:      # as tw_driver_do_step
            raise ParameterError(
                f"communication step h = {h:g} s needs {h / s.dt:.3g} internal steps of "
                f"dt = {s.dt:g} s: at most {_L.MAX_STEPS_PER_DOSTEP:.0e} in one doStep, h in "
                f"[0, {_L.MAX_STEPS_PER_DOSTEP * s.dt:g}] s; take shorter communication steps")
        d = self.diff_state
        if d[0] != 0.0:      # as tw_driver_do_step
            dtc, ax, ay = t - d[3], d[4], d[5]
            take = d[0] == 1.0 or dtc > 0.0
            if d[0] == 2.0 and dtc > 0.0:
                ax, ay = (v - d[1]) / dtc, (w - d[2]) / dtc
            check_inputs(v, w, ay, ax)
            vdot, wdot = ax, ay
            if take:
                self.diff_state = [2.0, v, w, float(t), ax, ay]
        backup = self.get_state()        # kept if the step runs away (as the C driver)
        ncap = s.ncap                    # a doStep not taken takes its caps' count back
        self.hitch_dir = hitch_direction(v, w, self.hitch_dir)
        t_end = float(t) + h   # the master's clock: no drift from summing h
        eps = 1e-12 * max(1.0, abs(t_end))
        while s.t < t_end - eps:
            try:
                s.step(v, w, wdot, vdot)
            except SolverFailure:
                tf = s.t
                self.set_state(backup)
                s.ncap = ncap
                raise ParameterError(f"non-finite state in the nonlinear solver at t = "
                                     f"{tf:g} s (doStep from t = {t!r}, h = {h!r} not "
                                     f"taken; the state before it is kept)") from None
            # reuse the two snapshot buffers (no allocation per step)
            self.s_prev, self.s_curr = self.s_curr, self.s_prev
            _snapshot(s, self.s_curr)
            self.f_max = max(self.f_max, abs(float(s.out[_IFY])))
        self.t_comm = t_end
        _binding().hermite(self.y, self.s_prev, self.s_curr, t_end)
        self.y[_IPSIREL] = wrap_pi(self.y[0] - self.hitch_dir)
        return self._monitor(t, h, backup, ncap)

    def _monitor(self, t, h, backup, ncap) -> str | None:
        """The C driver's accuracy monitor (twcore.c ``monitor``) for a Python-stepped
        solver: a runaway step is undone (ParameterError; ``ncap``, the count of capped
        relaxations before it, restored), a relaxation cut at its cap warns once, an energy
        residual above the tolerance warns once."""
        s = self.solver
        e = s.energy()
        err, D = abs(e["residual"]), e["W_visc"] + e["W_slip"]
        scale = sum(abs(e[k]) for k in ("E", "E0", "W_tow", "W_visc", "W_slip", "W_edge",
                                        "W_string"))
        inp = abs(e["E0"]) + abs(e["W_tow"])
        floor = 1e-9 * scale
        if err > floor and err > D and err > inp:
            self.set_state(backup)
            s.ncap = ncap
            raise ParameterError(
                f"runaway state at t = {s.t:g} s: the energy balance is off by {err:.3g} J, "
                f"more than the energy dissipated ({D:.3g} J) and put in ({inp:.3g} J); "
                f"doStep from t = {t!r}, h = {h!r} not taken, the state before it is kept")
        if s.ncap > 0 and not self.cap_warned:
            # as the C driver: once per instance (work, not state)
            self.cap_warned = True
            return (f"the sliding relaxation stopped at its cap of {s.relaxation_cap} "
                    f"before the friction equilibrium in {s.ncap} step(s) by t = "
                    f"{s.t:g} s: nodes are left beyond their friction limits there; the "
                    f"results near those steps are not the model's (warned once)")
        if s.options.sliding and not self.fz_warned and friction_exceeded(self.f_max,
                                                                           s.params):
            self.fz_warned = True
            return friction_note(self.f_max, s.t, s.params) + " (warned once)"
        tol = s.options.energy_tolerance
        # not against less than TW_MONITOR_FLOOR of the tyre's energy at its friction
        # limit, (mu_s F_z)^2 / (2 c_y), c_y = 2 k (a + sigma) (twcore.h)
        p = s.params
        ref = (_binding().lib.tw_monitor_floor() * (p.mu_s * p.F_z) ** 2
               / (4.0 * p.k * (p.a + p.sigma)))
        if tol > 0.0 and not self.warned and err > tol * max(D, ref) + floor:
            self.warned = True
            return (f"energy residual {err:.3g} J at t = {s.t:g} s is "
                    f"{err / D if D > 0 else math.inf:.3g} of the dissipated energy "
                    f"{D:.3g} J, above energy_tolerance = {tol:g}: the results are less "
                    f"accurate than asked for; lower dt or cfl, or raise n (warned once)")
        return None


def native_zoh_run(solver: NonlinearSolver, t_comm: np.ndarray,
                   inputs: np.ndarray) -> np.ndarray:
    """Reference for FMU validation: the solver on its own grid with zero-order-hold inputs.

    ``inputs[j] = (v, w, wdot)`` or ``(v, w, wdot, vdot)`` holds on [t_comm[j],
    t_comm[j+1]); each grid step takes the input held at its start time.  Returns the
    outputs at every t_comm (rows), by the same interpolation (and psi_rel) as
    ``CoSimDriver``.
    """
    t_comm = np.asarray(t_comm, dtype=float)
    inputs = np.asarray(inputs, dtype=float)
    if inputs.shape[1] == 3:
        inputs = np.column_stack([inputs, np.zeros(inputs.shape[0])])
    out = np.zeros((t_comm.size, len(ALL_NAMES)))
    s_prev = s_curr = _snapshot(solver)
    hdir = hitch_direction(inputs[0, 0], inputs[0, 1], 0.0)
    out[0] = s_curr[1:]
    out[0, _IPSIREL] = wrap_pi(out[0, 0] - hdir)
    j = 0
    for k in range(1, t_comm.size):
        t_end = t_comm[k]
        eps = 1e-12 * max(1.0, abs(t_end))
        while solver.t < t_end - eps:
            # the input held at the step's start time
            while j + 1 < t_comm.size and t_comm[j + 1] <= solver.t + 1e-12 * max(1.0, solver.t):
                j += 1
            v, w, wdot, vdot = inputs[j]
            solver.step(float(v), float(w), float(wdot), float(vdot))
            s_prev, s_curr = s_curr, _snapshot(solver)
        out[k] = s_curr[1:] if abs(s_curr[0] - t_end) <= eps else hermite_outputs(
            s_prev, s_curr, t_end)
        hdir = hitch_direction(inputs[k - 1, 0], inputs[k - 1, 1], hdir)
        out[k, _IPSIREL] = wrap_pi(out[k, 0] - hdir)
    return out
