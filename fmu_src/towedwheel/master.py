"""A fixed-step co-simulation master on fmpy that reads an OSP system structure file.

The coupled system (FMUs, initial values, connections) is described once in
``OspSystemStructure.xml`` (the format OSP libcosim reads); this master runs the same file
with fmpy's FMU2Slave:

- ``jacobi`` (libcosim's fixedStep algorithm): every FMU steps from t to t + h with the
  inputs taken from the outputs at t;
- ``gauss-seidel``: FMUs step in the file's order, each with inputs from the FMUs that
  already stepped (their outputs at t + h) and from the others at t.

Inputs are held over each step (zero-order hold), so the splitting error is O(h).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .engine_logs import c_stdout_captured, ecos_messages, private_tmpdir
from .importer import FmuError, FmuLog, fmu2_slave, unzipped
from .params import ParameterError
from .system import SystemStructure, opened_system, read_osp, with_overrides, write_osp
from .system_checks import (check_names, communication_steps, fmi2_only, fmu_variables,
                            retyped, typed_value, typed_values)

__all__ = ["run_master", "run_libcosim", "run_libcosim_isolated", "run_ecos"]


def _initialises(system: SystemStructure) -> None:
    """Each FMI 2.0 component instantiated in fmpy with its initial values, through
    initialisation, then freed: an FmuError naming the component and what the FMU said
    (or a ParameterError for a value of a variable the FMU does not have), before the
    engine runs.  An FMU's error at initialisation aborts libcosim's process
    (libcosimpy 0.0.6: "terminate called after throwing an instance of 'cosim::error'")
    and ecos ignores it (ecospy 0.7.2: init() returns True, the FMU refuses every step
    and its outputs stay at their start values: before the twentieth session run_ecos
    returned psi = 0 and F_hitch = 0 for a trailer mass of -10 kg, and ignored a value
    for a variable that does not exist, as libcosim did)."""
    from fmpy.model_description import read_model_description
    for name, path in system.simulators.items():
        if read_model_description(str(path)).fmiVersion.startswith("2."):
            _Slave(name, path, system.start_time, system.initial.get(name, {})).close()


def run_libcosim(system: SystemStructure | str | Path, t_end: float, *,
                 record: dict[str, list[str]] | None = None,
                 workdir: str | Path | None = None) -> dict[str, np.ndarray]:
    """Run the same system in OSP libcosim (libcosimpy); same output layout as run_master."""
    import tempfile

    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    ssp_path = None
    if not isinstance(system, SystemStructure) and Path(system).suffix == ".ssp":
        ssp_path = Path(system).resolve()
    # warnings: libcosim logs an FMU's fmi2Warning messages at that level (the trailer's
    # accuracy and friction-limit warnings, which run_master and run_ecos pass on to
    # stderr); at ERROR, before the probe24f session, they were not shown.  libcosim
    # itself logs nothing at that level in these runs.
    log_output_level(CosimLogLevel.WARNING)
    # the OSP file written for a SystemStructure: into workdir if given (kept), else a
    # temporary folder removed after the run (it used to stay, one per run)
    with opened_system(system) as system, \
            tempfile.TemporaryDirectory(prefix="osp_", ignore_cleanup_errors=True) as tmp:
        communication_steps(system, t_end)
        check_names(system, record, fmu_variables(system))
        fmi2_only(system, "libcosim")
        _initialises(system)
        typed = typed_values(system)
        if retyped(system, typed):
            # a value not of its variable's type: libcosim would drop it from an archive
            # (ssv:Real value="20" for the Integer n) and refuse it in an OSP file; the
            # system goes over as an OSP file with the values typed by the FMUs
            ssp_path, system = None, typed
        if ssp_path is not None:
            # libcosim reads the SSP archive itself; its step in integer nanoseconds
            ex = CosimExecution.from_ssp_file(str(ssp_path),
                                              step_size=int(round(system.base_step * 1e9)))
        else:
            osp = write_osp(system, Path(workdir or tmp) / "OspSystemStructure.xml")
            ex = CosimExecution.from_osp_config_file(str(osp))
        return _run_execution(ex, system, t_end, record)


def _run_execution(ex: Any, system: SystemStructure, t_end: float,
                   record: dict[str, list[str]] | None) -> dict[str, np.ndarray]:
    """run_libcosim's run of the execution ``ex`` of ``system`` and its samples."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver

    idx = {}
    for info in ex.slave_infos():
        nm = info.name.decode() if isinstance(info.name, bytes) else info.name
        idx[nm] = info.index
    vrs = {}
    for nm, i in idx.items():
        vrs[nm] = {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference
                   for v in ex.slave_variables(i)}
    n = communication_steps(system, t_end)
    obs = CosimObserver.create_time_series(buffer_size=n + 16)
    ex.add_observer(obs)
    record = record or {}
    for s, vs in record.items():
        for v in vs:
            obs.start_time_series(idx[s], vrs[s][v], CosimVariableType.REAL)
    if not ex.simulate_until(target_time=int(round(t_end * 1e9))):
        # a component's doStep failed (fmi2Discard or worse): libcosim stops there and
        # says only which component (before the twenty-second session the samples' count
        # was the error: "libcosim recorded the steps [0 1 2]..[0 1 2]")
        from libcosimpy._internal import get_last_error_message
        t_stop = ex.status().current_time * 1e-9
        raise FmuError(f"libcosim stopped at t = {t_stop:.9g} s of t_end = {t_end:.9g} s: "
                       f"{get_last_error_message().strip()} (libcosim does not pass on the "
                       f"FMU's message; run_master names it)")
    out = {}
    for s, vs in record.items():
        for v in vs:
            steps, tns, vals = _libcosim_samples(obs, idx[s], vrs[s][v], n)
            if not np.array_equal(steps, np.arange(n + 1)):
                raise RuntimeError(f"libcosim recorded the steps {steps[:3]}..{steps[-3:]} "
                                   f"of {s}.{v}, not 0..{n}")
            # the same times as run_master (start + k h); libcosim's own, in integer ns,
            # agree to 1 ns
            if np.max(np.abs(tns * 1e-9 - (system.start_time + system.base_step * steps))) > 1e-9:
                raise RuntimeError(f"libcosim's sample times of {s}.{v} are not k h")
            out[f"{s}.{v}"] = np.array(vals)
    out["time"] = system.start_time + system.base_step * np.arange(n + 1)
    return out


