"""The summary's frequency (``spectral_peak``): the largest peak of the x16 zero-padded,
Hann-windowed spectrum, computed from a 4x coarser transform and direct sums of the fine
bins around its candidates (``_padded_peak``, eleventh session).  Checked against the
padded transform itself, written out here, on signals chosen to reach every branch: one
sinusoid anywhere up to Nyquist, the peak in the first bin (its neighbour the removed
mean), two sinusoids of nearly equal height (the candidate set must hold both lobes),
noise (more candidates than are summed directly: the padded transform's own path) and a
constant (no peak)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import towedwheel.nonlinear.simulate  # noqa: F401  (the module, not the function)

S = sys.modules["towedwheel.nonlinear.simulate"]


def padded_reference(t: np.ndarray, y: np.ndarray) -> float | None:
    """The definition: the whole x16 padded transform, parabolic interpolation of the
    log magnitude at its largest bin (the mean's bin set to zero)."""
    dt = (t[-1] - t[0]) / (len(t) - 1)
    yy = (y - np.mean(y)) * np.hanning(len(y))
    nfft = 1 << int(math.ceil(math.log2(16 * len(y))))
    spec = np.abs(np.fft.rfft(yy, nfft))
    spec[0] = 0.0
    j = int(np.argmax(spec))
    if spec[j] == 0.0:
        return None
    s = 0.0
    if 0 < j < len(spec) - 1:
        a, b, c = (np.log(spec[j - 1] + 1e-300), np.log(spec[j]),
                   np.log(spec[j + 1] + 1e-300))
        den = a - 2 * b + c
        s = 0.5 * (a - c) / den if den != 0 else 0.0
    return float((j + s) / (nfft * dt))


def signals(seed: int = 3, count: int = 240):
    rng = np.random.default_rng(seed)
    for i in range(count):
        n = int(rng.integers(16, 4000))
        dt = float(rng.uniform(1e-4, 1e-1))
        t = np.arange(n) * dt
        kind = i % 6
        if kind == 0:                                   # one sinusoid, any frequency
            y = np.sin(2 * np.pi * rng.uniform(0, 0.5 / dt) * t + rng.uniform(0, 6))
        elif kind == 1:                                 # the peak in the first bins
            y = np.sin(2 * np.pi * rng.uniform(0.05, 1.5) / t[-1] * t) + 0.3 * t / t[-1]
        elif kind == 2:                                 # two lobes of nearly equal height
            f1, f2 = rng.uniform(0, 0.5 / dt, 2)
            y = np.sin(2 * np.pi * f1 * t) + rng.uniform(0.97, 1.03) * np.sin(2 * np.pi * f2 * t)
        elif kind == 3:                                 # a growing oscillation with noise
            y = (np.exp(rng.uniform(0, 3) * t / t[-1]) * np.sin(2 * np.pi * rng.uniform(2, 40)
                 / t[-1] * t) + 0.01 * rng.normal(size=n))
        elif kind == 4:                                 # noise: no dominant peak
            y = rng.normal(size=n)
        else:                                           # at Nyquist
            y = np.cos(np.pi * np.arange(n)) + 0.1 * rng.normal(size=n)
        yield i, t, y


def test_spectral_peak_equals_the_padded_transform():
    # tolerance 1e-9 relative: the direct sums and the transform round differently
    # (measured: 6e-12 at worst over 2500 signals), and the parabola's denominator, a
    # second difference of log magnitudes on the fine grid, amplifies that rounding
    worst = 0.0
    for i, t, y in signals():
        ref, got = padded_reference(t, y), S.spectral_peak(t, y)
        assert got is not None and ref is not None, i
        worst = max(worst, abs(got - ref) / ref)
        assert got == pytest.approx(ref, rel=1e-9, abs=0.0), (i, len(t), ref, got)
    assert worst < 1e-9


def test_spectral_peak_without_a_peak_too_short_or_not_finite():
    t = np.arange(100) * 0.01
    assert S.spectral_peak(t, np.full(100, 2.5)) is None      # constant: no peak
    assert S.spectral_peak(t[:15], np.sin(t[:15])) is None     # fewer than 16 samples
    y = np.sin(t)
    y[7] = np.nan
    with pytest.raises(ValueError, match="1 non-finite sample"):  # not a silent NaN
        S.spectral_peak(t, y)


def test_both_paths_are_taken():
    # the direct sums for a dominant peak, the padded transform for noise: count them
    calls = {"fft_sizes": []}
    real = np.fft.rfft

    def spy(a, n=None, *args, **kw):
        calls["fft_sizes"].append(n)
        return real(a, n, *args, **kw)

    t = np.arange(3000) * 1e-3
    nfft = 1 << int(math.ceil(math.log2(16 * 3000)))
    np.fft.rfft = spy
    try:
        S.spectral_peak(t, np.sin(2 * np.pi * 7.3 * t))
        direct = list(calls["fft_sizes"])
        calls["fft_sizes"].clear()
        S.spectral_peak(t, np.random.default_rng(0).normal(size=3000))
        noise = list(calls["fft_sizes"])
    finally:
        np.fft.rfft = real
    assert direct == [nfft // 4]                 # the coarse transform only
    assert noise == [nfft // 4, nfft]            # then the padded one
