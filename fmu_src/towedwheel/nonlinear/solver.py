"""Time stepping of the nonlinear model: one interface, two schemes.

The interface follows the template of ``scipy.integrate.OdeSolver``: the public
``step()`` owns the status (``'running'``, ``'finished'``, ``'failed'``) and the
counters, and each scheme implements ``_step_impl``.  Time is always
``t = t_base + i * dt`` with an integer step counter ``i`` (no accumulated round-off).

Schemes (coefficients are class attributes):

``ReferenceScheme`` -- the paper's method (section 4): SSP-RK3 in time, method of lines
    with 2nd-order upwind differences in x (upwinding follows the sign of xdot, eq. (3)),
    dt = 2a/(20 v (n-1)), and after every step the explicit relaxation of eq. (20) with
    psi, psidot frozen and steps 1000 times smaller (capped by the explicit stability
    limit) until every point sticks again.
``FastScheme`` (default) -- semi-Lagrangian transport of the deformation along the exact
    characteristics of (2)-(3) (the memory is a delay: Courant number 1 w.r.t. v by
    default), cubic interpolation, tails (5) beyond the edges; a Hermite
    predictor-corrector for psi, psidot; and the sliding relaxation solved directly to
    its fast equilibrium (one tridiagonal solve per growth of the sliding set).

Inputs (v, w, wdot, vdot) are the hitch (king pin) velocity along the ground X and Y
axes and its acceleration along Y and X (the FMU's v_hitch_x, v_hitch_y, a_hitch_y,
a_hitch_x; any heading, any sign; vdot = 0 by default).  They are validated by
``params.check_inputs`` at every step and held constant over the step.

The mesh (``options.n = 0``) and the step (``options.dt = 0``) are the mesh-and-step
rule's for the accuracy asked for (twcore.h ``tw_rule_n``; docs/nonlinear_model.md).  The step
follows the speed: a step at another hitch speed |V| re-chooses dt and restarts the
grid there (t_base = t, i = 0); a step set by ``options.dt`` stays fixed.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from .._native import layout as _L
from ..params import ParameterError, TowedWheelParams, damping_rate, natural_frequency
from .model import OUTPUT_NAMES, Mesh
from .options import SolverOptions, check_inputs, check_solver_params

Input = float | Callable[[float], float]
K = None    # the reference scheme's numba kernels, imported on first use

# the step rule's bounds (twcore.h): work per simulated second, safety on stability
STAB_SAFETY, MAX_STEPS_PER_S = _L.STAB_SAFETY, _L.MAX_STEPS_PER_S
MAX_RELAX_PER_S = 1e10     # explicit relaxation sub-steps of the reference scheme


def _no_estimate(note: str) -> dict[str, Any]:
    return {"max": None, "psi": None, "F_y": None, "P_slip": None, "note": note}


def _reference_kernels():
    """The numba kernels of the reference scheme (numba is needed only for it)."""
    import os
    import sys
    pkg = __name__.split(".")[0]
    if pkg != "towedwheel":   # a copy bundled in an FMU: keep its numba cache per user
        from .. import _numba_cache
        _numba_cache.install(pkg, os.path.dirname(sys.modules[pkg].__file__))
    try:
        from . import _kernels
    except ImportError as exc:
        from ..resources import MissingExtra
        raise MissingExtra(f"the 'reference' scheme needs numba ({exc!s:.80}): "
                           "pip install 'towedwheel[reference]', or use scheme = 'fast'") from exc
    return _kernels


def _as_callable(u: Input) -> Callable[[float], float]:
    if callable(u):
        return u
    val = float(u)
    return lambda t: val


class NonlinearSolver:
    """Base class: state, inputs, status, counters, ``advance`` and state roll-back."""

    name = "base"

    def __init__(self, params: TowedWheelParams, options: SolverOptions | None = None, *,
                 t0: float = 0.0, psi0: float = 0.0, psidot0: float = 0.0,
                 q0: np.ndarray | None = None, v: Input | None = None, w: Input = 0.0,
                 wdot: Input = 0.0, vdot: Input = 0.0):
        if options is None:
            options = SolverOptions(scheme=self.name)
        self.params = params
        self.options = options
        self.v_fun = _as_callable(params.v if v is None else v)
        self.w_fun = _as_callable(w)
        self.wdot_fun = _as_callable(wdot)
        self.vdot_fun = _as_callable(vdot)
        for nm, val in (("psi0", psi0), ("psidot0", psidot0)):
            if not math.isfinite(float(val)):
                raise ParameterError(f"initial value '{nm}' = {val} is not finite: "
                                     f"{nm} must be a finite real number")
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
            q0 = np.asarray(q0, dtype=float)
            if q0.shape != (n,) or not np.all(np.isfinite(q0)):
                raise ParameterError(f"initial value 'q0' must be {n} finite numbers")
        self.nrelax = 0      # relaxation solves (fast) or explicit sub-steps (reference)
        self.nfev = 0
        self._init_state(float(t0), float(psi0), float(psidot0), q0, v_init, w_init,
                         wdot_init, vdot_init, float(dt))

    # -- scheme hooks ----------------------------------------------------------------
    def _setup(self, n: int) -> None:
        """What the scheme builds once the mesh is known (before the first step check)."""

    def error_estimate(self) -> dict[str, Any]:
        """The run's error estimate (``max``, ``psi``, ``F_y``, ``P_slip``: relative), or
        ``None`` values with a note where the scheme or the options have none."""
        return _no_estimate(f"the {self.name} scheme has no error estimator")

    def _init_state(self, t0, psi0, psidot0, q0, v, w, wdot, vdot, dt) -> None:
        """State arrays y, acc, out, the counters, E0 and the initial outputs."""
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
        z = lambda: np.zeros(n)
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

    def step(self, v: float | None = None, w: float | None = None,
             wdot: float | None = None, vdot: float = 0.0) -> str | None:
        """Advance by one step dt; inputs default to the input functions at t."""
        if self.status != "running":
            raise RuntimeError(f"attempt to step on a {self.status} solver")
        if v is None:
            v, w, wdot, vdot = self.inputs_at(self.t)
        else:
            check_inputs(v, w, wdot, vdot)
        if not self._grid_step(float(v), float(w), float(wdot), float(vdot)):
            self.status = "failed"
            return "non-finite state"
        return None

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
        for _ in range(m):
            if self.status != "running":
                raise RuntimeError(f"attempt to step on a {self.status} solver")
            self._step_impl(float(v), float(w), float(wdot), float(vdot), dt)
            self.nsteps += 1
            if not (np.all(np.isfinite(self.y)) and np.all(np.isfinite(self.out))):
                self.status = "failed"
                raise FloatingPointError("non-finite state in the nonlinear solver")
        self.t_base = t_end
        self.i = 0

    def run(self, nsteps: int, every: int = 1, rec: np.ndarray | None = None) -> np.ndarray:
        """``nsteps`` steps in compiled code with the inputs at the current time held
        constant (use ``step()`` for time-varying inputs); returns the recorded outputs
        (every ``every``-th step, one row per record, columns OUTPUT_NAMES)."""
        if self.status != "running":
            raise RuntimeError(f"attempt to step on a {self.status} solver")
        v, w, wdot, vdot = self.inputs_at(self.t)
        self._follow_speed(self._speed(v, w))
        if rec is None:
            rec = np.zeros((nsteps // every, len(OUTPUT_NAMES)))
        # the scheme's batch advances the step counters (the failed step counted too)
        done = self._run_batch(int(nsteps), int(every), rec, v, w, wdot, vdot)
        if done < 0:
            self.status = "failed"
            raise FloatingPointError(
                f"non-finite state in the nonlinear solver at t = {self.t:g} s")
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


class ReferenceScheme(NonlinearSolver):
    """The paper's scheme (section 4); see the module docstring."""

    name = "reference"
    # SSP-RK3 (Shu and Osher) in the form u_{s+1} = a_s u_0 + b_s (u_s + dt f(u_s))
    rk_a = np.array([0.0, 0.75, 1.0 / 3.0])
    rk_b = np.array([1.0, 0.25, 2.0 / 3.0])
    courant_divisor = 20.0     # dt = 2a/(20 v (n-1)), the paper's empirical formula
    max_substeps = 10**8       # guard on the explicit relaxation of one step

    def _default_dt(self, v: float) -> float:
        h = self.mesh.h
        cap = min(self.options.dt_max, STAB_SAFETY * self._dt_stab())
        if v > 0.0:
            return min(h / (self.courant_divisor * v), cap)
        return cap

    def _dt_stab(self) -> float:
        """The SSP-RK3 stability bound on the caster's oscillator, psi'' = -omega_n^2 psi
        - 2 zeta omega_n psi' (eqs. (8), (9)): the largest dt with |R(lambda dt)| <= 1,
        R(z) = 1 + z + z^2/2 + z^3/6, for both roots lambda (bisection)."""
        if getattr(self, "_dts", None) is None:
            wn, cd = natural_frequency(self.params), damping_rate(self.params)
            lam = np.roots([1.0, cd, wn * wn]).astype(complex)

            def stable(dt):
                z = lam * dt
                return bool(np.all(np.abs(1 + z + z * z / 2 + z ** 3 / 6) <= 1 + 1e-13))
            lo, hi = 0.0, 4.0 / (wn + cd)
            while stable(hi) and hi < 1e6:
                hi *= 2.0
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if stable(mid) else (lo, mid)
            self._dts = lo
        return self._dts

    def _check_step(self, v: float) -> None:
        o, p = self.options, self.params
        if o.sliding and not p.b > 0:
            raise ParameterError("parameter 'b' = 0 is out of range: b (lateral tyre "
                                 "damping, N s/m^2) must be > 0 for the reference "
                                 "scheme's explicit sliding relaxation (its fast time "
                                 "scale is b/k); use scheme = 'fast'")
        ds_max = self._dt_stab()
        if o.dt > ds_max:
            raise ParameterError(
                f"option 'dt' = {o.dt:g} s is out of range: the reference scheme's SSP-RK3 "
                f"step is unstable above {ds_max:.4g} s for these parameters (omega_n and "
                f"damping from k, J_A, l, a, sigma, b, b_t, eqs. (8), (9))")
        dt = o.dt if o.dt > 0.0 else self._default_dt(v)
        if not 1.0 / dt <= MAX_STEPS_PER_S:
            what = "option 'dt'" if o.dt > 0.0 else (
                f"the paper's step 2a/(20 v (n-1)) at v = {v:g} m/s with n = {o.n}")
            raise ParameterError(f"{what} = {dt:.3g} s would need {1.0 / dt:.3g} steps per "
                                 f"simulated second, more than the bound "
                                 f"{MAX_STEPS_PER_S:g}: use scheme = 'fast'")
        if o.sliding and not self._relax_ds(dt) * MAX_RELAX_PER_S >= 1.0:
            raise ParameterError(
                f"parameters b, k, sigma and option 'n': the reference scheme's explicit "
                f"relaxation step {self._relax_ds(dt):.3g} s (its stability bound ~ b/k "
                f"(h/sigma)^2) would need more than {MAX_RELAX_PER_S:g} sub-steps per "
                f"simulated second: use scheme = 'fast'")

    def _init_state(self, t0, psi0, psidot0, q0, v, w, wdot, vdot, dt) -> None:
        global K
        if K is None:
            K = _reference_kernels()
        n = self.n
        self.dt = dt
        self.v_dt = self._speed(v, w)
        self.y = np.zeros(n + 2)
        self.y[0] = psi0
        self.y[1] = psidot0
        if q0 is not None:
            self.y[2:] = q0
        self.acc = np.zeros(5)
        self.out = np.zeros(len(OUTPUT_NAMES))
        self.t_base = t0
        self.i = 0
        self.status = "running"
        self.nsteps = 0
        self._work()
        self.E0 = self._stored_energy()
        m = self.mesh
        omdot, Fy, Mz, Pt, Pv, Pe = K.rhs(self.y[0], self.y[1], self.y[2:], v, w, wdot, vdot,
                                          m.x, m.W, m.par, 2, self.w_qt, self.w_Dq, self.w_xd,
                                          self.w_d)
        K.fill_outputs(self.out, self.y[0], self.y[1], omdot, self.y[2:], Fy, Mz, Pt, Pv,
                       Pe, 0.0, 0.0, 0.0, self.E0, v, w, wdot, vdot, m.par)

    def _stored_energy(self) -> float:
        return float(K.stored_energy(self.y[1], self.y[2:], self.mesh.W, self.mesh.par))

    def _work(self) -> None:
        super()._work()
        n = self.n
        self.w_y0 = np.zeros(n + 2)
        self.w_yk = np.zeros(n + 2)
        self.w_f = np.zeros(n + 2)
        self.w_ak = np.zeros(3)
        self.w_fa = np.zeros(3)

    def _relax_ds(self, dt: float) -> float:
        p = self.params
        h = self.mesh.h
        lam = p.k / p.b * (1.0 + 2.0 * p.sigma / h + 4.0 * p.sigma ** 2 / h ** 2) \
            if p.b > 0 else math.inf
        ds_stab = 1.8 / lam          # forward Euler needs ds < 2 b / lambda_max(H/W)
        return min(dt / self.options.relax_substeps, ds_stab)

    def _step_impl(self, v, w, wdot, vdot, dt):
        m = self.mesh
        ds = self._relax_ds(dt) if self.options.sliding else 0.0
        nsub = K.step_reference(
            self.y, self.acc, self.out, v, w, wdot, vdot, dt, m.x, m.W, m.pcr, m.pd, m.par,
            self.options.sliding_mode, self.options.relax_tol, m.pscale, ds, self.max_substeps,
            self.rk_a, self.rk_b, self.w_y0, self.w_yk, self.w_f, self.w_ak, self.w_fa,
            self.w_qt, self.w_Dq, self.w_xd, self.w_d, self.w_S, self.w_sgn, self.w_q0,
            self.w_dl, self.w_lo, self.w_di, self.w_up, self.w_rr, self.n + 1, self.w_cache, self.w_bw)
        self.nrelax += nsub
        self.nfev += len(self.rk_a) + 1

    def _run_batch(self, nsteps, every, rec, v, w, wdot, vdot):
        m = self.mesh
        ds = self._relax_ds(self.dt) if self.options.sliding else 0.0
        done, nsub = K.run_reference(
            nsteps, every, rec, self.y, self.acc, self.out, v, w, wdot, vdot, self.dt, m.x, m.W,
            m.pcr, m.pd, m.par, self.options.sliding_mode, self.options.relax_tol, m.pscale, ds,
            self.max_substeps, self.rk_a, self.rk_b, self.w_y0, self.w_yk, self.w_f,
            self.w_ak, self.w_fa, self.w_qt, self.w_Dq, self.w_xd, self.w_d, self.w_S,
            self.w_sgn, self.w_q0, self.w_dl, self.w_lo, self.w_di, self.w_up, self.w_rr,
            self.n + 1, self.w_cache, self.w_bw)
        self.nrelax += nsub
        self.i += abs(done)
        self.nsteps += abs(done)
        return done


