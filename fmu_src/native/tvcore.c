/* tvcore.c: the nonlinear planar towing vehicle (tvcore.h; the equations: the module
 * docstring of towedwheel/vehicle/planar.py).  Every expression keeps the operand order
 * of planar.py, so that both round alike (compile with -ffp-contract=off: no fused
 * multiply-adds). */
#include "tvcore.h"
#include "tv_vars.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TV_G 9.81                    /* planar.G */
#define TV_PI 3.141592653589793      /* math.pi */

struct tv_core {
    double p[TV_NPAR];
    double Fzf, Fzr;                 /* static axle loads, N */
    double st[TV_STATE_SIZE];
    double k[4][TV_NS], tmp[TV_NS];  /* work: the RK4 stages */
    char msg[512];
};

#define P(c, name) ((c)->p[TV_P_##name])

/* x^e by the C library's pow, as Python's float ** and numpy's scalar power compute it.
 * The exponent passes through a volatile so that the compiler cannot fold pow(x, 2)
 * into x * x: glibc's pow(x, 2) is not always the rounded x * x (85 in 1e5 random x in
 * [0, 1) differ in the last bit), and the Python car calls pow. */
static double ppow(double x, double e)
{
    volatile double ev = e;
    return pow(x, ev);
}

/* Pacejka's lateral Magic Formula, peak D = mu F_z, slope B C D = C_alpha */
static double magic_formula(double alpha, double C_alpha, double mu, double F_z, double C,
                            double E)
{
    double D = mu * F_z;
    double B = C_alpha / (C * D);
    double Ba = B * alpha;
    return D * sin(C * atan(Ba - E * (Ba - atan(Ba))));
}

/* c_vlow (1 + cos(pi |U|/v_low))/2 below v_low, 0 above (N s/m) */
static double low_speed_damping(const tv_core *c, double U)
{
    if (P(c, c_vlow) == 0.0 || fabs(U) >= P(c, v_low)) return 0.0;
    return 0.5 * P(c, c_vlow) * (1.0 + cos(TV_PI * fabs(U) / P(c, v_low)));
}

/* bicycle.lane_path's slope and curvature of the reference path at path length X: the
 * quintic transitions up by lane_offset over lane_change_length and back */
static void lane_quintic(double s, double *d, double *dd)
{
    s = s < 0.0 ? 0.0 : s > 1.0 ? 1.0 : s;     /* np.clip */
    *d = 30 * ppow(s, 2) - 60 * ppow(s, 3) + 30 * ppow(s, 4);
    *dd = 60 * s - 180 * ppow(s, 2) + 120 * ppow(s, 3);
}

static void lane_path(const tv_core *c, double X, double *dY, double *ddY)
{
    double Lc = P(c, lane_change_length), Lh = P(c, lane_hold_length);
    double x0 = P(c, lane_start), A = P(c, lane_offset);
    double s1 = (X - x0) / Lc, s2 = (X - x0 - Lc - Lh) / Lc, d1, dd1, d2, dd2;
    int in1 = s1 > 0 && s1 < 1, in2 = s2 > 0 && s2 < 1;
    lane_quintic(s1, &d1, &dd1);
    lane_quintic(s2, &d2, &dd2);
    *dY = A / Lc * ((in1 ? d1 : 0.0) - (in2 ? d2 : 0.0));
    *ddY = A / ppow(Lc, 2) * ((in1 ? dd1 : 0.0) - (in2 ? dd2 : 0.0));
}

/* PlanarCar._controls: the steering and drive demand of the sub-step */
static void controls(const tv_core *c, double delta_in, double a_in, double *delta,
                     double *a_cmd)
{
    const double *st = c->st;
    int man = (int)P(c, manoeuvre), phase = (int)st[TV_ST_PHASE];
    if (man == 0) {
        *delta = delta_in, *a_cmd = a_in;
    } else if (man == 2) {
        *delta = P(c, delta0), *a_cmd = P(c, a_cmd0);
    } else if (man == 3) {
        /* steering: the steady-state inverse of the path curvature, linear understeer
         * gradient; the drive is the speed hold in rates() */
        double dY, ddY, kappa, L, K, U = st[TV_ST_S + TV_U];
        lane_path(c, st[TV_ST_DIST], &dY, &ddY);
        kappa = ddY / ppow(1.0 + ppow(dY, 2), 1.5);
        L = P(c, a_f) + P(c, b_r);
        K = P(c, m_car) / L * (P(c, b_r) / P(c, C_f) - P(c, a_f) / P(c, C_r));
        *delta = (L + K * U * U) * kappa, *a_cmd = 0.0;
    } else {   /* manoeuvre 1: turn by turn_angle, then brake to a stop */
        *delta = phase == 1 ? P(c, delta0) : 0.0;
        *a_cmd = phase == 3 ? -P(c, brake_decel) : 0.0;
    }
}

