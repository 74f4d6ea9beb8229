"""Characteristic roots of eq. (14) with a certified count of unstable roots.

Method (docs/linear_analysis.md gives the proofs):

1. *Where the roots can be.*  For Re lambda >= -c, |e^-lambda| <= e^c and
   |phi_k(-lambda)| <= e^max(c,0)/k!, so D(lambda) = d_m lambda^m + rest with
   |rest| <= b(|lambda|), a polynomial of degree < m with non-negative coefficients
   (m = 3 for Sigma > 0, m = 2 for Sigma = 0).  Hence D has no zero with Re lambda >= -c
   and |lambda| >= R_c, where R_c is the positive root of d_m R^m = b(R)
   (``root_radius``).  Every root to the right of the line Re lambda = -c lies in the
   bounded region Omega_c = {Re lambda > -c, |lambda| < R_c}.

2. *How many.*  The argument principle on the boundary of Omega_c counts them.  The
   phase of D is tracked along the boundary with a step h certified by a bound M on |D'|
   over the step (same inequalities): M h < |D| at an end point keeps D(segment) in a
   disc that excludes 0, so the principal increment of arg D is the true one and no
   winding can be missed.  Conjugate symmetry (real coefficients) halves the work.  A
   root on (or within rounding of) the contour raises ``RootOnContourError``: the point
   is on a stability boundary.  ``count_roots_right_of(-c)``; ``n_unstable`` uses c = 0.

3. *Where exactly.*  Candidates come from a Chebyshev collocation of the solution
   operator lambda -> e^{lambda theta} (a pseudospectral discretisation of the
   infinitesimal generator of the scalar DDE p(d/dt) y + r(d/dt) y(t-1) = 0 whose
   characteristic quasi-polynomial is lambda^2 D = p + r e^-lambda), each polished by
   Newton on D itself (not on lambda^2 D: no spurious double root at 0), then the
   number of distinct polished roots in Omega_c is checked against the certified count
   and the discretisation refined until they agree.  A root list returned by
   ``roots_in_region`` is therefore complete in its region.
"""

from __future__ import annotations

import math
from typing import Callable
from dataclasses import dataclass, field

import numpy as np

from ..numeric import NumOrArray
from ..errors import RootListError
from ..params import DimensionlessParams, ParameterError
from .charfun import Coefficients, D_and_dD, coefficients, quasi_polynomial

__all__ = ["RootOnContourError", "RootListError", "M_MAX", "MAX_ROOTS", "X0_MIN", "RootResult", "root_radius", "count_roots_right_of",
           "n_unstable", "roots_in_region", "rightmost", "newton", "count_roots_fn",
           "track_phase_fn", "spectral_candidates_qp"]


class RootOnContourError(ArithmeticError):
    """A characteristic root lies on the counting contour (a stability boundary)."""

    def __init__(self, msg: str, where: complex) -> None:
        super().__init__(msg)
        self.where = where
        self.on_axis = False     # the root lies on Re lambda = 0 (a stability boundary)


#: the largest collocation size of the spectral candidates: at M = 2057 a listing takes
#: about 6 s (V = 3e-4); the next size of the growth, 3089, took minutes with the
#: retries (V = 2e-4, L = -0.85), the roots then lying out to |lambda| ~ 5000
M_MAX = 2100

#: the most rightmost roots (Im >= 0) that ``rightmost`` is asked for (``min_roots``,
#: ``towedwheel roots --count``): at point M 50 list in 0.3 s; 100 moved the region to
#: Re lambda > -24.6 with 8127 roots, beyond M_MAX (a listing of minutes that then fails)
MAX_ROOTS = 50


def _point(c: Coefficients) -> str:
    return f"V = {c.V:g}, L = {c.L:g}, Sigma = {c.Sigma:g}, zeta = {c.zeta:g}, B = {c.B:g}"


# -- 1. bounds -------------------------------------------------------------------------

def _bounds(c: Coefficients, shift: float) -> tuple[float, float, float, float, float]:
    """Moduli bounds valid for Re lambda >= -shift: |E|, |A|, |A'|, |g|, |g'|."""
    eE = math.exp(shift)
    ep = math.exp(max(shift, 0.0))
    S, L = c.Sigma, c.L
    A = S * (abs(c.s_plus) * eE + abs(c.s_minus))
    dA = S * abs(c.s_plus) * eE
    g = (2.0 * abs(L + 1.0) + 2.0) * ep
    dg = (abs(L + 1.0) + 2.0 / 3.0) * ep
    return eE, A, dA, g, dg


