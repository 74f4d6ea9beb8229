/* tw_fmu.c: the FMI-version independent half of TowedWheelNative's wrappers (tw_fmu.h).
 *
 * C99, no globals, no allocation but in tw_core_create (the core, built outside doStep)
 * and in the FMU-state functions; no physics (twcore.c).
 */
#include "tw_fmu.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MODEL "TowedWheelNative"

/* ---------------------------------------------------------------------------------- */
/* messages                                                                           */

int twf_msg(twf *c, int status, const char *fmt, ...)
{
    char buf[2 * TWF_MSG];
    const char *cat = status == TWF_ERROR     ? "logStatusError"
                      : status == TWF_DISCARD ? "logStatusDiscard"
                      : status == TWF_WARNING ? "logStatusWarning"
                                              : "logAll";
    va_list ap;
    if (!c->log || (status == TWF_OK && !c->logging)) return status;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->log(c->env, c->name, status, cat, buf);
    return status;
}

#define ERR(c, ...) twf_msg((c), TWF_ERROR, MODEL ": " __VA_ARGS__)

/* ---------------------------------------------------------------------------------- */
/* instance and life cycle                                                            */

/* the slot of a String variable in twf.str (-1: not a String) */
static int str_slot(unsigned vr)
{
    return vr == TW_VR_scheme ? 0 : vr == TW_VR_sliding_rule ? 1 : -1;
}

static void set_defaults(twf *c)
{
    int i;
    for (i = 0; i < TW_NVARS; i++) c->val[i] = TW_VARS[i].start;
    snprintf(c->str[0], TWF_STR, "%s", TW_VARS[TW_VR_scheme].start_str);
    snprintf(c->str[1], TWF_STR, "%s", TW_VARS[TW_VR_sliding_rule].start_str);
    c->nq = TWF_NQ_DEFAULT;
    c->t0 = 0.0;
    c->err[0] = '\0';
}

void twf_init(twf *c, const char *api, int fmi3, const char *name, twf_logger *log,
              void *env, twf_alloc *alloc, twf_dealloc *dealloc, int logging)
{
    memset(c, 0, sizeof *c);
    c->api = api;
    c->fmi3 = fmi3;
    c->log = log;
    c->env = env;
    c->alloc = alloc;
    c->dealloc = dealloc;
    c->logging = logging;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    set_defaults(c);
    c->phase = TWF_INSTANTIATED;
}

void twf_free(twf *c)
{
    tw_core_free(c->core);
    c->core = NULL;
}

int twf_reset(twf *c)
{
    twf_free(c);
    set_defaults(c);
    c->phase = TWF_INSTANTIATED;
    c->discarded = 0;
    return TWF_OK;
}

int twf_start_time(twf *c, double start, const char *fn)
{
    if (c->phase != TWF_INSTANTIATED)
        return ERR(c, "%s is allowed only after %sInstantiate or %sReset", fn, c->api, c->api);
    if (!isfinite(start)) return ERR(c, "start time %g is not finite", start);
    c->t0 = start;
    return TWF_OK;
}

int twf_enter_configuration(twf *c)
{
    if (c->phase != TWF_INSTANTIATED)
        return ERR(c, "%sEnterConfigurationMode is allowed only after %sInstantiate or "
                   "%sReset (the structural parameter n is fixed: no Reconfiguration Mode)",
                   c->api, c->api, c->api);
    c->phase = TWF_CONFIGURATION;
    return TWF_OK;
}

int twf_exit_configuration(twf *c)
{
    if (c->phase != TWF_CONFIGURATION)
        return ERR(c, "%sExitConfigurationMode without %sEnterConfigurationMode", c->api,
                   c->api);
    c->phase = TWF_INSTANTIATED;
    return TWF_OK;
}

int twf_enter_initialization(twf *c, const char *fn)
{
    if (c->phase != TWF_INSTANTIATED)
        return ERR(c, "%s is allowed only after %sInstantiate%s", fn, c->api,
                   c->fmi3 ? " (or fmi3ExitConfigurationMode)" : " (or fmi2SetupExperiment)");
    c->phase = TWF_INITIALIZATION;
    return TWF_OK;
}

