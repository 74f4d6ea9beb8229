"""Command line: ``towedwheel <command> ...``, a thin layer over the library.

Each command lives in its own module exposing ``register(subparsers)``; that function
adds a sub-parser whose ``func(args) -> int`` does the work.  Parameter errors print as
one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .params import ParameterError
from .scenarios.fmu_runner import FmuError

# Modules that contribute sub-commands (each has ``register(subparsers)``).
COMMAND_MODULES = [
    "towedwheel.linear.cli",
    "towedwheel.scenarios.cli",
    "towedwheel.tyres.cli",
    "towedwheel.nonlinear.cli",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="towedwheel",
        description="Towed wheel with the exact stretched-string tyre model: stability "
                    "analysis, nonlinear simulation, FMU.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        rc = int(args.func(args) or 0)
    except ParameterError as exc:
        print(f"towedwheel: error: {exc}", file=sys.stderr)
        rc = 2
    except FmuError as exc:
        print(f"towedwheel: FMU error: {exc}", file=sys.stderr)
        rc = 1
    return rc


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
