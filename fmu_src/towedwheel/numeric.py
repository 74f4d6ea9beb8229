"""Type names of the numerical code, for readers and for mypy (no code runs here).

``NumOrArray``: a number or a numpy array of numbers; the vectorised formulas (the
characteristic function (14), its bounds, eq. (8)'s integrals) take and return either,
real or complex, so it is ``Any`` to the checker and a promise to the reader.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["NumOrArray", "FloatArray", "ComplexArray"]

NumOrArray = Any
FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]