/* the core for the values val, str, t0: TW_OK, or TW_ERROR with the reason in err */
static int build_core(const double *val, char str[TWF_NSTR][TWF_STR], double t0,
                      tw_core **out, char *err)
{
    int i, n, sliding;
    double dt;
    tw_params p;
    tw_core *core;
    err[0] = '\0';
    *out = NULL;
    for (i = 0; i < TW_NVARS; i++) {
        const tw_var *v = &TW_VARS[i];
        double x = val[i];
        int lo, hi;
        if (v->causality != 'p' || v->type == 'S' || v->type == 'B') continue;
        lo = v->lo_open ? (x > v->lo) : (x >= v->lo);
        hi = v->hi_open ? (x < v->hi) : (x <= v->hi);
        if (!isfinite(x)) {
            snprintf(err, TWF_MSG, "parameter '%s' = %g is not finite: %s must be in %s",
                     v->name, x, v->what, v->range);
            return TW_ERROR;
        }
        if (!(lo && hi)) {
            snprintf(err, TWF_MSG, "parameter '%s' = %g is out of range: %s must be in %s",
                     v->name, x, v->what, v->range);
            return TW_ERROR;
        }
    }
    if (strcmp(str[0], "fast") != 0) {
        snprintf(err, TWF_MSG, "parameter 'scheme' = '%s' is not available in "
                 MODEL ", which has the 'fast' scheme only: use TowedWheel.fmu "
                 "(pythonfmu) for the 'reference' scheme", str[0]);
        return TW_ERROR;
    }
    if (strcmp(str[1], "paper") == 0)
        sliding = TW_SLIDING_PAPER;
    else if (strcmp(str[1], "kinetic") == 0)
        sliding = TW_SLIDING_KINETIC;
    else {
        snprintf(err, TWF_MSG, "parameter 'sliding_rule' = '%s' is not valid: "
                 "sliding_rule must be one of 'paper', 'kinetic'", str[1]);
        return TW_ERROR;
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
        n = (int)val[TW_VR_n];   /* in the table's range of n: checked above */
        if (n > 0 && n < 10) {
            snprintf(err, TWF_MSG, "parameter 'n' = %d is out of range: n (number of mesh "
                     "points) must be 0 (chosen by the rule) or an integer in [10, 5000]", n);
            return TW_ERROR;
        }
        if (n == 0) n = tw_rule_n(&p, vm, val[TW_VR_accuracy]);
        if (n == 0) {
            snprintf(err, TWF_MSG, "parameters k, J_A, l, a, sigma give no finite natural "
                     "frequency omega_n (eq. (8)): the mesh-and-step rule needs one");
            return TW_ERROR;
        }
        core = tw_core_create(&p, n, sliding, err, TWF_MSG);
        if (!core) return TW_ERROR;
        if (tw_set_accuracy(core, val[TW_VR_accuracy], val[TW_VR_error_estimate] != 0.0,
                            val[TW_VR_n] == 0.0, vm) != TW_OK) {
            snprintf(err, TWF_MSG, "%s", tw_message(core));
            tw_core_free(core);
            return TW_ERROR;
        }
    }
    if (tw_check_step(core, tw_speed(val[TW_VR_v_hitch_x], val[TW_VR_v_hitch_y]),
                      val[TW_VR_dt], val[TW_VR_cfl], val[TW_VR_dt_max], err, TWF_MSG)
        != TW_OK) {
        tw_core_free(core);
        return TW_ERROR;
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
        return TW_ERROR;
    }
    tw_driver_differentiate(core, val[TW_VR_differentiate_velocity] != 0.0);
    *out = core;
    return TW_OK;
}

int twf_exit_initialization(twf *c, const char *fn)
{
    if (c->phase != TWF_INITIALIZATION)
        return ERR(c, "%s without %sEnterInitializationMode: call "
                   "%sEnterInitializationMode first", fn, c->api, c->api);
    c->phase = TWF_STEP;
    c->discarded = 0;
    twf_free(c);
    if (build_core(c->val, c->str, c->t0, &c->core, c->err) != TW_OK)
        return ERR(c, "cannot initialise: %s", c->err);
    return TWF_OK;
}

int twf_terminate(twf *c)
{
    c->phase = TWF_TERMINATED;
    return TWF_OK;
}

int twf_do_step(twf *c, double t, double h)
{
    int rc;
    if (c->phase != TWF_STEP) {
        if (c->phase == TWF_TERMINATED)
            return ERR(c, "%sDoStep after %sTerminate: call %sReset and initialise again",
                       c->api, c->api, c->api);
        return ERR(c, "%sDoStep before initialisation: call %sEnterInitializationMode and "
                   "%sExitInitializationMode first", c->api, c->api, c->api);
    }
    if (!c->core) return ERR(c, "not initialised: %s", c->err);
    rc = tw_driver_do_step(c->core, t, h, c->val[TW_VR_v_hitch_x], c->val[TW_VR_v_hitch_y],
                           c->val[TW_VR_a_hitch_x], c->val[TW_VR_a_hitch_y]);
    c->discarded = rc == TW_DISCARD;
    if (rc == TW_OK) return TWF_OK;
    if (rc == TW_WARNING)   /* a completed step, less accurate than asked (the monitor) */
        return twf_msg(c, TWF_WARNING, MODEL ": doStep(t = %.17g, h = %.17g): %s", t, h,
                       tw_message(c->core));
    if (rc == TW_DISCARD)
        return twf_msg(c, TWF_DISCARD, MODEL ": doStep(t = %.17g, h = %.17g) rejected: %s",
                       t, h, tw_message(c->core));
    return ERR(c, "doStep(t = %.17g, h = %.17g) failed: %s", t, h, tw_message(c->core));
}