def _rest_poly(c: Coefficients, shift: float) -> tuple[int, float, np.ndarray]:
    """(m, d_m, b) with |D - d_m lambda^m| <= b(|lambda|) for Re lambda >= -shift.

    b is returned as ascending non-negative coefficients.
    """
    eE, A, dA, g, dg = _bounds(c, shift)
    k, m_ = abs(c.kappa), abs(c.mu)
    const = (abs(c.d0) + k * (A + g)
             + 2.0 * m_ * (abs(c.s_plus) * eE + abs(1.0 + c.Sigma - c.L)))
    lin = abs(c.d1) + m_ * A
    if c.d3 > 0.0:
        return 3, c.d3, np.array([const, lin, abs(c.d2)])
    return 2, c.d2, np.array([const, lin])


def root_radius(p: Coefficients | DimensionlessParams, shift: float = 0.0) -> float:
    """R such that D has no zero with Re lambda >= -shift and |lambda| >= R."""
    c = p if isinstance(p, Coefficients) else coefficients(p)
    m, dm, b = _rest_poly(c, shift)
    if not dm > 0:
        raise ValueError("V must be positive")
    poly = np.concatenate([-b, [dm]])[::-1]  # descending for np.roots
    r = np.roots(poly)
    rr = r[np.abs(r.imag) < 1e-9 * (1 + np.abs(r))].real
    R = float(rr.max()) if rr.size and rr.max() > 0 else 1.0
    return 1.02 * R + 1e-3


def _D_scale(c: Coefficients, shift: float, rho: np.ndarray) -> np.ndarray:
    """Upper bound of the sum of the magnitudes of the terms of D for Re lambda >= -shift,
    |lambda| <= rho: |d_m| rho^m + b(rho) (``_rest_poly``).  Rounding in the evaluation
    of D is below ROUND_REL times this (docs/linear_analysis.md, section 3)."""
    m, dm, b = _rest_poly(c, shift)
    rho = np.asarray(rho, dtype=float)
    return np.asarray(abs(dm) * rho ** m + np.polynomial.polynomial.polyval(rho, b))


# Relative rounding of an evaluated characteristic function against the sum of the
# magnitudes of its terms: ~100 floating-point operations give at most ~100 u = 1.1e-14;
# 1e-12 leaves a factor 90 on top.  The certified-sampling test keeps this margin.
ROUND_REL = 1e-12


def _dD_bound(c: Coefficients, shift: float, rho: np.ndarray) -> np.ndarray:
    """Upper bound of |D'(lambda)| for Re lambda >= -shift, |lambda| <= rho."""
    eE, A, dA, g, dg = _bounds(c, shift)
    k, m_ = abs(c.kappa), abs(c.mu)
    return np.asarray(3.0 * abs(c.d3) * rho ** 2 + 2.0 * abs(c.d2) * rho + abs(c.d1)
            + k * (dA + dg) + m_ * (A + rho * dA + 2.0 * abs(c.s_plus) * eE))


# -- 2. certified count ------------------------------------------------------------------

