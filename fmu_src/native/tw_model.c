/* tw_model.c: TowedWheelNative behind the model interface of tw_fmu.h: the variable
 * table tw_vars.h and the core twcore (its driver).  What the generic half (tw_fmu.c)
 * cannot know of the towed wheel: the String parameters scheme and sliding_rule, the
 * core's build from the values (scheme, sliding rule, step rule, energy tolerance), the
 * driver's doStep and outputs, the mesh size n, the array output q of FMI 3.0 on its own
 * grid of nq points and the checks of a core's state against the values.
 * No physics (the core: twcore.h).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tw_fmu.h"
#include "tw_vars.h"
#include "twcore.h"

#define MODEL "TowedWheelNative"

/* the slot of a String variable in twf.str (-1: not a String) */
static int str_slot(unsigned vr)
{
    return vr == TW_VR_scheme ? 0 : vr == TW_VR_sliding_rule ? 1 : -1;
}

static const char *str_allowed(unsigned vr)
{
    return vr == TW_VR_scheme ? "'fast'" : "'paper' or 'kinetic'";
}

/* the core for the values val, str, t0 (the table's ranges checked by tw_fmu.c):
 * TWF_OK, or TWF_ERROR with the reason in err */
static int build(const double *val, char str[TWF_NSTR][TWF_STR], double t0, void **out,
                 char *err)
{
    int sliding;
    double dt;
    tw_params p;
    tw_core *core;
    if (strcmp(str[0], "fast") != 0) {
        snprintf(err, TWF_MSG, "parameter 'scheme' = '%s' is not available in "
                 MODEL ", which has the 'fast' scheme only: use TowedWheel.fmu "
                 "(pythonfmu) for the 'reference' scheme", str[0]);
        return TWF_ERROR;
    }
    if (strcmp(str[1], "paper") == 0)
        sliding = TW_SLIDING_PAPER;
    else if (strcmp(str[1], "kinetic") == 0)
        sliding = TW_SLIDING_KINETIC;
    else {
        snprintf(err, TWF_MSG, "parameter 'sliding_rule' = '%s' is not valid: "
                 "sliding_rule must be one of 'paper', 'kinetic'", str[1]);
        return TWF_ERROR;
    }
    if (val[TW_VR_sliding] == 0.0) sliding = TW_SLIDING_OFF;
    p.l = val[TW_VR_l]; p.sigma = val[TW_VR_sigma]; p.a = val[TW_VR_a];
    p.J_A = val[TW_VR_J_A]; p.k = val[TW_VR_k]; p.b = val[TW_VR_b];
    p.b_t = val[TW_VR_b_t]; p.F_z = val[TW_VR_F_z]; p.mu_s = val[TW_VR_mu_s];
    p.mu_d = val[TW_VR_mu_d]; p.m = val[TW_VR_m]; p.l_c = val[TW_VR_l_c];
    {
        /* the mesh: as set, or the rule's (n = 0) for the slowest speed it must serve:
         * v_min, else the speed at the start (twcore.h tw_rule_n) */
        double vm = val[TW_VR_v_min] > 0.0 ? val[TW_VR_v_min]
                                           : tw_speed(val[TW_VR_v_hitch_x], val[TW_VR_v_hitch_y]);
        int n = (int)val[TW_VR_n];   /* in the table's range of n: checked by tw_fmu.c */
        if (n > 0 && n < 10) {
            snprintf(err, TWF_MSG, "parameter 'n' = %d is out of range: n (number of mesh "
                     "points) must be 0 (chosen by the rule) or an integer in [10, 5000]", n);
            return TWF_ERROR;
        }
        if (n == 0) n = tw_rule_n(&p, vm, val[TW_VR_accuracy]);
        if (n == 0) {
            snprintf(err, TWF_MSG, "parameters k, J_A, l, a, sigma give no finite natural "
                     "frequency omega_n (eq. (8)): the mesh-and-step rule needs one");
            return TWF_ERROR;
        }
        core = tw_core_create(&p, n, sliding, err, TWF_MSG);
        if (!core) return TWF_ERROR;
        if (tw_set_accuracy(core, val[TW_VR_accuracy], val[TW_VR_error_estimate] != 0.0,
                            val[TW_VR_n] == 0.0, vm) != TW_OK) {
            snprintf(err, TWF_MSG, "%s", tw_message(core));
            tw_core_free(core);
            return TWF_ERROR;
        }
    }
    if (tw_check_step(core, tw_speed(val[TW_VR_v_hitch_x], val[TW_VR_v_hitch_y]),
                      val[TW_VR_dt], val[TW_VR_cfl], val[TW_VR_dt_max], err, TWF_MSG)
        != TW_OK) {
        tw_core_free(core);
        return TWF_ERROR;
    }
    tw_set_energy_tolerance(core, val[TW_VR_energy_tolerance]);
    dt = val[TW_VR_dt] == 0.0
        ? tw_default_dt(core, tw_speed(val[TW_VR_v_hitch_x], val[TW_VR_v_hitch_y]),
                        val[TW_VR_cfl], val[TW_VR_dt_max])
        : val[TW_VR_dt];
    if (tw_core_start(core, t0, val[TW_VR_psi0], val[TW_VR_psidot0], NULL,
                      val[TW_VR_v_hitch_x], val[TW_VR_v_hitch_y], val[TW_VR_a_hitch_x],
                      val[TW_VR_a_hitch_y], dt) != TW_OK
        || (val[TW_VR_dt] == 0.0   /* default step: it follows the speed input */
            && tw_set_step_rule(core, val[TW_VR_cfl], val[TW_VR_dt_max]) != TW_OK)) {
        snprintf(err, TWF_MSG, "%s", tw_message(core));
        tw_core_free(core);
        return TWF_ERROR;
    }
    tw_driver_differentiate(core, val[TW_VR_differentiate_velocity] != 0.0);
    *out = core;
    return TWF_OK;
}

