/* twcore: the compiled core of towedwheel's `fast` scheme and its communication-point
 * driver (C99, no globals, no allocation after tw_core_create, no Python).
 *
 * References: the paper "Micro-shimmy of towed structures in experimentally uncharted
 * unstable parameter domain", eqs. (1)-(3), the tails (5), (18)-(22); the derivations the
 * paper leaves out are in docs/nonlinear_model.md; the equations of this file and its
 * structure in fmu_src/native/README.md.
 *
 * One instance (tw_core) keeps apart
 *   - parameters (m_par): packed physical parameters, mesh, friction distributions;
 *   - state (m_states): one flat double array `st` (layout below), so that get/set and
 *     serialisation of the state are plain copies and the Python binding can view it;
 *   - work arrays (m_data): scratch of the transport and the relaxation; the cache of
 *     the right-hand side at the current state (derived data: invalidated on set).
 * Time is t = t_base + i dt with an integer step counter i.
 *
 * Inputs of every step function, held over a step (ground frame X, Y; any heading, any
 * sign), with the FMU's names and in its order: v_hitch_x, v_hitch_y the hitch (king
 * pin) velocity, a_hitch_x, a_hitch_y its acceleration.  They must be a consistent pair
 * (a = dV/dt): the acceleration enters only through the inertia moment
 * m l_c (a_y cos psi - a_x sin psi), the velocity only through the string kinematics.
 */
#ifndef TWCORE_H
#define TWCORE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define TW_API __declspec(dllexport)
#else
#define TW_API __attribute__((visibility("default")))
#endif

#define TW_NOUT 17   /* outputs per step, order of towedwheel.nonlinear.model.OUTPUT_NAMES */
#define TW_NE 6      /* W_tow, W_visc, W_slip, W_edge, W_string, E */
#define TW_NPROF 11  /* q at x = xi a, xi = -1, -0.8, ..., 1 */
#define TW_IPSIREL (TW_NOUT + TW_NE + TW_NPROF) /* psi_rel in the driver outputs */
#define TW_NY (TW_IPSIREL + 1)              /* driver outputs (cosim.ALL_NAMES) */
#define TW_NSNAP (1 + TW_NY)                /* snapshot: t, then the TW_NY values */

/* indices in the packed parameter array par[] (same order as model.Mesh.par) */
enum { TW_L, TW_SIG, TW_A, TW_J, TW_K, TW_B, TW_BT, TW_M, TW_LC, TW_H, TW_NPAR };

/* physical parameters as given (SI), order of TowedWheelParams without v */
typedef struct {
    double l, sigma, a, J_A, k, b, b_t, F_z, mu_s, mu_d, m, l_c;
} tw_params;

/* layout of the state array st[] (doubles) */
enum {
    TW_ST_TBASE = 0,   /* t_base, s */
    TW_ST_I,           /* step counter i (exact integer in a double) */
    TW_ST_DT,          /* grid step dt, s */
    TW_ST_NSTEPS,      /* steps taken since the start */
    TW_ST_STATUS,      /* 0 running, 1 failed (non-finite) */
    TW_ST_E0,          /* stored energy at the start, J */
    TW_ST_TCOMM,       /* driver: communication time, s */
    TW_ST_CFL,         /* step rule: Courant number of dt = min(cfl h/v, dt_max); 0: fixed */
    TW_ST_DTMAX,       /* step rule: dt_max, s */
    TW_ST_VDT,         /* the hitch speed |V| the current dt was chosen for, m/s */
    TW_ST_HDIR,        /* driver: direction of the hitch velocity for psi_rel, rad (the
                        * last defined one at standstill; 0, ground X, before any motion) */
    TW_ST_DIFF,        /* driver: 0 accelerations as given; 1 differentiate the velocity
                        * (no sample yet), 2 (the previous sample below is held) */
    TW_ST_VPX,         /* driver: previous step's hitch velocity X, Y (m/s) and start */
    TW_ST_VPY,         /*   time (s), for the difference quotient of TW_ST_DIFF, and */
    TW_ST_TPREV,       /*   the last estimate of the acceleration X, Y (m/s^2) */
    TW_ST_AEX,
    TW_ST_AEY,
    TW_ST_WARNED,      /* driver: 1 once the energy residual exceeded its tolerance (the
                        * warning is logged once) */
    TW_ST_ACC,         /* 5 accumulated works: W_tow, W_visc, W_slip, W_edge, W_string */
    TW_ST_OUT = TW_ST_ACC + 5,          /* TW_NOUT outputs of the last step */
    TW_ST_SPREV = TW_ST_OUT + TW_NOUT,  /* driver: snapshot at the grid point before */
    TW_ST_SCURR = TW_ST_SPREV + TW_NSNAP, /* driver: snapshot at the current grid point */
    TW_ST_YOUT = TW_ST_SCURR + TW_NSNAP,  /* driver: outputs at the communication time */
    TW_ST_Y = TW_ST_YOUT + TW_NY,         /* psi, psidot, q[0..n-1] */
    /* then the sliding flags S[0..n-1] (0 sticking; 1 sliding, or under the kinetic
     * rule the sliding direction +-1), then the run's statistics (TW_NSTAT, below): a
     * core's own state, TW_BASE_SIZE(n); an instance then holds the error estimator's
     * control block (TW_NCTRL) and the companion core's own state: TW_STATE_SIZE(n) */
};
/* the run's statistics of a core (after S), read by the error estimator: elapsed time
 * (s), max |psi| (rad), int psi^2 dt (rad^2 s), max |F_y| (N), int F_y^2 dt (N^2 s) */
