"""Rightmost root along a line of a rig's parameters (Fig. 8b)."""

from __future__ import annotations

import math

import numpy as np

from ..params import ParameterError, TowedWheelParams, to_dimensionless
from ..numeric import NumOrArray
from .roots import rightmost

__all__ = ["rightmost_along_v"]


def rightmost_along_v(base: TowedWheelParams, v: NumOrArray) -> dict[str, np.ndarray]:
    """Rightmost root against towing speed at the rig's l (Fig. 8b).

    Returns v (m/s), the dimensionless rightmost root (re, im), its dimensional real
    part ``re_per_s`` = Re(lambda) v/(2a) (1/s), its frequency ``f_hz`` and n_unstable.
    """
    if not isinstance(base, TowedWheelParams):
        # rightmost_along_v("x", v) was "str.replace() takes no keyword arguments"
        raise ParameterError(f"base = {base!r:.60} is not a TowedWheelParams: "
                             f"load_params(path) reads a parameter file")
    v = np.atleast_1d(np.asarray(v, dtype=float))
    re_l: list[float] = []
    im_l: list[float] = []
    nu: list[int] = []
    for vi in v:
        res = rightmost(to_dimensionless(base.replace(v=float(vi))))
        r = res.rightmost
        re_l.append(r.real)
        im_l.append(r.imag)
        nu.append(res.n_unstable)
    re, im = np.array(re_l), np.array(im_l)
    scale = v / (2.0 * base.a)
    return {"v": v, "re": re, "im": im, "re_per_s": re * scale,
            "f_hz": im * scale / (2.0 * math.pi), "n_unstable": np.array(nu)}