static void core_free(void *core) { tw_core_free((tw_core *)core); }

static int do_step(void *core, const double *val, double t, double h)
{
    int rc = tw_driver_do_step((tw_core *)core, t, h, val[TW_VR_v_hitch_x],
                               val[TW_VR_v_hitch_y], val[TW_VR_a_hitch_x],
                               val[TW_VR_a_hitch_y]);
    return rc == TW_OK ? TWF_OK : rc == TW_WARNING ? TWF_WARNING
           : rc == TW_DISCARD ? TWF_DISCARD : TWF_ERROR;
}

static const char *message(const void *core) { return tw_message((const tw_core *)core); }

static double comm_time(const void *core)
{
    return tw_state((tw_core *)core)[TW_ST_TCOMM];
}

static double output(const void *core, const double *val, double t0, unsigned vr)
{
    const double *y;
    int k = TW_VARS[vr].yidx;
    (void)val; (void)t0;
    if (!core) return 0.0;   /* not initialised: as TowedWheel.fmu */
    y = tw_state((tw_core *)core) + TW_ST_YOUT;
    if (k >= 0) return y[k];
    if (vr == TW_VR_energy_residual) return tw_driver_energy_residual((const tw_core *)core);
    if (vr == TW_VR_error_max || vr == TW_VR_error_psi || vr == TW_VR_error_F_y
        || vr == TW_VR_error_P_slip) {
        double e[3], worst = tw_error_estimate((const tw_core *)core, e);
        return vr == TW_VR_error_max ? worst : vr == TW_VR_error_psi ? e[0]
             : vr == TW_VR_error_F_y ? e[1] : e[2];
    }
    if (vr == TW_VR_n_mesh) return (double)tw_n((const tw_core *)core);
    if (vr == TW_VR_dt_step) return tw_state((tw_core *)core)[TW_ST_DT];
    /* E_dissipated = W_visc + W_slip */
    return y[TW_VARS[TW_VR_W_visc].yidx] + y[TW_VARS[TW_VR_W_slip].yidx];
}

static size_t state_size(const void *core) { return tw_state_size((const tw_core *)core); }
static double *state(void *core) { return tw_state((tw_core *)core); }
static unsigned long core_n(const void *core)
{
    return (unsigned long)tw_n((const tw_core *)core);
}

