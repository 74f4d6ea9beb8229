"""The FMU back-end of the tyre benchmark: a tyre FMU on the caster wheel, through fmpy.

The tyre FMU (FMI 2.0 co-simulation) must have the caster-wheel tyre interface
(``docs/tyre_models.md``, "Benchmarking your own tyre FMU"):

    inputs   u [m/s], v_y [m/s], r [rad/s], psi [rad], y_c [m], ydot_c [m/s]  (Real)
    outputs  F_y [N], M_z [N m]; optional P_slip [W]                              (Real)

checked before anything runs (``_interface_problems``: each missing, of another causality,
type or declared unit than its SI one, one line naming them), FMI 2.0 only; at run time a
non-finite output or a refused FMI call is a ``HarnessError`` naming the tyre's time.

Parameters of the FMU named like ``TowedWheelParams`` fields (k, b, a, sigma, F_z, mu_s,
mu_d, v, ...) are set from the parameter set, v being the towing speed of each run (the
nominal rolling speed, constant in the benchmark); anything else keeps its start value
or is set with ``start`` (``--fmu-set``); ``model`` is set with ``--fmu-model``.

The caster wheel with the tyre FMU is integrated by ``caster.simulate_fmu`` (its
predictor-corrector scheme and error estimate are documented there).

Before any long run at a parameter set, ``sign_check`` refuses a tyre whose F_y has the
opposite sign to the interface's in steady cornering; every growth-rate run is checked
to be in the tyre's linear range (``LinearRange``: a run from a ten times smaller kick
must scale to it; probe23b; both in ``harness_checks``).

The back-end (``FmuBackend``) measures the fields of ``pipeline.row`` that a simulation
can: growth rate and frequency at the set's point (``caster.fit_mode`` over the second
half of a linear-regime run from psidot(0) = ``psidot0``); the unstable speed ranges at
the set's l from the growth rate on a speed scan, its sign changes refined by regula
falsi (Illinois) to ``v_tol``, with the crossing frequencies; the long-caster island: an
unstable run with L = l/a > 1 + Sigma, on the set's own l if it is long, else on the
probe lines l = f (a + sigma), f = 1.5, 2, 3 (the native back-end looks for it in the
(V, L) chart with zeta and B held; here the wheel itself is changed, so zeta and B
follow l); the nonlinear amplitude and slip power of a run from psidot(0) = -2 rad/s
when ``nonlinear_t_end`` > 0.  Not measurable from simulation: certified root counts,
the (V, L) grid fractions.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np

from ..errors import SolverFailure
from ..importer import FmuLog, fmu2_slave, unzipped
from ..params import ParameterError, TowedWheelParams, to_dimensionless
from .base import KIN_FIELDS
from .caster import comm_step, fit_mode, settled, simulate_fmu  # noqa: F401
from .harness_checks import (LINEAR_RANGE_MARGIN, LINEARITY_KICK_SCALE, LINEARITY_TOL,
                             SIGN_CHECK_LENGTHS, SIGN_CHECK_PSI, HarnessError, LinearRange,
                             sign_check)
from .params import TyreHarnessParams
from .pipeline import row as pipeline_row
from .pipeline import run as run_rows
from .pipeline import probe_speed, unstable_ranges

from ..params import DimensionlessParams

__all__ = ["FmuTyre", "FmuBackend", "HarnessError", "simulate_fmu", "growth",
           "LinearRange", "sign_check", "LINEARITY_KICK_SCALE", "LINEARITY_TOL",
           "LINEAR_RANGE_MARGIN", "SIGN_CHECK_PSI", "SIGN_CHECK_LENGTHS",
           "benchmark_row", "run", "INTERFACE_INPUTS", "INTERFACE_OUTPUTS"]

INTERFACE_INPUTS = KIN_FIELDS
INTERFACE_OUTPUTS = ("F_y", "M_z")

#: the SI unit of each interface variable: (its usual spellings, its exponents in SI
#: base units (kg, m, s, rad)).  A declared unit must be one of these, or a unit whose
#: BaseUnit has these exponents with factor 1 and offset 0: the harness sends and reads
#: SI values and converts nothing, so a tyre declaring psi in deg or u in km/h would
#: otherwise be run with the wrong numbers without a word (probe22d).
INTERFACE_UNITS: dict[str, tuple[tuple[str, ...], tuple[int, int, int, int]]] = {
    "u": (("m/s", "m.s-1"), (0, 1, -1, 0)),
    "v_y": (("m/s", "m.s-1"), (0, 1, -1, 0)),
    "r": (("rad/s", "rad.s-1"), (0, 0, -1, 1)),
    "psi": (("rad",), (0, 0, 0, 1)),
    "y_c": (("m",), (0, 1, 0, 0)),
    "ydot_c": (("m/s", "m.s-1"), (0, 1, -1, 0)),
    "F_y": (("N", "kg.m.s-2"), (1, 1, -2, 0)),
    "M_z": (("N.m", "N m", "Nm", "N*m", "N·m"), (1, 2, -2, 0)),
    "P_slip": (("W", "N.m/s", "kg.m2.s-3"), (1, 2, -3, 0)),
}

#: fmi2Status names (the status numbers fmpy's FMICallException carries)
_STATUS = {1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal",
           5: "fmi2Pending"}

#: the largest |psi| (rad) of a growth-rate run: beyond it the run is no longer the
#: small-disturbance (linear) response that ``fit_mode`` assumes (a tyre that saturates
#: into a limit cycle gave growth ~ 0 at a point whose linear growth is +5.9 1/s, and a
#: tyre with F_y of the opposite sign flips the wheel round; probe22d).  0.1 rad: the
#: caster's own kinematics (sin psi) are then 0.2 % off linear, a kick of the default
#: psidot0 = 1e-5 rad/s (psi ~ 1e-6 rad) has grown 1e5-fold.
LINEAR_PSI_MAX = 0.1


def _unit_problem(md, v) -> str | None:
    """Why the declared unit of the interface variable ``v`` is not its SI one, or None."""
    names, exps = INTERFACE_UNITS[v.name]
    unit = getattr(v, "unit", None)
    if unit is None and getattr(v, "declaredType", None) is not None:
        unit = getattr(v.declaredType, "unit", None)
    if not unit or unit in names:
        return None
    for u in getattr(md, "unitDefinitions", None) or []:
        b = u.baseUnit
        if u.name == unit and b is not None and (b.kg, b.m, b.s, b.rad) == exps \
                and b.factor == 1.0 and b.offset == 0.0 and not (b.A or b.K or b.mol or b.cd):
            return None
    return f"{v.name} has unit '{unit}', the interface's is {names[0]}"


def _interface_problems(md, vars_: dict) -> list[str]:
    """What is wrong with the tyre FMU's interface variables: each missing one (with a
    variable whose name differs only in case or '_', or whose causality or type is
    wrong, named), each of a type other than Real, each with a non-SI unit."""
    out = []
    want = [(n, "input") for n in INTERFACE_INPUTS] + [(n, "output") for n in INTERFACE_OUTPUTS]
    if "P_slip" in vars_ and vars_["P_slip"].causality == "output":
        want.append(("P_slip", "output"))

    def key(name):
        return name.replace("_", "").lower()

    for name, causality in want:
        v = vars_.get(name)
        if v is None:
            like = [w.name for w in vars_.values() if key(w.name) == key(name)]
            out.append(f"{name} missing" + (f" (the FMU has {', '.join(like)}; names are "
                                             f"matched exactly)" if like else ""))
        elif v.causality != causality:
            out.append(f"{name} is {v.causality or 'local'}, not {causality}")
        elif v.type != "Real":
            out.append(f"{name} is {v.type}, not Real")
        else:
            why = _unit_problem(md, v)
            if why:
                out.append(why)
    return out



def _as_type(name: str, kind: str, value):
    """``value`` as an FMI 2.0 variable of type ``kind``, or a ParameterError naming it."""
    text = str(value).strip().lower()
    try:
        if kind == "Boolean" and text in ("true", "false", "1", "0", "1.0", "0.0"):
            return text in ("true", "1", "1.0")
        if kind == "Real" and not isinstance(value, bool):
            return float(value)
        if kind in ("Integer", "Enumeration") and not isinstance(value, bool) \
                and float(value) == int(float(value)) and abs(float(value)) < 2**31:
            return int(float(value))
        if kind not in ("Real", "Integer", "Enumeration", "Boolean"):
            return str(value)
    except (TypeError, ValueError, OverflowError):
        pass
    raise ParameterError(f"start value of the tyre FMU's variable '{name}' = {value!r} is "
                         f"not a valid {kind}")


class FmuTyre:
    """A tyre FMU driven through fmpy's FMU2Slave; one instance per run (``open``)."""

    def __init__(self, fmu: str | Path, start: dict[str, Any] | None = None) -> None:
        from fmpy.model_description import read_model_description

        self.path = Path(fmu)
        if not self.path.exists():
            raise ParameterError(f"tyre FMU '{fmu}' does not exist")
        self.dir = unzipped(self.path, warm=False) if self.path.is_file() else str(self.path)
        from fmpy.model_description import ValidationError
        try:
            self.md = md = read_model_description(self.dir)
        except ValidationError as exc:
            # fmpy's schema check: a traceback before probe22d; its first problem, one line
            first = exc.problems[0] if exc.problems else "no detail"
            more = f" (and {len(exc.problems) - 1} more)" if len(exc.problems) > 1 else ""
            raise ParameterError(f"tyre FMU '{fmu}': modelDescription.xml is not valid "
                                 f"FMI: {first}{more}") from None
        if md.fmiVersion != "2.0":
            # an FMI 1.0 or 3.0 FMU passed the interface check and then failed inside
            # fmpy's FMU2Slave (probe22d)
            raise ParameterError(f"tyre FMU '{fmu}' is FMI {md.fmiVersion}; the harness runs "
                                 f"FMI 2.0 co-simulation FMUs")
        if md.coSimulation is None:
            raise ParameterError(f"'{fmu}' is not a co-simulation FMU")
        self.vars = {v.name: v for v in md.modelVariables}

        def has(name, causality):
            return name in self.vars and self.vars[name].causality == causality

        problems = _interface_problems(md, self.vars)
        if problems:
            raise ParameterError(
                f"tyre FMU '{fmu}' lacks the caster-wheel tyre interface: "
                f"{'; '.join(problems)} (inputs {', '.join(INTERFACE_INPUTS)}; outputs "
                f"{', '.join(INTERFACE_OUTPUTS)}, optional P_slip; all Real, SI: m/s, rad/s, "
                f"rad, m, N, N.m, W; docs/tyre_models.md)")
        self.start = dict(start or {})
        unknown = [k for k in self.start if k not in self.vars]
        if unknown:
            raise ParameterError(f"tyre FMU '{fmu}' has no variable(s) {', '.join(unknown)}")
        # each start value as its variable's type, checked here: a wrong one is an error
        # naming the variable before any FMU is instantiated, not a traceback in a run
        self.start = {k: _as_type(k, self.vars[k].type, v) for k, v in self.start.items()}
        self.out_names = list(INTERFACE_OUTPUTS) + (["P_slip"] if has("P_slip", "output") else [])
        self.vr_in = [self.vars[n].valueReference for n in INTERFACE_INPUTS]
        self.vr_out = [self.vars[n].valueReference for n in self.out_names]
        # the FMU's messages (warnings shown as they come); its callbacks live as long
        # as this object (an FMU may hold the pointer until it is unloaded)
        self.log = FmuLog("tyre FMU")
        self.fmu: Any = None      # fmpy's FMU2Slave while open
        self.initialised = False  # its fmi2ExitInitializationMode answered OK
        self.t = 0.0              # the time the FMU has reached (for messages)

    @property
    def model_label(self) -> str:
        m = self.start.get("model")
        if m is None and "model" in self.vars:
            m = self.vars["model"].start
        return f"{self.md.modelName}" + (f" (model = {m})" if m is not None else "")

    def _set(self, name, value) -> None:
        v = self.vars[name]
        f = self.fmu
        setter = {"Real": f.setReal, "Integer": f.setInteger, "Enumeration": f.setInteger,
                  "Boolean": f.setBoolean}.get(v.type, f.setString)
        setter([v.valueReference], [_as_type(name, v.type, value)])

    def open(self, p: TowedWheelParams, t0: float = 0.0) -> None:
        """Instantiate and initialise for one run with the wheel/tyre parameters ``p``."""
        from fmpy.fmi1 import FMICallException

        self.close()
        self.t = t0
        self.initialised = False
        self.fmu = fmu2_slave(guid=self.md.guid, unzipDirectory=self.dir,
                              modelIdentifier=self.md.coSimulation.modelIdentifier,
                              instanceName="tyre")
        try:
            self.fmu.instantiate(callbacks=self.log.callbacks(), loggingOn=True)
            self.fmu.setupExperiment(startTime=t0)
            self.fmu.enterInitializationMode()
            for name, val in vars(p).items():
                v = self.vars.get(name)
                if v is not None and v.causality == "parameter" and v.type == "Real":
                    self._set(name, val)
            for name, val in self.start.items():
                self._set(name, val)
            self.fmu.exitInitializationMode()
            self.initialised = True
        except FMICallException as exc:
            # a start value or parameter the FMU refuses: its own message, one line
            msgs = "; ".join(m for _, m in self.log.messages[-3:]) or "no message"
            raise HarnessError(f"the tyre FMU refused its initialisation ({exc.function}, "
                               f"status {exc.status}): {msgs}") from None

    def outputs(self, kin: list[float]) -> list[float]:
        """Set the inputs (a sequence in INTERFACE_INPUTS order), get the outputs."""
        from fmpy.fmi1 import FMICallException

        try:
            self.fmu.setReal(self.vr_in, kin)
            y = self.fmu.getReal(self.vr_out)
        except FMICallException as exc:
            # an FMU failing in fmi2SetReal/fmi2GetReal was fmpy's traceback (probe22d)
            raise HarnessError(f"the tyre FMU refused {exc.function} after t = {self.t:g} s "
                               f"({_STATUS.get(exc.status, str(exc.status))}): "
                               f"{self._messages()}") from None
        if not all(math.isfinite(c) for c in y):
            # the tyre's own output, not the caster: before probe22d a NaN F_y was
            # "caster run with the tyre FMU diverged"
            bad = ", ".join(f"{n} = {c!r}" for n, c in zip(self.out_names, y)
                            if not math.isfinite(c))
            ins = ", ".join(f"{n} = {c:.6g}" for n, c in zip(INTERFACE_INPUTS, kin))
            raise HarnessError(f"the tyre FMU returned {bad} after t = {self.t:g} s, "
                               f"inputs {ins} (outputs must be finite)")
        return y

    def step(self, t: float, h: float, kin: list[float]) -> None:
        from fmpy.fmi1 import FMICallException

        try:
            self.fmu.setReal(self.vr_in, kin)
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except FMICallException as exc:
            status = _STATUS.get(exc.status, str(exc.status))
            what = "doStep" if exc.function == "fmi2DoStep" else exc.function
            raise HarnessError(f"the tyre FMU refused {what}(t = {t:g}, h = {h:g}) "
                               f"({status}): {self._messages()}") from None
        self.t = t + h

    def _messages(self) -> str:
        """The FMU's last three log messages, on one line (a Python slave's traceback
        spans lines)."""
        msgs = "; ".join(" ".join(str(m).split()) for _, m in self.log.messages[-3:])
        return msgs or "no message"

    def close(self) -> None:
        if self.fmu is not None:
            # terminated only if initialised: after a failed fmi2ExitInitializationMode
            # the FMI 2.0 table allows fmi2FreeInstance only (or fmi2Reset), and this
            # project's FMUs answer fmi2Terminate there with fmi2Error (since the
            # probe24c session; before, this terminated and ignored the answer)
            if self.initialised:
                try:
                    self.fmu.terminate()
                except Exception:  # noqa: BLE001 - close runs in clean-up: the run's
                    pass           # own error, if any, is the one to report
            self.fmu.freeInstance()
            self.fmu = None
            self.initialised = False


