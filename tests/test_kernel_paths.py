"""The fast step's vectorised paths change no bit (issue 25, item 2).

The transport's interior nodes (``transport_interior``: contiguous stencil loads selected
per node, ``transport_gather`` when the offsets spread, the fix-ups through
``transport_node``) and the relaxation's fused detection (``detect_interior``) are
written to perform the operations of the general per-node code in the same order.  Here
the core built as shipped (x86-64 dispatch, vectorised) and the core built with
``-DTW_REFERENCE_PATHS`` (every node on the general path, no vector loop) run the same
cases through the C harness ``tests/c/kernel_paths.c``.  The reference build is also
plain C (``-DTW_NO_VEC -DTW_NO_CLONES``): the sums over the nodes in four lanes
(``TW_LANES``, tw_internal.h), written with GCC's vector extension in the shipped build and
as plain loops in the other, must agree too.  Every step's outputs, the final
state and the works must be equal byte for byte (tolerance 0: the same IEEE operations,
no FMA in either build).

The cases reach each path: point M with the kinetic and the paper's rule, and without
sliding over 30 s (the swing grows); without sliding after a kick of -20 rad/s (the
departure offsets spread over more than two nodes: the gather path, about 400 of its
15000 steps, and the fix-ups; the growing swing of 30 s no longer reaches it, measured
when the mutation c_gather_stencil survived); a Courant number of 2.5; the rig; the castor;
a hitch with a lateral velocity and acceleration (the caster turned, q psidot large);
the coarsest mesh (n = 10, the scalar path for most nodes).
"""

import shutil
import subprocess
from pathlib import Path

import pytest

from _tools import require
from towedwheel.fmu_build import native as builder
from towedwheel.params import load_params

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / "scenarios" / "params"
FIELDS = ("l", "sigma", "a", "J_A", "k", "b", "b_t", "F_z", "mu_s", "mu_d", "m", "l_c")

# name: (parameter file, v override, n, sliding (0 off, 1 paper, 2 kinetic), cfl,
#        psidot0, t_end, v_hitch_y, a_hitch_x, a_hitch_y)
CASES = {
    "M_kinetic": ("table1_point_M.toml", None, 150, 2, 1.0, -2.0, 20.0, 0.0, 0.0, 0.0),
    "M_paper_n50": ("table1_point_M.toml", None, 50, 1, 1.0, -2.0, 20.0, 0.0, 0.0, 0.0),
    "M_no_sliding_growing": ("table1_point_M.toml", None, 150, 0, 1.0, -2.0, 30.0, 0.0,
                             0.0, 0.0),
    "M_no_sliding_kick20": ("table1_point_M.toml", None, 150, 0, 1.0, -20.0, 5.0, 0.0,
                            0.0, 0.0),
    "M_courant_2.5": ("table1_point_M.toml", None, 150, 2, 2.5, -2.0, 10.0, 0.0, 0.0, 0.0),
    "M_n10": ("table1_point_M.toml", None, 10, 2, 1.0, -2.0, 10.0, 0.0, 0.0, 0.0),
    "M_lateral_hitch": ("table1_point_M.toml", None, 150, 2, 1.0, 0.0, 5.0, 0.05, 0.0, 0.2),
    "rig_0.6": ("table2_rig.toml", 0.6, 150, 2, 1.0, -0.5, 10.0, 0.0, 0.0, 0.0),
    "castor": ("wheelchair_castor_2ms.toml", None, 150, 2, 1.0, -5.0, 1.0, 0.0, 0.0, 0.0),
}


@pytest.fixture(scope="module")
def harnesses(tmp_path_factory):
    gcc = shutil.which("gcc")
    require(gcc, "gcc (the two builds of the core)")
    out = tmp_path_factory.mktemp("kernel_paths")
    exes = {}
    for tag, extra in (("shipped", []),
                       ("reference", ["-DTW_REFERENCE_PATHS", "-DTW_NO_VEC", "-DTW_NO_CLONES"])):
        exe = out / f"kernel_paths_{tag}"
        flags = [f for f in builder.NATIVE_CFLAGS if f != "-fPIC"]
        r = subprocess.run([gcc, *flags, *extra, "-I", str(builder.NATIVE),
                            str(ROOT / "tests" / "c" / "kernel_paths.c"),
                            *[str(builder.NATIVE / f) for f in builder.CORE_SOURCES], "-lm", "-o",
                            str(exe)],
                           capture_output=True, text=True)
        assert r.returncode == 0 and not r.stderr.strip(), r.stderr   # warning-free
        exes[tag] = exe
    return exes


def _run(exe, case):
    f, v, n, sliding, cfl, psidot0, t_end, vy, ax, ay = case
    p = load_params(PARAMS / f)
    if v is not None:
        p = p.replace(v=v)
    args = [repr(float(getattr(p, k))) for k in FIELDS]
    args += [str(n), str(sliding), repr(cfl), repr(psidot0), repr(t_end), repr(p.v),
             repr(vy), repr(ax), repr(ay)]
    r = subprocess.run([str(exe), *args], capture_output=True, timeout=300)
    assert r.returncode == 0, r.stderr.decode()
    return r.stdout


@pytest.mark.parametrize("name", list(CASES))
def test_vectorised_paths_bitwise_equal_to_general_path(harnesses, name):
    a = _run(harnesses["shipped"], CASES[name])
    b = _run(harnesses["reference"], CASES[name])
    # at least the final state and a few hundred steps of outputs were written
    assert len(a) > 8 * 17 * 200
    assert a == b


def test_near_sincos_is_libm_to_rounding():
    """The step's sin and cos near psi (the series of a small increment d and the angle
    sum, ``near_sincos``; libm beyond |d| = 0.05) against libm's of psi + d.  Tolerance
    2e-16 plus the rounding of the argument psi + d (half an ulp of it times the
    derivative, at most 1): the series is truncated below 1e-22; a term less in it is an
    error of about 3e-9 at |d| = 0.05, a wrong sign in the angle sum one of order d."""
    import ctypes
    import math

    import numpy as np

    from towedwheel._native import binding

    f = binding.lib.tw_near_sincos
    f.restype = None
    f.argtypes = [ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_double),
                  ctypes.POINTER(ctypes.c_double)]
    s, c = ctypes.c_double(), ctypes.c_double()
    worst = 0.0
    for psi in np.linspace(-3.2, 3.2, 41):
        for d in np.concatenate([np.linspace(-0.05, 0.05, 41), [-0.3, -0.0501, 0.0501, 0.7]]):
            f(float(psi), float(d), ctypes.byref(s), ctypes.byref(c))
            arg = float(psi) + float(d)
            tol = 2e-16 + 0.5 * math.ulp(arg)
            err = max(abs(s.value - math.sin(arg)), abs(c.value - math.cos(arg)))
            worst = max(worst, err / tol)
    assert worst <= 1.0, worst
