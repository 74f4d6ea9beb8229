/* twcore.c: the `fast` scheme of towedwheel and its communication-point driver in C99.
 *
 * A line-by-line port of the former numba kernels (step_fast, run_fast, sl_transport,
 * relax_direct, moment, fill_outputs) and of towedwheel.cosim.CoSimDriver; see
 * fmu_src/native/README.md for the equations and docs/nonlinear_model.md for their
 * derivation.  Paper: "Micro-shimmy of towed structures ...", eqs. (1)-(3), (5),
 * (18)-(22).
 *
 * Sign conventions (Figure 1): x forward along the caster from the wheel centre (R at
 * x = -a, node 0; L at x = +a, node n-1; king pin A at x = l); psi counter-clockwise;
 * q the lateral deformation along the caster's y axis.
 *
 * No globals, no allocation after tw_core_create, no I/O; every message goes into the
 * instance's buffer (tw_message) or the caller's.
 */
#include "twcore.h"
#include "tw_vars.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SIXTH (1.0 / 6.0)

/* The hot loops (the transport's interior, the relaxation's detection): with GCC >= 12
 * on an x86-64 glibc target, built twice, for the x86-64 baseline and for x86-64-v3
 * (AVX2), chosen at load time (target_clones, an ifunc: the binaries stay portable), and
 * vectorised (-O3 for these loops only).  No FMA in either: fp-contract stays off
 * (restated because an optimize attribute starts from the command line's options), and
 * vectorisation changes no result (no reassociation: the loops' only reductions are
 * integer counts), so every build of the core rounds the same way.  Other compilers and
 * targets (mingw-w64, macOS, musl, clang): plain C.  -DTW_NO_CLONES: plain C too. */
#if defined(__GNUC__) && __GNUC__ >= 12 && !defined(__clang__) && defined(__x86_64__) \
    && defined(__ELF__) && defined(__GLIBC__) && !defined(TW_NO_CLONES)
#define TW_HOT __attribute__((target_clones("default", "arch=x86-64-v3"), \
                              optimize("O3", "fp-contract=off")))
#else
#define TW_HOT
#endif
#define TW_2PI 6.283185307179586
#define TW_MSG 1024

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
    double *ip0, *ipI;            /* inverse pivots of the relaxation's runs (pivots()) */
    double dgL;                   /* the L edge row's diagonal */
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

static void pivots(int n, const double *W, const double *par, double *ip0, double *ipI,
                   double *dgL);

/* ---------------------------------------------------------------------------------- */
/* validation                                                                         */

static int in_range(const tw_var *v, double x)
{
    int lo = v->lo_open ? (x > v->lo) : (x >= v->lo);
    int hi = v->hi_open ? (x < v->hi) : (x <= v->hi);
    return lo && hi;
}

/* message in the words of towedwheel.params (_check_value / check_inputs) */
static int check_var(int vr, double x, const char *kind, char *err, size_t errlen)
{
    const tw_var *v = &TW_VARS[vr];
    if (!isfinite(x)) {
        if (err)
            snprintf(err, errlen, "%s '%s' = %g is not finite: %s must be in %s", kind,
                     v->name, x, v->what, v->range);
        return TW_ERROR;
    }
    if (!in_range(v, x)) {
        if (err)
            snprintf(err, errlen, "%s '%s' = %g is out of range: %s must be in %s", kind,
                     v->name, x, v->what, v->range);
        return TW_ERROR;
    }
    return TW_OK;
}

int tw_check_inputs(double v_hitch_x, double v_hitch_y, double a_hitch_x, double a_hitch_y,
                    char *err, size_t errlen)
{
    if (check_var(TW_VR_v_hitch_x, v_hitch_x, "input", err, errlen) != TW_OK) return TW_DISCARD;
    if (check_var(TW_VR_v_hitch_y, v_hitch_y, "input", err, errlen) != TW_OK) return TW_DISCARD;
    if (check_var(TW_VR_a_hitch_x, a_hitch_x, "input", err, errlen) != TW_OK) return TW_DISCARD;
    if (check_var(TW_VR_a_hitch_y, a_hitch_y, "input", err, errlen) != TW_OK) return TW_DISCARD;
    return TW_OK;
}

int tw_check_params(const tw_params *p, int n, char *err, size_t errlen)
{
    const int vr[] = {TW_VR_l, TW_VR_sigma, TW_VR_a, TW_VR_J_A, TW_VR_k, TW_VR_b,
                      TW_VR_b_t, TW_VR_F_z, TW_VR_mu_s, TW_VR_mu_d, TW_VR_m, TW_VR_l_c};
    const double val[] = {p->l, p->sigma, p->a, p->J_A, p->k, p->b, p->b_t, p->F_z,
                          p->mu_s, p->mu_d, p->m, p->l_c};
    size_t j;
    for (j = 0; j < sizeof vr / sizeof vr[0]; j++)
        if (check_var(vr[j], val[j], "parameter", err, errlen) != TW_OK) return TW_ERROR;
    if (p->mu_d > p->mu_s) {
        if (err)
            snprintf(err, errlen, "parameter 'mu_d' = %g is out of range: mu_d (dynamic "
                     "coefficient of friction, 1) must be in (0, mu_s] = (0, %g]", p->mu_d,
                     p->mu_s);
        return TW_ERROR;
    }
    if (!(p->sigma > 0.0)) {
        if (err)
            snprintf(err, errlen, "parameter 'sigma' = %g is out of range: sigma (relaxation "
                     "length of the tyre, m) must be in (0, 100] for the nonlinear solver "
                     "(the tails (5) and the no-kink conditions need sigma > 0)", p->sigma);
        return TW_ERROR;
    }
    if (!in_range(&TW_VARS[TW_VR_n], (double)n)) {
        if (err)
            snprintf(err, errlen, "option 'n' = %d is out of range: n (%s) must be an "
                     "integer in %s", n, TW_VARS[TW_VR_n].description, TW_VARS[TW_VR_n].range);
        return TW_ERROR;
    }
    return TW_OK;
}

/* ---------------------------------------------------------------------------------- */
/* life cycle                                                                         */

/* eq. (8)'s S = a (l^2 + a^2/3) + sigma (l^2 + a^2 + a sigma): omega_n^2 = (2k/J_A) S and
 * eq. (9)'s damping rate (2 b S + b_t)/J_A */
static double eq8_S(const tw_params *p)
{
    double l = p->l, a = p->a, sg = p->sigma;
    return a * (l * l + a * a / 3.0) + sg * (l * l + a * a + a * sg);
}

/* The accuracy's terms of the step rule (TW_ACC_PERIOD, TW_ACC_TRANSIT in twcore.h),
 * within the work bound: where the accuracy would need more than TW_MAX_STEPS_PER_S steps
 * per simulated second its terms yield (the error estimate then says how accurate the
 * run is) rather than refuse a set that the other terms accept.  speed <= 0: the period's
 * term alone.  One home for tw_default_dt and the mesh rule. */
static double accuracy_dt(double wn, double a, double speed, double acc)
{
    const double wmin = 1.000001 / TW_MAX_STEPS_PER_S;
    double d = TW_2PI / wn * acc / TW_ACC_PERIOD;
    if (speed > 0.0 && TW_ACC_TRANSIT * acc * 2.0 * a / speed < d)
        d = TW_ACC_TRANSIT * acc * 2.0 * a / speed;
    return d > wmin ? d : wmin;
}

/* the rule's mesh from omega_n (eq. (8)) and a (tw_rule_n) */
static int rule_n(double wn, double a, double speed, double acc)
{
    double V, f, m, theta;
    if (!(isfinite(wn) && wn > 0.0 && acc > 0.0 && isfinite(speed))) return 0;
    speed = fabs(speed);
    V = speed / (2.0 * a * wn);
    f = V > 1.0 ? 2.0 / V : 2.0;                 /* clamp(2/V, 1, 2) */
    if (f < 1.0) f = 1.0;
    m = TW_ACC_MESH * (TW_ACC_DEFAULT / acc) * f;
    if (V > 0.0) {
        /* the transport's Courant number theta (n - 1) at least min(1, V/4): at V >> 1 the
         * interpolation error of a transported sliding front accumulates over the 1/theta
         * steps of a transit */
        theta = speed * accuracy_dt(wn, a, speed, acc) / (2.0 * a);
        if (TW_ACC_COURANT * (V < 4.0 ? V / 4.0 : 1.0) / theta > m)
            m = TW_ACC_COURANT * (V < 4.0 ? V / 4.0 : 1.0) / theta;
    }
    if (m > TW_RULE_N_MAX - 1) m = TW_RULE_N_MAX - 1;
    if (m < TW_COMP_MIN_N - 1) m = TW_COMP_MIN_N - 1;
    {
        int k = (int)ceil(m);
        if (k % 2) k++;                           /* odd n: the companion takes every other node */
        if (k > TW_RULE_N_MAX - 1) k = TW_RULE_N_MAX - 1;
        return k + 1;
    }
}

int tw_rule_n(const tw_params *p, double speed, double acc)
{
    return rule_n(sqrt(2.0 * p->k / p->J_A * eq8_S(p)), p->a, speed, acc);
}

/* one core on n nodes; st_ext: its state inside another core's array (the companion),
 * else its own array of TW_STATE_SIZE(n) doubles with a companion inside */
static tw_core *core_alloc(const tw_params *p, int n, int sliding, double *st_ext,
                           char *err, size_t errlen);

tw_core *tw_core_create(const tw_params *p, int n, int sliding, char *err, size_t errlen)
{
    if (tw_check_params(p, n, err, errlen) != TW_OK) return NULL;
    if (sliding < TW_SLIDING_OFF || sliding > TW_SLIDING_KINETIC) {
        if (err) snprintf(err, errlen, "sliding = %d is not valid: 0 (off), 1 (the paper's "
                          "rule) or 2 (kinetic rule)", sliding);
        return NULL;
    }
    return core_alloc(p, n, sliding, NULL, err, errlen);
}

static tw_core *core_alloc(const tw_params *p, int n, int sliding, double *st_ext,
                           char *err, size_t errlen)
{
    tw_core *c;
    int i;
    double h, sc, sd;
    c = (tw_core *)calloc(1, sizeof *c);
    if (!c) {
        if (err) snprintf(err, errlen, "out of memory creating the towedwheel core");
        return NULL;
    }
    c->n = n;
    c->sliding = sliding ? 1 : 0;
    c->kinetic = sliding == TW_SLIDING_KINETIC;
    c->nbase = TW_BASE_SIZE(n);
    c->nst = st_ext ? c->nbase : TW_STATE_SIZE(n);
    c->owns_st = st_ext == NULL;
    c->x = (double *)calloc((size_t)n, sizeof(double));
    c->W = (double *)calloc((size_t)n, sizeof(double));
    c->pcr = (double *)calloc((size_t)n, sizeof(double));
    c->pd = (double *)calloc((size_t)n, sizeof(double));
    c->st = st_ext ? st_ext : (double *)calloc(c->nst, sizeof(double));
    c->qn = (double *)calloc((size_t)n, sizeof(double));
    c->Dq = (double *)calloc((size_t)n, sizeof(double));
    c->iW = (double *)calloc((size_t)n, sizeof(double));
    c->prev = (double *)calloc((size_t)n, sizeof(double));
    c->q0 = (double *)calloc((size_t)n, sizeof(double));
    c->ip0 = (double *)calloc((size_t)n, sizeof(double));
    c->di = (double *)calloc((size_t)n, sizeof(double));
    c->ipI = (double *)calloc((size_t)n, sizeof(double));
    c->rr = (double *)calloc((size_t)n, sizeof(double));
    c->sgn = (double *)calloc((size_t)n, sizeof(double));
    c->backup = (double *)calloc(c->nst, sizeof(double));
    c->A = (unsigned char *)calloc((size_t)n, 1);
    c->dirty = (unsigned char *)calloc((size_t)n, 1);
    if (!(c->x && c->W && c->iW && c->prev && c->pcr && c->pd && c->st && c->qn && c->Dq && c->q0 && c->ip0 &&
          c->di && c->ipI && c->rr && c->sgn && c->A && c->dirty && c->backup)) {
        tw_core_free(c);
        if (err) snprintf(err, errlen, "out of memory creating the towedwheel core");
        return NULL;
    }
    /* mesh x_i = -a + i h (as numpy.linspace), trapezoidal weights (model.Mesh) */
    h = 2.0 * p->a / (n - 1);
    for (i = 0; i < n; i++) c->x[i] = i * h + (-p->a);
    c->x[n - 1] = p->a;
    for (i = 0; i < n; i++) c->W[i] = h;
    c->W[0] = c->W[n - 1] = 0.5 * h;
    {
        /* moments of the weights: the viscous parts of eq. (1') and P_visc in closed
         * form (the patch integrals of b Dq are linear in u and psidot) */
        double s0 = 0.0, s1 = 0.0, xb, sv = 0.0;
        for (i = 0; i < n; i++) {
            c->iW[i] = 1.0 / c->W[i];
            s0 += c->W[i];
            s1 += c->W[i] * c->x[i];
        }
        xb = s1 / s0;
        for (i = 0; i < n; i++) sv += c->W[i] * (c->x[i] - xb) * (c->x[i] - xb);
        c->mw0 = s0;
        c->xb = xb;
        c->mwv = sv;
    }
    sc = 0.75 * p->mu_s * p->F_z / p->a;   /* eq. (18) */
    sd = 0.75 * p->mu_d * p->F_z / p->a;   /* eq. (19) */
    for (i = 0; i < n; i++) {
        double xa = c->x[i] / p->a;
        double shape = (i == 0 || i == n - 1) ? 0.0 : 1.0 - xa * xa;
        c->pcr[i] = sc * shape;
        c->pd[i] = sd * shape;
    }
    c->pscale = sc;
    c->par[TW_L] = p->l; c->par[TW_SIG] = p->sigma; c->par[TW_A] = p->a;
    c->par[TW_J] = p->J_A; c->par[TW_K] = p->k; c->par[TW_B] = p->b;
    c->par[TW_BT] = p->b_t; c->par[TW_M] = p->m; c->par[TW_LC] = p->l_c;
    c->par[TW_H] = h;
    pivots(n, c->W, c->par, c->ip0, c->ipI, &c->dgL);
    {
        /* eq. (8): omega_n^2 = (2k/J_A) S; eq. (9): 2 zeta omega_n = (2 b S + b_t)/J_A */
        double S = eq8_S(p);
        c->omega_n = sqrt(2.0 * p->k / p->J_A * S);
        c->cdamp = (2.0 * p->b * S + p->b_t) / p->J_A;
        c->dt_stab = tw_stable_dt(c->omega_n, c->cdamp);
    }
    c->etol = 5e-3;       /* SolverOptions.energy_tolerance's default */
    /* the monitor's smallest reference energy (TW_MONITOR_FLOOR) */
    c->efloor = TW_MONITOR_FLOOR * (p->mu_s * p->F_z) * (p->mu_s * p->F_z)
                / (4.0 * p->k * (p->a + p->sigma));
    c->passes = 1;         /* transport passes */
    c->maxit = n + 1;      /* relaxation guard */
    c->cf[0] = 0.5; c->cf[1] = 0.125; c->cf[2] = 1.0 / 3.0; c->cf[3] = 1.0 / 6.0;
    c->acc = TW_ACC_DEFAULT;
    c->fref = p->mu_s * p->F_z;
    c->est_on = 0;
    if (!st_ext && TW_COMP_N(n)) {
        c->comp = core_alloc(p, TW_COMP_N(n), sliding, c->st + c->nbase + TW_NCTRL, err,
                             errlen);
        if (!c->comp) {
            tw_core_free(c);
            return NULL;
        }
        /* the estimator stays off until tw_set_accuracy turns it on */
    }
    return c;
}

