"""Linear stability analysis of the stationary rolling (section 3 of the paper).

- ``charfun``: the characteristic function D(lambda), eq. (14), and D(0), eq. (15).
- ``roots``: certified root counts (argument principle with certified phase tracking)
  and complete root lists (pseudospectral candidates + Newton on D).
- ``dsubdivision``: Hopf and saddle-node boundaries in (V, L) and (v, l).
- ``charts``: chart data (boundaries + n_unstable in every domain), figure presets.
- ``estimates``: eqs. (16), (17), (23).
"""

from .charfun import D, D0, dD
from .estimates import island_estimate, island_estimate_eq23, vcr_brush
from .roots import (RootOnContourError, RootResult, count_roots_right_of, n_unstable,
                    rightmost, roots_in_region)
from .sweeps import rightmost_along_v

__all__ = ["D", "D0", "dD", "RootOnContourError", "RootResult", "count_roots_right_of",
           "n_unstable", "rightmost", "roots_in_region", "island_estimate",
           "island_estimate_eq23", "vcr_brush", "rightmost_along_v"]
