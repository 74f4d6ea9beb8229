"""Options of the nonlinear solver and its time-dependent inputs, validated here.

The solver (``towedwheel.nonlinear.solver``), the FMUs (``towedwheel.fmu_interface``) and
the CLI take their defaults from ``SolverOptions``: one default per setting.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..fields import Range, check_integer, check_number, param, validate
# INITIAL_RANGES: defined with the parameters (params.fmu_start_values checks psidot0)
from ..params import INITIAL_RANGES, SPEED_MAX, ParameterError, TowedWheelParams

__all__ = ["SCHEMES", "SLIDING_RULES", "DEFAULT_N", "PERIODIC_N", "PERIODIC_ACCURACY", "DEFAULT_ACCURACY", "periodic_options", "SIGMA_RANGE", "INITIAL_RANGES", "check_initial", "check_simulate_arguments", "SolverOptions", "REFINE_MAX", "check_refine",
           "check_solver_params", "check_inputs", "MAX_RECORD_BYTES", "check_record"]


SCHEMES = ("fast", "reference")
SLIDING_RULES = ("paper", "kinetic")
# the default mesh: 0, chosen by the mesh-and-step rule from the accuracy asked for
# (issue 25; twcore.h tw_rule_n, docs/nonlinear_model.md "The mesh-and-step rule")
DEFAULT_N = 0
#: the mesh of periodic orbits, their continuation and folds (a fixed mesh: the shooting
#: method's state has its size; docs/bifurcation.md)
PERIODIC_N = 150
#: the accuracy of the periodic-orbit room's runs: its mesh studies refine n with the
#: step tied to the mesh (issue 18's rule: T_n/120 and Courant 1, the diagonal refinement
#: of docs/bifurcation.md), and accuracy = 0.3 leaves that step as it was (the accuracy
#: terms of the rule bind only below T_n/100 and 0.6 2a/v)
PERIODIC_ACCURACY = 0.3
#: the energy monitor's default tolerance: the residual is the second check, of the
#: balance (the accuracy's verdict is the error estimate); a quarter of the default
#: accuracy (point M without sliding, the README's first command, peaked at 1.0e-3; 2.3e-4
#: since P_edge takes the transport's edge slope, docs/nonlinear_model.md section 6)
ENERGY_TOLERANCE = 5e-3
#: the default accuracy: amplitude and mean slip power within 2 % (twcore.h TW_ACC_DEFAULT)
DEFAULT_ACCURACY = 0.02


@dataclass(frozen=True)
class SolverOptions:
    """Options of the nonlinear solver (``towedwheel.nonlinear``), validated here.

    ``dt = 0`` means the scheme's step rule, from every time scale of the model
    (docs/nonlinear_model.md, "The step rule"): ``fast`` takes
    ``dt = min(dt_max, T_n/120, dt_stab/2, cfl h/v max(1, V/3))`` (T_n = 2 pi/omega_n of
    eq. (8), dt_stab the stability bound of its rigid-body step, h = 2a/(n-1), V of
    eq. (10)); ``reference`` the paper's ``dt = 2a/(20 v (n-1))`` (section 4) under its
    own stability bound and dt_max.  A setting that would need more than 1e6 internal
    steps per simulated second, or a fixed ``dt`` above the stability bound, is refused
    with a message naming it.  The default step follows the speed: a step taken at a
    speed other than the one the current dt was chosen for re-chooses dt and restarts
    the time grid there; a step set by ``dt`` stays fixed.  ``energy_tolerance``: the
    accuracy monitor's bound on the energy residual (relative to the dissipated energy).
    """

    n: float = param("1", "number of mesh points on the contact patch [-a, a] (0: chosen "
                     "by the mesh-and-step rule from accuracy; else at least 10)",
                     Range(0.0, 5000.0), DEFAULT_N)
    scheme: str = field(default="fast", metadata={
        "description": "time-stepping scheme: 'fast' (default) or 'reference' (paper)"})
    sliding: bool = field(default=True, metadata={
        "description": "partial sliding in the contact patch, eqs. (18)-(22)"})
    sliding_rule: str = field(default="kinetic", metadata={
        "description": "when a node slides: 'kinetic' (default: a node that slid in the "
                       "step before keeps sliding while its required force p_req exceeds "
                       "p_d in the same direction, the others slide when it exceeds p_cr), "
                       "'paper' (every node starts a step sticking and slides when p_req "
                       "exceeds p_cr, the paper's section 4; it converges to another limit "
                       "as dt -> 0: docs/nonlinear_model.md)"})
    dt: float = param("s", "fixed internal time step (0: the step rule); refused above the "
                      "scheme's stability bound", Range(0.0, 0.1), 0.0)
    dt_max: float = param("s", "largest internal time step of the step rule (used when v "
                          "is small or zero)", Range(1e-6, 1.0), 5e-3)
    cfl: float = param("1", "Courant number of the fast scheme's step rule w.r.t. the "
                       "towing speed (it grows as V/3 above V = 3, eq. (10))",
                       Range(0.05, 4.0), 1.0)
    relax_tol: float = param("1", "reference scheme: relative force residual that ends the "
                             "explicit sliding relaxation", Range(1e-12, 1e-1), 1e-6)
    relax_substeps: float = param("1", "reference scheme: ratio of the main step to the "
                                  "explicit relaxation step (the paper's 1000)",
                                  Range(1.0, 1e9), 1000)
    record_every: float = param("1", "keep every k-th step in the time series", Range(1, 1e9), 1)
    energy_tolerance: float = param("1", "accuracy monitor: largest energy residual, as a "
                                    "fraction of the dissipated energy, before a warning "
                                    "(0: no monitor)", Range(0.0, 1.0), ENERGY_TOLERANCE)
    accuracy: float = param("1", "relative accuracy asked for: amplitude, forces and mean "
                            "slip power within it of the converged solution; sets the "
                            "mesh (n = 0) and the step (dt = 0), and the error estimate "
                            "warns above it", Range(1e-3, 0.5), DEFAULT_ACCURACY)
    error_estimate: bool = field(default=True, metadata={
        "description": "run the error estimator beside the solution: a companion on the "
                       "mesh (n-1)/2+1 with twice the step (about 1/4 of the cost); its "
                       "estimate is reported and warns above accuracy (needs n >= 21)"})
    v_min: float = param("m/s", "the slowest hitch speed the chosen mesh (n = 0) must serve "
                         "(0: the speed at the start); slower, the error estimator warns "
                         "once", Range(0.0, SPEED_MAX), 0.0)

    def __post_init__(self) -> None:
        validate(self)
        if self.scheme not in SCHEMES:
            raise ParameterError(
                f"option 'scheme' = {self.scheme!r} is not valid: scheme must be one of "
                f"{', '.join(repr(s) for s in SCHEMES)}")
        if self.sliding_rule not in SLIDING_RULES:
            raise ParameterError(
                f"option 'sliding_rule' = {self.sliding_rule!r} is not valid: sliding_rule "
                f"must be one of {', '.join(repr(s) for s in SLIDING_RULES)}")
        for name in ("sliding", "error_estimate"):
            val = getattr(self, name)
            if not isinstance(val, bool):
                raise ParameterError(f"option '{name}' = {val!r} is not valid: {name} must "
                                     f"be True or False")
        for name in ("n", "record_every"):
            check_integer(self, name, "option")
        if 0 < self.n < 10:
            raise ParameterError(
                f"option 'n' = {self.n:g} is out of range: n (number of mesh points) must "
                f"be 0 (chosen by the rule) or an integer in [10, 5000]")


    @property
    def sliding_mode(self) -> int:
        """0 no sliding, 1 the paper's rule, 2 the kinetic rule (twcore.h TW_SLIDING_*)."""
        if not self.sliding:
            return 0
        return 2 if self.sliding_rule == "kinetic" else 1

    def replace(self, **changes: Any) -> "SolverOptions":
        return dataclasses.replace(self, **changes)


