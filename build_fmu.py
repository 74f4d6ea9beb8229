#!/usr/bin/env python3
"""Build ``dist/TowedWheel.fmu`` (pythonfmu) and ``dist/TowedWheelNative.fmu`` (C, no Python).

    python build_fmu.py [--dest dist] [--car] [--tyres]

(``--car``: also ``TowingCar.fmu``; ``--tyres``: also ``TyreModels.fmu``, the reference
tyre models behind the caster-wheel tyre interface, ``docs/tyre_models.md`` section 7.)

TowedWheel.fmu:
1. Copy the ``towedwheel`` package into a build folder under a name unique to this build
   (``towedwheel_fmu_<hash of the sources>``) and point the slave ``fmu_src/TowedWheel.py``
   at it: two pythonfmu FMUs in one process whose bundled modules share a name would
   silently run the first one's code.  The package uses relative imports only, so the
   renamed copy is self-contained, with the compiled core ``_native/libtwcore.so`` (built
   by ``pip install -e .``); the FMU needs numpy and scipy in the importer's Python
   (numba only for ``scheme = "reference"``).
2. Build with pythonfmu's FmuBuilder, declaring get/set and serialisable FMU state.
3. Post-process modelDescription.xml, which pythonfmu writes without units, min/max or
   initial unknowns: add UnitDefinitions, ``unit``/``min``/``max`` on every variable that
   has them (from the parameter metadata, ``towedwheel.fmu_interface``), and
   ``ModelStructure/InitialUnknowns`` for the outputs (``fmpy validate`` needs them).

TowedWheelNative.fmu (``build_native``): regenerate ``fmu_src/native/tw_vars.h`` from the
same variable table, compile ``fmu_src/native/{fmi2Functions,twcore}.c`` with gcc against
the FMI headers of the installed fmpy (``c-code/``), write the modelDescription.xml from
the table (the same post-processing), and zip it with ``binaries/linux64``,
``binaries/win64`` (only where the mingw-w64 cross compiler ``x86_64-w64-mingw32-gcc`` is
installed) and ``sources/`` (with ``buildDescription.xml``) for a build elsewhere.
"""

from __future__ import annotations

import argparse
import hashlib
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

HERE = Path(__file__).resolve().parent
SRC = HERE / "fmu_src"
PKG = SRC / "towedwheel"
SLAVE = SRC / "TowedWheel.py"
CAR_SLAVE = SRC / "TowingCar.py"
TYRE_SLAVE = SRC / "TyreModels.py"
VEHICLE_SLAVE = SRC / "TowingVehicle.py"
# slave file -> prefix of its bundled package name (unique per FMU and per build)
SLAVES = {"TowedWheel": (SLAVE, "towedwheel_fmu"), "TowingCar": (CAR_SLAVE, "towingcar_fmu"),
          "TyreModels": (TYRE_SLAVE, "tyremodels_fmu"),
          "TowingVehicle": (VEHICLE_SLAVE, "towingvehicle_fmu")}


