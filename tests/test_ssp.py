"""The coupled vehicle system as an SSP 1.0 archive (issue 13, item 4; issue 21, item 5;
issue 27: the native car): the nonlinear TowingVehicleNative and TowedWheelNative, the four hitch signals and the hitch
force back, written from the same description as OspSystemStructure.xml, loaded natively
by OSP libcosim and by NTNU's ecos (with both components' parameter values: one
parameter set name, towedwheel.system.SSP_PARAMETER_SET) and read by the project's fmpy
master, with the same results as the OSP file; libcosim's samples are run_master's
(the same times and count)."""

import zipfile
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.fmu
ROOT = Path(__file__).resolve().parents[1]
REC = {"car": ["Y", "v_hitch_y"], "trailer": ["psi", "F_hitch_y"]}


@pytest.fixture(scope="module")
def archive(built, tmp_path_factory):
    import towedwheel.fmu_build as builder
    # the archive build-fmu --ssp writes: the two native FMUs (no Python inside)
    native, car = built.fmu("TowedWheelNative"), built.fmu("TowingVehicleNative")
    return builder.build_ssp(tmp_path_factory.mktemp("ssp"), native, car), native, car


def test_archive_layout_and_round_trip(archive):
    from towedwheel.system import read_osp
    from towedwheel.system import read_ssp
    ssp, native, car = archive
    with zipfile.ZipFile(ssp) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/car.fmu",
                                        "resources/trailer.fmu"]
        assert z.read("resources/trailer.fmu") == Path(native).read_bytes()
    osp = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    back = read_ssp(ssp, extract_to=ssp.parent / "extracted")
    assert back.initial == osp.initial and back.connections == osp.connections
    assert back.base_step == osp.base_step and back.start_time == osp.start_time
    # the SSD names the four hitch signals and the force back, and the vehicle's and the
    # trailer's parameter values
    import xml.etree.ElementTree as ET
    from towedwheel.ssv import NS
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
              c.get("endConnector")) for c in root.iter(f"{{{NS['ssd']}}}Connection")}
    assert conns == {("car", n, "trailer", n) for n in ("v_hitch_x", "v_hitch_y",
                                                         "a_hitch_x", "a_hitch_y")} | {
        ("trailer", n, "car", n) for n in ("F_hitch_x", "F_hitch_y")}
    assert back.initial["car"]["manoeuvre"] == 3.0 and back.initial["trailer"]["l"] == 0.3
    # each component's connectors: one per connected variable, its kind the variable's
    # causality in that FMU's own modelDescription.xml (read by fmpy)
    from fmpy.model_description import read_model_description
    causality = {comp: {v.name: v.causality for v in read_model_description(str(f)).modelVariables}
                 for comp, f in (("trailer", native), ("car", car))}
    seen = set()
    for c in root.iter(f"{{{NS['ssd']}}}Component"):
        for cn in c.iter(f"{{{NS['ssd']}}}Connector"):
            comp, var = c.get("name"), cn.get("name")
            assert cn.get("kind") == causality[comp][var], (comp, var)
            seen.add((comp, var))
    assert seen == {(a, o) for a, o, _, _ in conns} | {(b, i) for _, _, b, i in conns}
    # a default experiment with a stop time (the standard allows none; pyssp-standard
    # needs one: tests/test_checkers.py)
    de = root.find(f"{{{NS['ssd']}}}DefaultExperiment")
    assert (de.get("startTime"), de.get("stopTime")) == ("0.0", "20.0")
    # one parameter set name for every component: the one ecos is told to apply
    from towedwheel.system import SSP_PARAMETER_SET
    names = {ps.get("name") for ps in root.iter(f"{{{NS['ssv']}}}ParameterSet")}
    assert names == {SSP_PARAMETER_SET}


def test_start_time_and_step_survive_both_files(archive, tmp_path):
    """A system's start time and communication step written to an OSP file and to an SSP
    archive are read back as written (a start time other than the shipped 0)."""
    from towedwheel.system import SystemStructure, read_osp, read_ssp, write_osp, write_ssp
    _, native, car = archive
    system = SystemStructure(base_step=2.5e-3, start_time=1.25,
                             simulators={"trailer": Path(native), "car": Path(car)},
                             initial={"trailer": {"l": 0.3}},
                             connections=[("car", "v_hitch_y", "trailer", "v_hitch_y")])
    osp = read_osp(write_osp(system, tmp_path / "OspSystemStructure.xml"))
    ssp = read_ssp(write_ssp(system, tmp_path / "s.ssp", stop_time=3.0))
    for back in (osp, ssp):
        assert (back.start_time, back.base_step) == (1.25, 2.5e-3)
        assert back.connections == system.connections
        assert back.initial["trailer"] == {"l": 0.3}


