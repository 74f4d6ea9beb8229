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
    if argv is None and "fmpy.fmi2" in sys.modules:
        # FMUs built with pythonfmu that ran in this process occasionally corrupt the
        # heap in library destructors at interpreter exit (seen in about 1 of 10 plain
        # fmpy runs, never during a run): the command's work is done and written, so
        # leave without running them.
        import os
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
    return rc


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