#: the nonlinear solver's range of sigma (the linear analysis also takes sigma = 0): the
#: tails (5) and the no-kink conditions need sigma > 0 (the FMUs declare this range)
SIGMA_RANGE = Range(1e-6, 100.0)

def check_initial(psi0: float, psidot0: float) -> None:
    """Validate the initial caster state; a ParameterError names the value and its
    range (INITIAL_RANGES, the FMUs' declared ranges of psi0 and psidot0)."""
    for name, val in (("psi0", psi0), ("psidot0", psidot0)):
        desc, rng = INITIAL_RANGES[name]
        check_number("initial value", name, f"{name} ({desc})", val, rng)


def periodic_options(n: int = PERIODIC_N, **changes: Any) -> SolverOptions:
    """The solver options of periodic orbits, their continuation and folds: a fixed mesh,
    the step of their mesh studies (PERIODIC_ACCURACY), no error estimator (the studies
    estimate the mesh error themselves, docs/bifurcation.md)."""
    return SolverOptions(n=n, accuracy=PERIODIC_ACCURACY, error_estimate=False, **changes)


def check_solver_params(p: TowedWheelParams) -> None:
    """Extra conditions of the nonlinear solver on otherwise valid parameters."""
    if not SIGMA_RANGE.contains(p.sigma):
        raise ParameterError(
            f"parameter 'sigma' = {p.sigma:g} is out of range: sigma (relaxation length of "
            f"the tyre, m) must be in {SIGMA_RANGE} for the nonlinear solver (the tails (5) "
            f"and the no-kink conditions need sigma > 0)")


