"""Time stepping of the nonlinear model: one interface, two schemes.

The interface follows the template of ``scipy.integrate.OdeSolver``: the public
``step()`` owns the status (``'running'``, ``'finished'``, ``'failed'``) and the
counters, and each scheme implements ``_step_impl``.  Time is always
``t = t_base + i * dt`` with an integer step counter ``i`` (no accumulated round-off).

Schemes (coefficients are class attributes):

``ReferenceScheme`` -- the paper's method (section 4): SSP-RK3 in time, method of lines
    with 2nd-order upwind differences in x (upwinding follows the sign of xdot, eq. (3)),
    dt = 2a/(20 v (n-1)), and after every step the explicit relaxation of eq. (20) with
    psi, psidot frozen and steps 1000 times smaller (capped by the explicit stability
    limit) until every point sticks again.
``FastScheme`` (default) -- semi-Lagrangian transport of the deformation along the exact
    characteristics of (2)-(3) (the memory is a delay: Courant number 1 w.r.t. v by
    default), cubic interpolation, tails (5) beyond the edges; a Hermite
    predictor-corrector for psi, psidot; and the sliding relaxation solved directly to
    its fast equilibrium (one tridiagonal solve per growth of the sliding set).

Inputs (v, w, wdot, vdot) are the hitch (king pin) velocity along the ground X and Y
axes and its acceleration along Y and X (the FMU's v_hitch_x, v_hitch_y, a_hitch_y,
a_hitch_x; any heading, any sign; vdot = 0 by default).  They are validated by
``options.check_inputs`` at every step and held constant over the step.

The mesh (``options.n = 0``) and the step (``options.dt = 0``) are the mesh-and-step
rule's for the accuracy asked for (twcore.h ``tw_rule_n``; docs/nonlinear_model.md).  The step
follows the speed: a step at another hitch speed |V| re-chooses dt and restarts the
grid there (t_base = t, i = 0); a step set by ``options.dt`` stays fixed.
"""

from __future__ import annotations

from typing import Any

from ..params import TowedWheelParams
from .base import NonlinearSolver
from .fast import FastScheme
from .options import SolverOptions
from .reference import ReferenceScheme

__all__ = ["SCHEME_CLASSES", "make_solver"]

SCHEME_CLASSES: dict[str, type[NonlinearSolver]] = {"fast": FastScheme, "reference": ReferenceScheme}


def make_solver(params: TowedWheelParams, options: SolverOptions | None = None,
                **kwargs: Any) -> NonlinearSolver:
    """The solver of ``options.scheme`` (default 'fast')."""
    options = options or SolverOptions()
    return SCHEME_CLASSES[options.scheme](params, options, **kwargs)
