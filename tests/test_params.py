"""Parameters: Tables 1 and 2 reproduce the printed dimensionless values; bad input."""

import math
import re
from pathlib import Path

import pytest

from towedwheel.params import (DimensionlessParams, ParameterError, TowedWheelParams,
                               apply_overrides, dump_params_toml, from_dimensionless,
                               load_params, to_dimensionless)

PARAMS_DIR = Path(__file__).resolve().parents[1] / "scenarios" / "params"


def test_table1_point_M(table1_path):
    p = load_params(table1_path)
    d = to_dimensionless(p)
    assert p.omega_n == pytest.approx(4 * math.pi, rel=1e-3)   # printed: 4 pi rad/s
    assert p.f_n == pytest.approx(2.0, rel=1e-3)
    assert d.V == pytest.approx(0.3, abs=5e-4)                 # printed: 0.3
    assert d.L == pytest.approx(5.0, abs=1e-9)                 # printed: 5
    assert d.Sigma == pytest.approx(2.0, abs=1e-9)             # printed: 2
    assert d.zeta == pytest.approx(0.01, abs=5e-6)             # printed: 0.01
    assert d.B == 0.0


def test_table2_rig(table2_path):
    p = load_params(table2_path)
    d = to_dimensionless(p)
    assert p.omega_n == pytest.approx(23.65, abs=0.005)        # printed: 23.65 rad/s
    assert d.L == pytest.approx(7.60, abs=0.01)                # printed: 7.60 (0.300/0.0395 = 7.595)
    assert d.Sigma == pytest.approx(3.29, abs=0.005)           # printed: 3.29
    assert d.zeta == pytest.approx(0.007, abs=0.0005)          # printed: 0.007
    assert d.B == pytest.approx(260, abs=1.0)                  # printed: 260


def test_round_trip_dimensionless(table2_path):
    p = load_params(table2_path)
    d = to_dimensionless(p)
    q = from_dimensionless(d, p)
    for name in ("v", "l", "sigma", "b", "b_t"):
        assert getattr(q, name) == pytest.approx(getattr(p, name), rel=1e-12)


def test_dump_and_reload(tmp_path, table1_path):
    p = load_params(table1_path)
    f = tmp_path / "p.toml"
    f.write_text(dump_params_toml(p, "round trip"))
    assert load_params(f) == p


@pytest.mark.parametrize("name,value,needle", [
    ("a", 0.0, "[0.0001, 10]"), ("a", -1.0, "[0.0001, 10]"), ("k", 0.0, "[1, 1e+10]"),
    ("J_A", -2.0, "[1e-06, 1e+06]"), ("b", -1.0, "[0, 1e+06]"), ("b_t", -0.1, "[0, 10000]"),
    ("sigma", -0.01, "[0, 100]"), ("v", -0.1, "[0, 150]"), ("k", math.nan, "not finite"),
    ("l", math.inf, "not finite"), ("F_z", "abc", "not a number"),
])
def test_bad_values_name_parameter_and_range(name, value, needle):
    with pytest.raises(ParameterError) as e:
        TowedWheelParams(**{name: value})
    msg = str(e.value)
    assert f"'{name}'" in msg and needle in msg and "\n" not in msg


def test_mu_d_above_mu_s():
    with pytest.raises(ParameterError, match=r"'mu_d'.*\(0, mu_s\]"):
        TowedWheelParams(mu_s=0.5, mu_d=0.7)


def test_zero_speed_needs_positive_v_for_dimensionless():
    p = TowedWheelParams(v=0.0)           # standstill is a valid dimensional state
    with pytest.raises(ParameterError, match=r"'v'.*\(0, 150\]"):
        to_dimensionless(p)


def test_dimensionless_ranges():
    with pytest.raises(ParameterError, match="'V'"):
        DimensionlessParams(V=0.0)
    with pytest.raises(ParameterError, match="'Sigma'"):
        DimensionlessParams(Sigma=-1.0)
    with pytest.raises(ParameterError, match="'zeta'"):
        DimensionlessParams(zeta=math.nan)


@pytest.mark.parametrize("line,needle", [
    ('sigmaa = { value = 0.1, unit = "m" }', r"unknown parameter 'sigmaa'.*did you mean 'sigma'"),
    ('k = { value = 62.6, unit = "kN/m^2" }', r"'k'.*'N/m\^2'"),          # wrong unit
    ('J_A = { value = -1.0, unit = "kg m^2" }', r"'J_A'"),                # out of range
    # twentieth session: a Boolean read as 1 m and quoted text as a number, silently
    ('l = { value = true, unit = "m" }', r"'l' = True is not a number.*\[-100, 100\]"),
    ('l = { value = "0.1975", unit = "m" }', r"'l' .* is the text '0.1975', not a number"),
    ('mu_s = true', r"'mu_s' = True is not a number"),                 # dimensionless
])
def test_bad_entry_in_file_names_the_key(tmp_path, line, needle):
    f = tmp_path / "bad.toml"
    f.write_text(f"[parameters]\n{line}\n")
    with pytest.raises(ParameterError, match=needle):
        load_params(f)


