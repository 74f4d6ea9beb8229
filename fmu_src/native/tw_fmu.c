/* tw_fmu.c: the FMI-version and model independent half of the native FMUs' wrappers
 * (tw_fmu.h; the model behind twf_model: tw_model.c, tv_model.c).
 *
 * C99, no globals, no allocation but in the model's build (the core, built outside
 * doStep) and in the FMU-state functions; no physics (the cores: twcore.h, tvcore.h).
 */
#include "tw_fmu.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------------------------- */
/* messages                                                                           */

const char *const TWF_CATEGORIES[TWF_NCATEGORIES] = {"logStatusWarning", "logStatusDiscard",
                                                     "logStatusError", "logAll"};

/* the category bit of a message of this status (tw_fmu.h) */
static unsigned category_of(int status)
{
    return status == TWF_ERROR     ? TWF_LOG_ERROR
           : status == TWF_DISCARD ? TWF_LOG_DISCARD
           : status == TWF_WARNING ? TWF_LOG_WARNING
                                   : TWF_LOG_ALL;
}

static const char *category_name(unsigned bit)
{
    int i;
    for (i = 0; i < TWF_NCATEGORIES; i++)
        if (bit == 1u << i) return TWF_CATEGORIES[i];
    return TWF_CATEGORIES[TWF_NCATEGORIES - 1];
}

int twf_msg(twf *c, int status, const char *fmt, ...)
{
    char buf[2 * TWF_MSG];
    unsigned bit = category_of(status);
    va_list ap;
    /* FMI 2.0 (2.1.5) and 3.0 (logMessage): the logger "should only" / "must only be
     * called for log categories that were enabled"; before the twenty-third session
     * every message of Warning or worse was passed whatever the importer enabled */
    if (!c->log || !(c->log_on & bit)) return status;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->log(c->env, c->name, status, category_name(bit), buf);
    return status;
}

int twf_set_debug_logging(twf *c, int on, size_t n, const char *const cats[], const char *fn)
{
    const unsigned all = (1u << TWF_NCATEGORIES) - 1u;
    unsigned bits = 0;
    size_t i;
    int k;
    if (n == 0) {        /* "If nCategories = 0, loggingOn applies to all log categories" */
        c->log_on = on ? all : 0u;
        return TWF_OK;
    }
    for (i = 0; i < n; i++) {
        const char *name = cats ? cats[i] : NULL;
        for (k = 0; k < TWF_NCATEGORIES && !(name && strcmp(name, TWF_CATEGORIES[k]) == 0); k++)
            ;
        if (k == TWF_NCATEGORIES)
            /* every name checked before one is applied: a refused call changes nothing */
            return twf_error(c, "%s: log category %s%s%s (categories[%lu]) is not one of this "
                       "FMU's categories (modelDescription.xml, LogCategories): %s, %s, %s, "
                       "%s; logging unchanged", fn, name ? "'" : "", name ? name : "NULL",
                       name ? "'" : "", (unsigned long)i, TWF_CATEGORIES[0],
                       TWF_CATEGORIES[1], TWF_CATEGORIES[2], TWF_CATEGORIES[3]);
        /* logAll stands for every category (FMI 2.0, 2.2.4: "Log all messages") */
        bits |= (1u << k) == TWF_LOG_ALL ? all : 1u << k;
    }
    c->log_on = on ? (c->log_on | bits) : (c->log_on & ~bits);
    return TWF_OK;
}

int twf_error(twf *c, const char *fmt, ...)
{
    char buf[2 * TWF_MSG];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    return twf_msg(c, TWF_ERROR, "%s: %s", c->model->id, buf);
}

#define ERR twf_error

/* The state the instance is in, in the words of its FMI version's state machine (FMI
 * 2.0.4, 4.2.4: instantiated, initializationMode, stepComplete, stepFailed, terminated,
 * error; FMI 3.0.2: Instantiated, Configuration Mode, Initialization Mode, Step Mode,
 * Terminated), for the message of a call out of order, which names the call and the
 * state: naming only what to call first misleads where that call was made already
 * ("fmi2ExitInitializationMode without fmi2EnterInitializationMode" in Step Mode). */