def track_phase_fn(fun: Callable[[NumOrArray], NumOrArray],
                   dbound: Callable[[NumOrArray], NumOrArray], shift: float,
                   path: Callable[[NumOrArray], NumOrArray], s_end: float,
                   rho_of_s: Callable[[NumOrArray], NumOrArray], n0: int = 48,
                   max_points: int = 200_000, *,
                   fscale: Callable[[NumOrArray], NumOrArray]
                   ) -> tuple[float, np.ndarray, np.ndarray]:
    """Certified total change of arg f along path(s), s in [0, s_end] (arclength).

    ``fun(z)`` evaluates f (vectorised); ``dbound(rho)`` bounds |f'| on
    {Re z >= -shift, |z| <= rho}; ``fscale(rho)`` bounds the sum of the magnitudes of
    the terms of f there (its rounding is below ROUND_REL times that).  Refines
    intervals until M h (1 + ROUND_REL) + ROUND_REL fscale < max(|f| at the two ends):
    then the computed samples certify that f has no zero on the interval, whatever the
    rounding of f and of the bound, so no winding can be missed
    (docs/linear_analysis.md).
    """
    s = np.linspace(0.0, s_end, n0 + 1)
    Dv = fun(path(s))
    for _ in range(60):
        h = np.diff(s)
        M = dbound(np.maximum(rho_of_s(s[:-1]), rho_of_s(s[1:])))  # before rounding
        a = np.abs(Dv)
        rho = np.maximum(rho_of_s(s[:-1]), rho_of_s(s[1:]))
        err = ROUND_REL * fscale(rho)
        bad = M * h * (1.0 + ROUND_REL) + err >= np.maximum(a[:-1], a[1:])
        if not bad.any():
            break
        if s.size > max_points or h[bad].min() < 1e-14 * max(1.0, s_end):
            i = int(np.flatnonzero(bad)[np.argmin(a[:-1][bad])])
            where = complex(path(np.array([s[i]]))[0])
            # Only the line Re lambda = 0 is a stability boundary: on a line further left
            # the terms of f grow like e^{-x0} and their rounding can hide its sign
            # (point M fails from x0 = -27 on) without any root there.
            why = ("the parameter point is on a stability boundary (within rounding)"
                   if shift == 0.0 else
                   f"a root lies there (within rounding), or, this far left, the terms of "
                   f"the function grow like e^{shift:.3g} and their rounding hides its sign; "
                   f"a line further right (Re lambda > -20) can be counted")
            raise RootOnContourError(
                f"a characteristic root lies on or next to the line Re lambda = {-shift:g} "
                f"near lambda = {where:.6g}: {why}", where)
        mids = 0.5 * (s[:-1][bad] + s[1:][bad])
        Dm = fun(path(mids))
        idx = np.flatnonzero(bad) + 1
        s = np.insert(s, idx, mids)
        Dv = np.insert(Dv, idx, Dm)
    else:  # pragma: no cover
        raise RootOnContourError("phase tracking did not converge", complex(path(s[:1])[0]))
    dphi = np.angle(Dv[1:] / Dv[:-1])
    return float(dphi.sum()), Dv, s


#: the leftmost line Re lambda = x0 accepted: e^{-x0} of the bounds overflows at 709.8
X0_MIN = -700.0


def _check_x0(x0: object) -> float:
    """x0 as a float, refused in one line when it is not a finite number >= X0_MIN."""
    # nan was a LinAlgError, -1e9 an OverflowError, inf an empty 'complete' list
    if isinstance(x0, bool) or not isinstance(x0, (int, float, np.integer, np.floating)):
        raise ParameterError(f"x0 = {x0!r:.40} is not a number: the left edge of the "
                             f"region Re lambda > x0 is a real number in [{X0_MIN:g}, inf)")
    x = float(x0)
    if not (math.isfinite(x) and x >= X0_MIN):
        raise ParameterError(f"x0 = {x:g} is out of range: the left edge of the region "
                             f"Re lambda > x0 is a finite number in [{X0_MIN:g}, inf)")
    return x


def count_roots_right_of(p: Coefficients | DimensionlessParams, x0: float = 0.0) -> int:
    """Certified number of roots of D with Re lambda > x0 (multiplicities counted).

    Contour: the upper half of the boundary of {Re lambda > x0, |lambda| < R}, R from
    ``root_radius``; conjugate symmetry gives the lower half.  x0 is a finite number in
    [X0_MIN, inf) (ParameterError otherwise).  Raises RootOnContourError if a root lies
    on Re lambda = x0 (within rounding), or if x0 lies so far left (about -20 to -30,
    depending on the point) that rounding hides the sign of D there.
    """
    x0 = _check_x0(x0)
    c = p if isinstance(p, Coefficients) else coefficients(p)
    return count_roots_fn(lambda z: D_and_dD(z, c, derivative=False)[0],
                          lambda shift, rho: _dD_bound(c, shift, rho),
                          lambda shift: root_radius(c, shift), x0,
                          fscale=lambda shift, rho: _D_scale(c, shift, rho))