def test_unknown_table_and_missing_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[parameter]\nk = 1.0\n')
    with pytest.raises(ParameterError, match="unknown table"):
        load_params(f)
    with pytest.raises(ParameterError, match="does not exist"):
        load_params(tmp_path / "nope.toml")


def test_overrides():
    p = apply_overrides(TowedWheelParams(), ["v=0.5", "l=0.3"])
    assert (p.v, p.l) == (0.5, 0.3)
    with pytest.raises(ParameterError, match="unknown parameter 'vv'"):
        apply_overrides(TowedWheelParams(), ["vv=1"])
    with pytest.raises(ParameterError, match="NAME=VALUE"):
        apply_overrides(TowedWheelParams(), ["v"])


def test_parallel_axis_theorem():
    with pytest.raises(ParameterError, match="'m'"):
        TowedWheelParams(m=1000.0, l_c=0.5)


# -- strict parameter files (issue 10) -----------------------------------------------
def _table2_without(name, tmp_path, head=""):
    src = (PARAMS_DIR / "table2_rig.toml").read_text().splitlines()
    lines = [ln for ln in src if not ln.split("=")[0].strip() == name]
    assert len(lines) == len(src) - 1
    f = tmp_path / "rig.toml"
    f.write_text(head + "\n".join(lines) + "\n")
    return f


def test_missing_parameter_is_an_error_naming_it(tmp_path):
    f = _table2_without("J_A", tmp_path)
    with pytest.raises(ParameterError, match=r"does not give J_A \(kg m\^2\).*base = "):
        load_params(f)


def test_base_file_supplies_the_missing_parameters(tmp_path):
    import shutil
    shutil.copy(PARAMS_DIR / "table1_point_M.toml", tmp_path / "table1_point_M.toml")
    f = _table2_without("J_A", tmp_path, head='base = "table1_point_M.toml"\n')
    p = load_params(f)
    assert p.J_A == 3.9742                      # exactly Table 1's value (file value)
    assert p.l == 0.300 and p.b == 19.0         # the rest from the file itself (Table 2)


def test_base_cycle_is_an_error(tmp_path):
    (tmp_path / "a.toml").write_text('base = "b.toml"\n[parameters]\n')
    (tmp_path / "b.toml").write_text('base = "a.toml"\n[parameters]\n')
    with pytest.raises(ParameterError, match="cycle"):
        load_params(tmp_path / "a.toml")


@pytest.mark.parametrize("text", ['v = 0.2978', 'v = { value = 0.2978 }'])
def test_dimensional_value_without_unit_is_an_error(tmp_path, text):
    f = tmp_path / "p.toml"
    f.write_text(f'base = "{(PARAMS_DIR / "table1_point_M.toml").as_posix()}"\n'
                 f'[parameters]\n{text}\n')
    with pytest.raises(ParameterError, match=r"'v'.*has no unit: v is in m/s \(SI\)"):
        load_params(f)


