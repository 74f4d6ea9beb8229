"""No silent fallback (issue 14, item 5): where a value cannot be computed, the code
raises a clear error or records why it is missing; each path is exercised here."""

import math

import numpy as np
import pytest

from towedwheel.linear.roots import RootOnContourError
from towedwheel.params import load_params, to_dimensionless


def test_harness_real_mode_accepted_only_for_a_real_dominant_root():
    """The tyre harness's growth fit: an oscillation too short to fit is an error that
    says to run longer; a one-signed exponential is a real root (rate, 0 Hz, 'real');
    a one-signed non-exponential signal is an error."""
    from towedwheel.tyres.harness import HarnessError, _real_mode
    t = np.linspace(0.0, 4.0, 801)
    rate, f, res = _real_mode(t, 1e-3 * np.exp(-0.7 * t), "fit failed")
    assert rate == pytest.approx(-0.7, rel=1e-9) and f == 0.0 and res < 1e-9
    with pytest.raises(HarnessError, match="changes sign.*run longer"):
        _real_mode(t, np.sin(2 * math.pi * 0.3 * t), "fewer than two periods")
    with pytest.raises(HarnessError, match="not linear"):
        _real_mode(t, 1.0 + 0.5 * np.sin(2 * math.pi * 1.5 * t), "fit failed")


def test_speed_curve_records_why_a_point_is_missing(monkeypatch, table1_path):
    """The benchmark's root-against-speed curve: a speed whose rightmost root lies on the
    counting contour is left out with its reason; any other error propagates."""
    from towedwheel.tyres import analysis, benchmark
    p = load_params(table1_path)
    d = to_dimensionless(p)
    cfg = benchmark.BenchmarkConfig(n_v_plot=5)
    real = analysis.rightmost
    calls = {"n": 0}

    def flaky(model, V, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise RootOnContourError("a root on the contour (test)", 0j)
        return real(model, V, *a, **k)

    monkeypatch.setattr(analysis, "rightmost", flaky)
    out = benchmark._along_v("stretched_string", p, d, cfg)
    assert np.isnan(out["re_per_s"][2]) and np.isfinite(out["re_per_s"][[0, 1, 3, 4]]).all()
    assert len(out["missing"]) == 1 and "RootOnContourError" in out["missing"][0]["reason"]
    assert out["missing"][0]["v"] == pytest.approx(out["v"][2])

    def broken(*a, **k):
        raise ValueError("a bug, not a boundary")

    monkeypatch.setattr(analysis, "rightmost", broken)
    with pytest.raises(ValueError, match="a bug"):
        benchmark._along_v("stretched_string", p, d, cfg)
