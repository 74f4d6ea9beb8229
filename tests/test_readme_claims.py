"""Every numeric claim of the README, asserted (issue 14).

Each test reads the claim from README.md itself (so a changed README changes what is
tested, and a claim that is removed or reworded fails here until this file follows) and
recomputes it with the code, to the digits the README prints.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def claim(pattern: str) -> re.Match:
    m = re.search(pattern, README)
    assert m, f"README claim not found: {pattern}"
    return m


def test_point_M_root_and_frequency():
    """"Point M: one unstable pair, lambda = 0.0313 + 3.365i, i.e. 2.02 Hz against
    f_n = 2 Hz" (time scaled by v/(2a) = V omega_n: f = Im lambda V f_n)."""
    from towedwheel.linear.roots import rightmost
    from towedwheel.params import DimensionlessParams
    m = claim(r"Point M: one unstable pair, lambda = ([\d.]+) \+ ([\d.]+)i, i\.e\. ([\d.]+) Hz "
              r"against f_n = 2 Hz")
    res = rightmost(DimensionlessParams(V=0.3, L=5, Sigma=2, zeta=0.01, B=0))
    assert res.n_unstable == 2
    lam = res.rightmost
    assert f"{lam.real:.4f}" == m.group(1) and f"{lam.imag:.3f}" == m.group(2)
    assert f"{lam.imag * 0.3 * 2.0:.2f}" == m.group(3)


def test_rig_unstable_range():
    """"Table 2 rig at l = 0.3 m: n_unstable = 2 for 0.437 <= v <= 0.756 m/s"."""
    from towedwheel.linear.roots import n_unstable, rightmost
    from towedwheel.params import load_params, to_dimensionless
    m = claim(r"Table 2 rig at l = 0\.3 m: n_unstable = 2 for ([\d.]+) <= v <= ([\d.]+) m/s")
    base = load_params(ROOT / "scenarios" / "params" / "table2_rig.toml").replace(l=0.3)

    def re_rm(v):
        return rightmost(to_dimensionless(base.replace(v=v))).rightmost.real

    lo, hi = brentq(re_rm, 0.40, 0.50, xtol=1e-6), brentq(re_rm, 0.70, 0.80, xtol=1e-6)
    nd = len(m.group(1).split(".")[1])                 # the digits the README prints
    assert f"{lo:.{nd}f}" == m.group(1) and f"{hi:.{nd}f}" == m.group(2)
    assert n_unstable(to_dimensionless(base.replace(v=0.5 * (lo + hi)))) == 2


def test_long_caster_asymptotes():
    """"V_cr = 1/(2 j pi), eq. (16); V_cr(Sigma) of the first island rises to 1/pi"."""
    from towedwheel.linear.dsubdivision import vcr_first_island
    claim(r"V_cr = 1/\(2 j pi\), eq\. \(16\); V_cr\(Sigma\) of\s+the first island rises to 1/pi")
    v = vcr_first_island([0.0, 1.0, 10.0, 1000.0])
    assert v[0] == pytest.approx(1 / (2 * np.pi), rel=1e-6)
    assert np.all(np.diff(v) > 0) and v[-1] == pytest.approx(1 / np.pi, rel=2e-3)


@pytest.mark.fmu
def test_fmpy_snippet_prints_what_the_readme_says(tmp_path):
    """The README's fmpy snippet, run as written in a plain subprocess next to a freshly
    built dist/TowedWheel.fmu: it prints the line of its '# prints:' comment (the settled
    micro-shimmy orbit of Fig. 5, not the 20 s transient) and exits cleanly."""
    m = re.search(r"```python\n(import fmpy\nres = fmpy\.simulate_fmu\(\"dist/TowedWheel\.fmu\""
                  r".*?)```", README, flags=re.S)
    assert m, "README: the fmpy snippet is missing"
    code = m.group(1)
    printed = re.search(r"# prints: (.*)", code).group(1).strip()
    import towedwheel.fmu_build as builder
    fmu = builder.build(tmp_path / "build")
    (tmp_path / "dist").mkdir()
    shutil.copy(fmu, tmp_path / "dist" / "TowedWheel.fmu")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == printed


@pytest.mark.fmu
def test_quick_start_snippet_prints_what_the_readme_says(tmp_path, built):
    """Quick start 1 as written: its export command on the file its comment names
    (scenarios/params/table2_rig.toml), then the snippet in a plain subprocess beside
    dist/TowedWheelNative.fmu: it prints its '# prints (FILE):' line, exits cleanly, and
    the FMU logs no warning (a start from rest into a sway is no inaccurate run)."""
    m = re.search(r"```python\n(import json, numpy as np, fmpy\n.*?)```", README, flags=re.S)
    assert m, "README: the quick-start snippet is missing"
    code = m.group(1)
    pm = re.search(r"# prints \(([^)]+)\): (.*)", code)
    src, printed = ROOT / pm.group(1), pm.group(2).strip()
    cmd = re.search(r"towedwheel params export my_wheel\.toml (--format json .*?--out \.)",
                    README).group(1).split() + ["--name", "my_wheel"]   # the file: a stand-in
    r = subprocess.run([sys.executable, "-m", "towedwheel", "params", "export", str(src),
                        *cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    (tmp_path / "dist").mkdir()
    shutil.copy(built.fmu("TowedWheelNative"), tmp_path / "dist" / "TowedWheelNative.fmu")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == printed
    assert "WARNING" not in r.stdout + r.stderr


def test_the_docs_point_to_the_variable_table_where_it_is():
    """probe22a: docs/outputs.md sent result.csv's units to "README, variable table" and
    docs/fmi.md called the table the README's; the README has no variable table of the
    towed wheel (only the tyre interface's): ``build_fmu.py --readme`` writes it into
    docs/fmu.md, between its markers."""
    from towedwheel.fmu_build import README_START
    assert README_START not in README
    assert README_START in (ROOT / "docs" / "fmu.md").read_text()
    for doc in sorted((ROOT / "docs").glob("*.md")):
        if doc.name == "testing.md":        # the record of what was found quotes them
            continue
        text = " ".join(doc.read_text().split())
        for wrong in ("README, variable table", "README's variable table",
                      "README variable table"):
            assert wrong not in text, f"{doc.name}: '{wrong}'"