/* TW_STAT_WSE: the slip work of the steps in which only the edge nodes slid (the
 * relaxation moved no interior node): the sliding zones at R and L narrower than a mesh
 * cell, whose slip the mesh does not resolve (twcore.c slip_unresolved) */
enum { TW_STAT_T = 0, TW_STAT_PSIMAX, TW_STAT_PSI2, TW_STAT_FMAX, TW_STAT_F2, TW_STAT_WSE,
       TW_NSTAT };
#define TW_BASE_SIZE(n) ((size_t)TW_ST_Y + 2 * (size_t)(n) + 2 + TW_NSTAT)
/* the estimator's control block (after the instance's own state): the accuracy asked
 * for, the estimator on (1) or off (0), its warning given (1), the mesh chosen by the
 * rule (1) or set by hand (0), the slowest hitch speed the mesh was chosen for (m/s),
 * the speed-range warning given (1) */
enum { TW_CT_ACC = 0, TW_CT_ON, TW_CT_WARNED, TW_CT_AUTO, TW_CT_VMESH, TW_CT_RWARNED,
       TW_NCTRL };
/* The companion of the error estimator (docs/nonlinear_model.md, "The error estimate"):
 * the same model on the mesh (n - 1)/2 + 1 (every other node for odd n) with twice the
 * step, advanced beside the run; none below TW_COMP_MIN_N nodes */
#define TW_COMP_MIN_N 21
/* the estimate's factor on the patch transit's share of the step error (twcore.c
 * est_low_order): that share's order may be as low as log2(3/2) */
#define TW_EST_LOW_ORDER 2.0
/* the estimate is judged (the warning) once the run has lasted this many natural periods */
#define TW_EST_SETTLE 10.0
#define TW_COMP_N(n) ((n) >= TW_COMP_MIN_N ? ((n) - 1) / 2 + 1 : 0)
#define TW_STATE_SIZE(n) (TW_BASE_SIZE(n) + TW_NCTRL \
                          + (TW_COMP_N(n) ? TW_BASE_SIZE(TW_COMP_N(n)) : 0))
/* Version of the layout above: a serialised FMU state records it and refuses a state of
 * another layout.  Bump it with every change of the layout (a field added, moved or
 * given another meaning), together with TW_STATE_SIZE and tw_check_state. */
#define TW_STATE_LAYOUT 4   /* 1: as of issue 21's start; 2: TW_ST_WARNED (the accuracy
                             * monitor, issue 18); 3: the run's statistics, the error
                             * estimator's control block and companion (issue 25); 4:
                             * TW_STAT_WSE (the edge-only slip, twenty-third session) */

/* statuses: TW_WARNING is a completed step whose result is less accurate than asked
 * (the driver's energy monitor) */
enum { TW_OK = 0, TW_DISCARD = 1, TW_ERROR = 2, TW_WARNING = 3 };

/* The step rule of the fast scheme (derivation: docs/nonlinear_model.md, "The step rule"):
 * dt = min(dt_max, T_n / TW_STEPS_PER_PERIOD, TW_STAB_SAFETY dt_stab, cfl g(V) h/v),
 * g(V) = min(max(1, V/TW_V_COURANT), TW_COURANT_GROWTH), with T_n = 2 pi/omega_n (eq. (8)),
 * dt_stab the stability bound of the rigid-body step (tw_stable_dt), V = v/(2 a omega_n)
 * (eq. (10)); every setting whose rule would need more than TW_MAX_STEPS_PER_S internal
 * steps per simulated second is refused. */
