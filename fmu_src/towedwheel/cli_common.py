"""Argument helpers shared by the CLI commands (help texts from the parameter metadata).

The path options take one of the actions below (``action=OutputFolder``, ...): each
checks its path while the arguments are parsed (``towedwheel.resources``), so that a
missing file, a folder given for a file, an unwritable place or an unknown bundled
parameter set is refused in one line that names it (exit 2) before any work starts.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any, Callable
from argparse import Namespace
from types import TracebackType

from . import resources
from .params import (DimensionlessParams, TowedWheelParams, apply_overrides, load_params,
                     to_dimensionless)
from .fields import describe_fields

from .errors import ParameterError
from .sweep import SweepOptions

__all__ = ["check_flags", "ParamsFile", "InputFile", "InputFmu", "OutputFile", "OutputFolder", "Overrides",
           "PARAMS_HELP", "add_params_args", "add_set_arg", "add_settings_arg",
           "add_progress_arg", "add_range_args", "add_dimensionless_args",
           "params_from_args", "point_from_args", "fields_help", "heartbeat",
           "add_sweep_args", "sweep_from_args", "Given", "refuse_given", "refuse_set_of"]


class _PathAction(argparse.Action):
    """Store the value of a path option as ``check(value, name)`` returns it (a Path);
    ``check`` raises a ParameterError that names the option (a positional argument: its
    ``noun``) and the path."""

    noun = "file"

    #: the check of the path (``towedwheel.resources``): (text, what) -> Path
    check: Callable[..., Path]

    def __call__(self, parser: Any, namespace: Any, values: Any,
                 option_string: str | None = None) -> None:
        what = option_string or self.noun
        setattr(namespace, self.dest, type(self).check(values, what))


class ParamsFile(_PathAction):
    """FILE|NAME: a parameter file, or a bundled set by its name (``params list``)."""
    noun = "parameter file"
    check = staticmethod(resources.params_file)


class InputFile(_PathAction):
    """A file to read: it exists and is not a folder."""
    check = staticmethod(resources.input_file)


class InputFmu(_PathAction):
    """An FMU to read: a file that is a zip archive with modelDescription.xml."""
    noun = "FMU"
    check = staticmethod(resources.fmu_file)


class OutputFile(_PathAction):
    """A file to write: not a folder, in a place that can be written (folder made)."""
    check = staticmethod(resources.output_file)


class OutputFolder(_PathAction):
    """A folder to write into: not a file, in a place that can be written (made)."""
    check = staticmethod(resources.output_folder)


class Overrides(argparse.Action):
    """``NAME=VALUE`` (repeatable), stored as {name: value}; each is checked while the
    arguments are parsed: the form, the name (a field of one of ``classes``) and the value
    (a number in the field's range, true/false, or a word for a text field), so that a
    bad one is refused in one line before any work starts.  ``add_set_arg`` and
    ``add_settings_arg`` make the subclasses; ``elsewhere`` names the other flag for the
    hint when a name belongs to it (``--set n=200`` in simulate: a solver setting)."""

    classes: tuple = ()
    elsewhere: tuple = ()        # (flag, classes) of the command's other NAME=VALUE flag

    def __call__(self, parser: Any, namespace: Any, values: Any,
                 option_string: str | None = None) -> None:
        from .fields import check_value, close_names, field_map
        from .params import ParameterError
        flag = option_string or self.dest
        name, eq, text = values.partition("=")
        name, text = name.strip(), text.strip()
        if not eq or not name:
            raise ParameterError(f"{flag} expects NAME=VALUE, got '{values}'")
        fields = {}
        for cls in self.classes:
            fields.update({k: (cls, f) for k, f in field_map(cls).items()})
        if name not in fields:
            hint = close_names(name, fields)
            for other, classes in self.elsewhere:
                if any(name in field_map(c) for c in classes):
                    hint = f" ('{name}' is given with {other} {name}={text})"
            kind = "parameter" if flag == "--set" else "setting"
            raise ParameterError(f"{flag} {values}: unknown {kind} '{name}'{hint}; valid "
                                 f"names: {', '.join(fields)}")
        cls, f = fields[name]
        value = _word(text)
        try:
            if "range" in f.metadata:                  # a number in its range
                value = check_value(cls.__name__, f, text)
            elif isinstance(f.default, bool):          # true/false or 1/0
                value = check_value(cls.__name__, f, value)
            elif isinstance(f.default, str):
                value = text
        except ParameterError as exc:
            raise ParameterError(f"{flag} {values}: {exc}") from None
        given = dict(getattr(namespace, self.dest, None) or {})
        given[name] = value
        setattr(namespace, self.dest, given)


def _word(text: str):
    t = text.lower()
    if t in ("true", "false"):
        return t == "true"
    try:
        return float(text)
    except ValueError:
        return text


def add_set_arg(p: argparse.ArgumentParser, classes: Any = None, what: str | None = None,
                elsewhere: tuple = (), ranges: dict[str, Any] | None = None) -> None:
    """``--set NAME=VALUE``: a physical parameter (SI units), repeatable; the fields of
    ``classes`` (default ``TowedWheelParams``).  ``ranges``: the ranges the command's own
    room narrows (the help then names those it accepts, e.g. the nonlinear solver's
    sigma > 0)."""
    classes = tuple(classes or (TowedWheelParams,))
    action = type("SetParameter", (Overrides,), {"classes": classes,
                                                 "elsewhere": tuple(elsewhere)})
    p.add_argument("--set", metavar="NAME=VALUE", action=action, default=None,
                   help=what or ("a physical parameter in SI units (repeatable), over "
                                 "--params. Parameters: " + "; ".join(
                                     fields_help(c, ranges) for c in classes)))


def add_settings_arg(p: argparse.ArgumentParser, classes: Any, what: str,
                     elsewhere: tuple = ()) -> None:
    """``--setting NAME=VALUE``: a setting of the command or scenario (not a physical
    parameter), repeatable; the fields of ``classes`` (or checked later when empty)."""
    classes = tuple(classes)
    action = type("SetSetting", (Overrides,), {"classes": classes,
                                               "elsewhere": tuple(elsewhere)})
    if not classes:
        action = _RawSettings
    p.add_argument("--setting", metavar="NAME=VALUE", action=action, default=None,
                   help=what)


class _RawSettings(argparse.Action):
    """``--setting NAME=VALUE`` whose names depend on another argument (the scenario's
    kind): the form is checked here, the name and value by the caller before work."""

    def __call__(self, parser: Any, namespace: Any, values: Any,
                 option_string: str | None = None):
        from .params import ParameterError
        name, eq, text = values.partition("=")
        if not eq or not name.strip():
            raise ParameterError(f"{option_string} expects NAME=VALUE, got '{values}'")
        given = dict(getattr(namespace, self.dest, None) or {})
        given[name.strip()] = _word(text.strip())
        setattr(namespace, self.dest, given)


class Given(argparse._StoreAction):
    """``store``, and the option's dest recorded in ``namespace._given``: so that a
    command can tell an option given (even at its default value) from one left out, and
    refuse one that does not apply (``refuse_given``)."""

    def __call__(self, parser: Any, namespace: Any, values: Any,
                 option_string: str | None = None) -> None:
        super().__call__(parser, namespace, values, option_string)
        namespace._given = set(getattr(namespace, "_given", ())) | {self.dest}


def refuse_given(args: Namespace, flags: tuple[str, ...], why: str) -> None:
    """A ParameterError naming the first of ``flags`` (taken with ``action=Given``) that
    was given, with ``why`` (where it applies): a flag that would do nothing is refused,
    never silently ignored."""
    given: set[str] = getattr(args, "_given", set())
    for flag in flags:
        if flag.lstrip("-").replace("-", "_") in given:
            raise ParameterError(f"{flag} {why}")


def refuse_set_of(args: Namespace, names: dict[str, str]) -> None:
    """``--set NAME=VALUE`` of a parameter that the command sets itself ({NAME: what sets
    it}): refused in one line (continuation --set v=0.5 once started at --from anyway)."""
    for name, value in (getattr(args, "set", None) or {}).items():
        if name in names:
            raise ParameterError(f"--set {name}={value:g}: {names[name]}, so --set {name} "
                                 f"would do nothing")


def add_progress_arg(p: argparse.ArgumentParser, default: bool | None = True,
                     what: str = "progress on stderr: a bar or lines, and 'still running' "
                                 "lines") -> None:
    """``--progress/--no-progress`` (``args.progress``), one flag in every command that
    shows progress; ``default=None``: the command decides (``simulate``: long runs)."""
    dflt = {True: "on", False: "off", None: "on for long runs"}[default]
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=default,
                   help=f"{what} (default {dflt})")


def check_flags(args: Namespace, finite: tuple[str, ...] = (),
                ranges: tuple[tuple[str, float, float, str], ...] = ()) -> None:
    """The numeric flags' values checked before any work: ``finite`` names flags whose
    values must be finite numbers; ``ranges`` gives (flag, lo, hi, what): lo <= value <= hi
    (for a flag with several values, each of them).  A ParameterError names the flag, its
    value and the range."""
    def value(flag: str) -> Any:          # --from/--to keep p_from/p_to (add_range_args)
        name = {"--from": "p_from", "--to": "p_to"}.get(flag, flag.lstrip("-"))
        return getattr(args, name.replace("-", "_"))
    for flag in finite:
        if not math.isfinite(value(flag)):
            raise ParameterError(f"{flag} = {value(flag)} must be a finite number")
    for flag, lo, hi, what in ranges:
        v = value(flag)
        if not all(lo <= x <= hi for x in (v if isinstance(v, (list, tuple)) else [v])):
            raise ParameterError(f"{flag} = {v} is out of range: "
                                 f"{what + ' must be in ' if what else ''}[{lo:g}, {hi:g}]")


def add_range_args(p: argparse.ArgumentParser, first: str, second: str) -> None:
    """``--from A --to B`` of a sweep (``args.p_from``, ``args.p_to``), SI units."""
    p.add_argument("--from", dest="p_from", type=float, required=True, metavar="A",
                   help=first)
    p.add_argument("--to", dest="p_to", type=float, required=True, metavar="B", help=second)


PARAMS_HELP = ("parameter file (TOML, SI units) or the name of a bundled set, e.g. "
               "table1_point_M ('towedwheel params list')")


def fields_help(cls: Any, ranges: dict[str, Any] | None = None) -> str:
    """Each field of ``cls`` as 'name [unit] range', the range from ``ranges`` where it
    names the field (a command that accepts less than the parameter file does)."""
    ranges = ranges or {}
    return "; ".join(f"{d['name']} [{d['unit']}] {ranges.get(d['name'], d['range'])}"
                     for d in describe_fields(cls))


def add_params_args(p: argparse.ArgumentParser, required: bool = False,
                    ranges: dict[str, Any] | None = None) -> None:
    """``--params FILE|NAME`` and ``--set NAME=VALUE`` (``ranges``: add_set_arg)."""
    p.add_argument("--params", metavar="FILE|NAME", required=required, action=ParamsFile,
                   help=PARAMS_HELP)
    add_set_arg(p, ranges=ranges)


def add_dimensionless_args(p: argparse.ArgumentParser) -> None:
    for d in describe_fields(DimensionlessParams):
        p.add_argument(f"--{d['name']}", type=float, default=None,
                       help=f"{d['description']}, range {d['range']} "
                            f"(default {d['default']:g}, point M)")


def add_sweep_args(p: argparse.ArgumentParser) -> None:
    """--workers, --scheduler, --serial and --progress/--no-progress of a command that
    runs a Dask sweep (``towedwheel.sweep.SweepOptions``)."""
    from .sweep import SweepOptions
    w = SweepOptions().workers
    p.add_argument("--workers", type=int, default=w, action=Given,
                   help=f"Dask LocalCluster workers (default {w})")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    p.add_argument("--serial", action="store_true", help="no Dask: run in this process")
    add_progress_arg(p, what="progress bar and 'still running' lines on stderr")


def sweep_from_args(args: Namespace) -> SweepOptions:
    """The ``SweepOptions`` of ``add_sweep_args``' options."""
    from .sweep import SweepOptions
    return SweepOptions(workers=args.workers, scheduler=args.scheduler, serial=args.serial,
                        progress=args.progress)


def params_from_args(args: Namespace) -> TowedWheelParams:
    base = load_params(args.params) if args.params else TowedWheelParams()
    return apply_overrides(base, args.set) if args.set else base


def point_from_args(args: Namespace) -> tuple[DimensionlessParams, TowedWheelParams | None]:
    """The dimensionless point, and the dimensional one when --params/--set was given."""
    given = {d["name"]: getattr(args, d["name"]) for d in describe_fields(DimensionlessParams)
             if getattr(args, d["name"], None) is not None}
    if getattr(args, "params", None) or getattr(args, "set", None):
        if given:
            from .params import ParameterError
            raise ParameterError(
                "give either --params/--set (dimensional) or --V/--L/--Sigma/--zeta/--B "
                "(dimensionless), not both")
        p = params_from_args(args)
        return to_dimensionless(p), p
    from .params import params_from_mapping
    return params_from_mapping(given, DimensionlessParams, source="the command line",
                               require_units=False), None


class heartbeat:
    """Feedback for a command that may run longer than 10 s: a line on stderr when it
    starts, one every ``every`` seconds while it runs (elapsed time), one when it ends.
    Works beside progress bars (the lines go to stderr, flushed); ``quiet`` turns it off.
    """

    def __init__(self, label: str, every: float = 10.0, quiet: bool = False) -> None:
        self.label, self.every, self.quiet = label, float(every), quiet

    def __enter__(self) -> heartbeat:
        import threading
        import time
        self._t0 = time.perf_counter()
        self._stop = threading.Event()
        if self.quiet:
            return self
        self._say("started")

        def beat() -> None:
            while not self._stop.wait(self.every):
                self._say(f"still running, {time.perf_counter() - self._t0:.0f} s")
        self._thread = threading.Thread(target=beat, daemon=True)
        self._thread.start()
        return self

    def _say(self, what: str) -> None:
        import sys
        print(f"{self.label}: {what}", file=sys.stderr, flush=True)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        import time
        self._stop.set()
        if not self.quiet:
            self._thread.join()
            how = "done" if exc_type is None else "stopped"
            self._say(f"{how} after {time.perf_counter() - self._t0:.1f} s")
