/* tw_fmu.h: what the FMI 2.0 and the FMI 3.0 wrappers of the native FMUs share.
 *
 * Everything of an FMU instance that depends neither on the FMI version nor on the model
 * lives here (in tw_fmu.c): the values of the variables of a generated table (tw_vars.h
 * for TowedWheelNative, tv_vars.h for TowingVehicleNative), the life cycle's phase, the
 * parameters' range checks, the core built from the values at the end of
 * initialisation, doStep and its statuses, the access checks of the getters and
 * setters, and the FMU state with its serialisation.  The wrappers fmi2Functions.c and
 * fmi3Functions.c translate the FMI calls of their version to these functions (types,
 * argument lists, the logger) and add nothing of their own to the semantics, so that a
 * change of a status happens once.
 *
 * What is the model's is behind the small interface twf_model below: its table, its
 * core (build, step, outputs, the state array and its checks) and, for FMI 3.0, its
 * structural parameter and array output.  A binary holds one model, the constant
 * TWF_MODEL of the model file it is linked with (tw_model.c: the towed wheel over
 * twcore; tv_model.c: the towing vehicle over tvcore).
 *
 * Statuses: TWF_OK .. TWF_ERROR have the values of fmi2Status and fmi3Status alike
 * (OK 0, Warning 1, Discard 2, Error 3); never Fatal.  Every refusal is logged.
 *
 * The serialised state (format TWF_STATE_FORMAT, all integers and doubles little-endian
 * whatever the host, so a state moves between Linux and Windows):
 *     offset  0  magic (8 bytes: "TWNSTATE" the towed wheel, "TVNSTATE" the vehicle)
 *             8  u32 format version (TWF_STATE_FORMAT)
 *            12  u32 core state layout (TW_STATE_LAYOUT of twcore.h, TV_STATE_LAYOUT)
 *            16  u64 total size in bytes
 *            24  u64 variable table id (FNV-1a 64 of TW_GUID: the build's variables)
 *            32  u64 fingerprint of the instance: FNV-1a 64 over every parameter's name
 *                and value (n, scheme, sliding, sliding_rule, dt, dt_max, cfl, ... and
 *                the physical parameters)
 *            40  u64 nst (doubles of the core's state; 0 without a core)
 *            48  u32 n (the wheel core's mesh size; 0 without a core, 0 the vehicle)
 *            52  u32 phase, 56 u32 has_core (0, 1)
 *            60  u32 number of variables, 64 u32 String slots, 68 u32 String slot
 *                size, 72 u32 message size, 76 u32 0
 *            80  u64 checksum: FNV-1a 64 over the whole state with these 8 bytes zero
 *            88  payload: t0, the values of the model's variables (doubles), the
 *                String values, the initialisation error message, the core's state
 *                (nst doubles)
 * The in-memory FMU state (fmi2FMUstate, fmi3FMUState) is the same bytes.  Every state
 * is checked in full before anything of the instance changes (a refused state leaves
 * the instance as it was): the header fields as integers against this build (no
 * conversion of a stored double), the size, the checksum, the values by type, the
 * fingerprint against the values it was made of and, once the instance's parameters
 * are fixed, against the instance's; the core's state by tw_check_state and against
 * the step-rule settings among the parameters.
 */
#ifndef TW_FMU_H
#define TW_FMU_H

#include <stddef.h>

#include "twf_var.h"

#define TWF_MSG 1024     /* message buffers */
#define TWF_STR 64       /* a String value, its terminating NUL included */
#define TWF_NSTR 2       /* the most String parameters of a model (the wheel: scheme,
                            sliding_rule) */
#define TWF_MAXVARS 96   /* the most variables of a model's table */
#define TWF_STATE_FORMAT 6u   /* 1-5: the earlier headers of doubles (not read) */
#define TWF_STATE_HEADER 88u

/* value references beyond the table, FMI 3.0 only: a model with an array output (the
 * wheel's q) has it at nvars, the independent variable time at nvars + 1 and the
 * structural parameter nq that sizes the array at nvars + 2; one without (the vehicle)
 * has time at nvars.  nq: the size of q's own output grid (nq points x_j = -a + 2a
 * j/(nq - 1), linear interpolation of the mesh: the importer's array size does not
 * depend on the mesh the rule chooses), its default and range */
#define TWF_NQ_DEFAULT 101.0
#define TWF_NQ_MIN 2.0
#define TWF_NQ_MAX 5000.0

enum { TWF_OK = 0, TWF_WARNING = 1, TWF_DISCARD = 2, TWF_ERROR = 3 };

/* the model behind an FMU (tw_model.c, tv_model.c): its variable table and its core.
 * The generic half (tw_fmu.c) checks the ranges of the table's parameters before build
 * and every value reference and type before a hook sees it. */
