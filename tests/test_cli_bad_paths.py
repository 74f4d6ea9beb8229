"""Bad arguments are refused before any work starts (issue 26): the bad-argument table.

Every command is driven with every kind of bad argument that it can be given: a missing
file, a folder given for a file (and a file for a folder), a place that cannot be
written, an unknown name (bundled parameter set, scenario, parameter, setting), a bad
value (not a number, out of range, not NAME=VALUE) and a usage error (a missing or
unknown option).  Each must end with exit status 2 and one line on stderr that starts
with 'towedwheel' and names the bad thing, print nothing on stdout (no work done) and
write nothing; none may raise (an uncaught exception here is the traceback a user would
see).  The two commands of the issue are also run as programs, to see no 'Traceback'.

The table is printed in docs/cli.md ("The bad-argument table"), and checked to be the
same: ``python3 tests/test_cli_bad_paths.py`` prints it.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from towedwheel.cli import main

ROOT = Path(__file__).resolve().parents[1]
TABLE2 = str(ROOT / "scenarios" / "params" / "table2_rig.toml")


def _unwritable(tmp_path: Path) -> Path | None:
    """A folder this process cannot write in: a read-only one (not for root, whom
    permissions do not stop), else /sys (read-only to root too on Linux); None if none."""
    ro = tmp_path / "read_only"
    ro.mkdir()
    ro.chmod(0o555)
    for cand in (ro, Path("/sys")):
        try:
            fd, probe = tempfile.mkstemp(dir=cand)
        except OSError:
            return cand
        os.close(fd)
        os.unlink(probe)
    return None


# The commands' good arguments, that each case spoils once: {tmp} = an empty folder,
# {file} = an existing file, {fmu} / {zip} = a zip with / without a modelDescription.xml,
# {ro} = an unwritable folder, {t2} = Table 2's file.  The
# simulations are 1e4 s long: they would take minutes, so a refusal is seen at once.
SIM = ["simulate", "--params", "{t2}", "--t-end", "1e4", "--out", "{tmp}/o"]
CONT = ["continuation", "--params", "{t2}", "--from", "0.7", "--to", "0.3", "--out",
        "{tmp}/o"]
FOLD = ["fold-curve", "--params", "{t2}", "--parameter", "l", "--from", "0.2", "--to",
        "0.3", "--points", "3", "--out", "{tmp}/o"]
EXPORT = ["params", "export", "{t2}", "--format", "json", "--out", "{tmp}/o"]
BENCH = ["benchmark-tyres", "--out", "{tmp}/o"]
SCEN = ["scenario", "run", "micro_shimmy_M", "--out", "{tmp}/o"]

#: (command, kind of bad argument, argv, the words the one line must hold)
CASES = [
    # roots
    ("roots", "missing file", ["roots", "--params", "{tmp}/missing.toml"],
     ["--params", "missing.toml", "does not exist"]),
    ("roots", "folder for a file", ["roots", "--params", "{tmp}"], ["--params", "is a folder"]),
    ("roots", "unknown name", ["roots", "--params", "table3_rig"],
     ["--params", "table3_rig", "table2_rig", "params list"]),
    ("roots", "bad value", ["roots", "--params", "{t2}", "--set", "v=abc"],
     ["--set v=abc", "not a number"]),
    ("roots", "unknown parameter", ["roots", "--params", "{t2}", "--set", "nosuch=1"],
     ["--set nosuch=1", "unknown parameter 'nosuch'"]),
    ("roots", "out of range", ["roots", "--params", "{t2}", "--set", "v=500"],
     ["--set v=500", "out of range", "[0, 150]"]),
    ("roots", "not NAME=VALUE", ["roots", "--params", "{t2}", "--set", "v"],
     ["--set", "NAME=VALUE", "'v'"]),
    ("roots", "out of range", ["roots", "--V", "0.3", "--L", "5", "--zeta=-1"], ["'zeta'"]),
    ("roots", "usage", ["roots", "--count"], ["--count", "expected one argument"]),
    # a point given twice, dimensional and dimensionless: which one was meant is unknown
    ("roots", "two points", ["roots", "--params", "{t2}", "--L", "1"],
     ["--params/--set", "--V/--L", "not both"]),
    ("roots", "two points", ["roots", "--set", "v=0.5", "--V", "0.3"],
     ["--params/--set", "--V/--L", "not both"]),
    # probe20d: --count 0 printed no roots, -3 all but the last 3, 300 listed for
    # minutes and blamed the point
    ("roots", "out of range", ["roots", "--count", "0"], ["--count = 0", "[1, 50]"]),
    # chart
    ("chart", "file for a folder", ["chart", "--figure", "fig2", "--out", "{file}"],
     ["--out", "is a file"]),
    ("chart", "unwritable place", ["chart", "--figure", "fig2", "--out", "{ro}/c"],
     ["--out", "cannot write in"]),
    ("chart", "unknown name", ["chart", "--figure", "fig8a", "--params", "table3_rig",
                               "--out", "{tmp}/o"], ["--params", "table3_rig"]),
    ("chart", "bad value", ["chart", "--figure", "fig8b", "--set", "l=abc", "--out",
                            "{tmp}/o"], ["--set l=abc", "not a number"]),
    ("chart", "unknown parameter", ["chart", "--figure", "fig8b", "--set", "nosuch=1",
                                    "--out", "{tmp}/o"], ["unknown parameter 'nosuch'"]),
    ("chart", "out of range", ["chart", "--figure", "custom", "--Sigma=-1", "--out",
                               "{tmp}/o"], ["'Sigma'"]),
    ("chart", "out of range", ["chart", "--figure", "fig2", "--workers", "0", "--out",
                               "{tmp}/o"], ["--workers", "out of range"]),
    ("chart", "a parameter where none applies", ["chart", "--figure", "fig2", "--set",
                                                 "l=0.3", "--out", "{tmp}/o"],
     ["--set", "fig8a", "--figure fig2"]),
    ("chart", "usage", ["chart", "--figure", "fig9", "--out", "{tmp}/o"],
     ["--figure", "invalid choice", "fig9"]),
    # probe20d: a grid of 0 was a ZeroDivisionError, an infinite L_max ran 4 s and named
    # 'L' = nan, fig8a took a v_max above the speed range, --workers had no top
    ("chart", "out of range", ["chart", "--figure", "custom", "--grid", "0", "0", "--out",
                               "{tmp}/o"], ["--grid = (0, 0)", "[1, 1000]"]),
    ("chart", "out of range", ["chart", "--figure", "custom", "--L-max", "inf", "--out",
                               "{tmp}/o"], ["'L_max' = inf", "not finite"]),
    ("chart", "out of range", ["chart", "--figure", "fig8a", "--v-max", "1000", "--out",
                               "{tmp}/o"], ["'v_max' = 1000", "(0, 150]"]),
    ("chart", "out of range", ["chart", "--figure", "fig2", "--workers", "257", "--out",
                               "{tmp}/o"], ["--workers = 257", "[1, 256]"]),
    # probe21b: an option the figure does not use was ignored without a word (--Sigma 1
    # with the fig2 preset drew Sigma = 0; --grid with fig8b, which has no grid)
    ("chart", "an option where none applies", ["chart", "--figure", "fig2", "--Sigma", "1",
                                               "--out", "{tmp}/o"],
     ["--Sigma", "--figure custom", "not to --figure fig2"]),
    ("chart", "an option where none applies", ["chart", "--figure", "fig8a", "--V-max",
                                               "0.5", "--out", "{tmp}/o"],
     ["--V-max", "--figure custom", "not to --figure fig8a"]),
    ("chart", "an option where none applies", ["chart", "--figure", "fig8b", "--grid", "8",
                                               "8", "--out", "{tmp}/o"],
     ["--grid", "not to --figure fig8b"]),
    ("chart", "an option where none applies", ["chart", "--figure", "custom", "--v-max",
                                               "1", "--out", "{tmp}/o"],
     ["--v-max", "fig8a, fig8b", "not to --figure custom"]),
    ("chart", "a parameter the chart sets itself", ["chart", "--figure", "fig8a", "--set",
                                                     "l=0.3", "--out", "{tmp}/o"],
     ["--set l=0.3", "fig8a's y axis is l", "would do nothing"]),
    ("chart", "a parameter the chart sets itself", ["chart", "--figure", "fig8b", "--set",
                                                     "v=0.3", "--out", "{tmp}/o"],
     ["--set v=0.3", "fig8b's x axis is v"]),
    # vcr
    ("vcr", "file for a folder", ["vcr", "--out", "{file}"], ["--out", "is a file"]),
    ("vcr", "unwritable place", ["vcr", "--out", "{ro}/v"], ["--out", "cannot write in"]),
    ("vcr", "out of range", ["vcr", "--n", "1", "--out", "{tmp}/o"], ["--n", "out of range"]),
    ("vcr", "bad value", ["vcr", "--sigma-max", "abc"], ["--sigma-max", "invalid float"]),
    # probe20d: --sigma-max 0.01 ran the spacing backwards from 0.05, 1e300 printed a
    # V_cr of 1e299, --n 1e8 ran for ever, --out '' wrote into the current folder
    ("vcr", "out of range", ["vcr", "--sigma-max", "0.01"], ["--sigma-max = 0.01",
                                                             "[0.05, 1e+06]"]),
    ("vcr", "out of range", ["vcr", "--n", "100000000"], ["--n = 100000000", "[2, 1000]"]),
    ("vcr", "empty path", ["vcr", "--out", ""], ["--out ''", "empty"]),
    # scenario run
    ("scenario run", "unknown name", ["scenario", "run", "micro_shimmy_Q"],
     ["unknown scenario", "micro_shimmy_Q", "micro_shimmy_M"]),
    ("scenario run", "missing file", ["scenario", "run", "{tmp}/missing.toml"],
     ["scenario file", "missing.toml", "does not exist"]),
    ("scenario run", "file for a folder", SCEN[:-1] + ["{file}"], ["--out", "is a file"]),
    ("scenario run", "unwritable place", SCEN[:-1] + ["{ro}/o"], ["--out", "cannot write in"]),
    ("scenario run", "missing file", ["scenario", "run", "fmu_vs_native", "--fmu",
                                      "{tmp}/missing.fmu", "--out", "{tmp}/o"],
     ["--fmu", "missing.fmu", "does not exist"]),
    ("scenario run", "not an FMU", ["scenario", "run", "fmu_vs_native", "--fmu", "{file}",
                                    "--out", "{tmp}/o"], ["--fmu", "is not an FMU"]),
    ("scenario run", "folder for a file", ["scenario", "run", "fmu_vs_native", "--fmu",
                                           "{tmp}", "--out", "{tmp}/o"],
     ["--fmu", "is a folder"]),
    ("scenario run", "unknown setting", SCEN + ["--setting", "nosuch=1"],
     ["--setting", "micro_shimmy_M", "'nosuch'"]),
    ("scenario run", "bad value", SCEN + ["--setting", "t_end=abc"],
     ["--setting", "'t_end'", "not a number"]),
    ("scenario run", "out of range", SCEN + ["--setting", "t_end=0"],
     ["--setting", "'t_end'", "out of range"]),
    # probe20d: t_star = 0 wrote four files, then failed on "t_end = 0.0"; a sweep at
    # 100 Hz with h = 0.1 s was aliased silently; a lane change past t_end never ran;
    # l_from = l_to with 3 points was a ValueError traceback; a scheduler address
    # without a port a traceback, '' a LocalCluster, with --serial ignored
    ("scenario run", "out of range", SCEN + ["--setting", "t_star=0"],
     ["'t_star' = 0", "[h, t_end]"]),
    ("scenario run", "out of range together", ["scenario", "run", "hitch_excitation",
                                               "--out", "{tmp}/o", "--setting", "f_end=100",
                                               "--setting", "h=0.1"],
     ["'f_end' = 100 Hz", "'h' = 0.1 s", "1/(8 h)"]),
    ("scenario run", "out of range together", ["scenario", "run", "hitch_excitation",
                                               "--out", "{tmp}/o", "--setting",
                                               "lane_duration=100"],
     ["'lane_duration' = 100 s", "'t_end' = 40 s", "at least 101 s"]),
    ("scenario run", "out of range", ["scenario", "run", "micro_shimmy_region", "--out",
                                      "{tmp}/o", "--setting", "l_from=0.2", "--setting",
                                      "l_to=0.2", "--setting", "points=3"],
     ["'l_to' = 0.2", "points = 3", "(0.2, 10]"]),
    ("scenario run", "bad value", ["scenario", "run", "rig_speed_sweep", "--out", "{tmp}/o",
                                   "--scheduler", "garbage"],
     ["'scheduler' = 'garbage'", "HOST:PORT"]),
    ("scenario run", "bad value", ["scenario", "run", "rig_speed_sweep", "--out", "{tmp}/o",
                                   "--scheduler", "127.0.0.1:8786", "--serial"],
     ["'scheduler'", "'serial'", "one of them"]),
    ("scenario run", "out of range together", ["scenario", "run", "micro_shimmy_M", "--out",
                                                "{tmp}/o", "--setting", "t_end=1e5",
                                                "--setting", "h=1e-5"],
     ["'t_end' = 100000 s", "'h' = 1e-05 s", "together", "at least 0.01 s"]),
    ("scenario run", "a parameter for a setting", SCEN + ["--set", "v=1"],
     ["--set v=1", "--setting NAME=VALUE"]),
    # probe21b: --fmu for a scenario without an FMU, --workers/--serial for one without
    # a Dask sweep were ignored without a word
    ("scenario run", "an option where none applies", ["scenario", "run", "stability_charts",
                                                      "--fmu", "{fmu}", "--out", "{tmp}/o"],
     ["--fmu", "'stability_charts'", "runs no towed-wheel FMU", "micro_shimmy_M"]),
    ("scenario run", "an option where none applies", SCEN + ["--workers", "2"],
     ["--workers", "'micro_shimmy_M'", "runs no Dask sweep", "rig_speed_sweep"]),
    ("scenario run", "an option where none applies", ["scenario", "run", "fmu_vs_native",
                                                      "--serial", "--out", "{tmp}/o"],
     ["--serial", "'fmu_vs_native'", "runs no Dask sweep"]),
    ("scenario list", "usage", ["scenario", "list", "--all"],
     ["unrecognized arguments", "--all"]),
    # continuation
    ("continuation", "missing file", ["continuation", "--params", "{tmp}/m.toml", "--from",
                                      "0.7", "--to", "0.3", "--out", "{tmp}/o"],
     ["--params", "m.toml", "does not exist"]),
    ("continuation", "file for a folder", CONT[:-1] + ["{file}"], ["--out", "is a file"]),
    ("continuation", "bad value", CONT + ["--set", "l=abc"], ["--set l=abc", "not a number"]),
    ("continuation", "unknown parameter", CONT + ["--set", "nosuch=1"],
     ["unknown parameter 'nosuch'"]),
    ("continuation", "out of range", ["continuation", "--params", "{t2}", "--from", "0.7",
                                     "--to", "200", "--out", "{tmp}/o"],
     ["--to = 200", "'v' = 200", "[0, 150]"]),
    ("continuation", "out of range", CONT + ["--set", "v=500"], ["--set v=500", "[0, 150]"]),
    ("continuation", "bad value", ["continuation", "--params", "{t2}", "--from", "nan",
                                   "--to", "0.3", "--out", "{tmp}/o"], ["--from", "nan"]),
    ("continuation", "out of range", CONT + ["--n", "5"], ["--n", "out of range"]),
    # probe21b: --set of the continuation parameter was overwritten by --from
    ("continuation", "a parameter the command sets itself", CONT + ["--set", "v=0.5"],
     ["--set v=0.5", "continuation parameter", "--from and --to"]),
    ("continuation", "usage", ["continuation", "--params", "{t2}", "--v-from", "0.7",
                               "--to", "0.3", "--out", "{tmp}/o"],
     ["required", "--from"]),
    # fold-curve
    ("fold-curve", "unknown name", ["fold-curve", "--params", "table3_rig", "--parameter",
                                    "l", "--from", "0.2", "--to", "0.3", "--points", "3",
                                    "--out", "{tmp}/o"], ["--params", "table3_rig"]),
    ("fold-curve", "file for a folder", FOLD[:-1] + ["{file}"], ["--out", "is a file"]),
    ("fold-curve", "bad value", FOLD + ["--set", "k=abc"], ["--set k=abc", "not a number"]),
    ("fold-curve", "unknown parameter", FOLD + ["--set", "nosuch=1"],
     ["unknown parameter 'nosuch'"]),
    ("fold-curve", "out of range", FOLD + ["--set", "v=500"], ["--set v=500", "[0, 150]"]),
    ("fold-curve", "out of range", FOLD + ["--points", "1"], ["--points", "out of range"]),
    # a flag with two values: each checked (the second alone out of range, then the first)
    ("fold-curve", "out of range", FOLD + ["--chart-grid", "16", "2"],
     ["--chart-grid", "out of range", "[4, 1000]"]),
    ("fold-curve", "out of range", FOLD + ["--chart-grid", "2", "16"],
     ["--chart-grid", "out of range", "[4, 1000]"]),
    ("fold-curve", "bad value", ["fold-curve", "--params", "{t2}", "--parameter", "l",
                                 "--from", "0.3", "--to", "0.2", "--points", "3", "--out",
                                 "{tmp}/o"], ["--from", "--to", "below"]),
    ("fold-curve", "bad value", FOLD + ["--scheduler", ""], ["'scheduler' = ''",
                                                             "HOST:PORT"]),
    # probe21b: the Fig. 8a background is drawn for --parameter l only: its grid was
    # ignored for another parameter
    ("fold-curve", "an option where none applies", ["fold-curve", "--params", "{t2}",
                                                    "--parameter", "sigma", "--from", "0.1",
                                                    "--to", "0.2", "--points", "2",
                                                    "--chart-grid", "8", "8", "--out",
                                                    "{tmp}/o"],
     ["--chart-grid", "--parameter l", "not to --parameter sigma"]),
    ("fold-curve", "a parameter the command sets itself", FOLD + ["--set", "v=0.5"],
     ["--set v=0.5", "continued in v"]),
    ("fold-curve", "a parameter the command sets itself", FOLD + ["--set", "l=0.5"],
     ["--set l=0.5", "l is --parameter", "--points"]),
    ("fold-curve", "usage", FOLD + ["--no-progres"], ["unrecognized arguments",
                                                      "--no-progres"]),
    # benchmark-tyres
    ("benchmark-tyres", "missing file", BENCH + ["--params", "{tmp}/missing.toml"],
     ["--params", "missing.toml", "does not exist"]),
    ("benchmark-tyres", "folder for a file", BENCH + ["--params", "{tmp}"],
     ["--params", "is a folder"]),
    ("benchmark-tyres", "unknown name", BENCH + ["--params", "table3_rig"],
     ["--params", "table3_rig", "table2_rig"]),
    ("benchmark-tyres", "file for a folder", ["benchmark-tyres", "--out", "{file}"],
     ["--out", "is a file"]),
    ("benchmark-tyres", "unwritable place", ["benchmark-tyres", "--out", "{ro}/o"],
     ["--out", "cannot write in"]),
    ("benchmark-tyres", "missing file", BENCH + ["--fmu", "{tmp}/missing.fmu"],
     ["--fmu", "missing.fmu", "does not exist"]),
    ("benchmark-tyres", "unknown parameter", BENCH + ["--set", "nosuch=1"],
     ["--set nosuch=1", "unknown parameter 'nosuch'"]),
    ("benchmark-tyres", "bad value", BENCH + ["--set", "tm_sM_rel=abc"],
     ["--set tm_sM_rel=abc", "not a number"]),
    ("benchmark-tyres", "out of range", BENCH + ["--setting", "n_comm=2"],
     ["--setting n_comm=2", "out of range"]),
    ("benchmark-tyres", "a setting for a parameter", BENCH + ["--set", "n_comm=40"],
     ["--set n_comm=40", "--setting n_comm=40"]),
    ("benchmark-tyres", "a setting where none applies", BENCH + ["--setting", "n_comm=40"],
     ["--setting", "--fmu"]),
    ("benchmark-tyres", "a parameter where none applies", BENCH + [
        "--fmu", "{fmu}", "--set", "tm_sM_rel=0.5"], ["--set", "--start"]),
    # probe21b: the native models' options were ignored with --fmu without a word
    ("benchmark-tyres", "an option where none applies", BENCH + [
        "--fmu", "{fmu}", "--models", "brush"], ["--models", "--fmu-model"]),
    ("benchmark-tyres", "an option where none applies", BENCH + [
        "--fmu", "{fmu}", "--grid", "8", "8"], ["--grid", "not to --fmu"]),
    ("benchmark-tyres", "an option where none applies", BENCH + [
        "--fmu", "{fmu}", "--workers", "2"], ["--workers", "not to --fmu"]),
    ("benchmark-tyres", "an option where none applies", BENCH + [
        "--fmu", "{fmu}", "--string-nonlinear-t-end", "10"],
     ["--string-nonlinear-t-end", "--setting nonlinear_t_end"]),
    ("benchmark-tyres", "not an FMU", BENCH + ["--fmu", "{file}"],
     ["--fmu", "is not an FMU: not a zip archive"]),
    ("benchmark-tyres", "not an FMU", BENCH + ["--fmu", "{zip}"],
     ["--fmu", "is not an FMU", "no modelDescription.xml"]),
    # probe20d: a grid of 0 was a ZeroDivisionError; --workers -5 ran, reported as
    # '-5 worker(s)'; a NaN time of the nonlinear string was taken
    ("benchmark-tyres", "out of range", BENCH + ["--grid", "0", "0"],
     ["grid (n_V, n_L) = (0, 0)", "[1, 1000]"]),
    ("benchmark-tyres", "out of range", BENCH + ["--workers=-5"],
     ["'workers' = -5", "[1, 256]"]),
    ("benchmark-tyres", "bad value", BENCH + ["--string-nonlinear-t-end", "nan"],
     ["'string_nonlinear_t_end' = nan", "[0, 10000]"]),
    # probe20d: the harness's nonlinear_v took 1000 m/s and refused it after 35 s of
    # runs; h_max = 1e-300 was numpy's "Maximum allowed dimension exceeded"; '--start =1'
    # said "has no variable(s) " (an empty name)
    ("benchmark-tyres", "out of range", BENCH + ["--fmu", "{fmu}", "--setting",
                                                 "nonlinear_v=1000"],
     ["--setting nonlinear_v=1000", "'nonlinear_v'", "[0, 150]"]),
    ("benchmark-tyres", "out of range", BENCH + ["--fmu", "{fmu}", "--setting",
                                                 "h_max=1e-300"],
     ["--setting h_max=1e-300", "'h_max'", "[1e-06, 1]"]),
    ("benchmark-tyres", "not NAME=VALUE", BENCH + ["--fmu", "{fmu}", "--start", "=1"],
     ["--start", "NAME=VALUE", "'=1'"]),
    ("benchmark-tyres", "usage", BENCH + ["--quiet"], ["unrecognized arguments", "--quiet"]),
    # simulate
    ("simulate", "missing file", ["simulate", "--params", "{tmp}/missing.toml", "--t-end",
                                  "1", "--out", "{tmp}/o"],
     ["--params", "missing.toml", "does not exist"]),
    ("simulate", "folder for a file", ["simulate", "--params", "{tmp}", "--t-end", "1",
                                       "--out", "{tmp}/o"], ["--params", "is a folder"]),
    ("simulate", "unknown name", ["simulate", "--params", "table3_rig", "--t-end", "1",
                                  "--out", "{tmp}/o"], ["--params", "table3_rig", "table2_rig"]),
    ("simulate", "file for a folder", SIM[:-1] + ["{file}"], ["--out", "is a file"]),
    ("simulate", "file for a folder", SIM[:-1] + ["{file}/o"],
     ["--out", "is a file, not a folder"]),
    ("simulate", "unwritable place", SIM[:-1] + ["{ro}/o"], ["--out", "cannot write in"]),
    ("simulate", "bad value", SIM + ["--set", "v=abc"], ["--set v=abc", "not a number"]),
    ("simulate", "unknown parameter", SIM + ["--set", "nosuch=1"],
     ["--set nosuch=1", "unknown parameter 'nosuch'"]),
    ("simulate", "out of range", SIM + ["--set", "v=500"], ["--set v=500", "[0, 150]"]),
    ("simulate", "a setting for a parameter", SIM + ["--set", "n=200"],
     ["--set n=200", "--setting n=200"]),
    ("simulate", "unknown setting", SIM + ["--setting", "nosuch=1"],
     ["--setting nosuch=1", "unknown setting 'nosuch'"]),
    ("simulate", "bad value", SIM + ["--setting", "cfl=abc"], ["--setting cfl=abc",
                                                               "not a number"]),
    ("simulate", "out of range", SIM + ["--setting", "n=5"], ["'n'"]),
    ("simulate", "bad value", ["simulate", "--params", "{t2}", "--t-end", "nan", "--out",
                               "{tmp}/o"], ["--t-end", "nan"]),
    # probe21b: without sliding the sliding rule was taken and did nothing
    ("simulate", "an option where none applies", SIM + ["--no-sliding", "--sliding-rule",
                                                        "paper"],
     ["--sliding-rule", "--no-sliding"]),
    ("simulate", "usage", ["simulate", "--params", "{t2}", "--out", "{tmp}/o"],
     ["required", "--t-end"]),
    ("simulate", "usage", SIM + ["--scheme", "slow"], ["--scheme", "invalid choice", "slow"]),
    ("simulate", "out of range", SIM + ["--refine", "7"], ["--refine = 7", "[0, 6]"]),
    ("simulate", "out of range", SIM + ["--psi0", "4"], ["'psi0' = 4", "[-3.14159, 3.14159]"]),
    ("simulate", "out of range", SIM + ["--psidot0=-2000"], ["'psidot0' = -2000",
                                                             "[-1000, 1000]"]),
    ("simulate", "too long to record", ["simulate", "--params", "{t2}", "--t-end", "1e6",
                                        "--out", "{tmp}/o"],
     ["t_end = 1e+06 s", "record_every >="]),
    ("simulate", "empty path", ["simulate", "--params", "{t2}", "--t-end", "1", "--out",
                                ""], ["--out ''", "empty"]),
    # params export and list
    ("params export", "missing file", ["params", "export", "{tmp}/missing.toml", "--format",
                                       "json", "--out", "{tmp}/o"],
     ["missing.toml", "does not exist"]),
    ("params export", "folder for a file", ["params", "export", "{tmp}", "--format", "json",
                                            "--out", "{tmp}/o"], ["is a folder"]),
    ("params export", "unknown name", ["params", "export", "table3_rig", "--format", "json",
                                       "--out", "{tmp}/o"], ["table3_rig", "table2_rig"]),
    ("params export", "file for a folder", EXPORT[:-1] + ["{file}"], ["--out", "is a file"]),
    ("params export", "unwritable place", EXPORT[:-1] + ["{ro}/o"],
     ["--out", "cannot write in"]),
    ("params export", "bad value", EXPORT + ["--name", "a/b"], ["--name", "a/b"]),
    ("params export", "bad value", EXPORT + ["--psidot0", "abc"], ["--psidot0", "abc"]),
    # probe20d: a psidot0 of 1e9 was written (the FMUs refuse it), --name '' fell back to
    # the stem, a name of 300 characters was an OSError traceback (201: one
    # byte too many)
    ("params export", "out of range", EXPORT + ["--psidot0", "1e9"],
     ["'psidot0' = 1e+09", "[-1000, 1000]"]),
    ("params export", "bad value", EXPORT + ["--name", ""], ["--name ''", "1 to 200 bytes"]),
    ("params export", "bad value", EXPORT + ["--name", "a" * 201], ["--name", "200 bytes"]),
    ("params export", "usage", ["params", "export", "{t2}", "--format", "xml", "--out",
                                "{tmp}/o"], ["--format", "invalid choice", "xml"]),
    ("params list", "usage", ["params", "list", "--all"], ["unrecognized arguments", "--all"]),
    ("params", "usage", ["params", "lst"], ["invalid choice", "lst"]),
    # build-fmu
    ("build-fmu", "file for a folder", ["build-fmu", "--out", "{file}"],
     ["--out", "is a file"]),
    ("build-fmu", "unwritable place", ["build-fmu", "--out", "{ro}/dist"],
     ["--out", "cannot write in"]),
    ("build-fmu", "file for a folder", ["build-fmu", "--out", "{tmp}/d", "--cross-check",
                                        "{file}"], ["--cross-check", "is a file"]),
    ("build-fmu", "empty path", ["build-fmu", "--out", ""], ["--out ''", "empty"]),
    ("build-fmu", "usage", ["build-fmu", "--fmi4"], ["unrecognized arguments", "--fmi4"]),
    # no command
    ("(none)", "usage", ["simulat"], ["invalid choice", "simulat"]),
]

#: every command of the CLI: the table drives each
COMMANDS = ["roots", "chart", "vcr", "scenario run", "continuation", "fold-curve",
            "benchmark-tyres", "simulate", "params export", "params list", "build-fmu"]


def markdown_table() -> str:
    """The bad-argument table of docs/cli.md, from CASES."""
    rows = ["| command | bad argument | arguments (`{tmp}` an empty folder, `{file}` a file, "
            "`{fmu}` a zip with a modelDescription.xml, `{zip}` a zip without one, "
            "`{ro}` a read-only folder, `{t2}` Table 2's file) | the one line names |",
            "|---|---|---|---|"]
    for cmd, kind, argv, words in CASES:
        args = " ".join(argv).replace("|", "\\|")
        rows.append(f"| {cmd} | {kind} | `{args}` | "
                    + ", ".join(f"`{w}`" for w in words).replace("|", "\\|") + " |")
    return "\n".join(rows)


def _ids():
    seen: dict[str, int] = {}
    out = []
    for cmd, kind, _, _ in CASES:
        key = f"{cmd}: {kind}"
        seen[key] = seen.get(key, 0) + 1
        out.append(key if seen[key] == 1 else f"{key} ({seen[key]})")
    return out


LINE = re.compile(r"^towedwheel( [a-z-]+)*: error: ")


@pytest.mark.parametrize("argv, words", [c[2:] for c in CASES], ids=_ids())
def test_bad_argument_is_one_line_exit_2_before_any_work(argv, words, tmp_path, capsys,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)                  # a default output folder lands here
    (tmp_path / "a_file.txt").write_text("x\n")
    ro = _unwritable(tmp_path) if any("{ro}" in a for a in argv) else None
    if any("{ro}" in a for a in argv) and ro is None:
        pytest.skip("no unwritable folder here")
    empty = tmp_path / "empty"
    empty.mkdir()
    import zipfile
    for name, members in (("a.fmu", ("modelDescription.xml",)), ("a.zip", ("a.txt",))):
        with zipfile.ZipFile(tmp_path / name, "w") as z:     # {fmu}: opens as an FMU
            for m in members:
                z.writestr(m, "<fmiModelDescription/>\n")
    argv = [a.format(tmp=empty, file=tmp_path / "a_file.txt", ro=ro, t2=TABLE2,
                     fmu=tmp_path / "a.fmu", zip=tmp_path / "a.zip") for a in argv]
    try:
        rc = main(argv)
    except SystemExit as exc:                    # argparse's usage errors
        rc = exc.code
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, (rc, err)          # one line, exit 2
    assert LINE.match(lines[0]), lines
    assert "Traceback" not in err
    for w in words:                                        # it names the bad thing
        assert w in lines[0], (w, lines[0])
    assert out == ""                                       # no work done, no result
    assert list(empty.iterdir()) == []                     # nothing written
    assert not (tmp_path / "out").exists()


def test_the_table_drives_every_command():
    assert set(COMMANDS) <= {c[0] for c in CASES}
    from towedwheel.cli import build_parser
    import argparse
    names = set()
    for a in build_parser()._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sp in a.choices.items():
                subs = [x for x in sp._actions if isinstance(x, argparse._SubParsersAction)]
                names |= ({f"{name} {n}" for s in subs for n in s.choices} if subs
                          else {name})
    missing = names - {c[0] for c in CASES}
    assert not missing, missing


def test_the_table_is_in_the_docs():
    """docs/cli.md prints the table (between its markers) as CASES says."""
    text = (ROOT / "docs" / "cli.md").read_text()
    m = re.search(r"<!-- bad-argument-table:start -->\n(.*?)\n<!-- bad-argument-table:end -->",
                  text, flags=re.S)
    assert m, "docs/cli.md: the bad-argument table's markers are missing"
    assert m.group(1) == markdown_table(), "run: python3 tests/test_cli_bad_paths.py"


@pytest.mark.parametrize("argv", [
    ["params", "export", TABLE2, "--format", "json", "--out", "{file}"],
    ["simulate", "--params", "table1_point_M", "--t-end", "1e4", "--out", "{file}"],
], ids=["params export --out FILE", "simulate --out FILE"])
def test_the_issues_tracebacks_are_gone(argv, tmp_path):
    """As programs: exit 2, one line, no traceback; the simulation does not run (1e4 s of
    simulated time would take minutes; the refusal comes at once).  (The issue's cases
    gave a folder for the file --out was; --out is a folder now, so a file is wrong.)"""
    f = tmp_path / "a_file.txt"
    f.write_text("x\n")
    argv = [a.format(file=f) for a in argv]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "fmu_src"))
    r = subprocess.run([sys.executable, "-m", "towedwheel", *argv], capture_output=True,
                       text=True, timeout=60, env=env, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "is a file" in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == [f]


def test_reference_scheme_without_numba_names_the_extra(tmp_path):
    """numba is an extra now: without it, the reference scheme is one line naming the
    extra (exit 1: the installation lacks it, the arguments are fine), no traceback.  In
    a fresh process (an earlier test of this one may have loaded numba and the kernels):
    `import numba` fails there."""
    code = ("import sys; sys.modules['numba'] = None\n"
            "from towedwheel.cli import main\n"
            f"sys.exit(main(['simulate', '--params', 'table1_point_M', '--scheme', "
            f"'reference', '--t-end', '0.01', '--out', {str(tmp_path / 'r.csv')!r}]))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1, r.stderr
    assert "numba" in lines[0] and "pip install 'towedwheel[reference]'" in lines[0], lines
    assert "Traceback" not in r.stderr and not (tmp_path / "r.csv").exists()


def test_a_missing_path_is_not_taken_for_a_bundled_set(tmp_path, monkeypatch):
    """A bundled set is named by its bare name, ``table2_rig`` or ``table2_rig.toml``
    (resources.params_file's docstring); a path in a folder that does not exist is a
    missing file even when its file name is a bundled set's: refused, naming the path,
    never silently replaced by the shipped file."""
    from towedwheel.errors import ParameterError
    from towedwheel.resources import bundled_params, params_file
    monkeypatch.chdir(tmp_path)
    sets = bundled_params()
    assert params_file("table2_rig") == params_file("table2_rig.toml") == sets["table2_rig"]
    for text in (str(tmp_path / "nowhere" / "table2_rig.toml"), "nowhere/table2_rig"):
        with pytest.raises(ParameterError, match="does not exist") as e:
            params_file(text)
        assert text in str(e.value)


@pytest.mark.parametrize("text", ["", "   ", "\t"], ids=["empty", "blanks", "tab"])
def test_an_empty_or_blank_path_is_refused_by_every_path_check(tmp_path, monkeypatch, text):
    """mut22d: resources' checks of a path a user names (params_file, input_file,
    output_file, output_folder) refuse an empty path and one of blanks alike: '   ' is
    no name a user means (an unset shell variable in quotes with spaces; Path('   ') is a
    file or folder named three blanks in the current folder, which output_folder made and
    wrote into).  One ParameterError naming the option and 'empty', nothing made."""
    from towedwheel.errors import ParameterError
    from towedwheel.resources import input_file, output_file, output_folder, params_file
    monkeypatch.chdir(tmp_path)
    for check in (params_file, input_file, output_file, output_folder):
        with pytest.raises(ParameterError, match=r"^--opt .* is empty: give a path$"):
            check(text, "--opt")
    assert list(tmp_path.iterdir()) == []


if __name__ == "__main__":
    print(markdown_table())
