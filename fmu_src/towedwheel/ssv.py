"""SSP 1.0 parameter values (``ssv:ParameterSet``): one writer for the SSP archive's
inline parameter bindings (``towedwheel.system.write_ssp``) and for the stand-alone
``.ssv`` files of ``towedwheel params export --format ssv``.

Reference: Modelica Association, "System Structure and Parameterization" 1.0, the
``SystemStructureParameterValues`` schema: ``ssv:ParameterSet`` (attributes ``version``
and ``name``) holding ``ssv:Parameters``, each ``ssv:Parameter`` (attribute ``name``, the
FMU variable's name) with one typed value element ``ssv:Real``, ``ssv:Integer``,
``ssv:Boolean`` or ``ssv:String`` (attribute ``value``).  Reals are written with
``repr`` (the shortest string that reads back to the same double); values are SI, as
the FMUs' variables.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from collections.abc import Mapping
from typing import Any

from .errors import ParameterError

__all__ = ["NS", "parameter_set", "parameter_values", "q", "read_ssv", "register_namespaces",
           "read_typed_value", "typed_value", "write_ssv"]

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}


def q(prefix: str, tag: str) -> str:
    """The qualified tag ``{namespace}tag`` of an SSP element."""
    return f"{{{NS[prefix]}}}{tag}"


def register_namespaces() -> None:
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)


def typed_value(parent: ET.Element, prefix: str, value: Any) -> None:
    """The typed value element of ``value`` (bool before int: a bool is an int)."""
    if isinstance(value, bool):
        ET.SubElement(parent, q(prefix, "Boolean"), {"value": str(value).lower()})
    elif isinstance(value, int):
        ET.SubElement(parent, q(prefix, "Integer"), {"value": str(value)})
    elif isinstance(value, float):
        ET.SubElement(parent, q(prefix, "Real"), {"value": repr(value)})
    else:
        ET.SubElement(parent, q(prefix, "String"), {"value": str(value)})


def parameter_set(values: Mapping[str, Any], name: str,
                  parent: ET.Element | None = None) -> ET.Element:
    """The ``ssv:ParameterSet`` of ``values`` ({FMU variable name: value}), appended to
    ``parent`` if given."""
    attrs = {"version": "1.0", "name": name}
    ps = ET.Element(q("ssv", "ParameterSet"), attrs) if parent is None else \
        ET.SubElement(parent, q("ssv", "ParameterSet"), attrs)
    params = ET.SubElement(ps, q("ssv", "Parameters"))
    for var, val in values.items():
        typed_value(ET.SubElement(params, q("ssv", "Parameter"), {"name": var}), "ssv", val)
    return ps


def write_ssv(path: str | Path, values: Mapping[str, Any], name: str) -> Path:
    """A stand-alone SSP parameter-values file (``.ssv``) with one parameter set."""
    register_namespaces()
    root = parameter_set(values, name)
    ET.indent(root)
    path = Path(path)
    path.write_bytes(ET.tostring(root, encoding="utf-8", xml_declaration=True))
    return path


def read_typed_value(val: ET.Element) -> Any:
    """The value of a typed element (``Real``, ``Integer``, ``Boolean``, else a string)
    of an ssv:Parameter or an OSP InitialValue: its tag, without the namespace, names the
    type."""
    kind, raw = val.tag.rsplit("}", 1)[-1], val.get("value", "")
    if kind == "Boolean":
        # xs:boolean (SSP's ssv:Boolean/@value, OSP's Boolean): true, false, 1 or 0
        # (another tool's value="1" was read as False)
        word = raw.strip()
        if word in ("true", "1"):
            return True
        if word in ("false", "0"):
            return False
        raise ParameterError(f"Boolean value {raw!r} is not an xs:boolean: true, false, "
                             f"1 or 0")
    if kind in ("Real", "Integer"):
        # a value that is not a number is refused naming it (before the twentieth session
        # a bare ValueError of float() or int())
        try:
            return float(raw) if kind == "Real" else int(raw)
        except ValueError:
            raise ParameterError(f"{kind} value {raw!r} is not " +
                                 ("a number" if kind == "Real" else "an integer")) from None
    return raw


def parameter_values(ps: ET.Element) -> dict[str, Any]:
    """{name: value} of an ``ssv:ParameterSet`` (or any element holding ssv:Parameter)."""
    out: dict[str, Any] = {}
    for p in ps.iter(q("ssv", "Parameter")):
        name = p.get("name", "")
        if not name or len(p) != 1:
            raise ParameterError(f"ssv:Parameter {name!r} must have a name and one typed "
                                 f"value (ssv:Real, ssv:Integer, ssv:Boolean, ssv:String), "
                                 f"found {len(p)} elements")
        try:
            out[name] = read_typed_value(p[0])
        except ParameterError as exc:
            raise ParameterError(f"ssv:Parameter '{name}': {exc}") from None
    return out


def read_ssv(path: str | Path) -> dict[str, Any]:
    """{name: value} of a ``.ssv`` file written by ``write_ssv``."""
    return parameter_values(ET.parse(path).getroot())
