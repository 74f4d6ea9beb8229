"""towedwheel: the towed wheel with the exact stretched-string (delayed) tyre model.

Five rooms with one-way doors, lowest first; a module imports only from its own room or
the rooms below it (docs/architecture.md; tests/test_import_graph.py keeps it so):

1. ground: ``params`` (the physical parameters, eqs. (8)-(10), the file loader),
   ``fields`` (declared, validated settings), ``errors`` (ParameterError,
   SolverFailure), ``resources`` (files in the tree or the wheel), ``ssv``, executors;
2. models: ``linear`` (eq. (14), certified roots, D-subdivision charts), ``nonlinear``
   (the solver with partial sliding, periodic orbits, folds), ``_native`` (the C core's
   binding), ``tyres``, ``vehicle``, ``plotting``;
3. co-simulation and FMUs: ``cosim`` (the doStep driver), ``fmu_interface``,
   ``fmu_build`` (the FMU builder), ``importer``, ``system``, ``master``;
4. scenarios and studies: ``scenarios`` (the paper's runs through the FMUs), the tyre
   benchmark;
5. the command line: ``cli`` and the commands' own ``cli`` modules.
"""

from .errors import SolverFailure
from .params import (DimensionlessParams, ParameterError, TowedWheelParams,
                     from_dimensionless, load_params, to_dimensionless)

__version__ = "0.1.0"

__all__ = ["DimensionlessParams", "ParameterError", "TowedWheelParams",
           "from_dimensionless", "load_params", "to_dimensionless", "SolverFailure",
           "__version__"]
