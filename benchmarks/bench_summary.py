"""The library run's Python part (eleventh session): the summary's frequency and the
output columns, against their former code timed in the same run.

    python benchmarks/bench_summary.py [--repeat 7]

``simulate()`` records every step; at the envelope's defaults its Python part took 20-30 %
of the wall time (cProfile, the tenth session's tree): the x16 zero-padded transform of
the summary's spectral peak (``spectral_peak``: 120 ms of the castor's 600 ms) and a
strided copy per output column.  Timed here, each the best of ``--repeat``, on windows
of the envelope runs' lengths (steps of the rule's dt in the summary's window; the
signal a growing sinusoid with 1 % noise, as psi):

- the frequency's transform: ``_padded_peak`` (a 4x coarser transform and direct sums of
  the padded bins around its candidates) against the padded transform itself (the
  former code's), the same largest bin, with the relative difference of the three bins
  the parabola reads (the whole ``spectral_peak`` against the definition:
  tests/test_spectral_peak.py);
- the columns: the core's rows transposed block by block (``simulate``'s
  ``_RUN_BLOCK`` rows) against one strided copy per column of the whole record.

Run on a quiet machine (a second job on the 2-core machine halves the numbers).
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)

import argparse
import math
import sys
import time

import numpy as np

import towedwheel.nonlinear.simulate  # noqa: F401  (the module, not the function)

S = sys.modules["towedwheel.nonlinear.simulate"]
NOUT = len(S.OUTPUT_NAMES)
# (set, samples): the summary's window (12 s, or the whole run when shorter) at the
# rule's dt of each envelope set (benchmarks/bench_envelope.py prints n and dt)
SIZES = (("nose gear 1 s", 13438), ("caravan 4 s", 17857), ("point M 12 s", 36000),
         ("rig 12 s", 67800), ("castor 2 s", 174278))


def padded_bins(yy: np.ndarray, nfft: int) -> tuple[int, np.ndarray]:
    """The former code's transform: the whole x16 padded spectrum, its largest bin j >= 1
    and the bins around it (what ``_padded_peak`` returns)."""
    spec = np.abs(np.fft.rfft(yy, nfft))
    spec[0] = 0.0
    j = int(np.argmax(spec))
    return j, spec[j - 1:j + 2]


def best(f, repeat: int) -> float:
    w = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        w = min(w, time.perf_counter() - t0)
    return w


def columns_blocked(rows: np.ndarray) -> dict:
    n = rows.shape[0]
    cols = np.empty((NOUT, n))
    block = np.empty((S._RUN_BLOCK, NOUT))
    for s in range(0, n, S._RUN_BLOCK):
        m = min(S._RUN_BLOCK, n - s)
        block[:m] = rows[s:s + m]          # stands in for the core writing the block
        cols[:, s:s + m] = block[:m].T
    return {j: cols[j] for j in range(NOUT)}


def columns_strided(rows: np.ndarray) -> dict:
    rec = np.empty_like(rows)
    rec[:] = rows                          # the core writing the whole record
    return {j: rec[:, j].copy() for j in range(NOUT)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    print("| window | samples | peak bins: padded rfft [ms] | _padded_peak [ms] | ratio | "
          "bins' rel. difference | columns: strided [ms] | blocked [ms] | ratio |")
    print("|" + "---|" * 9)
    for name, n in SIZES:
        t = np.arange(n) * (2.0 / n)
        y = np.exp(0.3 * t) * np.sin(2 * np.pi * 7.3 * t) + 0.01 * rng.normal(size=n)
        yy = (y - np.mean(y)) * np.hanning(n)
        nfft = 1 << int(math.ceil(math.log2(16 * n)))
        (j_old, b_old), (j_new, b_new) = padded_bins(yy, nfft), S._padded_peak(yy, nfft)
        assert j_old == j_new, (name, j_old, j_new)
        diff = float(np.max(np.abs(b_new - b_old) / b_old))
        w_old = best(lambda: padded_bins(yy, nfft), a.repeat)
        w_new = best(lambda: S._padded_peak(yy, nfft), a.repeat)
        rows = rng.normal(size=(n, NOUT))
        c_old = best(lambda: columns_strided(rows), a.repeat)
        c_new = best(lambda: columns_blocked(rows), a.repeat)
        print(f"| {name} | {n} | {w_old * 1e3:.2f} | {w_new * 1e3:.2f} | "
              f"{w_old / w_new:.2f}x | {diff:.1e} | "
              f"{c_old * 1e3:.2f} | {c_new * 1e3:.2f} | {c_old / c_new:.2f}x |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