def growth(tyre: FmuTyre, p: TowedWheelParams, hp: TyreHarnessParams,
           linear: LinearRange | None = None) -> dict[str, Any]:
    """Growth rate (1/s) and frequency (Hz) of the caster with the tyre FMU at ``p``;
    with ``linear``, the run is checked to be in the tyre's linear range first."""
    r = simulate_fmu(tyre, p, hp.t_end, psidot0=hp.psidot0, hp=hp)
    big = float(np.max(np.abs(r["psi"])))
    if not big <= LINEAR_PSI_MAX:
        # a fit of a run beyond small angles is not the linear growth rate (module
        # constant); refused, not written into the row
        raise HarnessError(
            f"at l = {p.l:g} m, v = {p.v:g} m/s: the growth-rate run left the linear regime "
            f"(|psi| reached {big:.3g} rad > {LINEAR_PSI_MAX:g} rad from psidot0 = "
            f"{hp.psidot0:g} rad/s in t_end = {hp.t_end:g} s): the caster grows too fast "
            f"for the fit or the tyre's F_y has the opposite sign to the interface's "
            f"(alpha = -v_y/u > 0 gives F_y > 0); lower --setting psidot0 or t_end")
    if linear is not None:
        linear.check(tyre, p, hp, r)
    mode = "oscillatory"
    try:
        fm = fit_mode(r["t"], r["psi"])
        g, f = fm["growth_rate"], fm["frequency_hz"]
        res = fm["relative_rms_residual"]
    except ValueError as exc:
        try:
            g, f, res = _real_mode(r["t"], r["psi"], exc)
        except HarnessError as why:
            # where and with what run (before the twenty-first session the message named
            # neither the point nor the setting: "run longer (t_end)")
            raise HarnessError(f"at l = {p.l:g} m, v = {p.v:g} m/s, t_end = {hp.t_end:g} s "
                               f"(the CLI's --setting t_end=S): {why}") from None
        mode = "real"
    return {"v": p.v, "l": p.l, "growth_rate_per_s": g, "frequency_hz": f,
            "relative_rms_residual": res, "mode": mode, "h": r["h"], "wall_s": r["wall_s"]}


