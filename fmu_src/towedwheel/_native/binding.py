"""ctypes binding of the compiled core ``fmu_src/native/twcore.c`` and its other files
(``tw_step.c``, ``tw_transport.c``, ``tw_relax.c``, ...; private).

The core holds the ``fast`` scheme and the communication-point driver (see
``fmu_src/native/README.md``); ``towedwheel.nonlinear.fast.FastScheme`` and
``towedwheel.cosim.CoSimDriver`` call it, and the native FMU ``TowedWheelNative`` is the
same C code under an FMI wrapper, so all three follow the same trajectories.

The library ``libtwcore.so`` (``.dylib``, ``.dll``) lives next to this file; it is built by
``pip install -e .`` (setup.py) or, in a source tree, ``python setup.py build_ext
--inplace``.  A missing library is an ImportError that says so; there is no fallback.

The instance's whole state is one flat double array (layout in ``twcore.h``); the
binding views it with numpy, so ``FastScheme.y``, ``.out``, ``.acc`` are views into C
memory, written in place by the C steps.
"""

from __future__ import annotations

import ctypes as C
import sys
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Core", "lib", "snapshot", "hermite", "relax_direct", "eq8_S", "NOUT", "NY",
           "NSNAP",
           "ST_TBASE", "ST_I", "ST_DT", "ST_NSTEPS", "ST_STATUS", "ST_E0", "ST_TCOMM", "ST_CFL",
           "ST_DTMAX", "ST_VDT", "ST_HDIR", "IPSIREL", "ST_DIFF", "ST_VPX", "ST_VPY",
           "ST_TPREV", "ST_AEX", "ST_AEY", "ST_WARNED", "WARNING",
           "ST_ACC", "ST_OUT", "ST_SPREV", "ST_SCURR", "ST_YOUT", "ST_Y", "OK", "DISCARD",
           "ERROR"]

from .layout import (DISCARD, ERROR, IPSIREL, NE, NOUT, NPROF, NSNAP, NY,  # noqa: F401
                     OK, ST_ACC, ST_AEX, ST_AEY, ST_CFL, ST_DIFF, ST_DT, ST_DTMAX, ST_E0,
                     ST_WARNED, WARNING,
                     ST_HDIR, ST_I, ST_NSTEPS, ST_TPREV, ST_VPX, ST_VPY,
                     ST_OUT, ST_SCURR, ST_SPREV, ST_STATUS, ST_TBASE, ST_TCOMM, ST_VDT, ST_Y, state_size,
                     ST_YOUT)

_EXT = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")
Arr = npt.NDArray[np.float64]

LIB_PATH = Path(__file__).resolve().parent / f"libtwcore{_EXT}"

_P = C.c_void_p
_D = C.c_double
_I = C.c_int
_L = C.c_long


class TwParams(C.Structure):
    """tw_params of twcore.h (TowedWheelParams without v)."""
    _fields_ = [(f, _D) for f in ("l", "sigma", "a", "J_A", "k", "b", "b_t", "F_z", "mu_s",
                                  "mu_d", "m", "l_c")]


def _load() -> C.CDLL:
    if not LIB_PATH.exists():
        raise ImportError(
            f"towedwheel's compiled core {LIB_PATH.name} is missing in {LIB_PATH.parent}: "
            f"build it with 'python3 -m pip install -e .' (needs a C99 compiler, e.g. gcc) "
            f"or, in a source tree, 'python3 setup.py build_ext --inplace' (setuptools >= 77)")
    L = C.CDLL(str(LIB_PATH))
    sig = {
        "tw_core_create": (_P, [C.POINTER(TwParams), _I, _I, C.c_char_p, C.c_size_t]),
        "tw_core_free": (None, [_P]),
        "tw_check_inputs": (_I, [_D, _D, _D, _D, C.c_char_p, C.c_size_t]),
        "tw_core_start": (_I, [_P, _D, _D, _D, _P, _D, _D, _D, _D, _D]),
        "tw_default_dt": (_D, [_P, _D, _D, _D]),
        "tw_set_step_rule": (_I, [_P, _D, _D]),
        "tw_stable_dt": (_D, [_D, _D]),
        "tw_time_scales": (None, [_P] + [C.POINTER(_D)] * 3),
        "tw_check_step": (_I, [_P, _D, _D, _D, _D, C.c_char_p, C.c_size_t]),
        "tw_set_energy_tolerance": (None, [_P, _D]),
        "tw_energy_error": (_D, [_P, C.POINTER(_D), C.POINTER(_D)]),
        "tw_follow_speed": (_I, [_P, _D]),
        "tw_speed": (_D, [_D, _D]),
        "tw_v_hold": (_D, []),
        "tw_monitor_floor": (_D, []),
        "tw_step_impl": (_I, [_P, _D, _D, _D, _D, _D]),
        "tw_grid_step": (_I, [_P, _D, _D, _D, _D]),
        "tw_run": (_L, [_P, _L, _L, _P, _D, _D, _D, _D, C.POINTER(_L)]),
        "tw_driver_reset": (None, [_P, _D]),
        "tw_driver_differentiate": (None, [_P, _I]),
        "tw_driver_do_step": (_I, [_P, _D, _D, _D, _D, _D, _D]),
        "tw_message": (C.c_char_p, [_P]),
        "tw_n": (_I, [_P]),
        "tw_state": (C.POINTER(_D), [_P]),
        "tw_state_size": (C.c_size_t, [_P]),
        "tw_cache": (C.POINTER(_D), [_P]),
        "tw_stored_energy": (_D, [_P]),
        "tw_relax_capped": (_L, [_P]),
        "tw_set_relax_cap": (_I, [_P, _I]),
        "tw_state_changed": (None, [_P]),
        "tw_snapshot": (None, [_P, _D, _P, _P, _P, _I, _P]),
        "tw_hermite": (None, [_P, _P, _P, _D]),
        "tw_relax_direct": (None, [_I] + [_P] * 15 + [_D, _I, _P]),
        "tw_rule_n": (_I, [C.POINTER(TwParams), _D, _D]),
        "tw_eq8_S": (_D, [C.POINTER(TwParams)]),
        "tw_set_accuracy": (_I, [_P, _D, _I, _I, _D]),
        "tw_error_estimate": (_D, [_P, C.POINTER(_D)]),
        "tw_slip_unresolved": (_D, [_P]),
    }
    for name, (res, args) in sig.items():
        f = getattr(L, name)
        f.restype = res
        f.argtypes = args
    return L