void tw_core_free(tw_core *c)
{
    if (!c) return;
    tw_core_free(c->comp);
    if (c->owns_st) free(c->st);
    free(c->x); free(c->W); free(c->pcr); free(c->pd); free(c->qn);
    free(c->Dq); free(c->iW); free(c->prev); free(c->q0); free(c->ip0); free(c->di); free(c->ipI); free(c->rr);
    free(c->sgn); free(c->A); free(c->dirty); free(c->backup);
    free(c);
}

int tw_n(const tw_core *c) { return c->n; }
double *tw_state(tw_core *c) { return c->st; }
size_t tw_state_size(const tw_core *c) { return c->nst; }
double *tw_cache(tw_core *c) { return c->cache; }
const double *tw_par(const tw_core *c) { return c->par; }
const char *tw_message(const tw_core *c) { return c->msg; }
void tw_state_changed(tw_core *c)
{
    memset(c->cache, 0, sizeof c->cache);
    if (c->comp) memset(c->comp->cache, 0, sizeof c->comp->cache);
}

/* g(V) of the step rule: 1 up to V = TW_V_COURANT (eq. (10)), V/TW_V_COURANT above, at
 * most TW_COURANT_GROWTH */
static double courant_growth(const tw_core *c, double speed)
{
    double V = speed / (2.0 * c->par[TW_A] * c->omega_n);
    double g = V > TW_V_COURANT ? V / TW_V_COURANT : 1.0;
    return g < TW_COURANT_GROWTH ? g : TW_COURANT_GROWTH;
}

/* The step rule (twcore.h; docs/nonlinear_model.md): the transport's Courant number cfl
 * (growing as V/TW_V_COURANT above V = TW_V_COURANT, where the patch sees wavelengths much
 * longer than itself, up to TW_COURANT_GROWTH cfl), at most T_n/TW_STEPS_PER_PERIOD (the caster's dynamics, eq. (8)),
 * at most TW_STAB_SAFETY times the rigid-body step's stability bound, at most dt_max. */
double tw_default_dt(const tw_core *c, double speed, double cfl, double dt_max)
{
    double h = c->par[TW_H], d = dt_max;
    double dyn = TW_2PI / (TW_STEPS_PER_PERIOD * c->omega_n);
    double stab = TW_STAB_SAFETY * c->dt_stab;
    /* the accuracy asked for (accuracy_dt; its transit term with the transport's) */
    double acc_d = accuracy_dt(c->omega_n, c->par[TW_A], speed > 0.0 && cfl > 0.0 ? speed
                               : 0.0, c->acc);
    if (dyn < d) d = dyn;
    if (acc_d < d) d = acc_d;
    if (stab < d) d = stab;
    if (speed > 0.0 && cfl > 0.0) {
        double tr = cfl * courant_growth(c, speed) * h / speed;
        if (tr < d) d = tr;
    }
    return d;
}

/* spectral radius of the rigid-body step's amplification matrix on the caster's
 * oscillator psi'' = -w^2 psi - cd psi' with the step dt.  The restoring moment acts
 * through the deformation q, which tw_step_impl transports with the predictor's
 * mid-step rate om + dt a0/2 (so the angle q stands for advances by dt om + dt^2 a0/2),
 * and the damping through the predicted rate om + dt a0; the rate's corrector is the
 * trapezoid: on (phi, om), phi1 = phi + dt om + dt^2 a0/2, a1 = -w^2 phi1 - cd (om + dt
 * a0), om1 = om + dt (a0 + a1)/2 (velocity Verlet with the damping predicted; the
 * angle psi itself does not feed back at standstill). */
static double step_radius(double w, double cd, double dt)
{
    double g[2][2], tr, det, disc;
    int k;
    for (k = 0; k < 2; k++) {
        double phi = k == 0 ? 1.0 : 0.0, om = k == 0 ? 0.0 : 1.0;
        double a0 = -w * w * phi - cd * om;
        double phi1 = phi + dt * om + 0.5 * dt * dt * a0;
        double a1 = -w * w * phi1 - cd * (om + dt * a0);
        g[0][k] = phi1;
        g[1][k] = om + 0.5 * dt * (a0 + a1);
    }
    tr = g[0][0] + g[1][1];
    det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    disc = tr * tr - 4.0 * det;
    if (disc < 0.0) return sqrt(fabs(det));
    return 0.5 * (fabs(tr) + sqrt(disc));
}

double tw_stable_dt(double omega_n, double damping_rate)
{
    double lo = 0.0, hi, scale = omega_n + damping_rate;
    int it;
    if (!(isfinite(scale) && scale > 0.0)) return 0.0;
    hi = 4.0 / scale;
    for (it = 0; it < 64 && step_radius(omega_n, damping_rate, hi) <= 1.0; it++)
        hi *= 2.0;
    for (it = 0; it < 80; it++) {
        double mid = 0.5 * (lo + hi);
        if (step_radius(omega_n, damping_rate, mid) <= 1.0 + 1e-13) lo = mid;
        else hi = mid;
    }
    return lo;
}

void tw_time_scales(const tw_core *c, double *omega_n, double *damping_rate,
                    double *dt_stab)
{
    if (omega_n) *omega_n = c->omega_n;
    if (damping_rate) *damping_rate = c->cdamp;
    if (dt_stab) *dt_stab = c->dt_stab;
}

int tw_check_step(const tw_core *c, double speed, double dt_fixed, double cfl,
                  double dt_max, char *err, size_t errlen)
{
    double wn = c->omega_n, cd = c->cdamp, ds = c->dt_stab, dt, sps;
    if (!(isfinite(wn) && wn > 0.0 && isfinite(cd) && ds > 0.0)) {
        if (err)
            snprintf(err, errlen, "parameters k, J_A, l, a, sigma give omega_n = %g rad/s "
                     "(eq. (8)) and b, b_t the damping rate %g 1/s (eq. (9)): the step "
                     "rule needs finite positive values", wn, cd);
        return TW_ERROR;
    }
    if (dt_fixed > ds) {
        if (err)
            snprintf(err, errlen, "option 'dt' = %g s is out of range: the fast scheme's "
                     "rigid-body step is unstable above dt_stab = %.4g s for these "
                     "parameters (omega_n = %.4g rad/s from k, J_A, l, a, sigma, eq. (8); "
                     "damping rate 2 zeta omega_n = %.4g 1/s from b, b_t, eq. (9)): set dt "
                     "in (0, %.4g] or 0 (the step rule)", dt_fixed, ds, wn, cd, ds);
        return TW_ERROR;
    }
    dt = dt_fixed > 0.0 ? dt_fixed : tw_default_dt(c, speed, cfl, dt_max);
    sps = dt > 0.0 ? 1.0 / dt : HUGE_VAL;
    if (!(sps <= TW_MAX_STEPS_PER_S)) {
        double h = c->par[TW_H];
        double tr = speed > 0.0 && cfl > 0.0
            ? cfl * courant_growth(c, speed) * h / speed : HUGE_VAL;
        if (!err) return TW_ERROR;
        if (dt_fixed > 0.0)
            snprintf(err, errlen, "option 'dt' = %g s would need %.3g internal steps per "
                     "simulated second, more than the bound %g: set dt >= %g s or 0 (the "
                     "step rule)", dt_fixed, sps, TW_MAX_STEPS_PER_S,
                     1.0 / TW_MAX_STEPS_PER_S);
        else if (tr <= dt)
            snprintf(err, errlen, "options 'cfl' = %g and 'n' = %d at the hitch speed %g "
                     "m/s: the step rule would need %.3g internal steps per simulated "
                     "second (Courant number cfl on the mesh h = 2a/(n-1) = %.3g m), more "
                     "than the bound %g: raise cfl or lower n", cfl, c->n, speed, sps, h,
                     TW_MAX_STEPS_PER_S);
        else if (dt == dt_max)
            snprintf(err, errlen, "option 'dt_max' = %g s would need %.3g internal steps "
                     "per simulated second, more than the bound %g: raise dt_max", dt_max,
                     sps, TW_MAX_STEPS_PER_S);
        else
            snprintf(err, errlen, "parameters k, J_A, l, a, sigma, b, b_t: omega_n = "
                     "%.4g rad/s (eq. (8)) and the damping rate %.4g 1/s (eq. (9)) need "
                     "%.3g internal steps per simulated second (%g per natural period, "
                     "stability bound %.3g s), more than the bound %g: lower k or b, or "
                     "raise J_A", wn, cd, sps, TW_STEPS_PER_PERIOD, ds, TW_MAX_STEPS_PER_S);
        return TW_ERROR;
    }
    return TW_OK;
}

void tw_set_energy_tolerance(tw_core *c, double tol) { c->etol = tol; }

double tw_driver_energy_residual(const tw_core *c)
{
    /* yout = [outputs, W_tow, W_visc, W_slip, W_edge, W_string, E, profile, psi_rel] */
    const double *y = c->st + TW_ST_YOUT, *w = y + TW_NOUT;
    double err = fabs((w[5] - c->st[TW_ST_E0]) - (w[0] - w[1] - w[2] - w[3] - w[4]));
    double D = w[1] + w[2];
    return D > 0.0 ? err / D : 0.0;
}

double tw_energy_error(const tw_core *c, double *dissipated, double *scale)
{
    const double *st = c->st, *acc = st + TW_ST_ACC;
    double E = st[TW_ST_OUT + 14], E0 = st[TW_ST_E0];
    double err = fabs((E - E0) - (acc[0] - acc[1] - acc[2] - acc[3] - acc[4]));
    if (dissipated) *dissipated = acc[1] + acc[2];
    if (scale)
        *scale = fabs(E) + fabs(E0) + fabs(acc[0]) + fabs(acc[1]) + fabs(acc[2])
                 + fabs(acc[3]) + fabs(acc[4]);
    return err;
}

/* direction of the hitch velocity (v, w) in the ground frame; prev at standstill */
/* the direction of the hitch velocity for psi_rel; below TW_V_HOLD the hitch counts as
 * standing and the last direction is kept (a decaying sway after a stop does not flip
 * psi_rel; docs/vehicle_cosim.md) */
static double hitch_dir(double v_hitch_x, double v_hitch_y, double prev)
{
    return tw_speed(v_hitch_x, v_hitch_y) >= TW_V_HOLD ? atan2(v_hitch_y, v_hitch_x) : prev;
}

double tw_v_hold(void) { return TW_V_HOLD; }

double tw_monitor_floor(void) { return TW_MONITOR_FLOOR; }

/* x wrapped to (-pi, pi] */
static double wrap_pi(double x)
{
    const double twopi = 6.283185307179586;
    double r = remainder(x, twopi);   /* [-pi, pi] */
    return r <= -0.5 * twopi ? r + twopi : r;
}

static double grid_time(const double *st)
{
    return st[TW_ST_TBASE] + st[TW_ST_I] * st[TW_ST_DT];
}

/* |V|: the one definition of the hitch speed (Python's math.hypot can differ from the C
 * library's by an ulp, and the grid step is chosen from it) */
double tw_speed(double v_hitch_x, double v_hitch_y) { return hypot(v_hitch_x, v_hitch_y); }

int tw_set_step_rule(tw_core *c, double cfl, double dt_max)
{
    if (!(isfinite(cfl) && cfl >= 0.0)) {
        snprintf(c->msg, TW_MSG, "option 'cfl' = %g is out of range: the Courant number of "
                 "the step rule must be finite and >= 0 (0: dt fixed)", cfl);
        return TW_ERROR;
    }
    if (cfl > 0.0 && !(isfinite(dt_max) && dt_max > 0.0)) {
        snprintf(c->msg, TW_MSG, "option 'dt_max' = %g is out of range: it must be finite "
                 "and > 0", dt_max);
        return TW_ERROR;
    }
    c->st[TW_ST_CFL] = cfl;
    c->st[TW_ST_DTMAX] = dt_max;
    return TW_OK;
}

int tw_follow_speed(tw_core *c, double speed)
{
    double *st = c->st, dt;
    /* speed: the hitch speed |V| = tw_speed(v_hitch_x, v_hitch_y) (the callers pass it) */
    if (st[TW_ST_CFL] == 0.0 || speed == st[TW_ST_VDT]) return 0;
    dt = tw_default_dt(c, speed, st[TW_ST_CFL], st[TW_ST_DTMAX]);
    st[TW_ST_VDT] = speed;
    if (dt == st[TW_ST_DT]) return 0;
    /* restart the grid here, so that t = t_base + i dt stays exact at the new dt */
    st[TW_ST_TBASE] = grid_time(st);
    st[TW_ST_I] = 0.0;
    st[TW_ST_DT] = dt;
    return 1;
}

/* A restored state (tw_check_state): the fields that count, index or bound the stepping
 * first, then, for a running state, every value finite.  The step rule's invariant: with
 * cfl > 0, dt is the rule's step for the speed v_dt it was chosen for (tw_follow_speed);
 * the driver leaves the grid time in [t_comm - eps, t_comm - eps + dt) (tw_driver_do_step),
 * so a doStep of size h takes about h / dt grid steps. */
#define TW_EXACT_INT 9007199254740992.0   /* 2^53: integers exact in a double */

static int state_field_error(char *err, size_t errlen, const char *field, double x,
                             const char *want)
{
    if (err)
        snprintf(err, errlen, "state field '%s' = %g is not valid (%s)", field, x, want);
    return TW_ERROR;
}

