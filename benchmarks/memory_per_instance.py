#!/usr/bin/env python3
"""Memory per instantiate/free cycle of the project's FMUs (issue 21, item 4).

    python benchmarks/memory_per_instance.py [--dist dist] [--cycles 1000]
                                             [--fmus TowedWheel TowedWheelNative ...]

For each FMU a fresh plain subprocess runs ``--cycles`` cycles of fmpy's FMU2Slave (or
FMU3Slave for fmi3/TowedWheelNative.fmu): instantiate, setupExperiment, initialise,
one doStep, terminate, freeInstance.  It measures the process's resident set size
(/proc/self/statm; in a run without tracemalloc, whose own bookkeeping would count) and,
in a second run, the Python heap (tracemalloc, after gc.collect()) after a warm-up of
``--warmup`` cycles and at the end; prints the growth per cycle of both, the length of
sys.path (pythonfmu 0.7.0 inserts the resources folder at every instantiation) and the
Python allocation sites that grew most (tracemalloc snapshot difference).  Numbers, not
timings; nothing is asserted (tests/test_fmu_exit.py bounds the growth).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FMUS = ("TowedWheel", "TowedWheelNative", "fmi3/TowedWheelNative", "TowingCar",
        "TowingVehicle", "TyreModels")

CHILD = (HERE / "_child_start.py").read_text() + r"""
import gc, json, os, sys, tracemalloc
from fmpy import extract
from fmpy.model_description import read_model_description
fmu, n, warm, trace = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1"
d = extract(fmu)
md = read_model_description(d)
mid = md.coSimulation.modelIdentifier
fmi3 = md.fmiVersion.startswith("3")
if fmi3:
    from fmpy.fmi3 import FMU3Slave as Slave
else:
    from fmpy.fmi2 import FMU2Slave as Slave
page = os.sysconf("SC_PAGE_SIZE")

def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * page

def cycle(i):
    s = Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=mid, instanceName=f"c{i}")
    start(s, fmi3)
    s.doStep(0.0, 1e-3)
    s.terminate()
    s.freeInstance()

def heap():
    return (tracemalloc.get_traced_memory()[0], tracemalloc.take_snapshot()) if trace \
        else (0, None)

if trace:
    tracemalloc.start(8)
for i in range(warm):
    cycle(i)
gc.collect()
r0, (m0, snap0) = rss(), heap()
for i in range(warm, n):
    cycle(i)
gc.collect()
r1, (m1, snap1) = rss(), heap()
top = []
for st in (snap1.compare_to(snap0, "lineno")[:5] if trace else []):
    fr = st.traceback[0]
    top.append([f"{os.path.basename(fr.filename)}:{fr.lineno}", st.size_diff, st.count_diff])
print(json.dumps({"cycles": n - warm, "rss_per_cycle": (r1 - r0) / (n - warm),
                  "py_per_cycle": (m1 - m0) / (n - warm), "rss_end": r1, "py_end": m1,
                  "top": top, "sys_path": len(sys.path)}))
"""


def measure(fmu: Path, cycles: int, warmup: int = 100, trace: bool = True,
            timeout: float = 1800.0) -> dict:
    """Growth per cycle (RSS and, with ``trace``, the Python heap by tracemalloc, in
    bytes) of ``cycles`` cycles after ``warmup``, in a fresh subprocess (tracemalloc's own
    bookkeeping inflates the RSS: measure the RSS without it)."""
    with tempfile.TemporaryDirectory(prefix="mem_cycles_") as tmp:
        script = Path(tmp) / "child.py"
        script.write_text(CHILD)
        env = dict(os.environ)
        env.setdefault("MPLBACKEND", "Agg")
        p = subprocess.run([sys.executable, str(script), str(fmu), str(cycles + warmup),
                            str(warmup), "1" if trace else "0"], capture_output=True,
                           text=True, timeout=timeout,
                           env=env, cwd=str(ROOT))
    if p.returncode != 0:
        raise RuntimeError(f"{fmu}: exit status {p.returncode}\n{p.stderr[-2000:]}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["fmu"] = str(fmu)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    ap.add_argument("--cycles", type=int, default=1000)
    ap.add_argument("--warmup", type=int, default=100)
    ap.add_argument("--fmus", nargs="+", default=["TowedWheel", "TowedWheelNative",
                                                  "fmi3/TowedWheelNative"], choices=FMUS)
    args = ap.parse_args(argv)
    rows = []
    for name in args.fmus:
        fmu = Path(args.dist) / f"{name}.fmu"
        if not fmu.is_file():
            print(f"memory_per_instance: {fmu} not found (python build_fmu.py)", file=sys.stderr)
            return 2
        plain = measure(fmu, args.cycles, args.warmup, trace=False)
        r = measure(fmu, args.cycles, args.warmup, trace=True)
        rows.append((name, plain, r))
        print(f"{name}: {plain['rss_per_cycle']:.0f} B RSS (no tracemalloc) and "
              f"{r['py_per_cycle']:.0f} B Python heap per cycle over {r['cycles']} cycles; "
              f"sys.path {plain['sys_path']} entries; top growth {r['top'][:3]}", flush=True)
    print()
    print("| FMU | cycles | RSS per cycle | Python heap per cycle (tracemalloc) | RSS at the "
          "end | sys.path entries |")
    print("|---|---|---|---|---|---|")
    for name, plain, r in rows:
        print(f"| {name} | {r['cycles']} | {plain['rss_per_cycle'] / 1024:.2f} KiB | "
              f"{r['py_per_cycle'] / 1024:.2f} KiB | {plain['rss_end'] / 2 ** 20:.1f} MiB | "
              f"{plain['sys_path']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