int twf_last_successful_time(const twf *c, double *t)
{
    if (!c->core) return 0;
    *t = tw_state(c->core)[TW_ST_TCOMM];
    return 1;
}

int twf_wants_to_terminate(const twf *c) { return c->discarded; }

/* ---------------------------------------------------------------------------------- */
/* variables                                                                          */

static const char *type_name(const twf *c, char type)
{
    switch (type) {
    case 'R': return c->fmi3 ? "Float64" : "Real";
    case 'I': return c->fmi3 ? "UInt64" : "Integer";
    case 'B': return "Boolean";
    default: return "String";
    }
}

static const char *var_name(unsigned vr)
{
    return vr < TW_NVARS ? TW_VARS[vr].name : vr == TWF_VR_Q ? "q"
         : vr == TWF_VR_NQ ? "nq" : "time";
}

static char var_type(unsigned vr)
{
    return vr < TW_NVARS ? TW_VARS[vr].type : vr == TWF_VR_NQ ? 'I' : 'R';
}

static int check_vr(twf *c, unsigned vr, char type, const char *fn)
{
    unsigned nv = (unsigned)TW_NVARS + (c->fmi3 ? 3u : 0u);
    if (vr >= nv)
        return ERR(c, "%s: value reference %u does not exist (0..%u)", fn, vr, nv - 1);
    if (var_type(vr) != type) {
        if (!strchr("RIBS", type))
            return ERR(c, "%s: this FMU has no variable of this type (value reference %u "
                       "is '%s')", fn, vr, var_name(vr));
        return ERR(c, "%s: variable '%s' (value reference %u) is not of this type (%s)", fn,
                   var_name(vr), vr, type_name(c, type));
    }
    return TWF_OK;
}

/* may variable vr be set now? */
static int settable(twf *c, unsigned vr, const char *fn)
{
    const tw_var *v;
    if (vr == TWF_VR_NQ) {
        if (c->phase != TWF_CONFIGURATION)
            return ERR(c, "%s: 'nq' is a structural parameter (the size of q): set it in "
                       "Configuration Mode (fmi3EnterConfigurationMode after "
                       "fmi3Instantiate or fmi3Reset); value unchanged", fn);
        return TWF_OK;
    }
    if (vr >= TW_NVARS)
        return ERR(c, "%s: '%s' is %s and cannot be set", fn, var_name(vr),
                   vr == TWF_VR_Q ? "an output" : "the independent variable");
    v = &TW_VARS[vr];
    if (v->causality == 'o')
        return ERR(c, "%s: '%s' is an output and cannot be set", fn, v->name);
    if (c->phase == TWF_CONFIGURATION)
        return ERR(c, "%s: in Configuration Mode only the structural parameter 'nq' may be "
                   "set, not '%s'", fn, v->name);
    if (v->causality == 'p' && c->phase != TWF_INSTANTIATED && c->phase != TWF_INITIALIZATION)
        return ERR(c, "%s: parameter '%s' is fixed: set it before %sExitInitializationMode "
                   "(or call %sReset); value unchanged", fn, v->name, c->api, c->api);
    return TWF_OK;
}

int twf_access(twf *c, const unsigned vr[], size_t nvr, char type, const char *fn, int set)
{
    size_t i;
    if (nvr > 0 && !vr) return ERR(c, "%s: no value references (NULL)", fn);
    for (i = 0; i < nvr; i++)
        if (check_vr(c, vr[i], type, fn) != TWF_OK || (set && settable(c, vr[i], fn) != TWF_OK))
            return TWF_ERROR;
    return TWF_OK;
}

static double output_value(const twf *c, unsigned vr)
{
    const double *y;
    int k = TW_VARS[vr].yidx;
    if (!c->core) return 0.0;   /* not initialised: as TowedWheel.fmu */
    y = tw_state(c->core) + TW_ST_YOUT;
    if (k >= 0) return y[k];
    if (vr == TW_VR_energy_residual) return tw_driver_energy_residual(c->core);
    if (vr == TW_VR_error_max || vr == TW_VR_error_psi || vr == TW_VR_error_F_y
        || vr == TW_VR_error_P_slip) {
        double e[3], worst = tw_error_estimate(c->core, e);
        return vr == TW_VR_error_max ? worst : vr == TW_VR_error_psi ? e[0]
             : vr == TW_VR_error_F_y ? e[1] : e[2];
    }
    if (vr == TW_VR_n_mesh) return (double)tw_n(c->core);
    if (vr == TW_VR_dt_step) return tw_state(c->core)[TW_ST_DT];
    /* E_dissipated = W_visc + W_slip */
    return y[TW_VARS[TW_VR_W_visc].yidx] + y[TW_VARS[TW_VR_W_slip].yidx];
}

