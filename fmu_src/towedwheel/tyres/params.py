"""Parameters and options of the tyre-model benchmark (``towedwheel.tyres``): the extra
parameters of the reference tyre models, their applicability to a wheel, the TyreModels
FMU's options, and the settings of the benchmark's two back-ends (the native models'
``BenchmarkConfig``, the tyre-FMU harness's ``TyreHarnessParams``).  SI units."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..params import SPEED_MAX, ParameterError, TowedWheelParams
from ..fields import (Range, check_integer, check_number, field_map, nonnegative, param, positive,
                      validate)

__all__ = ["TyreModelParams", "check_tyre_model_inputs", "TYRE_MODEL_NAMES",
           "TyreFmuOptions", "BenchmarkConfig", "TyreHarnessParams"]


@dataclass(frozen=True)
class TyreModelParams:
    """Extra parameters of the reference tyre models of the benchmark (``towedwheel.tyres``).

    Only TMeasy (Rill) needs parameters beyond the wheel's k, b, a, sigma, F_z, mu_s,
    mu_d: the shape of its steady-state lateral force curve and of its pneumatic trail.
    Slips are dimensionless (s_y = -v_y/|u|, about tan of the slip angle) and given
    relative to physical references so that the defaults follow the wheel:

    - s_M = tm_sM_rel * 3 mu_s F_z / C_alpha: slip at the force maximum F_M = mu_s F_z
      (3 mu F_z / C_alpha is the full-sliding slip of the brush model with the parabolic
      pressure of eq. (18); C_alpha = 2 k (a + sigma)^2);
    - s_S = tm_sS_rel * s_M: slip where full sliding begins, F_S = mu_d F_z beyond;
    - n_0 = tm_n0_rel * t_p: pneumatic trail at zero slip relative to the stretched
      string's t_p = a (a^2/3 + a sigma + sigma^2)/(a + sigma)^2;
    - s_0 = tm_s0_rel * s_S: slip where the trail has fallen (linearly) to zero;
    - tm_v_N: Rill's regularising speed in the slip denominator |u| + v_N (0: none; the
      linear analysis assumes 0).
    """

    tm_sM_rel: float = param("1", "TMeasy: slip at the force maximum / brush full-sliding "
                             "slip 3 mu_s F_z / C_alpha", positive(100.0), 1.0)
    tm_sS_rel: float = param("1", "TMeasy: slip of full sliding / slip at the maximum",
                             Range(1.0, 1000.0, lo_open=True), 2.0)
    tm_n0_rel: float = param("1", "TMeasy: pneumatic trail at zero slip / stretched-string "
                             "trail t_p", nonnegative(10.0), 1.0)
    tm_s0_rel: float = param("1", "TMeasy: slip where the trail vanishes / slip of full "
                             "sliding", positive(100.0), 1.0)
    tm_v_N: float = param("m/s", "TMeasy: regularising speed in the slip denominator",
                          nonnegative(10.0), 0.0)

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes: float) -> "TyreModelParams":
        return dataclasses.replace(self, **changes)



def check_tyre_model_inputs(p: TowedWheelParams, model: str, needs_sigma: bool,
                            needs_speed: bool = True) -> None:
    """Applicability of a reference tyre model to the wheel ``p`` (``towedwheel.tyres``).

    Models built on the leading-edge relaxation q' = -q/sigma (von Schlippe, straight
    tangent) need sigma > 0; every rolling tyre model needs v > 0 (its delay 2a/v, its
    relaxation time sigma/v and the slip -v_y/v are undefined at standstill).
    """
    if needs_sigma and not p.sigma > 0.0:
        raise ParameterError(
            f"parameter 'sigma' = {p.sigma:g} is out of range: sigma (relaxation length of "
            f"the tyre, m) must be in (0, 100] for the {model} tyre model")
    if needs_speed and not p.v > 0.0:
        raise ParameterError(
            f"parameter 'v' = {p.v:g} is out of range: v (towing speed, m/s) must be in "
            f"(0, {SPEED_MAX:g}] for the {model} tyre model")



#: reference tyre models the TyreModels FMU can run (``towedwheel.tyres.MODELS``)
TYRE_MODEL_NAMES = ("stretched_string", "brush", "brush_matched", "von_schlippe",
                    "straight_tangent",
                    "pacejka_relaxation", "tmeasy")



@dataclass(frozen=True)
class TyreFmuOptions:
    """Settings of the TyreModels FMU (``fmu_src/TyreModels.py``) besides the tyre's own
    parameters: the model selection and the lag unit of the delay models' input history
    (``towedwheel.tyres.fmu_adapter``)."""

    model: str = field(default="pacejka_relaxation", metadata={
        "description": "reference tyre model: " + " | ".join(TYRE_MODEL_NAMES)})
    n_delay: float = param("1", "steps per delay 2a/v of the delay models' history (lag unit "
                           "2a/(v n_delay); keep the communication step at most that long; "
                           "even)", Range(2.0, 10000.0), 40)

    def __post_init__(self) -> None:
        validate(self)
        if not isinstance(self.model, str) or self.model not in TYRE_MODEL_NAMES:
            raise ParameterError(
                f"parameter 'model' = {self.model!r} is not valid: model must be one of "
                f"{', '.join(repr(m) for m in TYRE_MODEL_NAMES)}")
        if self.n_delay != int(self.n_delay) or int(self.n_delay) % 2:
            raise ParameterError(
                f"parameter 'n_delay' = {self.n_delay:g} is not valid: n_delay must be an "
                f"even integer in {field_map(TyreFmuOptions)['n_delay'].metadata['range']}")
        object.__setattr__(self, "n_delay", int(self.n_delay))



class BenchmarkConfig:
    """Resolution and ranges of the native benchmark (``towedwheel.tyres.benchmark``;
    defaults: the whole run well under 5 min)."""

    def __init__(self, n_V: int = 40, n_L: int = 32, point_refine: int = 3,
                 V_max: float = 1.0, L_range: tuple[float, float] = (-1.0, 100.0),
                 L_log: float = 10.0,
                 n_L_hopf: int = 120, n_V_line: int = 160, sim_t_end: float = 6.0,
                 v_sweep_max: float = 1.5,
                 n_v_sweep: int = 300, nonlinear_t_end: float = 20.0,
                 string_nonlinear_t_end: float = 60.0, workers: int = 1, n_v_plot: int = 80,
                 vl_grid: tuple[int, int] = (32, 24), l_max: float = 1.0,
                 models: list[str] | None = None, extra: TyreModelParams | None = None) -> None:
        self.n_V, self.n_L, self.point_refine = n_V, n_L, point_refine
        self.V_max, self.L_log = V_max, L_log
        self.L_range = (float(L_range[0]), float(L_range[1]))
        self.n_L_hopf, self.n_V_line = n_L_hopf, n_V_line
        self.sim_t_end, self.nonlinear_t_end = sim_t_end, nonlinear_t_end
        self.v_sweep_max, self.n_v_sweep = v_sweep_max, n_v_sweep
        self.string_nonlinear_t_end = string_nonlinear_t_end
        self.workers = workers
        self.n_v_plot, self.vl_grid, self.l_max = n_v_plot, tuple(vl_grid), l_max
        # TYRE_MODEL_NAMES is towedwheel.tyres.MODELS in its order (that package imports
        # this module, so the names are not taken from it)
        self.models = list(models or TYRE_MODEL_NAMES)
        unknown = set(self.models) - set(TYRE_MODEL_NAMES)
        if unknown:
            raise ParameterError(f"unknown tyre model(s) {sorted(unknown)}; valid: "
                                 f"{', '.join(TYRE_MODEL_NAMES)}")
        self.extra = extra or TyreModelParams()
        self._check()

    def _check(self) -> None:
        """The grids, the workers and the nonlinear run's time, before any work (a grid
        of 0 was a ZeroDivisionError, --workers -5 ran and was reported as '-5 worker(s)',
        a NaN or negative string_nonlinear_t_end was taken)."""
        from ..linear.charts import check_grid
        from ..parallel import MAX_WORKERS
        check_grid((self.n_V, self.n_L), "grid (n_V, n_L)")
        check_grid(self.vl_grid, "vl_grid")
        if (isinstance(self.workers, bool) or not isinstance(self.workers, int)
                or not 1 <= self.workers <= MAX_WORKERS):
            raise ParameterError(f"option 'workers' = {self.workers!r} is out of range: "
                                 f"workers must be an integer in [1, {MAX_WORKERS}]")
        check_number("option", "string_nonlinear_t_end", "the simulated time of the "
                     "nonlinear stretched string (0: none), s", self.string_nonlinear_t_end,
                     Range(0.0, 1e4))

    def as_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(self).items()
                if k != "extra"} | {"extra": vars(self.extra)}



@dataclass(frozen=True)
class TyreHarnessParams:
    """Settings of the tyre-FMU harness on the caster wheel (``towedwheel.tyres.harness``).

    The communication step is h = (2a/v)/n_comm, capped by h_max (so that it stays small
    against the oscillation period when 2a/v is long, at low speed): every run uses a
    whole number of steps per delay 2a/v.
    """

    n_comm: float = param("1", "communication steps per delay 2a/v", Range(4.0, 10000.0), 40)
    h_max: float = param("s", "largest communication step", Range(1e-6, 1.0), 2.5e-3)
    t_end: float = param("s", "simulated time of one growth-rate run (fit over the second "
                         "half)", positive(1e4), 6.0)
    psidot0: float = param("rad/s", "initial caster rate of the linear-regime runs",
                           Range(-10.0, 10.0), 1e-5)
    v_max: float = param("m/s", "largest towing speed of the speed scan", positive(SPEED_MAX),
                         1.5)
    n_scan: float = param("1", "speeds of the scan (v_max/n_scan .. v_max)", Range(2, 1000), 12)
    v_tol: float = param("m/s", "bisection tolerance of the critical speeds", positive(1.0),
                         1e-3)
    n_island: float = param("1", "speeds probed on each long-caster line L = f (1 + Sigma)",
                            Range(0, 1000), 6)
    nonlinear_t_end: float = param("s", "simulated time of the limit-cycle run (0: none)",
                                   nonnegative(1e4), 0.0)
    nonlinear_v: float = param("m/s", "towing speed of the limit-cycle run (0: the set's v if "
                               "unstable there, else the middle of the first unstable range)",
                               nonnegative(SPEED_MAX), 0.0)

    def __post_init__(self) -> None:
        validate(self)
        for name in ("n_comm", "n_scan", "n_island"):
            check_integer(self, name, "option")

    def replace(self, **changes: Any) -> TyreHarnessParams:
        return dataclasses.replace(self, **changes)