lib = _load()


def _ptr(a: npt.NDArray[Any]) -> int:
    return a.ctypes.data


class _Owner:
    """Owns one C instance (tw_core) and frees it."""

    def __init__(self, handle: int) -> None:
        self.handle: int | None = handle
        self._free = lib.tw_core_free    # kept for __del__ at interpreter exit

    def __del__(self) -> None:
        h, self.handle = self.handle, None
        if h:
            self._free(h)


class _Memory:
    """The owner of a numpy view of C memory: keeps the instance (and so the memory)
    alive as long as any view of it exists."""

    def __init__(self, owner: _Owner, address: int, n: int) -> None:
        self.owner = owner
        self.__array_interface__ = {"data": (address, False), "shape": (n,),
                                    "typestr": "<f8", "version": 3}


def _view(owner: _Owner, pointer: Any, n: int) -> Arr:
    address = C.cast(pointer, C.c_void_p).value
    if not address:
        raise MemoryError("the compiled core returned no memory for a state view")
    return np.asarray(_Memory(owner, address, n))


class Core:
    """One C instance (tw_core) and numpy views of its state."""

    def __init__(self, params: Any, n: int, sliding: int) -> None:
        p = TwParams(*(float(getattr(params, f)) for f, _ in TwParams._fields_))
        err = C.create_string_buffer(1024)
        # sliding: twcore.h TW_SLIDING_*, 0 off, 1 the paper's rule, 2 the kinetic rule
        # (towedwheel.nonlinear.options.SolverOptions.sliding_mode)
        h = lib.tw_core_create(C.byref(p), int(n), int(sliding), err, len(err))
        if not h:
            from ..params import ParameterError
            raise ParameterError(err.value.decode())
        self._h = h
        # the owner of the C instance: freed when the Core and every view of its memory
        # are gone (views hold the owner, not the Core: no reference cycle through numpy)
        self._owner = _Owner(h)
        self.n = int(n)
        size = lib.tw_state_size(h)
        if size != state_size(self.n):
            raise ImportError(f"{LIB_PATH.name} does not match this binding (state size "
                              f"{size}): rebuild it (python3 -m pip install -e ., or "
                              f"python3 setup.py build_ext --inplace with setuptools >= 77)")
        self.st = _view(self._owner, lib.tw_state(h), size)
        self.cache = _view(self._owner, lib.tw_cache(h), 11)
        self.y = self.st[ST_Y:ST_Y + self.n + 2]
        self.S = self.st[ST_Y + self.n + 2:ST_Y + 2 * self.n + 2]
        # the run's statistics, the estimator's control block and the companion's state
        self.tail = self.st[ST_Y + 2 * self.n + 2:]
        self.acc = self.st[ST_ACC:ST_ACC + 5]
        self.out = self.st[ST_OUT:ST_OUT + NOUT]
        self.s_prev = self.st[ST_SPREV:ST_SPREV + NSNAP]
        self.s_curr = self.st[ST_SCURR:ST_SCURR + NSNAP]
        self.yout = self.st[ST_YOUT:ST_YOUT + NY]

    def message(self) -> str:
        return (lib.tw_message(self._h) or b"").decode(errors="replace")

    def set_accuracy(self, acc: float, estimate: bool, auto_mesh: bool,
                     v_mesh: float) -> None:
        if lib.tw_set_accuracy(self._h, acc, 1 if estimate else 0, 1 if auto_mesh else 0,
                               v_mesh) != OK:
            from ..params import ParameterError
            raise ParameterError(self.message())

    def error_estimate(self) -> tuple[float, tuple[float, float, float]]:
        """(largest, (psi, F_y, mean slip power)): the run's relative error estimates
        (twcore.h tw_error_estimate); -1 without an estimator."""
        e = (_D * 3)()
        worst = lib.tw_error_estimate(self._h, e)
        return worst, (e[0], e[1], e[2])

    def slip_unresolved(self) -> float:
        """The share of the mean slip power from steps in which only the edge nodes slid
        (twcore.h tw_slip_unresolved): the slip the mesh does not resolve."""
        return float(lib.tw_slip_unresolved(self._h))

    # The inputs, here as everywhere in Python, in the solver's order (v, w, wdot, vdot):
    # the hitch velocity along the ground X and Y axes and its accelerations along Y and X.
    # The core and the FMUs take them as (v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y) =
    # (v, w, vdot, wdot); this binding is the one place where the order changes.
    def start(self, t0: float, psi0: float, psidot0: float, q0: Arr | None, v: float,
              w: float, wdot: float, vdot: float, dt: float) -> None:
        qp = None if q0 is None else _ptr(np.ascontiguousarray(q0, dtype=float))
        if lib.tw_core_start(self._h, t0, psi0, psidot0, qp, v, w, vdot, wdot, dt) != OK:
            from ..params import ParameterError
            raise ParameterError(self.message())

    def default_dt(self, v: float, cfl: float, dt_max: float) -> float:
        return float(lib.tw_default_dt(self._h, v, cfl, dt_max))

    def check_step(self, speed: float, dt_fixed: float, cfl: float, dt_max: float) -> None:
        """ParameterError with the core's message if the step setting is unstable or needs
        more than MAX_STEPS_PER_S internal steps per simulated second at ``speed``."""
        buf = C.create_string_buffer(1024)
        if lib.tw_check_step(self._h, speed, dt_fixed, cfl, dt_max, buf, 1024) != OK:
            from ..params import ParameterError
            raise ParameterError(buf.value.decode(errors="replace"))

    def time_scales(self) -> dict[str, float]:
        """omega_n (rad/s, eq. (8)), the damping rate 2 zeta omega_n (1/s), dt_stab (s)."""
        out = [_D() for _ in range(3)]
        lib.tw_time_scales(self._h, *[C.byref(x) for x in out])
        return dict(zip(("omega_n", "damping_rate", "dt_stab"), (x.value for x in out)))

    def set_energy_tolerance(self, tol: float) -> None:
        lib.tw_set_energy_tolerance(self._h, tol)

    def energy_error(self) -> tuple[float, float, float]:
        """(|energy balance error|, dissipated energy, energy in play), J."""
        d, s = _D(), _D()
        e = lib.tw_energy_error(self._h, C.byref(d), C.byref(s))
        return e, d.value, s.value

    def set_step_rule(self, cfl: float, dt_max: float) -> None:
        if lib.tw_set_step_rule(self._h, cfl, dt_max) != OK:
            from ..params import ParameterError
            raise ParameterError(self.message())

    @staticmethod
    def speed(v_hitch_x: float, v_hitch_y: float) -> float:
        return float(lib.tw_speed(v_hitch_x, v_hitch_y))

    def follow_speed(self, speed: float) -> bool:
        return bool(lib.tw_follow_speed(self._h, speed))

    def grid_step(self, v: float, w: float, wdot: float, vdot: float) -> int:
        """One grid step (tw_grid_step: the step follows the speed, the counters, the
        run's statistics, the error estimator's companion); OK or ERROR (non-finite)."""
        return int(lib.tw_grid_step(self._h, v, w, vdot, wdot))

    def step_impl(self, v: float, w: float, wdot: float, vdot: float, dt: float) -> int:
        return int(lib.tw_step_impl(self._h, v, w, vdot, wdot, dt))

    def run(self, nsteps: int, every: int, rec: Arr, v: float, w: float, wdot: float,
            vdot: float) -> tuple[int, int]:
        if rec.dtype != np.float64 or not rec.flags.c_contiguous or rec.shape[1:] != (NOUT,) \
                or rec.shape[0] < nsteps // every:
            raise ValueError(f"rec must be a C-contiguous float64 array of shape "
                             f"(>= {nsteps // every}, {NOUT})")
        nrel = _L(0)
        done = lib.tw_run(self._h, nsteps, every, _ptr(rec), v, w, vdot, wdot,
                          C.byref(nrel))
        return int(done), int(nrel.value)

    def stored_energy(self) -> float:
        return float(lib.tw_stored_energy(self._h))

    def set_relax_cap(self, maxit: int) -> None:
        """The relaxation's cap (tw_set_relax_cap; a test entry): ValueError if < 1."""
        if lib.tw_set_relax_cap(self._h, int(maxit)) != OK:
            raise ValueError(self.message())

    def relax_capped(self) -> int:
        """Steps whose sliding relaxation stopped at its cap since the start
        (tw_relax_capped)."""
        return int(lib.tw_relax_capped(self._h))

    def state_changed(self) -> None:
        lib.tw_state_changed(self._h)

    def driver_reset(self, t_comm: float) -> None:
        lib.tw_driver_reset(self._h, t_comm)

    def driver_differentiate(self, on: bool) -> None:
        lib.tw_driver_differentiate(self._h, 1 if on else 0)

    def driver_do_step(self, t: float, h: float, v: float, w: float, wdot: float,
                       vdot: float) -> int:
        return int(lib.tw_driver_do_step(self._h, t, h, v, w, vdot, wdot))


