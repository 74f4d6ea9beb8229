"""Benchmark of the linear analysis (issue: certified roots and a full Fig. 4 panel).

Prints a table: the certified rightmost-root evaluation against a naive baseline (Newton
from a grid of starting points, no certificate) at several points, and a full Fig. 4
panel (Sigma = 2, zeta = 0.01: boundaries + n_unstable on the label grid) against the
naive baseline computing the same counts. Both measured in the same run; the ratio is
what to read (absolute times depend on the machine's load).

    python benchmarks/bench_linear.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from towedwheel.linear.charts import PRESETS, chart_VL  # noqa: E402
from towedwheel.linear.roots import newton, rightmost, root_radius  # noqa: E402
from towedwheel.parallel import process_mapper  # noqa: E402
from towedwheel.params import DimensionlessParams as P  # noqa: E402


def naive_roots(p, n=24):
    """Baseline: Newton on D from an n x n grid of starts in the upper half-disc region."""
    R = root_radius(p)
    re = np.linspace(-1.0, R, n)
    im = np.linspace(0.0, R, n)
    starts = (re[None, :] + 1j * im[:, None]).ravel()
    lam, ok = newton(starts, p)
    lam = lam[ok]
    out = []
    for z in lam[np.argsort(-lam.real)]:
        if all(abs(z - w) > 1e-7 * (1 + abs(z)) for w in out):
            out.append(z)
    return np.array(out)


def naive_count(p):
    r = naive_roots(p)
    r = r[r.real > 0]
    return int(np.sum(np.where(np.abs(r.imag) > 1e-9, 2, 1)))


def timeit(fn, reps):
    fn()
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t0) / reps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller panel grid")
    args = ap.parse_args()
    pts = {"M (V=0.3, L=5, S=2, z=0.01)": P(V=0.3, L=5, Sigma=2, zeta=0.01, B=0),
           "rig v=0.6 m/s": P(V=0.321, L=7.595, Sigma=3.291, zeta=0.00716, B=260.5),
           "brush V=0.05, L=20": P(V=0.05, L=20, Sigma=0, zeta=0, B=0)}
    print("Certified rightmost root vs naive Newton grid (24 x 24 starts)")
    print(f"{'point':32s} {'certified [ms]':>15s} {'naive [ms]':>11s} {'ratio':>7s} "
          f"{'same rightmost':>15s}")
    for name, p in pts.items():
        tc = timeit(lambda: rightmost(p), 50)
        tn = timeit(lambda: naive_roots(p), 20)
        nr = naive_roots(p)[0]
        same = abs(complex(nr.real, abs(nr.imag)) - rightmost(p).rightmost) < 1e-8
        print(f"{name:32s} {tc * 1e3:15.2f} {tn * 1e3:11.2f} {tn / tc:7.2f} {str(same):>15s}")

    kw = dict(PRESETS["fig4"][1])
    if args.quick:
        kw["n_grid"] = (30, 25)
    print("\nFull Fig. 4 panel (Sigma = 2, zeta = 0.01): boundaries + certified counts")
    t0 = time.perf_counter()
    ch = chart_VL(**kw)
    t_panel = time.perf_counter() - t0
    t0 = time.perf_counter()
    _ = chart_VL(**dict(kw, n_grid=(1, 1)))  # boundaries only (and one count)
    t_bound = time.perf_counter() - t0
    gV, gL = ch.grid_V, ch.grid_L
    t0 = time.perf_counter()
    naive = np.array([[naive_count(P(V=float(V), L=float(L), Sigma=2.0, zeta=0.01, B=0.0))
                       for V in gV] for L in gL])
    t_naive = time.perf_counter() - t0
    known = ch.counts >= 0
    disagree = int(np.sum(naive[known] != ch.counts[known]))
    n = ch.counts.size
    print(f"{'task':44s} {'wall [s]':>9s} {'per point [ms]':>15s}")
    print(f"{'panel, certified (boundaries + counts)':44s} {t_panel:9.2f} "
          f"{(t_panel - t_bound) / n * 1e3:15.3f}")
    print(f"{'  of which boundaries (D-subdivision)':44s} {t_bound:9.2f} {'':>15s}")
    print(f"{'naive counts on the same grid':44s} {t_naive:9.2f} {t_naive / n * 1e3:15.3f}")
    with process_mapper(2) as m:
        t0 = time.perf_counter()
        ch2 = chart_VL(**dict(kw, mapper=m))
        t_par = time.perf_counter() - t0
    assert np.array_equal(ch2.counts, ch.counts)
    print(f"{'panel, certified, 2 worker processes':44s} {t_par:9.2f} {'':>15s}")
    print(f"ratio naive/certified counts: {t_naive / (t_panel - t_bound):.2f}; "
          f"grid points {n}; naive count wrong at {disagree} of them "
          f"(it misses roots: no certificate)")


if __name__ == "__main__":
    main()
