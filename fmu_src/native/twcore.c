/* twcore.c: the instance of towedwheel's compiled core (C99) and its communication-point
 * driver: the validation of parameters and inputs, creation and views, eq. (8)'s S, the
 * start of a run, the driver of towedwheel.cosim.CoSimDriver (tw_driver_do_step: grid
 * steps with the inputs held, the outputs interpolated at the communication time), its
 * accuracy monitor and the error estimator's companion run.  The step itself is in
 * tw_step.c, the transport in tw_transport.c, the relaxation in tw_relax.c, the step
 * rule in tw_rule.c, the state's checks in tw_state.c (tw_internal.h: what they share).
 * See fmu_src/native/README.md for the equations and docs/nonlinear_model.md for their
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
#include "tw_internal.h"
#include "tw_vars.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------------------------- */
/* validation                                                                         */

/* a value against its row of the generated table (twf_check_value: the messages of
 * towedwheel.fields.check_number, as towedwheel.nonlinear.options.check_inputs and
 * check_solver_params give them) */
static int check_var(int vr, double x, const char *kind, char *err, size_t errlen)
{
    return twf_check_value(&TW_VARS[vr], x, kind, err, errlen) ? TW_OK : TW_ERROR;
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
    if (p->m * p->l_c * p->l_c > p->J_A * (1.0 + 1e-12)) {
        /* the library's check (towedwheel.params.TowedWheelParams, the same message):
         * J_A is about the king pin, so it holds at least m l_c^2 (before probe24d the
         * native FMUs ran J_A = 1e-5 kg m^2 with m = 10 kg at l_c = 0.1 m, refused by
         * the library and TowedWheel.fmu) */
        if (err)
            snprintf(err, errlen, "parameter 'm' = %g is out of range: m (mass of the "
                     "towed structure, kg) must be in [0, J_A/l_c^2] = [0, %g] "
                     "(parallel-axis theorem, J_A >= m l_c^2)", p->m,
                     p->J_A / (p->l_c * p->l_c));
        return TW_ERROR;
    }
    if (!(p->sigma > 0.0)) {
        if (err)
            snprintf(err, errlen, "parameter 'sigma' = %g is out of range: sigma (relaxation "
                     "length of the tyre, m) must be in (0, 100] for the nonlinear solver "
                     "(the tails (5) and the no-kink conditions need sigma > 0)", p->sigma);
        return TW_ERROR;
    }
    if (!twf_in_range(&TW_VARS[TW_VR_n], (double)n)) {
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
 * eq. (9)'s damping rate (2 b S + b_t)/J_A (the one home of S in C; towedwheel.params
 * has the Python one, tests/test_eq8.py checks that the two agree) */
double tw_eq8_S(const tw_params *p)
{
    double l = p->l, a = p->a, sg = p->sigma;
    return a * (l * l + a * a / 3.0) + sg * (l * l + a * a + a * sg);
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
    c->nrej = (unsigned char *)calloc((size_t)n, 1);
    if (!(c->x && c->W && c->iW && c->prev && c->pcr && c->pd && c->st && c->qn && c->Dq && c->q0 && c->ip0 &&
          c->di && c->ipI && c->rr && c->sgn && c->A && c->dirty && c->nrej && c->backup)) {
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
    twi_pivots(n, c->W, c->par, c->ip0, c->ipI, &c->dgL, &c->ks);
    {
        /* eq. (8): omega_n^2 = (2k/J_A) S; eq. (9): 2 zeta omega_n = (2 b S + b_t)/J_A */
        double S = tw_eq8_S(p);
        c->omega_n = sqrt(2.0 * p->k / p->J_A * S);
        c->cdamp = (2.0 * p->b * S + p->b_t) / p->J_A;
        c->dt_stab = tw_stable_dt(c->omega_n, c->cdamp);
    }
    c->etol = 5e-3;       /* towedwheel.nonlinear.options.ENERGY_TOLERANCE, the default
                           * of SolverOptions.energy_tolerance */
    /* the monitor's smallest reference energy (TW_MONITOR_FLOOR) */
    c->efloor = TW_MONITOR_FLOOR * (p->mu_s * p->F_z) * (p->mu_s * p->F_z)
                / (4.0 * p->k * (p->a + p->sigma));
    c->passes = 1;         /* transport passes */
    c->books = 1;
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
        /* the companion's works but W_slip are read by nothing (tw_error_estimate: psi,
         * F_y, W_slip; the monitor: the run's balance); their bookkeeping (the mid-step
         * edge transport, a moment before each relaxation) was a fifth of the companion's
         * instructions at n = 49 and a tenth at n = 97: not done */
        c->comp->books = 0;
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
    free(c->sgn); free(c->A); free(c->dirty); free(c->nrej); free(c->backup);
    free(c);
}

int tw_n(const tw_core *c) { return c->n; }
long tw_relax_capped(const tw_core *c) { return c->ncap; }

int tw_set_relax_cap(tw_core *c, int maxit)
{
    if (maxit < 1) {
        snprintf(c->msg, TW_MSG, "relaxation cap maxit = %d is not valid: an integer >= 1 "
                 "(n + 1 = %d by default)", maxit, c->n + 1);
        return TW_ERROR;
    }
    c->maxit = maxit;
    return TW_OK;
}
const char *tw_message(const tw_core *c) { return c->msg; }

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


/* |V|: the one definition of the hitch speed (Python's math.hypot can differ from the C
 * library's by an ulp, and the grid step is chosen from it) */
double tw_speed(double v_hitch_x, double v_hitch_y) { return hypot(v_hitch_x, v_hitch_y); }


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
void twi_stats_update(tw_core *c, double dt)
{
    double *sv = stats_of(c), psi = c->st[TW_ST_OUT], F = c->st[TW_ST_OUT + 4];
    sv[TW_STAT_T] += dt;
    if (fabs(psi) > sv[TW_STAT_PSIMAX]) sv[TW_STAT_PSIMAX] = fabs(psi);
    sv[TW_STAT_PSI2] += dt * psi * psi;
    if (fabs(F) > sv[TW_STAT_FMAX]) sv[TW_STAT_FMAX] = fabs(F);
    sv[TW_STAT_F2] += dt * F * F;
    /* a step whose relaxation moved only the edge nodes (slide_frac = (W_0 + W_{n-1})/2a
     * = 1/(n-1) at most; a step without sliding adds P_slip = 0) */
    if (c->st[TW_ST_OUT + 8] <= (1.0 + 1e-9) / (double)(c->n - 1))
        sv[TW_STAT_WSE] += dt * c->st[TW_ST_OUT + 11];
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
void twi_comp_follow(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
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
        twi_stats_update(k, dtc);
    }
}

/* The estimate's allowance for an order below one (docs/nonlinear_model.md, "The error
 * estimate").  The rule's model of the step's error (twcore.h TW_ACC_*): a part from the
 * caster's period, TW_ACC_PERIOD omega_n dt / (2 pi), first order (the companion's
 * difference estimates it), and a part from the patch transit, theta / TW_ACC_TRANSIT
 * with theta = v dt/(2a) = V omega_n dt, whose order between a run and its companion was
 * observed as low as 0.7 at V >> 1 (pre-asymptotic: the companion's slip per step
 * saturates).  The transit's share of the error is V / (V + V_T), V_T = TW_ACC_TRANSIT
 * TW_ACC_PERIOD / (2 pi) = 9.55 (where the rule's two terms meet), at any dt; that share
 * is multiplied by TW_EST_LOW_ORDER (2: order log2(3/2)).  V from the hitch speed the
 * current step was chosen for. */
static double est_low_order(const tw_core *c)
{
    double vt = TW_ACC_TRANSIT * TW_ACC_PERIOD / TW_2PI;
    double V = c->st[TW_ST_VDT] / (2.0 * c->par[TW_A] * c->omega_n);
    if (!(V > 0.0)) return 1.0;
    return 1.0 + (TW_EST_LOW_ORDER - 1.0) * V / (V + vt);
}

/* The share of the run's mean slip power that the mesh does not resolve: the slip of the
 * steps in which only the edge nodes slid, against at least 5 % of the mean dissipated
 * power (as the slip power's estimate).  p_cr = 0 at R and L, so the edge nodes slide
 * whenever their force is not zero; where no interior node slides the true sliding
 * zones there are narrower than a cell (their width grows with the amplitude), and the
 * slip booked is the edge nodes' jump loss, of the order of the Courant number, which
 * the companion, coarser in the mesh and the step together, repeats: the rig at 0.1 m/s
 * from psi(0) = 3e-4 rad books 4.2e-8 J at the rule's n = 97, 3.8e-7 J converged, with a
 * companion estimate of 1.5 % (docs/nonlinear_model.md, "Slip the mesh does not
 * resolve").  The estimate of the slip power is at least this share. */
static double slip_unresolved(const tw_core *c)
{
    const double *f = cstats_of(c), *af = c->st + TW_ST_ACC;
    double T = f[TW_STAT_T], P, D, s;
    if (!(T > 0.0)) return 0.0;
    P = fabs(af[2] / T); D = (af[1] + af[2]) / T;
    s = P > 0.05 * D ? P : 0.05 * D;
    return s > 0.0 ? fabs(f[TW_STAT_WSE] / T) / s : 0.0;
}

double tw_slip_unresolved(const tw_core *c) { return slip_unresolved(c); }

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
     * error of the run is (Q_companion - Q_run) / (r - 1), at V >> 1 times
     * est_low_order */
    r = (double)(c->n - 1) / (double)(k->n - 1);
    d = r - 1.0;
    d /= est_low_order(c);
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
    {
        double u = slip_unresolved(c);
        if (u > eS) eS = u;
    }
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
    c->ncap = 0;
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
    r = twi_moment(c, y[0], y[1], y + 2, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    twi_fill_outputs(st + TW_ST_OUT, c->par, n, y[0], y[1], r.omdot, y + 2, qs.qa, r, r.Pv,
                     0.0, 0.0, 0.0, st[TW_ST_E0], a_hitch_x, a_hitch_y);
    tw_driver_reset(c, t0);
    stats_start(c);
    if (c->comp) {
        /* the companion from the same initial state (q sampled on its mesh, linear) */
        tw_core *k = c->comp;
        double kdt;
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
            double *kq = k->st + TW_ST_Y + 2;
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
            r = twi_moment(k, psi0, psidot0, kq, &kqs, v_hitch_x, v_hitch_y, a_hitch_x,
                           a_hitch_y);
            twi_fill_outputs(k->st + TW_ST_OUT, k->par, k->n, psi0, psidot0, r.omdot, kq,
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
        c->ncap = c->ncap_backup;
        tw_state_changed(c);
        snprintf(c->msg, TW_MSG, "runaway state at t = %g s: the energy balance is off by "
                 "%.3g J, more than the energy dissipated (%.3g J) and put in (%.3g J); "
                 "doStep from t = %.17g, h = %.17g not taken, the state before it is kept",
                 tf, err, D, input, t, h);
        return TW_DISCARD;
    }
    if (c->ncap > 0 && !c->cap_warned) {
        /* the relaxation left nodes beyond their friction limits (tw_relax.c: a profile
         * rough from node to node makes the active-set iteration cycle) */
        c->cap_warned = 1;
        snprintf(c->msg, TW_MSG, "the sliding relaxation stopped at its cap of %d sweeps "
                 "before the friction equilibrium in %ld step(s) by t = %g s: nodes are left "
                 "beyond their friction limits there; the results near those steps are not "
                 "the model's (warned once)", c->maxit, c->ncap, grid_time(st));
        return TW_WARNING;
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
            else if (e[2] > c->acc && e[2] == slip_unresolved(c))
                /* the slip's estimate is the unresolved share, above the accuracy
                 * (the largest estimate or not: at the nose gear under a small sway
                 * the force's, 0.24 against 0.12, whose error was the mesh's too): a
                 * finer step does not help (it lowers the edge nodes' jump loss, not
                 * the zones' slip) */
                snprintf(c->msg, TW_MSG, "error estimate %.3g of %s at t = %g s is above "
                         "accuracy = %g: a share %.3g of the mean slip power comes from "
                         "steps in which only the patch's edge nodes slid, where the "
                         "sliding zones at R and L are narrower than a mesh cell (n = %d) "
                         "and the mesh does not resolve their slip; raise n first (the "
                         "slip power converges with the mesh, not the step; estimates: psi "
                         "%.3g, F_y %.3g, slip power %.3g) (warned once)", worst, what[w],
                         grid_time(st), c->acc, e[2], c->n, e[0], e[1], e[2]);
            else if (c->auto_mesh && st[TW_ST_CFL] > 0.0
                     && 0.5 * st[TW_ST_DT] * c->acc / worst < 1.0 / TW_MAX_STEPS_PER_S)
                /* that step would be below the work bound, which refuses it as dt: not a
                 * remedy to name (a trolley castor at V = 0.32, 40 N: 2.9e-07 s); the mesh
                 * is the lever left, and there the one that counts (a step 8x finer
                 * raised its estimate from 0.46 to 0.93, the mesh 8x finer at the rule's
                 * step brought it to 0.0011; docs/testing.md, probe24d) */
                snprintf(c->msg, TW_MSG, "error estimate %.3g of %s at t = %g s is above "
                         "accuracy = %g (estimates: psi %.3g, F_y %.3g, slip power %.3g; n "
                         "= %d and dt = %.3g s chosen by the rule): the results are less "
                         "accurate than asked for; at first order in the step, dt = %.2g s "
                         "would bring the estimate to half the accuracy, below the smallest "
                         "step allowed (%g s, %g steps per simulated second): raise n, or "
                         "find n and dt offline with the CLI's --refine (warned once)",
                         worst, what[w], grid_time(st), c->acc, e[0], e[1], e[2], c->n,
                         st[TW_ST_DT], 0.5 * st[TW_ST_DT] * c->acc / worst,
                         1.0 / TW_MAX_STEPS_PER_S, TW_MAX_STEPS_PER_S);
            else if (c->auto_mesh && st[TW_ST_CFL] > 0.0)
                /* n and dt are the rule's already: the remedy is a finer step (the
                 * splitting's error is first order in it: docs/nonlinear_model.md,
                 * section 5), so name the step that brings the estimate to half the
                 * accuracy at that order (half: a margin, and not the run's own step where
                 * the estimate is just above the accuracy); the mesh's error is rarely the
                 * larger (it did not move the slip power at V > 1) */
                snprintf(c->msg, TW_MSG, "error estimate %.3g of %s at t = %g s is above "
                         "accuracy = %g (estimates: psi %.3g, F_y %.3g, slip power %.3g; n "
                         "= %d and dt = %.3g s chosen by the rule): the results are less "
                         "accurate than asked for; at first order in the step, dt = %.2g s "
                         "would bring the estimate to half the accuracy (set dt, or lower "
                         "accuracy: the rule's step follows it), or find n and dt offline "
                         "with the CLI's --refine (warned once)", worst, what[w],
                         grid_time(st), c->acc, e[0], e[1], e[2], c->n, st[TW_ST_DT],
                         0.5 * st[TW_ST_DT] * c->acc / worst);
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
            int need = twi_rule_n(c->omega_n, c->par[TW_A], speed, c->acc);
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
    if (c->sliding && !c->fz_warned && cstats_of(c)[TW_STAT_FMAX] > c->fref * (1.0 + 1e-9)) {
        /* the ground holds at most mu_s F_z (the static limits (18) over the patch; the
         * edges, where p_cr = 0, slide and carry no point force): what F_y carries beyond
         * it is the tails' damping of eq. (1), b sigma (w_R + w_L) over the shapes (5) at
         * the edges' rolling rates, which no friction limits (docs/nonlinear_model.md
         * section 2, "Beyond the friction limit") */
        c->fz_warned = 1;
        snprintf(c->msg, TW_MSG, "the lateral force |F_y| reached %.4g N by t = %g s, above "
                 "the friction limit mu_s F_z = %.4g N that the contact patch can hold: the "
                 "excess is the damping of the tails in eq. (1), b sigma (w_R + w_L) at the "
                 "edges' rolling rates, which no friction limits (a fast slip with strong "
                 "damping, b = %g N s/m^2); the model is outside its range here (warned "
                 "once)", cstats_of(c)[TW_STAT_FMAX], grid_time(st), c->fref, c->par[TW_B]);
        return TW_WARNING;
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
    if (!(h / st[TW_ST_DT] <= TW_MAX_STEPS_PER_DOSTEP)) {
        /* the steps at the step in use (one that follows the speed is at least
         * 1/TW_MAX_STEPS_PER_S, so the bound holds within that factor) */
        snprintf(c->msg, TW_MSG, "communication step h = %g s needs %.3g internal steps of "
                 "dt = %g s: at most %.0e in one doStep, h in [0, %g] s; take shorter "
                 "communication steps", h, h / st[TW_ST_DT], st[TW_ST_DT],
                 TW_MAX_STEPS_PER_DOSTEP, TW_MAX_STEPS_PER_DOSTEP * st[TW_ST_DT]);
        return TW_DISCARD;
    }
    memcpy(c->backup, st, c->nst * sizeof(double));   /* restored if the step fails */
    c->ncap_backup = c->ncap;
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
            c->ncap = c->ncap_backup;
            tw_state_changed(c);
            snprintf(c->msg, TW_MSG, "non-finite state in the nonlinear solver at t = %g s "
                     "(doStep from t = %.17g, h = %.17g not taken; the state before it is "
                     "kept; n = %d, dt = %.4g s: the step does not resolve this parameter "
                     "set; a smaller fixed dt may, else the set lies outside the model's "
                     "range)", tf, t, h, c->n, st[TW_ST_DT]);
            return TW_DISCARD;
        }
        /* tw_hermite reads the snapshots of the last two grid points only, so the ones
         * further from t_end are not taken (a snapshot is about 2 % of a step at n = 97).
         * The step is fixed within a doStep (its inputs are: tw_follow_speed changes it
         * at the first grid step only), so the grid point before the last is within one
         * step of t_end - eps (up to the rounding of t_base + i dt, far below eps); at
         * the doStep's end SPREV and SCURR are what snapshotting every grid point
         * gives. */
        if (grid_time(st) + st[TW_ST_DT] >= t_end - 2.0 * eps) {
            memcpy(st + TW_ST_SPREV, st + TW_ST_SCURR, TW_NSNAP * sizeof(double));
            snap_current(c, st + TW_ST_SCURR);
        }
    }
    st[TW_ST_TCOMM] = t_end;
    tw_hermite(st + TW_ST_YOUT, st + TW_ST_SPREV, st + TW_ST_SCURR, t_end);
    st[TW_ST_YOUT + TW_IPSIREL] = wrap_pi(st[TW_ST_YOUT] - st[TW_ST_HDIR]);
    return monitor(c, t, h, tw_speed(v_hitch_x, v_hitch_y));
}