static int is_count(double x)
{
    return isfinite(x) && x >= 0.0 && x <= TW_EXACT_INT && floor(x) == x;
}

int tw_check_state(const tw_core *c, const double *st, char *err, size_t errlen)
{
    static const char *const names[TW_ST_ACC] = {
        "t_base", "i", "dt", "nsteps", "status", "E0", "t_comm", "cfl", "dt_max", "v_dt",
        "hitch_dir", "diff", "v_prev_x", "v_prev_y", "t_prev", "a_est_x", "a_est_y",
        "warned"};
    const double *S = st + TW_ST_Y + 2 + c->n;
    double dt = st[TW_ST_DT], cfl = st[TW_ST_CFL], tc = st[TW_ST_TCOMM], tg, tol;
    size_t j;
    int i;
    for (i = 0; i < TW_ST_ACC; i++)
        if (!isfinite(st[i])) return state_field_error(err, errlen, names[i], st[i], "finite");
    if (!is_count(st[TW_ST_I]))
        return state_field_error(err, errlen, "i", st[TW_ST_I], "an integer in [0, 2^53]");
    if (!is_count(st[TW_ST_NSTEPS]) || st[TW_ST_NSTEPS] < st[TW_ST_I])
        return state_field_error(err, errlen, "nsteps", st[TW_ST_NSTEPS],
                                 "an integer in [i, 2^53]");
    if (st[TW_ST_STATUS] != 0.0 && st[TW_ST_STATUS] != 1.0)
        return state_field_error(err, errlen, "status", st[TW_ST_STATUS], "0 or 1");
    if (st[TW_ST_DIFF] != 0.0 && st[TW_ST_DIFF] != 1.0 && st[TW_ST_DIFF] != 2.0)
        return state_field_error(err, errlen, "diff", st[TW_ST_DIFF], "0, 1 or 2");
    if (st[TW_ST_WARNED] != 0.0 && st[TW_ST_WARNED] != 1.0)
        return state_field_error(err, errlen, "warned", st[TW_ST_WARNED], "0 or 1");
    if (!(dt > 0.0)) return state_field_error(err, errlen, "dt", dt, "> 0");
    if (!(cfl >= 0.0)) return state_field_error(err, errlen, "cfl", cfl, ">= 0");
    if (!(st[TW_ST_VDT] >= 0.0))
        return state_field_error(err, errlen, "v_dt", st[TW_ST_VDT], ">= 0");
    if (cfl > 0.0) {
        if (!(st[TW_ST_DTMAX] > 0.0))
            return state_field_error(err, errlen, "dt_max", st[TW_ST_DTMAX], "> 0");
        if (dt != tw_default_dt(c, st[TW_ST_VDT], cfl, st[TW_ST_DTMAX]))
            return state_field_error(err, errlen, "dt", dt,
                                     "the step rule's step for v_dt, cfl and dt_max");
    }
    for (j = 0; j < (size_t)c->n; j++)
        if (S[j] != 0.0 && S[j] != 1.0 && S[j] != -1.0)
            return state_field_error(err, errlen, "sliding flag", S[j], "0, 1 or -1");
    if (st[TW_ST_STATUS] != 0.0) return TW_OK;   /* failed: only a saved state goes on */
    for (j = TW_ST_ACC; j < c->nst; j++)
        if (!isfinite(st[j]))
            return state_field_error(err, errlen, "value", st[j], "finite in a running state");
    if (c->owns_st) {
        /* an instance: its grid time against the communication time; the estimator's
         * control block and the companion */
        const double *ct = st + c->nbase;
        tg = grid_time(st);
        tol = 1e-9 * (fabs(tc) > 1.0 ? fabs(tc) : 1.0);
        if (!(tg >= tc - tol && tg <= tc + dt + tol))
            return state_field_error(err, errlen, "t_base + i dt", tg,
                                     "the grid time, within one step dt after t_comm");
        if (c->comp) {
            const tw_core *k = c->comp;
            const double *ks = st + c->nbase + TW_NCTRL;
            double kdt = ks[TW_ST_DT];
            for (i = 0; i < TW_NCTRL; i++)
                if (!isfinite(ct[i]))
                    return state_field_error(err, errlen, "estimator", ct[i], "finite");
            if (ct[TW_CT_ACC] != c->acc)
                return state_field_error(err, errlen, "accuracy", ct[TW_CT_ACC],
                                         "the instance's accuracy");
            for (i = TW_CT_ON; i <= TW_CT_RWARNED; i++)
                if (i != TW_CT_VMESH && ct[i] != 0.0 && ct[i] != 1.0)
                    return state_field_error(err, errlen, "estimator flag", ct[i], "0 or 1");
            if (ct[TW_CT_ON] != (double)c->est_on)
                return state_field_error(err, errlen, "estimator on", ct[TW_CT_ON],
                                         "the instance's error_estimate");
            if (ks[TW_ST_CFL] != 0.0)
                return state_field_error(err, errlen, "companion cfl", ks[TW_ST_CFL], "0");
            if (tw_check_state(k, ks, err, errlen) != TW_OK) return TW_ERROR;
            if (c->est_on && ks[TW_ST_STATUS] == 0.0
                && !(kdt == 2.0 * dt || kdt == dt))
                return state_field_error(err, errlen, "companion dt", kdt,
                                         "twice the run's step (or the run's step)");
            if (c->est_on && ks[TW_ST_STATUS] == 0.0
                && !(fabs(grid_time(ks) - tg) <= kdt + tol))
                return state_field_error(err, errlen, "companion grid time", grid_time(ks),
                                         "within one of its steps of the run's grid time");
        }
    }
    return TW_OK;
}

/* ---------------------------------------------------------------------------------- */
/* tyre forces, energy, outputs                                                       */

typedef struct { double omdot, Fy, Mz, Pt, Pv, Pe; } tw_rhs;

/* The patch integrals of q that eq. (1') and the stored energy need (trapezoidal
 * weights W): S0 = sum W q, S1 = sum W x q, S2 = sum W q^2, and qa = max |q|. */
typedef struct { double S0, S1, S2, qa; } tw_qstat;

static tw_qstat q_stats(const tw_core *c, const double *q)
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

/* psiddot (eq. (1')), F_y, M_z and the powers, with the closed-form tails (5) and the
 * 4th-order one-sided edge derivatives (no-kink value at an inflow edge).  The patch
 * integrals are linear in q (the moments S0, S1 of tw_qstat) and in Dq = u + (l - x)
 * psidot (the moments of the weights, fixed by the mesh), so no loop over the mesh. */
static tw_rhs moment_sc(const tw_core *c, double sp, double cp, double om, const double *q,
                        const tw_qstat *qs, double v_hitch_x, double v_hitch_y,
                        double a_hitch_x, double a_hitch_y)
{
    tw_rhs r;
    const double *par = c->par;
    int n = c->n;
    double l = par[TW_L], sig = par[TW_SIG], a = par[TW_A], J = par[TW_J], k = par[TW_K];
    double b = par[TW_B], bt = par[TW_BT], m = par[TW_M], lc = par[TW_LC], h = par[TW_H];
    double u = v_hitch_x * sp - v_hitch_y * cp, cc = v_hitch_x * cp + v_hitch_y * sp;
    /* inertia moment of the accelerated hitch about A: m l_c (e_psi x a_A), e_psi the
     * caster axis (docs/planar_hitch.md) */
    double Mi = m * lc * (a_hitch_y * cp - a_hitch_x * sp);
    double mw0 = c->mw0, xb = c->xb, db = l - xb, mwv = c->mwv;
    /* sum W Dq = mw0 (u + db om); sum W (l-x) Dq, sum W x Dq; sum W Dq^2 (>= 0) */
    double Dm = u + db * om;
    double Fp = k * qs->S0 + b * mw0 * Dm;
    double Mp = k * (l * qs->S0 - qs->S1) + b * (mw0 * db * Dm + mwv * om);
    double Mzp = k * qs->S1 + b * (mw0 * xb * Dm - mwv * om);
    double Pv = b * (mw0 * Dm * Dm + mwv * om * om);
    double q0, qN, xd0, xdN, Dq0, DqN, d0, dN, wR, wL, Fy, Mt, Mz, F_adv;
    q0 = q[0]; qN = q[n - 1];
    xd0 = -cc + q0 * om; xdN = -cc + qN * om;
    Dq0 = u + (l + a) * om; DqN = u + (l - a) * om;
    if (xd0 > 0.0)
        d0 = q[0] / sig;
    else
        d0 = (-25.0 * q[0] + 48.0 * q[1] - 36.0 * q[2] + 16.0 * q[3] - 3.0 * q[4]) / (12.0 * h);
    if (xdN < 0.0)
        dN = -q[n - 1] / sig;
    else
        dN = (25.0 * q[n - 1] - 48.0 * q[n - 2] + 36.0 * q[n - 3] - 16.0 * q[n - 4]
              + 3.0 * q[n - 5]) / (12.0 * h);
    wR = Dq0 - xd0 * (d0 - q0 / sig);
    wL = DqN - xdN * (dN + qN / sig);
    Fy = Fp + k * sig * (q0 + qN) + b * sig * (wR + wL);
    Mt = Mp + k * sig * ((l + a + sig) * q0 + (l - a - sig) * qN)
        + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL);
    Mz = Mzp + sig * (a + sig) * (k * (qN - q0) + b * (wL - wR));
    r.omdot = (-bt * om - Mt + Mi) / J;
    r.Fy = Fy;
    r.Mz = Mz;
    r.Pt = u * Fy + Mi * om;
    r.Pv = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL);
    F_adv = 0.5 * k * (qN * qN * xdN - q0 * q0 * xd0) - k * om * (qN * qN * qN - q0 * q0 * q0) / 6.0;
    r.Pe = F_adv + k * sig * (q0 * xd0 * d0 + qN * xdN * dN)
        + k * sig * sig * om * (q0 - qN) + b * sig * sig * om * (wR - wL)
        + b * sig * (wR * Dq0 + wL * DqN) - 0.5 * b * sig * (wR * wR + wL * wL);
    return r;
}

/* moment at psi (sin and cos of psi here; the step passes those it has, moment_sc) */
static tw_rhs moment(const tw_core *c, double psi, double om, const double *q,
                     const tw_qstat *qs, double v_hitch_x, double v_hitch_y,
                     double a_hitch_x, double a_hitch_y)
{
    return moment_sc(c, sin(psi), cos(psi), om, q, qs, v_hitch_x, v_hitch_y, a_hitch_x,
                     a_hitch_y);
}

/* E = J_A psidot^2/2 + k/2 int_patch q^2 + k sigma/2 (q_R^2 + q_L^2) */
static double stored_energy_s(const tw_core *c, double om, const double *q,
                              const tw_qstat *qs)
{
    double k = c->par[TW_K];
    return 0.5 * c->par[TW_J] * om * om + 0.5 * k * qs->S2
        + 0.5 * k * c->par[TW_SIG] * (q[0] * q[0] + q[c->n - 1] * q[c->n - 1]);
}

double tw_stored_energy(const tw_core *c)
{
    const double *y = c->st + TW_ST_Y;
    tw_qstat qs = q_stats(c, y + 2);
    return stored_energy_s(c, y[1], y + 2, &qs);
}

static void fill_outputs_sc(double *out, const double *par, int n, double psi, double sp,
                            double cp, double om, double omdot, const double *q, double qa,
                            tw_rhs r, double P_visc, double P_slip, double P_str,
                            double slide_frac, double E, double a_hitch_x, double a_hitch_y)
{
    double m = par[TW_M], lc = par[TW_LC];
    /* force of the hitch on the towed structure, ground frame: m a_G + tyre force */
    out[0] = psi; out[1] = om; out[2] = q[n - 1]; out[3] = q[0];
    out[4] = r.Fy; out[5] = r.Mz;
    out[6] = m * (a_hitch_x + lc * omdot * sp + lc * om * om * cp) + r.Fy * sp;
    out[7] = m * (a_hitch_y - lc * omdot * cp + lc * om * om * sp) - r.Fy * cp;
    out[8] = slide_frac;
    out[9] = r.Pt; out[10] = P_visc; out[11] = P_slip; out[12] = r.Pe;
    out[13] = P_str; out[14] = E; out[15] = qa; out[16] = omdot;
}

static void fill_outputs(double *out, const double *par, int n, double psi, double om,
                         double omdot, const double *q, double qa, tw_rhs r, double P_visc,
                         double P_slip, double P_str, double slide_frac, double E,
                         double a_hitch_x, double a_hitch_y)
{
    fill_outputs_sc(out, par, n, psi, sin(psi), cos(psi), om, omdot, q, qa, r, P_visc,
                    P_slip, P_str, slide_frac, E, a_hitch_x, a_hitch_y);
}

/* ---------------------------------------------------------------------------------- */
/* semi-Lagrangian transport                                                          */

/* The cubic through (0, c0), (1, c1), (2, c2), (3, c3) and its derivative at t, in
 * Newton's forward-difference form (the Lagrange cubic, fewer operations). */
static inline void cubic4(double c0, double c1, double c2, double c3, double t,
                          double *val, double *der)
{
    double d1 = c1 - c0, d2 = c2 - 2.0 * c1 + c0, d3 = c3 - 3.0 * (c2 - c1) - c0;
    double t1 = t - 1.0, A = d2 + (t - 2.0) * d3 * (1.0 / 3.0);
    *val = c0 + t * (d1 + 0.5 * t1 * A);
    *der = d1 + (t - 0.5) * A + t * t1 * d3 * SIXTH;
}

/* (q, dq/dx) at xq: cubic Lagrange inside the patch, the tails (5) outside */
static void interp2(const double *q, int n, double xq, double a, double sig, double h,
                    double *val, double *der)
{
    double s, d;
    int j;
    if (xq >= a) {
        *val = q[n - 1] * exp(-(xq - a) / sig);
        *der = -*val / sig;
        return;
    }
    if (xq <= -a) {
        *val = q[0] * exp((xq + a) / sig);
        *der = *val / sig;
        return;
    }
    s = (xq + a) / h;
    /* j = (int)s - 1 clamped to [0, n - 4], clamped before the conversion (a NaN or
     * huge xq from a diverging state must not reach (int): undefined behaviour) */
    if (!(s >= 1.0))
        j = 0;
    else if (s >= n - 3)
        j = n - 4;
    else
        j = (int)s - 1;
    cubic4(q[j], q[j + 1], q[j + 2], q[j + 3], s - j, val, &d);
    *der = d / h;
}