def rule_n(params: Any, speed: float, accuracy: float) -> int:
    """The mesh of the mesh-and-step rule (twcore.h tw_rule_n) for the parameters, the
    slowest hitch speed the mesh must serve (m/s) and the accuracy asked for."""
    p = TwParams(*(float(getattr(params, f)) for f, _ in TwParams._fields_))
    n = lib.tw_rule_n(C.byref(p), float(speed), float(accuracy))
    if n <= 0:
        from ..params import ParameterError
        raise ParameterError("parameters k, J_A, l, a, sigma give no finite natural "
                             "frequency omega_n (eq. (8)): the mesh-and-step rule needs one")
    return int(n)


def eq8_S(params: Any) -> float:
    """Eq. (8)'s S = a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma) (m^3) as the core
    computes it (twcore.h tw_eq8_S: omega_n, the damping rate and the mesh rule)."""
    p = TwParams(*(float(getattr(params, f)) for f, _ in TwParams._fields_))
    return float(lib.tw_eq8_S(C.byref(p)))


def snapshot(buf: Arr, t: float, out: Arr, acc: Arr, q: Arr, x: Arr) -> None:
    """buf = [t, outputs, works, E, q at the profile points] (twcore.c tw_snapshot)."""
    q = np.ascontiguousarray(q, dtype=float)
    x = np.ascontiguousarray(x, dtype=float)
    out = np.ascontiguousarray(out, dtype=float)
    acc = np.ascontiguousarray(acc, dtype=float)
    lib.tw_snapshot(_ptr(buf), t, _ptr(out), _ptr(acc), _ptr(q), q.shape[0], _ptr(x))


