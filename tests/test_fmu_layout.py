"""The FMU archives against the standard's "FMU Distribution" (probe22b session).

FMI 2.0.4 and 3.0 name the entry point of an FMU's documentation,
``documentation/index.html``, and of its licence information,
``documentation/licenses/license.{txt,html}``; the binaries sit in the standard's
platform folders (FMI 2.0: ``linux64``, ``win64``; FMI 3.0: ``x86_64-linux``,
``x86_64-windows``) under the model identifier.
"""

from __future__ import annotations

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
