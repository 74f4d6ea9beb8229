"""What the builders share: where the sources are, the build error, and the
post-processing of a model description from the project's variable tables (units,
min/max, descriptions, initial unknowns)."""

from __future__ import annotations

from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from .. import resources

__all__ = ["SRC", "PKG", "BuildError", "postprocess", "variables_table", "base_unit",
           "unit_element"]

SRC = resources.fmu_sources()
PKG = resources.PKG


class BuildError(RuntimeError):
    """An FMU could not be built (no C compiler, a compiler error, a stale core)."""


def _plain_table(inputs: dict[str, str], params_cls, units: dict[str, str]):
    """Variable table of a vehicle-like FMU: Real inputs {name: unit}, the fields of the
    parameter dataclass, Real outputs {name: unit}."""
    from ..fmu_interface import FmuVar
    from ..fields import describe_fields

    from ..vehicle.params import VEHICLE_INPUTS
    rng = {name: r for name, _u, _d, r in VEHICLE_INPUTS}
    t = {n: FmuVar(n, "Real", "input", "continuous", u, "", 0.0, rng[n])
         for n, u in inputs.items()}
    for d in describe_fields(params_cls):
        t[d["name"]] = FmuVar(d["name"], "Real", "parameter", "fixed", d["unit"], "",
                              d["default"], d["range"])
    for name, unit in units.items():
        t[name] = FmuVar(name, "Real", "output", "continuous", unit, "", 0.0)
    return t


def _car_table():
    from ..vehicle.bicycle import UNITS
    from ..vehicle.params import CarParams
    return _plain_table({"delta": "rad", "F_hitch_x": "N", "F_hitch_y": "N"}, CarParams, UNITS)


def _vehicle_table():
    from ..vehicle.params import PlanarCarParams
    from ..vehicle.planar import UNITS
    return _plain_table({"delta": "rad", "a_cmd": "m/s^2", "F_hitch_x": "N", "F_hitch_y": "N"},
                        PlanarCarParams, UNITS)


#: the SI base units of the atoms the FMUs' units are written in (FMI 2.0 and 3.0
#: BaseUnit: exponents of kg, m, s, A, K, mol, cd and rad)
_ATOMS = {"kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
          "N": {"kg": 1, "m": 1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2},
          "W": {"kg": 1, "m": 2, "s": -3}, "1": {}}
_BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def base_unit(unit: str) -> dict[str, int]:
    """The SI base-unit exponents of a unit as the FMUs write it: products of atoms
    (``_ATOMS``) with integer powers, one ``/`` before the denominator ("N m s/rad" ->
    kg 1, m 2, s -1, rad -1; "1/s" -> s -1).  A unit of another atom is a BuildError
    (the table is extended, not guessed), so that every declared unit gets its
    BaseUnit: an importer converts and checks connected variables by it (FMI 2.0,
    2.2.2; before the twenty-second session the units had names only)."""
    num, _, den = unit.partition("/")
    out: dict[str, int] = {}
    for sign, part in ((1, num), (-1, den)):
        for tok in part.split():
            atom, _, power = tok.partition("^")
            if atom not in _ATOMS or (power and not power.lstrip("-").isdigit()):
                raise BuildError(f"unit {unit!r}: '{tok}' is not a product of "
                                 f"{', '.join(_ATOMS)} with integer powers")
            for base, e in _ATOMS[atom].items():
                out[base] = out.get(base, 0) + sign * e * (int(power) if power else 1)
    return {b: out[b] for b in _BASE_ORDER if out.get(b)}


def unit_element(parent: ET.Element, unit: str) -> ET.Element:
    """``<Unit name=...><BaseUnit .../></Unit>`` under ``parent`` (UnitDefinitions)."""
    el = ET.SubElement(parent, "Unit", {"name": unit})
    ET.SubElement(el, "BaseUnit", {k: str(v) for k, v in base_unit(unit).items()})
    return el


def _child(el: ET.Element, tag: str) -> ET.Element:
    """The child ``tag`` of a model description element (pythonfmu always writes it)."""
    c = el.find(tag)
    if c is None:
        raise BuildError(f"the model description has no {tag}")
    return c


# The models no output of which depends on an input at a communication point: every
# output is the step's end, computed in doStep from the inputs held over the step, so
# Outputs declare dependencies="" (FMI 2.0: an absent list means "depends on every
# input", the algebraic loop a master sees between the vehicle and the wheel).  Measured
# by tests/test_fmi_call_sequences.py (probe22b): an input set after a step changes no
# output before the next doStep.  Not TyreModels: its forces follow its inputs at once.
NO_FEEDTHROUGH = ("TowedWheel", "TowingCar", "TowingVehicle")


def postprocess(xml_bytes: bytes, model: str = "TowedWheel") -> bytes:
    from ..fmu_interface import by_name

    if model == "TowedWheel":
        table = by_name()
    elif model == "TyreModels":
        from ..tyres.fmu_variables import tyre_by_name
        table = tyre_by_name()
    elif model == "TowingVehicle":
        table = _vehicle_table()
    else:
        table = _car_table()
    root = ET.fromstring(xml_bytes)
    mv = _child(root, "ModelVariables")
    units = []
    for sv in mv.findall("ScalarVariable"):
        var = table.get(sv.get("name", ""))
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
        unit_element(ud, u)
    children = list(root)
    idx = [i for i, c in enumerate(children) if c.tag == "CoSimulation"][0]
    root.insert(idx + 1, ud)
    # InitialUnknowns: every output (initial = calculated by default)
    ms = _child(root, "ModelStructure")
    if model in NO_FEEDTHROUGH:
        for unknown in _child(ms, "Outputs").findall("Unknown"):
            unknown.set("dependencies", "")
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
