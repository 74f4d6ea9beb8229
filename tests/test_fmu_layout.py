"""The FMU archives against the standard's "FMU Distribution" (probe22b session).

FMI 2.0.4 and 3.0 name the entry point of an FMU's documentation,
``documentation/index.html``, and of its licence information,
``documentation/licenses/license.{txt,html}``; the binaries sit in the standard's
platform folders (FMI 2.0: ``linux64``, ``win64``; FMI 3.0: ``x86_64-linux``,
``x86_64-windows``) under the model identifier.
"""

from __future__ import annotations

import re
import zipfile
from html.parser import HTMLParser
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

from conftest import CAR, CAR3, FMI3

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
NATIVE = ["TowedWheelNative", FMI3, CAR, CAR3]


class _Cells(HTMLParser):
    """The text of every table cell and every link target of a page."""

    def __init__(self):
        super().__init__()
        self.cells, self.links, self._in = [], [], False

    def handle_starttag(self, tag, attrs):
        self._in = tag == "td"
        if tag == "a":
            self.links.append(dict(attrs)["href"])

    def handle_endtag(self, tag):
        self._in = False

    def handle_data(self, data):
        if self._in:
            self.cells.append(data)


@pytest.mark.parametrize("model", NATIVE)
def test_the_documentation_has_its_entry_point_and_the_licence(built, model):
    """documentation/index.html names the model and every variable of its model
    description and links README.md and the licence, both in the archive;
    documentation/licenses/license.txt is the project's LICENSE, byte for byte.  Before
    the probe22b session documentation/ held README.md alone (no entry point, no
    licence)."""
    with zipfile.ZipFile(built.fmu(model)) as z:
        names = set(z.namelist())
        assert "documentation/index.html" in names, sorted(names)
        md = ET.fromstring(z.read("modelDescription.xml"))
        page = z.read("documentation/index.html").decode("utf-8")
        assert z.read("documentation/licenses/license.txt") == (ROOT / "LICENSE").read_bytes()
    assert md.get("modelName") in page
    cells = _Cells()
    cells.feed(page)
    variables = [v.get("name") for v in md.find("ModelVariables")]
    assert set(variables) <= set(cells.cells), set(variables) - set(cells.cells)
    assert {f"documentation/{link}" for link in cells.links} <= names, cells.links


class _Rows(HTMLParser):
    """The table rows of a page, each the list of its cells' text ("" for an empty
    cell)."""

    def __init__(self):
        super().__init__()
        self.rows, self._cell = [], None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = ""

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append(self._cell)
            self._cell = None


@pytest.mark.parametrize("model", NATIVE)
def test_the_documentations_table_is_the_model_descriptions_variables(built, model):
    """documentation/index.html's table, row by row, against modelDescription.xml read by
    fmpy (the reference: its own parser of both FMI versions): the variable's name,
    causality, unit (FMI 2.0: on the Real element; FMI 3.0: the variable's attribute)
    and description, in the description's order (mut22b: the columns were unchecked)."""
    from fmpy.model_description import read_model_description
    with zipfile.ZipFile(built.fmu(model)) as z:
        page = z.read("documentation/index.html").decode("utf-8")
    md = read_model_description(str(built.fmu(model)))
    rows = _Rows()
    rows.feed(page)
    assert rows.rows[0] == ["variable", "causality", "unit", "description"], rows.rows[0]
    want = [[v.name, v.causality, v.unit or "", v.description or ""]
            for v in md.modelVariables]
    assert rows.rows[1:] == want
    # the table is not empty of what it documents: units and descriptions are there
    assert sum(1 for r in want if r[2]) >= 5 and sum(1 for r in want if r[3]) >= 5, want


@pytest.mark.parametrize("model", NATIVE)
def test_binaries_in_the_standards_platform_folders(built, model):
    """Every file under binaries/ is <platform>/<modelIdentifier>.{so,dll} with a
    platform folder the standard names for the FMU's FMI version."""
    with zipfile.ZipFile(built.fmu(model)) as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
        binaries = [n for n in z.namelist() if n.startswith("binaries/")]
    ident = md.find("CoSimulation").get("modelIdentifier")
    allowed = ({"linux64": ".so", "win64": ".dll"} if md.get("fmiVersion") == "2.0"
               else {"x86_64-linux": ".so", "x86_64-windows": ".dll"})
    assert binaries
    for name in binaries:
        _, platform, file = name.split("/")
        assert platform in allowed and file == ident + allowed[platform], name


# SI base units of every unit the FMUs declare, written out by hand (FMI 2.0 section
# 2.2.2 and FMI 3.0 2.4.3: BaseUnit gives the exponents of kg, m, s, A, K, mol, cd, rad)
_BASE = {"1": {}, "1/s": {"s": -1}, "J": {"kg": 1, "m": 2, "s": -2},
         "N": {"kg": 1, "m": 1, "s": -2}, "N m": {"kg": 1, "m": 2, "s": -2},
         "N m s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
         "N s/m": {"kg": 1, "s": -1}, "N s/m^2": {"kg": 1, "m": -1, "s": -1},
         "N/m^2": {"kg": 1, "m": -1, "s": -2}, "N/rad": {"kg": 1, "m": 1, "s": -2, "rad": -1},
         "W": {"kg": 1, "m": 2, "s": -3}, "kg": {"kg": 1}, "kg m^2": {"kg": 1, "m": 2},
         "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s^2": {"m": 1, "s": -2},
         "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s^2": {"rad": 1, "s": -2},
         "s": {"s": 1}}


@pytest.mark.parametrize("model", ["TowedWheelNative", FMI3, CAR, CAR3, "TowedWheel",
                                   "TowingCar", "TowingVehicle", "TyreModels"])
def test_every_unit_has_its_si_base_unit(built, model):
    """Every Unit of UnitDefinitions carries its BaseUnit (an importer converts and
    checks connected variables by it; before the twenty-second session the units had
    names only, found by probe22b), with the exponents of the table above, and every
    unit a variable uses is defined."""
    root = ET.fromstring(zipfile.ZipFile(built.fmu(model)).read("modelDescription.xml"))
    got = {}
    for u in root.findall("./UnitDefinitions/Unit"):
        b = u.find("BaseUnit")
        assert b is not None, (model, u.get("name"))
        got[u.get("name")] = {k: int(v) for k, v in b.attrib.items()}
    for name, exps in got.items():
        assert exps == _BASE[name], (model, name, exps)
    used = {el.get("unit") for el in root.iter() if el.get("unit")}
    assert used <= set(got), (model, used - set(got))


def test_a_unit_outside_the_atoms_is_a_build_error():
    """base_unit parses only products of its atoms with integer powers: a unit it does
    not know (km/h) or a power that is not an integer stops the build instead of getting
    a wrong BaseUnit."""
    from towedwheel.fmu_build.common import BuildError, base_unit
    assert base_unit("N m s/rad") == {"kg": 1, "m": 2, "s": -1, "rad": -1}
    assert base_unit("kg m^2/s^2") == base_unit("J")
    # negative integer powers are integer powers: the same unit as its denominator form
    assert base_unit("s^-1") == base_unit("1/s") == {"s": -1}
    assert base_unit("N m^-2") == base_unit("N/m^2") == {"kg": 1, "m": -1, "s": -2}
    assert base_unit("rad s^-2") == base_unit("rad/s^2")
    for bad in ("km/h", "m^0.5", "deg/s"):
        with pytest.raises(BuildError, match=re.escape(repr(bad))):
            base_unit(bad)