double twf_value(const twf *c, unsigned vr)
{
    if (vr == TWF_VR_NQ) return c->nq;
    if (vr == TWF_VR_TIME) {
        double t = c->t0;
        twf_last_successful_time(c, &t);
        return t;
    }
    return TW_VARS[vr].causality == 'o' ? output_value(c, vr) : c->val[vr];
}

const char *twf_string(const twf *c, unsigned vr) { return c->str[str_slot(vr)]; }

int twf_set_strings(twf *c, const unsigned vr[], size_t nvr, const char *const value[],
                    const char *fn)
{
    size_t i;
    if (twf_access(c, vr, nvr, 'S', fn, 1) != TWF_OK) return TWF_ERROR;
    for (i = 0; i < nvr; i++)
        if (!value || !value[i] || strlen(value[i]) >= TWF_STR)
            return ERR(c, "%s: parameter '%s' must be %s (got %s)", fn, TW_VARS[vr[i]].name,
                       vr[i] == TW_VR_scheme ? "'fast'" : "'paper' or 'kinetic'",
                       value && value[i] ? "a string that is too long" : "NULL");
    for (i = 0; i < nvr; i++) snprintf(c->str[str_slot(vr[i])], TWF_STR, "%s", value[i]);
    return TWF_OK;
}

size_t twf_q_size(const twf *c) { return (size_t)c->nq; }

/* q on its output grid: x_j = -a + 2a j/(nq - 1), linear between the mesh's nodes (the
 * mesh's own values where the grids coincide: nq - 1 dividing n - 1) */
void twf_q(const twf *c, double *q)
{
    size_t j, m = twf_q_size(c);
    if (!c->core) {
        for (j = 0; j < m; j++) q[j] = 0.0;
        return;
    }
    {
        const double *qm = tw_state(c->core) + TW_ST_Y + 2;
        int n = tw_n(c->core);
        for (j = 0; j < m; j++) {
            /* the position in mesh intervals, exact at the ends */
            double pos = (double)j * (double)(n - 1) / (double)(m - 1), th;
            int i = (int)pos;
            if (i >= n - 1) i = n - 2;
            th = pos - (double)i;
            q[j] = th == 0.0 ? qm[i] : (1.0 - th) * qm[i] + th * qm[i + 1];
        }
    }
}

void twf_set_integer(twf *c, unsigned vr, double x)
{
    if (vr == TWF_VR_NQ)
        c->nq = x;
    else
        c->val[vr] = x;
}

static int in_range(const tw_var *v, double x)
{
    int lo = v->lo_open ? (x > v->lo) : (x >= v->lo);
    int hi = v->hi_open ? (x < v->hi) : (x <= v->hi);
    return lo && hi;
}

int twf_check_structural(twf *c, unsigned vr, double x, const char *fn)
{
    const tw_var *v;
    if (vr == TWF_VR_NQ) {
        if (!(x >= TWF_NQ_MIN && x <= TWF_NQ_MAX && floor(x) == x))
            return ERR(c, "%s: structural parameter 'nq' = %.17g is out of range: nq (the "
                       "points of q's output grid) must be an integer in [%g, %g]; value "
                       "unchanged", fn, x, TWF_NQ_MIN, TWF_NQ_MAX);
        return TWF_OK;
    }
    v = &TW_VARS[vr];
    if (!(in_range(v, x) && floor(x) == x))
        return ERR(c, "%s: structural parameter '%s' = %.17g is out of range: it must be an "
                   "integer in %s; value unchanged", fn, v->name, x, v->range);
    return TWF_OK;
}

/* ---------------------------------------------------------------------------------- */
/* FMU state                                                                          */

typedef unsigned long long u64;

static u64 fnv1a(const unsigned char *p, size_t n, u64 h)
{
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}
#define FNV_OFFSET 14695981039346656037ull

static void put_u32(unsigned char *p, unsigned long x)
{
    int i;
    for (i = 0; i < 4; i++) p[i] = (unsigned char)((x >> (8 * i)) & 0xffu);
}

static void put_u64(unsigned char *p, u64 x)
{
    int i;
    for (i = 0; i < 8; i++) p[i] = (unsigned char)((x >> (8 * i)) & 0xffu);
}

