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

/* The derivative (per node spacing) at t of the cubic through (0, c0), (1, c1), (2, c2),
 * (3, c3), in Newton's forward-difference form: the transport's interpolant
 * (tw_transport.c cubic4) and the edge flux's transport slopes (tw_step.c foot_slope) */
static inline double cubic4_der(double c0, double c1, double c2, double c3, double t)
{
    double d1 = c1 - c0, d2 = c2 - 2.0 * c1 + c0, d3 = c3 - 3.0 * (c2 - c1) - c0;
    double A = d2 + (t - 2.0) * d3 * (1.0 / 3.0);
    return d1 + (t - 0.5) * A + t * (t - 1.0) * d3 * SIXTH;
}

/* The hot loops (the transport's interior and its patch moments, the relaxation's
 * detection, its runs' solves and energies, the patch moments after a jump, moment_sc):
 * with GCC >= 12 on an x86-64 glibc target, built three times, for the x86-64 baseline,
 * x86-64-v3 (AVX2) and x86-64-v4 (AVX-512: on a Zen 5 core 11 % less time per step with
 * sliding at n = 150 than the v3 clone, bench_kernel.py), chosen at load time
 * (target_clones, an ifunc: the binaries stay portable), and vectorised where they can be
 * (-O3 for these functions only; the scalar ones gain the VEX/EVEX three-operand
 * encoding, fewer instructions).  No FMA in any: fp-contract stays
 * off (restated because an optimize attribute starts from the command line's options),
 * and vectorisation changes no result (no reassociation by the compiler: no
 * -fassociative-math; a floating-point sum over the nodes, such as the patch moments, is
 * written out in four lanes in a fixed order, TW_LANES below, the same in the vector and
 * the plain loops), so every build of the core rounds the same way.  Other compilers and
 * targets (mingw-w64, macOS, musl, clang): plain C.  -DTW_NO_CLONES: plain C too. */
#if defined(__GNUC__) && __GNUC__ >= 12 && !defined(__clang__) && defined(__x86_64__) \
    && defined(__ELF__) && defined(__GLIBC__) && !defined(TW_NO_CLONES)
#define TW_HOT __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4"), \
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
    int books;                    /* 1: the step books the works W_tow, W_visc, W_edge (with
                                   * Simpson's mid-step edge flux, edge_flux_mid) and
                                   * W_string; 0 in the estimator's companion, whose
                                   * estimate reads psi, F_y and W_slip only */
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
    double sc_psi, sc_s, sc_c;    /* sin, cos of psi = sc_psi at the last step's end */
    int sc_ok;
    double *qn, *Dq, *q0, *di, *rr, *sgn;
    double *ip0, *ipI;            /* inverse pivots of the relaxation's runs (twi_pivots) */
    double dgL;                   /* the L edge row's diagonal */
    double ks;                    /* the relaxation's k sigma^2 / h */
    /* time scales (tw_time_scales): omega_n of eq. (8), the damping rate 2 zeta omega_n
     * of eq. (9), the rigid-body step's stability bound; the monitor's tolerance */
    double omega_n, cdamp, dt_stab, etol, efloor;
    unsigned char *A, *dirty;
    unsigned char *nrej;          /* work: times each node was stopped in a relaxation */
    double *backup;               /* work: the state before a doStep (restored on discard) */
    /* work: relaxations that stopped at their cap since the start (tw_core_start), not
     * part of the state; the driver's warning about them given (once per instance) */
    long ncap, ncap_backup;       /* ncap_backup: before a doStep, as backup */
    int cap_warned;
    /* work: the warning that |F_y| exceeded the friction limit mu_s F_z given (once per
     * instance; monitor in twcore.c) */
    int fz_warned;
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

/* Four partial sums, node i into lane i mod 4, added as (l0 + l1) + (l2 + l3) at the end:
 * an ordered scalar sum is one add per node on the critical path (the latency of an add,
 * about 4 cycles: a whole pass of n nodes was latency-bound); four lanes are four
 * independent chains, one vector of four doubles (GCC's vector extension: one AVX2
 * register in the x86-64-v3 build, two SSE2 registers in the baseline one; plain C with
 * the same lanes elsewhere).  The order is written out here, not left to the compiler
 * (no -fassociative-math), so every build of the core still rounds the same way. */
#define TW_LANES 4
/* GCC's vector extension where GCC (or clang) builds for a target that aligns the stack
 * as a vector local needs (not mingw-w64's Win64); the plain loops give the same lanes */
#if defined(__GNUC__) && !defined(_WIN32) && !defined(TW_NO_VEC)
#define TW_VEC 1
#else
#define TW_VEC 0
#endif
#if TW_VEC
typedef double tw_v4 __attribute__((vector_size(32)));
typedef long long tw_v4i __attribute__((vector_size(32)));
/* the four doubles at p + i, p only 8-byte aligned */
typedef double tw_v4u __attribute__((vector_size(32), aligned(8)));
#define TW_V4(p, i) (*(const tw_v4u *)((p) + (i)))
#endif

static inline double lanes_sum(const double *l)
{
    return (l[0] + l[1]) + (l[2] + l[3]);
}

