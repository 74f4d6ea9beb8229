"""The coupled system's description: an OSP system structure file, or an SSP 1.0 archive.

The system (FMUs, initial values, connections, communication step) is described once, in
``scenarios/vehicle/OspSystemStructure.xml`` (the format OSP libcosim reads);
``read_osp``/``write_osp`` read and write that format, ``write_ssp``/``read_ssp`` the
same ``SystemStructure`` as an SSP archive, and ``load_system`` either.  The masters
(``towedwheel.master``) run what this module reads.

SSP (System Structure and Parameterization, Modelica Association, version 1.0) packs a
co-simulation system into one zip file: ``SystemStructure.ssd`` (the components, their
connectors and parameter values, the connections, the default experiment) and the FMUs
under ``resources/``, so that

- OSP libcosim loads it natively (``CosimExecution.from_ssp_file``; ``master.run_libcosim``
  with an ``.ssp`` path), and so does NTNU's ecos (``ecospy.EcosSimulation(ssp_path=...)``;
  ``master.run_ecos``), and
- the project's fmpy master runs it (``master.run_master`` with an ``.ssp`` path).

The parameter values: every component's ``ssv:ParameterSet`` has the one name
``SSP_PARAMETER_SET`` ("initial_values").  libcosim and the fmpy master apply every
component's values whatever the name; ecos applies, at initialisation, the one set it is
given by name to every component that has values under that name
(``EcosSimulation.init(parameter_set="initial_values")``), so per-component names (as
before issue 21: car_initial_values, trailer_initial_values) left one of the two
components at its defaults in ecos (the trailer's psi 0.24 rad off at 5 s).

What is written (and read): one ``ssd:System`` of ``ssd:Component`` elements (type
``application/x-fmu-sharedlibrary``, ``source="resources/<name>.fmu"``), a connector for
every connected variable (kind ``input``/``output``, ``ssc:Real``), the initial values
as an inline ``ssv:ParameterSet`` in ``ssd:ParameterBindings`` (Real, Integer, Boolean,
String), ``ssd:Connection`` elements, and ``ssd:DefaultExperiment`` with the start time
and the communication step in an annotation (``towedwheel:BaseStepSize``, SSP's place for
tool data; libcosim takes the step as an argument).  Not used: signal dictionaries,
units on connectors, linear transformations, nested systems.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from .params import ParameterError
from .ssv import parameter_set, parameter_values, read_typed_value, register_namespaces
from .ssv import q as _q

__all__ = ["SystemStructure", "read_osp", "write_osp", "load_system", "opened_system", "with_overrides",
           "write_ssp", "read_ssp", "parameter_set_names", "SSD_NAME", "SSP_PARAMETER_SET"]

_NS = "{http://opensimulationplatform.com/MSMI/OSPSystemStructure}"


@dataclass
class SystemStructure:
    base_step: float
    start_time: float
    simulators: dict[str, Path]                       # name -> FMU path
    initial: dict[str, dict[str, object]] = field(default_factory=dict)
    connections: list[tuple[str, str, str, str]] = field(default_factory=list)
    # (source simulator, output, target simulator, input)


def _seconds(raw: str | None, what: str, where: Path) -> float:
    """A time of the system's file, a float; otherwise a ParameterError naming it
    (before the twentieth session a bare ValueError of float())."""
    try:
        return float(raw if raw is not None else "")
    except ValueError:
        raise ParameterError(f"{where}: {what} {raw!r} is not a number") from None


def read_osp(path: str | Path) -> SystemStructure:
    path = Path(path)
    root = ET.parse(path).getroot()

    def find(el, tag):
        return el.find(_NS + tag)

    bs = find(root, "BaseStepSize")
    if bs is None:
        raise ParameterError(f"{path}: no BaseStepSize")
    base = _seconds(bs.text, "BaseStepSize", path)
    st = find(root, "StartTime")
    sims, init = {}, {}
    for s in find(root, "Simulators"):
        name = s.get("name")
        sims[name] = (path.parent / s.get("source")).resolve()
        iv = {}
        ivs = find(s, "InitialValues")
        for v in (ivs if ivs is not None else []):
            iv[v.get("variable")] = read_typed_value(list(v)[0])
        init[name] = iv
    conns = []
    cs = find(root, "Connections")
    for c in (cs if cs is not None else []):
        a, b = list(c)
        conns.append((a.get("simulator"), a.get("name"), b.get("simulator"), b.get("name")))
    return SystemStructure(base_step=base,
                           start_time=_seconds(st.text, "StartTime", path) if st is not None
                           else 0.0,
                           simulators=sims, initial=init, connections=conns)


def load_system(path: str | Path) -> SystemStructure:
    """The system of an OSP system structure file or of an SSP archive (``.ssp``; its
    FMUs extracted to a new temporary folder that the caller owns: ``opened_system``
    removes it after use)."""
    if Path(path).suffix == ".ssp":
        return read_ssp(path)
    return read_osp(path)


@contextmanager
def opened_system(system: SystemStructure | str | Path) -> Iterator[SystemStructure]:
    """``system`` as a SystemStructure for the duration of the ``with`` block: a
    SystemStructure as it is, an OSP file read, an SSP archive extracted into a temporary
    folder that is removed when the block ends (the masters run the system inside it; a
    run used to leave 2 MB of extracted FMUs in the temporary folder per archive)."""
    if isinstance(system, SystemStructure):
        yield system
    elif Path(system).suffix == ".ssp":
        # a loaded FMU binary cannot be removed on Windows: the folder is then left, not
        # an error after the run (ignore_cleanup_errors)
        with tempfile.TemporaryDirectory(prefix="towedwheel_ssp_",
                                         ignore_cleanup_errors=True) as d:
            yield read_ssp(system, extract_to=d)
    else:
        yield read_osp(system)


def write_osp(system: SystemStructure, path: str | Path) -> Path:
    """Write ``system`` as an OSP system structure file (FMU paths absolute)."""
    path = Path(path)
    root = ET.Element("OspSystemStructure", {
        "xmlns": _NS.strip("{}"), "version": "0.1"})
    ET.SubElement(root, "StartTime").text = repr(system.start_time)
    ET.SubElement(root, "BaseStepSize").text = repr(system.base_step)
    ET.SubElement(root, "Algorithm").text = "fixedStep"
    sims = ET.SubElement(root, "Simulators")
    for name, fmu in system.simulators.items():
        s = ET.SubElement(sims, "Simulator", {"name": name, "source": str(Path(fmu).resolve())})
        ivs = ET.SubElement(s, "InitialValues")
        for var, val in system.initial.get(name, {}).items():
            iv = ET.SubElement(ivs, "InitialValue", {"variable": var})
            if isinstance(val, bool):
                ET.SubElement(iv, "Boolean", {"value": str(val).lower()})
            elif isinstance(val, int):
                # an Integer variable's value (libcosim refuses a Real for it: before the
                # probe24f session every number was written as Real)
                ET.SubElement(iv, "Integer", {"value": str(val)})
            elif isinstance(val, float):
                ET.SubElement(iv, "Real", {"value": repr(float(val))})
            else:
                ET.SubElement(iv, "String", {"value": str(val)})
    cs = ET.SubElement(root, "Connections")
    for a, o, b, i in system.connections:
        c = ET.SubElement(cs, "VariableConnection")
        ET.SubElement(c, "Variable", {"simulator": a, "name": o})
        ET.SubElement(c, "Variable", {"simulator": b, "name": i})
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def with_overrides(system: SystemStructure, overrides: dict[str, dict] | None = None,
                   h: float | None = None) -> SystemStructure:
    init = {k: dict(v) for k, v in system.initial.items()}
    for k, v in (overrides or {}).items():
        init.setdefault(k, {}).update(v)
    return SystemStructure(base_step=system.base_step if h is None else float(h),
                           start_time=system.start_time, simulators=dict(system.simulators),
                           initial=init, connections=list(system.connections))


SSD_NAME = "SystemStructure.ssd"
#: the name of every component's parameter set (the one ecos is told to apply)
SSP_PARAMETER_SET = "initial_values"
_TW_ANNOTATION = "org.towedwheel.experiment"


def write_ssp(system: SystemStructure, path: str | Path, *, name: str = "towedwheel_system",
              stop_time: float | None = None) -> Path:
    """Write ``system`` (its FMU files included) as the SSP 1.0 archive ``path``."""
    register_namespaces()
    path = Path(path)
    root = ET.Element(_q("ssd", "SystemStructureDescription"),
                      {"version": "1.0", "name": name, "generationTool": "towedwheel"})
    sysel = ET.SubElement(root, _q("ssd", "System"), {"name": name})
    kinds: dict[tuple[str, str], str] = {}
    for a, o, b, i in system.connections:
        kinds[(a, o)] = "output"
        kinds[(b, i)] = "input"
    elements = ET.SubElement(sysel, _q("ssd", "Elements"))
    for comp, fmu in system.simulators.items():
        if not Path(fmu).is_file():
            raise ParameterError(f"FMU of component '{comp}' not found: {fmu}")
        c = ET.SubElement(elements, _q("ssd", "Component"), {
            "name": comp, "type": "application/x-fmu-sharedlibrary",
            "source": f"resources/{comp}.fmu"})
        conns = ET.SubElement(c, _q("ssd", "Connectors"))
        for (s, var), kind in kinds.items():
            if s == comp:
                cn = ET.SubElement(conns, _q("ssd", "Connector"), {"name": var, "kind": kind})
                ET.SubElement(cn, _q("ssc", "Real"))
        init = system.initial.get(comp, {})
        if init:
            pb = ET.SubElement(ET.SubElement(c, _q("ssd", "ParameterBindings")),
                               _q("ssd", "ParameterBinding"))
            parameter_set(init, SSP_PARAMETER_SET,
                          ET.SubElement(pb, _q("ssd", "ParameterValues")))
    cs = ET.SubElement(sysel, _q("ssd", "Connections"))
    for a, o, b, i in system.connections:
        ET.SubElement(cs, _q("ssd", "Connection"), {
            "startElement": a, "startConnector": o, "endElement": b, "endConnector": i})
    de_attr = {"startTime": repr(float(system.start_time))}
    if stop_time is not None:
        de_attr["stopTime"] = repr(float(stop_time))
    de = ET.SubElement(root, _q("ssd", "DefaultExperiment"), de_attr)
    ann = ET.SubElement(ET.SubElement(de, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                        {"type": _TW_ANNOTATION})
    ET.SubElement(ann, "BaseStepSize", {"value": repr(float(system.base_step))})
    ET.indent(root)
    xml = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    tmp = path.with_suffix(".ssp.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD_NAME, xml)
        for comp, fmu in system.simulators.items():
            z.write(fmu, f"resources/{comp}.fmu")
    shutil.move(tmp, path)
    return path


def _bindings(c: ET.Element, dest: Path, path: Path) -> Iterator[ET.Element]:
    """The ``ssv:ParameterSet`` elements of the component ``c``'s parameter bindings, in
    their order: inline (``ssd:ParameterValues``) or an external ``.ssv`` file named by
    the binding's ``source`` (relative to the archive's root, where the .ssd lies; SSP
    1.0).  Before the twenty-first session an external binding was ignored: the fmpy
    master ran that component at its FMU's defaults while libcosim applied the file."""
    for pb in c.iter(_q("ssd", "ParameterBinding")):
        # a prefix or a mapping renames the set's parameters (SSP 1.0): not read here, so
        # refused rather than applied under the wrong names (they were ignored)
        if pb.get("prefix") or pb.find(_q("ssd", "ParameterMapping")) is not None:
            raise ParameterError(f"{path}: the parameter binding of component "
                                 f"'{c.get('name')}' has a prefix or an ssd:ParameterMapping:"
                                 f" not supported (bind the FMU's variable names directly)")
        source = pb.get("source")
        if source is None:
            yield pb
            continue
        f = (dest / source.removeprefix("./")).resolve()
        if not f.is_relative_to(dest.resolve()) or not f.is_file():
            raise ParameterError(f"{path}: the parameter binding of component "
                                 f"'{c.get('name')}' names '{source}', not a file of the "
                                 f"archive")
        yield ET.parse(f).getroot()


