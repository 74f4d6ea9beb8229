"""Characteristic functions of the caster wheel with a reference tyre: one interface.

Every model's characteristic function on the caster wheel is written, in the
dimensionless variables of the paper (lambda: time scaled by v/(2a); V, L, Sigma, zeta,
B of eq. (10)), as a retarded quasi-polynomial with the single delay 1 (= 2a/v),

    P(lambda) = p(lambda) + r(lambda) e^-lambda,      deg r < deg p,

(r = 0 for the single-point models: then P is the characteristic polynomial and its
roots are eigenvalues).  ``QuasiPolynomial`` gives the root-radius and derivative
bounds that the certified counting of ``towedwheel.linear.roots`` needs
(``count_roots_fn``), the pseudospectral candidates (``spectral_candidates_qp``) and
Newton polishing, i.e. the same root machinery as the stretched string (eq. (14)).
``StringCharacteristic`` wraps eq. (14) itself (the exact string and the brush).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from ..linear import roots as _roots
from ..errors import RootListError
from ..linear.roots import RootOnContourError
from ..numeric import NumOrArray
from ..params import DimensionlessParams

__all__ = ["LinearResult", "QuasiPolynomial", "StringCharacteristic", "Characteristic", "poly"]


def poly(*c: float) -> np.ndarray:
    """Ascending coefficients as a float array."""
    return np.array(c, dtype=float)


@dataclass
class LinearResult:
    """Rightmost root (Im >= 0), certified number of unstable roots, the roots found."""

    rightmost: complex
    n_unstable: int
    roots: np.ndarray


class QuasiPolynomial:
    """P(lambda) = p(lambda) + r(lambda) e^-lambda (ascending real coefficients)."""

    def __init__(self, p: NumOrArray, r: NumOrArray | None = None) -> None:
        p = np.trim_zeros(np.asarray(p, dtype=float), "b")
        r = np.zeros(1) if r is None else np.asarray(r, dtype=float)
        r = np.trim_zeros(r, "b")
        if r.size == 0:
            r = np.zeros(1)
        if p.size <= r.size and np.any(r != 0):
            raise ValueError("neutral or advanced quasi-polynomial: deg r >= deg p")
        self.p, self.r = p, r
        self.dp, self.dr = P.polyder(p), P.polyder(r)
        self.is_polynomial = not np.any(r != 0)

    # values
    def __call__(self, lam: NumOrArray) -> NumOrArray:
        lam = np.asarray(lam, dtype=complex)
        out = P.polyval(lam, self.p)
        if not self.is_polynomial:
            out = out + P.polyval(lam, self.r) * np.exp(-lam)
        return out

    def derivative(self, lam: NumOrArray) -> NumOrArray:
        lam = np.asarray(lam, dtype=complex)
        out = P.polyval(lam, self.dp)
        if not self.is_polynomial:
            out = out + (P.polyval(lam, self.dr) - P.polyval(lam, self.r)) * np.exp(-lam)
        return out

    # bounds for Re lambda >= -shift
    def radius(self, shift: float) -> float:
        """R: no zero with Re lambda >= -shift and |lambda| >= R."""
        m = self.p.size - 1
        eE = math.exp(shift)
        b = np.abs(self.p[:m]).copy()
        rr = np.abs(self.r) * eE
        b[:rr.size] += rr
        poly_desc = np.concatenate([-b, [abs(self.p[m])]])[::-1]
        z = np.roots(poly_desc)
        zr = z[np.abs(z.imag) < 1e-9 * (1 + np.abs(z))].real
        R = float(zr.max()) if zr.size and zr.max() > 0 else 1.0
        return 1.02 * R + 1e-3

    def dbound(self, shift: float, rho: NumOrArray) -> NumOrArray:
        rho = np.asarray(rho, dtype=float)
        eE = math.exp(shift)
        out = P.polyval(rho, np.abs(self.dp)) if self.dp.size else np.zeros_like(rho)
        if not self.is_polynomial:
            out = out + eE * (P.polyval(rho, np.abs(self.dr)) + P.polyval(rho, np.abs(self.r)))
        return out

    def scale(self, shift: float, rho: NumOrArray) -> NumOrArray:
        """Sum of the magnitudes of the terms for Re lambda >= -shift, |lambda| <= rho
        (bounds the rounding of the evaluation, ``roots.ROUND_REL``)."""
        rho = np.asarray(rho, dtype=float)
        out = P.polyval(rho, np.abs(self.p))
        if not self.is_polynomial:
            out = out + math.exp(shift) * P.polyval(rho, np.abs(self.r))
        return out

    # roots
    def count_right_of(self, x0: float = 0.0) -> int:
        """Certified number of roots with Re lambda > x0, a finite number in
        [X0_MIN, inf) (``linear.roots``' rule: ParameterError otherwise)."""
        # the same check as eq. (14)'s: inf counted 0, nan was a LinAlgError, -1e9 an
        # OverflowError (e^-x0 of the bounds); a polynomial took nan as 'no root'
        x0 = _roots._check_x0(x0)
        if self.is_polynomial:
            z = self.eigenvalues()
            return int(np.sum(z.real > x0))
        return _roots.count_roots_fn(self, self.dbound, self.radius, x0, fscale=self.scale)

    def eigenvalues(self) -> np.ndarray:
        return np.roots(self.p[::-1])

    def newton(self, z0: NumOrArray, tol: float = 1e-13, maxiter: int = 50
               ) -> tuple[np.ndarray, np.ndarray]:
        z = np.array(z0, dtype=complex, ndmin=1)
        with np.errstate(all="ignore"):
            for _ in range(maxiter):
                step = self(z) / self.derivative(z)
                step = np.where(np.isfinite(step), step, 0.0)
                z = z - step
                if np.all(np.abs(step) <= tol * (1 + np.abs(z))):
                    break
            scale = 1.0 + np.abs(P.polyval(np.abs(z), np.abs(self.p)))
            ok = np.isfinite(z) & (np.abs(self(z)) <= 1e-9 * scale)
        return z, ok

    def roots_in_region(self, x0: float = -1.0) -> np.ndarray:
        """All roots with Re > x0 (certified complete against the argument principle).

        x0 as ``count_right_of``; the collocation grows to ``linear.roots.M_MAX`` at most,
        beyond it (or when Newton leaves roots unfound) a RootListError names the count.
        """
        # inf gave an empty list called complete, nan a LinAlgError (as eq. (14)'s did)
        x0 = _roots._check_x0(x0)
        if self.is_polynomial:
            z = self.eigenvalues()
            z = z[z.real > x0]
            return z[np.lexsort((-z.imag, -z.real))]
        target = self.count_right_of(x0)
        R = self.radius(-x0)
        M = int(min(400, max(20, math.ceil(0.6 * R) + 16)))
        good = np.zeros(0, dtype=complex)
        for _ in range(6):
            # the cap of eq. (14)'s listing: past it a listing takes minutes, then fails
            if M > _roots.M_MAX:
                break
            cand = _roots.spectral_candidates_qp(self.p, self.r, M)
            near = cand[(cand.real > x0 - 1.0) & (np.abs(cand) < 1.5 * R + 2.0)]
            z, ok = self.newton(near)
            good = _roots._dedup(z[ok & (z.real > x0)])
            if good.size >= target:
                break
            M = int(M * 1.5) + 4
        if good.size != target:
            why = (f"the collocation would need more than M_MAX = {_roots.M_MAX} points "
                   f"(the roots lie out to |lambda| = {R:.3g})" if M > _roots.M_MAX else
                   f"Newton's method from the spectral candidates (M = {M}) found "
                   f"{good.size}")
            raise RootListError(f"the roots of the quasi-polynomial could not all be "
                                f"listed: the argument principle counts {target} right "
                                f"of Re lambda = {x0:g}, but {why}")
        return good[np.lexsort((-good.imag, -good.real))]

    def analyse(self) -> LinearResult:
        if self.is_polynomial:
            z = self.eigenvalues()
            order = np.lexsort((-z.imag, -z.real))
            z = z[order]
            top = z[0]
            return LinearResult(complex(top.real, abs(top.imag)), int(np.sum(z.real > 0)), z)
        x = -0.5
        for _ in range(30):
            try:
                z = self.roots_in_region(x)
            except RootOnContourError:
                x -= 0.137
                continue
            if z.size:
                nu = (int(np.sum(z.real > 0))
                      if np.all(np.abs(z.real) > 1e-9 * (1 + np.abs(z)))
                      else self.count_right_of(0.0))
                top = z[0]
                return LinearResult(complex(top.real, abs(top.imag)), nu, z)
            x = 1.5 * x - 0.5
        raise RuntimeError("no characteristic root found")  # pragma: no cover


class StringCharacteristic:
    """Eq. (14) of the paper (``towedwheel.linear``) behind the same interface."""

    is_polynomial = False

    def __init__(self, d: DimensionlessParams) -> None:
        self.d = d

    def __call__(self, lam: NumOrArray) -> NumOrArray:
        from ..linear.charfun import D
        return D(lam, self.d)

    def count_right_of(self, x0: float = 0.0) -> int:
        return _roots.count_roots_right_of(self.d, x0)

    def analyse(self) -> LinearResult:
        res = _roots.rightmost(self.d)
        return LinearResult(res.rightmost, res.n_unstable, res.roots)


#: what ``Tyre.characteristic`` returns: a quasi-polynomial, or eq. (14) itself
Characteristic = QuasiPolynomial | StringCharacteristic