def test_libcosim_and_fmpy_master_run_the_archive(archive):
    """libcosim loads the .ssp itself (CosimExecution.from_ssp_file) and gives the OSP
    file's trajectory bitwise; the fmpy master reads it and gives its own OSP result
    bitwise; the two masters agree to round-off (both pass the initial outputs on)."""
    from towedwheel.master import run_libcosim_isolated, run_master
    from towedwheel.system import read_osp
    ssp, native, car = archive
    osp = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    osp.simulators = {"car": Path(car), "trailer": Path(native)}
    lc_ssp = run_libcosim_isolated(ssp, 2.0, record=REC)
    lc_osp = run_libcosim_isolated(osp, 2.0, record=REC)
    assert np.array_equal(lc_ssp["trailer.psi"], lc_osp["trailer.psi"])
    m_ssp = run_master(ssp, 2.0, record=REC)
    m_osp = run_master(osp, 2.0, record=REC)
    assert np.array_equal(m_ssp["trailer.psi"], m_osp["trailer.psi"])
    # the same samples: times and count (before: libcosim's last sample 1.999 s)
    assert np.array_equal(lc_ssp["time"], m_ssp["time"]) and lc_ssp["time"][-1] == 2.0
    assert lc_ssp["trailer.psi"].size == m_ssp["trailer.psi"].size == 2001
    d = np.max(np.abs(lc_ssp["trailer.psi"] - m_ssp["trailer.psi"]))
    print("libcosim vs fmpy master on the archive: max |delta psi|", d)
    assert d < 1e-12      # the same Jacobi scheme: round-off (measured 6.3e-16 rad)
    assert np.max(np.abs(m_ssp["trailer.psi"])) > 1e-4          # the lane change moved it


def test_run_libcosim_same_samples_as_run_master(archive):
    """run_libcosim returns the samples of run_master: the same times, the same count
    (t_end = 0.01 s: 11 samples, before 10), for a single FMU and for the archive."""
    from towedwheel.master import run_libcosim, run_master
    from towedwheel.system import SystemStructure
    ssp, native, car = archive
    single = SystemStructure(base_step=1e-3, start_time=0.0, simulators={"tw": Path(native)},
                             initial={"tw": {"psidot0": -2.0}})
    for system, rec in ((single, {"tw": ["psi"]}), (ssp, REC)):
        lc = run_libcosim(system, 0.01, record=rec)
        m = run_master(system, 0.01, record=rec, initial_transfer=system is single)
        assert lc["time"].size == m["time"].size == 11
        assert np.array_equal(lc["time"], m["time"]) and lc["time"][-1] == 0.01
    lc = run_libcosim(single, 0.01, record={"tw": ["psi"]})
    m = run_master(single, 0.01, record={"tw": ["psi"]})
    assert np.max(np.abs(lc["tw.psi"] - m["tw.psi"])) < 1e-15


def test_ecos_runs_the_archive_with_its_parameters(archive):
    """NTNU's ecos loads the archive unmodified and applies both components' values
    (the trailer's l = 0.3 m, not the default 0.1975 m): the trailer's psi against
    run_master, 5 s of the lane change.  Tolerance 1e-11 rad: the same Jacobi scheme,
    but ecos's clock is the sum of the steps (t = 4.9999999999999 s after 5000 steps of
    1 ms), so the FMUs interpolate their outputs at times an ulp or so off (measured
    6.5e-14 rad; before, with a parameter set name per component, ecos applied one
    component's values only: 0.24 rad off at 5 s).  The OSP file as an ecos structure
    gives the same numbers."""
    from _tools import require_module
    require_module("ecospy", "ecospy 0.7.2 (NTNU's ecos; needs libtbb12)")
    from towedwheel.master import run_ecos, run_master
    from towedwheel.system import read_osp
    ssp, native, car = archive
    rec = {"car": ["Y"], "trailer": ["psi", "l"]}
    e = run_ecos(ssp, 5.0, record=rec)
    m = run_master(ssp, 5.0, record=rec)
    assert e["trailer.l"][0] == 0.3 and np.array_equal(e["time"], m["time"])
    d = np.max(np.abs(e["trailer.psi"] - m["trailer.psi"]))
    print("ecos vs fmpy master on the archive, 5 s: max |delta psi|", d)
    assert d < 1e-11
    assert np.max(np.abs(m["trailer.psi"])) > 0.1                 # the lane change moved it
    osp = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    osp.simulators = {"car": Path(car), "trailer": Path(native)}
    assert np.array_equal(run_ecos(osp, 5.0, record=rec)["trailer.psi"], e["trailer.psi"])