def count_roots_fn(fun: Callable[[NumOrArray], NumOrArray],
                   dbound: Callable[[float, NumOrArray], NumOrArray],
                   radius: Callable[[float], float], x0: float = 0.0, *,
                   fscale: Callable[[float, NumOrArray], NumOrArray]) -> int:
    """Certified number of zeros with Re z > x0 of any real-symmetric f (f(conj z) = conj f(z)).

    The machinery of ``count_roots_right_of`` for a general characteristic function:
    ``fun(z)`` evaluates f (vectorised), ``dbound(shift, rho)`` bounds |f'| on
    {Re z >= -shift, |z| <= rho}, ``fscale(shift, rho)`` bounds the sum of the
    magnitudes of its terms there, and ``radius(shift)`` is an R with no zero in
    {Re z >= -shift, |z| >= R}.  Used by the tyre models (``towedwheel.tyres``).
    """
    shift = -x0
    R = radius(shift)
    if x0 >= R:
        return 0
    R = max(R, abs(x0) * 1.001 + 1e-3)
    if x0 <= -R:
        R = abs(x0) * 1.01 + 1.0
        R = radius(shift) if radius(shift) > R else R
    h = math.sqrt(R * R - x0 * x0)
    theta_top = math.atan2(h, x0)
    # arc from lambda = R (theta 0) to x0 + i h, then the line down to x0 (real axis)
    arc_len = R * theta_top
    line_len = h
    total = arc_len + line_len

    def path(s: NumOrArray) -> NumOrArray:
        s = np.asarray(s, dtype=float)
        on_arc = s <= arc_len
        th = np.where(on_arc, s / R, theta_top)
        z_arc = R * np.exp(1j * th)
        z_line = x0 + 1j * (h - (s - arc_len))
        return np.where(on_arc, z_arc, z_line)

    def rho(s: NumOrArray) -> NumOrArray:
        s = np.asarray(s, dtype=float)
        return np.where(s <= arc_len, R, np.abs(path(s)))

    dphase, _, _ = track_phase_fn(fun, lambda r: dbound(shift, r), shift, path, total, rho,
                                  fscale=lambda r: fscale(shift, r))
    n = dphase / math.pi
    nr = round(n)
    if abs(n - nr) > 1e-6:  # pragma: no cover - would mean a bug in the bounds
        raise RootOnContourError(f"non-integer winding {n}", complex(x0))
    return int(nr)


def n_unstable(p: Coefficients | DimensionlessParams) -> int:
    """Number of characteristic roots with Re lambda > 0, conjugates counted separately."""
    return count_roots_right_of(p, 0.0)


# -- 3. roots -------------------------------------------------------------------------------