#define TW_STEPS_PER_PERIOD 120.0
#define TW_STAB_SAFETY 0.5
/* The mesh-and-step rule of the accuracy asked for, acc (issue 25; derivation and the
 * evidence tables: docs/nonlinear_model.md, "The mesh-and-step rule"): the step also
 * obeys dt <= T_n acc / TW_ACC_PERIOD (the sliding relaxation's splitting is first order
 * in dt against the caster's period) and dt <= TW_ACC_TRANSIT acc 2a/v (first order in the
 * fraction of the patch a particle crosses in a step, which limits at V >> 1); the mesh
 * (n = 0: chosen) has n - 1 = TW_ACC_MESH (0.02/min(acc, 0.02)) clamp(2/V, 1, 2)
 * intervals (never coarser than at the default accuracy: the error estimate is validated
 * there), at least TW_ACC_COURANT min(1, V/4)/theta (theta = v dt/(2a)), odd n, in
 * [49, 2001].  The
 * default accuracy TW_ACC_DEFAULT: amplitude and mean slip power within 2 %. */
#define TW_ACC_DEFAULT 0.02
#define TW_ACC_PERIOD 30.0
#define TW_ACC_TRANSIT 2.0
#define TW_ACC_MESH 48.0
#define TW_ACC_COURANT 1.0
#define TW_RULE_N_MAX 2001
#define TW_V_COURANT 3.0
#define TW_COURANT_GROWTH 4.0
#define TW_MAX_STEPS_PER_S 1e6
/* The most internal steps of one doStep (about half an hour of work at 2 us a step): a
 * longer communication step is fmi2Discard, the state unchanged (h = 1e300 at point M
 * asked for 3e303 steps and never returned). */
#define TW_MAX_STEPS_PER_DOSTEP 1e9
/* accuracy monitor: the residual is measured against the dissipated energy, but not
 * against less than this fraction of the tyre's energy at its friction limit,
 * (mu_s F_z)^2 / (2 c_y), c_y = 2 k (a + sigma): early in a run, when next to nothing is
 * dissipated yet, a residual of 1e-11 J must not count as an inaccurate run */
#define TW_MONITOR_FLOOR 1e-2

typedef struct tw_core tw_core;

/* tw_core_create's sliding argument: no sliding, the paper's rule (every node starts a
 * step sticking and must exceed p_cr), the kinetic rule (a node that slid in the step
 * before keeps sliding against p_d while pushed the same way; docs/nonlinear_model.md) */
enum { TW_SLIDING_OFF = 0, TW_SLIDING_PAPER = 1, TW_SLIDING_KINETIC = 2 };

/* The rule's mesh for the accuracy acc at the hitch speed `speed` (m/s; the slowest of
 * the speed range the mesh must serve): odd n in [TW_COMP_MIN_N, TW_RULE_N_MAX] (see the
 * constants above); 0 if the parameters give no finite omega_n (eq. (8)). */
TW_API int tw_rule_n(const tw_params *p, double speed, double acc);
/* Eq. (8)'s S = a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma) (m^3): omega_n^2 =
 * (2k/J_A) S, eq. (9)'s damping rate (2 b S + b_t)/J_A; the same value as
 * towedwheel.params' helper (tests/test_eq8.py). */
TW_API double tw_eq8_S(const tw_params *p);
/* Validated creation: NULL and a message in err (if given) on bad parameters. */
TW_API tw_core *tw_core_create(const tw_params *p, int n, int sliding, char *err,
                               size_t errlen);
TW_API void tw_core_free(tw_core *c);
/* The hitch speed |V| = hypot(v_x, v_y) that chooses the grid step (every caller, the
 * Python solver included, takes it from here: one rounding) */
TW_API double tw_speed(double v_hitch_x, double v_hitch_y);
/* psi_rel at standstill: below this hitch speed (m/s) the direction of motion is held
 * (1 cm/s: above the sway a stopped vehicle keeps from the caster's decaying standstill
 * oscillation, 2.3 mm/s in vehicle_turn; docs/vehicle_cosim.md) */
#define TW_V_HOLD 1e-2
TW_API double tw_v_hold(void);
TW_API double tw_monitor_floor(void);
/* Physical parameters and n, sliding valid for the solver? TW_OK or TW_ERROR + message */
TW_API int tw_check_params(const tw_params *p, int n, char *err, size_t errlen);
/* Inputs valid? TW_OK or TW_DISCARD with a message naming the input and its range. */
TW_API int tw_check_inputs(double v_hitch_x, double v_hitch_y, double a_hitch_x,
                           double a_hitch_y, char *err, size_t errlen);

