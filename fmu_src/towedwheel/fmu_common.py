"""What the FMU slaves share: a pythonfmu variable from a table entry (``FmuVar``).

Imported only by the slaves (``fmu_src/TowedWheel.py``, ``fmu_src/TyreModels.py``), so
the package itself does not need pythonfmu.
"""

from __future__ import annotations

from pythonfmu.enums import Fmi2Causality, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

__all__ = ["scalar_variable"]

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUS = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter,
         "output": Fmi2Causality.output}
_VARI = {"continuous": Fmi2Variability.continuous, "fixed": Fmi2Variability.fixed,
         "tunable": Fmi2Variability.tunable, "discrete": Fmi2Variability.discrete}


def scalar_variable(var, getter=None):
    """The pythonfmu ScalarVariable of ``var`` (outputs get no variability attribute)."""
    kw = dict(causality=_CAUS[var.causality], description=var.description)
    if var.causality != "output":
        kw["variability"] = _VARI[var.variability]
    if getter is not None:
        kw["getter"] = getter
    return _TYPES[var.type](var.name, **kw)
