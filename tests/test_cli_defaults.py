"""One default per setting (issue 20, item 3): every option of the command line that has
a default is either the library's setting (the dataclass field's default, the FMU
variable's start value) or listed below as the command line's own, with the reason.  A
new option with a default must be classified here, so that two defaults of one setting
cannot appear unnoticed."""

from __future__ import annotations

import argparse
import inspect

import pytest

from towedwheel.cli import build_parser
from towedwheel.fmu_interface import by_name
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.simulate import simulate
from towedwheel.scenarios.bifurcation import RigBifurcationSettings
from towedwheel.scenarios.micro_shimmy_region import MicroShimmyRegionSettings
from towedwheel.sweep import SweepOptions
from towedwheel.tyres.params import BenchmarkConfig

_S, _R, _B, _F = SolverOptions(), RigBifurcationSettings(), BenchmarkConfig(), by_name()
_M = MicroShimmyRegionSettings()

#: (command, option dest) -> the library's default of the same setting
LIBRARY = {
    ("simulate", "scheme"): _S.scheme,
    ("simulate", "sliding_rule"): _S.sliding_rule,
    ("simulate", "n"): _S.n,
    ("simulate", "dt"): _S.dt,
    ("simulate", "accuracy"): _S.accuracy,
    ("simulate", "refine"): inspect.signature(simulate).parameters["refine"].default,
    ("simulate", "psidot0"): _F["psidot0"].start,      # the FMUs' initial caster rate
    ("simulate", "psi0"): _F["psi0"].start,
    ("continuation", "n"): _R.n,
    ("continuation", "max_points"): _R.max_points,
    ("benchmark-tyres", "grid"): (_B.n_V, _B.n_L),
    ("benchmark-tyres", "workers"): _B.workers,
    ("benchmark-tyres", "string_nonlinear_t_end"): _B.string_nonlinear_t_end,
    ("scenario run", "workers"): SweepOptions().workers,
    ("fold-curve", "n"): _M.n,
    ("fold-curve", "meshes"): _M.meshes,
    ("fold-curve", "max_points"): _M.max_points,
    ("fold-curve", "v_max"): _M.v_max,
    ("fold-curve", "chart_grid"): (_M.chart_grid_v, _M.chart_grid_l),
    ("fold-curve", "workers"): SweepOptions().workers,
    ("fold-curve", "progress"): SweepOptions().progress,
    ("scenario run", "progress"): SweepOptions().progress,
}

#: options that belong to the command line alone (no library setting of that name)
CLI_ONLY = {
    ("roots", "count"): "how many roots to print",
    ("chart", "figure"): "which figure preset to draw",
    ("chart", "Sigma"): "the custom chart's point (point M's Sigma)",
    ("chart", "zeta"): "the custom chart's point (point M's zeta)",
    ("chart", "B"): "the custom chart's point",
    ("chart", "V_max"): "the custom chart's view",
    ("chart", "L_min"): "the custom chart's view",
    ("chart", "L_max"): "the custom chart's view",
    ("chart", "L_log"): "the custom chart's view",
    ("chart", "omega_max"): "the custom chart's frequency scan",
    ("chart", "v_max"): "the view of fig8a/8b",
    ("chart", "l_max"): "the view of fig8a",
    ("chart", "workers"): "processes of this command",
    ("chart", "out"): "output folder",
    ("vcr", "sigma_max"): "the range of the printed curve",
    ("vcr", "n"): "the points of the printed curve",
    ("continuation", "parameter"): "which parameter the command continues in",
    ("fold-curve", "parameter"): "which second parameter the fold is continued in",
    ("params export", "fmu"): "which FMU's variables to write",
    ("chart", "progress"): "feedback of this command on stderr (--progress/--no-progress)",
    ("continuation", "progress"): "feedback of this command on stderr",
    ("benchmark-tyres", "progress"): "feedback of this command on stderr",
}


def _defaults():
    out = {}

    def walk(parser, prefix):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sp in a.choices.items():
                    walk(sp, f"{prefix} {name}".strip())
            elif a.dest != "help" and not (a.default is None or a.default is False
                                           or a.default is argparse.SUPPRESS
                                           or a.default == []):
                out[(prefix, a.dest)] = a.default      # (0.0 is a default: kept)
    walk(build_parser(), "")
    return out


DEFAULTS = _defaults()


def test_every_default_is_classified():
    unclassified = sorted(set(DEFAULTS) - set(LIBRARY) - set(CLI_ONLY))
    assert not unclassified, f"CLI options with a default, not classified: {unclassified}"
    stale = sorted((set(LIBRARY) | set(CLI_ONLY)) - set(DEFAULTS))
    assert not stale, f"classified options that no longer have a default: {stale}"


@pytest.mark.parametrize("key", sorted(LIBRARY))
def test_cli_default_is_the_librarys(key):
    got, want = DEFAULTS[key], LIBRARY[key]
    if isinstance(want, tuple):
        got = tuple(got)
    assert got == want, f"{key}: the command line's default {got!r}, the library's {want!r}"