#define WHY(...) (snprintf(why, TWF_MSG, __VA_ARGS__), TWF_ERROR)

static int check_header(unsigned long n, unsigned long long nst, char *why)
{
    if (!twf_in_range(&TW_VARS[TW_VR_n], (double)n))
        return WHY("header field n = %lu is out of range %s", n, TW_VARS[TW_VR_n].range);
    if (nst != (unsigned long long)TW_STATE_SIZE(n))
        return WHY("header field nst = %llu does not match n = %lu (layout %d: %lu)", nst,
                   n, TW_STATE_LAYOUT, (unsigned long)TW_STATE_SIZE(n));
    return TWF_OK;
}

static int check_values(const double *val, int has_core, unsigned long n, int fmi3,
                        char *why)
{
    (void)fmi3;   /* the same checks for both FMI versions */
    if (has_core && val[TW_VR_n] != 0.0 && val[TW_VR_n] != (double)n)
        return WHY("header n = %lu, parameter n = %g", n, val[TW_VR_n]);
    if (!(twf_in_range(&TW_VARS[TW_VR_n], val[TW_VR_n])))
        return WHY("parameter n = %g is out of range %s", val[TW_VR_n],
                   TW_VARS[TW_VR_n].range);
    return TWF_OK;
}

/* the step-rule settings among the parameters against the core's state, then the
 * core's own checks */
static int check_state(void *core, const double *val, const double *st, char *why)
{
    if (val[TW_VR_dt] != 0.0) {
        if (st[TW_ST_CFL] != 0.0 || st[TW_ST_DT] != val[TW_VR_dt])
            return WHY("its step (dt = %g, cfl = %g) is not the fixed dt = %g of its "
                       "parameters", st[TW_ST_DT], st[TW_ST_CFL], val[TW_VR_dt]);
    } else if (st[TW_ST_CFL] != val[TW_VR_cfl] || st[TW_ST_DTMAX] != val[TW_VR_dt_max]) {
        return WHY("its step rule (cfl = %g, dt_max = %g) is not its parameters' (cfl = %g, "
                   "dt_max = %g)", st[TW_ST_CFL], st[TW_ST_DTMAX], val[TW_VR_cfl],
                   val[TW_VR_dt_max]);
    }
    if ((val[TW_VR_differentiate_velocity] != 0.0) != (st[TW_ST_DIFF] != 0.0))
        return WHY("its velocity differentiation (%g) is not its parameter's",
                   st[TW_ST_DIFF]);
    return tw_check_state((tw_core *)core, st, why, TWF_MSG) == TW_OK ? TWF_OK : TWF_ERROR;
}

/* the largest core state: n at the top of the table's range of n */
static size_t max_nst(void) { return TW_STATE_SIZE((size_t)TW_VARS[TW_VR_n].hi); }

static void state_changed(void *core) { tw_state_changed((tw_core *)core); }

/* q on its output grid of nq points: x_j = -a + 2a j/(nq - 1), linear between the mesh's
 * nodes (the mesh's own values where the grids coincide: nq - 1 dividing n - 1) */
static void q(const void *core, double *out, size_t m)
{
    const double *qm = tw_state((tw_core *)core) + TW_ST_Y + 2;
    int n = tw_n((const tw_core *)core);
    size_t j;
    for (j = 0; j < m; j++) {
        /* the position in mesh intervals, exact at the ends */
        double pos = (double)j * (double)(n - 1) / (double)(m - 1), th;
        int i = (int)pos;
        if (i >= n - 1) i = n - 2;
        th = pos - (double)i;
        out[j] = th == 0.0 ? qm[i] : (1.0 - th) * qm[i] + th * qm[i + 1];
    }
}

const twf_model TWF_MODEL = {
    MODEL, TW_GUID, "TWNSTATE", TW_STATE_LAYOUT, TW_VARS, TW_NVARS, 2, 1, TW_VR_n,
    max_nst, str_slot, str_allowed, build, core_free, do_step, message, comm_time, output,
    state_size, state, core_n, check_header, check_values, check_state, state_changed, q};