/* (Re)start: psi, psidot, q (NULL: zero), t0, dt; initial outputs and driver snapshots.*/
TW_API int tw_core_start(tw_core *c, double t0, double psi0, double psidot0,
                         const double *q0, double v_hitch_x, double v_hitch_y,
                         double a_hitch_x, double a_hitch_y, double dt);
/* Default step of the fast scheme at the hitch speed `speed` (the step rule above;
 * without the transport term at standstill). */
TW_API double tw_default_dt(const tw_core *c, double speed, double cfl, double dt_max);
/* The largest step for which the fast scheme's rigid-body step is stable on the
 * caster's oscillator psi'' = -omega^2 psi - c psi' (omega = omega_n of eq. (8), c =
 * 2 zeta omega_n of eq. (9)): bisection on the spectral radius of its exact 2x2
 * amplification matrix (tw_rule.c step_radius; omega dt -> 2 without damping, c dt -> 2
 * when the damping dominates). */
TW_API double tw_stable_dt(double omega_n, double damping_rate);
/* The time scales of the instance: omega_n (rad/s, eq. (8)), the damping rate
 * 2 zeta omega_n (1/s, eq. (9)), dt_stab (s, tw_stable_dt). */
TW_API void tw_time_scales(const tw_core *c, double *omega_n, double *damping_rate,
                           double *dt_stab);
/* Is the step setting stable and its work bounded at the hitch speed `speed`?  dt_fixed
 * > 0: that step (unstable above dt_stab); 0: the step rule with cfl, dt_max.  TW_OK, or
 * TW_ERROR with a message naming the parameters (dt; cfl and n; or those of omega_n and
 * the damping) and the bound TW_MAX_STEPS_PER_S. */
TW_API int tw_check_step(const tw_core *c, double speed, double dt_fixed, double cfl,
                         double dt_max, char *err, size_t errlen);
/* The driver's accuracy monitor: a doStep whose energy residual exceeds tol times the
 * dissipated energy answers TW_WARNING once (tol = 0: never). */
TW_API void tw_set_energy_tolerance(tw_core *c, double tol);
/* The accuracy asked for (relative, > 0; the step rule and the error estimator read it)
 * and the error estimator on or off; auto_mesh: the mesh was chosen by tw_rule_n for the
 * slowest speed v_mesh (the driver warns once when the hitch is slower than that).  Call
 * before tw_core_start.  TW_ERROR with a message on a bad value.  A mesh below
 * TW_COMP_MIN_N nodes has no companion: the estimator stays off (estimate -1). */
TW_API int tw_set_accuracy(tw_core *c, double acc, int estimate, int auto_mesh,
                           double v_mesh);
/* The error estimate of the run so far (the companion against the run, first order in
 * the mesh and step refined together): e[0] psi (its largest |psi| and its rms), e[1]
 * the lateral force F_y (largest and rms), e[2] the mean slip power, each relative;
 * returns their largest, or -1 without an estimator (off, or no companion). */
TW_API double tw_error_estimate(const tw_core *c, double *e);
/* The share of the run's mean slip power from the steps in which only the edge nodes
 * slid (against at least 5 % of the mean dissipated power): the slip the mesh does not
 * resolve.  tw_error_estimate's slip-power estimate is at least this share. */
TW_API double tw_slip_unresolved(const tw_core *c);
/* |E - E0 - (W_tow - W_visc - W_slip - W_edge - W_string)| at the current grid point (J);
 * *dissipated = W_visc + W_slip (J), *scale = the energy in play (J) */
TW_API double tw_energy_error(const tw_core *c, double *dissipated, double *scale);
/* The same at the driver's communication time (the interpolated energies), relative to
 * the dissipated energy: the FMUs' output energy_residual (0 while nothing is dissipated) */
TW_API double tw_driver_energy_residual(const tw_core *c);
/* The step follows the speed: with cfl > 0, whenever a grid step is taken at a speed v
 * other than the one dt was chosen for, dt = tw_default_dt(v, cfl, dt_max) and the time
 * grid restarts at the current time (t_base = t, i = 0).  cfl = 0 (the state after
 * tw_core_start): dt stays fixed.  TW_ERROR on cfl < 0 or dt_max <= 0 (message). */
TW_API int tw_set_step_rule(tw_core *c, double cfl, double dt_max);
/* Apply the rule for speed v now; returns 1 if dt changed (grid restarted), else 0. */
TW_API int tw_follow_speed(tw_core *c, double speed);

/* The splitting of the relaxation against the transport and rigid-body step:
 * TW_SPLIT_LIE (the default: relaxation after the step) or TW_SPLIT_STRANG (half step,
 * relaxation, half step).  A solver option, not part of the state; TW_ERROR (message) on
 * another value. */