/* inlined into each caller, so that the hot ones build it for their target (TW_HOT) */
#if defined(__GNUC__)
#define TW_INLINE __attribute__((always_inline)) static inline
#else
#define TW_INLINE static inline
#endif
TW_INLINE tw_qstat q_stats_of(int n, const double *restrict W, const double *restrict x,
                                  const double *restrict q, const double *restrict S,
                                  double *restrict sf_out)
{
    /* S (may be NULL, then sf_out is not written): also *sf_out = sum W |S|, the sum of W
     * over the sliding nodes (S in {0, 1, -1} after a relaxation: |S| W is W or +0) */
    tw_qstat s;
    double s0[TW_LANES] = {0.0}, s1[TW_LANES] = {0.0}, s2[TW_LANES] = {0.0};
    double qa[TW_LANES] = {0.0}, sf[TW_LANES] = {0.0};
    int i = 0, j;
#if TW_VEC
    {
        tw_v4 v0 = {0.0, 0.0, 0.0, 0.0}, v1 = v0, v2 = v0, va = v0, vf = v0;
        const tw_v4i absm = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL,
                             0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
        for (; i + TW_LANES <= n; i += TW_LANES) {
            tw_v4 qq = TW_V4(q, i), ww = TW_V4(W, i), wq = ww * qq;
            tw_v4 aq = (tw_v4)((tw_v4i)qq & absm);
            tw_v4i gt = aq > va;
            v0 += wq;
            v1 += TW_V4(x, i) * wq;
            v2 += wq * qq;
            va = (tw_v4)(((tw_v4i)aq & gt) | ((tw_v4i)va & ~gt));
            if (S) vf += (tw_v4)((tw_v4i)TW_V4(S, i) & absm) * ww;
        }
        for (j = 0; j < TW_LANES; j++) {
            s0[j] = v0[j]; s1[j] = v1[j]; s2[j] = v2[j]; qa[j] = va[j]; sf[j] = vf[j];
        }
    }
#else
    for (; i + TW_LANES <= n; i += TW_LANES)
        for (j = 0; j < TW_LANES; j++) {
            double wq = W[i + j] * q[i + j], aq = fabs(q[i + j]);
            s0[j] += wq;
            s1[j] += x[i + j] * wq;
            s2[j] += wq * q[i + j];
            qa[j] = aq > qa[j] ? aq : qa[j];
            if (S) sf[j] += fabs(S[i + j]) * W[i + j];
        }
#endif
    for (j = 0; i < n; i++, j++) {
        double wq = W[i] * q[i], aq = fabs(q[i]);
        s0[j] += wq;
        s1[j] += x[i] * wq;
        s2[j] += wq * q[i];
        qa[j] = aq > qa[j] ? aq : qa[j];
        if (S) sf[j] += fabs(S[i]) * W[i];
    }
    s.S0 = lanes_sum(s0); s.S1 = lanes_sum(s1); s.S2 = lanes_sum(s2);
    s.qa = qa[0];
    for (j = 1; j < TW_LANES; j++) s.qa = qa[j] > s.qa ? qa[j] : s.qa;
    if (S) *sf_out = lanes_sum(sf);
    return s;
}

TW_INLINE tw_qstat q_stats(const tw_core *c, const double *q)
{
    return q_stats_of(c->n, c->W, c->x, q, NULL, NULL);
}

/* E = J_A psidot^2/2 + k/2 int_patch q^2 + k sigma/2 (q_R^2 + q_L^2) */
static inline double stored_energy_s(const tw_core *c, double om, const double *q,
                                     const tw_qstat *qs)
{
    double k = c->par[TW_K];
    return 0.5 * c->par[TW_J] * om * om + 0.5 * k * qs->S2
        + 0.5 * k * c->par[TW_SIG] * (q[0] * q[0] + q[c->n - 1] * q[c->n - 1]);
}

/* sin and cos of a small angle d by their Taylor series: |d| <= TW_SMALL_ANGLE, the
 * series to d^9 and d^10, truncation below 1e-22 (a libm sin or cos costs about 15 ns,
 * the step takes several near psi) */
#define TW_SMALL_ANGLE 0.05
static inline void small_sincos(double d, double *s, double *c)
{
    double d2 = d * d;
    *s = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0
             - d2 / 362880.0))));
    *c = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 * (1.0 / 40320.0
             - d2 / 3628800.0))));
}

/* sin and cos of an angle th: the series where |th| <= TW_SMALL_ANGLE, libm otherwise
 * (the rotation by om dt of the transport and of an inflow edge's characteristic) */
static inline void angle_sincos(double th, double *s, double *c)
{
    if (fabs(th) <= TW_SMALL_ANGLE) {
        small_sincos(th, s, c);
    } else {
        *s = sin(th);
        *c = cos(th);
    }
}

/* sin and cos of ang = psi + d from s0 = sin psi, c0 = cos psi: the angle sum with the
 * series of d where d is small, libm otherwise */
static inline void near_sincos(double s0, double c0, double d, double ang, double *s,
                               double *c)
{
    if (fabs(d) <= TW_SMALL_ANGLE) {
        double sd, cd;
        small_sincos(d, &sd, &cd);
        *s = s0 * cd + c0 * sd;
        *c = c0 * cd - s0 * sd;
    } else {
        *s = sin(ang);
        *c = cos(ang);
    }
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
    unsigned char *nrej;       /* times each node was stopped (moving against its friction
                                * force) in this relaxation: all 0 at its start and end */
    double *S, *sgn, *q0, *di, *rr;
    const double *ip0, *ipI;   /* inverse pivots of runs from node 0 / an interior node */
    double dgL;                /* diagonal of the L edge row */
    double ks;                 /* k sigma^2 / h (twi_pivots) */
    int capped;                /* out: 1 if the relaxation stopped at its cap (maxit)
                                * before its fixed point, else 0 */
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
