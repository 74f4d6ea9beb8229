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
- ``get_state``/``set_state`` cover the solver state, the communication time and the two
  bracketing snapshots, so a roll-back repeats the run bitwise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .nonlinear.model import OUTPUT_NAMES
from .params import ParameterError, check_inputs

__all__ = ["CoSimDriver", "ENERGY_NAMES", "PROFILE_NAMES", "PROFILE_XI", "ALL_NAMES",
           "hermite_outputs", "native_zoh_run"]

ENERGY_NAMES = ("W_tow", "W_visc", "W_slip", "W_edge", "W_string", "E")
# the deformation profile q(x) at x = xi a, xi = -1, -0.8, ..., 1 (R to L)
PROFILE_XI = np.linspace(-1.0, 1.0, 11)
PROFILE_NAMES = tuple(f"q_p{i:02d}" for i in range(PROFILE_XI.size))
ALL_NAMES = OUTPUT_NAMES + ENERGY_NAMES + PROFILE_NAMES
_IPSI = OUTPUT_NAMES.index("psi")
_IOM = OUTPUT_NAMES.index("psidot")
_IACC = OUTPUT_NAMES.index("psiddot")


_NOUT = len(OUTPUT_NAMES)
_NE = len(ENERGY_NAMES)
_IE = OUTPUT_NAMES.index("E_stored")


@njit(cache=True)
def _snap_into(buf, t, out, acc, q, x, xi):
    """buf = [t, outputs, W_tow, W_visc, W_slip, W_edge, W_string, E, q(xi a)]."""
    nout = out.shape[0] if out.shape[0] < _NOUT else _NOUT
    buf[0] = t
    for j in range(nout):
        buf[1 + j] = out[j]
    k = 1 + _NOUT
    for j in range(5):
        buf[k + j] = acc[j]
    buf[k + 5] = out[_IE]
    n = q.shape[0]
    a = x[n - 1]
    h = (x[n - 1] - x[0]) / (n - 1)
    for m in range(xi.shape[0]):
        pos = (xi[m] * a - x[0]) / h
        i = int(pos)
        if i >= n - 1:
            i = n - 2
        if i < 0:
            i = 0
        th = pos - i
        buf[k + _NE + m] = (1.0 - th) * q[i] + th * q[i + 1]


@njit(cache=True)
def _hermite_into(y, s0, s1, t, ipsi, iom, iacc):
    t0 = s0[0]
    t1 = s1[0]
    n = y.shape[0]
    if t1 <= t0:
        for j in range(n):
            y[j] = s1[1 + j]
        return
    hs = t1 - t0
    th = (t - t0) / hs
    for j in range(n):
        y[j] = s0[1 + j] + th * (s1[1 + j] - s0[1 + j])
    h00 = (1 + 2 * th) * (1 - th) ** 2
    h10 = th * (1 - th) ** 2
    h01 = th * th * (3 - 2 * th)
    h11 = th * th * (th - 1)
    y[ipsi] = h00 * s0[1 + ipsi] + h10 * hs * s0[1 + iom] + h01 * s1[1 + ipsi] + h11 * hs * s1[1 + iom]
    y[iom] = h00 * s0[1 + iom] + h10 * hs * s0[1 + iacc] + h01 * s1[1 + iom] + h11 * hs * s1[1 + iacc]


def _snapshot(solver, buf: np.ndarray | None = None) -> np.ndarray:
    """[t, outputs..., energies..., profile...] of the solver's current grid point."""
    if buf is None:
        buf = np.empty(1 + len(ALL_NAMES))
    _snap_into(buf, solver.t, solver.out, solver.acc, solver.y[2:], solver.mesh.x, PROFILE_XI)
    return buf


def hermite_outputs(s0: np.ndarray, s1: np.ndarray, t: float) -> np.ndarray:
    """Outputs and energies at t between snapshots s0 (t0) and s1 (t1), t0 <= t <= t1:
    cubic Hermite for psi (with psidot) and psidot (with psiddot), linear otherwise."""
    y = np.empty(s0.size - 1)
    _hermite_into(y, s0, s1, float(t), _IPSI, _IOM, _IACC)
    return y