def hermite(y: Arr, s0: Arr, s1: Arr, t: float) -> None:
    lib.tw_hermite(_ptr(y), _ptr(s0), _ptr(s1), t)


def relax_direct(q: Arr, Dq: Arr, W: Arr, pcr: Arr, pd: Arr, par: Arr, tiny: float,
                 maxit: int) -> tuple[float, float, float, int, Arr, Arr, Arr, bool]:
    """The direct sliding relaxation on q (in place), for tests: returns
    (W_slip, W_jumpvisc, dE_string, solves, A, S, sgn, capped: it stopped at the cap
    maxit before its fixed point)."""
    n = q.shape[0]
    def f(a: Arr) -> Arr:
        return np.ascontiguousarray(a, dtype=float)
    Dq, W, pcr, pd, par = f(Dq), f(W), f(pcr), f(pd), f(par)
    A = np.zeros(n, np.uint8)
    dirty = np.zeros(n, np.uint8)
    S, sgn = np.zeros(n), np.zeros(n)
    work = [np.zeros(n) for _ in range(5)]
    res = np.zeros(5)
    lib.tw_relax_direct(n, _ptr(q), _ptr(Dq), _ptr(W), _ptr(pcr), _ptr(pd), _ptr(par),
                        _ptr(A), _ptr(S), _ptr(sgn), _ptr(work[0]), _ptr(dirty),
                        _ptr(work[1]), _ptr(work[2]), _ptr(work[3]), _ptr(work[4]),
                        tiny, maxit, _ptr(res))
    if res[4] == -1.0:
        raise ValueError("tw_relax_direct: W must be the weights of a uniform mesh (W[1] = "
                         "... = W[n-2]): the relaxation's pivots assume one")
    if not np.isfinite(res).all():
        raise MemoryError("tw_relax_direct: out of memory for the reciprocal weights")
    return (float(res[0]), float(res[1]), float(res[2]), int(res[3]), A.astype(bool),
            S.astype(bool), sgn, bool(res[4]))