def source_hash(slave: Path = SLAVE) -> str:
    h = hashlib.sha1()
    files = sorted(PKG.rglob("*.py")) + sorted((SRC / "native").glob("*.[ch]")) + [slave]
    for f in files:
        h.update(f.relative_to(SRC).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def _plain_table(inputs: dict[str, str], params_cls, units: dict[str, str]):
    """Variable table of a vehicle-like FMU: Real inputs {name: unit}, the fields of the
    parameter dataclass, Real outputs {name: unit}."""
    from towedwheel.fmu_interface import FmuVar
    from towedwheel.params import describe_fields

    t = {n: FmuVar(n, "Real", "input", "continuous", u, "", 0.0) for n, u in inputs.items()}
    for d in describe_fields(params_cls):
        t[d["name"]] = FmuVar(d["name"], "Real", "parameter", "fixed", d["unit"], "",
                              d["default"], d["range"])
    for name, unit in units.items():
        t[name] = FmuVar(name, "Real", "output", "continuous", unit, "", 0.0)
    return t


def _car_table():
    from towedwheel.params import CarParams
    from towedwheel.vehicle.bicycle import UNITS
    return _plain_table({"delta": "rad", "F_hitch_x": "N", "F_hitch_y": "N"}, CarParams, UNITS)


def _vehicle_table():
    from towedwheel.params import PlanarCarParams
    from towedwheel.vehicle.planar import UNITS
    return _plain_table({"delta": "rad", "a_cmd": "m/s^2", "F_hitch_x": "N", "F_hitch_y": "N"},
                        PlanarCarParams, UNITS)


def postprocess(xml_bytes: bytes, model: str = "TowedWheel") -> bytes:
    sys.path.insert(0, str(SRC))
    from towedwheel.fmu_interface import by_name

    if model == "TowedWheel":
        table = by_name()
    elif model == "TyreModels":
        from towedwheel.tyres.fmu_variables import tyre_by_name
        table = tyre_by_name()
    elif model == "TowingVehicle":
        table = _vehicle_table()
    else:
        table = _car_table()
    root = ET.fromstring(xml_bytes)
    mv = root.find("ModelVariables")
    units = []
    for sv in mv.findall("ScalarVariable"):
        var = table.get(sv.get("name"))
        if var is None:
            continue
        if var.description:
            sv.set("description", var.description)
        typ = sv.find(var.type)
        if typ is None:
            continue
        if var.type == "Real" and var.unit:
            typ.set("unit", var.unit)
            if var.unit not in units:
                units.append(var.unit)
        if var.type in ("Real", "Integer"):
            if var.min is not None:
                typ.set("min", repr(int(var.min)) if var.type == "Integer" else repr(var.min))
            if var.max is not None:
                typ.set("max", repr(int(var.max)) if var.type == "Integer" else repr(var.max))
    # UnitDefinitions go right after the CoSimulation element
    ud = ET.Element("UnitDefinitions")
    for u in units:
        ET.SubElement(ud, "Unit", {"name": u})
    children = list(root)
    idx = [i for i, c in enumerate(children) if c.tag == "CoSimulation"][0]
    root.insert(idx + 1, ud)
    # InitialUnknowns: every output (initial = calculated by default)
    ms = root.find("ModelStructure")
    for old in ms.findall("InitialUnknowns"):
        ms.remove(old)
    init = ET.SubElement(ms, "InitialUnknowns")
    for i, sv in enumerate(mv.findall("ScalarVariable"), start=1):
        if sv.get("causality") == "output":
            ET.SubElement(init, "Unknown", {"index": str(i)})
    for el in root.iter():
        if el.text is not None and not el.text.strip():
            el.text = None
        if el.tail is not None and not el.tail.strip():
            el.tail = None
    return parseString(ET.tostring(root, encoding="UTF-8")).toprettyxml(indent="  ",
                                                                        encoding="UTF-8")


def _check_core_library() -> None:
    """TowedWheel.fmu bundles the compiled core built from fmu_src/native: it must exist
    and be newer than its sources (else the two FMUs would run different code)."""
    libs = sorted((PKG / "_native").glob("libtwcore.*"))
    how = "with 'python3 -m pip install -e .' or 'python3 setup.py build_ext --inplace'"
    if not libs:
        raise FileNotFoundError(f"the compiled core {PKG / '_native'}/libtwcore.* is missing: "
                                f"build it {how}")
    newest_src = max((SRC / "native" / f).stat().st_mtime
                     for f in ("twcore.c", "twcore.h", "tw_vars.h"))
    if max(f.stat().st_mtime for f in libs) < newest_src:
        raise RuntimeError(f"the compiled core {libs[0]} is older than its sources "
                           f"fmu_src/native/twcore.[ch], tw_vars.h: rebuild it {how}")


def build(dest: Path, model: str = "TowedWheel") -> Path:
    """Build one FMU (a key of SLAVES: TowedWheel, TowingCar, TyreModels, TowingVehicle)
    into ``dest``."""
    from pythonfmu import FmuBuilder

    slave, prefix = SLAVES[model]
    if model == "TowedWheel":
        _check_core_library()
    dest.mkdir(parents=True, exist_ok=True)
    bundle = f"{prefix}_{source_hash(slave)}"
    with tempfile.TemporaryDirectory(prefix="towedwheel_fmu_") as tmp:
        tmp = Path(tmp)
        shutil.copytree(PKG, tmp / bundle, ignore=shutil.ignore_patterns("__pycache__", "*.pyc",
                                                                           "*.nbi", "*.nbc"))
        text = slave.read_text()
        assert '_PKG = "towedwheel"' in text
        (tmp / slave.name).write_text(text.replace('_PKG = "towedwheel"', f'_PKG = "{bundle}"'))
        fmu = FmuBuilder.build_FMU(tmp / slave.name, dest=dest,
                                   project_files=[tmp / bundle],
                                   canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        # pythonfmu imported the slave and its bundled package from the temporary folder:
        # forget them, or an FMU loaded later in this process would find the stale
        # modules (whose folder is gone) instead of the FMU's own resources
        sys.modules.pop(model, None)
        for name in [m for m in sys.modules if m == bundle or m.startswith(bundle + ".")]:
            del sys.modules[name]
        # rewrite modelDescription.xml
        fixed = tmp / "fixed.fmu"
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(fixed, "w",
                                                          zipfile.ZIP_DEFLATED) as zout:
            linux_bin = f"binaries/linux64/{model}.so"
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = postprocess(data, model)
                if item.filename == linux_bin:
                    # pythonfmu's wrapper moves aside; the status adapter takes its name
                    inner = item.filename[:-3] + STATUS_INNER_SUFFIX + ".so"
                    zi = zipfile.ZipInfo(inner, item.date_time)
                    zi.external_attr, zi.compress_type = item.external_attr, item.compress_type
                    zout.writestr(zi, data)
                    data = compile_status_shim(model, tmp)
                zout.writestr(item, data)
        shutil.move(fixed, fmu)
    return Path(fmu)


SHIM_SRC = SRC / "shim" / "pythonfmu_status.c"
STATUS_INNER_SUFFIX = "_pythonfmu"   # = towedwheel.fmu_common.INNER_SUFFIX


def compile_status_shim(model: str, tmp: Path) -> bytes:
    """The FMI status adapter (``fmu_src/shim/pythonfmu_status.c``) compiled for ``model``.

    pythonfmu's wrapper answers fmi2Fatal for every Python exception and cannot answer
    fmi2Error; the adapter in front of it can (see the C file).  Needs a C compiler
    (``cc``, or ``$CC``) and fmpy's FMI 2.0 headers (``fmpy/c-code``).
    """
    import os
    import shlex
    import subprocess

    import fmpy
    sys.path.insert(0, str(SRC))
    from towedwheel.fmu_common import INNER_SUFFIX, STATUS_VR

    assert INNER_SUFFIX == STATUS_INNER_SUFFIX
    headers = Path(fmpy.__file__).parent / "c-code"
    out = tmp / f"{model}_status.so"
    cc = shlex.split(os.environ.get("CC", "cc"))
    cmd = cc + ["-std=c99", "-O2", "-Wall", "-shared", "-fPIC", f"-I{headers}",
                f'-DSHIM_INNER="{model}{INNER_SUFFIX}.so"', f"-DSHIM_STATUS_VR={STATUS_VR}u",
                str(SHIM_SRC), "-o", str(out), "-ldl", "-lpthread"]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise SystemExit(f"build_fmu: no C compiler '{cc[0]}' (set CC): needed for the FMI "
                         f"status adapter {SHIM_SRC.relative_to(HERE)}") from None
    if r.returncode != 0:
        raise SystemExit(f"build_fmu: compiling {SHIM_SRC.relative_to(HERE)} failed:\n"
                         f"{r.stderr}")
    return out.read_bytes()


# -- the native FMU's variable table (fmu_src/native/tw_vars.h) ---------------------------

NATIVE = SRC / "native"
VARS_HEADER = NATIVE / "tw_vars.h"


def _c_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_num(x: float) -> str:
    import math
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "(-HUGE_VAL)"
    return repr(float(x))


def vars_header() -> str:
    """The C header of the variable table (names, value references = positions in
    ``towedwheel.fmu_interface.VARIABLES``, ranges, defaults, descriptions), generated
    from the same table as TowedWheel.fmu's variables."""
    sys.path.insert(0, str(SRC))
    import math
    from towedwheel.cosim import ALL_NAMES
    from towedwheel.fmu_interface import VARIABLES
    from towedwheel.params import Range

    lines = ["/* tw_vars.h: GENERATED by build_fmu.py from towedwheel.fmu_interface.VARIABLES;",
             " * do not edit (tests/test_native_fmu.py checks that it is current). */",
             "#ifndef TW_VARS_H", "#define TW_VARS_H", "#include <math.h>", "",
             "typedef struct {",
             "    const char *name;",
             "    int vr;             /* value reference */",
             "    char type;          /* 'R' Real, 'I' Integer, 'B' Boolean, 'S' String */",
             "    char causality;     /* 'i' input, 'p' parameter, 'o' output */",
             "    double lo, hi;      /* valid range (inf: none) */",
             "    int lo_open, hi_open;",
             "    double start;       /* default (Real, Integer, Boolean) */",
             "    const char *start_str; /* default (String) */",
             "    int yidx;           /* outputs: index in the driver's outputs, -1 none */",
             "    const char *unit;",
             "    const char *description;",
             "    const char *what;   /* 'name (description, unit)' as in the messages */",
             "    const char *range;  /* the range as printed in messages */",
             "} tw_var;", ""]
    rows, defs = [], []
    for vr, v in enumerate(VARIABLES):
        rng = v.range or Range()
        if v.type == "String":
            start, sstr = "0.0", _c_str(str(v.start))
        else:
            start, sstr = _c_num(float(v.start)), "0"
        yidx = ALL_NAMES.index(v.name) if v.name in ALL_NAMES else -1
        what = f"{v.name} ({v.description}, {v.unit})" if v.unit else v.name
        rows.append(f"    {{{_c_str(v.name)}, {vr}, '{v.type[0]}', '{v.causality[0]}', "
                    f"{_c_num(rng.lo)}, {_c_num(rng.hi)}, {int(rng.lo_open)}, "
                    f"{int(rng.hi_open)}, {start}, {sstr}, {yidx}, {_c_str(v.unit)}, "
                    f"{_c_str(v.description)}, {_c_str(what)}, {_c_str(str(rng))}}},")
        defs.append(f"#define TW_VR_{v.name} {vr}")
    table = ["static const tw_var TW_VARS[TW_NVARS] = {"] + rows + ["};"]
    # the GUID follows from the table: a binary and a modelDescription.xml agree exactly
    # when they come from the same variables
    import uuid
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "towedwheel:TowedWheelNative:"
                                 + "\n".join(table))) + "}"
    lines += defs + ["", f"#define TW_NVARS {len(VARIABLES)}",
                     f'#define TW_GUID "{guid}"', ""] + table + ["", "#endif", ""]
    return "\n".join(lines)