const char *twf_state_name(const twf *c)
{
    switch (c->phase) {
    case TWF_INSTANTIATED: return c->fmi3 ? "Instantiated" : "instantiated";
    case TWF_CONFIGURATION: return "Configuration Mode";
    case TWF_INITIALIZATION: return c->fmi3 ? "Initialization Mode" : "initializationMode";
    case TWF_STEP:
        if (!c->core)   /* fmi2ExitInitializationMode answered Error (a bad parameter) */
            return c->fmi3 ? "Step Mode after a failed fmi3ExitInitializationMode"
                           : "error (after a failed fmi2ExitInitializationMode)";
        if (c->discarded) return c->fmi3 ? "Step Mode (the last step discarded)" : "stepFailed";
        return c->fmi3 ? "Step Mode" : "stepComplete";
    default: return c->fmi3 ? "Terminated" : "terminated";
    }
}

/* ---------------------------------------------------------------------------------- */
/* instance and life cycle                                                            */

/* the slot of a String variable in twf.str (-1: not a String) */
static int str_slot(const twf *c, unsigned vr)
{
    return c->model->str_slot ? c->model->str_slot(vr) : -1;
}

static void set_defaults(twf *c)
{
    const twf_model *m = c->model;
    int i;
    memset(c->str, 0, sizeof c->str);
    for (i = 0; i < m->nvars; i++) {
        c->val[i] = m->vars[i].start;
        if (m->vars[i].type == 'S')
            snprintf(c->str[str_slot(c, (unsigned)i)], TWF_STR, "%s", m->vars[i].start_str);
    }
    c->nq = TWF_NQ_DEFAULT;
    c->t0 = 0.0;
    c->err[0] = '\0';
}

void twf_init(twf *c, const twf_model *model, const char *api, int fmi3, const char *name,
              twf_logger *log, void *env, twf_alloc *alloc, twf_dealloc *dealloc,
              int logging)
{
    memset(c, 0, sizeof *c);
    c->model = model;
    c->api = api;
    c->fmi3 = fmi3;
    c->log = log;
    c->env = env;
    c->alloc = alloc;
    c->dealloc = dealloc;
    /* loggingOn: every category; else the status categories (tw_fmu.h) */
    c->log_on = logging ? (1u << TWF_NCATEGORIES) - 1u
                        : TWF_LOG_WARNING | TWF_LOG_DISCARD | TWF_LOG_ERROR;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    set_defaults(c);
    c->phase = TWF_INSTANTIATED;
}

void twf_free(twf *c)
{
    if (c->core) c->model->free(c->core);
    c->core = NULL;
}

unsigned twf_vr_array(const twf *c)
{
    return c->model->array ? (unsigned)c->model->nvars : (unsigned)-1;
}

unsigned twf_vr_time(const twf *c)
{
    return (unsigned)c->model->nvars + (c->model->array ? 1u : 0u);
}

unsigned twf_vr_nq(const twf *c)
{
    return c->model->array ? (unsigned)c->model->nvars + 2u : (unsigned)-1;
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
        return ERR(c, "%s in state %s: allowed only after %sInstantiate or %sReset", fn,
                   twf_state_name(c), c->api, c->api);
    if (!isfinite(start)) return ERR(c, "start time %g is not finite", start);
    c->t0 = start;
    return TWF_OK;
}

int twf_enter_configuration(twf *c)
{
    if (!c->model->array)
        return ERR(c, "%sEnterConfigurationMode: this FMU has no structural parameters "
                   "(nothing to configure)", c->api);
    if (c->phase != TWF_INSTANTIATED)
        return ERR(c, "%sEnterConfigurationMode in state %s: allowed only after "
                   "%sInstantiate or %sReset (the structural parameters are fixed after "
                   "that: no Reconfiguration Mode)",
                   c->api, twf_state_name(c), c->api, c->api);
    c->phase = TWF_CONFIGURATION;
    return TWF_OK;
}