def _state_field(idx: int, kind=float, doc: str = ""):
    """A solver attribute stored in the C core's state array (see twcore.h)."""
    def get(self):
        return kind(self._core.st[idx])

    def set(self, val):
        self._core.st[idx] = float(val)
    return property(get, set, doc=doc)


def _get_status(self):
    return "running" if self._core.st[_L.ST_STATUS] == 0.0 else "failed"


def _set_status(self, val):
    if val not in ("running", "failed"):
        raise ParameterError(f"solver status {val!r} is not valid: 'running' or 'failed'")
    self._core.st[_L.ST_STATUS] = 0.0 if val == "running" else 1.0


class FastScheme(NonlinearSolver):
    """Semi-Lagrangian transport + direct sliding relaxation; see the module docstring.

    The steps run in the compiled core (``fmu_src/native/twcore.c`` through
    ``towedwheel._native``), the same code as the native FMU: ``y``, ``out``, ``acc`` are
    views of the core's state array, and the counters live there too."""

    name = "fast"

    def __init__(self, params: TowedWheelParams, options: SolverOptions | None = None,
                 **kwargs):
        if options is None:
            options = SolverOptions(scheme=self.name)
        check_solver_params(params)
        super().__init__(params, options, **kwargs)

    def _setup(self, n: int) -> None:
        from .._native import binding  # the compiled core: ImportError if not built
        o = self.options
        self._core = binding.Core(self.params, n, o.sliding_mode)
        self._core.set_accuracy(o.accuracy, o.error_estimate, self.auto_mesh, self.v_mesh)

    def error_estimate(self) -> dict[str, Any]:
        if not self.options.error_estimate:
            return _no_estimate("error_estimate = false: no estimate")
        if self.n < _L.COMP_MIN_N:
            return _no_estimate(f"n = {self.n} < {_L.COMP_MIN_N}: no companion, no estimate")
        worst, (ep, eF, eS) = self._core.error_estimate()
        return {"max": worst, "psi": ep, "F_y": eF, "P_slip": eS}

    i = _state_field(_L.ST_I, int, "step counter since t_base")
    t_base = _state_field(_L.ST_TBASE, float, "start of the time grid, s")
    dt = _state_field(_L.ST_DT, float, "grid step, s")
    nsteps = _state_field(_L.ST_NSTEPS, int, "steps taken")
    E0 = _state_field(_L.ST_E0, float, "stored energy at the start, J")
    v_dt = _state_field(_L.ST_VDT, float, "the speed |V| the current dt was chosen for, m/s")
    status = property(_get_status, _set_status)

    def _default_dt(self, v: float) -> float:
        return self._core.default_dt(v, self.options.cfl, self.options.dt_max)

    def _check_step(self, v: float) -> None:
        o = self.options
        self._core.check_step(v, o.dt, o.cfl, o.dt_max)

    def _init_state(self, t0, psi0, psidot0, q0, v, w, wdot, vdot, dt) -> None:
        c = self._core
        c.set_energy_tolerance(self.options.energy_tolerance)
        c.start(t0, psi0, psidot0, q0, v, w, vdot, wdot, dt)
        if self.options.dt == 0.0:    # the default step follows the speed (in the core)
            c.set_step_rule(self.options.cfl, self.options.dt_max)
        self.y, self.acc, self.out, self.w_S, self.w_cache = c.y, c.acc, c.out, c.S, c.cache

    def _stored_energy(self) -> float:
        return float(self._core.stored_energy())

    def _step_impl(self, v, w, wdot, vdot, dt):
        self.nrelax += self._core.step_impl(v, w, vdot, wdot, dt)
        self.nfev += 3

    def _speed(self, v: float, w: float) -> float:
        # the core's hypot: the FMUs choose their step from it (math.hypot may differ by
        # an ulp, and so would the grid)
        return self._core.speed(v, w)

    def _refuse_costly_speed(self, v: float) -> None:
        """A new speed whose rule step needs too much work is refused."""
        if self.options.dt == 0.0 and v != self.v_dt:
            self._check_step(v)

    def _follow_speed(self, v: float) -> bool:
        self._refuse_costly_speed(v)
        return self._core.follow_speed(v)

    def _grid_step(self, v: float, w: float, wdot: float, vdot: float) -> bool:
        """One grid step in the core (``tw_grid_step``: as the base class's, and the
        run's statistics and the error estimator's companion advance with it)."""
        self._refuse_costly_speed(self._speed(v, w))
        return self._core.grid_step(v, w, vdot, wdot) == _L.OK

    def _run_batch(self, nsteps, every, rec, v, w, wdot, vdot):
        # the core advances the step counters of the steps it took (tw_run)
        done, nrel = self._core.run(nsteps, every, rec, v, w, vdot, wdot)
        self.nrelax += nrel
        if done < 0:          # the failed step counts as taken
            self.i += 1
            self.nsteps += 1
        return done

    def get_state(self) -> dict[str, Any]:
        st = super().get_state()
        # the run's statistics, the estimator's control block and its companion's state
        st["estimator"] = [float(v) for v in self._core.tail]
        return st

    def set_state(self, st: dict[str, Any]) -> None:
        tail = st.get("estimator")
        if tail is None or len(tail) != len(self._core.tail):
            raise ParameterError(f"state has no estimator part of {len(self._core.tail)} "
                                 f"values (statistics, companion): saved by another version "
                                 f"or for another n; save it again with this version")
        super().set_state(st)
        self._core.tail[:] = np.asarray(tail, dtype=float)
        self._core.state_changed()


SCHEME_CLASSES = {"fast": FastScheme, "reference": ReferenceScheme}


def make_solver(params: TowedWheelParams, options: SolverOptions | None = None,
                **kwargs) -> NonlinearSolver:
    """The solver of ``options.scheme`` (default 'fast')."""
    options = options or SolverOptions()
    return SCHEME_CLASSES[options.scheme](params, options, **kwargs)
