"""The checks of a co-simulation system before an engine runs it: its step count, the
names of its components and variables, the FMI versions an engine takes, and its start
values converted to the types their FMU variables declare.  Used by
``towedwheel.master``'s runners (run_master, run_libcosim, run_libcosim_isolated,
run_ecos), so that every engine refuses the same things with the same message."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .params import ParameterError
from .system import SystemStructure

__all__ = ["MAX_STEPS", "NUMBER_TYPES", "is_number", "communication_steps", "check_names",
           "fmu_variables", "fmi2_only", "typed_value", "typed_values", "retyped"]


#: the most communication steps a run takes (its records are (n + 1) x k doubles)
MAX_STEPS = 10 ** 8


def is_number(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def communication_steps(system: SystemStructure, t_end: Any) -> int:
    """The number of communication steps of a run of ``system`` to ``t_end``: the span
    over h rounded to the nearest step (the last communication point is the nearest to
    t_end, as ``time`` shows), checked: h finite and > 0, the start time finite, t_end a
    finite number at least half a step after the start, at most MAX_STEPS steps (before
    the twentieth session a t_end before the start, a NaN or infinite t_end, a step of
    0 for ecos or a step of 1e-300 were tracebacks of numpy or of the engines, and a
    step longer than twice the span ran nothing and returned the initial sample)."""
    h, t0 = system.base_step, system.start_time
    if not (is_number(h) and math.isfinite(h) and h > 0):
        raise ParameterError(f"communication step h = {h!r} must be finite and > 0")
    if not (is_number(t0) and math.isfinite(t0)):
        raise ParameterError(f"start time = {t0!r} must be a finite number of seconds")
    lo = t0 + h / 2
    if not (is_number(t_end) and math.isfinite(t_end) and t_end >= lo):
        raise ParameterError(f"t_end = {t_end!r} is out of range: must be a finite number "
                             f"of seconds in [start + h/2, start + {MAX_STEPS:.0e} h] = "
                             f"[{lo!r}, {t0 + MAX_STEPS * h!r}] (start = {t0!r} s, "
                             f"h = {h!r} s)")
    q = (t_end - t0) / h
    if not q < MAX_STEPS + 0.5:
        raise ParameterError(f"t_end = {t_end!r} is out of range: {q:.3g} communication steps "
                             f"of h = {h!r} s, at most {MAX_STEPS:.0e} (t_end in [{lo!r}, "
                             f"{t0 + MAX_STEPS * h!r}])")
    return int(round(q))


def check_names(system: SystemStructure, record: dict[str, list[str]] | None,
                 variables: dict[str, set[str]] | None = None,
                 overrides: dict[str, dict[str, Any]] | None = None) -> None:
    """Every component named by a connection, ``record``, ``overrides`` or a start value
    of ``system.initial`` is one of the system's, and (with ``variables``, {component:
    its FMU's variable names}) every variable exists: a ParameterError naming it, before
    a step (before the twentieth session a KeyError, or overrides of an unknown
    component silently ignored)."""
    comps = list(system.simulators)

    def comp(c: str, what: str) -> None:
        if c not in system.simulators:
            raise ParameterError(f"{what}: component '{c}' is not in the system "
                                 f"(components: {', '.join(comps)})")

    def var(c: str, v: str, what: str) -> None:
        if variables is not None and c in variables and v not in variables[c]:
            raise ParameterError(f"{what}: variable '{v}' does not exist in component "
                                 f"'{c}'")

    for a, o, b, i in system.connections:
        what = f"connection {a}.{o} -> {b}.{i}"
        comp(a, what)
        comp(b, what)
        var(a, o, what)
        var(b, i, what)
    for c, vs in (record or {}).items():
        comp(c, "record")
        for v in vs:
            var(c, v, "record")
    for c in (overrides or {}):
        comp(c, "initial_overrides")
    for c, values in system.initial.items():
        # a start value of a component the system lacks (a SystemStructure's own, or an
        # override merged in by with_overrides): before the probe24c session ignored by
        # run_master and libcosim, and ecos (ecospy 0.7.2) crashed its process with a
        # segmentation fault in EcosSimulation()
        comp(c, "initial values")
        for v in values:
            var(c, v, "initial values")


def fmu_variables(system: SystemStructure) -> dict[str, set[str]]:
    """{component: the variable names of its FMU's model description}."""
    from fmpy.model_description import read_model_description
    return {c: {v.name for v in read_model_description(str(f)).modelVariables}
            for c, f in system.simulators.items()}


NUMBER_TYPES = ("Real", "Integer", "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16",
                 "Int32", "UInt32", "Int64", "UInt64")


def fmi2_only(system: SystemStructure, engine: str) -> None:
    """A ParameterError naming each component whose FMU is not FMI 2.0, for the engines
    that run FMI 2.0 only (fmpy's FMI 2.0 slaves in run_master; libcosimpy 0.0.6):
    before the probe24f session run_master failed in fmpy ("Cannot find shared library
    .../binaries/linux64/...") and libcosim with "Unable to create execution from
    path. Please check if path is correct."."""
    from fmpy.model_description import read_model_description
    for c, f in system.simulators.items():
        if not Path(f).exists():
            continue    # a test's stand-in slave (no file): _Slave reports a missing FMU
        version = read_model_description(str(f)).fmiVersion
        if not version.startswith("2."):
            raise ParameterError(f"component '{c}': {Path(f).name} is an FMI {version} FMU;"
                                 f" {engine} runs FMI 2.0 FMUs only (run_ecos runs FMI "
                                 f"3.0)")


def typed_value(component: str, name: str, vtype: str | None, value: Any) -> Any:
    """``value`` as the Python type of its variable's declared FMI type ``vtype`` (a
    float for a Real or Float, an int for an Integer type, a bool for a Boolean; other
    types and unknown variables as given), or a ParameterError naming
    ``component.name``: a number type given no number, an integer type given a fraction
    (int() would truncate: before the probe24f session n = 20.5 ran as n = 20 in every
    engine), a Boolean given anything but true, false, 1 or 0 (bool() made the string
    "false" true).  The one conversion of every engine: ``typed_values`` for ecos and
    libcosim, the fmpy master's setter for its FMI 2.0 slaves."""
    v = value
    if vtype in NUMBER_TYPES:
        if not is_number(v):
            raise ParameterError(f"{component}.{name} = {v!r} is not a number ({vtype} "
                                 f"variable)")
        if vtype in ("Real", "Float64", "Float32"):
            return float(v)
        if not (math.isfinite(v) and v == int(v)):
            raise ParameterError(f"{component}.{name} = {v!r} is not an integer ({vtype} "
                                 f"variable)")
        return int(v)
    if vtype == "Boolean":
        if not (isinstance(v, bool) or (is_number(v) and v in (0, 1))):
            raise ParameterError(f"{component}.{name} = {v!r} is not a Boolean (true, "
                                 f"false, 1 or 0)")
        return bool(v)
    return v


def typed_values(system: SystemStructure) -> SystemStructure:
    """``system`` with each start value of the Python type of its FMU variable's declared
    type (a float for a Real, an int for an Integer).  ecos (ecospy adds a float as a
    real, an int as an integer) and libcosim (an OSP file's or an archive's Real, Integer
    elements) apply a value only to a variable of that type: ecos drops any other with a
    warning of its own ("No variable named 'n' of type real"), libcosim drops an SSP
    archive's without a word and refuses an OSP file's.  Before the probe24f session
    run_ecos sent every int as a float, so an Integer parameter (the trailer's ``n``,
    ``relax_substeps``) was dropped by ecos and the trailer ran at the FMU's default (an
    .ssv with n = 20: psi 3.2e-4 rad and F_hitch_y 0.62 N off run_master over 10 s);
    ``ssv:Real value="20"`` for n was dropped by ecos and libcosim loading the archive,
    and run_libcosim of a SystemStructure with n = 20 failed in libcosim ("Cannot assign
    a value of type 'real' to a variable of type 'integer'": write_osp wrote every
    number as Real)."""
    from fmpy.model_description import read_model_description
    types = {c: {v.name: v.type for v in read_model_description(str(f)).modelVariables}
             for c, f in system.simulators.items()}
    init = {c: {k: typed_value(c, k, types.get(c, {}).get(k), v) for k, v in iv.items()}
            for c, iv in system.initial.items()}
    return SystemStructure(base_step=system.base_step, start_time=system.start_time,
                           simulators=dict(system.simulators), initial=init,
                           connections=list(system.connections))


def retyped(system: SystemStructure, typed: SystemStructure) -> bool:
    """Whether ``typed_values`` changed the type of a start value of ``system``."""
    return any(type(v) is not type(typed.initial[c][k])
               for c, iv in system.initial.items() for k, v in iv.items())
