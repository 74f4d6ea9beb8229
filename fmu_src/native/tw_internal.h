/* tw_internal.h: what the pieces of the core share (private; the public API is twcore.h).
 *
 * The core is one library in six translation units (fmu_src/native/README.md, "Files"):
 *   twcore.c       the instance: validation, creation, views, eq. (8)'s S, the start,
 *                  the communication-point driver, its accuracy monitor and the error
 *                  estimator's companion;
 *   tw_rule.c      the step rule and the mesh-and-step rule (tw_default_dt, tw_stable_dt,
 *                  tw_check_step, tw_rule_n, the step following the speed);
 *   tw_state.c     the state array's views and the checks of a restored state;
 *   tw_step.c      the tyre forces and outputs (moment, fill_outputs_sc), the fast step, the
 *                  grid step and the batch run;
 *   tw_transport.c the semi-Lagrangian transport of q (twi_sl_transport);
 *   tw_relax.c     the direct sliding relaxation, eqs. (20)-(21).
 * The hot helpers stay within their hot caller's unit (static; the transport's and the
 * relaxation's loops in their own files, the tyre forces with the step) or are static
 * inline here (q_stats, stored_energy_s, grid_time), so the split costs no inlining; the
 * functions one unit calls in another are the twi_ ones below, hidden from the library's
 * exports.
 */
#ifndef TW_INTERNAL_H
#define TW_INTERNAL_H

#include "twcore.h"

#include <math.h>
#include <stddef.h>

#define SIXTH (1.0 / 6.0)

/* The hot loops (the transport's interior and its patch moments, the relaxation's
 * detection, its runs' solves and energies, the patch moments after a jump, moment_sc):
 * with GCC >= 12 on an x86-64 glibc target, built twice, for the x86-64 baseline and for
 * x86-64-v3 (AVX2), chosen at load time (target_clones, an ifunc: the binaries stay
 * portable), and vectorised where they can be (-O3 for these functions only; the scalar
 * ones gain the v3 encoding, fewer instructions).  No FMA in either: fp-contract stays
 * off (restated because an optimize attribute starts from the command line's options),
 * and vectorisation changes no result (no reassociation: the vector loops' only
 * reductions are integer counts; a floating-point sum, such as the patch moments, stays
 * an ordered scalar sum without -fassociative-math), so every build of the core rounds
 * the same way.  Other compilers and targets (mingw-w64, macOS, musl, clang): plain C.
 * -DTW_NO_CLONES: plain C too. */
#if defined(__GNUC__) && __GNUC__ >= 12 && !defined(__clang__) && defined(__x86_64__) \
    && defined(__ELF__) && defined(__GLIBC__) && !defined(TW_NO_CLONES)
#define TW_HOT __attribute__((target_clones("default", "arch=x86-64-v3"), \
                              optimize("O3", "fp-contract=off")))
#else
#define TW_HOT
#endif
#define TW_2PI 6.283185307179586
#define TW_MSG 1024

/* the functions the units share: not exported from the library (ELF: hidden) */
#if defined(__GNUC__) && !defined(_WIN32)
#define TWI __attribute__((visibility("hidden")))
#else
#define TWI
#endif

struct tw_core {
    /* m_par: fixed after creation */
    int n;
    int sliding;
    int kinetic;                  /* sliding rule: 0 the paper's, 1 kinetic (slide_limit) */
    int splitting;                /* TW_SPLIT_LIE (0, calloc) or TW_SPLIT_STRANG */
    double carry[3];              /* Strang: W_slip, W_jumpvisc, dE_string of the step's
                                   * relaxation for the second half's outputs */
    double par[TW_NPAR];
    double pscale;
    int passes, maxit;
    double cf[4];                 /* Hermite predictor-corrector coefficients */
    double *x, *W, *pcr, *pd;     /* mesh, trapezoidal weights, eqs. (18), (19) */
    double *iW;                   /* 1 / W */
    double *prev;                 /* work: the sliding directions of the step before */
    double mw0, xb, mwv;          /* sum W, xbar = sum W x / sum W, sum W (x - xbar)^2 */
    /* m_states: one flat array (layout in twcore.h) */
    double *st;
    size_t nst;
    /* m_data: work */
    double cache[11];
    double *qn, *Dq, *q0, *di, *rr, *sgn;
    double *ip0, *ipI;            /* inverse pivots of the relaxation's runs (twi_pivots) */
    double dgL;                   /* the L edge row's diagonal */
    double ks;                    /* the relaxation's k sigma^2 / h */
    /* time scales (tw_time_scales): omega_n of eq. (8), the damping rate 2 zeta omega_n
     * of eq. (9), the rigid-body step's stability bound; the monitor's tolerance */
    double omega_n, cdamp, dt_stab, etol, efloor;
    unsigned char *A, *dirty;
    double *backup;               /* work: the state before a doStep (restored on discard) */
    /* the error estimator (issue 25): the accuracy asked for, on/off, the mesh chosen by
     * the rule for the slowest speed v_mesh; the companion core, whose state lives inside
     * this core's state array (not owned); F_ref = mu_s F_z, the force scale */
    double acc, v_mesh, fref;
    int est_on, auto_mesh, owns_st;
    size_t nbase;                 /* TW_BASE_SIZE(n): this core's own part of st */
    struct tw_core *comp;
    char msg[TW_MSG];
};

