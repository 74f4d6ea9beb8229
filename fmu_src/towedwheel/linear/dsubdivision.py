"""D-subdivision: stability boundaries of the stationary rolling in parameter planes.

Reference: section 3 of the micro-shimmy paper; Figs. 2-4 and 8a.

Hopf boundaries.  On a Hopf boundary D(i omega) = 0 for some omega > 0.  With the damping
*ratio* zeta held fixed, eq. (14) is a quadratic in V,

    D(i omega) = a(omega) V^2 + b(omega, L) V + c(omega, L),
    a = Sigma lambda^3 + 2 lambda^2,
    b = zeta (2 Sigma lambda^2 + 4 lambda - 4 L (Sigma+1)(Sigma lambda + 2)/N_B
              - 2 (L-1-Sigma)/N_B (lambda A - 2((1+L+Sigma)E + (1+Sigma-L)))),
    c = Sigma lambda + 2 - kappa (A + g),            lambda = i omega,

so the boundary is where one of the two roots V of this quadratic is real and positive.
We scan one coordinate (L at fixed omega, or omega at fixed L), bracket the sign changes
of Im V on each root branch, refine them by bisection and keep only brackets that
converge to a real V (a jump between branches converges to a non-real V and is
dropped).  Scanning both ways catches boundaries of every slope (L = 1 + Sigma is
horizontal, the long-caster asymptotes are vertical).

Saddle-node boundary.  D(0) = 0, eq. (15), solved for L at each V (a quartic in L after
multiplying by N N_B; only the real roots are kept and checked in (15)).

Dimensional chart.  In the (v, l) plane of a fixed rig (Fig. 8a) omega_n, zeta and L
depend on l and V = v/(2 a omega_n(l)); the same scan is done at each l.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..numeric import NumOrArray
from ..errors import ParameterError
from ..fields import Range, check_number, field_map
from ..params import (SPEED_MAX, DimensionlessParams, TowedWheelParams, stiffness_integral,
                      stiffness_integral_dimless)
from .charfun import D_limit_L_inf, phi

__all__ = ["VCR_SIGMA_MIN", "VCR_MAX_POINTS", "OMEGA_MAX_RANGE", "SCAN_RANGE", "vcr_sigmas", "hopf_abc", "HopfPoints", "hopf_points_VL", "hopf_points_along_omega",
           "saddle_node_L", "long_caster_asymptotes", "vcr_first_island",
           "hopf_points_vl", "dimensionless_along_l"]

# -- the arguments' ranges ------------------------------------------------------------------
# probe22a: these functions computed on whatever came: Sigma = -1 gave Hopf points,
# zeta = nan and omega_max = -1 an empty or a negative-frequency list, n_omega = 0 a
# ZeroDivisionError, V = nan a LinAlgError, a reversed l_range points; each argument is
# now checked against its one range (the fields of DimensionlessParams, TowedWheelParams).

#: the largest dimensionless frequency scanned for Hopf boundaries (``charts`` too; the
#: presets scan up to 40 pi)
OMEGA_MAX_RANGE = Range(0.0, 1e4, lo_open=True)
#: the samples of a scan (n_omega, n_L, n_l, n): the defaults are 500 to 8000, the tyre
#: benchmark's 1-D scans up to ~1.5e5
SCAN_RANGE = Range(2, 10_000_000)


def _check_point(**values: float) -> None:
    """Sigma, zeta, B (and L) in the ranges of DimensionlessParams' fields."""
    fm = field_map(DimensionlessParams)
    for name, v in values.items():
        md = fm[name].metadata
        check_number("parameter", name, f"{name} ({md['description']})", v, md["range"])


def _check_scan(omega_max: float, rng: Range = OMEGA_MAX_RANGE, **counts: int) -> None:
    check_number("value", "omega_max", "the largest dimensionless frequency scanned",
                 omega_max, rng)
    for name, n in counts.items():
        if (isinstance(n, bool) or not isinstance(n, (int, np.integer))
                or not SCAN_RANGE.contains(float(n))):
            raise ParameterError(f"value '{name}' = {n!r} is out of range: the number of "
                                 f"samples of the scan must be an integer in {SCAN_RANGE}")


