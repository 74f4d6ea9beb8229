"""The core's Strang splitting switch (tw_set_splitting; issue 25, item 3).

The study (benchmarks/study_splitting.py, docs/nonlinear_model.md "The splitting of the
relaxation") found that the Strang splitting does not pay, so it is a switch of the C core
for that study only, not a solver option; the default stays Lie.  What must hold:

- an invalid value is refused with a message, the default is Lie;
- Strang converges to the same limit as Lie: at point M with sliding, refined in the step
  (dt0/4, dt0/8 at n = 50), the two splittings' amplitudes differ by less than 0.3 % and
  their mean slip powers by less than 0.6 % (measured at n = 150: 0.00 % and 0.004 % at
  dt0/4; the splitting error of either at dt0/4 is 0.36 % / 0.88 %, so these bounds fail
  if the Strang half steps or its relaxation are wrong);
- the energy balance closes as for Lie (residual below 1e-3 of the dissipated energy),
  so the second half step's outputs carry the works of the step's relaxation;
- the sliding fraction output is that of the step's relaxation (not 0).
"""

import ctypes

import numpy as np
import pytest

from towedwheel._native import binding
from towedwheel.nonlinear import make_solver
from towedwheel.nonlinear.options import SolverOptions
from towedwheel.nonlinear.model import OUTPUT_NAMES
from towedwheel.params import load_params
from towedwheel.resources import params_dir

lib = binding.lib
lib.tw_set_splitting.argtypes = [ctypes.c_void_p, ctypes.c_int]
lib.tw_set_splitting.restype = ctypes.c_int
lib.tw_splitting.argtypes = [ctypes.c_void_p]
lib.tw_splitting.restype = ctypes.c_int
lib.tw_message.argtypes = [ctypes.c_void_p]
lib.tw_message.restype = ctypes.c_char_p

M = load_params(params_dir() / "table1_point_M.toml")


def _solver(split, dt=0.0, n=50):
    f = make_solver(M, SolverOptions(n=n, dt=dt), psi0=0.0, psidot0=-2.0)
    assert lib.tw_set_splitting(f.core._h, split) == 0
    return f


def _orbit(split, dt, n=50, t_end=12.0, window=4.0):
    f = _solver(split, dt, n)
    k = int(round(t_end / f.dt))
    rec = f.run(k)
    sel = np.arange(1, k + 1) * f.dt >= t_end - window
    psi = rec[sel, OUTPUT_NAMES.index("psi")]
    return 0.5 * np.ptp(psi), rec[sel, OUTPUT_NAMES.index("P_slip")].mean(), f, rec


def test_switch_refuses_invalid_values_and_defaults_to_lie():
    f = make_solver(M, SolverOptions(n=50))
    assert lib.tw_splitting(f.core._h) == 0
    assert lib.tw_set_splitting(f.core._h, 2) != 0
    assert b"splitting = 2 is not valid" in lib.tw_message(f.core._h)
    assert lib.tw_splitting(f.core._h) == 0


@pytest.mark.parametrize("refine", [4, 8])
def test_strang_converges_to_lie_limit(refine):
    dt0 = make_solver(M, SolverOptions(n=50)).dt
    a_l, p_l, _, _ = _orbit(0, dt0 / refine)
    a_s, p_s, f, rec = _orbit(1, dt0 / refine)
    assert abs(a_s - a_l) < 3e-3 * a_l
    assert abs(p_s - p_l) < 6e-3 * p_l
    e = f.energy()
    dissipated = e["W_visc"] + e["W_slip"]
    assert abs(e["residual"]) < 1e-3 * dissipated
    # sliding reported in the outputs, with a slip power where it slides
    sf = rec[:, OUTPUT_NAMES.index("slide_frac")]
    assert sf.max() > 0.1
    assert np.all(rec[sf > 0, OUTPUT_NAMES.index("P_slip")] >= 0.0)


def test_strang_sliding_fraction_is_the_share_of_the_sliding_nodes():
    """Under Strang the sliding fraction of a step is that of the step's relaxation: the
    patch share (trapezoidal weights, as docs/nonlinear_model.md) of the nodes whose
    sliding flag is set, whichever the direction (S = +1 or -1), recomputed from the
    flags after each step; 1e-14: the same sum of the weights in another order."""
    f = _solver(1)
    x = f.mesh.x
    got, want, signs = [], [], set()
    for _ in range(int(0.6 / f.dt)):      # a period of the caster at f_n = 2 Hz
        f.step(M.v, 0.0, 0.0, 0.0)
        S = np.array(f.w_S, float)
        signs |= set(np.sign(S[S != 0.0]).tolist())
        got.append(f.out[OUTPUT_NAMES.index("slide_frac")])
        want.append(np.trapezoid((S != 0.0).astype(float), x) / (2.0 * M.a))
    assert signs == {-1.0, 1.0} and max(want) > 0.1           # it slid both ways
    assert np.allclose(got, want, rtol=0.0, atol=1e-14)