/* the right-hand side of eq. (1') and the powers at a state (tw_step.c moment) */
typedef struct { double omdot, Fy, Mz, Pt, Pv, Pe; } tw_rhs;

/* The patch integrals of q that eq. (1') and the stored energy need (trapezoidal
 * weights W): S0 = sum W q, S1 = sum W x q, S2 = sum W q^2, and qa = max |q|. */
typedef struct { double S0, S1, S2, qa; } tw_qstat;

static inline tw_qstat q_stats(const tw_core *c, const double *q)
{
    tw_qstat s = {0.0, 0.0, 0.0, 0.0};
    const double *W = c->W, *x = c->x;
    int i;
    for (i = 0; i < c->n; i++) {
        double wq = W[i] * q[i], aq = fabs(q[i]);
        s.S0 += wq;
        s.S1 += x[i] * wq;
        s.S2 += wq * q[i];
        if (aq > s.qa) s.qa = aq;
    }
    return s;
}

/* E = J_A psidot^2/2 + k/2 int_patch q^2 + k sigma/2 (q_R^2 + q_L^2) */
static inline double stored_energy_s(const tw_core *c, double om, const double *q,
                                     const tw_qstat *qs)
{
    double k = c->par[TW_K];
    return 0.5 * c->par[TW_J] * om * om + 0.5 * k * qs->S2
        + 0.5 * k * c->par[TW_SIG] * (q[0] * q[0] + q[c->n - 1] * q[c->n - 1]);
}

/* the grid time t = t_base + i dt of a state array */
static inline double grid_time(const double *st)
{
    return st[TW_ST_TBASE] + st[TW_ST_I] * st[TW_ST_DT];
}

/* The workspace of the direct relaxation (tw_relax.c) on a core's arrays */
typedef struct {
    int n;
    double *q;
    const double *Dq, *W, *iW, *pcr, *pd, *par;
    const double *prev;   /* kinetic rule: direction each node slid in the step before
                           * (+-1, 0 sticking); NULL: the paper's rule */
    unsigned char *A, *dirty;
    double *S, *sgn, *q0, *di, *rr;
    const double *ip0, *ipI;   /* inverse pivots of runs from node 0 / an interior node */
    double dgL;                /* diagonal of the L edge row */
    double ks;                 /* k sigma^2 / h (twi_pivots) */
} relax_ws;

/* tw_rule.c: the mesh of the rule from omega_n (eq. (8)) and a (tw_rule_n; the driver's
 * speed-range check) */
TWI int twi_rule_n(double wn, double a, double speed, double acc);

/* tw_transport.c: the transport of q over one step (all nodes, twi_sl_transport; or the
 * step's constants once, twi_sl_setup, and some nodes, twi_sl_nodes) */
typedef struct {
    double l, sig, a, h, ih, ct, st, ict, Fr, Fi, u, cc, om, dt, xdL, xdR;
} tr_step;
TWI void twi_sl_transport(const tw_core *c, const double *q, double *qn, double u,
                          double cc, double om, double dt, tw_qstat *qs);
TWI void twi_sl_setup(const tw_core *c, const double *q, double u, double cc, double om,
                      double dt, tr_step *s);
TWI void twi_sl_nodes(const tw_core *c, const double *q, double *qn, const tr_step *s,
                      int i0, int i1);

/* tw_relax.c: the runs' inverse pivots (at creation) and the relaxation after a step */
TWI void twi_pivots(int n, const double *W, const double *par, double *ip0, double *ipI,
                    double *dgL, double *ks);
TWI int twi_relax_direct(relax_ws *r, double tiny, int maxit, double *prevbuf,
                         double *Wsl_o, double *Wjv_o, double *dEs_o);

/* tw_step.c: the tyre forces at psi and the outputs of a state (for tw_core_start) */
TWI tw_rhs twi_moment(const tw_core *c, double psi, double om, const double *q,
                      const tw_qstat *qs, double v_hitch_x, double v_hitch_y,
                      double a_hitch_x, double a_hitch_y);
TWI void twi_fill_outputs(double *out, const double *par, int n, double psi, double om,
                          double omdot, const double *q, double qa, tw_rhs r,
                          double P_visc, double P_slip, double P_str, double slide_frac,
                          double E, double a_hitch_x, double a_hitch_y);

/* twcore.c: the error estimator's bookkeeping after a grid step of the run (its
 * statistics; the companion advanced to the run's time) */
TWI void twi_stats_update(tw_core *c, double dt);
TWI void twi_comp_follow(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                         double a_hitch_y);

#endif