def test_dimensionless_value_may_be_bare(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(f'base = "{(PARAMS_DIR / "table1_point_M.toml").as_posix()}"\n'
                 f'[parameters]\nmu_d = 0.5\n')
    assert load_params(f).mu_d == 0.5


@pytest.mark.parametrize("l_c", [0.1, -0.25])
def test_parallel_axis_bound_is_J_A_over_l_c_squared(l_c):
    """J_A >= m l_c^2 (the parallel-axis theorem): the largest mass is J_A/l_c^2 for either
    sign of l_c, and the message names that bound.  1 % either side of the bound (far
    beyond the check's 1e-12 slack); the bound in the message as the code's %g prints it."""
    J_A = 3.9742
    m_max = J_A / l_c ** 2                   # 397.42 kg (l_c = 0.1), 63.59 kg (l_c = -0.25)
    assert TowedWheelParams(J_A=J_A, l_c=l_c, m=0.99 * m_max).m == 0.99 * m_max
    with pytest.raises(ParameterError) as e:
        TowedWheelParams(J_A=J_A, l_c=l_c, m=1.01 * m_max)
    assert "'m'" in str(e.value) and f"[0, {m_max:g}]" in str(e.value)


def test_from_dimensionless_realises_the_point_not_the_base():
    """from_dimensionless(d, base) is the inverse of to_dimensionless for a point d far from
    the base's (Table 2's L, Sigma, zeta, B on Table 1's a, J_A, k): eqs. (8)-(10) applied
    to the result give d back (rel 1e-12: a few roundings of eqs. (8)-(10)), with l = L a
    and sigma = Sigma a and the base's a, J_A, k, F_z, mu kept exactly."""
    base = TowedWheelParams()                     # Table 1, point M: L = 5, Sigma = 2
    d = DimensionlessParams(V=0.45, L=7.6, Sigma=3.29, zeta=0.007, B=260.0)
    q = from_dimensionless(d, base)
    back = to_dimensionless(q)
    for name in ("V", "L", "Sigma", "zeta", "B"):
        assert getattr(back, name) == pytest.approx(getattr(d, name), rel=1e-12), name
    assert q.l == pytest.approx(7.6 * base.a, rel=1e-15)          # one product
    assert q.sigma == pytest.approx(3.29 * base.a, rel=1e-15)
    assert (q.a, q.J_A, q.k, q.F_z, q.mu_s, q.mu_d) == (base.a, base.J_A, base.k, base.F_z,
                                                        base.mu_s, base.mu_d)


@pytest.mark.parametrize("lo_open, hi_open, text", [
    (False, False, "[0, 2]"), (True, False, "(0, 2]"), (False, True, "[0, 2)"),
    (True, True, "(0, 2)")])
def test_range_open_ends_are_excluded(lo_open, hi_open, text):
    """fields.Range: an open end is not in the interval, a closed one is, whichever end
    (the interval's definition; the message prints the brackets accordingly).  The
    interior and the outside for contrast; a number checked against it by check_number
    is refused at an open end with the range in the message."""
    from towedwheel.fields import Range, check_number
    r = Range(0.0, 2.0, lo_open=lo_open, hi_open=hi_open)
    assert str(r) == text
    assert r.contains(1.0) and not r.contains(-1e-9) and not r.contains(2.0 + 1e-9)
    assert r.contains(0.0) is (not lo_open) and r.contains(2.0) is (not hi_open)
    for end, is_open in ((0.0, lo_open), (2.0, hi_open)):
        if is_open:
            with pytest.raises(ParameterError, match=re.escape(text)):
                check_number("parameter", "x", "x", end, r)
        else:
            assert check_number("parameter", "x", "x", end, r) == end


def test_wrong_types_are_parameter_errors_naming_what_is_expected():
    """load_params(5) (a TypeError of Path() before the twentieth session) and
    to_dimensionless("x") (an AttributeError): one ParameterError that says what to give."""
    with pytest.raises(ParameterError, match="is not a path"):
        load_params(5)
    with pytest.raises(ParameterError, match="is not a TowedWheelParams"):
        to_dimensionless("x")


def test_load_params_of_a_bundled_name_reads_the_set(tmp_path, monkeypatch):
    """The CLI takes --params table2_rig (resources.params_file); load_params takes the
    same name, with or without .toml, and reads the bundled set; a file of that name in
    the current folder wins, as in the CLI; a name that is neither is the missing file.
    probe22a found load_params("table2_rig") saying only "'table2_rig' does not exist"."""
    import shutil

    from towedwheel.resources import bundled_params
    monkeypatch.chdir(tmp_path)
    rig = load_params(bundled_params()["table2_rig"])
    assert load_params("table2_rig") == rig and load_params("table2_rig.toml") == rig
    assert rig.l == 0.3
    with pytest.raises(ParameterError, match=r"'table9' does not exist$"):
        load_params("table9")
    # a file of that name here wins (Table 1's values under the rig's name)
    shutil.copy(bundled_params()["table1_point_M"], tmp_path / "table2_rig.toml")
    assert load_params("table2_rig.toml") == load_params(bundled_params()["table1_point_M"])


def test_params_meta_is_the_files_meta_table(tmp_path):
    """params_meta (``towedwheel params list``'s title and source) is the file's [meta]
    table, read here with tomllib: the same dict for every bundled set; {} for a file
    without [meta]."""
    import tomllib

    from towedwheel.params import params_meta
    from towedwheel.resources import bundled_params
    sets = bundled_params()
    for name, path in sets.items():
        with open(path, "rb") as f:
            assert params_meta(path) == tomllib.load(f).get("meta", {}), name
    assert "Table 2" in params_meta(sets["table2_rig"])["title"]
    bare = tmp_path / "bare.toml"
    bare.write_text('[parameters]\nv = { value = 0.3, unit = "m/s" }\n')
    assert params_meta(bare) == {}


def test_from_dimensionless_names_a_wrong_argument(table2_path):
    """probe22a: from_dimensionless(d, "x") was an AttributeError on 'a'."""
    p = load_params(table2_path)
    with pytest.raises(ParameterError, match="base = 'x' is not a TowedWheelParams"):
        from_dimensionless(to_dimensionless(p), "x")
    with pytest.raises(ParameterError, match="d = 'x' is not a DimensionlessParams"):
        from_dimensionless("x", p)


def test_the_cli_docs_base_example_loads_as_written(tmp_path):
    """docs/cli.md's parameter-file example, copied as it stands beside the file it
    names as its base: its three values over Table 1's, every other value Table 1's
    (the docs' commands run as a user copies them, probe24e)."""
    text = (PARAMS_DIR.parents[1] / "docs" / "cli.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    base = re.search(r'base = "([^"]+)"', example).group(1)
    (tmp_path / base).write_text((PARAMS_DIR / base).read_text())
    (tmp_path / "mine.toml").write_text(example)
    got, ref = load_params(tmp_path / "mine.toml"), load_params(PARAMS_DIR / base)
    # the example's values as typed (exact: a TOML float is the double it spells)
    assert (got.v, got.k, got.mu_d) == (0.2978, 62600.0, 0.7)
    assert got.replace(v=ref.v, k=ref.k, mu_d=ref.mu_d) == ref
