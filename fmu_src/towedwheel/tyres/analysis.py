"""Linear stability of the caster wheel with each reference tyre, in the (V, L) plane.

- ``characteristic(model, V, L, Sigma, zeta, B)``: the model's characteristic function
  (``charfun`` interface) at a dimensionless point;
- ``n_unstable`` / ``rightmost``: certified count of unstable roots / rightmost root;
- ``hopf_closed_form``: Hopf points of the single-point models at fixed L from the
  Routh-Hurwitz condition of their cubic a3 l^3 + a2 l^2 + a1 l + a0 (a_j polynomials in
  V): a1 a2 - a0 a3 = 0 with omega^2 = a1/a3 > 0; undamped it degenerates to the line
  L = 1 + Sigma for every V (``undamped_boundary_L``);
- ``hopf_dsubdivision``: Hopf points at fixed L of the delay models (D(i omega) quadratic
  in V: the D-subdivision scan of ``towedwheel.linear.dsubdivision``);
- ``stability_changes_along_V``: V at which the certified count switches between 0 and
  > 0 along a line of fixed L (sweep + bisection on the count), with the frequency of
  the crossing root;
- ``count_grid``: certified counts on a (V, L) grid (map-like ``mapper`` for processes).
"""

from __future__ import annotations

import math
from typing import Callable, Iterable

import numpy as np
from numpy.polynomial import polynomial as P

from ..linear import roots as lroots
from ..linear.dsubdivision import _scan
from ..linear.roots import RootOnContourError
from ..params import DimensionlessParams, TyreModelParams
from . import brush as _brush
from . import pacejka_relaxation as _pr
from . import straight_tangent as _st
from . import tmeasy as _tm
from . import von_schlippe as _vs
from .charfun import LinearResult, QuasiPolynomial, StringCharacteristic

__all__ = ["POINT_MODELS", "DELAY_MODELS", "characteristic", "n_unstable", "rightmost",
           "hopf_closed_form", "undamped_boundary_L", "hopf_dsubdivision",
           "stability_changes_along_V", "count_grid"]

POINT_MODELS = ("straight_tangent", "pacejka_relaxation", "tmeasy")
DELAY_MODELS = ("stretched_string", "brush", "von_schlippe")


def _parts(model: str, extra: TyreModelParams | None = None) -> Callable:
    if model == "straight_tangent":
        return _st.char_parts
    if model == "pacejka_relaxation":
        return _pr.char_parts
    if model == "von_schlippe":
        return _vs.char_parts
    if model == "tmeasy":
        n0 = (extra or TyreModelParams()).tm_n0_rel
        return lambda V, L, S, z, B: _tm.char_parts(V, L, S, z, B, n0)
    raise KeyError(model)


def characteristic(model: str, V, L, S, z, B, extra=None):
    """The characteristic function of the caster wheel with ``model`` at (V, L, Sigma, zeta, B)."""
    if model == "stretched_string":
        return StringCharacteristic(DimensionlessParams(V=V, L=L, Sigma=S, zeta=z, B=B))
    if model == "brush":
        return StringCharacteristic(DimensionlessParams(**_brush.brush_point_raw(V, L, S, z, B)))
    return QuasiPolynomial(*_parts(model, extra)(V, L, S, z, B))


def n_unstable(model: str, V, L, S, z, B, extra=None) -> int:
    return characteristic(model, V, L, S, z, B, extra).count_right_of(0.0)


def rightmost(model: str, V, L, S, z, B, extra=None) -> LinearResult:
    return characteristic(model, V, L, S, z, B, extra).analyse()


def undamped_boundary_L(Sigma: float) -> float:
    """Closed form: for zeta = 0 the single-point models' Hopf boundary is L = 1 + Sigma."""
    return 1.0 + Sigma


def _V_polys(model, L, S, z, B, extra=None, deg: int = 4):
    """a_j(V) as polynomials in V (exact fit: the a_j have degree <= 3 in V)."""
    Vs = np.linspace(0.0, 2.0, 2 * deg + 1)
    parts = _parts(model, extra)
    A = np.zeros((Vs.size, 4))
    for i, V in enumerate(Vs):
        p, _ = parts(V, L, S, z, B)
        A[i, :p.size] = p
    return [P.polyfit(Vs, A[:, j], deg) for j in range(4)]


def hopf_closed_form(model: str, L: float, S: float, z: float, B: float, extra=None,
                     V_max: float = 10.0):
    """(V, omega) of the Hopf points at fixed L of a single-point model (Routh-Hurwitz).

    The characteristic polynomial a3 lambda^3 + a2 lambda^2 + a1 lambda + a0 has a pair
    +-i omega iff a1 a2 = a0 a3 and omega^2 = a1/a3 > 0.  Returns empty arrays when the
    condition holds for no V > 0 (or for all V: the undamped line L = 1 + Sigma).
    """
    a0, a1, a2, a3 = _V_polys(model, L, S, z, B, extra)
    h = P.polysub(P.polymul(a1, a2), P.polymul(a0, a3))
    scale = max(np.max(np.abs(P.polymul(a1, a2))), np.max(np.abs(P.polymul(a0, a3))), 1e-300)
    h = np.where(np.abs(h) < 1e-11 * scale, 0.0, h)
    h = np.trim_zeros(h, "b")
    if h.size <= 1:
        return np.zeros(0), np.zeros(0)
    r = P.polyroots(h)
    r = r[(np.abs(r.imag) < 1e-9 * (1 + np.abs(r))) & (r.real > 1e-9)].real
    r = r[r <= V_max]
    w2 = P.polyval(r, a1) / P.polyval(r, a3)
    keep = w2 > 0
    return np.sort(r[keep]), np.sqrt(w2[keep])[np.argsort(r[keep])]


