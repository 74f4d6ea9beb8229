"""FMU speed: the 20 s micro-shimmy run at M with sliding, one table from one run.

Rows (all measured in this run; the machine may be shared: read the ratios):
- native, batch: the solver's compiled batch runner over the whole run (the baseline);
- native, CoSimDriver: the same core's doStep called from a Python loop at step h;
- TowedWheelNative via fmpy: ``fmpy.simulate_fmu`` with output_interval h, 3 outputs and
  all outputs;
- TowedWheelNative via C host: ``fmu_src/native/host.c`` (dlopen, no Python), reading the
  3 outputs after every step; its own timer around the stepping loop;
- TowedWheel.fmu via fmpy: the pythonfmu FMU (it calls the same compiled core), 3 outputs;
- floors: an empty C FMU and an empty pythonfmu FMU through the same fmpy loop (doStep
  does nothing): the cost per communication step of fmpy (+ pythonfmu) that no FMU can
  avoid;
- instantiation, cold: a fresh process loads the FMU (FMU2Slave), instantiates,
  initialises and takes the first step (``import fmpy`` excluded).

Targets of issue 11: TowedWheelNative via fmpy at 1 ms with 3 outputs at least 4 times
faster than TowedWheel.fmu and at least 200 times real time; in the C host within 1.3 times
the native batch run; instantiation under 0.1 s cold.  Target of issue 25: TowedWheelNative
via fmpy at 1 ms (3 outputs) within 1.15 times fmpy's own floor (the empty C FMU) plus the
native batch run, i.e. the FMU adds at most 15 % to what fmpy and the core cost apart; the
last table prints that ratio at both steps.

    python benchmarks/bench_fmu.py [--t-end 20] [--reps 3] [--old-fmu PATH]

--old-fmu: also time an FMU built before the compiled core (e.g. main's
dist/TowedWheel.fmu with the numba kernels), warmed up once (numba compile excluded).
"""

from __future__ import annotations

import _common  # noqa: F401  (first: one BLAS thread, this tree's package)
import os

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src"))

import fmpy  # noqa: E402
from towedwheel.cosim import CoSimDriver  # noqa: E402
from towedwheel.nonlinear.options import SolverOptions  # noqa: E402
from towedwheel.nonlinear.solver import make_solver  # noqa: E402
from towedwheel.params import TowedWheelParams  # noqa: E402

import towedwheel.fmu_build as builder  # noqa: E402

OUT3 = ["psi", "P_slip", "W_slip"]

# an FMU whose doStep does nothing, in C: the floor of fmpy's own loop
NULL_C = r"""
#include <stdlib.h>
#include "fmi2Functions.h"
static double y[3];
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Component fmi2Instantiate(fmi2String a, fmi2Type b, fmi2String c, fmi2String d,
    const fmi2CallbackFunctions *e, fmi2Boolean f, fmi2Boolean g)
{ (void)a; (void)b; (void)c; (void)d; (void)e; (void)f; (void)g; return (fmi2Component)y; }
void fmi2FreeInstance(fmi2Component c) { (void)c; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean l, size_t n, const fmi2String s[])
{ (void)c; (void)l; (void)n; (void)s; return fmi2OK; }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real d,
    fmi2Boolean e, fmi2Real f) { (void)c; (void)a; (void)b; (void)d; (void)e; (void)f;
    return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    fmi2Real v[]) { size_t i; (void)c; for (i = 0; i < n; i++) v[i] = y[vr[i] % 3];
    return fmi2OK; }
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Real v[]) { (void)c; (void)vr; (void)n; (void)v; return fmi2OK; }
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean b)
{ (void)c; (void)t; (void)h; (void)b; return fmi2OK; }
"""

# the rest of the interface, never called by the loop (symbols only; no prototypes here)
NULL_STUBS = "\n".join(f"int fmi2{f}(void) {{ return 3; }}" for f in (
    "GetInteger", "GetBoolean", "GetString", "SetInteger", "SetBoolean", "SetString",
    "GetFMUstate", "SetFMUstate", "FreeFMUstate", "SerializedFMUstateSize",
    "SerializeFMUstate", "DeSerializeFMUstate", "GetDirectionalDerivative",
    "SetRealInputDerivatives", "GetRealOutputDerivatives", "CancelStep", "GetStatus",
    "GetRealStatus", "GetIntegerStatus", "GetBooleanStatus", "GetStringStatus")) + "\n"