def native_guid() -> str:
    import re
    return re.search(r'#define TW_GUID "([^"]+)"', vars_header()).group(1)


def write_vars_header(path: Path = VARS_HEADER) -> bool:
    """Write tw_vars.h; True if it changed."""
    text = vars_header()
    old = path.read_text() if path.exists() else None
    if old != text:
        path.write_text(text)
    return old != text


# -- the native FMU (TowedWheelNative.fmu) ---------------------------------------------

NATIVE_ID = "TowedWheelNative"
NATIVE_SOURCES = ("fmi2Functions.c", "twcore.c")
NATIVE_HEADERS = ("twcore.h", "tw_vars.h")
NATIVE_CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-ffp-contract=off", "-fPIC"]


def fmi_include_dir() -> Path:
    """The FMI 2.0 headers that the installed fmpy ships (never copied into the repo)."""
    import fmpy
    d = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (d / "fmi2Functions.h").exists():
        raise FileNotFoundError(f"FMI 2.0 headers not found in {d} (fmpy's c-code folder)")
    return d


MINGW64 = "x86_64-w64-mingw32-gcc"   # the mingw-w64 cross compiler, if installed


def compile_native(src_dir: Path, out: Path, cc: str = "gcc") -> tuple[Path, str]:
    """Compile the native FMU's shared library from the C files in src_dir; returns the
    library and the compiler's diagnostics (warnings; tests require none).  With the
    mingw-w64 cross compiler ``cc = MINGW64`` builds the win64 DLL."""
    import subprocess
    win = cc == MINGW64
    flags = [f for f in NATIVE_CFLAGS if not (win and f == "-fPIC")]
    cmd = [cc, *flags, "-shared", f"-I{src_dir}", f"-I{fmi_include_dir()}",
           *[str(src_dir / f) for f in NATIVE_SOURCES], "-o", str(out)] + (
               ["-static-libgcc"] if win else ["-lm"])
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"compiling the native FMU failed:\n{' '.join(cmd)}\n{r.stderr}")
    return out, r.stderr