def _real_mode(t, psi, why) -> tuple[float, float, float]:
    """(rate, 0 Hz, relative rms residual) when the dominant root is real.

    Accepted only when psi keeps one sign over the second half of the run (no zero
    crossing: a real root dominates) and log|psi| is a straight line there (relative
    rms residual of the exponential fit below 1e-2); anything else is a HarnessError
    that says why the oscillatory fit failed (e.g. a window shorter than two periods).
    """
    sel = t >= 0.5 * t[-1]
    ts, ys = t[sel], psi[sel]
    if ys.size < 8 or not (np.all(ys > 0) or np.all(ys < 0)):
        raise HarnessError(f"no growth rate: the oscillatory mode fit failed ({why}) and "
                           f"psi changes sign in the window, so the dominant root is not "
                           f"real; run longer (t_end) to cover at least two periods")
    c = np.polyfit(ts, np.log(np.abs(ys)), 1)
    fit = np.exp(np.polyval(c, ts))
    res = float(np.sqrt(np.mean((np.abs(ys) - fit) ** 2)) / np.sqrt(np.mean(ys ** 2)))
    if res > 1e-2:
        raise HarnessError(f"no growth rate: no oscillation in the window and log|psi| is "
                           f"not linear (relative rms residual {res:.2g} > 1e-2)")
    return float(c[0]), 0.0, res


