"""The characteristic function against the printed eq. (14) and its limit (15)."""

import numpy as np
import pytest

from towedwheel.linear.charfun import D, D0, D_and_dD, D_limit_L_inf, quasi_polynomial
from towedwheel.params import DimensionlessParams as P


def literal_eq14(l, V, L, S, z, B):
    """Eq. (14) exactly as printed (singular at 0)."""
    N = L ** 2 + 1 / 3 + S * (L ** 2 + 1 + S)
    NB = N + B
    E = np.exp(-l)
    return (V ** 2 * S * l ** 3 + (2 * V ** 2 + 2 * z * V * S) * l ** 2 + (S + 4 * z * V) * l
            - 4 * z * V * L * (S + 1) * (S * l + 2) / NB + 2
            - (L - 1 - S) / N * (S * (E - 1 + L * (E + 1) + S * (E - 1))
                                 + 2 / l * ((L - 1 + 2 / l) - (L + 1 + 2 / l) * E))
            - 2 * z * V * (L - 1 - S) / NB * (S * l * (E - 1 + L * (E + 1) + S * (E - 1))
                                              - 2 * (E + 1 + L * (E - 1) + S * (E + 1))))


POINTS = [P(V=0.3, L=5, Sigma=2, zeta=0.01, B=0), P(V=0.08, L=7.6, Sigma=3.29, zeta=0.007, B=260),
          P(V=0.15, L=-0.5, Sigma=0, zeta=0, B=0), P(V=1.2, L=30, Sigma=0.5, zeta=0.2, B=3)]


@pytest.mark.parametrize("p", POINTS)
def test_matches_printed_formula(p):
    rng = np.random.default_rng(1)
    lam = rng.uniform(-3, 3, 50) + 1j * rng.uniform(-30, 30, 50)
    ref = literal_eq14(lam, p.V, p.L, p.Sigma, p.zeta, p.B)
    # tolerance: rounding of the literal formula, relative to the size of its terms
    assert np.allclose(D(lam, p), ref, rtol=1e-11, atol=1e-11 * (1 + np.abs(lam) ** 3).max())


@pytest.mark.parametrize("p", POINTS)
def test_continuous_extension_at_zero_is_eq15(p):
    assert D(0.0, p).real == pytest.approx(D0(p), rel=1e-14, abs=1e-14)
    for eps in (1e-3, 1e-6, 1e-9):
        # |D(eps) - D(0)| <= |D'(0)| eps + O(eps^2)
        assert abs(D(eps * (1 + 1j), p) - D0(p)) < 20 * eps
    # the literal formula loses digits near 0 (cancellation), ours does not
    assert abs(D(1e-4, p) - literal_eq14(1e-4, p.V, p.L, p.Sigma, p.zeta, p.B)) < 1e-6


@pytest.mark.parametrize("p", POINTS)
def test_derivative(p):
    lam = np.array([0.0, 0.3 + 2j, -1 + 5j, 1e-4j, 4.0])
    h = 1e-6
    fd = (D(lam + h, p) - D(lam - h, p)) / (2 * h)
    assert np.allclose(D_and_dD(lam, p)[1], fd, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("p", POINTS)
def test_quasi_polynomial_form(p):
    pc, rc = quasi_polynomial(p)
    lam = np.array([0.5 + 1j, -2 + 7j, 3.0])
    F = np.polyval(pc[::-1], lam) + np.polyval(rc[::-1], lam) * np.exp(-lam)
    assert np.allclose(F / lam ** 2, D(lam, p), rtol=1e-12)
    # the spurious double root at zero of lambda^2 D
    assert pc[0] + rc[0] == pytest.approx(0, abs=1e-15)
    assert pc[1] + rc[1] - rc[0] == pytest.approx(0, abs=1e-14)


def test_long_caster_limit():
    lam = np.array([0.2 + 3j, -0.5 + 1j])
    for S, z in ((0.0, 0.0), (2.0, 0.01)):
        big = P(V=0.3, L=1e6, Sigma=S, zeta=z, B=0)
        assert np.allclose(D(lam, big), D_limit_L_inf(lam, S, 0.3, z), atol=1e-4)
