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
  the candidate speeds are every V at which a root lies on the imaginary axis (Hopf:
  the D-subdivision in omega up to the root radius; static: lambda = 0), so narrow
  windows are not missed (``crossing_candidates``);
- ``count_grid``: certified counts on a (V, L) grid (map-like ``mapper`` for processes).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable

import numpy as np
from numpy.polynomial import polynomial as P

from ..linear import roots as lroots
from ..linear.dsubdivision import scan_crossings
from ..linear.roots import RootOnContourError
from ..numeric import NumOrArray
from ..params import DimensionlessParams
from . import brush as _brush
from . import pacejka_relaxation as _pr
from . import straight_tangent as _st
from . import tmeasy as _tm
from . import von_schlippe as _vs
from .charfun import Characteristic, LinearResult, QuasiPolynomial, StringCharacteristic
from .params import TyreModelParams

__all__ = ["POINT_MODELS", "DELAY_MODELS", "characteristic", "n_unstable", "rightmost",
           "hopf_closed_form", "undamped_boundary_L", "hopf_dsubdivision",
           "stability_changes_along_V", "crossing_candidates", "count_grid"]

POINT_MODELS = ("straight_tangent", "pacejka_relaxation", "tmeasy")
DELAY_MODELS = ("stretched_string", "brush", "brush_matched", "von_schlippe")


def _brush_kappa(model: str, S: float) -> float:
    return _brush.matched_kappa(S) if model == "brush_matched" else 1.0


def _parts(model: str,
           extra: TyreModelParams | None = None) -> Callable[[float, float, float, float, float], tuple[np.ndarray, np.ndarray]]:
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


def characteristic(model: str, V: float, L: float, S: float, z: float, B: float,
                   extra: TyreModelParams | None = None) -> Characteristic:
    """The characteristic function of the caster wheel with ``model`` at (V, L, Sigma, zeta, B)."""
    if model == "stretched_string":
        return StringCharacteristic(DimensionlessParams(V=V, L=L, Sigma=S, zeta=z, B=B))
    if model in ("brush", "brush_matched"):
        return StringCharacteristic(DimensionlessParams(
            **_brush.brush_point_raw(V, L, S, z, B, _brush_kappa(model, S))))
    return QuasiPolynomial(*_parts(model, extra)(V, L, S, z, B))


def n_unstable(model: str, V: float, L: float, S: float, z: float, B: float,
               extra: TyreModelParams | None = None) -> int:
    return int(characteristic(model, V, L, S, z, B, extra).count_right_of(0.0))


def rightmost(model: str, V: float, L: float, S: float, z: float, B: float,
              extra: TyreModelParams | None = None) -> LinearResult:
    res: LinearResult = characteristic(model, V, L, S, z, B, extra).analyse()
    return res


def undamped_boundary_L(Sigma: float) -> float:
    """Closed form: for zeta = 0 the single-point models' Hopf boundary is L = 1 + Sigma."""
    return 1.0 + Sigma


def _V_polys(model: str, L: float, S: float, z: float, B: float,
             extra: TyreModelParams | None = None,
             deg: int = 4) -> list[np.ndarray]:
    """a_j(V) as polynomials in V (exact fit: the a_j have degree <= 3 in V)."""
    Vs = np.linspace(0.0, 2.0, 2 * deg + 1)
    parts = _parts(model, extra)
    A = np.zeros((Vs.size, 4))
    for i, V in enumerate(Vs):
        p, _ = parts(V, L, S, z, B)
        A[i, :p.size] = p
    return [P.polyfit(Vs, A[:, j], deg) for j in range(4)]