static unsigned long get_u32(const unsigned char *p)
{
    unsigned long x = 0;
    int i;
    for (i = 3; i >= 0; i--) x = (x << 8) | p[i];
    return x;
}

static u64 get_u64(const unsigned char *p)
{
    u64 x = 0;
    int i;
    for (i = 7; i >= 0; i--) x = (x << 8) | p[i];
    return x;
}

static void put_f64(unsigned char *p, double d)
{
    u64 x;
    memcpy(&x, &d, sizeof x);
    put_u64(p, x);
}

static double get_f64(const unsigned char *p)
{
    u64 x = get_u64(p);
    double d;
    memcpy(&d, &x, sizeof d);
    return d;
}

/* offsets (tw_fmu.h) */
enum {
    OFF_MAGIC = 0, OFF_FORMAT = 8, OFF_LAYOUT = 12, OFF_TOTAL = 16, OFF_TABLE = 24,
    OFF_FINGER = 32, OFF_NST = 40, OFF_N = 48, OFF_PHASE = 52, OFF_CORE = 56,
    OFF_NVARS = 60, OFF_NSTR = 64, OFF_STRLEN = 68, OFF_MSGLEN = 72, OFF_ZERO = 76,
    OFF_SUM = 80
};
#define PAY_T0 TWF_STATE_HEADER
#define PAY_VAL (PAY_T0 + 8u)
#define PAY_STR (PAY_VAL + 8u * (unsigned)TW_NVARS)
#define PAY_ERR (PAY_STR + (unsigned)(TWF_NSTR * TWF_STR))
#define PAY_CORE (PAY_ERR + (unsigned)TWF_MSG)
/* the largest core state: n at the top of the table's range of n */
#define MAX_NST TW_STATE_SIZE((size_t)TW_VARS[TW_VR_n].hi)

static const char MAGIC[8] = {'T', 'W', 'N', 'S', 'T', 'A', 'T', 'E'};

static size_t state_bytes(size_t nst) { return PAY_CORE + 8u * nst; }

static u64 table_id(void)
{
    return fnv1a((const unsigned char *)TW_GUID, strlen(TW_GUID), FNV_OFFSET);
}

/* everything that defines the instance: every parameter's name and value (the
 * physical parameters, n, scheme, sliding, sliding_rule and the step rule's dt, dt_max,
 * cfl), in table order */
static u64 fingerprint(const double *val, const char str[TWF_NSTR][TWF_STR])
{
    u64 h = FNV_OFFSET;
    unsigned char b[8];
    int i;
    for (i = 0; i < TW_NVARS; i++) {
        const tw_var *v = &TW_VARS[i];
        if (v->causality != 'p') continue;
        h = fnv1a((const unsigned char *)v->name, strlen(v->name) + 1, h);
        if (v->type == 'S') {
            const char *s = str[str_slot((unsigned)i)];
            h = fnv1a((const unsigned char *)s, strlen(s) + 1, h);
        } else {
            put_f64(b, val[i]);
            h = fnv1a(b, 8, h);
        }
    }
    return h;
}

