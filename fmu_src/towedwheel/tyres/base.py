"""The tyre interface of the caster-wheel benchmark (issue 6), after Chrono's ChTire.

A tyre model keeps three things apart:

- *parameters*: the frozen ``TowedWheelParams`` (k, b, a, sigma, F_z, mu_s, mu_d, ...)
  and, for TMeasy, ``TyreModelParams``; all validated in ``towedwheel.params``, mapped
  to the model's own constants once, in the constructor (``docs/tyre_models.md``);
- *state*: the model's internal states, a plain float vector ``z`` owned by the caller
  (the simulator integrates ``zdot``), with ``initial_state()``;
- *contact data*: what the tyre reports besides force and moment (deflections,
  slip, slip power), ``TyreOutputs.contact``.

Kinematic inputs (plain floats, SI units): ``Kinematics``
    u       m/s    forward speed of the wheel centre along the wheel's x axis
    v_y     m/s    lateral velocity of the wheel centre along the wheel's y axis
    r       rad/s  yaw rate of the wheel about the vertical z axis
    psi     rad    heading: angle of the wheel's x axis from the ground X axis (the
                   towing direction)
    y_c     m      lateral ground position Y of the wheel centre
    ydot_c  m/s    its rate dY/dt
Point models (straight tangent, Pacejka relaxation, TMeasy) use u, v_y, r.  The delay
models (von Schlippe, the exact string, the brush) also use psi and y_c: a tread
particle keeps its ground position Y_c + x psi + q while it sticks, so the tyre needs
ground positions to know where the particle touched down 2a/u ago.

Outputs (``TyreOutputs``)
    F_y     N      lateral force of the ground, through the tyre, on the wheel, along y
    M_z     N m    moment of the tyre force about the vertical through the wheel centre

Frames and signs (those of ``towedwheel.params`` and eq. (1) of the paper): x forward
(the king pin A at x = l ahead of the wheel centre, leading edge L at x = +a), y to the
left, z up, psi counter-clockwise.  The deformation q(x) of the tyre centre line is
measured along +y, and the distributed force on the rim is p(x) = k q + b Dq/Dt (the
rim is pulled towards the tread), so F_y = int p dx, M_z = int x p dx.  In steady
cornering at slip angle alpha = -v_y/u > 0 every model gives F_y = C_alpha alpha > 0 and
M_z = -C_M alpha < 0 (the trail), with C_alpha = 2 k (a + sigma)^2 and
C_M = 2 k a (a^2/3 + a sigma + sigma^2), those of the stretched string, evaluated with
the model's own wheel (``Tyre.wheel``): for the brush (sigma = 0) C_alpha = 2 k_b a^2,
the string's only for ``brush_matched`` (k_b = (1 + Sigma)^2 k; docs/tyre_models.md).

The caster wheel (``towedwheel.tyres.caster``) closes the loop:
    u = v cos psi, v_y = -v sin psi - l psidot, r = psidot, y_c = -l sin psi,
    J_A psi'' = -b_t psi' + M_z - l F_y     (the moment about the king pin).

An FMU adapter implements this interface with the same plain-float inputs and outputs
(``docs/tyre_models.md``, section "FMU"): inputs u, v_y, r, psi, y_c, ydot_c; outputs
F_y, M_z; the delay models' history lives inside the FMU.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..params import DimensionlessParams, TowedWheelParams
from .charfun import Characteristic, QuasiPolynomial
from .params import check_tyre_model_inputs

__all__ = ["Kinematics", "TyreOutputs", "Tyre", "KIN_FIELDS", "string_constants",
           "cornering_stiffness", "aligning_stiffness", "pneumatic_trail"]

KIN_FIELDS = ("u", "v_y", "r", "psi", "y_c", "ydot_c")


@dataclass
class Kinematics:
    """Kinematic inputs of a tyre (SI): see the module header."""

    u: float
    v_y: float
    r: float
    psi: float = 0.0
    y_c: float = 0.0
    ydot_c: float = 0.0


@dataclass
class TyreOutputs:
    """Force and moment on the wheel (N, N m) and contact data."""

    F_y: float
    M_z: float
    contact: dict[str, float] = field(default_factory=dict)


def cornering_stiffness(p: TowedWheelParams) -> float:
    """C_alpha = 2 k (a + sigma)^2 (N/rad): steady F_y/alpha of the stretched string."""
    return 2.0 * p.k * (p.a + p.sigma) ** 2


def aligning_stiffness(p: TowedWheelParams) -> float:
    """C_M = 2 k a (a^2/3 + a sigma + sigma^2) (N m/rad): steady -M_z/alpha of the string."""
    a, s = p.a, p.sigma
    return 2.0 * p.k * a * (a * a / 3.0 + a * s + s * s)


def pneumatic_trail(p: TowedWheelParams) -> float:
    """t_p = C_M/C_alpha (m); a/3 for the brush (sigma = 0)."""
    return aligning_stiffness(p) / cornering_stiffness(p)


def string_constants(p: TowedWheelParams) -> dict[str, float]:
    """The mapped constants shared by the reference models (docs/tyre_models.md)."""
    a, s = p.a, p.sigma
    return {
        "C_alpha": cornering_stiffness(p),        # N/rad
        "C_M": aligning_stiffness(p),             # N m/rad
        "t_p": pneumatic_trail(p),                # m
        "c_y": 2.0 * p.k * (a + s),               # N/m, lateral stiffness (uniform q)
        "d_y": 2.0 * p.b * (a + s),               # N s/m, lateral damping
        "sigma_alpha": a + s,                     # m, relaxation length of the point models
        "m_a": a * a / 3.0 + a * s + s * s,       # m^2, moment factor of a straight contact line
    }


class History(Protocol):
    """What a delay model reads of the past (the caster simulation's ``caster._Past``):
    the steps per delay and, ``lags`` steps back, the kinematics and the tyre states
    (with their rates)."""

    steps: int

    def kin(self, lags: np.ndarray) -> dict[str, Any]: ...

    def z(self, lags: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


#: the ``past`` argument of ``Tyre.rates``: the history (delay models), or None
Past = History | None
#: what ``Tyre.rates`` returns: (zdot, the forces and the contact's outputs)
Rates = tuple[np.ndarray, "TyreOutputs"]


class Tyre:
    """Base class of the reference tyre models.

    Subclasses set ``name``, ``n_states``, ``delay`` (``None`` or ``"discrete"`` /
    ``"distributed"``), ``applies_as`` and ``needs_sigma`` (the applicability check of
    the constructor), and implement ``rates`` (simulation) and ``characteristic``
    (linear stability on the caster wheel), or set ``char_parts`` (their module's
    quasi-polynomial p + r e^-lambda at (V, L, Sigma, zeta, B), ``charfun``).
    """

    name: str = "tyre"
    label: str = "tyre"
    n_states: int = 0
    delay: str | None = None          # None: ODE model; otherwise it needs the history
    nonlinear: bool = False           # has a nonlinear force law (amplitude defined)
    applies_as: str = "tyre"          # the model's name in the applicability errors
    needs_sigma: bool = False         # built on the leading-edge relaxation q' = -q/sigma
    # staticmethod (V, L, S, z, B) -> (p, r), or None
    char_parts: Any = None

    def __init__(self, wheel: TowedWheelParams, extra: Any = None) -> None:
        # every model checks the wheel it is given before mapping it (sigma > 0 where
        # needed, v > 0 always): the error names the model
        check_tyre_model_inputs(wheel, self.applies_as, needs_sigma=self.needs_sigma)
        self.wheel = wheel
        self.extra = extra
        self.const = string_constants(wheel)

    # -- simulation ------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        return np.zeros(self.n_states)

    def delay_time(self, v: float) -> float | None:
        """The (largest) delay of the model at towing speed v (s): 2a/v, or None."""
        return 2.0 * self.wheel.a / v if self.delay else None

    def rates(self, t: float, z: np.ndarray, kin: Kinematics, past: Past = None) -> Rates:
        """(zdot, TyreOutputs) at time t; ``past`` gives delayed kinematics (delay models)."""
        raise NotImplementedError

    # -- linear stability on the caster wheel ---------------------------------------
    def characteristic(self, d: DimensionlessParams) -> Characteristic:
        """The characteristic function of the caster wheel with this tyre at ``d``."""
        if self.char_parts is None:
            raise NotImplementedError
        return QuasiPolynomial(*self.char_parts(d.V, d.L, d.Sigma, d.zeta, d.B))