def hopf_closed_form(model: str, L: float, S: float, z: float, B: float,
                     extra: TyreModelParams | None = None, V_max: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """(V, omega) of the Hopf points at fixed L of a single-point model (Routh-Hurwitz).

    The characteristic polynomial a3 lambda^3 + a2 lambda^2 + a1 lambda + a0 has a pair
    +-i omega iff a1 a2 = a0 a3 and omega^2 = a1/a3 > 0.  Returns empty arrays when the
    condition holds for no V > 0 (or for all V: the undamped line L = 1 + Sigma).
    """
    a0, a1, a2, a3 = _V_polys(model, L, S, z, B, extra)
    h: np.ndarray = P.polysub(P.polymul(a1, a2), P.polymul(a0, a3))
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
                      omega_max: float = 8 * math.pi, n_omega: int = 4000
                      ) -> tuple[np.ndarray, np.ndarray]:
    """(V, omega) of the Hopf points at fixed L for the delay models (D(i w) quadratic in V)."""
    om = np.linspace(omega_max / n_omega, omega_max, n_omega)[None, :]
    if model == "stretched_string":
        from ..linear.dsubdivision import hopf_points_along_omega
        w, V = hopf_points_along_omega(L, S, z, B, omega_max=omega_max, n_omega=n_omega)
        return V, w
    if model in ("brush", "brush_matched"):
        from ..linear.dsubdivision import hopf_points_along_omega
        # zeta_b and V_b / V do not depend on V: the brush's Hopf points map linearly
        bp = _brush.brush_point_raw(1.0, L, S, z, B, _brush_kappa(model, S))
        w, Vb = hopf_points_along_omega(L, 0.0, bp["zeta"], bp["B"], omega_max=omega_max,
                                        n_omega=n_omega)
        return Vb / bp["V"], w
    parts = _parts(model)
    pr = [parts(Vx, L, S, z, B) for Vx in (-1.0, 0.0, 1.0)]

    def fun(xw: NumOrArray, fixed: tuple[Any, ...] | None
            ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
        lam = 1j * np.asarray(xw, dtype=float)
        E = np.exp(-lam)
        f = [P.polyval(lam, p) + P.polyval(lam, r) * E for p, r in pr]
        c = f[1]
        a = 0.5 * (f[2] + f[0]) - c
        b = 0.5 * (f[2] - f[0])
        return a, b, c

    xs, Vs, _ = scan_crossings(fun, om, None)
    w = np.concatenate(xs) if xs else np.zeros(0)
    V = np.concatenate(Vs) if Vs else np.zeros(0)
    o = np.argsort(V)
    return V[o], w[o]


def _safe_count(model: str, V: float, L: float, S: float, z: float, B: float,
                extra: TyreModelParams | None = None) -> int:
    try:
        return n_unstable(model, V, L, S, z, B, extra)
    except RootOnContourError:
        return -1


def _radius0(model: str, V: float, L: float, S: float, z: float, B: float,
             extra: TyreModelParams | None) -> float:
    """Root radius: no root with Re >= 0 and |lambda| >= R at V."""
    ch = characteristic(model, V, L, S, z, B, extra)
    if isinstance(ch, StringCharacteristic):
        return lroots.root_radius(ch.d, 0.0)
    if ch.is_polynomial:
        return float(np.max(np.abs(ch.eigenvalues()))) * 1.01 + 1e-3
    return float(ch.radius(0.0))


def crossing_candidates(model: str, L: float, S: float, z: float, B: float,
                        V_lo: float, V_hi: float, extra: TyreModelParams | None = None,
                        d_omega: float = 2e-3) -> np.ndarray:
    """Every V in [V_lo, V_hi] at which a characteristic root lies on the imaginary axis.

    Hopf points: the single-point models' Routh-Hurwitz condition in closed form; the
    delay models' D-subdivision (D(i omega) = 0 solved for V at each omega) over
    omega in (0, omega_max], omega_max the largest root radius for Re >= 0 over the V
    range (no root with Re >= 0 lies beyond it), with spacing ``d_omega``.  A window of
    relative width eps in V opens at a fold of a D-subdivision curve V(omega), where its
    two ends lie ~sqrt(eps) apart in omega: the scan in omega resolves windows far
    narrower than its spacing.  Static points: lambda = 0 is a root (D(0) = 0, quadratic
    in V).
    """
    if model in POINT_MODELS:
        Vh, _ = hopf_closed_form(model, L, S, z, B, extra, V_max=V_hi)
    else:
        Vs = np.geomspace(V_lo, V_hi, 24)
        om_max = 1.1 * max(_radius0(model, float(V), L, S, z, B, extra) for V in Vs)
        Vh, _ = hopf_dsubdivision(model, L, S, z, B, omega_max=om_max,
                                  n_omega=int(math.ceil(om_max / d_omega)))
    # lambda = 0 is a root where the characteristic function at 0, a quadratic in V, is 0
    Vq = np.array([V_lo, 0.5 * (V_lo + V_hi), V_hi])
    c = np.polyfit(Vq, [_value_at_zero(characteristic(model, float(Vx), L, S, z, B, extra))
                        for Vx in Vq], 2)
    r0 = np.roots(c) if np.any(c != 0) else np.zeros(0)
    r0 = r0[np.abs(r0.imag) < 1e-12 * (1 + np.abs(r0))].real
    V = np.concatenate([np.asarray(Vh, dtype=float), r0])
    return np.unique(V[(V >= V_lo) & (V <= V_hi)])


def _value_at_zero(ch: Characteristic) -> float:
    """The characteristic function at lambda = 0 (eq. (15) for the string and brush)."""
    if isinstance(ch, StringCharacteristic):
        from ..linear.charfun import D0
        return float(D0(ch.d))
    return float(ch.p[0] + ch.r[0])


def stability_changes_along_V(model: str, L: float, S: float, z: float, B: float, *,
                              V_grid: Any = None, extra: TyreModelParams | None = None,
                              rtol: float = 1e-7) -> list[dict[str, Any]]:
    """Stability boundaries along V at fixed L: [{'V', 'omega', 'from', 'to'}].

    The range is [V_grid[0], V_grid[-1]] (default (0.004, 1.2)).  Certified counts on
    the grid and between every pair of consecutive ``crossing_candidates`` (the speeds
    at which a root is on the imaginary axis) classify each interval; each switch
    between 0 and > 0 is refined by bisection on the count to relative width ``rtol``.
    omega is the imaginary part of the rightmost root at the boundary (0: a real root
    crosses).  A count can change only at a candidate, so no window is missed because
    of the grid's spacing.
    """
    if V_grid is None:
        V_grid = np.linspace(0.004, 1.2, 300)
    V_grid = np.asarray(V_grid, dtype=float)
    V_lo, V_hi = float(V_grid[0]), float(V_grid[-1])
    cand = crossing_candidates(model, L, S, z, B, V_lo, V_hi, extra)
    # sample points: the grid, and the midpoints between consecutive candidates (plus
    # points just beside each candidate, so two candidates closer than the grid
    # spacing each get their own interval)
    pts = [V_grid]
    if cand.size:
        edges = np.concatenate([[V_lo], cand, [V_hi]])
        pts.append(0.5 * (edges[:-1] + edges[1:]))
        eps = 1e-6 * cand
        pts += [cand - eps, cand + eps]
    Vs = np.unique(np.clip(np.concatenate(pts), V_lo, V_hi))
    counts = [_safe_count(model, float(V), L, S, z, B, extra) for V in Vs]
    # consecutive certified counts: a point whose count is not certified (-1, a root
    # within the contour's tolerance of the axis: beside a candidate) is passed over, not
    # a break in the line (before the twenty-first session a change with such a point
    # on one side of its candidate was never compared, so it was missed)
    cert = [(float(V), c) for V, c in zip(Vs, counts) if c >= 0]
    out = []
    for (V0, c0), (V1, c1) in zip(cert, cert[1:]):
        if (c0 == 0) == (c1 == 0):
            continue
        out.append(_bisect_change(model, L, S, z, B, extra, V0, V1, c0, c1, rtol))
    return out


def _bisect_change(model: str, L: float, S: float, z: float, B: float,
                   extra: TyreModelParams | None, lo: float, hi: float, c0: int, c1: int,
                   rtol: float) -> dict[str, Any]:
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
    entry: dict[str, Any] = {"V": Vc, "from": int(c0), "to": int(c1)}
    # the crossing root's frequency, from the unstable end of the final bracket (its root
    # lies within rtol of the axis, on the side where the count is certified > 0)
    V_unst = hi if s_lo else lo
    try:
        entry["omega"] = float(abs(rightmost(model, V_unst, L, S, z, B, extra)
                                   .rightmost.imag))
    except (RootOnContourError, RuntimeError) as exc:
        # the root is within rounding of the axis even there: the crossing speed stands,
        # its frequency is not known; say why
        entry["omega"] = float("nan")
        entry["omega_missing"] = f"{type(exc).__name__}: {exc}"
    return entry


def _count_task(args: tuple[Any, ...]) -> int:
    model, V, L, S, z, B = args[:6]
    extra = args[6] if len(args) > 6 else None
    return _safe_count(model, V, L, S, z, B, extra)


def count_grid(model: str, V: Iterable[float], L: Iterable[float], S: float, z: float,
               B: float, mapper: Callable[[Callable[[Any], int], list[Any]], Iterable[int]]
               | None = None, extra: TyreModelParams | None = None) -> np.ndarray:
    """Certified counts, shape (len(L), len(V)); -1 where a root sits on the axis."""
    V = list(V)
    L = list(L)
    tasks = [(model, float(v), float(l), S, z, B, extra) for l in L for v in V]
    m = map if mapper is None else mapper
    return np.array(list(m(_count_task, tasks)), dtype=int).reshape(len(L), len(V))