int twf_exit_configuration(twf *c)
{
    if (c->phase != TWF_CONFIGURATION)
        return ERR(c, "%sExitConfigurationMode in state %s: allowed only in Configuration "
                   "Mode (after %sEnterConfigurationMode)", c->api, twf_state_name(c), c->api);
    c->phase = TWF_INSTANTIATED;
    return TWF_OK;
}

int twf_enter_initialization(twf *c, const char *fn)
{
    if (c->phase != TWF_INSTANTIATED)
        return ERR(c, "%s in state %s: allowed only after %sInstantiate%s", fn,
                   twf_state_name(c), c->api,
                   c->fmi3 ? " (or fmi3ExitConfigurationMode)" : " (or fmi2SetupExperiment)");
    c->phase = TWF_INITIALIZATION;
    return TWF_OK;
}

/* the core for the values val, str, t0: every numeric parameter of the table in its
 * range, then the model's build; TWF_OK, or TWF_ERROR with the reason in err */
static int build_core(const twf_model *m, const double *val, char str[TWF_NSTR][TWF_STR],
                      double t0, void **out, char *err)
{
    int i;
    err[0] = '\0';
    *out = NULL;
    for (i = 0; i < m->nvars; i++) {
        const tw_var *v = &m->vars[i];
        if (v->causality != 'p' || v->type == 'S' || v->type == 'B') continue;
        if (!twf_check_value(v, val[i], "parameter", err, TWF_MSG)) return TWF_ERROR;
    }
    return m->build(val, str, t0, out, err);
}

int twf_exit_initialization(twf *c, const char *fn)
{
    if (c->phase != TWF_INITIALIZATION)
        return ERR(c, "%s in state %s: allowed only in Initialization Mode (call "
                   "%sEnterInitializationMode first)", fn, twf_state_name(c), c->api);
    c->phase = TWF_STEP;
    c->discarded = 0;
    twf_free(c);
    if (build_core(c->model, c->val, c->str, c->t0, &c->core, c->err) != TWF_OK)
        return ERR(c, "cannot initialise: %s", c->err);
    return TWF_OK;
}

int twf_terminate(twf *c, const char *fn)
{
    /* FMI 2.0 (4.2.4, the co-simulation state machine): fmi2Terminate only in
     * stepComplete or stepFailed; FMI 3.0: fmi3Terminate in the super state Initialized,
     * and "a function call not allowed in the current state ... must return fmi3Error".
     * Not after a failed ExitInitializationMode (FMI 2.0's state error, where the table
     * allows only Reset and FreeInstance; the Reference FMUs answer Error there too).
     * Before the twenty-third session a second call, or one before initialisation,
     * answered OK; before the probe24c session one after a failed initialisation (this
     * project's clean-up code terminated there: it frees such an instance now). */
    if (c->phase == TWF_STEP && !c->core)
        return ERR(c, "%s in state %s: the instance was never initialised (nothing to "
                   "terminate; call %sFreeInstance, or %sReset and initialise again)", fn,
                   twf_state_name(c), c->api, c->api);
    if (c->phase == TWF_TERMINATED)
        return ERR(c, "%s in state %s: the instance is terminated already (call "
                   "%sTerminate once; %sReset to simulate again)", fn, twf_state_name(c),
                   c->api, c->api);
    if (c->phase != TWF_STEP)
        return ERR(c, "%s before initialisation (state %s): allowed only after "
                   "%sExitInitializationMode (nothing to terminate; %sFreeInstance frees "
                   "the instance)", fn, twf_state_name(c), c->api, c->api);
    c->phase = TWF_TERMINATED;
    return TWF_OK;
}

