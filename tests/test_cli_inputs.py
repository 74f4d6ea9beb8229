"""The command line refuses what it should and accepts what it should (issue 10, item 3)."""

import argparse
import re
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from towedwheel import SolverFailure, __version__
from towedwheel.cli import build_parser, main
from towedwheel.nonlinear.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
TABLE1 = ROOT / "scenarios" / "params" / "table1_point_M.toml"
# the module of simulate() (its package's attribute of that name is the function)
SIMULATE_MODULE = sys.modules[simulate.__module__]


def _walk(parser, path=("towedwheel",)):
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sp in a.choices.items():
                yield from _walk(sp, path + (name,))
        else:
            yield path, a


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"towedwheel {__version__}"


def test_every_option_has_help():
    missing = [(" ".join(p), a.option_strings or a.dest) for p, a in _walk(build_parser())
               if not a.help]
    assert missing == []


@pytest.mark.parametrize("text,value", [("-1e-4", -1e-4), ("-2", -2.0), ("-.5", -0.5),
                                        ("-2.5E-3", -2.5e-3), ("-inf", float("-inf"))])
def test_negative_numbers_in_any_notation(text, value):
    """A negative value after '=' (docs/cli.md, "The grammar"), in any notation; no
    private argparse attribute is set for it."""
    a = build_parser().parse_args(["simulate", "--params", str(TABLE1), "--t-end", "1",
                                   f"--psidot0={text}", "--out", "o"])
    assert a.psidot0 == value                        # exact: float() of the same text
    b = build_parser().parse_args(["roots", f"--L={text}"])
    assert b.L == value
    if text != "-inf":                               # --set takes finite values only
        c = build_parser().parse_args(["roots", "--params", str(TABLE1), f"--set=l={text}"])
        assert c.set == {"l": value}


@pytest.mark.parametrize("text", ["-2", "-0.5", "-.5"])
def test_plain_negative_numbers_also_as_a_separate_argument(text):
    a = build_parser().parse_args(["roots", "--L", text])
    assert a.L == float(text)


def test_no_private_argparse_attributes():
    import towedwheel.cli as cli
    src = Path(cli.__file__).read_text()
    assert "_negative_number_matcher" not in src


def test_simulate_writes_its_folder(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["simulate", "--params", str(TABLE1), "--t-end", "0.05", "--psidot0=-1e-4",
               "--out", str(out)])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["result.csv", "summary.json"]
    assert "amplitude" in capsys.readouterr().out                    # summary printed


def test_simulate_warns_for_a_speed_below_the_declared_range(tmp_path, capsys):
    """A v_min declared above the towing speed (point M at 0.2978 m/s, v_min = 3 m/s:
    the mesh the rule's at 3 m/s, 61 nodes; at 0.2978 m/s it asks for 97): the FMUs'
    monitor warns once, and so does the CLI now, on stderr with the remedy, and the
    summary has speed_range_note and accuracy_warning (probe24a: silent; the run, 0.2 s,
    is too short for its estimate to be judged, so the note is its only warning)."""
    out = tmp_path / "run"
    rc = main(["simulate", "--params", str(TABLE1), "--t-end", "0.2", "--no-progress",
               "--setting", "v_min=3", "--out", str(out)])
    err = capsys.readouterr().err
    summ = json.loads((out / "summary.json").read_text())
    assert rc == 0 and summ["n"] == 61 and summ["accuracy_warning"]
    assert "(n = 61 from v_min = 3 m/s; the rule asks for n = 97 here)" in err, err
    assert "declare the slowest speed in v_min" in summ["speed_range_note"]


def test_simulate_summary_line_says_why_a_value_is_missing(tmp_path, capsys):
    """probe22a: a run at rest printed "frequency None Hz" and "energy residual None",
    and a moving one the residual to 17 digits: the line now says why a value is null
    (the summary's note) and rounds like its other numbers."""
    rc = main(["simulate", "--params", str(TABLE1), "--t-end", "0.2", "--psidot0=0",
               "--no-progress", "--out", str(tmp_path / "rest")])
    line = capsys.readouterr().out
    assert rc == 0 and "None" not in line
    assert ("no frequency (no oscillation: psi is 0 throughout the run)" in line
            and "no energy residual (nothing dissipated" in line)
    rc = main(["simulate", "--params", str(TABLE1), "--t-end", "0.2", "--no-progress",
               "--out", str(tmp_path / "kick")])
    line = capsys.readouterr().out
    m = re.search(r"energy residual (\S+),", line)
    assert rc == 0 and m and len(m.group(1)) <= 9          # %.3g: at most 'd.dde-NN'
    # the printed residual is the summary's to its 3 significant digits (rounding to 3
    # digits moves a value by at most half a unit of the third: 5e-3 relative; a fixed
    # 3 decimals printed this run's ~1e-5 as 0.000)
    summ = json.loads((tmp_path / "kick" / "summary.json").read_text())
    assert summ["energy_residual"] > 0
    assert float(m.group(1)) == pytest.approx(summ["energy_residual"], rel=5e-3)