def _libcosim_samples(obs, slave: int, vr: int, n: int):
    """The samples of steps 0..n of a libcosim time-series observer, by step number.

    libcosimpy's time_series_real_samples(from_step=0, sample_count=k) returns at most
    k - 1 samples and never the last step's (measured with libcosimpy 0.0.6: 10 samples,
    steps 0..9, for 10 steps), so ``run_libcosim`` stopped one sample short; read on from
    the step after the last one returned until step n is in."""
    got: dict[int, tuple[int, float]] = {}
    nxt = 0
    while nxt <= n:
        tp, sp, vp = obs.time_series_real_samples(slave, vr, from_step=nxt,
                                                  sample_count=n + 2 - nxt)
        new = [(int(k), int(t), float(x)) for t, k, x in zip(tp, sp, vp) if int(k) >= nxt]
        if not new:
            break
        for k, t, x in new:
            got[k] = (t, x)
        nxt = max(got) + 1
    steps = np.array(sorted(got), dtype=int)
    return (steps, np.array([got[k][0] for k in steps], dtype=float),
            np.array([got[k][1] for k in steps]))


def run_ecos(system: SystemStructure | str | Path, t_end: float, *,
             record: dict[str, list[str]] | None = None) -> dict[str, np.ndarray]:
    """Run the same system in NTNU's ecos (ecospy, a third engine beside fmpy and
    libcosim; it reads FMI 1.0, 2.0 and 3.0); same output layout as run_master.

    An ``.ssp`` archive is loaded by ecos itself, with the archive's parameter set
    ``SSP_PARAMETER_SET`` applied at initialisation (ecos applies a parameter set only
    when told its name; an archive with a set of another name, inline or an external
    ``.ssv``, is run as the structure ``read_ssp`` reads, every set applied); a
    SystemStructure or an OSP file is handed over as an ecos
    simulation structure with the same parameter set and connections.  ecos passes
    the initial outputs on before the first step (as run_master's initial_transfer) and
    steps every FMU from t to t + h (Jacobi); its clock is the sum of the steps.  A doStep
    an FMU refuses is an FmuError naming the component and the FMU's message, read from
    ecos's debug log (engine_logs.c_stdout_captured: ecos itself goes on stepping).

    For the run the process's TMPDIR names a folder of its own (ecos leaves its extraction
    of an archive there), removed afterwards: a library that other threads of the process
    run at the same time would see that TMPDIR too."""
    from ecospy import EcosLib

    ssp_path = None
    if not isinstance(system, SystemStructure) and Path(system).suffix == ".ssp":
        ssp_path = Path(system).resolve()
    EcosLib.set_log_level("warn")
    # ecos extracts an archive into TMPDIR/ecos_ssp_<uuid> and leaves it there (ecospy
    # 0.7.2; 0.5 MB a run): TMPDIR points into a folder of our own for the run, removed
    # with it
    if ssp_path is not None:
        from .system import SSP_PARAMETER_SET, parameter_set_names
        if any(n != SSP_PARAMETER_SET for n in parameter_set_names(ssp_path)):
            # ecos applies only the set named SSP_PARAMETER_SET: an archive with a set
            # under another name (an external .ssv of `towedwheel params export`) goes
            # over as a structure with every value (before the twenty-first session
            # ecos ran that component at its defaults, silently)
            ssp_path = None
    with opened_system(system) as system, private_tmpdir("towedwheel_ecos_"):
        typed = typed_values(system)
        if ssp_path is not None and retyped(system, typed):
            # a value whose type is not its variable's (an ssv:Real value="20" for the
            # Integer n): ecos applies it only to a variable of that type and drops it
            # with a warning of its own (before the probe24f session the trailer then ran
            # at its default n while run_master applied 20); as a structure the values
            # go over typed by the FMU
            ssp_path = None
        return _run_ecos(typed, ssp_path, t_end, record)