/* series of e^x - 1 for |x| < 0.02 (truncation < 1e-13 relative) */
static double ser(double rt)
{
    return 1.0 + rt * (0.5 + rt * (SIXTH + rt * (1.0 / 24.0 + rt * (1.0 / 120.0 + rt / 720.0))));
}

/* phi = (1 - e^{-i theta})/(i theta) = phr + i phi of the rigid rotation by theta
 * (cos, sin given), by its series for small theta */
static void rotation_phi(double th, double ct, double st, double *phr, double *phi)
{
    if (fabs(th) < 1e-4) {
        *phr = 1.0 - th * th / 6.0;
        *phi = -th / 2.0 + th * th * th / 24.0;
    } else {
        *phr = st / th;
        *phi = -(1.0 - ct) / th;
    }
}

/* Edge ODE dq/dt = De + r q over tau, then the sticking characteristic (a rigid
 * rotation) from (Xe, q_e) over the rest of the step; returns q at the end. */
static double edge_then_char(double qe0, double r, double De, double tau, double dt,
                             double Xe, double om, double c, double u)
{
    double rt = r * tau, g, ert, qe, s, th, ct, st, phr, phi, Fi;
    if (fabs(rt) < 0.02) {
        double sr = ser(rt);
        g = tau * sr;
        ert = 1.0 + rt * sr;
    } else {
        g = expm1(rt) / r;
        ert = exp(rt);
    }
    qe = qe0 * ert + De * g;
    s = dt - tau;
    if (s <= 0.0) return qe;
    th = om * s;
    if (fabs(th) < 0.02) {
        double t2 = th * th;
        ct = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0 - t2 / 720.0));
        st = th * (1.0 - t2 * (SIXTH - t2 * (1.0 / 120.0 - t2 / 5040.0)));
    } else {
        ct = cos(th); st = sin(th);
    }
    rotation_phi(th, ct, st, &phr, &phi);
    Fi = s * (-c * phi + u * phr);
    return -st * Xe + ct * qe + Fi;
}

/* the first i <= j < n with f[j] != 0 (n if none), eight flags at a time */
static int next_set(const unsigned char *f, int i, int n)
{
    while (i + 8 <= n) {
        uint64_t w;
        memcpy(&w, f + i, 8);
        if (w) break;
        i += 8;
    }
    while (i < n && !f[i]) i++;
    return i;
}

/* The step's constants of the transport (sl_transport) */
typedef struct {
    double l, sig, a, h, ih, ct, st, ict, Fr, Fi, u, cc, om, dt, xdL, xdR;
} tr_step;

/* One node of the transport, every case (the departure point outside the patch: the
 * tails; a characteristic entering through an inflow edge: edge_then_char). */
static double transport_node(const tw_core *c, const double *q, const tr_step *s, int i)
{
    int n = c->n;
    double l = s->l, a = s->a, ih = s->ih, ct = s->ct, st = s->st, ict = s->ict;
    double om = s->om, dt = s->dt, cc = s->cc, u = s->u;
    double Xi, xdp, qd, qp, Xd, eps, dlt, qarr;
    Xi = c->x[i] - l;
    xdp = c->x[i] + (cc - q[i] * om) * dt;
    if (xdp > -a && xdp < a) {
        /* cubic Lagrange (as interp2, the division by h as a product) */
        double sx = (xdp + a) * ih;
        int j = (int)sx - 1;
        if (j < 0) j = 0;
        if (j > n - 4) j = n - 4;
        cubic4(q[j], q[j + 1], q[j + 2], q[j + 3], sx - j, &qd, &qp);
        qp *= ih;
    } else {
        interp2(q, n, xdp, a, s->sig, s->h, &qd, &qp);
    }
    Xd = xdp - l;
    eps = st * qp * ict;   /* 1/(ct + st qp) = ict (1 - eps + eps^2 - ...) */
    dlt = -(ct * Xd + st * qd + s->Fr - Xi) * ict * (1.0 - eps + eps * eps);
    qarr = -st * Xd + ct * qd + s->Fi + (ct * qp - st) * dlt;
    xdp += dlt;
    if (xdp > a && s->xdL < 0.0) {
        /* entered through L during the step: time before entry, the edge value at
         * entry, then the characteristic from (a, q_e) to the node */
        double tau = dt;
        if (i != n - 1) {
            double tt = (xdp - a) / (-s->xdL);
            tau = tt < dt ? tt : dt;
        }
        return edge_then_char(q[n - 1], s->xdL / s->sig, u + (l - a) * om, tau, dt, a - l,
                              om, cc, u);
    }
    if (xdp < -a && s->xdR > 0.0) {
        double tau = dt;
        if (i != 0) {
            double tt = (-a - xdp) / s->xdR;
            tau = tt < dt ? tt : dt;
        }
        return edge_then_char(q[0], -s->xdR / s->sig, u + (l + a) * om, tau, dt, -a - l, om,
                              cc, u);
    }
    return qarr;
}

/* The common part of transport_interior and transport_gather (inlined in their loops):
 * node i's departure point xdp and its cubic through the stencil values c0..c3 from q[j]
 * (sx the departure point in mesh units), the departure correction, the arrival value
 * into *qn; returns 1 if the node is not on the common path (departure point outside
 * the patch, entry through an inflow edge). */
static inline int arrival(const tr_step *restrict sp, double xi, double xdp, double sx,
                          int j, double c0, double c1, double c2, double c3,
                          double *restrict qn)
{
    const tr_step s = *sp;
    double t = sx - j, d1, d2, d3, t1, A, qd, qp, Xd, eps, dlt, xf;
    /* cubic4 (Newton's forward differences) at t */
    d1 = c1 - c0;
    d2 = c2 - 2.0 * c1 + c0;
    d3 = c3 - 3.0 * (c2 - c1) - c0;
    t1 = t - 1.0;
    A = d2 + (t - 2.0) * d3 * (1.0 / 3.0);
    qd = c0 + t * (d1 + 0.5 * t1 * A);
    qp = (d1 + (t - 0.5) * A + t * t1 * d3 * SIXTH) * s.ih;
    Xd = xdp - s.l;
    eps = s.st * qp * s.ict;
    dlt = -(s.ct * Xd + s.st * qd + s.Fr - (xi - s.l)) * s.ict * (1.0 - eps + eps * eps);
    *qn = -s.st * Xd + s.ct * qd + s.Fi + (s.ct * qp - s.st) * dlt;
    xf = xdp + dlt;
    return (!((xdp > -s.a) & (xdp < s.a))) | ((xf > s.a) & (s.xdL < 0.0))
           | ((xf < -s.a) & (s.xdR > 0.0));
}

/* the stencil index of a node, (int)sx - 1 clamped to [0, n - 4] (hi = n - 3), clamped
 * in double before the conversion: a NaN or huge departure point (a diverging state)
 * never reaches (int) (undefined behaviour) */
static inline int stencil_index(double sx, double hi)
{
    double sc = sx > 1.0 ? sx : 1.0;
    sc = sc < hi ? sc : hi;
    return (int)sc - 1;
}

/* The nodes i0 <= i < i1 of the transport on the common path (the departure point
 * inside the patch, no entry through an edge): the operations of transport_node in the
 * same order, so bitwise the same values, but without a branch, so that the loop
 * vectorises (the cases a mask).  The stencil: each node's own index j = (int)sx - 1
 * clamped to [0, n - 4], as in transport_node, but its values are loaded from the
 * contiguous q[i + off .. i + off + 4] and the four of them selected by j = i + off or
 * i + off + 1 (off fixed for the step, transport_range): a gather of four values per node is
 * slower than the whole cubic on some x86 cores, and selection keeps the result that of
 * the node's own stencil.  The caller keeps 0 <= i + off and i + off + 4 < n.
 * bad[i] = 1 marks a node not on the common path or whose j is neither (its qn is not
 * valid: the caller redoes it with transport_node); returns their number.  The stencil
 * index is clamped in double before the conversion, so a NaN or huge departure point
 * (a diverging state) never reaches (int) (undefined behaviour). */
TW_HOT static int transport_interior(int n, int i0, int i1, int off,
                                     const double *restrict x, const double *restrict q,
                                     double *restrict qn, double *restrict bad,
                                     const tr_step *sp)
{
    double hi = n - 3.0;
    int i, nbad = 0;
    for (i = i0; i < i1; i++) {
        double xi = x[i], xdp = xi + (sp->cc - q[i] * sp->om) * sp->dt;
        double sx = (xdp + sp->a) * sp->ih;
        const double *p = q + i + off;
        int j = stencil_index(sx, hi), up = j == i + off + 1, ok = up | (j == i + off), b;
        /* c = q[j .. j + 3] where ok */
        b = arrival(sp, xi, xdp, sx, j, up ? p[1] : p[0], up ? p[2] : p[1],
                    up ? p[3] : p[2], up ? p[4] : p[3], qn + i) | !ok;
        bad[i] = b;
        nbad += b;
    }
    return nbad;
}

/* transport_interior with each node's stencil loaded from q[j] (a gather): for the steps
 * where the nodes' offsets j - i spread over more than two values (a fast-turning caster,
 * q psidot comparable to c) */
TW_HOT static int transport_gather(int n, int i0, int i1, const double *restrict x,
                                   const double *restrict q, double *restrict qn,
                                   double *restrict bad, const tr_step *sp)
{
    double hi = n - 3.0;
    int i, nbad = 0;
    for (i = i0; i < i1; i++) {
        double xi = x[i], xdp = xi + (sp->cc - q[i] * sp->om) * sp->dt;
        double sx = (xdp + sp->a) * sp->ih;
        int j = stencil_index(sx, hi);
        int b = arrival(sp, xi, xdp, sx, j, q[j], q[j + 1], q[j + 2], q[j + 3], qn + i);
        bad[i] = b;
        nbad += b;
    }
    return nbad;
}

/* The nodes i0 <= i < i1: transport_interior where its contiguous stencil fits,
 * transport_gather next to the edges (and for all if the offsets spread), then
 * transport_node for the nodes they mark.  The step's stencil offset: node i departs
 * from about i + d, d = c dt / h (the Courant number; the q psidot part of the speed moves
 * it by much less than a node), so j - i is floor(d) - 1 or, with d near an integer, its
 * neighbour: off = floor(d - 1/2) - 1 covers both. */
static void transport_range(const tw_core *c, const double *q, double *qn,
                            const tr_step *s, int i0, int i1)
{
    /* work: the marks as doubles (one per double lane: byte marks made the vector loop
     * 32 nodes wide, most of a short mesh then in its remainder loops); sgn is set
     * afresh by the relaxation (detect) */
    double *bad = c->sgn;
    int n = c->n, i, off, lo, hi, nb = 0;
    double d = s->cc * s->dt * s->ih;
    d = d > n ? n : (d < -n ? -n : d);   /* (NaN: off = 0 below) */
    off = d == d ? (int)floor(d - 0.5) - 1 : 0;
    lo = i0 > -off ? i0 : -off;
    hi = i1 < n - 4 - off ? i1 : n - 4 - off;
    if (hi - lo < 4) {
        lo = hi = i1;
        nb = transport_gather(n, i0, i1, c->x, q, qn, bad, s);
    } else {
        nb = transport_interior(n, lo, hi, off, c->x, q, qn, bad, s);
        if (nb > 8) nb = transport_gather(n, lo, hi, c->x, q, qn, bad, s);
        /* the few nodes next to the edges: one by one (a vector loop's set-up costs more) */
        for (i = i0; i < lo; i++) qn[i] = transport_node(c, q, s, i);
        for (i = hi; i < i1; i++) qn[i] = transport_node(c, q, s, i);
        i1 = hi; i0 = lo;
    }
    if (nb > 0)
        for (i = i1 - 1; i >= i0 && nb > 0; i--)   /* the marks lie mostly at L: from there */
            if (bad[i] != 0.0) {
                qn[i] = transport_node(c, q, s, i);
                nb--;
            }
}

/* Transport of q over one step along the exact characteristics with u, c, om held at
 * their mid-step values: a sticking point moves by a rigid rotation, in complex form
 * Z = (x - l) + i q: Z(t+dt) = e^{-i om dt} Z(t) + (-c + i u) dt phi,
 * phi = (1 - e^{-i theta})/(i theta).  The departure point by one Newton step on
 * Re Z_arrival(x_d) = x_i - l (the last step applied to the arrival value to first
 * order); characteristics from beyond an inflow edge start on the edge-value ODE.
 * The nodes skip0 <= i < skip1 are left out (n, n: none; the edge energy flux's
 * mid-step state needs only the nodes near the edges, tw_step_impl).
 *
 * Speed (issue 25): every node goes through transport_interior (branch-free,
 * vectorised; bitwise the values of transport_node) and the few it marks (next to an
 * inflow edge, departure points beyond an edge) are redone by transport_node, so the
 * result never depends on the split.  qs (if not NULL)
 * receives the patch moments of qn (q_stats, the same sums in the same order). */
static void sl_transport(const tw_core *c, const double *restrict q, double *restrict qn,
                         double u, double cc, double om, double dt, int skip0, int skip1,
                         tw_qstat *qs)
{
    int n = c->n, i;
    const double *par = c->par;
    tr_step s;
    double phr, phi, xdL, xdR;
    s.l = par[TW_L]; s.sig = par[TW_SIG]; s.a = par[TW_A]; s.h = par[TW_H];
    s.u = u; s.cc = cc; s.om = om; s.dt = dt;
    s.ct = cos(om * dt); s.st = sin(om * dt);
    rotation_phi(om * dt, s.ct, s.st, &phr, &phi);
    s.Fr = dt * (-cc * phr - u * phi);
    s.Fi = dt * (-cc * phi + u * phr);
    s.ih = 1.0 / s.h;
    s.ict = 1.0 / s.ct;
    /* edge speeds xdot = -c + q om at mid-step (q_e advanced by half a step) */
    xdL = -cc + q[n - 1] * om;
    xdR = -cc + q[0] * om;
    s.xdL = -cc + (q[n - 1] + 0.5 * dt * (u + (s.l - s.a) * om + xdL * q[n - 1] / s.sig)) * om;
    s.xdR = -cc + (q[0] + 0.5 * dt * (u + (s.l + s.a) * om - xdR * q[0] / s.sig)) * om;
#ifdef TW_REFERENCE_PATHS
    /* a test build (tests/test_kernel_paths.py): every node on the general path */
    if (1) {
#else
    if (n < 8) {
#endif
        for (i = 0; i < n; i++)
            if (i < skip0 || i >= skip1) qn[i] = transport_node(c, q, &s, i);
    } else if (skip0 < skip1) {
        /* the edge nodes (edge_flux_mid): too few for a vector loop */
        for (i = 0; i < skip0; i++) qn[i] = transport_node(c, q, &s, i);
        for (i = skip1; i < n; i++) qn[i] = transport_node(c, q, &s, i);
    } else {
        transport_range(c, q, qn, &s, 0, n);
    }
    if (qs) *qs = q_stats(c, qn);
}

/* ---------------------------------------------------------------------------------- */
/* direct sliding relaxation, eqs. (20)-(21)                                          */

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
} relax_ws;