def native_model_description(guid: str) -> bytes:
    """modelDescription.xml of TowedWheelNative: the variables of TowedWheel.fmu (same
    table, value references = positions in it), with the units, ranges and initial
    unknowns that ``postprocess`` adds to TowedWheel.fmu's."""
    sys.path.insert(0, str(SRC))
    from towedwheel.fmu_interface import VARIABLES

    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": NATIVE_ID, "guid": guid,
        "generationTool": "towedwheel build_fmu.py", "variableNamingConvention": "structured",
        "description": "Towed caster wheel with the exact stretched-string (delayed) tyre "
                       "model and partial sliding in the contact patch (compiled C core, "
                       "fast scheme)",
        "author": "towedwheel developers"})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": NATIVE_ID, "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true"})
    sf = ET.SubElement(cs, "SourceFiles")
    for f in NATIVE_SOURCES:
        ET.SubElement(sf, "File", {"name": f})
    cats = ET.SubElement(root, "LogCategories")
    for name, d in (("logStatusDiscard", "rejected inputs (fmi2Discard)"),
                    ("logStatusError", "errors (fmi2Error)")):
        ET.SubElement(cats, "Category", {"name": name, "description": d})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": "20.0",
                                              "stepSize": "0.001"})
    mv = ET.SubElement(root, "ModelVariables")
    outputs = []
    for vr, v in enumerate(VARIABLES):
        attrs = {"name": v.name, "valueReference": str(vr), "causality": v.causality}
        if v.causality != "output":
            attrs["variability"] = v.variability
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        t = {}
        if v.causality != "output":
            if v.type == "Boolean":
                t["start"] = "true" if v.start else "false"
            elif v.type == "Integer":
                t["start"] = str(int(v.start))
            elif v.type == "String":
                t["start"] = str(v.start)
            else:
                t["start"] = repr(float(v.start))
        ET.SubElement(sv, v.type, t)
        if v.causality == "output":
            outputs.append(vr + 1)
    ms = ET.SubElement(root, "ModelStructure")
    out_el = ET.SubElement(ms, "Outputs")
    for i in outputs:
        ET.SubElement(out_el, "Unknown", {"index": str(i)})
    xml = ET.tostring(root, encoding="UTF-8")
    return postprocess(xml, "TowedWheel")