def test_simulate_summary_records_the_solver_options(tmp_path):
    """Two runs that differ only in the sliding rule or the Courant number write
    different options (issue 26): the summary holds the options that ran."""
    runs = {"a": [], "b": ["--sliding-rule", "paper"], "c": ["--setting", "cfl=0.5"]}
    opts = {}
    for name, extra in runs.items():
        assert main(["simulate", "--params", str(TABLE1), "--t-end", "0.05", "--out",
                     str(tmp_path / name), *extra]) == 0
        opts[name] = json.loads((tmp_path / name / "summary.json").read_text())["options"]
    assert opts["a"]["sliding_rule"] == "kinetic" and opts["b"]["sliding_rule"] == "paper"
    assert opts["c"]["cfl"] == 0.5 and opts["a"]["cfl"] != 0.5
    assert opts["a"] != opts["b"] and opts["a"] != opts["c"]


def test_scenario_file_not_found(tmp_path, capsys):
    rc = main(["scenario", "run", str(tmp_path / "missing.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and "scenario file" in err and "missing.toml' does not exist" in err


def test_scenario_missing_fmu_is_an_error(tmp_path, capsys):
    rc = main(["scenario", "run", "fmu_vs_native", "--fmu", str(tmp_path / "missing.fmu"),
               "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "missing.fmu' does not exist" in err
    assert not (tmp_path / "TowedWheel.fmu").exists()                 # nothing built there


def test_output_into_closed_pipe_without_traceback():
    """`towedwheel roots ... | head`: the reader is gone before the output is written."""
    p = subprocess.Popen([sys.executable, "-m", "towedwheel", "roots", "--V", "0.3"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=str(ROOT))
    p.stdout.close()
    err = p.stderr.read().decode()
    p.stderr.close()
    assert p.wait(timeout=120) == 141                # as a program ended by SIGPIPE
    assert "Traceback" not in err and "BrokenPipeError" not in err, err


def test_build_fmu_help_in_user_terms():
    r = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--help"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0
    for opt, words in (("--dest", "folder"), ("--car", "TowingCar.fmu"),
                       ("--tyres", "TyreModels.fmu"), ("--readme", "docs/fmu.md")):
        assert opt in r.stdout and words in r.stdout
    assert "issue" not in r.stdout                   # no project-internal references


def test_set_and_setting_are_checked_while_parsing():
    """--set takes physical parameters, --setting the command's settings, each value
    checked as it is read: numbers, Booleans (true/false, 1/0) and words for text."""
    a = build_parser().parse_args(["simulate", "--params", str(TABLE1), "--t-end", "1",
                                   "--out", "o", "--set", "k=6.26e4", "--setting",
                                   "sliding=0", "--setting", "error_estimate=true",
                                   "--setting", "sliding_rule=paper", "--setting=cfl=0.5"])
    assert a.set == {"k": 62600.0}
    assert a.setting == {"sliding": False, "error_estimate": True, "sliding_rule": "paper",
                         "cfl": 0.5}
    b = build_parser().parse_args(["scenario", "run", "micro_shimmy_M", "--setting",
                                   "t_end=3", "--setting", "meshes=100,150"])
    assert b.setting == {"t_end": 3.0, "meshes": "100,150"}   # checked before the run


def _set_help(cmd):
    for path, a in _walk(build_parser()):
        if path == ("towedwheel", cmd) and "--set" in a.option_strings:
            return " ".join(a.help.split())
    raise AssertionError(f"{cmd} has no --set")


@pytest.mark.parametrize("cmd", ["simulate", "continuation", "fold-curve"])
def test_set_help_names_the_sigma_range_the_solver_accepts(cmd, tmp_path, capsys):
    """The help of --set in a command that runs the nonlinear solver names the sigma it
    accepts, [1e-06, 100] (the tails (5) need sigma > 0), not the parameter file's
    [0, 100]; the linear analysis (roots) keeps [0, 100].  The bound is the refusal's:
    sigma = 1e-6 runs, 9e-7 is refused naming sigma (simulate, 1 ms simulated)."""
    assert "sigma [m] [1e-06, 100];" in _set_help(cmd)
    assert "sigma [m] [0, 100];" in _set_help("roots")
    if cmd != "simulate":
        return
    base = ["simulate", "--params", str(TABLE1), "--t-end", "0.001", "--out"]
    assert main(base + [str(tmp_path / "a"), "--set", "sigma=1e-6"]) == 0
    capsys.readouterr()
    assert main(base + [str(tmp_path / "b"), "--set", "sigma=9e-7"]) == 2
    err = capsys.readouterr().err
    assert "'sigma' = 9e-07 is out of range" in err and "[1e-06, 100]" in err


def test_a_solver_failure_is_one_line_and_exit_1(monkeypatch, capsys, tmp_path):
    """A run whose state became non-finite (SolverFailure) is said in one line on stderr
    with exit status 1 (docs/architecture.md, "Failures"): not 2, the status of a refused
    argument or parameter, since nothing the user gave was wrong."""
    def fail(*args, **kwargs):
        raise SolverFailure("non-finite state at t = 0.1 s")
    monkeypatch.setattr(SIMULATE_MODULE, "simulate", fail)
    rc = main(["simulate", "--params", str(TABLE1), "--t-end", "0.2", "--out",
               str(tmp_path), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.startswith("towedwheel: solver error:") and len(err.strip().splitlines()) == 1


# -- the initial caster state and the record's length (twentieth session) ---------------
# Found by trying the CLI as a user: --psi0 1e300 ran silently with psi constant (the
# step's increments lost in rounding; "amplitude 0 rad"), --psidot0 1e10 ended in a
# non-finite state, and --t-end 1e12 crashed with numpy's MemoryError (362 PiB).

@pytest.mark.parametrize("name,bad,edge,rng", [("psi0", 3.1416, -3.141592653589793,
                                                  "[-3.14159, 3.14159]"),
                                                 ("psidot0", -1000.5, 1000.0,
                                                  "[-1000, 1000]")])
def test_initial_state_outside_its_range_is_refused_naming_it(name, bad, edge, rng,
                                                              tmp_path, capsys):
    """psi0 and psidot0 have the FMUs' declared ranges in the library and the CLI (one
    range per setting): a value just outside is refused naming it and the range, exit 2;
    the range's end runs (1 ms simulated)."""
    from towedwheel.fmu_interface import by_name
    from towedwheel.nonlinear.options import INITIAL_RANGES
    from towedwheel.params import ParameterError, load_params
    decl = by_name()[name]
    assert (decl.range.lo, decl.range.hi) == (INITIAL_RANGES[name][1].lo,
                                              INITIAL_RANGES[name][1].hi)
    with pytest.raises(ParameterError, match=rf"'{name}' = .* is out of range: {name} .*"
                       + rng.replace("[", r"\[").replace("]", r"\]")):
        simulate(load_params(TABLE1), t_end=0.001, initial={name: bad})
    flag = "--" + name
    base = ["simulate", "--params", str(TABLE1), "--t-end", "0.001", "--no-progress",
            "--out"]
    assert main(base + [str(tmp_path / "a"), f"{flag}={bad}"]) == 2
    err = capsys.readouterr().err
    assert f"'{name}'" in err and rng in err and len(err.strip().splitlines()) == 1
    assert main(base + [str(tmp_path / "b"), f"{flag}={edge}"]) == 0


@pytest.mark.parametrize("flag,bad,rng", [("psi0", "inf", "[-3.14159, 3.14159]"),
                                          ("psi0", "nan", "[-3.14159, 3.14159]"),
                                          ("psidot0", "-inf", "[-1000, 1000]")])
def test_a_non_finite_initial_state_is_refused_naming_its_range(flag, bad, rng, tmp_path,
                                                                capsys):
    """--psi0 inf (or nan, --psidot0 -inf): refused as a value outside the range is, with
    the variable and its range in one line, exit 2 (before the twenty-fourth session the
    CLI said only "--psi0 = inf must be finite")."""
    base = ["simulate", "--params", str(TABLE1), "--t-end", "0.001", "--no-progress",
            "--out", str(tmp_path / "a")]
    assert main(base + [f"--{flag}={bad}"]) == 2
    err = capsys.readouterr().err
    assert f"'{flag}'" in err and "not finite" in err and rng in err, err
    assert len(err.strip().splitlines()) == 1


def test_a_record_too_long_is_refused_before_the_run_with_the_record_every_that_fits():
    """check_record: the record's bytes are 8 (outputs + 1) per kept row (the time column
    and the outputs) plus 8 n per q(x) frame; at MAX_RECORD_BYTES a run is accepted, one
    row more is refused, naming t_end, record_every and the smallest record_every that
    fits, which then passes (exact integer arithmetic: no tolerance)."""
    import re

    from towedwheel.nonlinear.options import MAX_RECORD_BYTES, check_record
    from towedwheel.params import ParameterError
    nout = 17
    rows = MAX_RECORD_BYTES // (8 * (nout + 1))
    check_record(1.0, 1e-4, rows - 1, 1, nout, 97, 0)          # rows = nsteps + 1
    with pytest.raises(ParameterError, match="t_end = 1 s is too long to record"):
        check_record(1.0, 1e-4, rows, 1, nout, 97, 0)
    # the q(x) frames count too: 8 n bytes per frame
    with pytest.raises(ParameterError, match="q_every = 1"):
        check_record(1.0, 1e-4, rows // 2, 1, nout, 97, 1)
    nsteps = 3 * 10**15                                     # t_end = 1e12 s at M
    with pytest.raises(ParameterError) as e:
        check_record(1e12, 3.333e-4, nsteps, 1, nout, 97, 0)
    k = int(re.search(r"record_every >= (\d+)", str(e.value)).group(1))
    assert "--setting record_every=K" in str(e.value)
    check_record(1e12, 3.333e-4, nsteps, k, nout, 97, 0)      # the advice fits
    with pytest.raises(ParameterError):
        check_record(1e12, 3.333e-4, nsteps, k // 2, nout, 97, 0)
    # a step count that is a multiple of the rows that fit: the row of t = 0 makes the
    # advice one more than the quotient (3 would keep rows + 1)
    with pytest.raises(ParameterError, match=r"record_every >= 4 "):
        check_record(1.0, 1e-4, 3 * rows, 1, nout, 97, 0)
    check_record(1.0, 1e-4, 3 * rows, 4, nout, 97, 0)
    with pytest.raises(ParameterError):
        check_record(1.0, 1e-4, 3 * rows, 3, nout, 97, 0)


def test_cli_refuses_a_run_whose_record_would_not_fit(tmp_path, capsys):
    """--t-end 1e12 at point M: one line naming t_end and record_every, exit 2, before
    any step (no MemoryError traceback)."""
    rc = main(["simulate", "--params", str(TABLE1), "--t-end", "1e12", "--no-progress",
               "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "t_end = 1e+12 s is too long to record" in err
    assert "record_every >=" in err and len(err.strip().splitlines()) == 1


def test_no_orbit_found_is_one_line_and_exit_1(monkeypatch, capsys, tmp_path):
    """continuation from a speed where the motion decays (ShootingError; it escaped as a
    traceback before the twentieth session): one line, 'solver error', exit 1, as a
    SolverFailure (nothing the user gave was out of range)."""
    from towedwheel.errors import ShootingError
    from towedwheel.nonlinear import periodic

    def decayed(*args, **kwargs):
        raise ShootingError("the motion at 0.0 m/s has decayed to 7.1e-06 rad")
    monkeypatch.setattr(periodic, "find_orbit", decayed)
    rc = main(["continuation", "--params", "table2_rig", "--from", "0", "--to", "0.3",
               "--out", str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 1 and err.startswith("towedwheel: solver error: no orbit to start the "
                                      "continuation from at v = 0 (--from): the motion at")
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("kwargs,needle", [
    (dict(q_every=-3), "q_every = -3 must be an integer >= 0"),     # looped for ever
    (dict(q_every=2.5), "q_every = 2.5 must be an integer"),
    (dict(chunk_s=float("nan")), "chunk_s = nan must be a finite positive"),   # crashed
    (dict(chunk_s=0.0), "chunk_s = 0.0 must be a finite positive"),
    (dict(t_end="1"), "t_end = '1' must be a finite positive time"),          # TypeError
    (dict(inputs={"v": "abc"}), "input 'v' = 'abc' is not a number"),        # ValueError
    (dict(inputs={"w": None}), "input 'w' = None is not a number"),
])
def test_simulate_keywords_are_checked_naming_them(kwargs, needle):
    """simulate()'s own keywords (twentieth session, tried as a library user): each bad
    value is a ParameterError naming it, before any step; none hangs or crashes."""
    from towedwheel.params import ParameterError, load_params
    kw = dict(t_end=0.01)
    kw.update(kwargs)
    with pytest.raises(ParameterError, match=re.escape(needle)):
        simulate(load_params(TABLE1), **kw)


@pytest.mark.parametrize("bad", ["x", [0.0, "y"], [0.0] * 3, [math.nan] * 97, {"a": 1}])
def test_simulate_names_a_bad_initial_deformation(bad):
    """probe22a: simulate(initial={"q0": "x"}) was numpy's bare ValueError "could not
    convert string to float: 'x'"; every bad q0 names it and its size (97 nodes: the
    rule's mesh at point M)."""
    from towedwheel.params import ParameterError, load_params
    with pytest.raises(ParameterError, match=r"'q0' must be 97 finite numbers"):
        simulate(load_params(TABLE1), t_end=0.001, initial={"q0": bad})