def _check_base(base: object) -> None:
    if not isinstance(base, TowedWheelParams):
        raise ParameterError(f"base = {base!r:.60} is not a TowedWheelParams: "
                             f"load_params(path) reads a parameter file")


def _check_l(values: Any, name: str = "l") -> None:
    rng = field_map(TowedWheelParams)["l"].metadata["range"]
    for v in np.atleast_1d(np.asarray(values, dtype=object)).ravel():
        check_number("parameter", name, "the caster length l, m", v, rng)



def hopf_abc(omega: NumOrArray, L: NumOrArray, Sigma: NumOrArray, zeta: NumOrArray,
             B: NumOrArray
             ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
    """(a, b, c) with D(i omega) = a V^2 + b V + c; all arguments broadcast."""
    omega = np.asarray(omega, dtype=float)
    L = np.asarray(L, dtype=float)
    lam = 1j * omega
    S = np.asarray(Sigma, dtype=float)
    z = np.asarray(zeta, dtype=float)
    B = np.asarray(B, dtype=float)
    N = stiffness_integral_dimless(L, S)
    NB = N + B
    E = np.exp(-lam)
    p1, p2 = phi(-lam, 2)
    sp = 1.0 + L + S
    sm = L - 1.0 - S
    A = S * (sp * E + sm)
    g = 2.0 * (L + 1.0) * p1 - 4.0 * p2
    a = S * lam ** 3 + 2.0 * lam ** 2
    b = z * (2.0 * S * lam ** 2 + 4.0 * lam - 4.0 * L * (S + 1.0) * (S * lam + 2.0) / NB
             - 2.0 * sm / NB * (lam * A - 2.0 * (sp * E + (1.0 + S - L))))
    c = S * lam + 2.0 - sm / N * (A + g)
    a = np.broadcast_to(a, np.broadcast(a, b, c).shape)
    return a, b, c


def _V_roots(a: NumOrArray, b: NumOrArray, c: NumOrArray) -> tuple[NumOrArray, NumOrArray]:
    """The two roots of a V^2 + b V + c (b may be 0)."""
    disc = np.sqrt(b * b - 4.0 * a * c)
    return (-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)


@dataclass
class HopfPoints:
    """Points on Hopf boundaries: omega (dimensionless), V and L (or v, l)."""

    omega: np.ndarray
    V: np.ndarray
    L: np.ndarray

    def __len__(self) -> int:
        return self.omega.size

    @staticmethod
    def concat(items: list[HopfPoints]) -> HopfPoints:
        items = [h for h in items if len(h)]
        if not items:
            return HopfPoints(np.zeros(0), np.zeros(0), np.zeros(0))
        return HopfPoints(np.concatenate([h.omega for h in items]),
                          np.concatenate([h.V for h in items]),
                          np.concatenate([h.L for h in items]))


def scan_crossings(fun: Callable[[NumOrArray, tuple[Any, ...] | None], tuple[NumOrArray, NumOrArray, NumOrArray]],
                   x: np.ndarray, other_shape_args: Any, iters: int = 48,
                   tol_im: float = 1e-7
                   ) -> tuple[list[np.ndarray], list[np.ndarray], list[tuple[np.ndarray, ...]]]:
    """Brackets of Im V = 0 along the last axis of ``x``; ``fun(x, idx) -> (a, b, c)``.

    ``fun`` gets the scan coordinate and the index arrays of the other axes (so that it
    can pick the matching fixed coordinates).  Returns (x*, V*, index tuple of the fixed
    axes) for every validated crossing.
    """
    a, b, c = fun(x, None)
    out_x: list[np.ndarray] = []
    out_V: list[np.ndarray] = []
    out_idx: list[tuple[np.ndarray, ...]] = []
    for branch in (0, 1):
        Vb = _V_roots(a, b, c)[branch]
        im = Vb.imag
        sgn = np.sign(im)
        cross = (sgn[..., :-1] * sgn[..., 1:] < 0) & (Vb.real[..., :-1] > 0) & (
            Vb.real[..., 1:] > 0)
        # exact zeros on the grid
        zero = (im[..., :-1] == 0) & (Vb.real[..., :-1] > 0)
        idx = np.nonzero(cross | zero)
        if idx[0].size == 0:
            continue
        lo = x[idx]
        hi = x[idx[:-1] + (idx[-1] + 1,)]
        flo = im[idx]
        fixed = idx[:-1]
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            am, bm, cm = fun(mid, fixed)
            fm = _V_roots(am, bm, cm)[branch].imag
            left = np.sign(fm) == np.sign(flo)
            lo = np.where(left, mid, lo)
            flo = np.where(left, fm, flo)
            hi = np.where(left, hi, mid)
        xs = 0.5 * (lo + hi)
        am, bm, cm = fun(xs, fixed)
        Vs = _V_roots(am, bm, cm)[branch]
        ok = (np.abs(Vs.imag) < tol_im * (1.0 + np.abs(Vs))) & (Vs.real > 0)
        out_x.append(xs[ok])
        out_V.append(Vs.real[ok])
        out_idx.append(tuple(f[ok] for f in fixed))
    return out_x, out_V, out_idx


def L_to_u(L: NumOrArray, L_log: float) -> NumOrArray:
    """Chart coordinate: linear up to L_log, logarithmic above (C1 at L_log)."""
    L = np.asarray(L, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(L <= L_log, L, L_log * (1.0 + np.log(np.maximum(L, L_log) / L_log)))


def u_to_L(u: NumOrArray, L_log: float) -> NumOrArray:
    u = np.asarray(u, dtype=float)
    return np.where(u <= L_log, u, L_log * np.exp(u / L_log - 1.0))


def hopf_points_VL(Sigma: float, zeta: float, B: float, *, omega_max: float = 8 * math.pi,
                   L_range: tuple[float, float] = (-2.0, 100.0), V_max: float = 1.0,
                   L_log: float = 5.0,
                   n_omega: int = 1600, n_L: int = 700) -> HopfPoints:
    """Hopf boundary points in the (V, L) plane for fixed Sigma, zeta, B.

    Two scans: L at each of ``n_omega`` frequencies in (0, omega_max], and omega at each
    of ``n_L`` caster lengths (grid uniform in the chart coordinate: linear below
    ``L_log``, logarithmic above).
    """
    _check_point(Sigma=Sigma, zeta=zeta, B=B, L=L_range[0])
    _check_point(L=L_range[1])
    if not L_range[1] > L_range[0]:
        raise ParameterError(f"values 'L_range' = {tuple(L_range)!r}: L_max must be "
                             f"larger than L_min")
    _check_point(V=V_max)
    check_number("value", "L_log", "the L above which the axis is logarithmic", L_log,
                 Range(0.0, 1e6, lo_open=True))
    _check_scan(omega_max, n_omega=n_omega, n_L=n_L)
    omegas = np.linspace(omega_max / n_omega, omega_max, n_omega)
    u = np.linspace(L_to_u(L_range[0], L_log), L_to_u(L_range[1], L_log), n_L)
    Ls = u_to_L(u, L_log)

    def f_L(xL: NumOrArray, fixed: tuple[Any, ...] | None
            ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:  # L at fixed omega
        w = omegas[:, None] if fixed is None else omegas[fixed[0]]
        return hopf_abc(w, xL, Sigma, zeta, B)

    XL = np.broadcast_to(Ls[None, :], (n_omega, n_L)).copy()
    xs, Vs, idx = scan_crossings(f_L, XL, None)
    pts = [HopfPoints(omegas[i[0]], V, x) for x, V, i in zip(xs, Vs, idx)]

    # scan omega at fixed L (axis 0 = L); a finer omega grid
    om2 = np.linspace(omega_max / (2 * n_omega), omega_max, 2 * n_omega)

    def f_w(xw: NumOrArray, fixed: tuple[Any, ...] | None
            ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
        Lf = Ls[:, None] if fixed is None else Ls[fixed[0]]
        return hopf_abc(xw, Lf, Sigma, zeta, B)

    XW = np.broadcast_to(om2[None, :], (n_L, om2.size)).copy()
    xs, Vs, idx = scan_crossings(f_w, XW, None)
    pts += [HopfPoints(x, V, Ls[i[0]]) for x, V, i in zip(xs, Vs, idx)]
    h = HopfPoints.concat(pts)
    keep = (h.V <= V_max) & (h.L >= L_range[0]) & (h.L <= L_range[1])
    return HopfPoints(h.omega[keep], h.V[keep], h.L[keep])


def hopf_points_along_omega(L: float, Sigma: float, zeta: float, B: float, *,
                            omega_max: float = 60.0, n_omega: int = 6000) -> tuple[Any, ...]:
    """(omega, V) of all Hopf crossings at fixed L, Sigma, zeta, B (omega in (0, omega_max])."""
    _check_point(L=L, Sigma=Sigma, zeta=zeta, B=B)
    # the tyre benchmark scans up to its root radius, 1.1/V and more: any finite bound
    _check_scan(omega_max, Range(0.0, math.inf, lo_open=True), n_omega=n_omega)
    om = np.linspace(omega_max / n_omega, omega_max, n_omega)[None, :]

    def f(xw: NumOrArray, fixed: tuple[Any, ...] | None
            ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
        return hopf_abc(xw, L, Sigma, zeta, B)

    xs, Vs, _ = scan_crossings(f, om, None)
    w = np.concatenate(xs) if xs else np.zeros(0)
    V = np.concatenate(Vs) if Vs else np.zeros(0)
    order = np.argsort(V)
    return w[order], V[order]


def saddle_node_L(V: NumOrArray, Sigma: float, zeta: float, B: float) -> list[np.ndarray]:
    """Real L with D(0) = 0, eq. (15), for each V (a list of arrays).

    2 N N_B - 2 L (L-1-Sigma)(Sigma+1) N_B - 8 zeta V (Sigma+1)^2 N = 0 is a quartic in L.
    For zeta = 0 the root is L_SN = -(1/3 + Sigma + Sigma^2)/(1+Sigma)^2 (-1/3 at Sigma = 0).
    """
    _check_point(Sigma=Sigma, zeta=zeta, B=B)
    for Vi in np.atleast_1d(np.asarray(V, dtype=object)).ravel():
        # V = 0 is the static limit, where D(0) = 0 is still the boundary
        check_number("parameter", "V", "the dimensionless speed V", Vi, Range(0.0, 1e6))
    S = Sigma
    Npoly = np.array([1.0 + S, 0.0, 1.0 / 3.0 + S + S * S])          # N(L), descending
    NBpoly = Npoly + np.array([0.0, 0.0, B])
    Lterm = np.array([1.0, -(1.0 + S), 0.0]) * 2.0 * (S + 1.0)          # 2 L (L-1-S)(S+1)
    out = []
    for Vi in np.atleast_1d(V):
        poly = (2.0 * np.polymul(Npoly, NBpoly) - np.polymul(Lterm, NBpoly)
                - np.concatenate([[0.0, 0.0], 8.0 * zeta * Vi * (S + 1.0) ** 2 * Npoly]))
        poly = np.trim_zeros(poly, "f")
        r = np.roots(poly) if poly.size > 1 else np.zeros(0)
        rr = r[np.abs(r.imag) < 1e-9 * (1.0 + np.abs(r))].real
        out.append(np.sort(rr))
    return out


def long_caster_asymptotes(Sigma: float, zeta: float = 0.0, *,
                           omega_max: float = 8 * math.pi,
                           n: int = 8000, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(V_cr, omega) of the Hopf asymptotes for L -> infinity, omega in (0, omega_max].

    On the limit function D_inf (``charfun.D_limit_L_inf``) a root V of the quadratic in
    V is real either at a sign change of Im V (a crossing) or at a touching zero: for
    zeta = 0 Im(-c/a) >= 0 and the asymptotes are its zeros of even order (for
    Sigma = 0, omega = 2 j pi and V_cr = 1/(2 j pi), eq. (16)).  Both are found: sign
    changes by bisection, touching zeros as local minima of |Im V| below ``tol``.
    """
    from scipy.optimize import minimize_scalar

    _check_point(Sigma=Sigma, zeta=zeta)
    _check_scan(omega_max, n=n)
    check_number("value", "tol", "the largest |Im V| of a touching zero", tol,
                 Range(0.0, 1.0, lo_open=True))
    # the grid runs two spacings past omega_max, so that an asymptote at omega_max
    # itself (fig2's j = 4 at 8 pi) is a local minimum inside it: on the grid's last
    # point it was never found; roots up to omega_max (1 + 1e-6) are kept
    w = np.linspace(omega_max / n, omega_max * (n + 2) / n, n + 2)

    def roots(wv: NumOrArray) -> tuple[NumOrArray, NumOrArray]:
        lam = 1j * np.asarray(wv, dtype=float)
        a = Sigma * lam ** 3 + 2.0 * lam ** 2
        E = np.exp(-lam)
        p1 = phi(-lam, 1)[0]
        c = Sigma * lam + 2.0 - (Sigma * (1.0 + E) + 2.0 * p1) / (1.0 + Sigma)
        b = zeta * (2.0 * Sigma * lam ** 2 + 4.0 * lam
                    - 2.0 * (Sigma * lam * (E + 1.0) - 2.0 * (E - 1.0)) / (1.0 + Sigma))
        return _V_roots(a, b, c)

    Vl: list[float] = []
    Wl: list[float] = []
    for branch in (0, 1):
        Vb = roots(w)[branch]
        im = np.abs(Vb.imag)
        for i in range(1, n + 1):
            if Vb.real[i] <= 0:
                continue
            if im[i] <= im[i - 1] and im[i] <= im[i + 1]:
                res = minimize_scalar(lambda x: abs(roots(x)[branch].imag),
                                      bounds=(w[i - 1], w[i + 1]), method="bounded",
                                      options={"xatol": 1e-13})
                Vx = roots(res.x)[branch]
                if (abs(Vx.imag) < tol and Vx.real > 0
                        and res.x <= omega_max * (1.0 + 1e-6)):
                    Vl.append(float(Vx.real))
                    Wl.append(float(res.x))
    if not Vl:
        return np.zeros(0), np.zeros(0)
    Vc, Wc = np.array(Vl), np.array(Wl)
    order = np.argsort(-Vc)
    Vc, Wc = Vc[order], Wc[order]
    keep = np.concatenate([[True], np.abs(np.diff(Vc)) > 1e-9])
    # check on the limit function itself
    res = np.abs(D_limit_L_inf(1j * Wc[keep], Sigma, Vc[keep], zeta))
    assert np.all(res < 1e-4), res
    return Vc[keep], Wc[keep]


#: the curve V_cr(Sigma) (``vcr_sigmas``): its first Sigma after 0, and its most values
#: (each about 25 ms; 1e8 of them ran for ever)
VCR_SIGMA_MIN = 0.05
VCR_MAX_POINTS = 1000


def vcr_sigmas(sigma_max: float, n: int) -> np.ndarray:
    """The Sigma values of the curve V_cr(Sigma): 0, then n - 1 geometrically spaced from
    VCR_SIGMA_MIN to ``sigma_max`` (in [VCR_SIGMA_MIN, 1e6], the range of Sigma; below,
    the spacing ran backwards from 0.05), n in [2, VCR_MAX_POINTS]."""
    hi = field_map(DimensionlessParams)["Sigma"].metadata["range"].hi
    check_number("value", "sigma_max", "the largest Sigma of the curve", sigma_max,
                 Range(VCR_SIGMA_MIN, hi))
    if (isinstance(n, bool) or not isinstance(n, (int, np.integer))
            or not 2 <= n <= VCR_MAX_POINTS):
        raise ParameterError(f"value 'n' = {n!r} is out of range: the number of Sigma "
                             f"values must be an integer in [2, {VCR_MAX_POINTS}]")
    return np.concatenate([[0.0], np.geomspace(VCR_SIGMA_MIN, sigma_max, n - 1)])


def vcr_first_island(Sigmas: NumOrArray) -> np.ndarray:
    """V_cr(Sigma) of the first (j = 1) long-caster island, undamped (Fig. 3, lower).

    Tends to 1/(2 pi) as Sigma -> 0 and to 1/pi as Sigma -> infinity.  Each Sigma in the
    range of DimensionlessParams ([0, 1e6]; at 1e300 the quadratic overflowed into a
    V_cr of 1e299, silently).
    """
    rng = field_map(DimensionlessParams)["Sigma"].metadata["range"]
    out = []
    for S in np.atleast_1d(Sigmas):
        check_number("value", "Sigma", "Sigma = sigma/a", S, rng)
        Vc, _ = long_caster_asymptotes(float(S), 0.0, omega_max=2.2 * math.pi, n=3000)
        out.append(Vc[0] if Vc.size else np.nan)
    return np.array(out)


# -- dimensional (v, l) plane -------------------------------------------------------------

def dimensionless_along_l(base: TowedWheelParams, l: NumOrArray) -> dict[str, np.ndarray]:
    """L, Sigma, zeta, B and omega_n at caster lengths ``l`` for the rig ``base``."""
    _check_base(base)
    _check_l(l)
    l = np.atleast_1d(np.asarray(l, dtype=float))
    a, s = base.a, base.sigma
    S = stiffness_integral(a, l, s)     # eq. (8)
    wn = np.sqrt(2.0 * base.k / base.J_A * S)
    zeta = (2.0 * base.b / base.J_A * S + base.b_t / base.J_A) / (2.0 * wn)
    B = base.b_t / (2.0 * a ** 3 * base.b) if base.b > 0 else 0.0
    return {"L": l / a, "Sigma": np.full_like(l, s / a), "zeta": zeta,
            "B": np.full_like(l, B), "omega_n": wn}


def hopf_points_vl(base: TowedWheelParams, *, l_range: tuple[float, float] = (0.01, 1.0),
                   v_max: float = 1.5,
                   omega_max: float = 60.0, n_l: int = 500, n_omega: int = 4000) -> dict[str, Any]:
    """Hopf boundary points in the dimensional (v, l) plane of the rig ``base`` (Fig. 8a).

    Returns arrays v (m/s), l (m), omega (dimensionless) and f (Hz).
    """
    _check_base(base)
    _check_l(l_range[0], "l_min")
    _check_l(l_range[1], "l_max")
    if not l_range[1] > l_range[0]:
        raise ParameterError(f"values 'l_range' = {tuple(l_range)!r} m: l_max must be "
                             f"larger than l_min")
    check_number("value", "v_max", "the largest v, m/s", v_max,
                 Range(0.0, SPEED_MAX, lo_open=True))
    _check_scan(omega_max, n_l=n_l, n_omega=n_omega)
    ls = np.linspace(l_range[0], l_range[1], n_l)
    dl = dimensionless_along_l(base, ls)
    om = np.linspace(omega_max / n_omega, omega_max, n_omega)

    def f(xw: NumOrArray, fixed: tuple[Any, ...] | None
            ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
        if fixed is None:
            sel = (slice(None), None)
            return hopf_abc(xw, dl["L"][sel], dl["Sigma"][sel], dl["zeta"][sel], dl["B"][sel])
        i = fixed[0]
        return hopf_abc(xw, dl["L"][i], dl["Sigma"][i], dl["zeta"][i], dl["B"][i])

    XW = np.broadcast_to(om[None, :], (n_l, n_omega)).copy()
    xs, Vs, idx = scan_crossings(f, XW, None)
    w = np.concatenate(xs) if xs else np.zeros(0)
    V = np.concatenate(Vs) if Vs else np.zeros(0)
    li = np.concatenate([i[0] for i in idx]) if idx else np.zeros(0, dtype=int)
    l_pts = ls[li]

    # second scan: l at fixed omega, for boundaries that run along l = const
    om2 = np.linspace(omega_max / (n_omega // 2), omega_max, n_omega // 2)
    ls2 = np.linspace(l_range[0], l_range[1], 4 * n_l)

    def f2(xl: NumOrArray, fixed: tuple[Any, ...] | None
            ) -> tuple[NumOrArray, NumOrArray, NumOrArray]:
        w2 = om2[:, None] if fixed is None else om2[fixed[0]]
        d2 = dimensionless_along_l(base, np.ravel(xl))
        shp = np.shape(xl)
        return hopf_abc(w2, d2["L"].reshape(shp), d2["Sigma"].reshape(shp),
                        d2["zeta"].reshape(shp), d2["B"].reshape(shp))

    XL = np.broadcast_to(ls2[None, :], (om2.size, ls2.size)).copy()
    xs2, Vs2, idx2 = scan_crossings(f2, XL, None)
    if xs2:
        w = np.concatenate([w] + [om2[i[0]] for i in idx2])
        V = np.concatenate([V] + Vs2)
        l_pts = np.concatenate([l_pts] + xs2)
    wn = dimensionless_along_l(base, l_pts)["omega_n"]
    v = V * 2.0 * base.a * wn
    keep = v <= v_max
    return {"v": v[keep], "l": l_pts[keep], "omega": w[keep],
            "f": (w * V * wn / (2 * math.pi))[keep]}