def _component_values(c: ET.Element, dest: Path, path: Path) -> dict[str, object]:
    """{name: value} of the component ``c``'s parameter bindings (a later binding's value
    replaces an earlier one's)."""
    out: dict[str, object] = {}
    for ps in _bindings(c, dest, path):
        out.update(parameter_values(ps))
    return out


def parameter_set_names(path: str | Path) -> list[str]:
    """The names of the archive's parameter sets, inline and external, in file order
    (ecos applies only the set it is told by name: ``master.run_ecos`` checks them)."""
    with tempfile.TemporaryDirectory(prefix="ssp_") as tmp:
        dest = Path(tmp)
        with zipfile.ZipFile(path) as z:
            z.extractall(dest)
        root = ET.parse(dest / SSD_NAME).getroot()
        return [ps.get("name", "")
                for c in root.iter(_q("ssd", "Component"))
                for b in _bindings(c, dest, Path(path))
                for ps in ([b] if b.tag == _q("ssv", "ParameterSet")
                           else b.iter(_q("ssv", "ParameterSet")))]


def read_ssp(path: str | Path, extract_to: str | Path | None = None) -> SystemStructure:
    """The system of an SSP archive written by ``write_ssp`` (FMUs extracted to
    ``extract_to``, default a new temporary folder); unsupported content is an error
    (elements other than components, the system's own parameter bindings, a binding's
    prefix or parameter mapping)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"SSP archive '{path}' does not exist")
    dest = Path(extract_to or tempfile.mkdtemp(prefix="ssp_"))
    with zipfile.ZipFile(path) as z:
        if SSD_NAME not in z.namelist():
            raise ParameterError(f"'{path}' is not an SSP archive: no {SSD_NAME}")
        z.extractall(dest)
    root = ET.parse(dest / SSD_NAME).getroot()
    systems = root.findall(_q("ssd", "System"))
    if len(systems) != 1:
        raise ParameterError(f"{path}: expected one ssd:System, found {len(systems)}")
    sysel = systems[0]
    if sysel.find(_q("ssd", "ParameterBindings")) is not None:
        # the system's own bindings take priority over its components' (SSP 1.0): not
        # read here, so refused (they were ignored without a word)
        raise ParameterError(f"{path}: ssd:ParameterBindings of the ssd:System itself are "
                             f"not supported: bind each component's parameters")
    sims: dict[str, Path] = {}
    init: dict[str, dict[str, object]] = {}
    elements = sysel.find(_q("ssd", "Elements"))
    if elements is None:
        raise ParameterError(f"{path}: the ssd:System has no ssd:Elements")
    for c in elements:
        if c.tag != _q("ssd", "Component"):
            raise ParameterError(f"{path}: only ssd:Component elements are supported "
                                 f"(found {c.tag})")
        comp, source = c.get("name"), c.get("source")
        if comp is None or source is None:
            raise ParameterError(f"{path}: an ssd:Component without its name or source")
        sims[comp] = (dest / source).resolve()
        init[comp] = _component_values(c, dest, path)
    conns: list[tuple[str, str, str, str]] = []
    cs = sysel.find(_q("ssd", "Connections"))
    for c in (cs if cs is not None else []):
        ends = tuple(c.get(k, "") for k in ("startElement", "startConnector", "endElement",
                                              "endConnector"))
        if not all(ends):
            raise ParameterError(f"{path}: an ssd:Connection without its four ends")
        for comp in (ends[0], ends[2]):
            if comp not in sims:
                raise ParameterError(f"{path}: the ssd:Connection {ends[0]}.{ends[1]} -> "
                                     f"{ends[2]}.{ends[3]} names component '{comp}', not "
                                     f"in the system (components: {', '.join(sims)})")
        conns.append((ends[0], ends[1], ends[2], ends[3]))
    de = root.find(_q("ssd", "DefaultExperiment"))
    start = _seconds(de.get("startTime", "0"), "startTime", path) if de is not None else 0.0
    step = None
    if de is not None:
        for ann in de.iter(_q("ssc", "Annotation")):
            if ann.get("type") == _TW_ANNOTATION:
                bs = ann.find("BaseStepSize")
                if bs is None or bs.get("value") is None:
                    raise ParameterError(f"{path}: the annotation '{_TW_ANNOTATION}' has no "
                                         f"BaseStepSize value")
                step = _seconds(bs.get("value"), "BaseStepSize", path)
    if step is None:
        raise ParameterError(f"{path}: no communication step (annotation "
                             f"'{_TW_ANNOTATION}' of ssd:DefaultExperiment)")
    return SystemStructure(base_step=step, start_time=start, simulators=sims, initial=init,
                           connections=conns)