#define TW_SPLIT_LIE 0
#define TW_SPLIT_STRANG 1
TW_API int tw_set_splitting(tw_core *c, int splitting);
TW_API int tw_splitting(const tw_core *c);
/* One fast step of size dt with inputs held; returns the relaxation solves. Does not
 * touch the step counter (the caller's bookkeeping, see tw_grid_step). */
TW_API int tw_step_impl(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                        double a_hitch_y, double dt);
/* One grid step (dt from the state), counters, finiteness: TW_OK or TW_ERROR. */
TW_API int tw_grid_step(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                        double a_hitch_y);
/* nsteps grid steps, every k-th output row into rec (row-major, TW_NOUT columns);
 * returns the steps done, negated (-(s+1)) at a non-finite state; *nrel += solves. */
TW_API long tw_run(tw_core *c, long nsteps, long every, double *rec, double v_hitch_x,
                   double v_hitch_y, double a_hitch_x, double a_hitch_y, long *nrel);

/* Driver (cosim.CoSimDriver): doStep(t, h) with inputs held over [t, t + h). */
TW_API void tw_driver_reset(tw_core *c, double t_comm);
/* on != 0: the driver ignores the acceleration inputs and uses the difference quotient
 * of the held velocities of consecutive doSteps, (V_k - V_{k-1}) / (t_k - t_{k-1}) (0 at
 * the first step).  For masters that send no acceleration; it lags by about one
 * communication step (docs/planar_hitch.md). */
TW_API void tw_driver_differentiate(tw_core *c, int on);
TW_API int tw_driver_do_step(tw_core *c, double t, double h, double v_hitch_x, double v_hitch_y,
                             double a_hitch_x, double a_hitch_y);
TW_API const char *tw_message(const tw_core *c);

/* views */
TW_API int tw_n(const tw_core *c);
TW_API double *tw_state(tw_core *c);         /* the state array */
TW_API size_t tw_state_size(const tw_core *c); /* its length (doubles) */
TW_API double *tw_cache(tw_core *c);         /* 11 doubles, cache[0] = 0: invalid */
TW_API double tw_stored_energy(const tw_core *c);
/* the steps whose sliding relaxation stopped at its cap (n + 1 sweeps) before the friction
 * equilibrium, since tw_core_start (the run's, not its companion's; work, not state: the
 * driver warns once per instance) */
TW_API long tw_relax_capped(const tw_core *c);
/* test entry: the relaxation's cap (sweeps and solves; n + 1 from tw_core_create), maxit
 * >= 1; TW_ERROR with a message otherwise.  A small cap cuts the relaxations of smooth
 * states too: tests/test_accuracy_monitor.py drives the cap's flag, count and warning */
TW_API int tw_set_relax_cap(tw_core *c, int maxit);
/* after a state was written into tw_state(): drop derived data */
TW_API void tw_state_changed(tw_core *c);
/* Is st (TW_STATE_SIZE(tw_n(c)) doubles, e.g. a restored FMU state) a state this core
 * can run?  Checks what counts, indexes or bounds the stepping (step counters, dt and
 * the step rule, the grid time against the communication time, status and flags, the
 * sliding flags) and, for a running state, that every value is finite; reads st only.
 * TW_OK, or TW_ERROR with a message naming the field in err (if given). */
TW_API int tw_check_state(const tw_core *c, const double *st, char *err, size_t errlen);

/* Snapshot and Hermite interpolation of the driver (exposed for the binding). */
TW_API void tw_snapshot(double *buf, double t, const double *out, const double *acc,
                        const double *q, int n, const double *x);
TW_API void tw_hermite(double *y, const double *s0, const double *s1, double t);

/* test entry point: sin and cos of psi + d as the step takes them near psi (the series of
 * a small d and the angle sum, tw_internal.h near_sincos; libm for |d| > 0.05) */
TW_API void tw_near_sincos(double psi, double d, double *s, double *c);

/* The direct sliding relaxation on given arrays (for tests); res = (W_slip, W_jumpvisc,
 * dE_string, solves, capped: 1 if it stopped at its cap maxit before its fixed point).
 * A, S, dirty: n bytes; q0, lo, di, up, rr: n doubles of work. */
TW_API void tw_relax_direct(int n, double *q, const double *Dq, const double *W,
                            const double *pcr, const double *pd, const double *par,
                            unsigned char *A, double *S, double *sgn, double *q0,
                            unsigned char *dirty, double *lo, double *di, double *up,
                            double *rr, double tiny, int maxit, double *res);

#ifdef __cplusplus
}
#endif
#endif