/* the sub-step's time from the counter */
static double clock_now(const double *st)
{
    return st[TV_ST_TBASE] + st[TV_ST_I] * st[TV_ST_DT];
}

static void advance_phase(tv_core *c)
{
    double *st = c->st;
    if ((int)P(c, manoeuvre) != 1) return;
    if (st[TV_ST_PHASE] == 0.0 && st[TV_ST_DIST] >= P(c, turn_start)) st[TV_ST_PHASE] = 1.0;
    if (st[TV_ST_PHASE] == 1.0 && fabs(st[TV_ST_TURNED]) >= fabs(P(c, turn_angle)))
        st[TV_ST_PHASE] = 2.0;
    if (st[TV_ST_PHASE] == 2.0 && clock_now(st) - st[TV_ST_T0] >= P(c, brake_start))
        st[TV_ST_PHASE] = 3.0;
}

/* PlanarCar.rates: ds/dt at s, inputs held (hitch forces: the trailer's, ground frame);
 * the axle forces and the drive force in F (F_yf, F_yr, F_x) if not NULL */
static void rates(const tv_core *c, const double *s, double delta, double a_cmd,
                  double Fhx_g, double Fhy_g, double *ds, double *F)
{
    double psi = s[TV_PSI], U = s[TV_U], V = s[TV_V], r = s[TV_R];
    double af = s[TV_AF], ar = s[TV_AR];
    double cp, sp, cd, sd, Fhx, Fhy, uf, vf, vr, cl, Fyf, Fyr, Fx, d, FX, dU;
    double m = P(c, m_car);
    if (a_cmd <= 0.0 && U < 0.0) U = 0.0;   /* an RK stage past the stop */
    cp = cos(psi), sp = sin(psi);
    cd = cos(delta), sd = sin(delta);
    Fhx = -(cp * Fhx_g + sp * Fhy_g);        /* the trailer's force on the car, car frame */
    Fhy = -(-sp * Fhx_g + cp * Fhy_g);
    uf = U * cd + (V + P(c, a_f) * r) * sd;
    vf = -U * sd + (V + P(c, a_f) * r) * cd;
    vr = V - P(c, b_r) * r;
    cl = low_speed_damping(c, U);
    Fyf = magic_formula(af, P(c, C_f), P(c, mu), c->Fzf, P(c, mf_C), P(c, mf_E)) - cl * vf;
    Fyr = magic_formula(ar, P(c, C_r), P(c, mu), c->Fzr, P(c, mf_C), P(c, mf_E)) - cl * vr;
    if ((int)P(c, manoeuvre) == 3)   /* the speed hold: U' = k_speed (U0 - U) */
        Fx = m * (P(c, k_speed) * (P(c, U0) - U) - V * r) + Fyf * sd - Fhx;
    else
        Fx = m * a_cmd;
    d = P(c, b_r) + P(c, d_hitch);
    FX = Fx - Fyf * sd + Fhx;
    dU = FX / m + V * r;
    if (U <= 0.0 && a_cmd <= 0.0 && dU <= 0.0) dU = 0.0;   /* braking holds at rest */
    ds[TV_X] = U * cp - V * sp;
    ds[TV_Y] = U * sp + V * cp;
    ds[TV_PSI] = r;
    ds[TV_U] = dU;
    ds[TV_V] = (Fyf * cd + Fyr + Fhy) / m - U * r;
    ds[TV_R] = (P(c, a_f) * Fyf * cd - P(c, b_r) * Fyr - d * Fhy) / P(c, I_z);
    ds[TV_AF] = (-vf - fabs(uf) * af) / P(c, sigma_alpha);
    ds[TV_AR] = (-vr - fabs(U) * ar) / P(c, sigma_alpha);
    if (F) F[0] = Fyf, F[1] = Fyr, F[2] = Fx;
}