def test_the_runs_leave_the_temporary_folder_as_they_found_it(archive, tmp_path,
                                                               monkeypatch):
    """Every master, on the archive and on a SystemStructure, removes what it put in the
    temporary folder: run_master's and run_ecos's extraction of the archive, run_libcosim's
    OSP file, run_libcosim_isolated's result file, ecos's own extraction (ecospy 0.7.2
    leaves TMPDIR/ecos_ssp_<uuid>; run_ecos points TMPDIR into a folder of its own and
    removes it) and TMPDIR itself restored.  Before, each run left 0.5-2 MB behind.  The
    temporary folder (Python's and TMPDIR for the C++ engines) is a fresh folder here, so
    anything left in it is this test's."""
    import tempfile
    from _tools import require_module
    from towedwheel.master import run_ecos, run_libcosim, run_libcosim_isolated, run_master
    from towedwheel.system import read_osp
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    ssp, native, car = archive
    osp = read_osp(ROOT / "scenarios" / "vehicle" / "OspSystemStructure.xml")
    osp.simulators = {"car": Path(car), "trailer": Path(native)}
    rec = {"trailer": ["psi"]}
    runs = {"run_master(ssp)": lambda: run_master(ssp, 0.01, record=rec),
            "run_libcosim(ssp)": lambda: run_libcosim(ssp, 0.01, record=rec),
            "run_libcosim(system)": lambda: run_libcosim(osp, 0.01, record=rec),
            "run_libcosim_isolated(system)": lambda: run_libcosim_isolated(osp, 0.01,
                                                                           record=rec)}
    try:
        require_module("ecospy", "ecospy 0.7.2 (NTNU's ecos; needs libtbb12)")
        runs["run_ecos(ssp)"] = lambda: run_ecos(ssp, 0.01, record=rec)
        runs["run_ecos(system)"] = lambda: run_ecos(osp, 0.01, record=rec)
    except pytest.skip.Exception:
        pass
    for name, run in runs.items():
        out = run()
        assert out["trailer.psi"].size == 11, name
        assert sorted(p.name for p in tmp.iterdir()) == [], name
        assert tempfile.gettempdir() == str(tmp)
    import os
    assert os.environ["TMPDIR"] == str(tmp)


def test_bad_archives_are_errors(tmp_path):
    from towedwheel.params import ParameterError
    from towedwheel.system import read_ssp
    with pytest.raises(ParameterError, match="does not exist"):
        read_ssp(tmp_path / "missing.ssp")
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("readme.txt", "no system here")
    with pytest.raises(ParameterError, match="no SystemStructure.ssd"):
        read_ssp(bad)


def test_ssv_values_keep_their_types(tmp_path):
    """An SSV parameter set (towedwheel.ssv) keeps each value's type and value: a Boolean,
    an Integer (an FMU's Integer or Enumeration variable; not a float), a Real to the
    last bit (repr), a String; bool before int (a bool is an int in Python)."""
    from towedwheel.ssv import read_ssv, write_ssv
    values = {"flag": True, "off": False, "n": 97, "big": -2 ** 40, "v": 0.1 + 0.2,
              "tiny": 5e-324, "name": "trailer <1>"}
    back = read_ssv(write_ssv(tmp_path / "p.ssv", values, "set"))
    assert back == values
    assert {k: type(v) for k, v in back.items()} == {k: type(v) for k, v in values.items()}


def test_ssv_booleans_are_read_as_xs_boolean():
    """ssv:Boolean/@value is an xs:boolean (SSP 1.0's SystemStructureParameterValues.xsd):
    true, false, 1 and 0 (another tool's value="1" was read as False before the twentieth
    session); anything else is refused naming the value, not read as False."""
    import xml.etree.ElementTree as ET

    from towedwheel.params import ParameterError
    from towedwheel.ssv import read_typed_value
    ns = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
    for raw, want in (("true", True), ("1", True), ("false", False), ("0", False),
                      (" 1 ", True)):
        assert read_typed_value(ET.Element(ns + "Boolean", {"value": raw})) is want, raw
    for raw in ("yes", "", "2"):
        with pytest.raises(ParameterError, match="not an xs:boolean"):
            read_typed_value(ET.Element(ns + "Boolean", {"value": raw}))


def _trailer_bound_to(source):
    """An edit for _variant: the trailer's parameter bindings replaced by one external
    binding to ``source``."""
    import re

    def edit(s):
        i = s.index('<ssd:Component name="trailer"')
        return s[:i] + re.sub(r"<ssd:ParameterBindings>.*?</ssd:ParameterBindings>",
                              f'<ssd:ParameterBindings><ssd:ParameterBinding '
                              f'source="{source}"/></ssd:ParameterBindings>',
                              s[i:], count=1, flags=re.S)
    return edit