/* The runs' tridiagonal matrices H_run = k W + k sigma e_edge + ks (2 I - shifts): the
 * off-diagonal is -ks everywhere and the diagonal depends only on the node (k h + 2 ks
 * inside the uniform mesh, k W_0 + k sigma + ks at R, dgL at L), so the pivots of the
 * elimination of a run depend only on its start (node 0 or an interior node) and the
 * row's offset: ip0[i] (run from node 0), ipI[j] (run from an interior node, row r0 + j)
 * are their inverses, computed once (no division in the relaxation but the L row's). */
static void pivots(int n, const double *W, const double *par, double *ip0, double *ipI,
                   double *dgL)
{
    double k = par[TW_K], sig = par[TW_SIG], ks = k * sig * sig / par[TW_H];
    double D = k * W[1] + 2.0 * ks, ks2 = ks * ks;
    int i;
    ip0[0] = 1.0 / (k * W[0] + k * sig + ks);
    ipI[0] = 1.0 / D;
    for (i = 1; i < n; i++) {
        ip0[i] = 1.0 / (D - ks2 * ip0[i - 1]);
        ipI[i] = 1.0 / (D - ks2 * ipI[i - 1]);
    }
    *dgL = k * W[n - 1] + k * sig + ks;
}

/* inverse pivot of row i of the run starting at r0; ipp: that of row i - 1 */
static double inv_pivot(const relax_ws *r, int r0, int i, double ipp, double ks)
{
    if (i == r->n - 1)
        return 1.0 / (i > r0 ? r->dgL - ks * ks * ipp : r->dgL);
    return r0 == 0 ? r->ip0[i] : r->ipI[i - r0];
}

/* p_req at node j, eq. (21) (discrete) */
static double preq_at(const double *q, int n, int j, const double *W, const double *iW,
                      const double *Dq, double k, double sig, double ks, double b)
{
    double g;
    if (j == 0)
        g = k * W[0] * q[0] + k * sig * q[0] + ks * (q[0] - q[1]);
    else if (j == n - 1)
        g = k * W[j] * q[j] + k * sig * q[j] + ks * (q[j] - q[j - 1]);
    else
        g = k * W[j] * q[j] + ks * (2.0 * q[j] - q[j - 1] - q[j + 1]);
    return g * iW[j] + b * Dq[j];
}

/* The friction limit a node must exceed to slide.  The paper's rule: every node starts
 * the step sticking, so the static limit p_cr (18).  The kinetic rule: a node that slid
 * in the step before and is pushed the same way keeps sliding against p_d (19) (it has
 * not stuck again: eq. (2) is relaxed until the point sticks); otherwise p_cr. */
static double slide_limit(const relax_ws *r, int i, double preq)
{
    if (r->prev && r->prev[i] != 0.0 && (r->prev[i] > 0.0) == (preq > 0.0))
        return r->pd[i];
    return r->pcr[i];
}

/* the sliding flag of a node that slides in direction s: 1 (paper's rule) or s */
static double slide_flag(const relax_ws *r, double s)
{
    return r->prev ? s : 1.0;
}

/* The start of the relaxation in one pass (it was four array clears, a copy of the
 * sliding flags and a detection pass): every node starts sticking (A, dirty, sgn, S
 * cleared); under the kinetic rule, prev receives the node's sliding direction of the
 * step before (the S it had); then the nodes where |p_req| exceeds the friction limit,
 * eq. (21) > (18) (or > (19) for a node that keeps sliding, slide_limit), are activated:
 * sliding starts.  The interior nodes in a branch-free loop (vectorised; the same
 * operations as preq_at and slide_limit, so the same values), the two edge nodes as
 * before.  Returns the number of activated nodes. */
static int detect_node(relax_ws *r, int i, double tiny, double k, double sig, double ks,
                       double b, double *prev)
{
    double old = r->S[i], preq = preq_at(r->q, r->n, i, r->W, r->iW, r->Dq, k, sig, ks, b);
    double lim;
    if (prev) prev[i] = old;
    lim = (prev && old != 0.0 && (old > 0.0) == (preq > 0.0)) ? r->pd[i] : r->pcr[i];
    r->A[i] = r->dirty[i] = 0; r->sgn[i] = 0.0; r->S[i] = 0.0;
    if (fabs(preq) > lim + tiny) {
        r->A[i] = r->dirty[i] = 1;
        r->sgn[i] = preq > 0.0 ? 1.0 : -1.0;
        r->S[i] = slide_flag(r, r->sgn[i]);
        return 1;
    }
    return 0;
}

TW_HOT static int detect_interior(int n, const double *restrict q,
                                  const double *restrict Dq, const double *restrict W,
                                  const double *restrict iW, const double *restrict pcr,
                                  const double *restrict pd, double *restrict S,
                                  double *restrict prev, double *restrict sgn,
                                  unsigned char *restrict A, unsigned char *restrict dirty,
                                  int kin, double tiny, double k, double ks, double b)
{
    int i, nw = 0;
    for (i = 1; i < n - 1; i++) {
        double g = k * W[i] * q[i] + ks * (2.0 * q[i] - q[i - 1] - q[i + 1]);
        double preq = g * iW[i] + b * Dq[i], old = S[i], sg = preq > 0.0 ? 1.0 : -1.0;
        int keep = kin & (old != 0.0) & ((old > 0.0) == (preq > 0.0));
        double lim = keep ? pd[i] : pcr[i];
        int act = fabs(preq) > lim + tiny;
        prev[i] = old;
        sgn[i] = act ? sg : 0.0;
        S[i] = act ? (kin ? sg : 1.0) : 0.0;
        A[i] = (unsigned char)act;
        dirty[i] = (unsigned char)act;
        nw += act;
    }
    return nw;
}

static int detect(relax_ws *r, double tiny, double *prevbuf)
{
    int n = r->n, nw;
    const double *par = r->par;
    double k = par[TW_K], sig = par[TW_SIG], h = par[TW_H], b = par[TW_B];
    double ks = k * sig * sig / h;
    double *prev = r->prev ? prevbuf : NULL;
#ifdef TW_REFERENCE_PATHS
    /* a test build (tests/test_kernel_paths.py): every node through detect_node */
    int i;
    for (i = 0, nw = 0; i < n; i++) nw += detect_node(r, i, tiny, k, sig, ks, b, prev);
    return nw;
#endif
    nw = detect_node(r, 0, tiny, k, sig, ks, b, prev);
    nw += detect_interior(n, r->q, r->Dq, r->W, r->iW, r->pcr, r->pd, r->S, prevbuf,
                          r->sgn, r->A, r->dirty, prev != NULL, tiny, k, ks, b);
    nw += detect_node(r, n - 1, tiny, k, sig, ks, b, prev);
    return nw;
}

/* Tridiagonal solve (Thomas, with the precomputed inverse pivots) of the moving run
 * r0..r1 with its sticking neighbours fixed and the tails' no-kink terms at R, L; di
 * keeps the inverse pivots and rr the eliminated right-hand side (grow_right).  Returns 1
 * if a node of the run moved against its friction force (sgn). */
static int solve_run(relax_ws *r, int r0, int r1)
{
    int n = r->n, i;
    double *restrict q = r->q, *restrict di = r->di, *restrict rr = r->rr;
    double *restrict q0 = r->q0;
    const double *restrict W = r->W, *restrict sgn = r->sgn, *restrict pd = r->pd;
    const double *restrict Dq = r->Dq, *par = r->par;
    double k = par[TW_K], sig = par[TW_SIG], h = par[TW_H], b = par[TW_B];
    double ks = k * sig * sig / h, ip = 0.0, rp = 0.0, qn;
    int bad;
    /* The elimination and the back substitution are recurrences: the previous row's
     * value is carried in a register (rp, qn), not reloaded from the array just stored
     * (a store-to-load forwarding on the critical path each row); same operations. */
    for (i = r0; i <= r1; i++) q0[i] = q[i];
    for (i = r0; i <= r1; i++) {
        double rhs_i = W[i] * (sgn[i] * pd[i] - b * Dq[i]);
        if (i == r0 && i > 0) rhs_i += ks * q[i - 1];
        if (i == r1 && i < n - 1) rhs_i += ks * q[i + 1];
        if (i > r0) rhs_i += ks * ip * rp;   /* row i - (-ks / pivot) row i-1 */
        ip = inv_pivot(r, r0, i, ip, ks);
        di[i] = ip;
        rr[i] = rp = rhs_i;
    }
    q[r1] = qn = rr[r1] * di[r1];
    bad = (q0[r1] - qn) * sgn[r1] < 0.0;
    for (i = r1 - 1; i >= r0; i--) {
        q[i] = qn = (rr[i] + ks * qn) * di[i];
        bad |= (q0[i] - qn) * sgn[i] < 0.0;
    }
    return bad;
}

/* Energies of the accepted solve of run r0..r1: W_slip, W_jumpvisc, dE_string */
static void run_energy(relax_ws *r, int r0, int r1, double *Wsl, double *Wjv, double *dEs)
{
    int n = r->n, i;
    const double *restrict q = r->q, *restrict q0 = r->q0, *restrict W = r->W;
    const double *restrict pd = r->pd, *restrict Dq = r->Dq, *par = r->par;
    double k = par[TW_K], sig = par[TW_SIG], h = par[TW_H], b = par[TW_B];
    double ks = k * sig * sig / h;
    double sw = 0.0, sd = 0.0, qh = 0.0, tq = 0.0, des = 0.0, dprev = 0.0, e;
    double qp = q[r0], q0p = q0[r0];
    /* the differences to the node before carried in registers; at i = r0 they are exact
     * zeros (x - x), so the first node adds +0 to des, as the loop that skipped it */
    for (i = r0; i <= r1; i++) {
        double dli = q0[i] - q[i], a1 = q[i] - qp, a0 = q0[i] - q0p;
        sw += W[i] * pd[i] * fabs(dli);
        sd -= W[i] * b * Dq[i] * dli;
        qh += W[i] * dli * dli;
        e = dli - dprev;
        tq += e * e;
        dprev = dli;
        des += a1 * a1 - a0 * a0;
        qp = q[i];
        q0p = q0[i];
    }
    if (r1 < n - 1) {
        double a1 = q[r1 + 1] - q[r1], a0 = q[r1 + 1] - q0[r1];
        tq += dprev * dprev;   /* edge (r1, r1+1) */
        des += a1 * a1 - a0 * a0;
    }
    if (r0 > 0) {
        double a1 = q[r0] - q[r0 - 1], a0 = q0[r0] - q[r0 - 1];
        des += a1 * a1 - a0 * a0;
    } else {
        double d0 = q0[0] - q[0];
        tq -= d0 * d0;           /* no edge (-1, 0) */
    }
    qh = k * qh + ks * tq;
    if (r0 == 0) {
        double d0 = q0[0] - q[0];
        qh += k * sig * d0 * d0;
    }
    if (r1 == n - 1) {
        double dN = q0[n - 1] - q[n - 1];
        qh += k * sig * dN * dN;
    }
    /* the jump's loss 1/2 D^T H D beyond the friction work is dissipated by the sliding
     * too (the work of the driving force above p_d on the slip, which the fast dynamics
     * (20) turns into heat at the contact): slip; only the rolling-kinematics share of the
     * viscous force, b Dq, stays viscous (docs/nonlinear_model.md, energy split) */
    *Wsl += sw + 0.5 * qh;
    *Wjv += sd;
    *dEs += 0.5 * ks * des;
}

/* Grow the committed run r0..r1 (forward elimination still in di, rr) by node
 * j = r1 + 1 and the following nodes, one elimination row each, while the joining node
 * slides in the run's direction sj and moves consistently (the Dirichlet Green's
 * function of the M-matrix is positive, so this equals solving node by node). Returns
 * the new end of the run after back substitution (r1 if no node could be added). */
static int grow_right(relax_ws *r, int r0, int r1, int j, double sj, double k, double sig,
                      double ks, double b, double tiny)
{
    int n = r->n, jj, cur = r1;
    double *q = r->q, *q0 = r->q0, *di = r->di, *rr = r->rr;
    const double *W = r->W, *Dq = r->Dq, *pd = r->pd;
    for (jj = r0; jj <= r1; jj++) q0[jj] = q[jj];
    for (;;) {
        double rhs_j, qj, g, preq, rr_cur = rr[cur];
        int nx;
        if (j + 1 < n && r->A[j + 1]) break;   /* j would merge two runs */
        q0[j] = q[j];
        rr[cur] -= ks * q[j];                   /* row cur: node j becomes an unknown */
        rhs_j = W[j] * (sj * pd[j] - b * Dq[j]);
        if (j < n - 1) rhs_j += ks * q[j + 1];
        di[j] = inv_pivot(r, r0, j, di[cur], ks);
        rr[j] = rhs_j + ks * di[cur] * rr[cur];
        qj = rr[j] * di[j];
        if ((q[j] - qj) * sj < 0.0) {
            rr[cur] = rr_cur;                   /* j would move against friction: undo */
            break;
        }
        r->A[j] = 1; r->S[j] = slide_flag(r, sj); r->sgn[j] = sj;
        cur = j;
        nx = j + 1;
        if (nx >= n) break;
        if (nx == n - 1)
            g = k * W[nx] * q[nx] + k * sig * q[nx] + ks * (q[nx] - qj);
        else
            g = k * W[nx] * q[nx] + ks * (2.0 * q[nx] - qj - q[nx + 1]);
        preq = g * r->iW[nx] + b * Dq[nx];
        if (!(fabs(preq) > slide_limit(r, nx, preq) + tiny)) break;
        if ((preq > 0.0 ? 1.0 : -1.0) != sj) break;
        j = nx;
    }
    if (cur > r1) {
        double qn;   /* carried in a register, as in solve_run */
        q[cur] = qn = rr[cur] * di[cur];
        for (jj = cur - 1; jj >= r0; jj--) q[jj] = qn = (rr[jj] + ks * qn) * di[jj];
    }
    return cur;
}

