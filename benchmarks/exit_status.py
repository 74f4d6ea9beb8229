#!/usr/bin/env python3
"""Exit status of host processes that ran an FMU of this project (issues 10, 21).

    python benchmarks/exit_status.py [--dist dist] [--fmpy 30] [--cli 30] [--cosim 10]
                                     [--workers 2] [--fmus TowedWheel TowingCar TyreModels TowingVehicle]

Runs, per FMU, plain subprocesses as a user would (no ``os._exit``, nothing special at
the end): ``--fmpy`` Python scripts calling ``fmpy.simulate_fmu`` on the .fmu file, ``--cli``
``fmpy simulate FILE.fmu`` calls, ``--cosim`` Python scripts running the FMU alone in
OSP libcosim (``libcosimpy``; FMI 2.0 only) and ``--ecos`` ones running it in NTNU's ecos
(``ecospy``), each a 0.5 s simulation.  The FMUs: the pythonfmu ones (FMUS) and the
native TowedWheelNative.fmu and TowingVehicleNative.fmu, FMI 2.0 and 3.0 (NATIVE_FMUS).
A run is clean when its exit status is 0 and its stderr names no heap corruption; the
table counts the others
(an abort is SIGABRT, exit status -6, typically with "corrupted double-linked list").

``--cycles`` instantiates, initialises, steps and frees each FMU that many times in one
process (pythonfmu 0.7.0's ``findClass`` drops a borrowed reference to the slave module's
``__dict__`` on each instantiation; the row checks that the process survives and that the
dict's reference count never falls below its first value).

Not a timing benchmark: the numbers are counts of failures; it prints a table and
returns status 1 when any run was not clean.  The default test suite runs a small version
of the same children (``tests/test_fmu_exit.py``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FMUS = ("TowedWheel", "TowingCar", "TyreModels", "TowingVehicle")     # pythonfmu
NATIVE_FMUS = ("TowedWheelNative", "fmi3/TowedWheelNative",             # C, FMI 2.0 and 3.0
               "TowingVehicleNative", "fmi3/TowingVehicleNative")
# stderr text that marks a corrupted heap or a crash even when the status is 0
BAD_STDERR = ("corrupted", "double free", "free():", "malloc():", "Segmentation fault",
              "Fatal Python error", "Aborted")

FMPY_CHILD = """\
import sys
import fmpy
res = fmpy.simulate_fmu(sys.argv[1], stop_time=0.5, output_interval=0.01)
print(len(res))
"""

COSIM_CHILD = """\
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
ex = CosimExecution.from_step_size(step_size=int(1e7))
slave = CosimLocalSlave(fmu_path=sys.argv[1], instance_name="s")
assert ex.add_local_slave(local_slave=slave) >= 0
assert ex.simulate_until(target_time=int(0.5e9))
print(ex.status().current_time)
"""

ECOS_CHILD = """\
import sys
from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure
EcosLib.set_log_level("warn")
with EcosSimulationStructure() as ss:
    ss.add_model("s", sys.argv[1])
    with EcosSimulation(structure=ss, step_size=0.01) as sim:
        sim.init()
        sim.step_until(0.5)
        print(sim.get_time())
        sim.terminate()
"""

CYCLES_CHILD = (HERE / "_child_start.py").read_text() + """
import sys
from fmpy import extract
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import read_model_description
fmu, n = sys.argv[1], int(sys.argv[2])
d = extract(fmu)
md = read_model_description(d)
mid = md.coSimulation.modelIdentifier
refs = []
for i in range(n):
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=mid, instanceName=f"c{i}")
    start(s)
    s.doStep(0.0, 1e-3)
    s.terminate()
    refs.append(sys.getrefcount(sys.modules[mid].__dict__))
    s.freeInstance()