def _run_ecos(system: SystemStructure, ssp_path: Path | None, t_end: float,
              record: dict[str, list[str]] | None) -> dict[str, np.ndarray]:
    """run_ecos's run: the archive at ssp_path if given, else ``system`` as an ecos
    simulation structure."""
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    from .system import SSP_PARAMETER_SET

    n = communication_steps(system, t_end)
    check_names(system, record, fmu_variables(system))
    _initialises(system)
    record = record or {}
    keys = [f"{s}::{v}" for s, vs in record.items() for v in vs]
    data = np.zeros((n + 1, len(keys)))
    structure = None
    log: list[str] = []
    try:
        if ssp_path is not None:
            sim = EcosSimulation(step_size=system.base_step, ssp_path=str(ssp_path))
        else:
            structure = EcosSimulationStructure()
            for name, fmu in system.simulators.items():
                structure.add_model(name, Path(fmu).resolve())
            values = {f"{c}::{k}": v for c, iv in system.initial.items()
                      for k, v in iv.items()}
            if values:
                structure.add_parameter_set(SSP_PARAMETER_SET, values)
            for a, o, b, port in system.connections:
                structure.make_real_connection(f"{a}::{o}", f"{b}::{port}")
            sim = EcosSimulation(step_size=system.base_step, structure=structure)
        # the FMUs' statuses: only in ecos's debug log (engine_logs)
        EcosLib.set_log_level("debug")
        with sim, c_stdout_captured() as log:
            if not sim.init(start_time=system.start_time, parameter_set=SSP_PARAMETER_SET):
                raise RuntimeError(f"ecos could not initialise the system: "
                                   f"{EcosLib.get_last_error()}")
            data[0] = [sim.get_real(k) for k in keys]
            for i in range(n):
                sim.step(1)
                data[i + 1] = [sim.get_real(k) for k in keys]
            t_ecos = sim.get_time()
            sim.terminate()
    except Exception:
        # the FMUs' words first, where the run failed in ecos (its own error says less)
        if log:
            ecos_messages(log[0], system)
        raise
    finally:
        EcosLib.set_log_level("warn")
        if structure is not None:
            structure.free()
    ecos_messages(log[0] if log else "", system)
    # against the last communication point, start + n h (the one nearest to t_end): before
    # the twenty-first session against t_end, so a t_end between two points (1.00049 s
    # at h = 1 ms) was a RuntimeError of a run that had ended where the others end
    t_last = system.start_time + n * system.base_step
    if abs(t_ecos - t_last) > 1e-9 * max(1.0, abs(t_last)):
        raise RuntimeError(f"ecos ended at t = {t_ecos!r}, not at the last communication "
                           f"point {t_last!r}")
    out = {"time": system.start_time + system.base_step * np.arange(n + 1)}
    for j, k in enumerate(keys):
        out[k.replace("::", ".")] = data[:, j]
    return out


def _libcosim_child(system, t_end, record,
                    path) -> None:  # pragma: no cover - child process
    try:
        out = run_libcosim(system, t_end, record=record)
    except Exception as exc:
        # the parent raises it again: before the twenty-second session it said only
        # "child process exited with status 1"
        Path(path + ".err").write_text(f"{type(exc).__name__}\n{exc}")
        raise SystemExit(1) from None
    np.savez(path, **out)  # type: ignore[arg-type]  # numpy's stub reads the names as its flags