/* Sliding relaxation, eq. (20) to its fast equilibrium, solved directly: moving nodes
 * satisfy k(q - sigma^2 q'') + b Dq = sign p_d (a tridiagonal solve per contiguous
 * run); a node whose solution moves against its friction force sticks and its run is
 * solved again; nodes whose |p_req| exceeds p_cr join.  Each accepted solve satisfies
 * Pi(q0) - Pi(q1) = 1/2 D^T H D + sum W p_d |D| + sum W b Dq (q0 - q1) exactly. */
static int relax_direct(relax_ws *r, double tiny, int maxit, double *prevbuf, double *Wsl_o,
                        double *Wjv_o, double *dEs_o)
{
    int n = r->n, i, j, jj, nw, it = 0, nsolve = 0;
    double *q = r->q;
    const double *par = r->par, *W = r->W, *Dq = r->Dq;
    double b = par[TW_B], k = par[TW_K], sig = par[TW_SIG];
    double ks = k * sig * sig / par[TW_H];
    double Wsl = 0.0, Wjv = 0.0, dEs = 0.0;
    nw = detect(r, tiny, prevbuf);   /* onset of sliding, (21) > (18) */
    while (nw > 0 && it < maxit) {
        it++;
        i = 0;
        while (i < n) {
            int r0, r1, dd = 0, rejected = 0, skip_solve = 0;
            if (!r->A[i]) {
                i = next_set(r->A, i, n);
                continue;
            }
            r0 = i;
            while (i < n && r->A[i]) {
                if (r->dirty[i]) dd = 1;
                i++;
            }
            r1 = i - 1;
            if (!dd) continue;
            for (;;) {   /* solve the run, let it grow, solve again */
                int bad = 0, grown = 0;
                for (jj = r0; jj <= r1; jj++) r->dirty[jj] = 0;
                if (!skip_solve) {
                    bad = solve_run(r, r0, r1);
                    nsolve++;
                }
                if (bad) {
                    /* nodes that would move against their friction force stick; the
                     * remaining pieces are solved again in the next sweep */
                    for (jj = r0; jj <= r1; jj++) {
                        if ((r->q0[jj] - q[jj]) * r->sgn[jj] < 0.0)
                            r->A[jj] = 0;
                        else
                            r->dirty[jj] = 1;
                        q[jj] = r->q0[jj];
                    }
                    rejected = 1;
                    break;
                }
                if (!skip_solve) run_energy(r, r0, r1, &Wsl, &Wjv, &dEs);
                skip_solve = 0;
                /* neighbours of the run may now exceed p_cr: they join */
                j = r0 - 1;
                if (j >= 0 && !r->A[j]) {
                    double pq = preq_at(q, n, j, W, r->iW, Dq, k, sig, ks, b);
                    if (fabs(pq) > slide_limit(r, j, pq) + tiny) {
                        r->A[j] = 1;
                        r->sgn[j] = pq > 0.0 ? 1.0 : -1.0;
                        r->S[j] = slide_flag(r, r->sgn[j]);
                        grown = 1;
                        r0 = j;
                        while (r0 > 0 && r->A[r0 - 1]) r0--;
                    }
                }
                j = r1 + 1;
                if (j < n && !r->A[j]) {
                    double pq = preq_at(q, n, j, W, r->iW, Dq, k, sig, ks, b);
                    if (fabs(pq) > slide_limit(r, j, pq) + tiny) {
                        double sj = pq > 0.0 ? 1.0 : -1.0;
                        int same = !grown, grew = 0;
                        for (jj = r0; jj <= r1; jj++)
                            if (r->sgn[jj] != sj) same = 0;
                        if (same) {
                            /* growth in one sliding direction: continue the elimination
                             * of the committed solve */
                            int r1n = grow_right(r, r0, r1, j, sj, k, sig, ks, b, tiny);
                            if (r1n > r1) {
                                run_energy(r, r0, r1n, &Wsl, &Wjv, &dEs);
                                nsolve++;
                                r1 = r1n;
                                skip_solve = 1;
                                grew = 1;
                            }
                        }
                        if (grew) {
                            if (nsolve > maxit) break;
                            continue;
                        }
                        r->A[j] = 1; r->S[j] = slide_flag(r, sj);
                        r->sgn[j] = sj;
                        grown = 1;
                        r1 = j;
                        while (r1 < n - 1 && r->A[r1 + 1]) r1++;
                    }
                }
                if (!grown || nsolve > maxit) break;
            }
            i = rejected ? r0 : r1 + 1;
        }
        nw = next_set(r->dirty, 0, n) < n;   /* a dirty node left: another sweep */
    }
    *Wsl_o = Wsl; *Wjv_o = Wjv; *dEs_o = dEs;
    return nsolve;
}

void tw_relax_direct(int n, double *q, const double *Dq, const double *W, const double *pcr,
                     const double *pd, const double *par, unsigned char *A, double *S,
                     double *sgn, double *q0, unsigned char *dirty, double *lo, double *di,
                     double *up, double *rr, double tiny, int maxit, double *res)
{
    relax_ws r;
    int i, uniform = 1;
    /* a test entry point, not on the stepping path: the reciprocal weights and the
     * pivots are made here; lo and up (work of an earlier version) are not needed */
    double *iW = (double *)malloc(4 * (size_t)n * sizeof(double));
    (void)lo; (void)up;
    for (i = 2; i < n - 1; i++)
        if (W[i] != W[1]) uniform = 0;
    if (!iW || !uniform) {
        res[0] = res[1] = res[2] = res[3] = NAN;
        free(iW);
        return;
    }
    for (i = 0; i < n; i++) iW[i] = 1.0 / W[i];
    pivots(n, W, par, iW + n, iW + 2 * n, &r.dgL);
    r.n = n; r.q = q; r.Dq = Dq; r.W = W; r.iW = iW; r.pcr = pcr; r.pd = pd; r.par = par;
    r.A = A; r.dirty = dirty; r.S = S; r.sgn = sgn; r.q0 = q0; r.di = di; r.rr = rr;
    r.ip0 = iW + n; r.ipI = iW + 2 * n; r.prev = NULL;
    res[3] = relax_direct(&r, tiny, maxit, iW + 3 * n, &res[0], &res[1], &res[2]);
    free(iW);
}

/* ---------------------------------------------------------------------------------- */
/* the fast step                                                                      */

