"""A reference tyre as a co-simulation component: what the TyreModels FMU steps.

``TyreStepper`` advances a ``Tyre``'s state over one communication step with the
kinematic inputs held, and evaluates force and moment at the current state for any
inputs (direct feedthrough: F_y and M_z depend on v_y and r through the damping b).
All time stepping lives here; the slave ``fmu_src/TyreModels.py`` only maps FMI calls.

Input convention (that of ``towedwheel.tyres.harness``): the inputs held over a step
[t_n, t_n + h] are the kinematics at the step's midpoint (second order, midpoint rule).
The stepper records them as samples at t_n + h/2; the delay models read delayed
kinematics by cubic Lagrange interpolation of these samples (steady rolling before the
first step: u as at the first step, everything else 0).  Their own delayed states come
from cubic Hermite interpolation of the states and one-sided rates stored at every
(sub)step boundary (the state before t = 0 is the initial state).

Lags: a model asks for ``past.kin(lags)`` / ``past.z(lags)`` with integer lags in units
of h_d = (2a/v)/n_delay (``past.steps`` = n_delay lags per delay), v the FMU's nominal
rolling speed.  Inside a step each RK4 stage at time t_c reads the history at
t_c - lag h_d; with h <= h_d this is history already stored.  A longer step is cut into
substeps of at most h_d; a lag shorter than the step then reaches into the step itself
and is extrapolated from its start (first order: keep h <= h_d).

Steps are transactional: bad inputs (non-finite, u <= 0, h <= 0) or a non-finite result
leave the state as it was and raise ``StepRejected``.  ``get_state``/``set_state`` give a
JSON-serialisable copy of everything (roll-back, fmi2Get/SetFMUstate).
"""

from __future__ import annotations

import bisect
import math
from typing import Any

import numpy as np

from ..fields import Range, check_number, positive
from ..params import INITIAL_RANGES, SPEED_MAX, ParameterError, TowedWheelParams
from .base import KIN_FIELDS, Kinematics, Tyre, TyreOutputs
from .params import TyreFmuOptions, TyreModelParams

__all__ = ["TyreStepper", "StepRejected", "make_stepper", "TYRE_WHEEL_FIELDS", "INPUT_RANGES",
           "INPUT_UNITS", "check_inputs"]

#: TowedWheelParams fields a tyre uses (v: nominal rolling speed, sets the delay 2a/v)
TYRE_WHEEL_FIELDS = ("v", "sigma", "a", "k", "b", "F_z", "mu_s", "mu_d")


#: The kinematic inputs' ranges (the FMU declares them as min/max; a doStep with an input
#: outside is fmi2Discard naming it).  Speeds as the towed wheel's hitch velocities
#: (|.| <= SPEED_MAX; u > 0: every reference model needs a wheel rolling forward), the yaw
#: rate as the towed wheel's psidot0 (far above any caster's shimmy rate): so that a value
#: in the wrong unit (km/h, deg/s) or a runaway importer is refused instead of stepped.
#: The heading and the lateral position: any finite value (a vehicle's heading grows
#: lap by lap, its position with the road).
INPUT_UNITS = {"u": "m/s", "v_y": "m/s", "r": "rad/s", "psi": "rad", "y_c": "m",
               "ydot_c": "m/s"}
INPUT_RANGES: dict[str, Range] = {
    "u": positive(SPEED_MAX),
    "v_y": Range(-SPEED_MAX, SPEED_MAX),
    "r": INITIAL_RANGES["psidot0"][1],
    "psi": Range(),
    "y_c": Range(),
    "ydot_c": Range(-SPEED_MAX, SPEED_MAX),
}


class StepRejected(ValueError):
    """A communication step that was refused; the stepper's state is unchanged."""


