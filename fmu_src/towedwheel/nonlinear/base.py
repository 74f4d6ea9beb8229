"""The solvers' base: state, inputs, status, counters, ``advance`` and the state's
roll-back (the template of ``scipy.integrate.OdeSolver``; the schemes: ``fast``,
``reference``; the interface and its conventions: ``towedwheel.nonlinear.solver``)."""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

from .._native import layout as _L
from ..errors import SolverFailure
from ..params import ParameterError, TowedWheelParams
from .model import OUTPUT_NAMES, Mesh
from .options import SolverOptions, check_initial, check_inputs

__all__ = ["NonlinearSolver", "Input", "STAB_SAFETY", "MAX_STEPS_PER_S", "no_estimate"]

Input = float | Callable[[float], float]
Arr = npt.NDArray[np.float64]

# the step rule's bounds (twcore.h): work per simulated second, safety on stability
STAB_SAFETY, MAX_STEPS_PER_S = _L.STAB_SAFETY, _L.MAX_STEPS_PER_S


def no_estimate(note: str) -> dict[str, Any]:
    """An error estimate that is not there, and why (``NonlinearSolver.error_estimate``)."""
    return {"max": None, "psi": None, "F_y": None, "P_slip": None, "note": note}


def _as_callable(u: Input, name: str = "input") -> Callable[[float], float]:
    if callable(u):
        return u
    try:
        val = float(u)
    except (TypeError, ValueError):
        # a constant input that is not a number (check_inputs names the range later,
        # for a number outside it)
        raise ParameterError(f"input '{name}' = {u!r} is not a number: {name} must be a "
                             f"real number or a function of t") from None
    return lambda t: val