print("module dict references first/min/last", refs[0], min(refs), refs[-1])
"""


def cycles(fmu: Path, n: int) -> tuple[int, list[int], str]:
    """``n`` instantiate/initialise/step/free cycles of ``fmu`` in one plain subprocess.

    pythonfmu 0.7.0's ``findClass`` releases a borrowed reference to the slave module's
    ``__dict__`` on every instantiation; the dict must stay referenced.  Returns the exit
    status, the slave module dict's reference counts (first, min, last) and stderr.
    """
    with tempfile.TemporaryDirectory(prefix="exit_cycles_") as tmp:
        script = Path(tmp) / "cycles_child.py"
        script.write_text(CYCLES_CHILD)
        rc, out, err = run_child([sys.executable, str(script), str(fmu), str(n)],
                                 with_stdout=True)
    nums = [int(x) for x in out.split()[-3:]] if rc == 0 else []
    return rc, nums, err


def _child_env() -> dict:
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    return env


def command(kind: str, fmu: Path, workdir: Path) -> list[str]:
    """The command line of one child of ``kind`` ('fmpy', 'cli', 'cosim' or 'ecos')."""
    if kind == "fmpy":
        script = workdir / "fmpy_child.py"
        script.write_text(FMPY_CHILD)
        return [sys.executable, str(script), str(fmu)]
    if kind == "cosim":
        script = workdir / "cosim_child.py"
        script.write_text(COSIM_CHILD)
        return [sys.executable, str(script), str(fmu)]
    if kind == "ecos":
        script = workdir / "ecos_child.py"
        script.write_text(ECOS_CHILD)
        return [sys.executable, str(script), str(fmu)]
    if kind == "cli":
        # the console script 'fmpy' of this interpreter, as a user types it
        exe = Path(sys.executable).with_name("fmpy")
        head = [str(exe)] if exe.is_file() else [sys.executable, "-m", "fmpy"]
        return head + ["simulate", str(fmu),
                "--stop-time", "0.5", "--output-interval", "0.01",
                "--output-file", str(workdir / f"{fmu.stem}_cli.csv")]
    raise ValueError(f"kind must be 'fmpy', 'cli', 'cosim' or 'ecos', got {kind!r}")


def run_child(cmd: list[str], timeout: float = 300.0, with_stdout: bool = False):
    """(exit status, stderr) of one plain subprocess (with stdout in the middle if asked)."""
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                       env=_child_env(), cwd=str(ROOT))
    return (p.returncode, p.stdout, p.stderr) if with_stdout else (p.returncode, p.stderr)


def is_clean(rc: int, stderr: str) -> bool:
    return rc == 0 and not any(s in stderr for s in BAD_STDERR)


def count(fmu: Path, kind: str, n: int, workers: int = 2) -> dict:
    """Run ``n`` children of ``kind`` on ``fmu``: counts and the first bad stderr."""
    with tempfile.TemporaryDirectory(prefix="exit_status_") as tmp:
        cmd = command(kind, fmu, Path(tmp))
        with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
            results = list(pool.map(lambda _: run_child(cmd), range(n)))
    bad = [(rc, err) for rc, err in results if not is_clean(rc, err)]
    return {"fmu": fmu.stem, "kind": kind, "runs": n, "not_clean": len(bad),
            "aborts": sum(1 for rc, _ in results if rc == -6),
            "statuses": sorted({rc for rc, _ in results}),
            "first_bad_stderr": bad[0][1][-600:] if bad else ""}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Count unclean exits of host processes that "
                                             "ran this project's pythonfmu FMUs.")
    ap.add_argument("--dist", default=str(ROOT / "dist"),
                    help="folder with the FMUs built by build_fmu.py --car --tyres")
    ap.add_argument("--fmus", nargs="+", default=list(FMUS + NATIVE_FMUS),
                    choices=FMUS + NATIVE_FMUS, help="FMUs to run (default: all)")
    ap.add_argument("--fmpy", type=int, default=30, help="plain fmpy scripts per FMU")
    ap.add_argument("--cli", type=int, default=30, help="'fmpy simulate' calls per FMU")
    ap.add_argument("--cosim", type=int, default=10,
                    help="plain libcosimpy scripts per FMU (FMI 2.0 FMUs)")
    ap.add_argument("--ecos", type=int, default=10, help="plain ecospy scripts per FMU")
    ap.add_argument("--cycles", type=int, default=1000,
                    help="instantiate/free cycles in one process per FMU (0: skip)")
    ap.add_argument("--workers", type=int, default=2, help="children run at a time")
    args = ap.parse_args(argv)
    rows = []
    for name in args.fmus:
        fmu = Path(args.dist) / f"{name}.fmu"
        if not fmu.is_file():
            print(f"exit_status: {fmu} not found (python build_fmu.py --car --tyres)",
                  file=sys.stderr)
            return 2
        kinds = (("fmpy", args.fmpy), ("cli", args.cli), ("ecos", args.ecos)) + (
            () if name.startswith("fmi3/") else (("cosim", args.cosim),))  # libcosim: FMI 2
        for kind, n in kinds:
            if n > 0:
                rows.append(count(fmu, kind, n, args.workers))
                r = rows[-1]
                print(f"{r['fmu']:<11} {r['kind']:<6} {r['runs']:>4} runs  "
                      f"{r['not_clean']:>3} not clean  {r['aborts']:>3} SIGABRT  "
                      f"statuses {r['statuses']}", flush=True)
        if args.cycles > 0 and name in FMUS:
            rc, nums, err = cycles(fmu, args.cycles)
            ok = is_clean(rc, err) and len(nums) == 3 and nums[1] >= nums[0]
            rows.append({"fmu": name, "kind": f"{args.cycles} cycles", "runs": 1,
                         "not_clean": 0 if ok else 1, "aborts": int(rc == -6),
                         "statuses": [rc], "first_bad_stderr": "" if ok else err[-600:]})
            print(f"{name:<11} {args.cycles} instantiate/free cycles: exit status {rc}, "
                  f"slave module dict references first/min/last {nums}", flush=True)
    print()
    print("| FMU | host | runs | not clean | SIGABRT |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['fmu']} | {r['kind']} | {r['runs']} | {r['not_clean']} | {r['aborts']} |")
    for r in rows:
        if r["first_bad_stderr"]:
            print(f"\nfirst unclean stderr ({r['fmu']}, {r['kind']}):\n{r['first_bad_stderr']}")
    return 1 if any(r["not_clean"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