class _Growing:
    """A row-growable float array (amortised O(1) append)."""

    def __init__(self, width: int, cap: int = 256) -> None:
        self.a = np.zeros((cap, width))
        self.n = 0

    def append(self, row: Any) -> None:
        if self.n == self.a.shape[0]:
            self.a = np.concatenate([self.a, np.zeros_like(self.a)])
        self.a[self.n] = row
        self.n += 1

    @property
    def view(self) -> np.ndarray:
        return self.a[:self.n]

    def truncate(self, n: int) -> None:
        self.n = n


def _lagrange4(tn: np.ndarray, yn: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cubic Lagrange interpolation; tn (m, 4), yn (m, 4, w), s (m,) -> (m, w)."""
    out = np.zeros((s.size, yn.shape[2]))
    for i in range(4):
        w = np.ones(s.size)
        for j in range(4):
            if j != i:
                w *= (s - tn[:, j]) / (tn[:, i] - tn[:, j])
        out += w[:, None] * yn[:, i, :]
    return out


class _History:
    """The ``past`` object the reference models read (see the module header)."""

    def __init__(self, stepper: "TyreStepper") -> None:
        self.s = stepper
        self.steps = stepper.n_delay
        self.h = stepper.h_d
        self.t_c = 0.0

    def _times(self, lags) -> np.ndarray:
        return self.t_c - np.asarray(lags, dtype=float) * self.h

    def kin(self, lags) -> dict[str, Any]:
        st = self.s
        s = self._times(lags)
        if s.size == 1:
            return {f: np.array([x]) for f, x in zip(KIN_FIELDS, self._kin1(float(s[0])))}
        K = st.K.view
        T = st.TK.view[:, 0]
        out = np.empty((s.size, 6))
        pre = s < T[0] if T.size else np.ones(s.size, bool)
        out[pre] = st.pre_kin
        m = ~pre
        if m.any():
            sm = s[m]
            if T.size < 4:      # too few samples: hold the nearest one
                i = np.clip(np.searchsorted(T, sm) - 1, 0, T.size - 1)
                out[m] = K[i]
            else:
                i = np.clip(np.searchsorted(T, sm, side="right") - 2, 0, T.size - 4)
                idx = i[:, None] + np.arange(4)[None, :]
                out[m] = _lagrange4(T[idx], K[idx], sm)
        return {f: out[:, j] for j, f in enumerate(KIN_FIELDS)}

    def _kin1(self, s: float):
        """kin at one time s (the scalar path of ``kin``, same formulas)."""
        st = self.s
        T = st.TK.a[:st.TK.n, 0]
        n = T.size
        if n == 0 or s < T[0]:
            return st.pre_kin
        K = st.K.a
        if n < 4:
            return K[min(max(bisect.bisect_left(T, s) - 1, 0), n - 1)]
        i = min(max(bisect.bisect_right(T, s) - 2, 0), n - 4)
        t0, t1, t2, t3 = T[i], T[i + 1], T[i + 2], T[i + 3]
        w0 = (s - t1) * (s - t2) * (s - t3) / ((t0 - t1) * (t0 - t2) * (t0 - t3))
        w1 = (s - t0) * (s - t2) * (s - t3) / ((t1 - t0) * (t1 - t2) * (t1 - t3))
        w2 = (s - t0) * (s - t1) * (s - t3) / ((t2 - t0) * (t2 - t1) * (t2 - t3))
        w3 = (s - t0) * (s - t1) * (s - t2) / ((t3 - t0) * (t3 - t1) * (t3 - t2))
        return w0 * K[i] + w1 * K[i + 1] + w2 * K[i + 2] + w3 * K[i + 3]

    def _z1(self, s: float):
        st = self.s
        TB = st.TB.a[:st.TB.n, 0]
        if s <= TB[0]:
            return st.z0.copy(), np.zeros(st.nz)
        nseg = TB.size - 1
        if nseg > 0 and s <= TB[-1]:
            j = min(max(bisect.bisect_left(TB, s) - 1, 0), nseg - 1)
            t0, t1 = TB[j], TB[j + 1]
            hh = t1 - t0
            th = (s - t0) / hh
            z0, z1 = st.Z.a[j, :st.nz], st.Z.a[j + 1, :st.nz]
            d0, d1 = st.D0.a[j, :st.nz], st.D1.a[j, :st.nz]
            t2, t3 = th * th, th * th * th
            x = ((2 * t3 - 3 * t2 + 1) * z0 + (t3 - 2 * t2 + th) * hh * d0
                 + (-2 * t3 + 3 * t2) * z1 + (t3 - t2) * hh * d1)
            d = ((6 * t2 - 6 * th) / hh * z0 + (3 * t2 - 4 * th + 1) * d0
                 + (-6 * t2 + 6 * th) / hh * z1 + (3 * t2 - 2 * th) * d1)
            return x, d
        z_now, d_now = st._cur
        return z_now + (s - st._cur_t) * d_now, np.array(d_now, dtype=float)

    def z(self, lags):
        st = self.s
        s = self._times(lags)
        if s.size == 1:
            x, d = self._z1(float(s[0]))
            return x[None, :], d[None, :]
        nz = st.nz
        x = np.zeros((s.size, nz))
        d = np.zeros((s.size, nz))
        TB = st.TB.view[:, 0]
        Z = st.Z.view
        pre = s <= TB[0]
        x[pre] = st.z0
        nseg = TB.size - 1              # stored steps (segments between boundaries)
        inside = ~pre & (s <= TB[-1]) if nseg > 0 else np.zeros(s.size, bool)
        if inside.any():
            si = s[inside]
            j = np.clip(np.searchsorted(TB, si, side="left") - 1, 0, nseg - 1)
            t0, t1 = TB[j], TB[j + 1]
            hh = (t1 - t0)[:, None]
            th = ((si - t0) / (t1 - t0))[:, None]
            z0, z1 = Z[j], Z[j + 1]
            d0, d1 = st.D0.view[j], st.D1.view[j]
            h00 = 2 * th ** 3 - 3 * th ** 2 + 1
            h10 = th ** 3 - 2 * th ** 2 + th
            h01 = -2 * th ** 3 + 3 * th ** 2
            h11 = th ** 3 - th ** 2
            x[inside] = h00 * z0 + h10 * hh * d0 + h01 * z1 + h11 * hh * d1
            g00 = (6 * th ** 2 - 6 * th) / hh
            g10 = 3 * th ** 2 - 4 * th + 1
            g01 = (-6 * th ** 2 + 6 * th) / hh
            g11 = 3 * th ** 2 - 2 * th
            d[inside] = g00 * z0 + g10 * d0 + g01 * z1 + g11 * d1
        ahead = ~pre & ~inside
        if ahead.any():                 # inside the running step: extrapolate (first order)
            z_now, d_now = st._cur
            x[ahead] = z_now + (s[ahead] - st._cur_t)[:, None] * d_now
            d[ahead] = d_now
        return x, d


class TyreStepper:
    """A ``Tyre`` with its state, clock and input history (see the module header)."""

    def __init__(self, tyre: Tyre, n_delay: int = 40, t0: float = 0.0) -> None:
        self.tyre = tyre
        self.nz = tyre.n_states
        self.n_delay = int(n_delay)
        tau = tyre.delay_time(tyre.wheel.v)
        self.h_d = (tau / self.n_delay) if tau else math.inf
        self.t = float(t0)
        self.z = np.asarray(tyre.initial_state(), dtype=float).copy()
        self.z0 = self.z.copy()
        self.pre_kin = np.zeros(6)
        self.K = _Growing(6)            # held inputs of every step (midpoint samples)
        self.TK = _Growing(1)
        self.TB = _Growing(1)           # (sub)step boundaries
        self.Z = _Growing(max(self.nz, 1))
        self.D0 = _Growing(max(self.nz, 1))   # rate at the start of each segment
        self.D1 = _Growing(max(self.nz, 1))   # rate at its end (same held inputs)
        self.TB.append([self.t])
        self.Z.append(self._pad(self.z))
        self.n_steps = 0
        self._past = _History(self)
        self._cur = (self.z, np.zeros(self.nz))
        self._cur_t = self.t
        self.last = TyreOutputs(0.0, 0.0, {})

    def _pad(self, z):
        return z if self.nz else np.zeros(1)

    # -- evaluation ----------------------------------------------------------------------
    def _rates(self, t_c, z, kin: Kinematics):
        self._past.t_c = t_c
        return self.tyre.rates(t_c, z, kin, self._past)

    def outputs(self, kin: Kinematics) -> TyreOutputs:
        """Force, moment and contact data now, at the current state, for inputs ``kin``."""
        check_inputs(kin)
        if self.n_steps == 0:
            self.pre_kin[0] = kin.u
        self._cur, self._cur_t = (self.z, np.zeros(self.nz)), self.t
        with np.errstate(all="ignore"):
            _, out = self._rates(self.t, self.z, kin)
        bad = [name for name, x in (("F_y", out.F_y), ("M_z", out.M_z),
                                    ("P_slip", out.contact.get("P_slip", 0.0)))
               if not math.isfinite(float(x))]
        if bad:    # before: the NaN or inf went out through fmi2GetReal with fmi2OK
            raise StepRejected(
                f"output(s) {', '.join(bad)} not finite for the inputs "
                + ", ".join(f"{f} = {getattr(kin, f):g}" for f in KIN_FIELDS)
                + " (finite outputs need inputs of a rolling wheel's size)")
        return out

    # -- one communication step -----------------------------------------------------------
    def do_step(self, t: float, h: float, kin: Kinematics) -> TyreOutputs:
        """Advance from t to t + h with the inputs ``kin`` held (the step's midpoint values)."""
        check_inputs(kin)
        if not (math.isfinite(h) and h > 0.0):
            raise StepRejected(f"communication step h = {h!r} must be finite and > 0")
        if not math.isfinite(t) or abs(t - self.t) > 1e-9 * max(1.0, abs(self.t)) + 1e-12:
            raise StepRejected(f"doStep at t = {t!r}, but the tyre is at t = {self.t!r}")
        mark = self._mark()
        first = self.n_steps == 0
        if first:
            self.pre_kin[0] = kin.u
            # steady-rolling samples before the start, so that the cubic reaches t0
            for k in (3, 2, 1):
                self.TK.append([self.t + 0.5 * h - k * h])
                self.K.append(self.pre_kin)
        self.TK.append([self.t + 0.5 * h])
        self.K.append([getattr(kin, f) for f in KIN_FIELDS])
        try:
            nsub = 1 if not math.isfinite(self.h_d) else max(1, math.ceil(h / self.h_d - 1e-9))
            hs = h / nsub
            z, tc = self.z.copy(), self.t
            out = None
            # the sub-steps check their results (StepRejected below): numpy's overflow
            # warnings on huge finite inputs would only be noise on the importer's stderr
            with np.errstate(all="ignore"):
                for _ in range(nsub):
                    k1, _o = self._rates_cur(tc, z, kin, z)
                    k2, _o = self._rates_cur(tc + 0.5 * hs, z + 0.5 * hs * k1, kin, z, k1, tc)
                    k3, _o = self._rates_cur(tc + 0.5 * hs, z + 0.5 * hs * k2, kin, z, k1, tc)
                    k4, _o = self._rates_cur(tc + hs, z + hs * k3, kin, z, k1, tc)
                    z1 = z + (hs / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                    d1, out = self._rates_cur(tc + hs, z1, kin, z, k1, tc)
                    if not (np.all(np.isfinite(z1)) and np.all(np.isfinite(d1))
                            and math.isfinite(out.F_y) and math.isfinite(out.M_z)):
                        raise StepRejected(f"non-finite tyre state at t = {tc + hs:g} s")
                    self.D0.append(self._pad(np.asarray(k1, float)))
                    self.D1.append(self._pad(np.asarray(d1, float)))
                    tc += hs
                    self.TB.append([tc])
                    self.Z.append(self._pad(z1))
                    z = z1
        except Exception:
            self._restore(mark)
            raise
        assert out is not None           # nsub >= 1 sub-steps ran
        self.z, self.t = z, self.t + h
        self.n_steps += 1
        self.last = out
        return out

    def _rates_cur(self, t_c, z, kin, z_start, d_start=None, t_start=None):
        self._cur = (z_start, np.zeros(self.nz) if d_start is None else d_start)
        self._cur_t = t_c if t_start is None else t_start
        zdot, out = self._rates(t_c, z, kin)
        return np.asarray(zdot, dtype=float), out

    # -- transactions and FMU state ----------------------------------------------------
    def _mark(self):
        return (self.K.n, self.TK.n, self.TB.n, self.Z.n, self.D0.n, self.D1.n,
                self.pre_kin.copy())

    def _restore(self, mark) -> None:
        for g, n in zip((self.K, self.TK, self.TB, self.Z, self.D0, self.D1), mark[:6]):
            g.truncate(n)
        self.pre_kin = mark[6]

    def get_state(self) -> dict[str, Any]:
        return {"t": self.t, "n_steps": self.n_steps, "z": self.z.tolist(),
                "pre_kin": self.pre_kin.tolist(),
                "K": self.K.view.tolist(), "TK": self.TK.view.tolist(),
                "TB": self.TB.view.tolist(), "Z": self.Z.view.tolist(),
                "D0": self.D0.view.tolist(), "D1": self.D1.view.tolist(),
                "last": [self.last.F_y, self.last.M_z, dict(self.last.contact)]}

    def set_state(self, st: dict[str, Any]) -> None:
        self.t = float(st["t"])
        self.n_steps = int(st["n_steps"])
        self.z = np.asarray(st["z"], dtype=float).reshape(self.nz)
        self.pre_kin = np.asarray(st["pre_kin"], dtype=float)
        for name in ("K", "TK", "TB", "Z", "D0", "D1"):
            g = getattr(self, name)
            rows = np.asarray(st[name], dtype=float).reshape(-1, g.a.shape[1])
            g.a = np.zeros((max(256, 2 * rows.shape[0]), g.a.shape[1]))
            g.a[:rows.shape[0]] = rows
            g.n = rows.shape[0]
        F, M, c = st["last"]
        self.last = TyreOutputs(float(F), float(M), {k: float(v) for k, v in c.items()})


def check_inputs(kin: Kinematics) -> None:
    """Reject inputs no reference model can take: non-finite, or outside INPUT_RANGES
    (u > 0: a wheel rolling forward), with a StepRejected naming the input and its range."""
    for f in KIN_FIELDS:
        try:
            check_number("input", f, f"{f} [{INPUT_UNITS[f]}]", getattr(kin, f),
                         INPUT_RANGES[f])
        except ParameterError as exc:
            if f == "u" and math.isfinite(kin.u) and kin.u <= 0.0:
                raise StepRejected(f"{exc} (the reference tyre models need a wheel rolling "
                                   f"forward)") from None
            raise StepRejected(str(exc)) from None


def make_stepper(values: dict[str, Any], t0: float = 0.0) -> TyreStepper:
    """A stepper from FMU-style parameter values (validated in ``towedwheel.params``).

    ``values``: 'model', 'n_delay', the TYRE_WHEEL_FIELDS and the TyreModelParams fields;
    missing ones take their defaults.
    """
    import dataclasses

    from . import MODELS

    opts = TyreFmuOptions(**{k: values[k] for k in ("model", "n_delay") if k in values})
    wheel = TowedWheelParams(**{k: values[k] for k in TYRE_WHEEL_FIELDS if k in values})
    extra = TyreModelParams(**{f.name: values[f.name] for f in dataclasses.fields(TyreModelParams)
                               if f.name in values})
    tyre = MODELS[opts.model](wheel, extra)   # applicability checks raise ParameterError
    if not isinstance(tyre, Tyre):  # pragma: no cover
        raise ParameterError(f"model {opts.model!r} is not a tyre")
    return TyreStepper(tyre, int(opts.n_delay), t0)
