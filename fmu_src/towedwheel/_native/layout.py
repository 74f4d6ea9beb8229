"""Layout of the C core's state array and its status codes (must match twcore.h; the
binding checks the state size against the library when it creates an instance)."""

NOUT, NE, NPROF = 17, 6, 11          # outputs, energies, profile points
IPSIREL = NOUT + NE + NPROF          # psi_rel in the driver outputs
NY = IPSIREL + 1                     # driver outputs (cosim.ALL_NAMES)
NSNAP = 1 + NY                       # snapshot: t and the NY values
(ST_TBASE, ST_I, ST_DT, ST_NSTEPS, ST_STATUS, ST_E0, ST_TCOMM, ST_CFL, ST_DTMAX, ST_VDT,
 ST_HDIR, ST_DIFF, ST_VPX, ST_VPY, ST_TPREV, ST_AEX, ST_AEY, ST_WARNED, ST_ACC) = range(19)
ST_OUT = ST_ACC + 5
ST_SPREV = ST_OUT + NOUT
ST_SCURR = ST_SPREV + NSNAP
ST_YOUT = ST_SCURR + NSNAP
ST_Y = ST_YOUT + NY                  # psi, psidot, q[0..n-1], then the sliding flags S
# then the run's statistics (T, max|psi|, int psi^2, max|F_y|, int F_y^2): a core's own
# state; an instance then holds the error estimator's control block and its companion's
NSTAT, NCTRL, COMP_MIN_N = 6, 6, 21
EST_SETTLE = 10.0      # twcore.h TW_EST_SETTLE: natural periods before the estimate is judged


def base_size(n: int) -> int:
    return ST_Y + 2 * n + 2 + NSTAT


def comp_n(n: int) -> int:
    """The companion's mesh (twcore.h TW_COMP_N): every other node; 0 below 21 nodes."""
    return (n - 1) // 2 + 1 if n >= COMP_MIN_N else 0


def state_size(n: int) -> int:
    """twcore.h TW_STATE_SIZE(n)."""
    return base_size(n) + NCTRL + (base_size(comp_n(n)) if comp_n(n) else 0)
OK, DISCARD, ERROR, WARNING = 0, 1, 2, 3   # TW_OK, TW_DISCARD, TW_ERROR, TW_WARNING
# the step rule's constants (twcore.h)
STEPS_PER_PERIOD, STAB_SAFETY, V_COURANT, COURANT_GROWTH, MAX_STEPS_PER_S = 120.0, 0.5, 3.0, 4.0, 1e6
MAX_STEPS_PER_DOSTEP = 1e9   # twcore.h TW_MAX_STEPS_PER_DOSTEP
