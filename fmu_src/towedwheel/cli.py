"""Command line: ``towedwheel <command> ...``, a thin layer over the library.

Each command lives in its own module exposing ``register(subparsers)``; that function
adds a sub-parser whose ``func(args) -> int`` does the work.  Parameter errors print as
one line on stderr and exit with status 2; so do bad paths, refused while the arguments
are parsed (``cli_common``'s ``ParamsFile``, ``InputFile``, ``OutputFile``,
``OutputFolder``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Any, NoReturn

from . import __version__
from .fmu_build import BuildError
from .importer import FmuError
from .errors import RootListError, SchedulerError, ShootingError, SolverFailure
from .params import ParameterError
from .resources import MissingExtra


# Modules that contribute sub-commands (each has ``register(subparsers)``).
COMMAND_MODULES = [
    "towedwheel.fmu_build",
    "towedwheel.linear.cli",
    "towedwheel.scenarios.cli",
    "towedwheel.scenarios.continuation_cli",
    "towedwheel.scenarios.fold_cli",
    "towedwheel.tyres.cli",
    "towedwheel.nonlinear.cli",
    "towedwheel.params_cli",
]


class Parser(argparse.ArgumentParser):
    """argparse with usage errors in one line, and without abbreviated options: ``--set``
    is never taken for ``--setting`` (nor ``--param`` for ``--params``).  Sub-parsers
    inherit the class.

    A negative value is given after '=' (``--psidot0=-1e-4``, ``--set v=-2`` is a value
    of its own): argparse takes a separate argument that starts with '-' for an option
    unless it reads as a plain negative number ('-2', '-0.5').
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        """A usage error (a missing or unknown argument, a bad choice): one line on stderr
        that names it and where the usage is, exit status 2 (argparse's own: usage too)."""
        self.exit(2, f"{self.prog}: error: {message} ('{self.prog} --help': the usage)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="towedwheel",
        description="Towed wheel with the exact stretched-string tyre model: stability "
                    "analysis, nonlinear simulation, FMU.")
    parser.add_argument("--version", action="version", version=f"towedwheel {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        # inside: the paths given are checked while parsing (cli_common's actions), so a
        # bad one is refused in one line before any work starts
        args = parser.parse_args(argv)
        rc = int(args.func(args) or 0)
        sys.stdout.flush()
    except BrokenPipeError:
        # the reader went away (``towedwheel roots ... | head``): no traceback; stdout
        # points to devnull so that the flush at exit does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # as a program ended by SIGPIPE
    except ParameterError as exc:
        print(f"towedwheel: error: {exc}", file=sys.stderr)
        rc = 2
    except FmuError as exc:
        print(f"towedwheel: FMU error: {exc}", file=sys.stderr)
        rc = 1
    except BuildError as exc:
        print(f"towedwheel: build error: {exc}", file=sys.stderr)
        rc = 1
    except MissingExtra as exc:             # an optional dependency not installed
        print(f"towedwheel: error: {exc}", file=sys.stderr)
        rc = 1
    except (SolverFailure, ShootingError) as exc:   # a run that failed: said, no trace
        print(f"towedwheel: solver error: {exc}", file=sys.stderr)
        rc = 1
    except RootListError as exc:            # the linear analysis could not list the roots
        print(f"towedwheel: analysis error: {exc}", file=sys.stderr)
        rc = 1
    except SchedulerError as exc:           # --scheduler ADDRESS did not answer
        print(f"towedwheel: sweep error: {exc}", file=sys.stderr)
        rc = 1
    return rc


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