def _libcosim_main(job: str) -> None:  # pragma: no cover - child process
    """The child's entry (run_libcosim_isolated): its arguments from the pickle ``job``."""
    import pickle
    with open(job, "rb") as f:
        system, t_end, record, path = pickle.load(f)
    _libcosim_child(system, t_end, record, path)


def run_libcosim_isolated(system: SystemStructure | str | Path, t_end: float, *,
                          record: dict[str, list[str]] | None = None, timeout: float = 900.0
                          ) -> dict[str, np.ndarray]:
    """``run_libcosim`` in a child process (keeps the importer's process safe: libcosim
    aborts its process on some errors).  The child is a fresh interpreter that imports
    this package only (``python -c``), not the caller's script: a script that calls this
    at its top level, without ``if __name__ == "__main__":``, works (before the
    twenty-second session the child was multiprocessing's "spawn", which runs the
    caller's main module again, and such a script failed with "child process exited
    with status 1")."""
    import os
    import pickle
    import subprocess
    import sys
    import tempfile

    # the run checked here (a bad t_end, step, record, connection or initial value is the
    # caller's ParameterError or FmuError, not a child that exits with status 1 or -6)
    with opened_system(system) as checked:
        communication_steps(checked, t_end)
        check_names(checked, record, fmu_variables(checked))
        fmi2_only(checked, "libcosim")
        _initialises(checked)
        typed_values(checked)
    if not isinstance(system, SystemStructure):
        # an SSP archive goes to the child as a path (libcosim loads it there)
        system = str(Path(system).resolve()) if Path(system).suffix == ".ssp" \
            else read_osp(system)
    # this package as the caller imported it (its name and the folder it sits in)
    top = __name__.split(".")[0]
    root = str(Path(sys.modules[top].__file__ or "").resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root] + ([env["PYTHONPATH"]]
                                                  if env.get("PYTHONPATH") else []))
    # the child's job and result files in a temporary folder, removed after it is read
    # (it used to stay: 1.3 MB a run)
    with tempfile.TemporaryDirectory(prefix="libcosim_", ignore_cleanup_errors=True) as tmp:
        path = Path(tmp) / "result.npz"
        job = Path(tmp) / "job.pickle"
        job.write_bytes(pickle.dumps((system, t_end, record, str(path))))
        code = (f"import sys; from {__name__} import _libcosim_main; "
                f"_libcosim_main(sys.argv[1])")
        try:
            p = subprocess.run([sys.executable, "-c", code, str(job)], env=env,
                               timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            raise TimeoutError(f"libcosim run timed out after {timeout:g} s") from None
        err = Path(str(path) + ".err")
        if err.exists():
            kind, _, said = err.read_text().partition("\n")
            raise (FmuError if kind == "FmuError" else RuntimeError)(
                f"libcosim child process: {said}" if kind == "FmuError"
                else f"libcosim child process: {kind}: {said}")
        if p.returncode != 0:
            raise RuntimeError(f"libcosim child process exited with status {p.returncode}"
                               + ("" if path.exists() else " (no result written)"))
        if not path.exists():
            raise RuntimeError("libcosim run failed (no result written)")
        with np.load(path) as d:
            return {k: d[k] for k in d.files}


class _Slave:
    def __init__(self, name: str, fmu: Path, start: float, initial: dict[str, Any]) -> None:
        from fmpy.model_description import read_model_description

        d = unzipped(fmu, warm=False)
        self.log = FmuLog(f"{name} FMU")
        md = read_model_description(d)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.fmu = fmu2_slave(guid=md.guid, unzipDirectory=d,
                              modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=name)
        try:
            # an FMU that cannot instantiate (a pythonfmu FMU whose module does not
            # import in this Python: fmi2Fatal and no instance) is an error naming the
            # component and what the FMU said; nothing of the system is stepped
            self.fmu.instantiate(callbacks=self.log.callbacks())
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception here
            raise self.log.error(exc) from None
        self.name = name
        # True once fmi2ExitInitializationMode answered OK: only such an instance is
        # terminated (after a failed one the FMI 2.0 table allows fmi2FreeInstance or
        # fmi2Reset, and the FMU answers fmi2Terminate with fmi2Error)
        self.initialised = False
        try:
            self.fmu.setupExperiment(startTime=start)
            self.fmu.enterInitializationMode()
            for k, v in initial.items():
                self.set(k, v)
            self.fmu.exitInitializationMode()
            self.initialised = True
        except BaseException as exc:
            # the instance is freed (it was left allocated before the twentieth session)
            try:
                self.fmu.freeInstance()
            except Exception:  # noqa: BLE001 - the first error is the one to report
                pass
            if isinstance(exc, (ParameterError, KeyboardInterrupt, SystemExit)):
                raise
            if isinstance(exc, Exception):  # fmpy's FMICallException: the FMU's messages
                raise self.log.error(exc) from None
            raise

    def do_step(self, t: float, h: float) -> None:
        from fmpy.fmi1 import FMICallException
        try:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except FMICallException as exc:
            raise self.log.error(exc) from None

    def set(self, name, value):
        if name not in self.vr:
            raise ParameterError(f"variable '{name}' does not exist in component "
                                 f"'{self.name}'")
        t = self.types[name]
        value = typed_value(self.name, name, t, value)
        if t == "Real":
            self.fmu.setReal([self.vr[name]], [value])
        elif t == "Integer":
            self.fmu.setInteger([self.vr[name]], [value])
        elif t == "Boolean":
            self.fmu.setBoolean([self.vr[name]], [value])
        else:
            self.fmu.setString([self.vr[name]], [str(value)])

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self) -> None:
        if self.initialised:
            self.fmu.terminate()
        self.fmu.freeInstance()


