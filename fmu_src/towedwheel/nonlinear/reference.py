"""The paper's reference scheme (section 4): SSP-RK3 and second-order upwind
differences, explicit relaxation (eq. (20)); numba kernels (``_kernels``).  The oracle
of the tests; see ``towedwheel.nonlinear.solver`` for the interface."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..params import ParameterError, damping_rate, natural_frequency
from .base import MAX_STEPS_PER_S, STAB_SAFETY, Arr, NonlinearSolver
from .model import OUTPUT_NAMES

__all__ = ["ReferenceScheme", "MAX_RELAX_PER_S"]

K: Any = None    # the reference scheme's numba kernels, imported on first use
MAX_RELAX_PER_S = 1e10     # explicit relaxation sub-steps of the reference scheme


def _reference_kernels() -> Any:
    """The numba kernels of the reference scheme (numba is needed only for it)."""
    import os
    import sys
    pkg = __name__.split(".")[0]
    if pkg != "towedwheel":   # a copy bundled in an FMU: keep its numba cache per user
        from .. import _numba_cache
        _numba_cache.install(pkg, os.path.dirname(sys.modules[pkg].__file__ or ""))
    try:
        from . import _kernels
    except ImportError as exc:
        from ..resources import MissingExtra
        raise MissingExtra(f"the 'reference' scheme needs numba ({exc!s:.80}): "
                           "pip install 'towedwheel[reference]', or use scheme = 'fast'") from exc
    return _kernels


class ReferenceScheme(NonlinearSolver):
    """The paper's scheme (section 4); see the module docstring."""

    name = "reference"
    # SSP-RK3 (Shu and Osher) in the form u_{s+1} = a_s u_0 + b_s (u_s + dt f(u_s))
    rk_a = np.array([0.0, 0.75, 1.0 / 3.0])
    rk_b = np.array([1.0, 0.25, 2.0 / 3.0])
    courant_divisor = 20.0     # dt = 2a/(20 v (n-1)), the paper's empirical formula
    max_substeps = 10**8       # guard on the explicit relaxation of one step

    def relaxation_capped(self) -> tuple[int | None, str | None]:
        """(steps whose explicit relaxation ran out of sub-steps, max_substeps, before
        its force residual fell below relax_tol; None)."""
        return self.ncap, None

    @property
    def relaxation_cap(self) -> str:
        return f"{self.max_substeps} explicit sub-steps"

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

            def stable(dt: float) -> bool:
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

    def _init_state(self, t0: float, psi0: float, psidot0: float, q0: Arr | None, v: float,
                    w: float, wdot: float, vdot: float, dt: float) -> None:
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

    def _step_impl(self, v: float, w: float, wdot: float, vdot: float, dt: float) -> None:
        m = self.mesh
        ds = self._relax_ds(dt) if self.options.sliding else 0.0
        nsub, cut = K.step_reference(
            self.y, self.acc, self.out, v, w, wdot, vdot, dt, m.x, m.W, m.pcr, m.pd, m.par,
            self.options.sliding_mode, self.options.relax_tol, m.pscale, ds, self.max_substeps,
            self.rk_a, self.rk_b, self.w_y0, self.w_yk, self.w_f, self.w_ak, self.w_fa,
            self.w_qt, self.w_Dq, self.w_xd, self.w_d, self.w_S, self.w_sgn, self.w_q0,
            self.w_dl, self.w_lo, self.w_di, self.w_up, self.w_rr, self.n + 1, self.w_cache, self.w_bw)
        self.nrelax += nsub
        self.ncap += cut
        self.nfev += len(self.rk_a) + 1

    def _run_batch(self, nsteps: int, every: int, rec: Arr, v: float, w: float, wdot: float,
                   vdot: float) -> int:
        m = self.mesh
        ds = self._relax_ds(self.dt) if self.options.sliding else 0.0
        done, nsub, ncap = K.run_reference(
            nsteps, every, rec, self.y, self.acc, self.out, v, w, wdot, vdot, self.dt, m.x, m.W,
            m.pcr, m.pd, m.par, self.options.sliding_mode, self.options.relax_tol, m.pscale, ds,
            self.max_substeps, self.rk_a, self.rk_b, self.w_y0, self.w_yk, self.w_f,
            self.w_ak, self.w_fa, self.w_qt, self.w_Dq, self.w_xd, self.w_d, self.w_S,
            self.w_sgn, self.w_q0, self.w_dl, self.w_lo, self.w_di, self.w_up, self.w_rr,
            self.n + 1, self.w_cache, self.w_bw)
        self.nrelax += int(nsub)
        self.ncap += int(ncap)
        self.i += abs(int(done))
        self.nsteps += abs(int(done))
        return int(done)