int twf_do_step(twf *c, double t, double h)
{
    int rc;
    if (c->phase != TWF_STEP) {
        if (c->phase == TWF_TERMINATED)
            return ERR(c, "%sDoStep after %sTerminate (state %s): call %sReset and "
                       "initialise again", c->api, c->api, twf_state_name(c), c->api);
        return ERR(c, "%sDoStep before initialisation (state %s): call "
                   "%sEnterInitializationMode and %sExitInitializationMode first", c->api,
                   twf_state_name(c), c->api, c->api);
    }
    if (!c->core)
        return ERR(c, "%sDoStep in state %s: not initialised: %s", c->api, twf_state_name(c),
                   c->err);
    if (!(h > 0.0 && isfinite(h))) {
        /* FMI 3.0 (fmi3DoStep): "communicationStepSize must be > 0.0"; the wheel's core
         * takes h = 0 as a step of nothing (and its message for h < 0 says ">= 0"), so
         * before the probe22b session the wheel answered OK where the vehicle answered
         * Discard: now every model alike, one message */
        c->discarded = 1;
        return twf_msg(c, TWF_DISCARD, "%s: doStep(t = %.17g, h = %.17g) rejected: "
                       "communication step h = %g must be > 0 and finite", c->model->id,
                       t, h, h);
    }
    {
        /* the master's time must be the FMU's (every model: before, the vehicle ignored
         * t and stepped from a NaN or a wrong time); the tolerance is the wheel core's */
        double tc = c->model->time(c->core), tol = 1e-9 * (fabs(tc) > 1.0 ? fabs(tc) : 1.0);
        if (isfinite(h) && tol < 1e-9 * h) tol = 1e-9 * h;
        if (!(isfinite(t) && fabs(t - tc) <= tol)) {
            c->discarded = 1;
            return twf_msg(c, TWF_DISCARD, "%s: doStep(t = %.17g, h = %.17g) rejected: "
                           "doStep current time t = %.17g does not match the FMU's time "
                           "%.17g (set a saved state to go back in time)", c->model->id, t,
                           h, t, tc);
        }
    }
    rc = c->model->do_step(c->core, c->val, t, h);
    c->discarded = rc == TWF_DISCARD;
    if (rc == TWF_OK) return TWF_OK;
    if (rc == TWF_WARNING)   /* a completed step, less accurate than asked (the monitor) */
        return twf_msg(c, TWF_WARNING, "%s: doStep(t = %.17g, h = %.17g): %s",
                       c->model->id, t, h, c->model->message(c->core));
    if (rc == TWF_DISCARD)
        return twf_msg(c, TWF_DISCARD, "%s: doStep(t = %.17g, h = %.17g) rejected: %s",
                       c->model->id, t, h, c->model->message(c->core));
    return ERR(c, "doStep(t = %.17g, h = %.17g) failed: %s", t, h,
               c->model->message(c->core));
}