/* Sliding relaxation after a step (if enabled), then the per-step outputs. */
static int jump_and_outputs(tw_core *c, double v_hitch_x, double v_hitch_y,
                            double a_hitch_x, double a_hitch_y,
                            double dt, tw_qstat qs, double sp, double cp, int part)
{
    int n = c->n, j, nsub = 0, jumped = 0;
    double *y = c->st + TW_ST_Y, *q = y + 2, *S = y + 2 + n, *acc = c->st + TW_ST_ACC;
    double Wsl = 0.0, Wjv = 0.0, dEs = 0.0, sf = 0.0;
    double *cache = c->cache;
    tw_rhs r;
    if (c->sliding && part != 2) {
        relax_ws ws;
        double u = v_hitch_x * sp - v_hitch_y * cp;
        double l = c->par[TW_L], om = y[1], *restrict Dq = c->Dq;
        const double *restrict x = c->x;
        for (j = 0; j < n; j++) Dq[j] = u + (l - x[j]) * om;
        ws.prev = c->kinetic ? c->prev : NULL;   /* filled by detect */
        ws.n = n; ws.q = q; ws.Dq = c->Dq; ws.W = c->W; ws.iW = c->iW; ws.pcr = c->pcr; ws.pd = c->pd;
        ws.par = c->par; ws.A = c->A; ws.dirty = c->dirty; ws.S = S; ws.sgn = c->sgn;
        ws.q0 = c->q0; ws.di = c->di; ws.rr = c->rr;
        ws.ip0 = c->ip0; ws.ipI = c->ipI; ws.dgL = c->dgL;
        nsub = relax_direct(&ws, 1e-9 * c->pscale, c->maxit, c->prev, &Wsl, &Wjv, &dEs);
        acc[1] += Wjv; acc[2] += Wsl; acc[4] += dEs;
        /* a node slid (a flag S set) exactly when a run was solved: the flags are
         * cleared at the start and set only on activation, which solves its run */
        jumped = nsub > 0;
    }
    if (cache[0] == 2.0 && !jumped) {
        /* unchanged state: the values the step computed at its end */
        r.omdot = cache[4]; r.Fy = cache[5]; r.Mz = cache[6]; r.Pt = cache[7];
        r.Pv = cache[8]; r.Pe = cache[9];
    } else {
        if (jumped) {
            /* the patch moments after the jump and the sliding fraction, one pass */
            const double *restrict W = c->W, *restrict x = c->x;
            double S0 = 0.0, S1 = 0.0, S2 = 0.0, qa = 0.0;
            for (j = 0; j < n; j++) {
                double wq = W[j] * q[j], aq = fabs(q[j]);
                S0 += wq;
                S1 += x[j] * wq;
                S2 += wq * q[j];
                if (aq > qa) qa = aq;
                if (S[j] != 0.0) sf += W[j];
            }
            qs.S0 = S0; qs.S1 = S1; qs.S2 = S2; qs.qa = qa;
            sf /= 2.0 * c->par[TW_A];
        }
        r = moment_sc(c, sp, cp, y[1], q, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    }
    /* cache for the next step: right-hand side at the state after the step */
    cache[0] = 1.0; cache[1] = v_hitch_x; cache[2] = v_hitch_y; cache[3] = a_hitch_y;
    cache[10] = a_hitch_x;
    cache[4] = r.omdot; cache[5] = r.Fy; cache[6] = r.Mz; cache[7] = r.Pt;
    cache[8] = r.Pv; cache[9] = r.Pe;
    /* not jumped: no flag set, sf = 0 (as the sum over no node divided by 2a) */
    if (part == 1) {
        /* Strang, first half: the relaxation's works go to the step's outputs */
        c->carry[0] = Wsl; c->carry[1] = Wjv; c->carry[2] = dEs;
    } else if (part == 2) {
        /* Strang, second half (no relaxation): the step's works over the whole step,
         * the sliding fraction of the step's relaxation */
        Wsl = c->carry[0]; Wjv = c->carry[1]; dEs = c->carry[2];
        dt *= 2.0;
        for (j = 0; j < n; j++)
            if (S[j] != 0.0) sf += c->W[j];
        sf /= 2.0 * c->par[TW_A];
    }
    fill_outputs_sc(c->st + TW_ST_OUT, c->par, n, y[0], sp, cp, y[1], r.omdot, q, qs.qa, r,
                 r.Pv + Wjv / dt, Wsl / dt, dEs / dt, sf, stored_energy_s(c, y[1], q, &qs),
                 a_hitch_x, a_hitch_y);
    return nsub;
}

/* The edge energy flux P_edge at mid-step, for Simpson's rule of W_edge.  P_edge (the
 * advective flux and the tails' terms at R and L, `moment`) varies within a step much
 * more than the other powers: after every relaxation the edge nodes start from their
 * sliding equilibrium, and the trapezoidal rule of P_edge left most of the energy
 * residual (measured: Simpson on P_edge alone took it from 2.5e-4 to 1.45e-4 at M and
 * from 4.3e-4 to 1.9e-4 at the rig, Simpson on P_tow or P_visc changed nothing).  The
 * mid-step state: psi, psidot from the step's cubic Hermite (psi, psidot, psiddot at
 * both ends), q at the EDGE_NODES nodes at each edge by a half-step transport with the
 * kinematics frozen at the quarter step; P_edge reads only those (moment's one-sided
 * edge derivatives), so the patch moments passed are unused. */
#define EDGE_NODES 5
static double edge_flux_mid(tw_core *c, const double *q, double psi, double om, double a0,
                            double psip, double omp, double a1, double v_hitch_x,
                            double v_hitch_y, double a_hitch_x, double a_hitch_y, double dt)
{
    int n = c->n;
    double sq, cq, psq, omq, psh, omh;
    tw_qstat none = {0.0, 0.0, 0.0, 0.0};
    /* cubic Hermite of psi on the step at s = 1/4, 1/2; psidot from psiddot linear */
    psq = (27.0 * psi + 5.0 * psip) / 32.0 + dt * (9.0 * om - 3.0 * omp) / 64.0;
    psh = 0.5 * (psi + psip) + 0.125 * dt * (om - omp);
    omq = om + 0.25 * dt * a0 + 0.03125 * dt * (a1 - a0);
    omh = om + 0.5 * dt * a0 + 0.125 * dt * (a1 - a0);
    sq = sin(psq); cq = cos(psq);
    sl_transport(c, q, c->q0, v_hitch_x * sq - v_hitch_y * cq, v_hitch_x * cq + v_hitch_y * sq,
                 omq, 0.5 * dt, EDGE_NODES, n - EDGE_NODES, NULL);
    return moment(c, psh, omh, c->q0, &none, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y).Pe;
}

/* One step of the fast scheme: semi-Lagrangian transport of q along the exact
 * (mid-step frozen) characteristics, a Hermite predictor-corrector step of the
 * rigid-body ODE (1'), trapezoidal energy accumulators, then the direct relaxation. */
static int fast_step(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                     double a_hitch_y, double dt, int part)
{
    int n = c->n, ps;
    double *y = c->st + TW_ST_Y, *q = y + 2, *acc = c->st + TW_ST_ACC, *cache = c->cache;
    const double *cf = c->cf;
    double psi = y[0], om = y[1], a0, Pt0, Pv0, Pe0, psip, omp, psim, omm, a1 = 0.0, Pem;
    double spn, cpn;
    tw_rhs r;
    tw_qstat qs;
    if (cache[0] == 1.0 && cache[1] == v_hitch_x && cache[2] == v_hitch_y
        && cache[3] == a_hitch_y && cache[10] == a_hitch_x) {
        a0 = cache[4]; Pt0 = cache[7]; Pv0 = cache[8]; Pe0 = cache[9];
    } else {
        qs = q_stats(c, q);
        r = moment(c, psi, om, q, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
        a0 = r.omdot; Pt0 = r.Pt; Pv0 = r.Pv; Pe0 = r.Pe;
    }
    /* predictor (Taylor) and mid-step values */
    psip = psi + dt * om + cf[0] * dt * dt * a0;
    omp = om + dt * a0;
    psim = psi + 0.5 * dt * om + cf[1] * dt * dt * a0;
    omm = om + 0.5 * dt * a0;
    for (ps = 0; ps < c->passes; ps++) {
        double sp = sin(psim), cp = cos(psim);
        sl_transport(c, q, c->qn, v_hitch_x * sp - v_hitch_y * cp,
                     v_hitch_x * cp + v_hitch_y * sp, omm, dt, n, n, &qs);
        r = moment(c, psip, omp, c->qn, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
        a1 = r.omdot;
        /* corrector (Hermite quadrature for psi, trapezoid for psidot) */
        omp = om + 0.5 * dt * (a0 + a1);
        psip = psi + dt * om + dt * dt * (cf[2] * a0 + cf[3] * a1);
        psim = psi + 0.5 * dt * om + dt * dt * (a0 / 8.0 + (a1 - a0) / 48.0);
        omm = om + 0.5 * dt * a0 + dt * (a1 - a0) / 8.0;
    }
    Pem = edge_flux_mid(c, q, psi, om, a0, psip, omp, a1, v_hitch_x, v_hitch_y, a_hitch_x,
                        a_hitch_y, dt);
    y[0] = psip; y[1] = omp;
    memcpy(q, c->qn, (size_t)n * sizeof *q);
    /* qs: the stats of qn = q; sin, cos of the new psi once for the step's end (this
     * moment, the relaxation's Dq, the moment after a jump and the outputs) */
    spn = sin(y[0]); cpn = cos(y[0]);
    r = moment_sc(c, spn, cpn, y[1], q, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    cache[0] = 2.0;
    cache[4] = r.omdot; cache[5] = r.Fy; cache[6] = r.Mz; cache[7] = r.Pt; cache[8] = r.Pv;
    cache[9] = r.Pe;
    acc[0] += 0.5 * dt * (Pt0 + r.Pt);
    acc[1] += 0.5 * dt * (Pv0 + r.Pv);
    acc[3] += dt / 6.0 * (Pe0 + 4.0 * Pem + r.Pe);   /* Simpson: edge_flux_mid */
    return jump_and_outputs(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dt, qs, spn, cpn,
                            part);
}

/* ---------------------------------------------------------------------------------- */
/* the error estimate (issue 25; docs/nonlinear_model.md, "The error estimate")        */

static double *stats_of(tw_core *c) { return c->st + TW_ST_Y + 2 + 2 * (size_t)c->n; }
static const double *cstats_of(const tw_core *c)
{
    return c->st + TW_ST_Y + 2 + 2 * (size_t)c->n;
}
static double *ctrl_of(tw_core *c) { return c->st + c->nbase; }

/* the run's statistics after a step of dt (right-point sums: the run and its companion
 * use the same rule, and the estimate compares them) */
static void stats_update(tw_core *c, double dt)
{
    double *sv = stats_of(c), psi = c->st[TW_ST_OUT], F = c->st[TW_ST_OUT + 4];
    sv[TW_STAT_T] += dt;
    if (fabs(psi) > sv[TW_STAT_PSIMAX]) sv[TW_STAT_PSIMAX] = fabs(psi);
    sv[TW_STAT_PSI2] += dt * psi * psi;
    if (fabs(F) > sv[TW_STAT_FMAX]) sv[TW_STAT_FMAX] = fabs(F);
    sv[TW_STAT_F2] += dt * F * F;
}

static void stats_start(tw_core *c)
{
    double *sv = stats_of(c);
    memset(sv, 0, TW_NSTAT * sizeof(double));
    sv[TW_STAT_PSIMAX] = fabs(c->st[TW_ST_OUT]);
    sv[TW_STAT_FMAX] = fabs(c->st[TW_ST_OUT + 4]);
}

/* the companion's step: twice the run's, within the rigid-body step's stability bound */
static double comp_dt(const tw_core *c)
{
    double d = 2.0 * c->st[TW_ST_DT];
    return d <= c->dt_stab ? d : c->st[TW_ST_DT];
}

/* Advance the companion to the run's grid time (within half its step), with the run's
 * inputs; its step follows the run's (its grid restarts where the run's dt changed).  A
 * companion that fails (non-finite) stops; the estimate then says the run diverged. */
static void comp_follow(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                        double a_hitch_y)
{
    tw_core *k = c->comp;
    double *ks, t, dtc;
    if (!k || !c->est_on) return;
    ks = k->st;
    dtc = comp_dt(c);
    if (ks[TW_ST_DT] != dtc) {
        ks[TW_ST_TBASE] = grid_time(ks);
        ks[TW_ST_I] = 0.0;
        ks[TW_ST_DT] = dtc;
    }
    t = grid_time(c->st);
    while (ks[TW_ST_STATUS] == 0.0 && grid_time(ks) + 0.5 * dtc <= t + 1e-9 * dtc) {
        tw_step_impl(k, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dtc);
        ks[TW_ST_I] += 1.0;
        ks[TW_ST_NSTEPS] += 1.0;
        if (!(isfinite(ks[TW_ST_Y]) && isfinite(ks[TW_ST_Y + 1])
              && isfinite(ks[TW_ST_OUT + 4]) && isfinite(ks[TW_ST_ACC + 2]))) {
            ks[TW_ST_STATUS] = 1.0;
            break;
        }
        stats_update(k, dtc);
    }
}

/* |a - b| / max(|b|, floor) */
static double rel(double a, double b, double floor)
{
    double s = fabs(b) > floor ? fabs(b) : floor;
    return s > 0.0 ? fabs(a - b) / s : 0.0;
}

double tw_error_estimate(const tw_core *c, double *e)
{
    const tw_core *k = c->comp;
    const double *f, *g, *af = c->st + TW_ST_ACC, *ag;
    double r, d, ep, eF, eS, Tf, Tg, Pf, Pg, Df, worst;
    if (e) e[0] = e[1] = e[2] = -1.0;
    if (!k || !c->est_on) return -1.0;
    if (k->st[TW_ST_STATUS] != 0.0) {
        /* the companion diverged where the run did not: nothing is converged */
        if (e) e[0] = e[1] = e[2] = HUGE_VAL;
        return HUGE_VAL;
    }
    f = cstats_of(c); g = cstats_of(k); ag = k->st + TW_ST_ACC;
    Tf = f[TW_STAT_T]; Tg = g[TW_STAT_T];
    if (!(Tf > 0.0 && Tg > 0.0)) {
        if (e) e[0] = e[1] = e[2] = 0.0;
        return 0.0;
    }
    /* first order in the mesh and the step refined together by r (2 for odd n): the
     * error of the run is (Q_companion - Q_run) / (r - 1) */
    r = (double)(c->n - 1) / (double)(k->n - 1);
    d = r - 1.0;
    ep = rel(g[TW_STAT_PSIMAX], f[TW_STAT_PSIMAX], 1e-6);
    {
        double e2 = rel(sqrt(g[TW_STAT_PSI2] / Tg), sqrt(f[TW_STAT_PSI2] / Tf), 1e-6);
        if (e2 > ep) ep = e2;
    }
    eF = rel(g[TW_STAT_FMAX], f[TW_STAT_FMAX], 1e-6 * c->fref);
    {
        double e2 = rel(sqrt(g[TW_STAT_F2] / Tg), sqrt(f[TW_STAT_F2] / Tf), 1e-6 * c->fref);
        if (e2 > eF) eF = e2;
    }
    /* the mean slip power, against at least 5 % of the mean dissipated power (a slip
     * power that is a sliver of the dissipation has no relative accuracy to speak of) */
    Pf = af[2] / Tf; Pg = ag[2] / Tg; Df = (af[1] + af[2]) / Tf;
    eS = rel(Pg, Pf, 0.05 * Df);
    ep /= d; eF /= d; eS /= d;
    if (e) { e[0] = ep; e[1] = eF; e[2] = eS; }
    worst = ep > eF ? ep : eF;
    return eS > worst ? eS : worst;
}

int tw_set_accuracy(tw_core *c, double acc, int estimate, int auto_mesh, double v_mesh)
{
    if (!(isfinite(acc) && acc > 0.0 && acc < 1.0)) {
        snprintf(c->msg, TW_MSG, "option 'accuracy' = %g is out of range: accuracy (the "
                 "relative accuracy asked for) must be in (0, 1)", acc);
        return TW_ERROR;
    }
    if (!(isfinite(v_mesh) && v_mesh >= 0.0)) {
        snprintf(c->msg, TW_MSG, "option 'v_min' = %g is out of range: it must be finite "
                 "and >= 0", v_mesh);
        return TW_ERROR;
    }
    c->acc = acc;
    /* below TW_COMP_MIN_N nodes there is no companion: no estimate (-1) */
    c->est_on = estimate && c->comp ? 1 : 0;
    c->auto_mesh = auto_mesh ? 1 : 0;
    c->v_mesh = v_mesh;
    return TW_OK;
}

/* One step of the fast scheme.  TW_SPLIT_LIE (the default): the transport and rigid-body
 * step over dt, then the relaxation (a first-order splitting).  TW_SPLIT_STRANG: half a
 * step, the relaxation, half a step (the relaxation at mid-step, Strang's symmetric
 * splitting; two transports per step; docs/nonlinear_model.md, "the splitting"). */
int tw_step_impl(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                 double a_hitch_y, double dt)
{
    int ns;
    if (c->splitting != TW_SPLIT_STRANG || !c->sliding)
        return fast_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dt, 0);
    ns = fast_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, 0.5 * dt, 1);
    return ns + fast_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, 0.5 * dt, 2);
}

int tw_set_splitting(tw_core *c, int splitting)
{
    if (splitting != TW_SPLIT_LIE && splitting != TW_SPLIT_STRANG) {
        snprintf(c->msg, TW_MSG, "splitting = %d is not valid: 0 (Lie, the default) or 1 "
                 "(Strang)", splitting);
        return TW_ERROR;
    }
    c->splitting = splitting;
    return TW_OK;
}

int tw_splitting(const tw_core *c) { return c->splitting; }

static int finite_state(const tw_core *c)
{
    const double *y = c->st + TW_ST_Y, *out = c->st + TW_ST_OUT;
    int j;
    for (j = 0; j < c->n + 2; j++)
        if (!isfinite(y[j])) return 0;
    for (j = 0; j < TW_NOUT; j++)
        if (!isfinite(out[j])) return 0;
    return 1;
}

int tw_grid_step(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                 double a_hitch_y)
{
    double *st = c->st;
    if (st[TW_ST_STATUS] != 0.0) {
        snprintf(c->msg, TW_MSG, "attempt to step on a failed solver (non-finite state at "
                 "t = %g s): set a saved state first", grid_time(st));
        return TW_ERROR;
    }
    tw_follow_speed(c, tw_speed(v_hitch_x, v_hitch_y));
    tw_step_impl(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, st[TW_ST_DT]);
    st[TW_ST_I] += 1.0;
    st[TW_ST_NSTEPS] += 1.0;
    if (!finite_state(c)) {
        st[TW_ST_STATUS] = 1.0;
        snprintf(c->msg, TW_MSG, "non-finite state in the nonlinear solver at t = %g s",
                 grid_time(st));
        return TW_ERROR;
    }
    stats_update(c, st[TW_ST_DT]);
    comp_follow(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    return TW_OK;
}

long tw_run(tw_core *c, long nsteps, long every, double *rec, double v_hitch_x,
            double v_hitch_y, double a_hitch_x, double a_hitch_y, long *nrel)
{
    long s, r = 0;
    const double *out = c->st + TW_ST_OUT, *y = c->st + TW_ST_Y;
    double dt;
    tw_follow_speed(c, tw_speed(v_hitch_x, v_hitch_y));
    dt = c->st[TW_ST_DT];
    for (s = 0; s < nsteps; s++) {
        *nrel += tw_step_impl(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dt);
        if (!(isfinite(y[0]) && isfinite(y[1]) && isfinite(out[14]))) return -(s + 1);
        /* the step counter advances here, so that the companion sees the run's time */
        c->st[TW_ST_I] += 1.0;
        c->st[TW_ST_NSTEPS] += 1.0;
        stats_update(c, dt);
        comp_follow(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
        if ((s + 1) % every == 0) {
            memcpy(rec + r * TW_NOUT, out, TW_NOUT * sizeof(double));
            r++;
        }
    }
    return nsteps;
}

/* ---------------------------------------------------------------------------------- */
/* the communication-point driver (towedwheel.cosim)                                  */

/* buf = [t, outputs, W_tow, W_visc, W_slip, W_edge, W_string, E, q(xi a)] */
void tw_snapshot(double *buf, double t, const double *out, const double *acc,
                 const double *q, int n, const double *x)
{
    int j, m, k = 1 + TW_NOUT;
    double a = x[n - 1], h = (x[n - 1] - x[0]) / (n - 1);
    buf[0] = t;
    for (j = 0; j < TW_NOUT; j++) buf[1 + j] = out[j];
    for (j = 0; j < 5; j++) buf[k + j] = acc[j];
    buf[k + 5] = out[14];
    buf[k + TW_NE + TW_NPROF] = 0.0;   /* psi_rel: set by the driver (needs the inputs) */
    for (m = 0; m < TW_NPROF; m++) {
        /* xi as numpy.linspace(-1, 1, 11) */
        double xi = (m == TW_NPROF - 1) ? 1.0 : m * (2.0 / (TW_NPROF - 1)) + (-1.0);
        double pos = (xi * a - x[0]) / h, th;
        int i = (int)pos;
        if (i >= n - 1) i = n - 2;
        if (i < 0) i = 0;
        th = pos - i;
        buf[k + TW_NE + m] = (1.0 - th) * q[i] + th * q[i + 1];
    }
}

/* outputs at t between snapshots s0 (t0) and s1 (t1): cubic Hermite for psi (with
 * psidot) and psidot (with psiddot), linear for the rest */
void tw_hermite(double *y, const double *s0, const double *s1, double t)
{
    double t0 = s0[0], t1 = s1[0], hs, th, h00, h10, h01, h11, om1;
    int j;
    const int ipsi = 0, iom = 1, iacc = 16;
    if (t1 <= t0) {
        for (j = 0; j < TW_NY; j++) y[j] = s1[1 + j];
        return;
    }
    hs = t1 - t0;
    th = (t - t0) / hs;
    for (j = 0; j < TW_NY; j++) y[j] = s0[1 + j] + th * (s1[1 + j] - s0[1 + j]);
    om1 = 1.0 - th;
    h00 = (1.0 + 2.0 * th) * (om1 * om1);
    h10 = th * (om1 * om1);
    h01 = th * th * (3.0 - 2.0 * th);
    h11 = th * th * (th - 1.0);
    y[ipsi] = h00 * s0[1 + ipsi] + h10 * hs * s0[1 + iom] + h01 * s1[1 + ipsi]
        + h11 * hs * s1[1 + iom];
    y[iom] = h00 * s0[1 + iom] + h10 * hs * s0[1 + iacc] + h01 * s1[1 + iom]
        + h11 * hs * s1[1 + iacc];
}

static void snap_current(tw_core *c, double *buf)
{
    double *st = c->st;
    tw_snapshot(buf, grid_time(st), st + TW_ST_OUT, st + TW_ST_ACC, st + TW_ST_Y + 2, c->n,
                c->x);
}

void tw_driver_reset(tw_core *c, double t_comm)
{
    double *st = c->st;
    st[TW_ST_TCOMM] = t_comm;
    snap_current(c, st + TW_ST_SPREV);
    memcpy(st + TW_ST_SCURR, st + TW_ST_SPREV, TW_NSNAP * sizeof(double));
    memcpy(st + TW_ST_YOUT, st + TW_ST_SCURR + 1, TW_NY * sizeof(double));
    st[TW_ST_YOUT + TW_IPSIREL] = wrap_pi(st[TW_ST_YOUT] - st[TW_ST_HDIR]);
}

int tw_core_start(tw_core *c, double t0, double psi0, double psidot0, const double *q0,
                  double v_hitch_x, double v_hitch_y, double a_hitch_x, double a_hitch_y,
                  double dt)
{
    int n = c->n, j;
    double *st = c->st, *y = st + TW_ST_Y;
    tw_rhs r;
    tw_qstat qs;
    memset(st, 0, c->nst * sizeof(double));
    memset(c->cache, 0, sizeof c->cache);
    if (!isfinite(psi0) || !isfinite(psidot0)) {
        snprintf(c->msg, TW_MSG, "initial value '%s' = %g is not finite: %s must be a "
                 "finite real number", isfinite(psi0) ? "psidot0" : "psi0",
                 isfinite(psi0) ? psidot0 : psi0, isfinite(psi0) ? "psidot0" : "psi0");
        return TW_ERROR;
    }
    if (!(isfinite(dt) && dt > 0.0)) {
        snprintf(c->msg, TW_MSG, "time step dt = %g must be finite and > 0", dt);
        return TW_ERROR;
    }
    if (tw_check_inputs(v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, c->msg, TW_MSG) != TW_OK)
        return TW_ERROR;
    y[0] = psi0;
    y[1] = psidot0;
    if (q0)
        for (j = 0; j < n; j++) y[2 + j] = q0[j];
    st[TW_ST_TBASE] = t0;
    st[TW_ST_DT] = dt;
    /* step rule off (cfl = 0) until tw_set_step_rule */
    st[TW_ST_VDT] = tw_speed(v_hitch_x, v_hitch_y);
    st[TW_ST_HDIR] = hitch_dir(v_hitch_x, v_hitch_y, 0.0);
    qs = q_stats(c, y + 2);
    st[TW_ST_E0] = stored_energy_s(c, y[1], y + 2, &qs);
    /* initial outputs: the right-hand side at the initial state */
    r = moment(c, y[0], y[1], y + 2, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    fill_outputs(st + TW_ST_OUT, c->par, n, y[0], y[1], r.omdot, y + 2, qs.qa, r, r.Pv, 0.0, 0.0,
                 0.0, st[TW_ST_E0], a_hitch_x, a_hitch_y);
    tw_driver_reset(c, t0);
    stats_start(c);
    if (c->comp) {
        /* the companion from the same initial state (q sampled on its mesh, linear) */
        tw_core *k = c->comp;
        double *kq, kdt;
        int rc;
        double *ct = ctrl_of(c);
        ct[TW_CT_ACC] = c->acc; ct[TW_CT_ON] = c->est_on; ct[TW_CT_WARNED] = 0.0;
        ct[TW_CT_AUTO] = c->auto_mesh; ct[TW_CT_VMESH] = c->v_mesh; ct[TW_CT_RWARNED] = 0.0;
        kdt = 2.0 * dt <= c->dt_stab ? 2.0 * dt : dt;
        rc = tw_core_start(k, t0, psi0, psidot0, NULL, v_hitch_x, v_hitch_y, a_hitch_x,
                           a_hitch_y, kdt);
        if (rc != TW_OK) return rc;
        if (q0) {
            tw_qstat kqs;
            kq = k->st + TW_ST_Y + 2;
            for (j = 0; j < k->n; j++) {
                double pos = (k->x[j] - c->x[0]) / c->par[TW_H], th;
                int i0 = (int)pos;
                if (i0 >= n - 1) i0 = n - 2;
                if (i0 < 0) i0 = 0;
                th = pos - i0;
                kq[j] = (1.0 - th) * q0[i0] + th * q0[i0 + 1];
            }
            /* its initial energy and outputs from that q (as tw_core_start) */
            kqs = q_stats(k, kq);
            k->st[TW_ST_E0] = stored_energy_s(k, psidot0, kq, &kqs);
            r = moment(k, psi0, psidot0, kq, &kqs, v_hitch_x, v_hitch_y, a_hitch_x,
                       a_hitch_y);
            fill_outputs(k->st + TW_ST_OUT, k->par, k->n, psi0, psidot0, r.omdot, kq,
                         kqs.qa, r, r.Pv, 0.0, 0.0, 0.0, k->st[TW_ST_E0], a_hitch_x,
                         a_hitch_y);
            stats_start(k);
        }
    }
    c->msg[0] = '\0';
    return TW_OK;
}

void tw_driver_differentiate(tw_core *c, int on)
{
    c->st[TW_ST_DIFF] = on ? 1.0 : 0.0;
}

/* The accuracy monitor after a doStep from t over h (the energy balance of
 * docs/nonlinear_model.md section 6 at the new grid point):
 * - a runaway state, whose energy error exceeds both the dissipated energy and the energy
 *   put in (E0 + |W_tow|), is discarded: the state before the doStep is restored;
 * - an energy error above etol times the dissipated energy (but at least TW_MONITOR_FLOOR
 *   of the tyre's energy at its friction limit) answers TW_WARNING, once. */
static int monitor(tw_core *c, double t, double h, double speed)
{
    double *st = c->st, D, scale, err = tw_energy_error(c, &D, &scale);
    double input = fabs(st[TW_ST_E0]) + fabs(st[TW_ST_ACC]);
    double floor = 1e-9 * scale;
    if (err > floor && err > D && err > input) {
        double tf = grid_time(st);
        memcpy(st, c->backup, c->nst * sizeof(double));
        tw_state_changed(c);
        snprintf(c->msg, TW_MSG, "runaway state at t = %g s: the energy balance is off by "
                 "%.3g J, more than the energy dissipated (%.3g J) and put in (%.3g J); "
                 "doStep from t = %.17g, h = %.17g not taken, the state before it is kept",
                 tf, err, D, input, t, h);
        return TW_DISCARD;
    }
    if (c->comp && c->est_on) {
        /* the error estimate against the accuracy asked for; then the speed range the
         * mesh was chosen for (warned once each) */
        double *ct = ctrl_of(c), e[3], worst = tw_error_estimate(c, e);
        /* judged once the run has lasted TW_EST_SETTLE natural periods: the estimate is
         * of the run's means so far, and a start-up transient dominates them before (the
         * rig from rest into a sway: 3.6 % at one period, 1.5 % from ten on) */
        if (ct[TW_CT_WARNED] == 0.0 && worst > c->acc
            && cstats_of(c)[TW_STAT_T] >= TW_EST_SETTLE * TW_2PI / c->omega_n) {
            static const char *const what[3] = {"psi", "the lateral force F_y",
                                                "the mean slip power"};
            int w = e[0] >= e[1] && e[0] >= e[2] ? 0 : (e[1] >= e[2] ? 1 : 2);
            ct[TW_CT_WARNED] = 1.0;
            if (c->comp->st[TW_ST_STATUS] != 0.0)
                snprintf(c->msg, TW_MSG, "error estimate: the companion run (n = %d, dt = "
                         "%.3g s) diverged at t = %g s while this run (n = %d) did not: "
                         "the results are not converged; raise n or lower dt (warned "
                         "once)", c->comp->n, c->comp->st[TW_ST_DT],
                         grid_time(c->comp->st), c->n);
            else
                snprintf(c->msg, TW_MSG, "error estimate %.3g of %s at t = %g s is above "
                         "accuracy = %g (estimates: psi %.3g, F_y %.3g, slip power %.3g; n "
                         "= %d, dt = %.3g s): the results are less accurate than asked "
                         "for; set n = 0 and dt = 0 (the rule), or raise n, lower dt "
                         "(warned once)", worst, what[w], grid_time(st), c->acc, e[0],
                         e[1], e[2], c->n, st[TW_ST_DT]);
            return TW_WARNING;
        }
        if (ct[TW_CT_AUTO] != 0.0 && ct[TW_CT_RWARNED] == 0.0) {
            int need = rule_n(c->omega_n, c->par[TW_A], speed, c->acc);
            if (need > c->n) {
                ct[TW_CT_RWARNED] = 1.0;
                snprintf(c->msg, TW_MSG, "the hitch speed %g m/s at t = %g s is below the "
                         "speed range the mesh was chosen for (n = %d from v_min = %g m/s; "
                         "the rule asks for n = %d here): the results may be less accurate "
                         "than asked for (accuracy = %g); declare the slowest speed in "
                         "v_min (warned once)", speed, grid_time(st), c->n,
                         ct[TW_CT_VMESH], need, c->acc);
                return TW_WARNING;
            }
        }
    }
    if (c->etol > 0.0 && st[TW_ST_WARNED] == 0.0
        && err > c->etol * (D > c->efloor ? D : c->efloor) + floor) {
        st[TW_ST_WARNED] = 1.0;
        snprintf(c->msg, TW_MSG, "energy residual %.3g J at t = %g s is %.3g of the "
                 "dissipated energy %.3g J, above energy_tolerance = %g: the results are less "
                 "accurate than asked for; lower dt or cfl, or raise n (warned once)", err,
                 grid_time(st), D > 0.0 ? err / D : HUGE_VAL, D, c->etol);
        return TW_WARNING;
    }
    return TW_OK;
}

int tw_driver_do_step(tw_core *c, double t, double h, double v_hitch_x, double v_hitch_y,
                      double a_hitch_x, double a_hitch_y)
{
    double *st = c->st, tol, t_end, eps, tc = st[TW_ST_TCOMM];
    if (tw_check_inputs(v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, c->msg, TW_MSG) != TW_OK)
        return TW_DISCARD;
    if (!(isfinite(h) && h >= 0.0)) {
        snprintf(c->msg, TW_MSG, "communication step size h = %g must be finite and >= 0", h);
        return TW_DISCARD;
    }
    tol = 1e-9 * (fabs(tc) > 1.0 ? fabs(tc) : 1.0);
    if (tol < 1e-9 * h) tol = 1e-9 * h;
    if (!(isfinite(t) && fabs(t - tc) <= tol)) {
        snprintf(c->msg, TW_MSG, "doStep current time t = %.17g does not match the FMU's "
                 "time %.17g (set a saved state to go back in time)", t, tc);
        return TW_DISCARD;
    }
    if (st[TW_ST_STATUS] != 0.0) {
        snprintf(c->msg, TW_MSG, "the solver failed (non-finite state at t = %g s): set a "
                 "saved state to go on", grid_time(st));
        return TW_ERROR;
    }
    if (st[TW_ST_CFL] > 0.0) {
        /* the step follows the speed: refuse a speed whose step would need more work than
         * the bound (the input is rejected, the state unchanged) */
        double speed = tw_speed(v_hitch_x, v_hitch_y);
        char why[TW_MSG / 2];
        if (tw_check_step(c, speed, 0.0, st[TW_ST_CFL], st[TW_ST_DTMAX], why, sizeof why)
            != TW_OK) {
            snprintf(c->msg, TW_MSG, "inputs 'v_hitch_x' = %g, 'v_hitch_y' = %g rejected: %s",
                     v_hitch_x, v_hitch_y, why);
            return TW_DISCARD;
        }
    }
    memcpy(c->backup, st, c->nst * sizeof(double));   /* restored if the step fails */
    /* psi_rel is relative to the velocity held over this step (the last defined
     * direction at standstill) */
    if (st[TW_ST_DIFF] != 0.0) {
        /* the acceleration from the held velocities (the inputs' accelerations unused):
         * the difference quotient over the previous communication step; a step at the
         * same time (h = 0 before it) keeps the last estimate */
        double dtc = t - st[TW_ST_TPREV], ax = st[TW_ST_AEX], ay = st[TW_ST_AEY];
        int take = st[TW_ST_DIFF] == 1.0 || dtc > 0.0;
        if (st[TW_ST_DIFF] == 2.0 && dtc > 0.0) {
            ax = (v_hitch_x - st[TW_ST_VPX]) / dtc;
            ay = (v_hitch_y - st[TW_ST_VPY]) / dtc;
        }
        if (tw_check_inputs(v_hitch_x, v_hitch_y, ax, ay, c->msg, TW_MSG) != TW_OK)
            return TW_DISCARD;
        a_hitch_x = ax;
        a_hitch_y = ay;
        if (take) {
            st[TW_ST_VPX] = v_hitch_x; st[TW_ST_VPY] = v_hitch_y; st[TW_ST_TPREV] = t;
            st[TW_ST_AEX] = ax; st[TW_ST_AEY] = ay;
            st[TW_ST_DIFF] = 2.0;
        }
    }
    st[TW_ST_HDIR] = hitch_dir(v_hitch_x, v_hitch_y, st[TW_ST_HDIR]);
    t_end = t + h;   /* the master's clock: no drift from summing h */
    eps = 1e-12 * (fabs(t_end) > 1.0 ? fabs(t_end) : 1.0);
    while (grid_time(st) < t_end - eps) {
        if (tw_grid_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y) != TW_OK) {
            /* a non-finite state: the step is not taken, the state before it is kept */
            double tf = grid_time(st);
            memcpy(st, c->backup, c->nst * sizeof(double));
            tw_state_changed(c);
            snprintf(c->msg, TW_MSG, "non-finite state in the nonlinear solver at t = %g s "
                     "(doStep from t = %.17g, h = %.17g not taken; the state before it is "
                     "kept)", tf, t, h);
            return TW_DISCARD;
        }
        memcpy(st + TW_ST_SPREV, st + TW_ST_SCURR, TW_NSNAP * sizeof(double));
        snap_current(c, st + TW_ST_SCURR);
    }
    st[TW_ST_TCOMM] = t_end;
    tw_hermite(st + TW_ST_YOUT, st + TW_ST_SPREV, st + TW_ST_SCURR, t_end);
    st[TW_ST_YOUT + TW_IPSIREL] = wrap_pi(st[TW_ST_YOUT] - st[TW_ST_HDIR]);
    return monitor(c, t, h, tw_speed(v_hitch_x, v_hitch_y));
}