def run_master(system: SystemStructure | str | Path, t_end: float, *,
               h: float | None = None,
               algorithm: str = "jacobi", record: dict[str, list[str]] | None = None,
               initial_overrides: dict[str, dict[str, Any]] | None = None,
               initial_transfer: bool = True) -> dict[str, np.ndarray]:
    """Run the system to ``t_end``; returns {"time": ..., "sim.var": ...} recorded each step.

    ``initial_transfer``: pass the outputs computed at initialisation to the connected
    inputs before the first step. libcosim's fixedStep algorithm does not (the first step
    runs with the inputs' start values); ``initial_transfer=False`` reproduces it.
    """
    with opened_system(system) as system:
        return _run_master(system, t_end, h, algorithm, record, initial_overrides,
                           initial_transfer)


def _run_master(system: SystemStructure, t_end: float, h: float | None, algorithm: str,
                record: dict[str, list[str]] | None,
                initial_overrides: dict[str, dict[str, Any]] | None,
                initial_transfer: bool) -> dict[str, np.ndarray]:
    """run_master's run of ``system`` (its FMUs in place for the call)."""
    # the overrides and the step go into the system here; the step is checked below
    system = with_overrides(system, initial_overrides, h)
    if algorithm not in ("jacobi", "gauss-seidel"):
        raise ParameterError(f"algorithm '{algorithm}' is not valid: must be 'jacobi' or "
                             f"'gauss-seidel'")
    h = system.base_step
    n = communication_steps(system, t_end)
    check_names(system, record, overrides=initial_overrides)
    fmi2_only(system, "run_master")
    init = {k: dict(v) for k, v in system.initial.items()}
    slaves: dict[str, _Slave] = {}
    try:
        for name, path in system.simulators.items():
            slaves[name] = _Slave(name, path, system.start_time, init.get(name, {}))
    except BaseException:
        for s in slaves.values():      # those that did instantiate: freed, never stepped
            s.close()
        raise
    try:
        # the FMUs' variables (a slave without its table, as the tests' stand-ins: not
        # checked)
        check_names(system, record, {c: set(sl.vr) for c, sl in slaves.items()
                                      if hasattr(sl, "vr")})
    except ParameterError:
        for s in slaves.values():
            s.close()
        raise
    order = list(system.simulators)
    record = record or {}
    out = {"time": system.start_time + h * np.arange(n + 1)}
    rec_keys = [(s, v) for s, vs in record.items() for v in vs]
    data = np.zeros((n + 1, len(rec_keys)))

    def sample(i) -> None:
        for j, (s, v) in enumerate(rec_keys):
            data[i, j] = slaves[s].get([v])[0]

    def transfer(targets=None) -> None:
        for src, o, dst, inp in system.connections:
            if targets is None or dst in targets:
                slaves[dst].set(inp, slaves[src].get([o])[0])

    try:
        if initial_transfer:
            transfer()
        sample(0)
        for i in range(n):
            t = system.start_time + i * h
            if algorithm == "jacobi":
                for name in order:
                    slaves[name].do_step(t, h)
                transfer()
            else:
                for name in order:
                    transfer(targets={name})
                    slaves[name].do_step(t, h)
                transfer()
            sample(i + 1)
    finally:
        for s in slaves.values():
            s.close()
    for j, (sname, v) in enumerate(rec_keys):
        out[f"{sname}.{v}"] = data[:, j]
    return out