/* PlanarCar._update_outputs: the outputs at the state, with the sub-step's controls */
static void update_outputs(tv_core *c, double delta, double a_cmd, double Fhx_g,
                           double Fhy_g)
{
    double *st = c->st, *o = st + TV_ST_OUT, *s = st + TV_ST_S, ds[TV_NS], F[3];
    double psi = s[TV_PSI], U = s[TV_U], V = s[TV_V], r = s[TV_R], cp, sp, d, vx, vy, agx,
           agy;
    rates(c, s, delta, a_cmd, Fhx_g, Fhy_g, ds, F);
    cp = cos(psi), sp = sin(psi);
    d = P(c, b_r) + P(c, d_hitch);
    vx = U * cp - V * sp + r * d * sp;
    vy = U * sp + V * cp - r * d * cp;
    /* the CG's ground-frame acceleration: d/dt of (U cp - V sp, U sp + V cp) */
    agx = ds[TV_U] * cp - ds[TV_V] * sp - r * (U * sp + V * cp);
    agy = ds[TV_U] * sp + ds[TV_V] * cp + r * (U * cp - V * sp);
    o[TV_O_X] = s[TV_X], o[TV_O_Y] = s[TV_Y], o[TV_O_psi_c] = psi;
    o[TV_O_U] = U, o[TV_O_V] = V, o[TV_O_r] = r;
    o[TV_O_X_hitch] = s[TV_X] - d * cp, o[TV_O_Y_hitch] = s[TV_Y] - d * sp;
    o[TV_O_v_hitch_x] = vx, o[TV_O_v_hitch_y] = vy;
    o[TV_O_a_hitch_x] = agx + ds[TV_R] * d * sp + r * r * d * cp;
    o[TV_O_a_hitch_y] = agy - ds[TV_R] * d * cp + r * r * d * sp;
    o[TV_O_v] = vx, o[TV_O_w] = vy, o[TV_O_wdot] = o[TV_O_a_hitch_y];
    o[TV_O_delta_applied] = delta;
    o[TV_O_a_cmd_applied] = F[2] / P(c, m_car);
    o[TV_O_F_yf] = F[0], o[TV_O_F_yr] = F[1];
    /* the car does work F_hitch . v_P on the trailer */
    o[TV_O_P_hitch] = Fhx_g * vx + Fhy_g * vy;
    o[TV_O_P_drive] = F[2] * U;
}

/* the parameters valid?  0, or -1 with the reason in err */
static int check_params(const tv_params *p, char *err, size_t errlen)
{
    double stiff, arm;
    int i;
    if (err && errlen) err[0] = '\0';
    for (i = 0; i < TV_NPAR; i++)
        if (!isfinite(p->p[i])) {
            if (err) snprintf(err, errlen, "parameter %d of the vehicle is not finite", i);
            return -1;
        }
    if (floor(p->p[TV_P_manoeuvre]) != p->p[TV_P_manoeuvre]) {
        if (err) snprintf(err, errlen, "parameter 'manoeuvre' = %g must be an integer "
                          "(0, 1, 2 or 3)", p->p[TV_P_manoeuvre]);
        return -1;
    }
    /* the damper's decay rate times the sub-step: RK4 is stable to 2.78, accurate to ~1 */
    arm = p->p[TV_P_a_f] > p->p[TV_P_b_r] ? p->p[TV_P_a_f] : p->p[TV_P_b_r];
    stiff = p->p[TV_P_h_max] * p->p[TV_P_c_vlow]
        * (1.0 / p->p[TV_P_m_car] + ppow(arm, 2) / p->p[TV_P_I_z]);
    if (stiff > 1.0) {
        if (err) snprintf(err, errlen, "c_vlow = %g N s/m is too stiff for h_max = %g s: "
                          "h_max c_vlow (1/m_car + max(a_f, b_r)^2/I_z) = %.3g must be <= 1 "
                          "(lower c_vlow or h_max)", p->p[TV_P_c_vlow], p->p[TV_P_h_max],
                          stiff);
        return -1;
    }
    return 0;
}

/* the vehicle at its initial state (planar.py's PlanarCar.__init__) */
static void start(tv_core *c, const tv_params *p, double t0)
{
    double L;
    memset(c, 0, sizeof *c);
    memcpy(c->p, p->p, sizeof c->p);
    L = P(c, a_f) + P(c, b_r);
    c->Fzf = P(c, m_car) * TV_G * P(c, b_r) / L;
    c->Fzr = P(c, m_car) * TV_G * P(c, a_f) / L;
    c->st[TV_ST_S + TV_X] = P(c, X0), c->st[TV_ST_S + TV_Y] = P(c, Y0);
    c->st[TV_ST_S + TV_PSI] = P(c, psi_c0), c->st[TV_ST_S + TV_U] = P(c, U0);
    c->st[TV_ST_T0] = t0, c->st[TV_ST_TBASE] = t0;
    update_outputs(c, 0.0, 0.0, 0.0, 0.0);
}