typedef struct twf_model {
    const char *id;          /* model identifier: messages, the default instance name */
    const char *guid;        /* the table's GUID (FMI 3.0: the instantiation token) */
    const char *magic;       /* the 8 bytes a serialised state starts with */
    unsigned long layout;    /* the core's state layout (state header) */
    const tw_var *vars;      /* the generated table (value reference = position) */
    int nvars;               /* <= TWF_MAXVARS */
    int nstr;                /* String parameters, <= TWF_NSTR */
    int array;               /* FMI 3.0: an array output sized by the structural parameter
                                nq (outside the table; twf_vr_array, twf_vr_nq): 1, or 0 */
    int size_vr;             /* the parameter a refused state names first when it differs
                                (the wheel's mesh size n); -1: none */
    size_t (*max_nst)(void); /* doubles of the largest core state */
    int (*str_slot)(unsigned vr);            /* slot of a String variable, -1 none */
    const char *(*str_allowed)(unsigned vr); /* what a String parameter may be (messages) */
    /* the core for the values (parameters in range): TWF_OK, or TWF_ERROR with the
     * reason in err (TWF_MSG bytes) */
    int (*build)(const double *val, char str[TWF_NSTR][TWF_STR], double t0, void **core,
                 char *err);
    void (*free)(void *core);
    /* TWF_OK, TWF_WARNING (a completed step, less accurate than asked), TWF_DISCARD (a
     * rejected input, state unchanged) or TWF_ERROR; the reason in message() */
    int (*do_step)(void *core, const double *val, double t, double h);
    const char *(*message)(const void *core);
    double (*time)(const void *core);        /* end of the last communication step */
    /* an output's value; before initialisation (core NULL) from the values */
    double (*output)(const void *core, const double *val, double t0, unsigned vr);
    size_t (*state_size)(const void *core);
    double *(*state)(void *core);
    unsigned long (*core_n)(const void *core);              /* the header's n */
    /* the header's n and nst of a state with a core consistent?  TWF_OK or TWF_ERROR */
    int (*check_header)(unsigned long n, unsigned long long nst, char *why);
    /* the values of a state consistent with its header?  TWF_OK or TWF_ERROR */
    int (*check_values)(const double *val, int has_core, unsigned long n, int fmi3,
                        char *why);
    /* the core state st valid for core with the values val?  TWF_OK or TWF_ERROR */
    int (*check_state)(void *core, const double *val, const double *st, char *why);
    void (*state_changed)(void *core);       /* after the state array was replaced */
    /* FMI 3.0: the array output's nq values (on its own grid) */
    void (*q)(const void *core, double *q, size_t nq);
} twf_model;

/* the model of this binary (defined by the model file linked in) */
extern const twf_model TWF_MODEL;

typedef enum {
    TWF_INSTANTIATED = 0,
    TWF_CONFIGURATION = 1,   /* FMI 3.0: the structural parameter nq may be set */
    TWF_INITIALIZATION = 2,
    TWF_STEP = 3,
    TWF_TERMINATED = 4
} twf_phase;

/* The log categories, declared in modelDescription.xml in this order (towedwheel.
 * fmu_build.native: LOG_CATEGORIES; tests/test_fmi_log_categories.py checks that the two
 * agree).  A message is passed to the importer's logger only while its category is
 * enabled: a Warning, Discard or Error message under logStatusWarning, logStatusDiscard
 * or logStatusError, an information (OK) message under logAll; logAll in
 * fmi2SetDebugLogging's list (or nCategories = 0) switches every category.  At
 * instantiation loggingOn = true enables all of them, loggingOn = false the three status
 * categories only: the reason of a status other than OK is still logged (FMI 3.0,
 * logMessage: "If a function does not return fmi3OK, it must provide the reason by
 * calling logMessage"; fmpy's simulate_fmu instantiates with loggingOn = false unless
 * asked), until the importer turns them off with fmi2SetDebugLogging. */
#define TWF_NCATEGORIES 4
enum { TWF_LOG_WARNING = 1u, TWF_LOG_DISCARD = 2u, TWF_LOG_ERROR = 4u, TWF_LOG_ALL = 8u };
extern const char *const TWF_CATEGORIES[TWF_NCATEGORIES];   /* by bit: warning .. all */

/* the wrapper's logger: one finished message (status as above) */
typedef void twf_logger(void *env, const char *instance, int status, const char *category,
                        const char *message);
typedef void *twf_alloc(size_t nobj, size_t size);
typedef void twf_dealloc(void *p);