class CoSimDriver:
    """doStep semantics over a fixed-grid solver (see the module docstring)."""

    def __init__(self, solver, t0: float | None = None):
        self.solver = solver
        self.t_comm = float(solver.t if t0 is None else t0)
        self.s_prev = _snapshot(solver)
        self.s_curr = self.s_prev.copy()
        self.y = self.s_curr[1:].copy()

    names = ALL_NAMES
    _index = {n: i for i, n in enumerate(ALL_NAMES)}

    def value(self, name: str) -> float:
        return float(self.y[self._index[name]])

    def do_step(self, t: float, h: float, v: float, w: float = 0.0, wdot: float = 0.0) -> None:
        """Advance the communication time from t to t + h with inputs held constant.

        Raises ParameterError for bad inputs or a step that does not start at the
        current communication time (nothing is changed then), FloatingPointError if the
        solution becomes non-finite (the solver is then 'failed' until a state is set).
        """
        check_inputs(v, w, wdot)
        if not (math.isfinite(h) and h >= 0.0):
            raise ParameterError(f"communication step size h = {h} must be finite and >= 0")
        tol = 1e-9 * max(1.0, abs(self.t_comm))
        if not (math.isfinite(t) and abs(t - self.t_comm) <= max(tol, 1e-9 * h)):
            raise ParameterError(
                f"doStep current time t = {t!r} does not match the FMU's time "
                f"{self.t_comm!r} (set a saved state to go back in time)")
        t_end = float(t) + h   # the master's clock: no drift from summing h
        eps = 1e-12 * max(1.0, abs(t_end))
        s = self.solver
        v, w, wdot = float(v), float(w), float(wdot)
        while s.t < t_end - eps:
            msg = s.step(v, w, wdot)
            if msg is not None or s.status != "running":
                raise FloatingPointError(f"solver failed at t = {s.t:g} s: {msg or s.status}")
            # reuse the two snapshot buffers (no allocation per step)
            self.s_prev, self.s_curr = self.s_curr, self.s_prev
            _snapshot(s, self.s_curr)
        self.t_comm = t_end
        _hermite_into(self.y, self.s_prev, self.s_curr, t_end, _IPSI, _IOM, _IACC)

    def get_state(self) -> dict[str, Any]:
        return {"solver": self.solver.get_state(), "t_comm": self.t_comm,
                "s_prev": [float(x) for x in self.s_prev],
                "s_curr": [float(x) for x in self.s_curr],
                "y": [float(x) for x in self.y]}

    def set_state(self, st: dict[str, Any]) -> None:
        self.solver.set_state(st["solver"])
        self.t_comm = float(st["t_comm"])
        self.s_prev = np.array(st["s_prev"], dtype=float)
        self.s_curr = np.array(st["s_curr"], dtype=float)
        self.y = np.array(st["y"], dtype=float)


def native_zoh_run(solver, t_comm: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """Reference for FMU validation: the solver on its own grid with zero-order-hold inputs.

    ``inputs[j] = (v, w, wdot)`` holds on [t_comm[j], t_comm[j+1]); each grid step takes
    the input held at its start time.  Returns the outputs at every t_comm (rows), by
    the same interpolation as ``CoSimDriver``.
    """
    t_comm = np.asarray(t_comm, dtype=float)
    out = np.zeros((t_comm.size, len(ALL_NAMES)))
    s_prev = s_curr = _snapshot(solver)
    out[0] = s_curr[1:]
    j = 0
    for k in range(1, t_comm.size):
        t_end = t_comm[k]
        eps = 1e-12 * max(1.0, abs(t_end))
        while solver.t < t_end - eps:
            # the input held at the step's start time
            while j + 1 < t_comm.size and t_comm[j + 1] <= solver.t + 1e-12 * max(1.0, solver.t):
                j += 1
            v, w, wdot = inputs[j]
            solver.step(float(v), float(w), float(wdot))
            s_prev, s_curr = s_curr, _snapshot(solver)
        out[k] = s_curr[1:] if abs(s_curr[0] - t_end) <= eps else hermite_outputs(
            s_prev, s_curr, t_end)
    return out