def _variant(archive_path, tmp_path, name, edit):
    """A copy of the archive with its SystemStructure.ssd passed through ``edit``."""
    out = tmp_path / f"{name}.ssp"
    with zipfile.ZipFile(archive_path) as zi, zipfile.ZipFile(out, "w") as zo:
        for it in zi.infolist():
            data = zi.read(it)
            if it.filename == "SystemStructure.ssd":
                new = edit(data.decode())
                assert new != data.decode(), name           # the edit took
                data = new.encode()
            zo.writestr(it, data)
    return out


_M = '<ssv:Parameter name="m">\n                    <ssv:Real value="10.0" />'


def test_bad_values_of_an_archive_are_errors_naming_them(archive, tmp_path):
    """A parameter value, a time or a connection of an archive that cannot be read is a
    ParameterError naming it (before the twentieth session a bare ValueError of float()
    or int(), an IndexError for a parameter without its typed value, a KeyError in the
    run for a connection to a component that is not there)."""
    import re

    from towedwheel.params import ParameterError
    from towedwheel.system import read_ssp
    ssp = archive[0]
    cases = {
        "m_abc": (lambda s: s.replace(_M, _M.replace("10.0", "abc")),
                  "ssv:Parameter 'm': Real value 'abc' is not a number"),
        "m_empty": (lambda s: s.replace(_M, _M.replace(' value="10.0"', "")),
                    "'m': Real value '' is not a number"),
        "int_x": (lambda s: s.replace(_M, _M.replace('Real value="10.0"',
                                                      'Integer value="x"')),
                  "'m': Integer value 'x' is not an integer"),
        "no_value": (lambda s: s.replace(_M, '<ssv:Parameter name="m">'),
                     "ssv:Parameter 'm' must have a name and one typed value"),
        "step_abc": (lambda s: re.sub(r'<BaseStepSize value="[^"]*"',
                                      '<BaseStepSize value="abc"', s),
                     "BaseStepSize 'abc' is not a number"),
        "start_x": (lambda s: s.replace('startTime="0.0"', 'startTime="x"'),
                    "startTime 'x' is not a number"),
        "lorry": (lambda s: s.replace('endElement="car"', 'endElement="lorry"', 1),
                  "names component 'lorry', not in the system"),
    }
    for name, (edit, msg) in cases.items():
        with pytest.raises(ParameterError, match=re.escape(msg)):
            read_ssp(_variant(ssp, tmp_path, name, edit), extract_to=tmp_path / name)


def test_every_engine_refuses_a_bad_run_naming_the_value(archive):
    """t_end before the start, NaN, infinite or not a number, a step longer than twice
    the run, a record of a variable or component that does not exist: a ParameterError
    naming the value from run_master, run_libcosim and run_ecos, before anything runs
    (before the twentieth session numpy's "negative dimensions", "cannot convert float
    NaN to integer", libcosimpy's AssertionError, ecos's ZeroDivisionError or KeyError;
    h = 1e300 ran no step and returned the initial sample)."""
    from towedwheel.master import run_ecos, run_libcosim, run_master
    from towedwheel.params import ParameterError
    from towedwheel.system import opened_system, with_overrides
    ssp = archive[0]
    with opened_system(ssp) as s:
        huge = with_overrides(s, None, 1e300)
        for run in (run_master, run_libcosim, run_ecos):
            for t_end in (-1.0, float("nan"), float("inf"), "2"):
                with pytest.raises(ParameterError, match=r"t_end = .* is out of range"):
                    run(s, t_end, record=REC)
            with pytest.raises(ParameterError, match=r"t_end = 0.01 is out of range"):
                run(huge, 0.01, record=REC)
            with pytest.raises(ParameterError, match="variable 'nope' does not exist in "
                                                     "component 'trailer'"):
                run(s, 0.01, record={"trailer": ["nope"]})
            with pytest.raises(ParameterError, match="component 'Nope' is not in the system"):
                run(s, 0.01, record={"Nope": ["psi"]})
            # a start value of a component the system lacks (probe24c: run_master and
            # libcosim ignored it, ecos crashed its process with a segmentation fault)
            with pytest.raises(ParameterError, match="initial values: component 'Nope' is "
                                                     "not in the system"):
                run(with_overrides(s, {"Nope": {"m": 1.0}}), 0.01, record=REC)