NULL_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="NullC" guid="{0}"
  variableNamingConvention="structured">
  <CoSimulation modelIdentifier="NullC"/>
  <ModelVariables>
    <ScalarVariable name="psi" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="P_slip" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="W_slip" valueReference="2" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/><Unknown index="2"/><Unknown index="3"/>
  </Outputs></ModelStructure>
</fmiModelDescription>
"""

NULL_PY = """from pythonfmu import Fmi2Slave, Fmi2Causality, Real
class NullSlave(Fmi2Slave):
    def __init__(self, **kw):
        super().__init__(**kw)
        for n in ('psi', 'P_slip', 'W_slip'):
            setattr(self, n, 0.0)
            self.register_variable(Real(n, causality=Fmi2Causality.output))
    def do_step(self, t, h):
        return True
"""

COLD = """
import sys, time, fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import read_model_description
d = sys.argv[1]
t0 = time.perf_counter()
md = read_model_description(d)
f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="cold")
f.instantiate()
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
f.exitInitializationMode()
f.doStep(0.0, 1e-3)
print(time.perf_counter() - t0)
f.terminate()
f.freeInstance()
"""


def best_of(fn, reps):
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def build_all(tmp: Path) -> dict[str, Path]:
    dirs = {}
    for name, fmu in (("native", builder.build_native(tmp)), ("pythonfmu", builder.build(tmp))):
        d = tmp / f"unz_{name}"
        fmpy.extract(str(fmu), str(d))
        dirs[name] = d
    # floors
    nd = tmp / "nullc"
    (nd / "binaries" / "linux64").mkdir(parents=True)
    (tmp / "null.c").write_text(NULL_C)
    (tmp / "null_stubs.c").write_text(NULL_STUBS)
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared",
                    f"-I{builder.fmi_include_dir()}", str(tmp / "null.c"),
                    str(tmp / "null_stubs.c"), "-o",
                    str(nd / "binaries" / "linux64" / "NullC.so")], check=True)
    (nd / "modelDescription.xml").write_text(NULL_MD.format("{00000000-0000-0000-0000-000000000001}"))
    dirs["null_c"] = nd
    pd = tmp / "nullpy"
    pd.mkdir()
    (pd / "NullSlave.py").write_text(NULL_PY)
    from pythonfmu import FmuBuilder
    null_fmu = FmuBuilder.build_FMU(pd / "NullSlave.py", dest=pd)
    dirs["null_py"] = tmp / "unz_nullpy"
    fmpy.extract(str(null_fmu), str(dirs["null_py"]))
    exe = tmp / "host"
    subprocess.run(builder.host_command(exe), check=True)
    dirs["host"] = exe
    return dirs


def host_wall(exe: Path, d: Path, T: float, h: float, reps: int) -> float:
    walls = []
    for _ in range(reps):
        r = subprocess.run([str(exe), str(d), repr(T), repr(h), "-2", "-", "quiet"],
                           capture_output=True, text=True, check=True)
        walls.append(float(re.search(r"wall ([0-9.eE+-]+) s", r.stderr).group(1)))
    return min(walls)


def cold_instantiation(d: Path, reps: int) -> float:
    ts = []
    for _ in range(reps):
        r = subprocess.run([sys.executable, "-c", COLD, str(d)], capture_output=True,
                           text=True, check=True)
        ts.append(float(r.stdout.splitlines()[-1]))
    return min(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--old-fmu", default=None,
                    help="an older TowedWheel.fmu to time in the same run (numba kernels)")
    args = ap.parse_args()
    p = TowedWheelParams()
    T, reps = args.t_end, args.reps
    with tempfile.TemporaryDirectory() as tmp:
        dirs = build_all(Path(tmp))

        def native_batch():
            s = make_solver(p, SolverOptions(), psidot0=-2.0)
            s.run(int(np.ceil(T / s.dt)), every=10)

        def native_driver(h):
            s = make_solver(p, SolverOptions(), psidot0=-2.0)
            d = CoSimDriver(s)
            for i in range(int(round(T / h))):
                d.do_step(i * h, h, p.v, 0.0, 0.0)

        def via_fmpy(key, h, output=OUT3, start=True):
            fmpy.simulate_fmu(str(dirs[key]), stop_time=T, output_interval=h,
                              start_values={"psidot0": -2.0} if start else {},
                              output=None if output is None else list(output))

        if args.old_fmu:
            dirs["old"] = Path(tmp) / "unz_old"
            fmpy.extract(args.old_fmu, str(dirs["old"]))
        native_batch()
        for key in ("native", "pythonfmu") + (("old",) if args.old_fmu else ()):
            via_fmpy(key, 0.1)      # warm-up (imports, page cache)
        tb = best_of(native_batch, reps)
        rows = [("native, batch (baseline)", "-", tb)]
        for h in (1e-3, 1e-2):
            ms = f"{h * 1e3:g}"
            rows.append(("native, CoSimDriver (Python loop)", ms,
                         best_of(lambda: native_driver(h), reps)))
            rows.append(("TowedWheelNative, fmpy, 3 outputs", ms,
                         best_of(lambda: via_fmpy("native", h), reps)))
            rows.append(("TowedWheelNative, fmpy, all outputs", ms,
                         best_of(lambda: via_fmpy("native", h, None), reps)))
            rows.append(("TowedWheelNative, C host, 3 outputs", ms,
                         host_wall(dirs["host"], dirs["native"], T, h, reps)))
            rows.append(("TowedWheel.fmu, fmpy, 3 outputs", ms,
                         best_of(lambda: via_fmpy("pythonfmu", h), reps)))
            if args.old_fmu:
                rows.append(("--old-fmu FMU, fmpy, 3 outputs", ms,
                             best_of(lambda: via_fmpy("old", h), reps)))
            rows.append(("floor: empty C FMU, fmpy", ms,
                         best_of(lambda: via_fmpy("null_c", h, start=False), reps)))
            rows.append(("floor: empty pythonfmu FMU, fmpy", ms,
                         best_of(lambda: via_fmpy("null_py", h, start=False), reps)))
        by = {(r[0], r[1]): r[2] for r in rows}
        print(f"20 s at M with sliding (t_end = {T:g} s), best of {reps}; machine shared "
              f"(ratios measured in the same run)")
        print(f"{'run':38s} {'h [ms]':>6s} {'wall [s]':>9s} {'x real time':>12s} "
              f"{'/ batch':>8s} {'TowedWheel.fmu /':>17s}"
              + (f" {'old FMU /':>13s}" if args.old_fmu else ""))
        for name, ms, w in rows:
            ref = by.get(("TowedWheel.fmu, fmpy, 3 outputs", ms))
            old = by.get(("--old-fmu FMU, fmpy, 3 outputs", ms))
            vs = f"{ref / w:17.2f}" if ref is not None and "fmpy" in name else f"{'':17s}"
            if old is not None and "fmpy" in name:
                vs += f" {old / w:13.2f}"
            print(f"{name:38s} {ms:>6s} {w:9.4f} {T / w:12.0f} {w / tb:8.2f} {vs}")
        print("\nThe FMU's own overhead (issue 25): TowedWheelNative via fmpy, 3 outputs, "
              "against fmpy's floor (empty C FMU) plus the native batch run")
        print(f"{'h [ms]':>6s} {'FMU [s]':>9s} {'floor + batch [s]':>18s} {'ratio':>7s} "
              f"{'target':>7s} {'met':>4s}")
        for h in (1e-3, 1e-2):
            ms = f"{h * 1e3:g}"
            w = by[("TowedWheelNative, fmpy, 3 outputs", ms)]
            fb = by[("floor: empty C FMU, fmpy", ms)] + tb
            target = "1.15" if h == 1e-3 else "-"
            met = ("yes" if w / fb <= 1.15 else "no") if h == 1e-3 else "-"
            print(f"{ms:>6s} {w:9.4f} {fb:18.4f} {w / fb:7.3f} {target:>7s} {met:>4s}")
        print("\nInstantiation, cold (fresh process: load, instantiate, initialise, first "
              f"doStep; import fmpy excluded), best of {reps}")
        for key, label in (("native", "TowedWheelNative"), ("pythonfmu", "TowedWheel.fmu")):
            print(f"{label:38s} {cold_instantiation(dirs[key], reps):9.4f} s")


if __name__ == "__main__":
    main()
