#!/usr/bin/env python3
"""Mutated serialised FMU states against a sanitizer build of TowedWheelNative (issue 21).

    python benchmarks/fuzz_states.py [--count 100000] [--seeds 1 2 3] [--keep DIR]

Compiles the native FMU's FMI 2.0 binary (fmi2Functions.c, tw_fmu.c, tw_model.c and the
core's files: NATIVE_SOURCES) and the C harness ``benchmarks/fuzz_states.c`` with
AddressSanitizer and UndefinedBehaviorSanitizer (float-cast-overflow included: the
double-to-int conversions the issue found), every report fatal
(``-fno-sanitize-recover=all``), and runs the harness ``--count`` times per seed: bit
flips, truncations, random bytes, header edits, foreign states and re-signed edits (a
recomputed checksum) of a state taken at 3 s while sliding (what the harness checks: its
header comment). A run passes when the harness exits 0 (no failure, no sanitizer report,
no leak). Prints the counts; exit status 1 if any run failed.

The test suite runs a short version (tests/test_state_fuzz.py); this is the long run.
Not a timing benchmark.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "fmu_src"))

SANITIZE = ["-g", "-O1", "-fno-omit-frame-pointer",
            "-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all"]
REPORT = ("runtime error", "AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer")


def build(workdir: Path) -> tuple[Path, Path]:
    """The sanitizer builds of the FMU binary and the harness in workdir."""
    import towedwheel.fmu_build as builder
    so, warnings = builder.compile_native(builder.NATIVE, workdir / "TowedWheelNative_san.so",
                                          "gcc", builder.NATIVE_SOURCES, tuple(SANITIZE))
    exe = workdir / "fuzz_states"
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", *SANITIZE,
           f"-I{builder.fmi_include_dir()}", f"-I{builder.NATIVE}", str(HERE / "fuzz_states.c"),
           "-o", str(exe), "-ldl"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"compiling the harness failed:\n{' '.join(cmd)}\n{r.stderr}")
    return so, exe


def run(so: Path, exe: Path, count: int, seed: int, timeout: float = 3600.0) -> dict:
    """One harness run: its counts, exit status and any sanitizer report."""
    env = dict(os.environ)
    env["ASAN_OPTIONS"] = "detect_leaks=1:abort_on_error=0:halt_on_error=1"
    env["UBSAN_OPTIONS"] = "print_stacktrace=1:halt_on_error=1"
    p = subprocess.run([str(exe), str(so), str(count), str(seed)], capture_output=True,
                       text=True, timeout=timeout, env=env)
    if "ReserveShadowMemoryRange failed" in p.stderr:
        raise RuntimeError("AddressSanitizer cannot reserve its shadow memory: the process "
                           "has a virtual-memory limit (ulimit -v); run without it")
    out = {"seed": seed, "returncode": p.returncode, "stdout": p.stdout.strip(),
           "stderr": p.stderr[-3000:],
           "sanitizer_reports": sum(p.stderr.count(s) for s in REPORT[:1])
           + sum(1 for s in REPORT[1:] if f"ERROR: {s}" in p.stderr)}
    m = re.search(r"tried (\d+) refused (\d+) \(deserialise (\d+), set (\d+)\) "
                  r"accepted-identical (\d+) accepted-resigned (\d+) \(steps ok (\d+) "
                  r"discard (\d+) error (\d+)\) runs-checked (\d+) failures (\d+)", p.stdout)
    if m:
        keys = ("tried", "refused", "refused_deserialise", "refused_set", "identical",
                "resigned_accepted", "steps_ok", "steps_discard", "steps_error",
                "runs_checked", "failures")
        out.update({k: int(v) for k, v in zip(keys, m.groups())})
    c = re.search(r"corrupted (\d+) refused (\d+) \| re-signed (\d+) refused (\d+) \| "
                  r"foreign (\d+) refused (\d+)", p.stdout)
    if c:
        out.update({k: int(v) for k, v in zip(
            ("corrupted", "corrupted_refused", "resigned", "resigned_refused", "foreign",
             "foreign_refused"), c.groups())})
    out["ok"] = p.returncode == 0 and bool(m) and bool(c) and out.get("failures", 1) == 0 \
        and out["sanitizer_reports"] == 0 and out["corrupted"] == out["corrupted_refused"] \
        and out["foreign"] == out["foreign_refused"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=100000, help="mutated states per seed")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--keep", default=None, help="build into this folder (kept)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="fuzz_states_") as tmp:
        wd = Path(args.keep or tmp)
        wd.mkdir(parents=True, exist_ok=True)
        so, exe = build(wd)
        rows = [run(so, exe, args.count, s) for s in args.seeds]
    print("| seed | tried | refused | corrupted: refused | foreign: refused | re-signed: "
          "refused, ran | identical | failures | sanitizer reports | exit |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['seed']} | {r.get('tried', '-')} | {r.get('refused', '-')} | "
              f"{r.get('corrupted', '-')}: {r.get('corrupted_refused', '-')} | "
              f"{r.get('foreign', '-')}: {r.get('foreign_refused', '-')} | "
              f"{r.get('resigned', '-')}: {r.get('resigned_refused', '-')}, "
              f"{r.get('resigned_accepted', '-')} | {r.get('identical', '-')} | "
              f"{r.get('failures', '-')} | {r['sanitizer_reports']} | {r['returncode']} |")
    for r in rows:
        if not r["ok"]:
            print(f"\nseed {r['seed']}: not clean\n{r['stdout']}\n{r['stderr']}")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
