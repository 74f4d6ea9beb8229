"""towedwheel: the towed wheel with the exact stretched-string (delayed) tyre model.

Rooms, with one-way doors (each imports only from those above it):

- ``towedwheel.params``: dimensional and dimensionless parameters, conversions, files;
  the one place where parameters are validated.
- ``towedwheel.linear``: the characteristic function (14), certified roots, D-subdivision
  stability charts, asymptotes and the estimates (16), (17), (23).
- ``towedwheel.plotting``: the paper's charts.
- ``towedwheel.cli``: the command line on top.
"""

from .params import (DimensionlessParams, ParameterError, TowedWheelParams,
                     from_dimensionless, load_params, to_dimensionless)

__version__ = "0.1.0"

__all__ = ["DimensionlessParams", "ParameterError", "TowedWheelParams",
           "from_dimensionless", "load_params", "to_dimensionless", "__version__"]
