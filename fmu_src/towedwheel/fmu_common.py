"""What the FMU slaves share: a pythonfmu variable from a table entry (``FmuVar``), the
FMI life cycle and statuses (``StatusSlave``) and the exit guard for pythonfmu 0.7.0's
C++ wrapper (``guard_process_exit``).

Imported only by the slaves (``fmu_src/TowedWheel.py``, ``TowingCar.py``,
``TyreModels.py``), so the package itself does not need pythonfmu.

The exit abort (issue 10).  The wrapper binary of every pythonfmu FMU
(``binaries/linux64/<model>.so``) keeps a global ``std::shared_ptr<PyState>`` that
``createInstance`` fills on the first instantiation.  At process exit, C++ static
destruction releases it (the control block is freed), and afterwards the library
destructor ``onLibraryUnload`` (run from ``_dl_fini``) calls the exported
``finalizePythonInterpreter``, which assigns ``nullptr`` to the destroyed ``shared_ptr``
and so releases the freed block a second time: a write into a freed heap chunk.  Whether
glibc notices ("corrupted double-linked list", SIGABRT) depends on the heap layout.
The remedy here: on the first instantiation in a process, pin the FMU's own binary
(``RTLD_NOLOAD | RTLD_NODELETE``: it is the copy the importer loaded, and it stays mapped
until the process ends) and register its ``finalizePythonInterpreter`` with the C
library's exit handlers.  Registered after the library's static destructors, it runs
before them: the shared_ptr is reset while it is alive (in a Python host the wrapper's
worker thread only joins, Python is not touched), so the static destructor and the
later ``onLibraryUnload`` find an empty pointer and free nothing.

Platforms: Linux (glibc) measured.  On Windows the wrapper calls
``finalizePythonInterpreter`` from ``DllMain`` at ``DLL_PROCESS_DETACH``; the guard is not
installed there (untested, no Windows machine).
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path
from typing import Any

import hashlib
import json
import math
import zlib

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

from .errors import SolverFailure

#: the status of a completed step whose result is less accurate than asked (the slaves
#: report the accuracy monitor's warning with it)
WARNING = Fmi2Status.warning

__all__ = ["scalar_variable", "guard_process_exit", "binary_path", "StatusSlave",
           "STATUS_VR", "TIME_VR", "INNER_SUFFIX", "STATE_FORMAT", "STATE_VERSION"]

# Value references (outside every model description) through which the status adapter
# fmu_src/shim/pythonfmu_status.c reads the slave's verdict (Integer) and its last
# successful communication time (Real, NaN before initialisation: fmi2GetRealStatus);
# build_fmu.py compiles them in.
STATUS_VR = 2147480000
TIME_VR = STATUS_VR + 1
# The serialised FMU state: a header line "TWSTATE <version> <model> <fingerprint>
# <body bytes> <crc32>" and the JSON body (StatusSlave._fmu_state_to_bytes)
STATE_FORMAT = "TWSTATE"
STATE_VERSION = 2     # 1: pythonfmu's plain JSON, before issue 21 (not read)
# pythonfmu's wrapper is renamed <model><INNER_SUFFIX>.so when the adapter takes its place
INNER_SUFFIX = "_pythonfmu"

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUS = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter,
         "output": Fmi2Causality.output}
_VARI = {"continuous": Fmi2Variability.continuous, "fixed": Fmi2Variability.fixed,
         "tunable": Fmi2Variability.tunable, "discrete": Fmi2Variability.discrete}

# binaries already guarded in this process (resolved path -> the pinned library handle)
_GUARDED: dict[str, ctypes.CDLL] = {}


def scalar_variable(var: Any, getter: Any = None) -> Any:
    """The pythonfmu ScalarVariable of ``var`` (outputs get no variability attribute)."""
    kw = dict(causality=_CAUS[var.causality], description=var.description)
    if var.causality != "output":
        kw["variability"] = _VARI[var.variability]
    if getter is not None:
        kw["getter"] = getter
    return _TYPES[var.type](var.name, **kw)


def register_plain(slave: Any, inputs: Any, params_cls: Any, outputs: Any,
                   descriptions: Any, getter: Any) -> list[dict]:
    """Register a vehicle-like slave's variables: Real ``inputs`` ((name, unit,
    description), start 0), the fields of the parameter dataclass ``params_cls`` (fixed
    parameters, their defaults as start values) and Real ``outputs`` read through
    ``getter(name)``.  Returns the parameter fields (``fields.describe_fields``)."""
    from .fields import describe_fields
    for name, _unit, desc in inputs:
        setattr(slave, name, 0.0)
        slave.register_variable(Real(name, causality=Fmi2Causality.input, description=desc))
    fields = describe_fields(params_cls)
    for d in fields:
        setattr(slave, d["name"], float(d["default"]))
        slave.register_variable(Real(d["name"], causality=Fmi2Causality.parameter,
                                     variability=Fmi2Variability.fixed,
                                     description=d["description"]))
    for name in outputs:
        slave.register_variable(Real(name, causality=Fmi2Causality.output,
                                     description=descriptions[name],
                                     getter=(lambda n=name: getter(n))))
    return fields


def binary_path(resources: str | None, model_identifier: str) -> Path | None:
    """The FMU binary the importer loaded: ``<fmu root>/binaries/linux64/<model>.so``.

    ``resources`` is the FMU's resources folder, as pythonfmu hands it to the slave (a
    path; a ``file://`` URI is also accepted).  None on platforms other than Linux.
    """
    if resources is None or not sys.platform.startswith("linux"):
        return None
    res = str(resources)
    if res.startswith("file://"):
        res = res[len("file://"):]
    folder = Path(res).resolve().parent / "binaries" / "linux64"
    inner = folder / f"{model_identifier}{INNER_SUFFIX}.so"   # behind the status adapter
    return inner if inner.is_file() else folder / f"{model_identifier}.so"


def guard_process_exit(resources: str | None, model_identifier: str) -> str | None:
    """Install the exit guard for this FMU's binary once per process (see module doc).

    Returns None when the guard is in place (or not needed on this platform), otherwise
    a message saying why it could not be installed (the slave logs it as a warning).
    """
    path = binary_path(resources, model_identifier)
    if path is None:
        return None
    key = str(path)
    if key in _GUARDED:
        return None
    try:
        # RTLD_NOLOAD: only the copy already loaded by the importer (else OSError);
        # RTLD_NODELETE: never unmapped, so the registered function stays valid
        lib = ctypes.CDLL(key, mode=os.RTLD_NOW | os.RTLD_NOLOAD | os.RTLD_NODELETE)
        fin = lib.finalizePythonInterpreter
        libc = ctypes.CDLL(None)
        # glibc exports __cxa_atexit, not atexit; dso handle NULL: run at exit() only.
        # The handler takes no argument; the extra NULL argument is ignored (SysV ABI).
        reg = libc.__cxa_atexit
        reg.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
        reg.restype = ctypes.c_int
        if reg(ctypes.cast(fin, ctypes.c_void_p), None, None) != 0:
            return f"exit guard not installed: __cxa_atexit failed for {key}"
    except (OSError, AttributeError) as exc:
        return f"exit guard not installed for {key}: {exc}"
    _GUARDED[key] = lib
    return None


_MODES_BEFORE_INIT = ("instantiated", "initialization")


def modules(pkg: str, *names: str) -> list[Any]:
    """The modules ``pkg.name`` of the package a slave bundles (its name is unique to the
    build: ``towedwheel.fmu_build``)."""
    import importlib
    return [importlib.import_module(f"{pkg}.{n}") for n in names]


class StatusSlave(Fmi2Slave):
    """FMI 2.0 life cycle and statuses shared by the slaves (no physics).

    A subclass registers its variables and provides ``_initialise()`` (build the model
    from the variables; raise with a message naming the parameter on bad input),
    ``_step(t, h)`` (advance; raise on a bad input, leaving the state untouched),
    ``_model_state()`` / ``_restore_model(state)`` (JSON-able) and ``_model_ready()``:
    by default those of the object in the attribute named by ``_model_attr`` (built by
    ``_initialise``, None before; it has ``get_state()`` / ``set_state()``), with the
    hook ``_after_restore()``; a slave whose state holds more overrides them.

    Statuses (through the adapter ``fmu_src/shim/pythonfmu_status.c``, which reads the
    verdict kept here; pythonfmu alone turns an exception into fmi2Fatal, so nothing here
    raises into FMI):
    - a bad parameter: ``fmi2ExitInitializationMode`` answers fmi2Error, logged; every
      later doStep answers fmi2Error until ``fmi2Reset``;
    - a fixed parameter set after initialisation: fmi2Error, logged, value unchanged;
    - a call out of order (doStep before initialisation, exitInitializationMode without
      enterInitializationMode, ...): fmi2Error with a message saying what to call first;
    - ``fmi2SetFMUstate`` with a state of an instance with other parameters (mesh,
      scheme, ...) or a corrupt state: fmi2Error, the instance keeps its previous state;
    - a bad input (NaN, out of range): doStep answers fmi2Discard, logged, state unchanged.

    The serialised state (``_fmu_state_to_bytes``): a header line ``TWSTATE <version>
    <model> <fingerprint> <length> <crc32>`` and the JSON body of the state.  The
    fingerprint (16 hex digits of SHA-256 over every parameter's name and value) names
    the instance the state belongs to, the CRC-32 covers the header fields before it and
    the body.  A state of another format version or model, with a wrong length (truncated)
    or checksum (corrupted), or whose fingerprint does not match its own parameters, is
    refused at fmi2SetFMUstate (fmi2Error, logged, previous state kept), as one of an
    instance with other parameters once this instance is initialised.
    """

    author = "towedwheel developers"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._verdict = 0
        self._mode = "instantiated"
        self._error: str | None = None
        self._t0 = 0.0
        self._t_last: float | None = None    # last successful communication time (None: not initialised)
        # pythonfmu 0.7.0's wrapper corrupts the heap at process exit unless its global
        # interpreter handle is reset first (module docstring)
        guard = guard_process_exit(self.resources, type(self).__name__)
        if guard is not None:
            self.log(guard, Fmi2Status.warning)

    # -- verdict and messages ------------------------------------------------------------
    def refuse(self, msg: str, status: Fmi2Status = Fmi2Status.error) -> None:
        """Log ``msg`` and make the current FMI call answer ``status`` (via the adapter)."""
        self.log(f"{type(self).__name__}: {msg}", status)
        self._verdict = max(self._verdict, int(status.value))

    def get_integer(self, vrs: Any) -> list[int]:
        if len(vrs) == 1 and vrs[0] == STATUS_VR:
            v, self._verdict = self._verdict, 0
            return [v]
        return self._get(super().get_integer, Integer, vrs, 0)

    def get_real(self, vrs: Any) -> list[float]:
        if len(vrs) == 1 and vrs[0] == TIME_VR:
            return [math.nan if self._t_last is None else float(self._t_last)]
        return self._get(super().get_real, Real, vrs, math.nan)

    def get_boolean(self, vrs: Any) -> list[bool]:
        return self._get(super().get_boolean, Boolean, vrs, False)

    def get_string(self, vrs: Any) -> list[str]:
        return self._get(super().get_string, String, vrs, "")

    def _get(self, getter: Any, kind: type, vrs: Any, empty: Any) -> list[Any]:
        """A getter that refuses (fmi2Error, logged; ``empty`` for every value) an unknown
        value reference or one of another type: pythonfmu's own getters raise, which its
        wrapper answered with fmi2Fatal, and a later call of the instance could then
        crash the importer (a segfault, found by the probe22b session)."""
        self._verdict = 0
        what = kind.__name__
        unknown = [vr for vr in vrs if vr not in self.vars]
        other = [f"{self.vars[vr].name} (value reference {vr}) is a "
                 f"{type(self.vars[vr]).__name__}" for vr in vrs
                 if vr in self.vars and not isinstance(self.vars[vr], kind)]
        if unknown or other:
            why = (f"unknown value reference(s) {unknown}" if unknown
                   else f"{', '.join(other)}, not a {what}: use its own getter")
            self.refuse(f"fmi2Get{what}: {why}")
            return [empty] * len(vrs)
        try:
            return list(getter(vrs))
        except Exception as exc:  # noqa: BLE001 - never let an exception reach FMI
            self.refuse(f"fmi2Get{what}: {type(exc).__name__}: {exc}")
            return [empty] * len(vrs)

    # -- variables ---------------------------------------------------------------------
    def _by_causality(self, causality):
        return [v.name for v in self.vars.values() if v.causality == causality]

    def _values(self) -> dict[str, Any]:
        """Every input and parameter by name (outputs are computed)."""
        return {v.name: getattr(self, v.name) for v in self.vars.values()
                if v.causality != Fmi2Causality.output}

    def _may_set(self, vrs, kind: str) -> bool:
        self._verdict = 0
        unknown = [vr for vr in vrs if vr not in self.vars]
        if unknown:
            self.refuse(f"fmi2Set{kind}: unknown value reference(s) {unknown}")
            return False
        outputs = [self.vars[vr].name for vr in vrs
                   if self.vars[vr].causality == Fmi2Causality.output]
        if outputs:
            self.refuse(f"fmi2Set{kind}: {', '.join(outputs)} is an output and cannot be set")
            return False
        if self._mode not in _MODES_BEFORE_INIT:
            fixed = [self.vars[vr] for vr in vrs
                     if self.vars[vr].causality == Fmi2Causality.parameter
                     and self.vars[vr].variability != Fmi2Variability.tunable]
            if fixed:
                names = ", ".join(f"{v.name} (now {getattr(self, v.name)!r})" for v in fixed)
                self.refuse(f"fmi2Set{kind} refused: {names}: a fixed parameter cannot be "
                            f"set after initialisation ended; the value is unchanged. Set "
                            f"it before fmi2ExitInitializationMode (after fmi2Reset).")
                return False
        return True

    def _set(self, setter, kind, vrs, values) -> None:
        if self._may_set(vrs, kind):
            try:
                setter(vrs, values)
            except TypeError as exc:
                self.refuse(f"fmi2Set{kind}: {exc}")

    def set_real(self, vrs: Any, values: Any) -> None:
        self._set(super().set_real, "Real", vrs, values)

    def set_integer(self, vrs: Any, values: Any) -> None:
        self._set(super().set_integer, "Integer", vrs, values)

    def set_boolean(self, vrs: Any, values: Any) -> None:
        self._set(super().set_boolean, "Boolean", vrs, values)

    def set_string(self, vrs: Any, values: Any) -> None:
        self._set(super().set_string, "String", vrs, values)

    # -- life cycle ----------------------------------------------------------------------
    def _call_in(self, mode: str, refusal: str) -> bool:
        """An FMI call allowed in ``mode`` only: its verdict starts clear; in another mode
        it is refused (fmi2Error, ``refusal`` logged) and False is returned."""
        self._verdict = 0
        if self._mode != mode:
            self.refuse(refusal)
            return False
        return True

    def setup_experiment(self, start_time: float, stop_time: float | None = None,
                         tolerance: float | None = None) -> None:
        if self._call_in("instantiated", f"fmi2SetupExperiment called after "
                         f"fmi2EnterInitializationMode (mode: {self._mode}); call it right "
                         f"after fmi2Instantiate (or fmi2Reset)"):
            self._t0 = float(start_time)

    def enter_initialization_mode(self) -> None:
        if self._call_in("instantiated", f"fmi2EnterInitializationMode called in mode "
                         f"{self._mode}; it follows fmi2Instantiate (or fmi2Reset) and "
                         f"fmi2SetupExperiment"):
            self._mode = "initialization"

    def exit_initialization_mode(self) -> None:
        if not self._call_in("initialization", f"fmi2ExitInitializationMode called in mode "
                             f"{self._mode}; call fmi2EnterInitializationMode first"):
            return
        try:
            self._initialise()
        except Exception as exc:  # noqa: BLE001 - never let an exception reach FMI
            self._error = f"{type(exc).__name__}: {exc}"
            self._mode = "error"
            self.refuse(f"cannot initialise: {self._error}")
            return
        self._error = None
        self._mode = "stepping"
        self._t_last = self._t0

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._verdict = 0
        if self._mode != "stepping":
            what = {"instantiated": "call fmi2EnterInitializationMode and "
                                    "fmi2ExitInitializationMode first",
                    "initialization": "call fmi2ExitInitializationMode first",
                    "terminated": "the instance was terminated; call fmi2Reset first",
                    "error": f"initialisation failed ({self._error}); set valid parameters "
                             f"after fmi2Reset and initialise again"}[self._mode]
            self.refuse(f"fmi2DoStep refused: {what}")
            return False
        t, h, tc = float(current_time), float(step_size), float(self._t_last or 0.0)
        if not (h > 0.0 and math.isfinite(h)):
            # FMI 3.0 (fmi3DoStep): "communicationStepSize must be > 0.0"; the wheel's
            # driver takes h = 0 as a step of nothing (fmi2OK before the probe22b session,
            # where the vehicles and TyreModels answered fmi2Discard): every slave alike,
            # the native FMUs' message (tw_fmu.c)
            self.refuse(f"doStep(t = {current_time}, h = {step_size}) rejected: "
                        f"communication step h = {h:g} must be > 0 and finite",
                        Fmi2Status.discard)
            return False
        tol = max(1e-9 * max(1.0, abs(tc)), 1e-9 * h if math.isfinite(h) else 0.0)
        if not (math.isfinite(t) and abs(t - tc) <= tol):
            # every slave (the wheel core's check, tw_fmu.c's): before, the vehicles
            # ignored t and stepped from a NaN or a wrong time
            self.refuse(f"doStep(t = {current_time}, h = {step_size}) rejected: doStep "
                        f"current time t = {t!r} does not match the FMU's time {tc!r} (set "
                        f"a saved state to go back in time)", Fmi2Status.discard)
            return False
        try:
            self._step(t, h)
        except SolverFailure as exc:     # the solver had failed before: only a saved state
            self.refuse(f"doStep(t = {current_time}, h = {step_size}): {exc}")   # fmi2Error
            return False
        except Exception as exc:  # noqa: BLE001 - a rejected input or step: fmi2Discard
            self.refuse(f"doStep(t = {current_time}, h = {step_size}) rejected: {exc}",
                        Fmi2Status.discard)
            return False
        self._t_last = float(current_time) + float(step_size)   # the master's clock
        return True

    def terminate(self) -> None:
        # FMI 2.0 (4.2.4): fmi2Terminate only after initialisation (stepComplete or
        # stepFailed), once: not in the state error after a failed
        # fmi2ExitInitializationMode, where the table allows only fmi2Reset and
        # fmi2FreeInstance (the native FMUs' message, tw_fmu.c).  Before the twenty-third
        # session a second call, or one before initialisation, answered fmi2OK; before
        # the probe24c session one after a failed initialisation did
        self._verdict = 0
        if self._mode == "terminated":
            self.refuse("fmi2Terminate: the instance is terminated already (call "
                        "fmi2Terminate once; fmi2Reset to simulate again)")
        elif self._mode == "error":
            self.refuse(f"fmi2Terminate in state error (after a failed "
                        f"fmi2ExitInitializationMode: {self._error}): the instance was never "
                        f"initialised (nothing to terminate; call fmi2FreeInstance, or "
                        f"fmi2Reset and initialise again)")
        elif self._mode != "stepping":
            self.refuse(f"fmi2Terminate before initialisation (mode: {self._mode}): allowed "
                        f"only after fmi2ExitInitializationMode (nothing to terminate; "
                        f"fmi2FreeInstance frees the instance)")
        else:
            self._mode = "terminated"

    # -- FMU state: the variables, the life-cycle mode and the model's own state ---------
    def _fingerprint(self, values: dict[str, Any]) -> str | None:
        """16 hex digits of SHA-256 over every parameter's name and value (None if one
        is missing): what defines the instance (mesh, scheme, rules, step settings and
        the physical parameters)."""
        names = sorted(self._by_causality(Fmi2Causality.parameter))
        if not isinstance(values, dict) or any(n not in values for n in names):
            return None
        items = json.dumps([[n, values[n]] for n in names]).encode("utf-8")
        return hashlib.sha256(items).hexdigest()[:16]

    def _get_fmu_state(self):
        vals = self._values()
        return {"format": STATE_FORMAT, "version": STATE_VERSION,
                "model_identifier": type(self).__name__, "fingerprint": self._fingerprint(vals),
                "vars": vals, "mode": self._mode, "error": self._error, "t0": self._t0,
                "t_last": self._t_last,
                "model": self._model_state() if self._model_ready() else None}

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        # called on the class by the wrapper (fmi2SerializedFMUstateSize, Serialize)
        body = json.dumps(state).encode("utf-8")
        head = (f"{STATE_FORMAT} {STATE_VERSION} {state.get('model_identifier')} "
                f"{state.get('fingerprint')} {len(body)}").encode("ascii")
        return head + b" %08x\n" % zlib.crc32(head + b"\n" + body) + body

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        # called on the class by the wrapper: a corrupt blob must not raise (fatal);
        # fmi2SetFMUstate refuses it with fmi2Error, naming the reason
        def invalid(why):
            return {"invalid": why}
        try:
            nl = state.index(b"\n")
            parts = state[:nl].decode("ascii").split(" ")
        except (ValueError, UnicodeDecodeError):
            return invalid("not a serialised FMU state of this project (no header line)")
        if len(parts) != 6 or parts[0] != STATE_FORMAT:
            return invalid(f"not a serialised FMU state of this project (no "
                           f"'{STATE_FORMAT}' header line)")
        if parts[1] != str(STATE_VERSION):
            return invalid(f"state format version {parts[1][:20]!r}, this FMU reads "
                           f"version {STATE_VERSION}")
        body = state[nl + 1:]
        if not parts[4].isdigit() or int(parts[4]) != len(body):
            return invalid(f"the state says its body has {parts[4][:20]} bytes, it has "
                           f"{len(body)} (truncated or padded)")
        try:
            crc = int(parts[5], 16) if len(parts[5]) == 8 else -1
        except ValueError:
            crc = -1
        if crc != zlib.crc32(" ".join(parts[:5]).encode("ascii") + b"\n" + body):
            return invalid("checksum mismatch (a corrupted state)")
        try:
            obj = json.loads(body.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            return invalid(f"not a serialised FMU state ({exc})")
        if not isinstance(obj, dict) or obj.get("model_identifier") != parts[2] \
                or str(obj.get("fingerprint")) != parts[3]:
            return invalid("the state's header does not match its body")
        return obj

    def _incompatible(self, state) -> str | None:
        if not isinstance(state, dict):
            return "not an FMU state of this model"
        if "invalid" in state:
            return state["invalid"]
        keys = ("format", "version", "model_identifier", "fingerprint", "vars", "mode",
                "error", "t0", "t_last", "model")
        if any(k not in state for k in keys) or state["model_identifier"] != type(self).__name__:
            return f"not an FMU state of {type(self).__name__} (this version)"
        if (state["format"], state["version"]) != (STATE_FORMAT, STATE_VERSION):
            return (f"state format {state['format']!r} version {state['version']!r}, this "
                    f"FMU reads {STATE_FORMAT!r} version {STATE_VERSION}")
        if state["mode"] not in ("instantiated", "initialization", "stepping", "terminated",
                                 "error"):
            return f"the state's life-cycle mode {state['mode']!r} is not valid"
        if self._fingerprint(state["vars"]) != state["fingerprint"]:
            return ("the state's fingerprint does not match its parameters (an edited "
                    "state, or one of another build)")
        if self._mode not in _MODES_BEFORE_INIT:
            sv = state["vars"]
            diff = [f"{n} (state {sv.get(n)!r}, instance {getattr(self, n)!r})"
                    for n in self._by_causality(Fmi2Causality.parameter)
                    if sv.get(n) != getattr(self, n)]
            if diff:
                return ("the state belongs to an instance with other fixed parameters: "
                        + ", ".join(diff))
        return None

    # -- the model's part of the FMU state (the default: one object with get/set_state) --
    _model_attr = "_model"

    def _model_ready(self) -> bool:
        return getattr(self, self._model_attr) is not None

    def _model_state(self):
        return getattr(self, self._model_attr).get_state()

    def _restore_model(self, state) -> None:
        if state is None:
            setattr(self, self._model_attr, None)
            return
        if getattr(self, self._model_attr) is None:
            self._initialise()
        getattr(self, self._model_attr).set_state(state)
        self._after_restore()

    def _after_restore(self) -> None:
        """After the model's state is restored (e.g. publish its outputs)."""

    def _apply_state(self, state) -> None:
        for name, val in state["vars"].items():
            setattr(self, name, val)
        self._mode, self._error, self._t0 = state["mode"], state["error"], state["t0"]
        self._t_last = state["t_last"]
        self._restore_model(state["model"])

    def _set_fmu_state(self, state) -> None:
        self._verdict = 0
        why = self._incompatible(state)
        if why is None:
            before = self._get_fmu_state()
            try:
                self._apply_state(state)
                return
            except Exception as exc:  # noqa: BLE001
                why = f"{type(exc).__name__}: {exc}"
                try:
                    self._apply_state(before)
                except Exception as exc2:  # noqa: BLE001
                    self._mode, self._error = "error", f"state restore failed: {exc2}"
        self.refuse(f"fmi2SetFMUstate refused: {why}; the instance keeps its previous state")
