#!/usr/bin/env python3
"""Build ``dist/TowedWheel.fmu`` (FMI 2.0 co-simulation) with pythonfmu.

    python build_fmu.py [--dest dist] [--car] [--tyres]

(``--car``: also ``TowingCar.fmu``; ``--tyres``: also ``TyreModels.fmu``, the reference
tyre models behind the caster-wheel tyre interface, ``docs/tyre_models.md`` section 7.)

Steps:
1. Copy the ``towedwheel`` package into a build folder under a name unique to this build
   (``towedwheel_fmu_<hash of the sources>``) and point the slave ``fmu_src/TowedWheel.py``
   at it: two pythonfmu FMUs in one process whose bundled modules share a name would
   silently run the first one's code.  The package uses relative imports only, so the
   renamed copy is self-contained; the FMU needs numpy, scipy and numba in the
   importer's Python (pythonfmu FMUs run in the importing process's interpreter).
2. Build with pythonfmu's FmuBuilder, declaring get/set and serialisable FMU state.
3. Post-process modelDescription.xml, which pythonfmu writes without units, min/max or
   initial unknowns: add UnitDefinitions, ``unit``/``min``/``max`` on every variable that
   has them (from the parameter metadata, ``towedwheel.fmu_interface``), and
   ``ModelStructure/InitialUnknowns`` for the outputs (``fmpy validate`` needs them).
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
# slave file -> prefix of its bundled package name (unique per FMU and per build)
SLAVES = {"TowedWheel": (SLAVE, "towedwheel_fmu"), "TowingCar": (CAR_SLAVE, "towingcar_fmu"),
          "TyreModels": (TYRE_SLAVE, "tyremodels_fmu")}


def source_hash(slave: Path = SLAVE) -> str:
    h = hashlib.sha1()
    for f in sorted(PKG.rglob("*.py")) + [slave]:
        h.update(f.relative_to(SRC).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def _car_table():
    from towedwheel.fmu_interface import FmuVar
    from towedwheel.params import CarParams, describe_fields
    from towedwheel.vehicle.bicycle import UNITS

    t = {"delta": FmuVar("delta", "Real", "input", "continuous", "rad", "", 0.0),
         "F_hitch_x": FmuVar("F_hitch_x", "Real", "input", "continuous", "N", "", 0.0),
         "F_hitch_y": FmuVar("F_hitch_y", "Real", "input", "continuous", "N", "", 0.0)}
    for d in describe_fields(CarParams):
        t[d["name"]] = FmuVar(d["name"], "Real", "parameter", "fixed", d["unit"], "",
                              d["default"], d["range"])
    for name, unit in UNITS.items():
        t[name] = FmuVar(name, "Real", "output", "continuous", unit, "", 0.0)
    return t


def postprocess(xml_bytes: bytes, model: str = "TowedWheel") -> bytes:
    sys.path.insert(0, str(SRC))
    from towedwheel.fmu_interface import by_name

    if model == "TowedWheel":
        table = by_name()
    elif model == "TyreModels":
        from towedwheel.tyres.fmu_variables import tyre_by_name
        table = tyre_by_name()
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


def build(dest: Path, model: str = "TowedWheel") -> Path:
    """Build one FMU (``TowedWheel`` or ``TowingCar``) into ``dest``."""
    from pythonfmu import FmuBuilder

    slave, prefix = SLAVES[model]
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
        sys.modules.pop(model, None)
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="build_fmu.py",
        description="Build the towed wheel as an FMI 2.0 co-simulation FMU "
                    "(dist/TowedWheel.fmu) for fmpy, OSP libcosim or any FMI importer, "
                    "and optionally the towing car and the reference tyre models.",
        epilog="The FMUs run in the importer's Python (3.10 or newer, with numpy, scipy "
               "and numba). Building needs pythonfmu, fmpy and a C compiler (cc, or $CC) "
               "for the FMU's status adapter.")
    ap.add_argument("--dest", default=str(HERE / "dist"), metavar="FOLDER",
                    help="folder to write the FMUs to (default: dist/ beside this script)")
    ap.add_argument("--car", action="store_true",
                    help="also build TowingCar.fmu, the towing vehicle of the "
                         "vehicle_lane_change scenario")
    ap.add_argument("--tyres", action="store_true",
                    help="also build TyreModels.fmu, the benchmark's reference tyre models "
                         "behind the caster-wheel tyre interface (towedwheel "
                         "benchmark-tyres --fmu)")
    ap.add_argument("--readme", action="store_true",
                    help="for developers: also rewrite the FMU variable table in README.md")
    args = ap.parse_args(argv)
    fmu = build(Path(args.dest))
    if args.readme:
        update_readme(fmu)
    print(fmu)
    if args.car:
        print(build(Path(args.dest), "TowingCar"))
    if args.tyres:
        print(build(Path(args.dest), "TyreModels"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