tv_core *tv_core_create(const tv_params *p, double t0, char *err, size_t errlen)
{
    tv_core *c;
    if (check_params(p, err, errlen) != 0) return NULL;
    c = (tv_core *)malloc(sizeof *c);
    if (!c) {
        if (err) snprintf(err, errlen, "out of memory");
        return NULL;
    }
    start(c, p, t0);
    return c;
}

int tv_initial_outputs(const tv_params *p, double t0, double out[TV_NOUT], char *err,
                       size_t errlen)
{
    tv_core c;
    if (check_params(p, err, errlen) != 0) return TV_ERROR;
    start(&c, p, t0);
    memcpy(out, c.st + TV_ST_OUT, TV_NOUT * sizeof(double));
    return TV_OK;
}

void tv_core_free(tv_core *c) { free(c); }

/* The largest RK4 sub-step of the next doStep (planar.PlanarCar.sub_step_max, the same
 * operations): h_max, or 1/lambda where the slip angles' relaxation rate lambda =
 * min(|U|, TV_U_RATE_MAX)/sigma_alpha exceeds 1/h_max. */
static double sub_step_max(const tv_core *c)
{
    double U = fabs(c->st[TV_ST_S + TV_U]);
    double lam = (U < TV_U_RATE_MAX ? U : TV_U_RATE_MAX) / P(c, sigma_alpha);
    return lam * P(c, h_max) <= 1.0 ? P(c, h_max) : 1.0 / lam;
}