def build_description() -> bytes:
    """sources/buildDescription.xml (FMI 3 style, read by fmpy and other importers)."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    bc = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": NATIVE_ID})
    fs = ET.SubElement(bc, "SourceFileSet", {"language": "C99"})
    for f in NATIVE_SOURCES:
        ET.SubElement(fs, "SourceFile", {"name": f})
    ET.SubElement(bc, "Library", {"name": "m"})
    return parseString(ET.tostring(root, encoding="UTF-8")).toprettyxml(indent="  ",
                                                                        encoding="UTF-8")


def build_native(dest: Path, cc: str = "gcc") -> Path:
    """Build dest/TowedWheelNative.fmu: binaries/linux64 compiled here, sources/ for other
    platforms (fmpy.util.compile_platform_binary or any importer's build)."""
    import platform
    write_vars_header()          # current with the table (a test checks the committed one)
    dest.mkdir(parents=True, exist_ok=True)
    fmu = dest / f"{NATIVE_ID}.fmu"
    with tempfile.TemporaryDirectory(prefix="towedwheel_native_") as tmp:
        tmp = Path(tmp)
        files = {}
        if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64"):
            so, warnings = compile_native(NATIVE, tmp / f"{NATIVE_ID}.so", cc)
            if warnings.strip():
                print(warnings, file=sys.stderr)
            files[f"binaries/linux64/{NATIVE_ID}.so"] = so.read_bytes()
        if shutil.which(MINGW64):        # optional: only where the cross compiler is
            dll, warnings = compile_native(NATIVE, tmp / f"{NATIVE_ID}.dll", MINGW64)
            if warnings.strip():
                print(warnings, file=sys.stderr)
            files[f"binaries/win64/{NATIVE_ID}.dll"] = dll.read_bytes()
        files["modelDescription.xml"] = native_model_description(native_guid())
        for f in NATIVE_SOURCES + NATIVE_HEADERS:
            files[f"sources/{f}"] = (NATIVE / f).read_bytes()
        files["sources/buildDescription.xml"] = build_description()
        files["documentation/README.md"] = (NATIVE / "README.md").read_bytes() \
            if (NATIVE / "README.md").exists() else b""
        tmp_fmu = tmp / fmu.name
        with zipfile.ZipFile(tmp_fmu, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in files.items():
                z.writestr(name, data)
        shutil.move(tmp_fmu, fmu)
    return fmu


README_START = "<!-- fmu-variables:start (generated by build_fmu.py --readme) -->"
README_END = "<!-- fmu-variables:end -->"


def variables_table(fmu: Path) -> str:
    """Markdown table of the FMU's variables, read back from its modelDescription.xml."""
    from fmpy.model_description import read_model_description

    md = read_model_description(str(fmu))
    rows = ["| name | causality | type | unit | start | min | max | description |",
            "|---|---|---|---|---|---|---|---|"]
    for v in md.modelVariables:
        rows.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | "
                    f"{'' if v.start is None else v.start} | {'' if v.min is None else v.min} | "
                    f"{'' if v.max is None else v.max} | {v.description or ''} |")
    return "\n".join(rows)


def update_readme(fmu: Path, readme: Path = HERE / "README.md") -> bool:
    text = readme.read_text()
    i, j = text.find(README_START), text.find(README_END)
    if i < 0 or j < 0:
        return False
    new = text[:i + len(README_START)] + "\n" + variables_table(fmu) + "\n" + text[j:]
    readme.write_text(new)
    return new != text


def build_ssp(dest: Path, trailer: Path, car: Path) -> Path:
    """``dest/TowedWheelSystem.ssp``: the coupled vehicle system of
    ``scenarios/vehicle/OspSystemStructure.xml`` (the one description of it: TowingVehicle
    and the towed wheel, four hitch signals to the trailer, the hitch force back, the
    parameter values) as an SSP 1.0 archive with the given trailer and vehicle FMUs
    inside (``towedwheel.ssp``)."""
    sys.path.insert(0, str(SRC))
    from towedwheel.master import read_osp
    from towedwheel.ssp import write_ssp
    system = read_osp(HERE / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    system.simulators = {"car": Path(car).resolve(), "trailer": Path(trailer).resolve()}
    return write_ssp(system, Path(dest) / "TowedWheelSystem.ssp", name="TowedWheelSystem")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="build_fmu.py",
        description="Build the towed wheel as FMI 2.0 co-simulation FMUs for fmpy, OSP "
                    "libcosim or any FMI importer: dist/TowedWheelNative.fmu (the compiled "
                    "core, no Python needed) and dist/TowedWheel.fmu (pythonfmu, also runs "
                    "the paper's reference scheme); optionally the towing car, the "
                    "reference tyre models and the coupled system as an SSP archive.",
        epilog="TowedWheel.fmu, TowingCar.fmu and TyreModels.fmu run in the importer's "
               "Python (3.10 or newer, with numpy and scipy; numba only for the reference "
               "scheme). Building needs pythonfmu, fmpy, the compiled core (pip install -e "
               ".) and a C compiler (cc, or $CC).")
    ap.add_argument("--dest", default=str(HERE / "dist"), metavar="FOLDER",
                    help="folder to write the FMUs to (default: dist/ beside this script)")
    ap.add_argument("--car", action="store_true",
                    help="also build TowingCar.fmu, the linear single-track towing car "
                         "(constant speed, small heading angles)")
    ap.add_argument("--vehicle", action="store_true",
                    help="also build TowingVehicle.fmu, the nonlinear planar towing vehicle "
                         "(any heading, drive and brake, start from rest) of the "
                         "vehicle_turn and vehicle_lane_change scenarios")
    ap.add_argument("--tyres", action="store_true",
                    help="also build TyreModels.fmu, the benchmark's reference tyre models "
                         "behind the caster-wheel tyre interface (towedwheel "
                         "benchmark-tyres --fmu)")
    ap.add_argument("--ssp", action="store_true",
                    help="also build TowingVehicle.fmu and write TowedWheelSystem.ssp, "
                         "the vehicle and the towed wheel (TowedWheelNative.fmu) coupled at "
                         "the hitch as an SSP 1.0 archive (OSP libcosim loads it)")
    ap.add_argument("--readme", action="store_true",
                    help="for developers: also rewrite the FMU variable table in README.md")
    args = ap.parse_args(argv)
    fmu = build(Path(args.dest))
    native = build_native(Path(args.dest))
    print(native)
    if args.readme:
        update_readme(fmu)
    print(fmu)
    if args.car:
        print(build(Path(args.dest), "TowingCar"))
    if args.tyres:
        print(build(Path(args.dest), "TyreModels"))
    vehicle = None
    if args.vehicle or args.ssp:
        vehicle = build(Path(args.dest), "TowingVehicle")
        print(vehicle)
    if args.ssp:
        print(build_ssp(Path(args.dest), native, vehicle))
    return 0


if __name__ == "__main__":
    sys.exit(main())