static u64 checksum(const unsigned char *s, size_t total)
{
    static const unsigned char zero[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    u64 h = fnv1a(s, OFF_SUM, FNV_OFFSET);
    h = fnv1a(zero, 8, h);
    return fnv1a(s + OFF_SUM + 8, total - (OFF_SUM + 8), h);
}

static void write_state(const twf *c, unsigned char *s, size_t nst)
{
    size_t total = state_bytes(nst), j;
    int i;
    memset(s, 0, total);
    memcpy(s + OFF_MAGIC, MAGIC, 8);
    put_u32(s + OFF_FORMAT, TWF_STATE_FORMAT);
    put_u32(s + OFF_LAYOUT, TW_STATE_LAYOUT);
    put_u64(s + OFF_TOTAL, (u64)total);
    put_u64(s + OFF_TABLE, table_id());
    put_u64(s + OFF_FINGER, fingerprint(c->val, (const char(*)[TWF_STR])c->str));
    put_u64(s + OFF_NST, (u64)nst);
    put_u32(s + OFF_N, c->core ? (unsigned long)tw_n(c->core) : 0ul);
    put_u32(s + OFF_PHASE, (unsigned long)c->phase);
    put_u32(s + OFF_CORE, c->core ? 1ul : 0ul);
    put_u32(s + OFF_NVARS, (unsigned long)TW_NVARS);
    put_u32(s + OFF_NSTR, (unsigned long)TWF_NSTR);
    put_u32(s + OFF_STRLEN, (unsigned long)TWF_STR);
    put_u32(s + OFF_MSGLEN, (unsigned long)TWF_MSG);
    put_f64(s + PAY_T0, c->t0);
    for (i = 0; i < TW_NVARS; i++) put_f64(s + PAY_VAL + 8u * (unsigned)i, c->val[i]);
    memcpy(s + PAY_STR, c->str, sizeof c->str);
    memcpy(s + PAY_ERR, c->err, TWF_MSG);
    if (c->core) {
        const double *st = tw_state(c->core);
        for (j = 0; j < nst; j++) put_f64(s + PAY_CORE + 8u * j, st[j]);
    }
    put_u64(s + OFF_SUM, checksum(s, total));
}

static int terminated_within(const unsigned char *p, size_t n)
{
    return memchr(p, '\0', n) != NULL;
}

/* The checks of a state that need no core (tw_fmu.h): TWF_OK, or TWF_ERROR with the
 * reason in why.  size: the bytes available. */
static int validate(const twf *c, const unsigned char *s, size_t size, char *why)
{
    u64 total, nst;
    unsigned long phase, has_core, n;
    double val[TW_NVARS];
    char str[TWF_NSTR][TWF_STR];
    int i;
#define WHY(...) (snprintf(why, TWF_MSG, __VA_ARGS__), TWF_ERROR)
    (void)c;   /* the same checks for both FMI versions */
    if (!s) return WHY("no state (NULL)");
    if (size < TWF_STATE_HEADER)
        return WHY("%lu bytes are too short for a state (its header has %u bytes)",
                   (unsigned long)size, TWF_STATE_HEADER);
    if (memcmp(s + OFF_MAGIC, MAGIC, 8) != 0) return WHY("not a " MODEL " state (no magic)");
    if (get_u32(s + OFF_FORMAT) != TWF_STATE_FORMAT)
        return WHY("state format version %lu, this FMU reads version %u",
                   get_u32(s + OFF_FORMAT), TWF_STATE_FORMAT);
    if (get_u32(s + OFF_LAYOUT) != TW_STATE_LAYOUT)
        return WHY("core state layout %lu, this FMU's core has layout %d",
                   get_u32(s + OFF_LAYOUT), TW_STATE_LAYOUT);
    total = get_u64(s + OFF_TOTAL);
    if (total != (u64)size)
        return WHY("the state says it has %llu bytes, %lu were given (truncated or padded)",
                   total, (unsigned long)size);
    if (get_u32(s + OFF_NVARS) != (unsigned long)TW_NVARS
        || get_u32(s + OFF_NSTR) != (unsigned long)TWF_NSTR
        || get_u32(s + OFF_STRLEN) != (unsigned long)TWF_STR
        || get_u32(s + OFF_MSGLEN) != (unsigned long)TWF_MSG || get_u32(s + OFF_ZERO) != 0)
        return WHY("the state's table sizes are not this build's");
    if (get_u64(s + OFF_TABLE) != table_id())
        return WHY("a state of another variable table (another build of the FMU)");
    nst = get_u64(s + OFF_NST);
    n = get_u32(s + OFF_N);
    phase = get_u32(s + OFF_PHASE);
    has_core = get_u32(s + OFF_CORE);
    if (has_core > 1) return WHY("header field has_core = %lu is not 0 or 1", has_core);
    if (!(phase == TWF_INSTANTIATED || phase == TWF_INITIALIZATION || phase == TWF_STEP
          || phase == TWF_TERMINATED))
        return WHY("header field phase = %lu is not a phase of a saved instance", phase);
    if (has_core && phase != TWF_STEP && phase != TWF_TERMINATED)
        return WHY("a core in phase %lu (only after initialisation)", phase);
    if (has_core) {
        if (!in_range(&TW_VARS[TW_VR_n], (double)n))
            return WHY("header field n = %lu is out of range %s", n, TW_VARS[TW_VR_n].range);
        if (nst != (u64)TW_STATE_SIZE(n))
            return WHY("header field nst = %llu does not match n = %lu (layout %d: %lu)", nst,
                       n, TW_STATE_LAYOUT, (unsigned long)TW_STATE_SIZE(n));
    } else if (n != 0 || nst != 0) {
        return WHY("a state without a core with n = %lu, nst = %llu", n, nst);
    }
    if (nst > (u64)MAX_NST || total != (u64)state_bytes((size_t)nst))
        return WHY("the size %llu bytes does not match nst = %llu", total, nst);
    if (get_u64(s + OFF_SUM) != checksum(s, size))
        return WHY("checksum mismatch (a corrupted state)");
    /* the payload */
    if (!isfinite(get_f64(s + PAY_T0))) return WHY("start time is not finite");
    for (i = 0; i < TW_NVARS; i++) {
        const tw_var *v = &TW_VARS[i];
        double x = val[i] = get_f64(s + PAY_VAL + 8u * (unsigned)i);
        if (v->type == 'B' && x != 0.0 && x != 1.0)
            return WHY("Boolean '%s' = %g is not 0 or 1", v->name, x);
        if (v->type == 'I' && !(x >= -2147483648.0 && x <= 2147483647.0 && floor(x) == x))
            return WHY("Integer '%s' = %g is not a 32-bit integer", v->name, x);
    }
    memcpy(str, s + PAY_STR, sizeof str);
    for (i = 0; i < TWF_NSTR; i++)
        if (!terminated_within((const unsigned char *)str[i], TWF_STR))
            return WHY("String value %d is not terminated", i);
    if (!terminated_within(s + PAY_ERR, TWF_MSG)) return WHY("message is not terminated");
    if (has_core && val[TW_VR_n] != 0.0 && val[TW_VR_n] != (double)n)
        return WHY("header n = %lu, parameter n = %g", n, val[TW_VR_n]);
    if (!(in_range(&TW_VARS[TW_VR_n], val[TW_VR_n])))
        return WHY("parameter n = %g is out of range %s", val[TW_VR_n],
                   TW_VARS[TW_VR_n].range);
    if (get_u64(s + OFF_FINGER) != fingerprint(val, (const char(*)[TWF_STR])str))
        return WHY("the fingerprint does not match the state's parameters");
    return TWF_OK;
#undef WHY
}

static void *mem_alloc(twf *c, size_t n)
{
    return c->alloc ? c->alloc(n, 1) : calloc(n, 1);
}

static void mem_free(twf *c, void *p)
{
    if (!p) return;
    if (c->dealloc)
        c->dealloc(p);
    else
        free(p);
}

/* the total size of one of our in-memory states (0: not one) */
static size_t own_size(const void *state)
{
    const unsigned char *s = (const unsigned char *)state;
    u64 total;
    if (!s || memcmp(s, MAGIC, 8) != 0) return 0;
    total = get_u64(s + OFF_TOTAL);
    return total >= PAY_CORE && total <= (u64)state_bytes(MAX_NST) ? (size_t)total : 0;
}

int twf_get_state(twf *c, void **state, const char *fn)
{
    size_t nst = c->core ? tw_state_size(c->core) : 0, total = state_bytes(nst);
    unsigned char *s;
    if (!state) return ERR(c, "%s: no place for the state (NULL)", fn);
    if (c->phase == TWF_CONFIGURATION)
        return ERR(c, "%s is not allowed in Configuration Mode", fn);
    s = (unsigned char *)*state;
    if (s && own_size(s) != total) {    /* reuse only a state of the same size */
        mem_free(c, s);
        s = NULL;
        *state = NULL;
    }
    if (!s) s = (unsigned char *)mem_alloc(c, total);
    if (!s) return ERR(c, "%s: out of memory", fn);
    write_state(c, s, nst);
    *state = s;
    return TWF_OK;
}

/* the step-rule settings among the parameters against the core's state */
static int rule_matches(const double *val, const double *st, char *why)
{
    if (val[TW_VR_dt] != 0.0) {
        if (st[TW_ST_CFL] != 0.0 || st[TW_ST_DT] != val[TW_VR_dt])
            return snprintf(why, TWF_MSG, "its step (dt = %g, cfl = %g) is not the fixed "
                            "dt = %g of its parameters", st[TW_ST_DT], st[TW_ST_CFL],
                            val[TW_VR_dt]), 0;
    } else if (st[TW_ST_CFL] != val[TW_VR_cfl] || st[TW_ST_DTMAX] != val[TW_VR_dt_max]) {
        return snprintf(why, TWF_MSG, "its step rule (cfl = %g, dt_max = %g) is not its "
                        "parameters' (cfl = %g, dt_max = %g)", st[TW_ST_CFL],
                        st[TW_ST_DTMAX], val[TW_VR_cfl], val[TW_VR_dt_max]), 0;
    }
    if ((val[TW_VR_differentiate_velocity] != 0.0) != (st[TW_ST_DIFF] != 0.0))
        return snprintf(why, TWF_MSG, "its velocity differentiation (%g) is not its "
                        "parameter's", st[TW_ST_DIFF]), 0;
    return 1;
}

int twf_set_state(twf *c, const void *state, const char *fn)
{
    const unsigned char *s = (const unsigned char *)state;
    size_t total = own_size(state), nst, j;
    char why[TWF_MSG], str[TWF_NSTR][TWF_STR];
    double val[TW_NVARS], *buf = NULL;
    tw_core *core = NULL, *fresh = NULL;
    int i, has_core;
    if (!total) return ERR(c, "%s: not a " MODEL " state; previous state kept", fn);
    if (validate(c, s, total, why) != TWF_OK)
        return ERR(c, "%s: %s; previous state kept", fn, why);
    for (i = 0; i < TW_NVARS; i++) val[i] = get_f64(s + PAY_VAL + 8u * (unsigned)i);
    memcpy(str, s + PAY_STR, sizeof str);
    has_core = get_u32(s + OFF_CORE) != 0;
    nst = (size_t)get_u64(s + OFF_NST);
    if (c->phase == TWF_CONFIGURATION)
        return ERR(c, "%s is not allowed in Configuration Mode; previous state kept", fn);
    if ((c->phase == TWF_STEP || c->phase == TWF_TERMINATED)
        && get_u64(s + OFF_FINGER) != fingerprint(c->val, (const char(*)[TWF_STR])c->str)) {
        if (val[TW_VR_n] != c->val[TW_VR_n])
            return ERR(c, "%s: the state is for n = %g mesh points, this instance has "
                       "n = %g; previous state kept", fn, val[TW_VR_n], c->val[TW_VR_n]);
        return ERR(c, "%s: the state belongs to an instance with other parameters (its "
                   "fingerprint %016llx, this instance's %016llx); previous state kept", fn,
                   get_u64(s + OFF_FINGER),
                   fingerprint(c->val, (const char(*)[TWF_STR])c->str));
    }
    if (has_core) {
        double t0 = get_f64(s + PAY_T0);
        if (c->core && tw_state_size(c->core) == nst
            && get_u64(s + OFF_FINGER) == fingerprint(c->val, (const char(*)[TWF_STR])c->str)) {
            core = c->core;      /* the same parameters: this instance's core */
        } else {
            /* another parameter set: build its core (outside doStep) */
            if (build_core(val, str, t0, &fresh, why) != TW_OK)
                return ERR(c, "%s: the state's parameters are not valid (%s); previous "
                           "state kept", fn, why);
            core = fresh;
        }
        buf = (double *)mem_alloc(c, nst * sizeof(double));
        if (!buf) {
            tw_core_free(fresh);
            return ERR(c, "%s: out of memory; previous state kept", fn);
        }
        for (j = 0; j < nst; j++) buf[j] = get_f64(s + PAY_CORE + 8u * j);
        if (tw_state_size(core) != nst || !rule_matches(val, buf, why)
            || tw_check_state(core, buf, why, TWF_MSG) != TW_OK) {
            if (tw_state_size(core) != nst) snprintf(why, TWF_MSG, "state size mismatch");
            mem_free(c, buf);
            tw_core_free(fresh);
            return ERR(c, "%s: the core's state is not valid: %s; previous state kept", fn,
                       why);
        }
        /* commit: nothing below can fail */
        memcpy(tw_state(core), buf, nst * sizeof(double));
        tw_state_changed(core);
        mem_free(c, buf);
        if (fresh) {
            tw_core_free(c->core);
            c->core = fresh;
        }
    } else {
        twf_free(c);
    }
    memcpy(c->val, val, sizeof c->val);
    memcpy(c->str, str, sizeof c->str);
    memcpy(c->err, s + PAY_ERR, TWF_MSG);
    c->discarded = 0;
    c->phase = (twf_phase)get_u32(s + OFF_PHASE);
    c->t0 = get_f64(s + PAY_T0);
    return TWF_OK;
}

int twf_free_state(twf *c, void **state)
{
    if (!state) return ERR(c, "FreeFMUState: no state (NULL)");
    mem_free(c, *state);
    *state = NULL;
    return TWF_OK;
}

int twf_state_size(twf *c, const void *state, size_t *size, const char *fn)
{
    size_t total = own_size(state);
    if (!size) return ERR(c, "%s: no place for the size (NULL)", fn);
    if (!total) return ERR(c, "%s: not a " MODEL " state", fn);
    *size = total;
    return TWF_OK;
}

int twf_serialize(twf *c, const void *state, unsigned char *bytes, size_t size,
                  const char *fn)
{
    size_t total = own_size(state);
    if (!total) return ERR(c, "%s: not a " MODEL " state", fn);
    if (!bytes || size < total)
        return ERR(c, "%s: buffer of %lu bytes is too small (%lu needed)", fn,
                   (unsigned long)size, (unsigned long)total);
    memcpy(bytes, state, total);
    return TWF_OK;
}

int twf_deserialize(twf *c, const unsigned char *bytes, size_t size, void **state,
                    const char *fn)
{
    char why[TWF_MSG];
    void *s;
    if (!state) return ERR(c, "%s: no place for the state (NULL)", fn);
    if (validate(c, bytes, size, why) != TWF_OK)
        return ERR(c, "%s: not a valid serialised " MODEL " state: %s", fn, why);
    s = mem_alloc(c, size);
    if (!s) return ERR(c, "%s: out of memory", fn);
    memcpy(s, bytes, size);
    *state = s;
    return TWF_OK;
}
