/* tw_state.c: the state array of a core (layout in twcore.h): its views and the checks
 * of a restored state (tw_check_state) before a core runs it.
 */
#include "tw_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

double *tw_state(tw_core *c) { return c->st; }
size_t tw_state_size(const tw_core *c) { return c->nst; }
double *tw_cache(tw_core *c) { return c->cache; }
void tw_state_changed(tw_core *c)
{
    memset(c->cache, 0, sizeof c->cache);
    if (c->comp) memset(c->comp->cache, 0, sizeof c->comp->cache);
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
    double dt = st[TW_ST_DT], cfl = st[TW_ST_CFL], tc = st[TW_ST_TCOMM];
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
        double tg = grid_time(st), tol = 1e-9 * (fabs(tc) > 1.0 ? fabs(tc) : 1.0);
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