_INPUT_RANGES = {
    # the hitch (king pin) velocity and acceleration, ground frame (any heading, any sign)
    # (each velocity component in the one speed range, params.SPEED_MAX)
    "v": ("hitch velocity along ground X (FMU input v_hitch_x), m/s",
          Range(-SPEED_MAX, SPEED_MAX)),
    "w": ("hitch velocity along ground Y (FMU input v_hitch_y), m/s",
          Range(-SPEED_MAX, SPEED_MAX)),
    "wdot": ("hitch acceleration along ground Y (FMU input a_hitch_y), m/s^2", Range(-1e6, 1e6)),
    "vdot": ("hitch acceleration along ground X (FMU input a_hitch_x), m/s^2", Range(-1e6, 1e6)),
}


def check_inputs(v: float, w: float = 0.0, wdot: float = 0.0, vdot: float = 0.0) -> None:
    """Validate the time-dependent inputs of the nonlinear solver at one instant.

    (v, w) is the hitch velocity and (vdot, wdot) its acceleration in the ground frame
    (the FMU's v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y).  Raises ParameterError naming
    the input and its valid range (never lets a NaN into the solver).
    """
    for name, val in (("v", v), ("w", w), ("wdot", wdot), ("vdot", vdot)):
        desc, rng = _INPUT_RANGES[name]
        check_number("input", name, f"{name} ({desc})", val, rng)


def check_simulate_arguments(params: Any, options: Any, inputs: Any, initial: Any,
                             progress: Any, keep_solver: Any) -> None:
    """simulate()'s arguments of the wrong type, refused in one line that names them (a
    parameter file's path for ``params`` or a dict for ``options`` were AttributeErrors
    deep in the solver, a list for ``inputs`` a TypeError of dict())."""
    from collections.abc import Mapping
    if not isinstance(params, TowedWheelParams):
        raise ParameterError(f"params = {params!r:.60} is not valid: a TowedWheelParams "
                             f"(load_params(path) reads a parameter file)")
    if options is not None and not isinstance(options, SolverOptions):
        raise ParameterError(f"options = {options!r:.60} is not valid: a SolverOptions or "
                             f"None (SolverOptions(**settings) from a dict)")
    for name, val in (("inputs", inputs), ("initial", initial)):
        if val is not None and not isinstance(val, Mapping):
            raise ParameterError(f"{name} = {val!r:.60} is not valid: a dict by name or "
                                 f"None")
    for name, val in (("progress", progress), ("keep_solver", keep_solver)):
        if not (isinstance(val, bool) or type(val).__name__ == "bool_"):   # numpy's too
            raise ParameterError(f"{name} = {val!r:.60} is not valid: True or False")


#: the most re-runs ``simulate(refine=...)`` takes (each at least halves the step)
REFINE_MAX = 6


def check_refine(refine: Any, name: str = "refine") -> None:
    """ParameterError, naming ``name`` (the CLI: its flag), unless ``refine`` is an
    integer in [0, REFINE_MAX]."""
    if (isinstance(refine, bool) or not isinstance(refine, (int, np.integer))
            or not 0 <= refine <= REFINE_MAX):
        raise ParameterError(f"{name} = {refine!r} is out of range: refine (the most "
                             f"re-runs at a finer step) must be an integer in [0, "
                             f"{REFINE_MAX}]")


#: the most memory the record of one simulate() run may take, bytes (the outputs, the
#: time column and the q(x) frames): a longer t_end is refused before the run, naming
#: the record_every that fits (an unchecked t_end = 1e12 s at M asked numpy for 362 PiB)
MAX_RECORD_BYTES = 2 * 2**30


def check_record(t_end: float, dt: float, nsteps: int, every: int, nout: int, n: int,
                 q_every: int) -> None:
    """ParameterError when the record of nsteps steps (every every-th kept, nout outputs
    and the time, plus q(x) of n nodes every q_every steps) exceeds MAX_RECORD_BYTES."""
    rows = nsteps // every + 1
    nbytes = 8.0 * (nout + 1) * rows
    if q_every:
        nbytes += 8.0 * n * (nsteps // q_every + 1)
    if nbytes <= MAX_RECORD_BYTES:
        return
    # the smallest k with nsteps // k + 1 rows within the limit (q(x) frames aside)
    need = nsteps // (MAX_RECORD_BYTES // (8 * (nout + 1))) + 1
    raise ParameterError(
        f"t_end = {t_end:g} s is too long to record: {nsteps:.4g} steps of dt = {dt:.4g} s "
        f"with record_every = {every}" + (f" and q_every = {q_every}" if q_every else "")
        + f" keep {nbytes / 2**30:.3g} GiB, above the record's limit of "
        f"{MAX_RECORD_BYTES / 2**30:g} GiB: keep every k-th step with record_every >= "
        f"{max(need, every + 1)} (--setting record_every=K), or shorten t_end")