def _crossing(fn, va, ga, vb, gb, tol):
    """Regula falsi (Illinois) for the sign change of fn between (va, ga) and (vb, gb)."""
    side = 0
    last = None
    for _ in range(40):
        if abs(vb - va) <= tol:
            break
        vm = vb - gb * (vb - va) / (gb - ga) if gb != ga else 0.5 * (va + vb)
        if not (min(va, vb) < vm < max(va, vb)) or abs(vb - va) < 4 * tol:
            vm = 0.5 * (va + vb)
        last = fn(vm)
        gm = last["growth_rate_per_s"]
        if gm * gb > 0:
            vb, gb = vm, gm
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            va, ga = vm, gm
            if side == 1:
                gb *= 0.5
            side = 1
    v = vb - gb * (vb - va) / (gb - ga) if gb != ga else 0.5 * (va + vb)
    return float(v), last


def _scan(tyre, p, hp, speeds, log, linear=None):
    """Growth along v at the wheel p's l: sign changes refined; ranges and crossings."""
    cache: dict[float, dict] = {}

    def fn(v):
        g = growth(tyre, p.replace(v=float(v)), hp, linear)
        cache[float(v)] = g
        if log:
            log(f"  l = {p.l:.4g} m, v = {v:.4f} m/s: growth {g['growth_rate_per_s']:+.4g} 1/s,"
                f" f {g['frequency_hz']:.3g} Hz ({g['wall_s']:.1f} s)")
        return g

    gs = [fn(v)["growth_rate_per_s"] for v in speeds]
    changes, freqs = [], []
    for i in range(len(speeds) - 1):
        if (gs[i] > 0) != (gs[i + 1] > 0):
            vc, last = _crossing(fn, speeds[i], gs[i], speeds[i + 1], gs[i + 1], hp.v_tol)
            changes.append((vc, gs[i] <= 0))
            freqs.append(last["frequency_hz"] if last else
                         cache[float(speeds[i])]["frequency_hz"])
    return {"critical_speeds_m_s": [v for v, _ in changes], "crossing_frequencies_hz": freqs,
            "unstable_speed_ranges_m_s": unstable_ranges(changes, gs[0] > 0, float(speeds[-1])),
            "speed_sweep_max_m_s": float(speeds[-1]), "scan": [cache[float(v)] for v in speeds]}