def hopf_dsubdivision(model: str, L: float, S: float, z: float, B: float, *,
                      omega_max: float = 8 * math.pi, n_omega: int = 4000):
    """(V, omega) of the Hopf points at fixed L for the delay models (D(i w) quadratic in V)."""
    om = np.linspace(omega_max / n_omega, omega_max, n_omega)[None, :]
    if model == "stretched_string":
        from ..linear.dsubdivision import hopf_points_along_omega
        w, V = hopf_points_along_omega(L, S, z, B, omega_max=omega_max, n_omega=n_omega)
        return V, w
    if model == "brush":
        from ..linear.dsubdivision import hopf_points_along_omega
        bp = _brush.brush_point_raw(1.0, L, S, z, B)
        w, Vb = hopf_points_along_omega(L, 0.0, bp["zeta"], B, omega_max=omega_max,
                                        n_omega=n_omega)
        return Vb / bp["V"], w
    parts = _parts(model)
    pr = [parts(Vx, L, S, z, B) for Vx in (-1.0, 0.0, 1.0)]

    def fun(xw, fixed):
        lam = 1j * np.asarray(xw, dtype=float)
        E = np.exp(-lam)
        f = [P.polyval(lam, p) + P.polyval(lam, r) * E for p, r in pr]
        c = f[1]
        a = 0.5 * (f[2] + f[0]) - c
        b = 0.5 * (f[2] - f[0])
        return a, b, c

    xs, Vs, _ = _scan(fun, om, None)
    w = np.concatenate(xs) if xs else np.zeros(0)
    V = np.concatenate(Vs) if Vs else np.zeros(0)
    o = np.argsort(V)
    return V[o], w[o]


def _safe_count(model, V, L, S, z, B, extra=None) -> int:
    try:
        return n_unstable(model, V, L, S, z, B, extra)
    except RootOnContourError:
        return -1


def stability_changes_along_V(model: str, L: float, S: float, z: float, B: float, *,
                              V_grid=None, extra=None, rtol: float = 1e-7) -> list[dict]:
    """Stability boundaries along V at fixed L: [{'V', 'omega', 'from', 'to'}].

    Certified counts on ``V_grid`` (default 300 points in (0, 1.2]); each switch between
    0 and > 0 refined by bisection on the count to relative width ``rtol``; omega is the
    imaginary part of the rightmost root at the boundary (0: a real root crosses).
    """
    if V_grid is None:
        V_grid = np.linspace(0.004, 1.2, 300)
    counts = [_safe_count(model, float(V), L, S, z, B, extra) for V in V_grid]
    out = []
    for i in range(len(V_grid) - 1):
        c0, c1 = counts[i], counts[i + 1]
        if c0 < 0 or c1 < 0 or (c0 == 0) == (c1 == 0):
            continue
        lo, hi = float(V_grid[i]), float(V_grid[i + 1])
        s_lo = c0 == 0
        while hi - lo > rtol * hi:
            mid = 0.5 * (lo + hi)
            cm = _safe_count(model, mid, L, S, z, B, extra)
            if cm < 0:
                break
            if (cm == 0) == s_lo:
                lo = mid
            else:
                hi = mid
        Vc = 0.5 * (lo + hi)
        entry = {"V": Vc, "from": int(c0), "to": int(c1)}
        try:
            entry["omega"] = float(abs(rightmost(model, Vc, L, S, z, B, extra).rightmost.imag))
        except RootOnContourError as exc:
            # the bisection ended within rounding of the boundary root itself: the
            # crossing speed stands, its frequency is not known; say why
            entry["omega"] = float("nan")
            entry["omega_missing"] = f"RootOnContourError: {exc}"
        out.append(entry)
    return out


def _count_task(args) -> int:
    model, V, L, S, z, B = args[:6]
    extra = args[6] if len(args) > 6 else None
    return _safe_count(model, V, L, S, z, B, extra)


def count_grid(model: str, V: Iterable[float], L: Iterable[float], S: float, z: float,
               B: float, mapper=None, extra=None) -> np.ndarray:
    """Certified counts, shape (len(L), len(V)); -1 where a root sits on the axis."""
    V = list(V)
    L = list(L)
    tasks = [(model, float(v), float(l), S, z, B, extra) for l in L for v in V]
    m = map if mapper is None else mapper
    return np.array(list(m(_count_task, tasks)), dtype=int).reshape(len(L), len(V))