int tv_do_step(tv_core *c, double h, double delta, double a_cmd, double F_hitch_x,
               double F_hitch_y)
{
    /* the inputs against their rows of the generated table (finite, in the declared
     * range: the words of towedwheel.vehicle.params.check_vehicle_inputs) */
    static const int vr[4] = {TV_VR_delta, TV_VR_a_cmd, TV_VR_F_hitch_x, TV_VR_F_hitch_y};
    const double in[4] = {delta, a_cmd, F_hitch_x, F_hitch_y};
    double *st = c->st, *s = st + TV_ST_S, dt, ms, hs, dl = 0.0, ac = 0.0;
    double before[TV_STATE_SIZE];
    long m, j;
    int i, n;
    for (i = 0; i < 4; i++)
        if (!twf_check_value(&TV_VARS[vr[i]], in[i], "input", c->msg, sizeof c->msg))
            return TV_DISCARD;
    if (!isfinite(h)) {
        snprintf(c->msg, sizeof c->msg, "input 'h' = %g is not finite", h);
        return TV_DISCARD;
    }
    if (!(h > 0.0)) {
        snprintf(c->msg, sizeof c->msg, "communication step h = %g must be > 0", h);
        return TV_DISCARD;
    }
    /* the sub-step count as a double first: (long) of a count beyond LONG_MAX (h = 1e300)
     * was undefined behaviour (one giant step), and a count of 1e9 a doStep that did not
     * return for minutes */
    hs = sub_step_max(c);
    ms = ceil(h / hs - 1e-9);
    if (!(ms <= TV_MAX_SUBSTEPS)) {
        char lim[96];
        if (hs == P(c, h_max))
            snprintf(lim, sizeof lim, "h_max = %g s", hs);
        else
            snprintf(lim, sizeof lim, "sigma_alpha/|U| = %g s (below h_max = %g s)", hs,
                     P(c, h_max));
        snprintf(c->msg, sizeof c->msg, "communication step h = %g s needs %.3g sub-steps "
                 "of at most %s: at most %.0e in one doStep, h in (0, %g] s; take shorter "
                 "communication steps", h, ms, lim, TV_MAX_SUBSTEPS, TV_MAX_SUBSTEPS * hs);
        return TV_DISCARD;
    }
    m = (long)ms;
    if (m < 1) m = 1;
    memcpy(before, st, sizeof before);   /* restored if the step runs away */
    dt = h / (double)m;
    if (dt != st[TV_ST_DT]) {   /* a new sub-step: rebase the clock */
        st[TV_ST_TBASE] = clock_now(st);
        st[TV_ST_I] = 0.0;
        st[TV_ST_DT] = dt;
    }
    for (j = 0; j < m; j++) {
        double (*k)[TV_NS] = c->k, *t = c->tmp, psi0 = s[TV_PSI], X0 = s[TV_X], Y0 = s[TV_Y];
        double dx, dy;
        advance_phase(c);
        controls(c, delta, a_cmd, &dl, &ac);
        rates(c, s, dl, ac, F_hitch_x, F_hitch_y, k[0], NULL);
        for (n = 0; n < TV_NS; n++) t[n] = s[n] + 0.5 * dt * k[0][n];
        rates(c, t, dl, ac, F_hitch_x, F_hitch_y, k[1], NULL);
        for (n = 0; n < TV_NS; n++) t[n] = s[n] + 0.5 * dt * k[1][n];
        rates(c, t, dl, ac, F_hitch_x, F_hitch_y, k[2], NULL);
        for (n = 0; n < TV_NS; n++) t[n] = s[n] + dt * k[2][n];
        rates(c, t, dl, ac, F_hitch_x, F_hitch_y, k[3], NULL);
        for (n = 0; n < TV_NS; n++)
            s[n] = s[n] + dt / 6.0 * (k[0][n] + 2 * k[1][n] + 2 * k[2][n] + k[3][n]);
        if (s[TV_U] < 0.0 && ac <= 0.0) s[TV_U] = 0.0;   /* the stop: no reverse by braking */
        st[TV_ST_TURNED] += s[TV_PSI] - psi0;
        dx = s[TV_X] - X0, dy = s[TV_Y] - Y0;
        st[TV_ST_DIST] += sqrt(dx * dx + dy * dy);
        st[TV_ST_I] += 1.0;
    }
    st[TV_ST_K] += 1.0;
    update_outputs(c, dl, ac, F_hitch_x, F_hitch_y);
    for (i = 0; i < TV_STATE_SIZE; i++)
        if (!isfinite(st[i])) {
            /* a runaway (a hitch force far beyond the tyres' grip, ...): before, the
             * outputs turned NaN with the step answered OK */
            double tf = clock_now(st);
            memcpy(st, before, sizeof before);
            snprintf(c->msg, sizeof c->msg, "non-finite vehicle state at t = %g s (inputs "
                     "delta = %g, a_cmd = %g, F_hitch_x = %g, F_hitch_y = %g): the step is "
                     "not taken, the state before it is kept", tf, delta, a_cmd, F_hitch_x, F_hitch_y);
            return TV_DISCARD;
        }
    return TV_OK;
}

const char *tv_message(const tv_core *c) { return c->msg; }
double *tv_state(tv_core *c) { return c->st; }
const double *tv_outputs(const tv_core *c) { return c->st + TV_ST_OUT; }
double tv_time(const tv_core *c) { return clock_now(c->st); }

int tv_check_state(const tv_core *c, const double *st, char *why, size_t len)
{
    int i;
    (void)c;
    for (i = 0; i < TV_STATE_SIZE; i++)
        if (!isfinite(st[i])) return snprintf(why, len, "state value %d is not finite", i),
                              TV_ERROR;
    if (!(st[TV_ST_I] >= 0.0 && floor(st[TV_ST_I]) == st[TV_ST_I] && st[TV_ST_K] >= 0.0
          && floor(st[TV_ST_K]) == st[TV_ST_K]))
        return snprintf(why, len, "the step counters (%g, %g) are not counts", st[TV_ST_I],
                        st[TV_ST_K]), TV_ERROR;
    if (!(st[TV_ST_DT] >= 0.0)) return snprintf(why, len, "sub-step %g < 0", st[TV_ST_DT]),
                                TV_ERROR;
    if (!(st[TV_ST_PHASE] == 0.0 || st[TV_ST_PHASE] == 1.0 || st[TV_ST_PHASE] == 2.0
          || st[TV_ST_PHASE] == 3.0))
        return snprintf(why, len, "manoeuvre phase %g is not 0, 1, 2 or 3", st[TV_ST_PHASE]),
               TV_ERROR;
    if (!(st[TV_ST_DIST] >= 0.0)) return snprintf(why, len, "path length %g < 0",
                                                  st[TV_ST_DIST]), TV_ERROR;
    return TV_OK;
}