def test_an_initial_value_an_fmu_refuses_is_an_error_in_every_engine(archive, tmp_path):
    """A trailer mass of -10 kg in the archive: an FmuError naming it from every engine
    (before the twentieth session ecos ran on, the trailer refusing every step, and
    returned psi = 0 and F_hitch = 0; libcosim aborted its process, which
    run_libcosim_isolated reported as "exited with status -6"); a value for a variable
    the FMU does not have is a ParameterError (libcosim and ecos ignored it)."""
    from towedwheel.importer import FmuError
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.params import ParameterError
    ssp = archive[0]
    neg = _variant(ssp, tmp_path, "m_neg", lambda s: s.replace(_M, _M.replace("10.0", "-10")))
    bogus = _variant(ssp, tmp_path, "bogus", lambda s: s.replace(
        _M, '<ssv:Parameter name="bogus"><ssv:Real value="1" /></ssv:Parameter>' + _M))
    for run in (run_master, run_ecos, run_libcosim_isolated):
        with pytest.raises(FmuError, match=r"trailer FMU: .*'m' = -10 is out of range"):
            run(neg, 0.01, record=REC)
        with pytest.raises(ParameterError, match="variable 'bogus' does not exist in "
                                                 "component 'trailer'"):
            run(bogus, 0.01, record=REC)


def test_an_external_ssv_binding_is_applied_by_every_engine(archive, tmp_path):
    """An archive whose trailer is parameterised by an external .ssv (SSP 1.0's
    ``ssd:ParameterBinding source=...``), as `towedwheel params export --format ssv`
    writes it (its set named after the file, not SSP_PARAMETER_SET): every engine runs
    the trailer with the file's values.  Before the twenty-first session libcosim
    applied the file while the fmpy master (read_ssp) and ecos (which applies only the
    set it is told by name) ran the trailer at the FMU's defaults, l = 0.1975 m instead
    of the file's 0.05 m, psi 0.05 rad apart at 2 s, without a word."""
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.params_cli import export_values
    from towedwheel.ssv import write_ssv
    from towedwheel.system import parameter_set_names, read_ssp
    values = export_values(ROOT / "scenarios" / "params" / "wheelchair_castor_2ms.toml")
    values["psidot0"] = 0.0
    ssv = write_ssv(tmp_path / "castor.ssv", values, "wheelchair_castor_2ms")
    ext = _variant(archive[0], tmp_path, "external", _trailer_bound_to("resources/castor.ssv"))
    with zipfile.ZipFile(ext, "a") as z:
        z.write(ssv, "resources/castor.ssv")
    assert parameter_set_names(ext) == ["initial_values", "wheelchair_castor_2ms"]
    assert read_ssp(ext, extract_to=tmp_path / "x").initial["trailer"] == values
    rec = {"trailer": ["l", "J_A", "psidot0", "psi"]}
    runs = {run.__name__: run(ext, 0.5, record=rec)
            for run in (run_master, run_ecos, run_libcosim_isolated)}
    for name, r in runs.items():
        for var in ("l", "J_A", "psidot0"):
            assert r[f"trailer.{var}"][-1] == values[var], (name, var)
    # and the same trajectory (the documented 1e-9 between the engines)
    for name in ("run_ecos", "run_libcosim_isolated"):
        assert np.abs(runs[name]["trailer.psi"] - runs["run_master"]["trailer.psi"]).max() \
            < 1e-9, name
    # a binding whose file the archive does not hold: a ParameterError naming it
    from towedwheel.params import ParameterError
    missing = _variant(archive[0], tmp_path, "missing", _trailer_bound_to("resources/castor.ssv"))
    with pytest.raises(ParameterError, match="names 'resources/castor.ssv', not a file"):
        run_master(missing, 0.01, record=REC)


def test_an_integer_parameter_of_an_external_ssv_is_applied_by_ecos(archive, tmp_path):
    """An external .ssv (a set not named SSP_PARAMETER_SET, so run_ecos hands ecos the
    structure read_ssp reads) that sets the trailer's Integer parameter n = 12 (the mesh
    points, instead of the rule's choice): ecos runs the trailer with it, the same
    trajectory as run_master and libcosim.  Before the probe24f session run_ecos turned
    every int into a float, ecos found no real variable 'n' (its own one-line warning)
    and ran the trailer at the rule's n: psi 3.2e-4 rad off the others over 10 s."""
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.ssv import write_ssv
    from towedwheel.system import read_ssp
    values = dict(read_ssp(archive[0], extract_to=tmp_path / "base").initial["trailer"],
                  n=12)
    ssv = write_ssv(tmp_path / "n12.ssv", values, "n12")
    ext = _variant(archive[0], tmp_path, "n12", _trailer_bound_to("resources/n12.ssv"))
    with zipfile.ZipFile(ext, "a") as z:
        z.write(ssv, "resources/n12.ssv")
    runs = {run.__name__: run(ext, 1.0, record=REC)
            for run in (run_master, run_ecos, run_libcosim_isolated)}
    # n = 12 changes the run (against the archive's own trailer, the rule's n): well
    # above the engines' agreement, so the comparison below can see a dropped n
    own = run_master(archive[0], 1.0, record=REC)
    assert np.abs(own["trailer.psi"] - runs["run_master"]["trailer.psi"]).max() > 1e-6
    # the documented agreement between the engines (1e-9 rad; measured 1e-14)
    for name in ("run_ecos", "run_libcosim_isolated"):
        assert np.abs(runs[name]["trailer.psi"] - runs["run_master"]["trailer.psi"]).max() \
            < 1e-9, name