class NonlinearSolver:
    """Base class: state, inputs, status, counters, ``advance`` and state roll-back."""

    name = "base"
    # the state and the counters, set by each scheme's _init_state (the fast scheme keeps
    # them in the C core's state array)
    y: Arr           # psi, psidot, q (n)
    out: Arr         # the outputs of the last step, OUTPUT_NAMES
    acc: Arr         # accumulated works W_tow, W_visc, W_slip, W_edge, W_string (J)
    w_S: Arr         # 0 sticking, 1 sliding (kinetic rule: direction +-1)
    i: int           # step counter since t_base
    t_base: float    # s
    dt: float        # s
    v_dt: float      # the speed the step was chosen for (m/s)
    E0: float        # stored energy at the start (J)
    nsteps: int
    status: str      # 'running' or 'failed'

    def __init__(self, params: TowedWheelParams, options: SolverOptions | None = None, *,
                 t0: float = 0.0, psi0: float = 0.0, psidot0: float = 0.0,
                 q0: Arr | None = None, v: Input | None = None, w: Input = 0.0,
                 wdot: Input = 0.0, vdot: Input = 0.0) -> None:
        if options is None:
            options = SolverOptions(scheme=self.name)
        self.params = params
        self.options = options
        self.v_fun = _as_callable(params.v if v is None else v, "v")
        self.w_fun = _as_callable(w, "w")
        self.wdot_fun = _as_callable(wdot, "wdot")
        self.vdot_fun = _as_callable(vdot, "vdot")
        check_initial(psi0, psidot0)
        v_init, w_init, wdot_init, vdot_init = self.inputs_at(t0)
        # the mesh: as given, or the rule's for the slowest speed it must serve (v_min,
        # else the start speed; twcore.h tw_rule_n)
        self.auto_mesh = options.n == 0
        self.v_mesh = options.v_min if options.v_min > 0 else math.hypot(v_init, w_init)
        if options.n:
            n = int(options.n)
        else:     # one rule for the library, the CLI and the FMUs: the C core's
            from .._native import binding
            n = binding.rule_n(params, self.v_mesh, options.accuracy)
        self.n = n
        self.mesh = Mesh(params, n)
        self._setup(n)
        self._check_step(self._speed(v_init, w_init))
        dt = self._default_dt(self._speed(v_init, w_init)) if options.dt == 0.0 else options.dt
        if q0 is not None:
            try:
                q0 = np.asarray(q0, dtype=float)
            except (TypeError, ValueError):
                # q0 = "x" was numpy's bare "could not convert string to float: 'x'"
                q0 = None
            if q0 is None or q0.shape != (n,) or not np.all(np.isfinite(q0)):
                raise ParameterError(f"initial value 'q0' must be {n} finite numbers "
                                     f"(m, the deformation at the {n} mesh nodes)")
        self.nrelax = 0      # relaxation solves (fast) or explicit sub-steps (reference)
        self.ncap = 0        # reference: steps whose relaxation was cut at its cap
        self.nfev = 0
        self._init_state(float(t0), float(psi0), float(psidot0), q0, v_init, w_init,
                         wdot_init, vdot_init, float(dt))
        self._range_setup()

    # -- the speed range the mesh was chosen for ------------------------------------
    def _range_setup(self) -> None:
        """The speed below which the rule would ask for more nodes than the chosen mesh
        has (the monitor's speed range, twcore.c ``monitor``: the FMUs warn once there).
        Watched only where the FMUs' monitor watches it: a mesh chosen by the rule with
        an error estimate beside the run.  ``twi_rule_n`` does not grow with the speed
        (its terms clamp(2/V, 1, 2) and min(1, V/4)/theta fall or stay as V grows), so
        the speeds that warn lie below a threshold, bisected once here: a step then costs
        one comparison, not a rule call (4.5 us, a quarter of a step at n = 97)."""
        #: (speed m/s, t s, the n the rule asks for there) at the first step below the
        #: range, else None (``speed_range_note``)
        self.speed_range: tuple[float, float, int] | None = None
        self._v_warn = 0.0
        if not (self.auto_mesh and self.error_estimate()["max"] is not None):
            return
        from .._native import binding

        def need(speed: float) -> int:
            return binding.rule_n(self.params, speed, self.options.accuracy)
        if need(0.0) <= self.n:
            return          # no speed asks for more nodes (97 at V <= 1 and acc 0.02)
        lo, hi = 0.0, max(self.v_mesh, 1e-300)      # need(lo) > n >= need(hi)
        if need(hi) > self.n:           # not the rule's mesh for v_mesh: watch every speed
            self._v_warn = math.inf
            return
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if need(mid) > self.n:
                lo = mid
            else:
                hi = mid
        self._v_warn = hi               # below it, each speed is confirmed by the rule

    def _watch_speed(self, speed: float) -> None:
        """Record the first step whose hitch speed is below the mesh's range."""
        if speed < self._v_warn and self.speed_range is None:
            from .._native import binding
            n = binding.rule_n(self.params, speed, self.options.accuracy)
            if n > self.n:
                self.speed_range = (speed, self.t, n)

    def speed_range_note(self) -> str | None:
        """The monitor's speed-range warning (the FMUs' text) where a step was below the
        speed range the mesh was chosen for, else None."""
        if self.speed_range is None:
            return None
        speed, t, need = self.speed_range
        return (f"the hitch speed {speed:g} m/s at t = {t:g} s is below the speed range the "
                f"mesh was chosen for (n = {self.n} from v_min = {self.v_mesh:g} m/s; the "
                f"rule asks for n = {need} here): the results may be less accurate than "
                f"asked for (accuracy = {self.options.accuracy:g}); declare the slowest "
                f"speed in v_min")

    # -- scheme hooks ----------------------------------------------------------------
    def _setup(self, n: int) -> None:
        """What the scheme builds once the mesh is known (before the first step check)."""

    def error_estimate(self) -> dict[str, Any]:
        """The run's error estimate (``max``, ``psi``, ``F_y``, ``P_slip``: relative), or
        ``None`` values with a note where the scheme or the options have none."""
        return no_estimate(f"the {self.name} scheme has no error estimator")

    def slip_unresolved(self) -> float | None:
        """The share of the run's mean slip power from steps in which only the patch's
        edge nodes slid (the sliding zones there narrower than a mesh cell), or None where
        the scheme does not keep it (docs/nonlinear_model.md, "Slip the mesh does not
        resolve")."""
        return None

    def slip_unresolved_note(self, est: dict[str, Any], accuracy: float) -> str | None:
        """Where the unresolved share is the slip power's estimate (``est``,
        error_estimate()'s) and above ``accuracy`` (the largest estimate or not): the note
        naming the remedy, the mesh first (a finer step lowers the edge nodes' jump loss,
        not the zones' slip); else None."""
        u = self.slip_unresolved()
        if u is None or est["P_slip"] is None or not (est["P_slip"] == u and u > accuracy):
            return None
        return (f"a share {u:.3g} of the mean slip power comes from steps in which only the "
                f"patch's edge nodes slid: the sliding zones at R and L are narrower than a "
                f"mesh cell (n = {self.n}) and the mesh does not resolve their slip; raise n "
                f"(the slip power converges with the mesh, not the step)")

    def relaxation_capped(self) -> tuple[int | None, str | None]:
        """(steps whose sliding relaxation stopped at its cap before the friction
        equilibrium, None), or (None, why the scheme does not count them)."""
        return None, f"the {self.name} scheme does not count its relaxation's caps"

    @property
    def relaxation_cap(self) -> str:
        """The sliding relaxation's cap, in words (the messages about a cut)."""
        return "its cap"

    def _init_state(self, t0: float, psi0: float, psidot0: float, q0: Arr | None, v: float,
                    w: float, wdot: float, vdot: float, dt: float) -> None:
        """State arrays y, acc, out, the counters, E0 and the initial outputs."""
        raise NotImplementedError

    def _run_batch(self, nsteps: int, every: int, rec: Arr, v: float, w: float, wdot: float,
                   vdot: float) -> int:
        """``nsteps`` steps in compiled code, every ``every``-th recorded in ``rec``; the
        steps done (negative: failed at that step)."""
        raise NotImplementedError

    def _stored_energy(self) -> float:
        raise NotImplementedError

    def _default_dt(self, v: float) -> float:
        raise NotImplementedError

    def _check_step(self, v: float) -> None:
        """ParameterError naming the setting if the step at speed v (the rule, or the
        fixed options.dt) is unstable or needs more than MAX_STEPS_PER_S steps per
        simulated second (module docstring)."""
        raise NotImplementedError

    def _step_impl(self, v: float, w: float, wdot: float, vdot: float, dt: float) -> None:
        raise NotImplementedError

    def _speed(self, v: float, w: float) -> float:
        """The hitch speed |V| that chooses the step."""
        return math.hypot(v, w)

    def _follow_speed(self, v: float) -> bool:
        """The step follows the speed v = |V| (module docstring); True if dt changed."""
        if self.options.dt != 0.0 or v == self.v_dt:
            return False
        self._check_step(v)
        dt = self._default_dt(v)
        self.v_dt = v
        if dt == self.dt:
            return False
        self.t_base = self.t
        self.i = 0
        self.dt = dt
        return True

    def _work(self) -> None:
        n = self.n

        def z() -> Arr:
            return np.zeros(n)
        self.w_qt, self.w_Dq, self.w_xd, self.w_d = z(), z(), z(), z()
        self.w_q0, self.w_dl, self.w_lo, self.w_di, self.w_up, self.w_rr = (
            z(), z(), z(), z(), z(), z())
        self.w_S = np.zeros(n)   # 0 sticking, 1 sliding (kinetic rule: direction +-1)
        self.w_sgn = z()
        # right-hand side at the current state (valid flag, inputs, values); derived
        # data, recomputed after set_state
        self.w_cache = np.zeros(11)
        self.w_bw = np.zeros(2 * n, dtype=np.bool_)    # relaxation flags (work)

    # -- public interface ---------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.t_base + self.i * self.dt

    def inputs_at(self, t: float) -> tuple[float, float, float, float]:
        """(v, w, wdot, vdot) of the input functions at t, validated."""
        v, w, wdot, vdot = self.v_fun(t), self.w_fun(t), self.wdot_fun(t), self.vdot_fun(t)
        check_inputs(v, w, wdot, vdot)
        return float(v), float(w), float(wdot), float(vdot)

    def set_inputs(self, v: Input | None = None, w: Input | None = None,
                   wdot: Input | None = None, vdot: Input | None = None) -> None:
        """Replace input functions (a number holds; a callable of t varies): those given,
        validated at the current time before any is changed."""
        new = {k: _as_callable(u) for k, u in (("v", v), ("w", w), ("wdot", wdot),
                                                ("vdot", vdot)) if u is not None}
        t = self.t
        vals = [new[k](t) if k in new else getattr(self, f"{k}_fun")(t)
                for k in ("v", "w", "wdot", "vdot")]
        check_inputs(*vals)
        for k, f in new.items():
            setattr(self, f"{k}_fun", f)

    def step(self, v: float | None = None, w: float = 0.0, wdot: float = 0.0,
             vdot: float = 0.0) -> None:
        """Advance by one step dt with the inputs given, or (v = None) the input functions
        at t.  Raises SolverFailure (the solver is then failed) if the state becomes
        non-finite."""
        self._check_running()
        if v is None:
            v, w, wdot, vdot = self.inputs_at(self.t)
        else:
            check_inputs(v, w, wdot, vdot)
        self._watch_speed(self._speed(float(v), float(w)))
        if not self._grid_step(float(v), float(w), float(wdot), float(vdot)):
            self.status = "failed"
            raise SolverFailure(self._failure_message())

    def _failure_message(self) -> str:
        """The one line of a SolverFailure: where, at which mesh and step, and what may
        help (measured: sets far outside realistic ones, e.g. b/k = 930 s at standstill
        with sliding, diverge at the rule's step and run at a fifth of it)."""
        return (f"non-finite state in the nonlinear solver at t = {self.t:g} s (n = "
                f"{self.n}, dt = {self.dt:.4g} s): the step does not resolve this parameter "
                f"set; a smaller fixed dt (the setting dt) may, else the set lies outside the "
                f"model's range")

    def _check_running(self) -> None:
        if self.status != "running":
            raise SolverFailure(f"attempt to step on a {self.status} solver: restore a "
                                f"saved state (set_state) first")

    def _grid_step(self, v: float, w: float, wdot: float, vdot: float) -> bool:
        """One step on the grid (the step following the speed) and its counters; False
        at a non-finite state."""
        self._follow_speed(self._speed(v, w))
        self._step_impl(v, w, wdot, vdot, self.dt)
        self.i += 1
        self.nsteps += 1
        return bool(np.all(np.isfinite(self.y)) and np.all(np.isfinite(self.out)))

    def advance(self, h: float, v: float, w: float = 0.0, wdot: float = 0.0,
                vdot: float = 0.0) -> None:
        """Advance by exactly h with inputs held constant (the FMU's doStep).

        Uses ceil(h/dt) equal sub-steps; the time grid restarts at the end of the
        interval (t_base += h) so that t stays t_base + i dt exactly.
        """
        check_inputs(v, w, wdot, vdot)
        if not (math.isfinite(h) and h >= 0.0):
            raise ParameterError(f"communication step h = {h} must be finite and >= 0")
        if h == 0.0:
            return
        self._follow_speed(self._speed(float(v), float(w)))
        m = max(1, int(math.ceil(h / self.dt - 1e-9)))
        dt = h / m
        t_end = self.t + h
        self._check_running()
        for _ in range(m):
            self._step_impl(float(v), float(w), float(wdot), float(vdot), dt)
            self.nsteps += 1
            if not (np.all(np.isfinite(self.y)) and np.all(np.isfinite(self.out))):
                self.status = "failed"
                raise SolverFailure(self._failure_message())
        self.t_base = t_end
        self.i = 0

    def run(self, nsteps: int, every: int = 1, rec: np.ndarray | None = None) -> np.ndarray:
        """``nsteps`` steps in compiled code with the inputs at the current time held
        constant (use ``step()`` for time-varying inputs); returns the recorded outputs
        (every ``every``-th step, one row per record, columns OUTPUT_NAMES)."""
        self._check_running()
        v, w, wdot, vdot = self.inputs_at(self.t)
        self._follow_speed(self._speed(v, w))
        self._watch_speed(self._speed(v, w))
        if rec is None:
            rec = np.zeros((nsteps // every, len(OUTPUT_NAMES)))
        # the scheme's batch advances the step counters (the failed step counted too)
        done = self._run_batch(int(nsteps), int(every), rec, v, w, wdot, vdot)
        if done < 0:
            self.status = "failed"
            raise SolverFailure(self._failure_message())
        return rec

    @property
    def psi(self) -> float:
        return float(self.y[0])

    @property
    def psidot(self) -> float:
        return float(self.y[1])

    @property
    def q(self) -> np.ndarray:
        return self.y[2:].copy()

    def outputs(self) -> dict[str, float]:
        """The latest outputs (those of the last step), by name."""
        return {name: float(self.out[j]) for j, name in enumerate(OUTPUT_NAMES)}

    def energy(self) -> dict[str, float]:
        """Stored energy now and at start, accumulated works (J), residual (J)."""
        E = self._stored_energy()
        Wt, Wv, Ws, We, Wst = (float(a) for a in self.acc)
        res = (E - self.E0) - (Wt - Wv - Ws - We - Wst)
        return dict(E=E, E0=self.E0, W_tow=Wt, W_visc=Wv, W_slip=Ws, W_edge=We,
                    W_string=Wst, residual=res)

    def get_state(self) -> dict[str, Any]:
        """The whole state as a plain JSON-able dict (exact float round-trip)."""
        return {
            "scheme": self.name, "n": self.n,
            "psi": float(self.y[0]), "psidot": float(self.y[1]),
            "q": [float(v) for v in self.y[2:]],
            # 0 sticking; 1 sliding (or its direction +-1 under the kinetic rule)
            "sliding": [float(s) for s in self.w_S],
            "step": int(self.i), "t_base": float(self.t_base), "dt": float(self.dt),
            "v_dt": float(self.v_dt),
            "acc": [float(a) for a in self.acc], "E0": float(self.E0),
            "out": [float(o) for o in self.out],
            "nsteps": int(self.nsteps), "status": self.status,
        }

    def set_state(self, st: dict[str, Any]) -> None:
        """Restore a state from ``get_state`` (bitwise)."""
        if "v_dt" not in st:
            raise ParameterError("state has no 'v_dt' (the speed its step was chosen for): "
                                 "it was saved before the step followed the speed; save "
                                 "it again with this version")
        if st.get("scheme") != self.name or int(st.get("n", -1)) != self.n:
            raise ParameterError(
                f"state is for scheme {st.get('scheme')!r} with n = {st.get('n')}; this "
                f"solver is {self.name!r} with n = {self.n}")
        self.y[0] = st["psi"]
        self.y[1] = st["psidot"]
        self.y[2:] = np.asarray(st["q"], dtype=float)
        self.w_S[:] = np.asarray(st["sliding"], dtype=float).astype(self.w_S.dtype)
        self.i = int(st["step"])
        self.t_base = float(st["t_base"])
        self.dt = float(st["dt"])
        self.v_dt = float(st["v_dt"])
        self.acc[:] = st["acc"]
        self.E0 = float(st["E0"])
        self.out[:] = st["out"]
        self.nsteps = int(st["nsteps"])
        self.status = st["status"]
        self.w_cache[:] = 0.0