typedef struct {
    /* the wrapper's: set by twf_init */
    const char *api;            /* "fmi2" or "fmi3": function names in messages */
    int fmi3;                   /* time (and the model's array q with nq) exist */
    twf_logger *log;
    void *env;
    twf_alloc *alloc;           /* FMU states (calloc and free if NULL) */
    twf_dealloc *dealloc;
    char name[256];
    unsigned log_on;            /* the enabled log categories (TWF_LOG_* bits) */
    const twf_model *model;
    /* the instance */
    twf_phase phase;
    double val[TWF_MAXVARS];    /* Real, Integer and Boolean values by value reference */
    double nq;                  /* FMI 3.0: the size of the array output (twf_vr_nq) */
    char str[TWF_NSTR][TWF_STR];
    double t0;
    void *core;                 /* the model's core, built at the end of initialisation */
    char err[TWF_MSG];          /* why initialisation failed ('' if it did not) */
    int discarded;              /* the last doStep was discarded (not in the FMU state) */
} twf;

void twf_init(twf *c, const twf_model *model, const char *api, int fmi3, const char *name,
              twf_logger *log, void *env, twf_alloc *alloc, twf_dealloc *dealloc,
              int logging);
void twf_free(twf *c);           /* the core; the twf itself is the wrapper's */
int twf_msg(twf *c, int status, const char *fmt, ...);   /* log; returns status */
/* fmi2SetDebugLogging / fmi3SetDebugLogging: loggingOn for the n categories cats (n = 0:
 * every category); an unknown category (or NULL) is TWF_ERROR naming it and the declared
 * ones, nothing changed */
int twf_set_debug_logging(twf *c, int on, size_t n, const char *const cats[],
                          const char *fn);
int twf_error(twf *c, const char *fmt, ...);   /* "<model>: ..." as TWF_ERROR */
/* the state the instance is in, named as its FMI version's state machine names it (for
 * the message of a call out of order) */
const char *twf_state_name(const twf *c);
/* FMI 3.0's value references beyond the table: the array output and its structural
 * parameter nq (none: (unsigned)-1), and time */
unsigned twf_vr_array(const twf *c);
unsigned twf_vr_nq(const twf *c);
unsigned twf_vr_time(const twf *c);
/* a Real, Integer or Boolean value after twf_access (and, for FMI 3.0's structural
 * parameter nq, twf_check_structural) */
int twf_set_value(twf *c, unsigned vr, double x);

/* life cycle */
int twf_reset(twf *c);
int twf_start_time(twf *c, double start, const char *fn);
int twf_enter_configuration(twf *c);
int twf_exit_configuration(twf *c);
int twf_enter_initialization(twf *c, const char *fn);
int twf_exit_initialization(twf *c, const char *fn);
int twf_terminate(twf *c, const char *fn);   /* after ExitInitializationMode only */
int twf_do_step(twf *c, double t, double h);
/* the end of the last successful communication step; 0 before initialisation */
int twf_last_successful_time(const twf *c, double *t);
/* does the slave want the simulation to end?  After a doStep answered Discard (a
 * rejected input) until the next successful doStep, a set FMU state or a reset: the
 * importer can go on from the last successful time with other inputs, but one that
 * only retries (fmpy's simulate_fmu) stops there (fmi2Terminated, fmi3DoStep's
 * terminateSimulation) */
int twf_wants_to_terminate(const twf *c);

/* variables: every value reference of a call exists and has the FMI type `type` ('R'
 * Real/Float64, 'I' Integer/UInt64, 'B' Boolean, 'S' String, anything else: no
 * variable), and (set) may be set now; checked before anything is read or written */
int twf_access(twf *c, const unsigned vr[], size_t nvr, char type, const char *fn, int set);
double twf_value(const twf *c, unsigned vr);           /* Real, Integer, Boolean */
const char *twf_string(const twf *c, unsigned vr);
int twf_set_strings(twf *c, const unsigned vr[], size_t nvr, const char *const value[],
                    const char *fn);
/* FMI 3.0: the size of the array output (the wheel's q: the structural parameter nq; 0
 * for a model without one) and its values (0 before initialisation, like every output) */
size_t twf_q_size(const twf *c);
void twf_q(const twf *c, double *q);
/* FMI 3.0: may the structural parameter be set to x?  (checked at the set, so that the
 * size of q is always one the model can have) */
int twf_check_structural(twf *c, unsigned vr, double x, const char *fn);

/* FMU state (the in-memory state is the serialised bytes) */
int twf_get_state(twf *c, void **state, const char *fn);
int twf_set_state(twf *c, const void *state, const char *fn);
int twf_free_state(twf *c, void **state);
int twf_state_size(twf *c, const void *state, size_t *size, const char *fn);
int twf_serialize(twf *c, const void *state, unsigned char *bytes, size_t size,
                  const char *fn);
int twf_deserialize(twf *c, const unsigned char *bytes, size_t size, void **state,
                    const char *fn);
#endif