def test_a_value_not_of_its_variables_type_is_applied_alike_by_every_engine(archive,
                                                                             tmp_path):
    """A number written with another type than its FMU variable's, as a hand-written .ssv
    or an OSP start value may have it: ``ssv:Real value="12"`` for the trailer's Integer
    n in the archive's own set, and n = 12 (an int) with sliding = 1 (for the Boolean) as
    start values of a SystemStructure: every engine applies them, the same trajectory
    (the documented 1e-9 rad between the engines; measured 1e-14).  Before the probe24f
    session ecos (warning "No variable named 'n' of type real") and libcosim (without a
    word) dropped the archive's n, 3e-6 rad off run_master at 1 s, and run_libcosim of
    the SystemStructure failed in libcosim ("Cannot assign a value of type 'real' to a
    variable of type 'integer'": write_osp wrote every number as Real)."""
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.system import opened_system, with_overrides
    real_n = _variant(archive[0], tmp_path, "real_n", lambda s: s.replace(
        _M, '<ssv:Parameter name="n"><ssv:Real value="12" /></ssv:Parameter>' + _M))
    own = run_master(archive[0], 1.0, record=REC)
    with opened_system(archive[0]) as s:
        structure = with_overrides(s, {"trailer": {"n": 12, "sliding": 1}})
        for system in (real_n, structure):
            runs = {run.__name__: run(system, 1.0, record=REC)
                    for run in (run_master, run_ecos, run_libcosim_isolated)}
            # n = 12 changes the run (the archive's trailer has the rule's n): far above
            # the engines' agreement, so a dropped n shows
            assert np.abs(own["trailer.psi"] - runs["run_master"]["trailer.psi"]).max() \
                > 1e-6
            for name in ("run_ecos", "run_libcosim_isolated"):
                assert np.abs(runs[name]["trailer.psi"]
                              - runs["run_master"]["trailer.psi"]).max() < 1e-9, name


@pytest.mark.parametrize("value, said", [
    ('<ssv:Real value="20.5" />', r"trailer\.n = 20\.5 is not an integer \(Integer variable\)"),
    ('<ssv:String value="twenty" />', r"trailer\.n = 'twenty' is not a number"),
])
def test_a_bad_integer_value_is_refused_by_every_engine(archive, tmp_path, value, said):
    """n = 20.5 for the trailer's Integer n: a ParameterError naming it in every engine
    (before the probe24f session int() truncated it and every engine ran n = 20)."""
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.params import ParameterError
    bad = _variant(archive[0], tmp_path, "bad_n", lambda s: s.replace(
        _M, f'<ssv:Parameter name="n">{value}</ssv:Parameter>' + _M))
    for run in (run_master, run_ecos, run_libcosim_isolated):
        with pytest.raises(ParameterError, match=said):
            run(bad, 0.01, record=REC)


def test_a_string_for_a_boolean_is_refused(archive, tmp_path):
    """``ssv:String value="false"`` for the trailer's Boolean sliding: a ParameterError
    naming it (before the probe24f session bool("false") switched sliding on)."""
    from towedwheel.master import run_master
    from towedwheel.params import ParameterError
    bad = _variant(archive[0], tmp_path, "bad_sliding", lambda s: s.replace(
        _M, '<ssv:Parameter name="sliding"><ssv:String value="false" /></ssv:Parameter>'
        + _M))
    with pytest.raises(ParameterError, match=r"trailer\.sliding = 'false' is not a Boolean"):
        run_master(bad, 0.01, record=REC)


@pytest.mark.parametrize("t_end, n", [(0.02049, 20), (0.0206, 21)])
def test_every_engine_ends_at_the_communication_point_nearest_to_t_end(archive, t_end, n):
    """The runners' documented rule (docs/vehicle_cosim.md: the run ends at the
    communication point nearest to t_end, as its time shows), the archive's h = 1 ms:
    n steps, the last time start + n h, in every engine, the same samples.  Before the
    twenty-first session run_ecos compared its clock with t_end itself and raised
    "RuntimeError: ecos ended at t = 1.0000000000000007, not 1.00049" for a run that had
    ended where the others end."""
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    ssp = archive[0]
    runs = [run(ssp, t_end, record=REC) for run in (run_master, run_ecos, run_libcosim_isolated)]
    for r in runs:
        assert r["time"].size == n + 1 and r["time"][-1] == pytest.approx(n * 1e-3, abs=1e-15)
        assert np.abs(r["trailer.psi"] - runs[0]["trailer.psi"]).max() < 1e-9