def _cheb(M: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points x_j = cos(j pi/M) and differentiation matrix (Trefethen)."""
    x = np.cos(np.pi * np.arange(M + 1) / M)
    cc = np.ones(M + 1)
    cc[0] = cc[-1] = 2.0
    cc *= (-1.0) ** np.arange(M + 1)
    X = np.tile(x, (M + 1, 1)).T
    dX = X - X.T
    Dm = np.outer(cc, 1.0 / cc) / (dX + np.eye(M + 1))
    Dm -= np.diag(Dm.sum(axis=1))
    return x, Dm


_CHEB_CACHE: dict[int, tuple[np.ndarray, list[np.ndarray]]] = {}


def _cheb_interval(M: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Nodes theta_j in [-1, 0] (theta_0 = 0, theta_M = -1) and D, D^2, D^3 on them."""
    if M not in _CHEB_CACHE:
        x, Dm = _cheb(M)
        theta = 0.5 * (x - 1.0)
        D1 = 2.0 * Dm
        pw = [np.eye(M + 1), D1]
        for _ in range(2):
            pw.append(pw[-1] @ D1)
        _CHEB_CACHE[M] = (theta, pw)
    return _CHEB_CACHE[M]


def spectral_candidates(p: Coefficients | DimensionlessParams, M: int) -> np.ndarray:
    """Eigenvalues of a Chebyshev collocation of the DDE generator (size M + deg p).

    Unknowns u_j ~ e^{lambda theta_j} on [-1, 0] and w_k ~ lambda^k u_0; rows:
    lambda u_j = (D u)_j (j >= 1), lambda w_k = w_{k+1}, and the DDE at theta = 0,
    p(lambda) u_0 + sum_j r_j (D^j u)_M = 0.  They approximate the roots of
    lambda^2 D = p + r e^-lambda (including the double root at 0, removed later).
    """
    c = p if isinstance(p, Coefficients) else coefficients(p)
    pc, rc = quasi_polynomial(c)
    return spectral_candidates_qp(pc, rc, M)


def spectral_candidates_qp(pc: np.ndarray, rc: np.ndarray, M: int) -> np.ndarray:
    """The collocation of ``spectral_candidates`` for any retarded quasi-polynomial
    p(lambda) + r(lambda) e^-lambda (ascending coefficients, deg r < deg p, deg r <= 3)."""
    pc = np.asarray(pc, dtype=float)
    rc = np.asarray(rc, dtype=float)
    while pc.size > 1 and pc[-1] == 0.0:
        pc = pc[:-1]
    n = pc.size - 1
    if rc.size > 4:
        raise ValueError("deg r <= 3 supported")
    theta, pw = _cheb_interval(M)
    if n == 1:  # w_0 = u_0 only: the DDE row replaces the row of u_0
        size = M + 1
        A = np.zeros((size, size))
        A[1:M + 1, :M + 1] = pw[1][1:, :]
        row = np.zeros(size)
        row[0] -= pc[0] / pc[1]
        for j, rj in enumerate(rc):
            if rj != 0.0:
                row[:M + 1] -= rj / pc[1] * pw[j][M, :]
        A[0, :] = row
        return np.linalg.eigvals(A)
    size = (M + 1) + (n - 1)
    A = np.zeros((size, size))
    A[1:M + 1, :M + 1] = pw[1][1:, :]
    # w_0 = u_0 (index 0), w_k at index M + k for k = 1..n-1
    widx = [0] + [M + k for k in range(1, n)]
    for k in range(n - 1):
        A[widx[k], widx[k + 1]] = 1.0
    last = widx[n - 1]
    row = np.zeros(size)
    for k in range(n):
        row[widx[k]] -= pc[k] / pc[n]
    for j, rj in enumerate(rc):
        if rj != 0.0:
            row[:M + 1] -= rj / pc[n] * pw[j][M, :]
    A[last, :] = row
    return np.linalg.eigvals(A)


def newton(lam0: NumOrArray, p: Coefficients | DimensionlessParams, tol: float = 1e-13,
           maxiter: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Newton on D itself from each start; returns (roots, converged mask)."""
    c = p if isinstance(p, Coefficients) else coefficients(p)
    lam = np.array(lam0, dtype=complex, ndmin=1)
    with np.errstate(all="ignore"):  # far-left starts overflow e^-lambda: they fail below
        return _newton(lam, c, tol, maxiter)


def _newton(lam: np.ndarray, c: Coefficients, tol: float, maxiter: int
            ) -> tuple[np.ndarray, np.ndarray]:
    active = np.arange(lam.size)
    for _ in range(maxiter):
        if active.size == 0:
            break
        Dv, dDv = D_and_dD(lam[active], c)
        with np.errstate(all="ignore"):
            step = Dv / dDv
        finite = np.isfinite(step)
        lam[active[finite]] -= step[finite]
        done = ~finite | (np.abs(step) <= tol * (1.0 + np.abs(lam[active])))
        active = active[~done]
    Dv, _ = D_and_dD(lam, c, derivative=False)
    scale = 1.0 + np.abs(c.d3) * np.abs(lam) ** 3 + np.abs(c.d2) * np.abs(lam) ** 2
    conv = np.isfinite(lam) & (np.abs(Dv) <= 1e-9 * scale)
    return lam, conv


def _dedup(z: np.ndarray, tol: float = 1e-7) -> np.ndarray:
    out: list[complex] = []
    for v in z[np.argsort(-z.real)]:
        if all(abs(v - w) > tol * (1 + abs(v)) for w in out):
            out.append(complex(v))
    return np.array(out, dtype=complex)


@dataclass
class RootResult:
    """Roots of D in {Re lambda > x0}: complete, each polished by Newton on D."""

    roots: np.ndarray              # sorted by decreasing real part, conjugates both listed
    x0: float                      # the region searched is Re lambda > x0
    n_unstable: int                # certified count of roots with Re lambda > 0
    candidates: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    M: int = 0                     # collocation size used

    @property
    def rightmost(self) -> complex:
        """Rightmost root, with Im >= 0."""
        r = self.roots[0]
        return complex(r.real, abs(r.imag))


def roots_in_region(p: Coefficients | DimensionlessParams, x0: float = -1.0,
                    M: int | None = None,
                    max_tries: int = 6) -> RootResult:
    """All roots of D with Re lambda > x0 (certified complete), polished to ~1e-13.

    x0 is a finite number in [X0_MIN, inf) (ParameterError otherwise).  Raises
    RootOnContourError when a root sits on Re lambda = x0 or Re lambda = 0.
    """
    x0 = _check_x0(x0)
    c = p if isinstance(p, Coefficients) else coefficients(p)
    target = count_roots_right_of(c, x0)
    R = root_radius(c, -x0)
    if M is None:
        M = int(min(400, max(16, math.ceil(0.55 * R) + 12)))
    good = np.zeros(0, dtype=complex)
    cand = good
    for _ in range(max_tries):
        if M > M_MAX:
            break
        cand = spectral_candidates(c, M)
        # far-left eigenvalues of the discretisation are inaccurate and irrelevant
        near = cand[(cand.real > x0 - 1.0) & (np.abs(cand) < 1.5 * R + 2.0)]
        lam, ok = newton(near, c)
        good = _dedup(lam[ok & (lam.real > x0)])
        if good.size >= target:
            break
        M = int(M * 1.5) + 4
    if good.size != target:
        why = (f"the collocation would need more than M_MAX = {M_MAX} points (the roots "
               f"lie out to |lambda| = {R:.3g})" if M > M_MAX else
               f"Newton's method from the spectral candidates (M = {M}) found {good.size}")
        raise RootListError(
            f"the roots of (14) at {_point(c)} could not all be listed: the argument "
            f"principle counts {target} right of Re lambda = {x0:g}, but {why}; the "
            f"point lies beyond the range where the listing works (very small or very "
            f"large V)")
    # The list is certified complete in Re > x0, and Newton fixes each real part to
    # ~1e-13, so the signs give n_unstable unless a root sits on the imaginary axis;
    # then (or for x0 >= 0) the certified count on Re = 0 decides (it raises there).
    if x0 < 0 and np.all(np.abs(good.real) > 1e-9 * (1.0 + np.abs(good))):
        nu = int(np.sum(good.real > 0))
    else:
        try:
            nu = count_roots_right_of(c, 0.0)
        except RootOnContourError as exc:
            exc.on_axis = True      # the point itself is on a stability boundary
            raise
    order = np.lexsort((-good.imag, -good.real))
    return RootResult(roots=good[order], x0=x0, n_unstable=nu, candidates=cand, M=M)


def rightmost(p: Coefficients | DimensionlessParams, x0: float | None = None,
              min_roots: int = 1) -> RootResult:
    """The rightmost roots, certified: no root lies to the right of the returned ones.

    Searches Re lambda > x0 (default -0.5; a finite number in [X0_MIN, inf), a region
    with too few roots restarting at -0.5 when x0 >= 0), moving x0 left until at least ``min_roots`` roots with
    Im >= 0 are found; ``result.rightmost`` is the rightmost root (Im >= 0) and
    ``result.roots`` the complete list in the final region.
    """
    if (isinstance(min_roots, bool) or not isinstance(min_roots, (int, np.integer))
            or not 1 <= min_roots <= MAX_ROOTS):
        raise ParameterError(f"min_roots = {min_roots!r} is out of range: the number of "
                             f"roots asked for must be an integer in [1, {MAX_ROOTS}]")
    c = p if isinstance(p, Coefficients) else coefficients(p)
    x = -0.5 if x0 is None else _check_x0(x0)
    for _ in range(40):
        try:
            res = roots_in_region(c, x)
        except RootOnContourError as exc:
            if getattr(exc, "on_axis", False):
                raise               # moving the search region cannot help: say so
            x -= 0.137
            continue
        if np.sum(res.roots.imag >= 0) >= min_roots:
            return res
        # 1.5 x - 0.5 moves left only for x < 1: from x0 = 1 it stayed at 1 and from
        # x0 = 2 went right, 40 times, to 'no root found'; x0 >= 0 restarts at -0.5
        x = 1.5 * x - 0.5 if x < 0.0 else -0.5
    raise RootListError(f"no characteristic root of (14) found at {_point(c)} right of "
                        f"Re lambda = {x:.3g} (40 regions searched)")