class FmuBackend:
    """The tyre FMU as a back-end of ``pipeline.row`` (module header)."""

    def __init__(self, tyre: FmuTyre, hp: TyreHarnessParams | None = None,
                 progress: Callable[..., Any] | None = None) -> None:
        self.tyre, self.hp, self.progress = tyre, hp or TyreHarnessParams(), progress
        self.model, self.label = tyre.model_label, f"FMU: {tyre.model_label}"
        self.identity = {"source": "fmu", "fmu": str(tyre.path),
                         "fmu_start_values": dict(tyre.start)}
        self.linear = LinearRange()

    def point(self, p: TowedWheelParams, d: DimensionlessParams) -> dict[str, Any]:
        hp = self.hp
        # before any long run: F_y's sign, then the linear range anew for this set
        # (its parameters set the tyre's own, and with them its linear range)
        F = sign_check(self.tyre, p, hp)
        self.linear = LinearRange()
        g = growth(self.tyre, p, hp, self.linear)
        return {"n_unstable": None, "growth_rate_per_s": g["growth_rate_per_s"],
                "frequency_hz": g["frequency_hz"],
                "point_fit_relative_rms_residual": g["relative_rms_residual"],
                "harness": {"n_comm": hp.n_comm, "h_max_s": hp.h_max, "h_at_point_s": g["h"],
                            "t_end_s": hp.t_end, "psidot0_rad_s": hp.psidot0,
                            "v_tol_m_s": hp.v_tol, "n_scan": hp.n_scan,
                            "scheme": "midpoint-input predictor-corrector, 2nd order",
                            "sign_check": {"psi_rad": SIGN_CHECK_PSI, "F_y_N": F},
                            "linearity_check": self.linear.summary}}

    def speeds(self, p: TowedWheelParams, d: DimensionlessParams) -> dict[str, Any]:
        hp = self.hp
        return _scan(self.tyre, p, hp, np.linspace(hp.v_max / hp.n_scan, hp.v_max, int(hp.n_scan)),
                     self.progress, self.linear)

    def island(self, p: TowedWheelParams, d: DimensionlessParams,
               row: dict[str, Any]) -> dict[str, Any]:
        """Unstable runs with L = l/a > 1 + Sigma: the speed scan when the set's caster
        is long, else up to the first unstable run on the probe lines."""
        hp, probes, hits = self.hp, [], []
        if d.L > 1.0 + d.Sigma:
            hits = [(p.l, v) for rr in row["unstable_speed_ranges_m_s"] for v in rr]
            probes.append({"l_m": p.l, "L": d.L, "source": "speed scan at the set's l",
                           "unstable_speed_ranges_m_s": row["unstable_speed_ranges_m_s"]})
        if not hits and hp.n_island > 0:
            for f in (1.5, 2.0, 3.0):
                pl = p.replace(l=f * (p.a + p.sigma))
                found = []
                for v in np.linspace(hp.v_max / hp.n_island, hp.v_max, int(hp.n_island)):
                    g = growth(self.tyre, pl.replace(v=float(v)), hp,
                               self.linear)["growth_rate_per_s"]
                    if self.progress:
                        self.progress(f"  island probe l = {pl.l:.4g} m, v = {v:.4f}: "
                                      f"{g:+.4g} 1/s")
                    found.append([float(v), g])
                    if g > 0:
                        hits.append((pl.l, float(v)))
                        break
                probes.append({"l_m": pl.l, "L": pl.l / p.a, "growth_along_v": found})
                if hits:
                    break
        Vs = [to_dimensionless(p.replace(l=lh, v=vh)).V for lh, vh in hits if vh > 0]
        return {"finds_long_caster_island": bool(hits),
                "island_V_range": [min(Vs), max(Vs)] if Vs else None, "island_probes": probes}

    def nonlinear(self, p: TowedWheelParams, row: dict[str, Any]) -> dict[str, Any]:
        hp = self.hp
        if hp.nonlinear_t_end <= 0:
            return {"defined": False, "reason": "not run (nonlinear_t_end = 0)"}
        v = hp.nonlinear_v if hp.nonlinear_v > 0 else probe_speed(row)
        try:
            r = simulate_fmu(self.tyre, p.replace(v=v), hp.nonlinear_t_end, psidot0=-2.0, hp=hp)
        except (HarnessError, SolverFailure) as exc:
            return {"defined": False, "reason": str(exc), "v_m_s": v}
        lc = settled(SimpleNamespace(**r), hp.nonlinear_t_end)
        # bounded: the last window's amplitude at most 1.05 x that of the window before
        w = lc["window_s"]
        prev = r["psi"][(r["t"] >= r["t"][-1] - 2 * w) & (r["t"] < r["t"][-1] - w)]
        prev_amp = 0.5 * float(prev.max() - prev.min()) if prev.size else math.nan
        lc.update(v_m_s=v, psidot0_rad_s=-2.0, t_end_s=hp.nonlinear_t_end,
                  bounded=bool(lc["amplitude_rad"] <= 1.05 * prev_amp) if prev.size else None,
                  has_slip_power="P_slip" in self.tyre.out_names, defined=True)
        return lc


def benchmark_row(tyre: FmuTyre, p: TowedWheelParams, set_name: str,
                  hp: TyreHarnessParams | None = None, params_file: str = "",
                  progress: Callable[..., Any] | None = None) -> dict[str, Any]:
    """The benchmark row of the tyre FMU at the parameter set ``p`` (``pipeline.row``)."""
    return pipeline_row(FmuBackend(tyre, hp, progress), p, set_name, params_file)


def run(fmu: str | Path, param_files: dict[str, Any] | None = None,
        hp: TyreHarnessParams | None = None, start: dict[str, Any] | None = None,
        progress: Callable[..., Any] | None = None) -> list[dict]:
    """Rows of the tyre FMU at every parameter set (default Table 1 and Table 2)."""
    backend = FmuBackend(FmuTyre(fmu, start), hp, progress)
    return run_rows(lambda set_name, p: [backend], param_files, progress)