@pytest.mark.parametrize("external_last", [True, False])
def test_a_components_bindings_are_applied_in_their_order(archive, tmp_path, external_last):
    """SSP 1.0 (SystemStructureDescription.xsd, ssd:ParameterBindings, as pyssp-standard
    ships it): "parameter values in ParameterBinding sources appearing at a succeeding
    position in the element order taking priority over prior sources at the same
    hierarchy level".  The trailer's inline set (l = 0.3 m, the archive's) and an
    external .ssv with l = 0.05 m and J_A = 0.123 kg m^2: with the file second, l and J_A
    are the file's; with the file first, the inline set's values win (l = 0.3 m); every
    other name the inline set's either way."""
    import re

    from towedwheel.ssv import write_ssv
    from towedwheel.system import read_ssp
    inline = read_ssp(archive[0], extract_to=tmp_path / "base").initial["trailer"]
    assert inline["l"] == 0.3
    ssv = write_ssv(tmp_path / "over.ssv", {"l": 0.05, "J_A": 0.123}, "over")
    ext = '<ssd:ParameterBinding source="resources/over.ssv"/>'

    def add(s):
        i = s.index('<ssd:Component name="trailer"')
        m = re.compile(r"<ssd:ParameterBindings>(.*?)</ssd:ParameterBindings>", re.S)
        body = m.search(s, i).group(1)
        new = body + ext if external_last else ext + body
        return s[:i] + m.sub(lambda _: f"<ssd:ParameterBindings>{new}"
                             f"</ssd:ParameterBindings>", s[i:], count=1)
    two = _variant(archive[0], tmp_path, f"two_{external_last}", add)
    with zipfile.ZipFile(two, "a") as z:
        z.write(ssv, "resources/over.ssv")
    got = read_ssp(two, extract_to=tmp_path / "x").initial["trailer"]
    want = dict(inline, **{"l": 0.05, "J_A": 0.123}) if external_last else \
        dict({"l": 0.05, "J_A": 0.123}, **inline)
    assert got == want
    assert got["l"] == (0.05 if external_last else 0.3)


def test_an_external_binding_outside_the_archive_is_an_error(archive, tmp_path):
    """An external binding's source is a file of the archive (SSP 1.0: relative to the
    archive's root): source="../outside.ssv" is a ParameterError naming it, even when a
    file of that name lies next to the extraction folder (it is not read)."""
    from towedwheel.params import ParameterError
    from towedwheel.ssv import write_ssv
    from towedwheel.system import read_ssp
    write_ssv(tmp_path / "outside.ssv", {"l": 0.05}, "outside")

    out = _variant(archive[0], tmp_path, "outside", _trailer_bound_to("../outside.ssv"))
    with pytest.raises(ParameterError, match=r"names '\.\./outside\.ssv', not a file of "
                                             r"the archive"):
        read_ssp(out, extract_to=tmp_path / "x")


@pytest.mark.parametrize("what", ["system", "prefix", "mapping"])
def test_bindings_read_ssp_cannot_apply_are_refused(archive, tmp_path, what):
    """The SSP 1.0 bindings read_ssp does not read, refused by name instead of ignored
    (noticed by the mut21e helper: the trailer then ran at the values of the other
    bindings or the FMU's defaults): the system's own ssd:ParameterBindings (which rank
    above a component's), a binding's prefix and its ssd:ParameterMapping (both rename
    the set's parameters)."""
    from towedwheel.params import ParameterError
    from towedwheel.system import read_ssp

    def edit(s):
        if what == "system":
            i = s.index("<ssd:Connections")
            return (s[:i] + '<ssd:ParameterBindings><ssd:ParameterBinding source="x.ssv"/>'
                    '</ssd:ParameterBindings>' + s[i:])
        i = s.index('<ssd:Component name="trailer"')
        j = s.index("<ssd:ParameterBinding", s.index("<ssd:ParameterBindings", i) + 23)
        k = j + len("<ssd:ParameterBinding")     # the binding's own tag, not the list's
        if what == "prefix":
            return s[:k] + ' prefix="trailer."' + s[k:]
        close = s.index("</ssd:ParameterBinding>", j)
        return s[:close] + "<ssd:ParameterMapping/>" + s[close:]
    out = _variant(archive[0], tmp_path, what, edit)
    needle = ("of the ssd:System itself are not supported" if what == "system" else
              "component 'trailer' has a prefix or an ssd:ParameterMapping: not supported")
    with pytest.raises(ParameterError, match=needle):
        read_ssp(out, extract_to=tmp_path / "x")


