"""The package's two failures (one convention, docs/architecture.md "Failures").

- ``ParameterError`` (a ``ValueError``): a value was refused: a parameter, an option, an
  input, a saved state, a call out of order.  Nothing was changed.  The one-line message
  names the value and its valid range.  In an FMU: fmi2Discard for an input or a doStep
  not taken, fmi2Error for a parameter or a call out of order.
- ``SolverFailure`` (a ``FloatingPointError``): the numerical solution failed (its state
  became non-finite) and the solver is marked failed; only a saved state brings it back.
  The co-simulation driver never leaves its solver failed on a doStep it did not take: it
  restores the state before the call and raises ``ParameterError`` (fmi2Discard).

- ``ShootingError`` (a ``RuntimeError``): a periodic orbit was not found (Newton's method
  on the return map did not converge, or the motion to start from decayed); the
  continuation and the fold say so in one line (exit status 1), like a SolverFailure.
- ``RootListError`` (a ``RuntimeError``): the roots of (14) at a point could not all be
  listed (the certified count stands; very small or very large V): one line, exit 1.
- ``SchedulerError`` (a ``RuntimeError``): the Dask scheduler given by its address did
  not answer (``towedwheel.sweep``): one line, exit 1.

Warnings are not failures: they are returned (the driver's ``do_step``) or logged
(fmi2Warning) and the run goes on.
"""

from __future__ import annotations

__all__ = ["ParameterError", "RootListError", "SchedulerError", "ShootingError",
           "SolverFailure", "StepRejected"]


class ParameterError(ValueError):
    """A parameter is missing, misspelled, non-finite or outside its valid range.

    The message always names the parameter and its valid range, on one line.
    """


class SolverFailure(FloatingPointError):
    """The solver's state became non-finite; the solver is failed (``status``)."""


class StepRejected(ValueError):
    """A vehicle's communication step refused (too many sub-steps, a non-finite result);
    the vehicle's state is unchanged (its FMUs answer fmi2Discard)."""


class ShootingError(RuntimeError):
    """Newton's method on the return map did not converge (message says how far)."""


class RootListError(RuntimeError):
    """The roots in a region of (14) could not all be found (the certified count stands):
    the collocation would exceed its largest size, or Newton's method left some unfound.
    The message names the point, the count and why."""


class SchedulerError(RuntimeError):
    """The Dask scheduler of ``--scheduler ADDRESS`` did not answer (message: where)."""
