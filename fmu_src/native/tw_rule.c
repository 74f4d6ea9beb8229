/* tw_rule.c: the step rule and the mesh-and-step rule of the fast scheme (twcore.h;
 * derivation and evidence: docs/nonlinear_model.md, "The step rule" and "The
 * mesh-and-step rule"): the default step (tw_default_dt), the rigid-body step's stability
 * bound (tw_stable_dt, step_radius), the refusal of a setting beyond the work bound
 * (tw_check_step), the rule's mesh (tw_rule_n) and the step following the speed
 * (tw_set_step_rule, tw_follow_speed).
 */
#include "tw_internal.h"

#include <math.h>
#include <stdio.h>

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

/* the rule's mesh from omega_n (eq. (8)) and a (tw_rule_n; the driver's monitor) */
int twi_rule_n(double wn, double a, double speed, double acc)
{
    double V, f, m;
    if (!(isfinite(wn) && wn > 0.0 && acc > 0.0 && isfinite(speed))) return 0;
    speed = fabs(speed);
    V = speed / (2.0 * a * wn);
    f = V > 1.0 ? 2.0 / V : 2.0;                 /* clamp(2/V, 1, 2) */
    if (f < 1.0) f = 1.0;
    /* the mesh term refines below the default accuracy and never coarsens above it: the
     * error estimate's verdict was validated on the default's meshes (n >= 49, the
     * companion >= 25; docs/testing.md, the random sets); on coarser meshes its companion
     * is outside the asymptotic range (point M at accuracy 0.1 on 21 nodes: the slip
     * power 21 % off, the estimate 6 %).  A coarser accuracy coarsens the step alone. */
    m = TW_ACC_MESH * (TW_ACC_DEFAULT / (acc < TW_ACC_DEFAULT ? acc : TW_ACC_DEFAULT)) * f;
    if (V > 0.0) {
        double theta = speed * accuracy_dt(wn, a, speed, acc) / (2.0 * a);
        /* the transport's Courant number theta (n - 1) at least min(1, V/4): at V >> 1 the
         * interpolation error of a transported sliding front accumulates over the 1/theta
         * steps of a transit */
        if (TW_ACC_COURANT * (V < 4.0 ? V / 4.0 : 1.0) / theta > m)
            m = TW_ACC_COURANT * (V < 4.0 ? V / 4.0 : 1.0) / theta;
    }
    if (m > TW_RULE_N_MAX - 1) m = TW_RULE_N_MAX - 1;   /* (m >= TW_ACC_MESH: no floor) */
    {
        int k = (int)ceil(m);
        if (k % 2) k++;                           /* odd n: the companion takes every other node */
        if (k > TW_RULE_N_MAX - 1) k = TW_RULE_N_MAX - 1;
        return k + 1;
    }
}

int tw_rule_n(const tw_params *p, double speed, double acc)
{
    return twi_rule_n(sqrt(2.0 * p->k / p->J_A * tw_eq8_S(p)), p->a, speed, acc);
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

