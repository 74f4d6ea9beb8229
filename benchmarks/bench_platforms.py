#!/usr/bin/env python3
"""What the FMI 3.0 FMU and the win64 DLL cost, against their FMI 2.0 / Linux baselines
measured in the same run (issue 21).

    python benchmarks/bench_platforms.py [--dist dist] [--t-end 20] [--repeat 3]

Rows (20 s at M with sliding, communication step 1 ms, best of --repeat):
- fmpy.simulate_fmu of TowedWheelNative.fmu (FMI 2.0: the baseline) and of
  fmi3/TowedWheelNative.fmu (FMI 3.0, the same core; q not recorded), and of the FMI 3.0
  FMU recording the array q (150 values per sample);
- the C host fmu_src/native/host.c on Linux (the baseline) and, cross-compiled with
  mingw-w64, under Wine (where both are installed): the stepping loop's wall time as the
  host prints it.
Prints a table of seconds and ratios to the row's baseline.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "fmu_src"))


def _fmpy(fmu: Path, t_end: float, output: list[str]) -> float:
    import fmpy
    t0 = time.perf_counter()
    fmpy.simulate_fmu(str(fmu), stop_time=t_end, output_interval=1e-3,
                      start_values={"psidot0": -2.0}, output=output)
    return time.perf_counter() - t0


def _host(cmd: list[str], env: dict) -> float:
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-1000:])
    return float(r.stderr.strip().splitlines()[-1].split()[1])


def main(argv=None) -> int:
    import fmpy
    import towedwheel.fmu_build as builder
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    dist = Path(args.dist)
    f2, f3 = dist / "TowedWheelNative.fmu", dist / "fmi3" / "TowedWheelNative.fmu"
    for f in (f2, f3):
        if not f.is_file():
            print(f"bench_platforms: {f} not found (python build_fmu.py)", file=sys.stderr)
            return 2
    best = lambda f: min(f() for _ in range(args.repeat))  # noqa: E731
    out = ["psi", "W_slip", "P_slip"]
    rows = []
    base = best(lambda: _fmpy(f2, args.t_end, out))
    rows.append(("fmpy, TowedWheelNative.fmu (FMI 2.0)", base, base))
    rows.append(("fmpy, fmi3/TowedWheelNative.fmu (FMI 3.0)",
                 best(lambda: _fmpy(f3, args.t_end, out)), base))
    rows.append(("fmpy, FMI 3.0 with the array q (150 values)",
                 best(lambda: _fmpy(f3, args.t_end, out + ["q"])), base))
    with tempfile.TemporaryDirectory(prefix="bench_platforms_") as tmp:
        tmp = Path(tmp)
        d = tmp / "fmu"
        fmpy.extract(str(f2), str(d))
        host = tmp / "host"
        subprocess.run(builder.host_command(host), check=True)
        env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
        args_h = [str(args.t_end), "0.001", "-2.0", "-", "quiet"]
        hb = best(lambda: _host([str(host), str(d), *args_h], env))
        rows.append(("C host, Linux (linux64 .so)", hb, hb))
        if shutil.which(builder.MINGW64) and shutil.which("wine") and \
                (d / "binaries" / "win64").is_dir():
            exe = tmp / "host.exe"
            subprocess.run(builder.host_command(exe, builder.MINGW64), check=True)
            wenv = dict(os.environ, WINEPREFIX=str(tmp / "wine"), WINEDEBUG="-all",
                        WINEDLLOVERRIDES="mscoree,mshtml=")
            wd = "Z:" + str(d.resolve()).replace("/", "\\")
            _host(["wine", str(exe), wd, *args_h], wenv)          # the prefix, once
            rows.append(("C host, Windows DLL under Wine (win64 .dll)",
                         best(lambda: _host(["wine", str(exe), wd, *args_h], wenv)), hb))
        else:
            print("bench_platforms: no mingw-w64 or Wine: the Wine row is left out",
                  file=sys.stderr)
    print(f"| {args.t_end:g} s at M, 1 ms | seconds (best of {args.repeat}) | ratio to "
          f"its baseline |")
    print("|---|---|---|")
    for name, t, b in rows:
        print(f"| {name} | {t:.4f} | {t / b:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
