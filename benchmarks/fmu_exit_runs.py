#!/usr/bin/env python3
"""Plain subprocess runs of an FMU through fmpy, counting the exit codes (issue 11: 30 runs
of TowedWheelNative.fmu with 0 exit aborts).

Each run is a fresh ``python -c`` that simulates the FMU with ``fmpy.simulate_fmu`` and
leaves normally (no ``os._exit``), so library destructors at interpreter exit run.

    python benchmarks/fmu_exit_runs.py [--fmu dist/TowedWheelNative.fmu] [--runs 30]
"""

from __future__ import annotations

import argparse
import collections
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CODE = """
import fmpy
r = fmpy.simulate_fmu({fmu!r}, stop_time={t_end!r}, output_interval=1e-3,
                      start_values={{"psidot0": -2.0}}, output=["psi", "W_slip"])
print(repr(float(r["psi"][-1])))
"""


def run(fmu: Path, runs: int, t_end: float) -> collections.Counter:
    codes = collections.Counter()
    last = set()
    for _ in range(runs):
        r = subprocess.run([sys.executable, "-c", CODE.format(fmu=str(fmu), t_end=t_end)],
                           capture_output=True, text=True, timeout=600)
        codes[r.returncode] += 1
        if r.returncode == 0:
            last.add(r.stdout.strip())
        else:
            print(f"exit code {r.returncode}: {r.stderr.strip()[-300:]}", file=sys.stderr)
    if len(last) > 1:
        print(f"runs disagree: final psi {sorted(last)}", file=sys.stderr)
        codes["disagree"] += 1
    return codes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default=str(ROOT / "dist" / "TowedWheelNative.fmu"))
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--t-end", type=float, default=2.0)
    args = ap.parse_args(argv)
    codes = run(Path(args.fmu), args.runs, args.t_end)
    bad = sum(n for c, n in codes.items() if c != 0)
    print(f"{Path(args.fmu).name}: exit codes {dict(codes)}")
    print(f"{args.runs} runs, {bad} non-zero exit codes")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