# a trailer far outside realistic sets (b/k = 930 s, tests/test_failures.py): at standstill
# its second doStep of 10 ms is refused, fmi2Discard (non-finite state at the rule's step)
_DIVERGES = dict(l=0.07904, sigma=0.0002073, a=0.001329, J_A=6.672, k=10.04, b=9333.0,
                 b_t=71.54, F_z=812.8, mu_s=11.6, mu_d=4.696, m=0.0, l_c=-0.06186,
                 v_hitch_x=0.0, psidot0=-0.5)


@pytest.mark.parametrize("model", ["TowedWheelNative", "TowedWheelNative3"])
def test_a_step_an_fmu_refuses_mid_run_is_an_error_in_every_engine(built, model, capfd):
    """An FMU that discards a doStep in the run: an FmuError naming the component from
    every engine (fmpy's master with the FMU's message; ecos with it too, read from its
    debug log; libcosim, which reads FMI 2.0 only, with the time it stopped and its own
    words); the FMU's warning before it reaches stderr in ecos as in fmpy's master.
    Before the twenty-second session ecos went on stepping, the FMU refusing every step,
    and run_ecos returned psi frozen at 5.5e5 rad for 0.2 s without a word (ecos logs an
    FMU's statuses only at its debug level); run_libcosim raised "libcosim recorded the
    steps [0 1 2]..[0 1 2] of tw.psi", run_libcosim_isolated "child process exited with
    status 1"."""
    from towedwheel.importer import FmuError
    from towedwheel.master import run_ecos, run_libcosim_isolated, run_master
    from towedwheel.system import SystemStructure
    system = SystemStructure(base_step=1e-2, start_time=0.0,
                             simulators={"tw": Path(built.fmu(model))},
                             initial={"tw": dict(_DIVERGES)})
    said = (r"tw FMU: .*\[discard\]: TowedWheelNative: doStep\(t = 0\.02, h = 0\.01\) "
            r"rejected: non-finite state")
    runs = [run_ecos] + ([run_master] if model == "TowedWheelNative" else [])
    for run in runs:
        capfd.readouterr()
        with pytest.raises(FmuError, match=said):
            run(system, 0.2, record={"tw": ["psi"]})
        err = capfd.readouterr().err
        assert "towedwheel: tw FMU warning: TowedWheelNative: doStep(t = 0.01, h = 0.01): " \
               "the lateral force |F_y| reached" in err, (run.__name__, err)
    if model == "TowedWheelNative":
        with pytest.raises(FmuError, match=r"libcosim stopped at t = 0\.02 s of t_end = 0\.2 "
                                           r"s: Simulation error: tw: Step not complete"):
            run_libcosim_isolated(system, 0.2, record={"tw": ["psi"]})
    # a good run of the same FMU in ecos prints nothing of ecos's debug log
    good = SystemStructure(base_step=1e-3, start_time=0.0,
                           simulators={"tw": Path(built.fmu(model))},
                           initial={"tw": {"psidot0": -2.0}})
    capfd.readouterr()
    r = run_ecos(good, 0.05, record={"tw": ["psi"]})
    out = capfd.readouterr()
    assert r["tw.psi"].size == 51 and "[ecos]" not in out.out + out.err, out


def test_run_libcosim_isolated_works_from_a_script_without_a_main_guard(built, tmp_path):
    """A user's script that calls run_libcosim_isolated at its top level (no ``if
    __name__ == "__main__":``), run as ``python script.py`` from a folder of its own: it
    ends with status 0 and the result, the same as run_master's.  Before the
    twenty-second session the child was multiprocessing's "spawn", which imports the
    caller's main module again: the script re-ran in the child and failed with "libcosim
    child process exited with status 1 (no result written)"."""
    import subprocess
    import sys

    import towedwheel
    fmu = built.fmu("TowedWheelNative")
    script = tmp_path / "my_run.py"
    script.write_text(
        "from pathlib import Path\n"
        "from towedwheel.master import run_libcosim_isolated, run_master\n"
        "from towedwheel.system import SystemStructure\n"
        f"s = SystemStructure(base_step=1e-3, start_time=0.0, simulators={{'tw': Path({str(fmu)!r})}},\n"
        "                    initial={'tw': {'psidot0': -2.0}})\n"
        "r = run_libcosim_isolated(s, 0.05, record={'tw': ['psi']})\n"
        "m = run_master(s, 0.05, record={'tw': ['psi']})\n"
        "print('RESULT', r['tw.psi'].size, abs(r['tw.psi'] - m['tw.psi']).max())\n")
    env = dict(__import__("os").environ)
    env["PYTHONPATH"] = str(Path(towedwheel.__file__).resolve().parents[1])
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    line = next(x for x in p.stdout.splitlines() if x.startswith("RESULT"))
    _, size, diff = line.split()
    # 51 samples (0.05 s at 1 ms); libcosim and fmpy's master: the documented 1e-9 rad
    assert int(size) == 51 and float(diff) < 1e-9, line