int twf_last_successful_time(const twf *c, double *t)
{
    if (!c->core) return 0;
    *t = c->model->time(c->core);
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

static const char *var_name(const twf *c, unsigned vr)
{
    return vr < (unsigned)c->model->nvars ? c->model->vars[vr].name
           : vr == twf_vr_array(c) ? "q" : vr == twf_vr_nq(c) ? "nq" : "time";
}

static char var_type(const twf *c, unsigned vr)
{
    return vr < (unsigned)c->model->nvars ? c->model->vars[vr].type
           : vr == twf_vr_nq(c) ? 'I' : 'R';
}

static int check_vr(twf *c, unsigned vr, char type, const char *fn)
{
    /* beyond the table (FMI 3.0): q, time, nq of a model with an array; time of one
     * without */
    unsigned nv = (unsigned)c->model->nvars
                  + (c->fmi3 ? (c->model->array ? 3u : 1u) : 0u);
    if (vr >= nv)
        return ERR(c, "%s: value reference %u does not exist (0..%u)", fn, vr, nv - 1);
    if (var_type(c, vr) != type) {
        if (!strchr("RIBS", type))
            return ERR(c, "%s: this FMU has no variable of this type (value reference %u "
                       "is '%s')", fn, vr, var_name(c, vr));
        return ERR(c, "%s: variable '%s' (value reference %u) is not of this type (%s)", fn,
                   var_name(c, vr), vr, type_name(c, type));
    }
    return TWF_OK;
}

/* may variable vr be set now? */
static int settable(twf *c, unsigned vr, const char *fn)
{
    const tw_var *v;
    if (vr == twf_vr_nq(c)) {
        if (c->phase != TWF_CONFIGURATION)
            return ERR(c, "%s in state %s: 'nq' is a structural parameter (the size of "
                       "q): set it in Configuration Mode (fmi3EnterConfigurationMode after "
                       "fmi3Instantiate or fmi3Reset); value unchanged", fn,
                       twf_state_name(c));
        return TWF_OK;
    }
    if (vr >= (unsigned)c->model->nvars)
        return ERR(c, "%s: '%s' is %s and cannot be set", fn, var_name(c, vr),
                   vr == twf_vr_array(c) ? "an output" : "the independent variable");
    v = &c->model->vars[vr];
    if (v->causality == 'o')
        return ERR(c, "%s: '%s' is an output and cannot be set", fn, v->name);
    if (c->phase == TWF_CONFIGURATION)
        return ERR(c, "%s: in Configuration Mode only the structural parameter 'nq' may be "
                   "set, not '%s'", fn, v->name);
    if (v->causality == 'p' && c->phase != TWF_INSTANTIATED && c->phase != TWF_INITIALIZATION)
        return ERR(c, "%s in state %s: parameter '%s' is fixed: set it before "
                   "%sExitInitializationMode (or call %sReset); value unchanged", fn,
                   twf_state_name(c), v->name, c->api, c->api);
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

double twf_value(const twf *c, unsigned vr)
{
    if (vr == twf_vr_nq(c)) return c->nq;
    if (vr == twf_vr_time(c)) {
        double t = c->t0;
        twf_last_successful_time(c, &t);
        return t;
    }
    return c->model->vars[vr].causality == 'o'
        ? c->model->output(c->core, c->val, c->t0, vr) : c->val[vr];
}

int twf_set_value(twf *c, unsigned vr, double x)
{
    if (vr == twf_vr_nq(c))
        c->nq = x;
    else
        c->val[vr] = x;
    return TWF_OK;
}

const char *twf_string(const twf *c, unsigned vr) { return c->str[str_slot(c, vr)]; }

int twf_set_strings(twf *c, const unsigned vr[], size_t nvr, const char *const value[],
                    const char *fn)
{
    size_t i;
    if (twf_access(c, vr, nvr, 'S', fn, 1) != TWF_OK) return TWF_ERROR;
    for (i = 0; i < nvr; i++)
        if (!value || !value[i] || strlen(value[i]) >= TWF_STR)
            return ERR(c, "%s: parameter '%s' must be %s (got %s)", fn,
                       c->model->vars[vr[i]].name, c->model->str_allowed(vr[i]),
                       value && value[i] ? "a string that is too long" : "NULL");
    for (i = 0; i < nvr; i++) snprintf(c->str[str_slot(c, vr[i])], TWF_STR, "%s", value[i]);
    return TWF_OK;
}

size_t twf_q_size(const twf *c) { return c->model->array ? (size_t)c->nq : 0; }

void twf_q(const twf *c, double *q)
{
    size_t m = twf_q_size(c);
    if (c->core) {
        c->model->q(c->core, q, m);
    } else {
        size_t j;
        for (j = 0; j < m; j++) q[j] = 0.0;
    }
}

int twf_check_structural(twf *c, unsigned vr, double x, const char *fn)
{
    const tw_var *v;
    if (vr == twf_vr_nq(c)) {
        if (!(x >= TWF_NQ_MIN && x <= TWF_NQ_MAX && floor(x) == x))
            return ERR(c, "%s: structural parameter 'nq' = %.17g is out of range: nq (the "
                       "points of q's output grid) must be an integer in [%g, %g]; value "
                       "unchanged", fn, x, TWF_NQ_MIN, TWF_NQ_MAX);
        return TWF_OK;
    }
    v = &c->model->vars[vr];
    if (!(twf_in_range(v, x) && floor(x) == x))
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
/* the payload's offsets: they follow from the model's numbers of variables and String
 * slots (the wheel's: those of format 6 as before the model interface) */
#define PAY_T0 TWF_STATE_HEADER
#define PAY_VAL (PAY_T0 + 8u)
#define PAY_STR(m) (PAY_VAL + 8u * (unsigned)(m)->nvars)
#define PAY_ERR(m) (PAY_STR(m) + (unsigned)((m)->nstr * TWF_STR))
#define PAY_CORE(m) (PAY_ERR(m) + (unsigned)TWF_MSG)
#define MAGIC(m) ((const unsigned char *)(m)->magic)

static size_t state_bytes(const twf_model *m, size_t nst) { return PAY_CORE(m) + 8u * nst; }

static u64 table_id(const twf_model *m)
{
    return fnv1a((const unsigned char *)m->guid, strlen(m->guid), FNV_OFFSET);
}

/* everything that defines the instance: every parameter's name and value (the
 * physical parameters, n, scheme, sliding, sliding_rule and the step rule's dt, dt_max,
 * cfl), in table order */
static u64 fingerprint(const twf *c, const double *val, const char str[TWF_NSTR][TWF_STR])
{
    u64 h = FNV_OFFSET;
    unsigned char b[8];
    int i;
    for (i = 0; i < c->model->nvars; i++) {
        const tw_var *v = &c->model->vars[i];
        if (v->causality != 'p') continue;
        h = fnv1a((const unsigned char *)v->name, strlen(v->name) + 1, h);
        if (v->type == 'S') {
            const char *s = str[str_slot(c, (unsigned)i)];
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
    const twf_model *m = c->model;
    size_t total = state_bytes(m, nst);
    int i;
    memset(s, 0, total);
    memcpy(s + OFF_MAGIC, MAGIC(m), 8);
    put_u32(s + OFF_FORMAT, TWF_STATE_FORMAT);
    put_u32(s + OFF_LAYOUT, m->layout);
    put_u64(s + OFF_TOTAL, (u64)total);
    put_u64(s + OFF_TABLE, table_id(m));
    put_u64(s + OFF_FINGER, fingerprint(c, c->val, (const char(*)[TWF_STR])c->str));
    put_u64(s + OFF_NST, (u64)nst);
    put_u32(s + OFF_N, c->core ? m->core_n(c->core) : 0ul);
    put_u32(s + OFF_PHASE, (unsigned long)c->phase);
    put_u32(s + OFF_CORE, c->core ? 1ul : 0ul);
    put_u32(s + OFF_NVARS, (unsigned long)m->nvars);
    put_u32(s + OFF_NSTR, (unsigned long)m->nstr);
    put_u32(s + OFF_STRLEN, (unsigned long)TWF_STR);
    put_u32(s + OFF_MSGLEN, (unsigned long)TWF_MSG);
    put_f64(s + PAY_T0, c->t0);
    for (i = 0; i < m->nvars; i++) put_f64(s + PAY_VAL + 8u * (unsigned)i, c->val[i]);
    memcpy(s + PAY_STR(m), c->str, (size_t)m->nstr * TWF_STR);
    memcpy(s + PAY_ERR(m), c->err, TWF_MSG);
    if (c->core) {
        const double *st = m->state(c->core);
        size_t j;
        for (j = 0; j < nst; j++) put_f64(s + PAY_CORE(m) + 8u * j, st[j]);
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
    const twf_model *m = c->model;
    u64 total, nst;
    unsigned long phase, has_core, n;
    double val[TWF_MAXVARS];
    char str[TWF_NSTR][TWF_STR];
    int i;
#define WHY(...) (snprintf(why, TWF_MSG, __VA_ARGS__), TWF_ERROR)
    if (!s) return WHY("no state (NULL)");
    if (size < TWF_STATE_HEADER)
        return WHY("%lu bytes are too short for a state (its header has %u bytes)",
                   (unsigned long)size, TWF_STATE_HEADER);
    if (memcmp(s + OFF_MAGIC, MAGIC(m), 8) != 0)
        return WHY("not a %s state (no magic)", m->id);
    if (get_u32(s + OFF_FORMAT) != TWF_STATE_FORMAT)
        return WHY("state format version %lu, this FMU reads version %u",
                   get_u32(s + OFF_FORMAT), TWF_STATE_FORMAT);
    if (get_u32(s + OFF_LAYOUT) != m->layout)
        return WHY("core state layout %lu, this FMU's core has layout %d",
                   get_u32(s + OFF_LAYOUT), (int)m->layout);
    total = get_u64(s + OFF_TOTAL);
    if (total != (u64)size)
        return WHY("the state says it has %llu bytes, %lu were given (truncated or padded)",
                   total, (unsigned long)size);
    if (get_u32(s + OFF_NVARS) != (unsigned long)m->nvars
        || get_u32(s + OFF_NSTR) != (unsigned long)m->nstr
        || get_u32(s + OFF_STRLEN) != (unsigned long)TWF_STR
        || get_u32(s + OFF_MSGLEN) != (unsigned long)TWF_MSG || get_u32(s + OFF_ZERO) != 0)
        return WHY("the state's table sizes are not this build's");
    if (get_u64(s + OFF_TABLE) != table_id(m))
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
        if (m->check_header(n, nst, why) != TWF_OK) return TWF_ERROR;
    } else if (n != 0 || nst != 0) {
        return WHY("a state without a core with n = %lu, nst = %llu", n, nst);
    }
    if (nst > (u64)m->max_nst() || total != (u64)state_bytes(m, (size_t)nst))
        return WHY("the size %llu bytes does not match nst = %llu", total, nst);
    if (get_u64(s + OFF_SUM) != checksum(s, size))
        return WHY("checksum mismatch (a corrupted state)");
    /* the payload */
    if (!isfinite(get_f64(s + PAY_T0))) return WHY("start time is not finite");
    for (i = 0; i < m->nvars; i++) {
        const tw_var *v = &m->vars[i];
        double x = val[i] = get_f64(s + PAY_VAL + 8u * (unsigned)i);
        if (v->type == 'B' && x != 0.0 && x != 1.0)
            return WHY("Boolean '%s' = %g is not 0 or 1", v->name, x);
        if (v->type == 'I' && !(x >= -2147483648.0 && x <= 2147483647.0 && floor(x) == x))
            return WHY("Integer '%s' = %g is not a 32-bit integer", v->name, x);
    }
    memset(str, 0, sizeof str);
    memcpy(str, s + PAY_STR(m), (size_t)m->nstr * TWF_STR);
    for (i = 0; i < m->nstr; i++)
        if (!terminated_within((const unsigned char *)str[i], TWF_STR))
            return WHY("String value %d is not terminated", i);
    if (!terminated_within(s + PAY_ERR(m), TWF_MSG)) return WHY("message is not terminated");
    if (m->check_values && m->check_values(val, (int)has_core, n, c->fmi3, why) != TWF_OK)
        return TWF_ERROR;
    if (get_u64(s + OFF_FINGER) != fingerprint(c, val, (const char(*)[TWF_STR])str))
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
static size_t own_size(const twf *c, const void *state)
{
    const twf_model *m = c->model;
    const unsigned char *s = (const unsigned char *)state;
    u64 total;
    if (!s || memcmp(s, MAGIC(m), 8) != 0) return 0;
    total = get_u64(s + OFF_TOTAL);
    return total >= PAY_CORE(m) && total <= (u64)state_bytes(m, m->max_nst()) ? (size_t)total
                                                                             : 0;
}

int twf_get_state(twf *c, void **state, const char *fn)
{
    size_t nst = c->core ? c->model->state_size(c->core) : 0;
    size_t total = state_bytes(c->model, nst);
    unsigned char *s;
    if (!state) return ERR(c, "%s: no place for the state (NULL)", fn);
    if (c->phase == TWF_CONFIGURATION)
        return ERR(c, "%s is not allowed in Configuration Mode", fn);
    s = (unsigned char *)*state;
    if (s && own_size(c, s) != total) {    /* reuse only a state of the same size */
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

int twf_set_state(twf *c, const void *state, const char *fn)
{
    const twf_model *m = c->model;
    const unsigned char *s = (const unsigned char *)state;
    size_t total = own_size(c, state), nst;
    char why[TWF_MSG], str[TWF_NSTR][TWF_STR];
    double val[TWF_MAXVARS], *buf = NULL;
    void *core = NULL, *fresh = NULL;
    int i, has_core, sv = m->size_vr;
    if (!total) return ERR(c, "%s: not a %s state; previous state kept", fn, m->id);
    if (validate(c, s, total, why) != TWF_OK)
        return ERR(c, "%s: %s; previous state kept", fn, why);
    for (i = 0; i < m->nvars; i++) val[i] = get_f64(s + PAY_VAL + 8u * (unsigned)i);
    memset(str, 0, sizeof str);
    memcpy(str, s + PAY_STR(m), (size_t)m->nstr * TWF_STR);
    has_core = get_u32(s + OFF_CORE) != 0;
    nst = (size_t)get_u64(s + OFF_NST);
    if (c->phase == TWF_CONFIGURATION)
        return ERR(c, "%s is not allowed in Configuration Mode; previous state kept", fn);
    if ((c->phase == TWF_STEP || c->phase == TWF_TERMINATED)
        && get_u64(s + OFF_FINGER) != fingerprint(c, c->val, (const char(*)[TWF_STR])c->str)) {
        if (sv >= 0 && val[sv] != c->val[sv])
            return ERR(c, "%s: the state is for %s = %g mesh points, this instance has "
                       "%s = %g; previous state kept", fn, m->vars[sv].name, val[sv],
                       m->vars[sv].name, c->val[sv]);
        return ERR(c, "%s: the state belongs to an instance with other parameters (its "
                   "fingerprint %016llx, this instance's %016llx); previous state kept", fn,
                   get_u64(s + OFF_FINGER),
                   fingerprint(c, c->val, (const char(*)[TWF_STR])c->str));
    }
    if (has_core) {
        double t0 = get_f64(s + PAY_T0);
        size_t j;
        if (c->core && m->state_size(c->core) == nst
            && get_u64(s + OFF_FINGER)
                   == fingerprint(c, c->val, (const char(*)[TWF_STR])c->str)) {
            core = c->core;      /* the same parameters: this instance's core */
        } else {
            /* another parameter set: build its core (outside doStep) */
            if (build_core(m, val, str, t0, &fresh, why) != TWF_OK)
                return ERR(c, "%s: the state's parameters are not valid (%s); previous "
                           "state kept", fn, why);
            core = fresh;
        }
        buf = (double *)mem_alloc(c, nst * sizeof(double));
        if (!buf) {
            m->free(fresh);
            return ERR(c, "%s: out of memory; previous state kept", fn);
        }
        for (j = 0; j < nst; j++) buf[j] = get_f64(s + PAY_CORE(m) + 8u * j);
        if (m->state_size(core) != nst || m->check_state(core, val, buf, why) != TWF_OK) {
            if (m->state_size(core) != nst) snprintf(why, TWF_MSG, "state size mismatch");
            mem_free(c, buf);
            if (fresh) m->free(fresh);
            return ERR(c, "%s: the core's state is not valid: %s; previous state kept", fn,
                       why);
        }
        /* commit: nothing below can fail */
        memcpy(m->state(core), buf, nst * sizeof(double));
        if (m->state_changed) m->state_changed(core);
        mem_free(c, buf);
        if (fresh) {
            twf_free(c);
            c->core = fresh;
        }
    } else {
        twf_free(c);
    }
    memcpy(c->val, val, sizeof(double) * (size_t)m->nvars);
    memcpy(c->str, str, sizeof c->str);
    memcpy(c->err, s + PAY_ERR(m), TWF_MSG);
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
    size_t total = own_size(c, state);
    if (!size) return ERR(c, "%s: no place for the size (NULL)", fn);
    if (!total) return ERR(c, "%s: not a %s state", fn, c->model->id);
    *size = total;
    return TWF_OK;
}

int twf_serialize(twf *c, const void *state, unsigned char *bytes, size_t size,
                  const char *fn)
{
    size_t total = own_size(c, state);
    if (!total) return ERR(c, "%s: not a %s state", fn, c->model->id);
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
        return ERR(c, "%s: not a valid serialised %s state: %s", fn, c->model->id, why);
    s = mem_alloc(c, size);
    if (!s) return ERR(c, "%s: out of memory", fn);
    memcpy(s, bytes, size);
    *state = s;
    return TWF_OK;
}
