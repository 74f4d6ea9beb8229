/* pythonfmu_status.c: FMI 2.0 status adapter in front of pythonfmu's C++ wrapper.
 *
 * Why: pythonfmu 0.7.0's wrapper maps every Python exception to fmi2Fatal and ignores
 * what the slave's methods return (except do_step: False -> fmi2Discard), so a Python
 * slave cannot answer fmi2Error (bad parameter at fmi2ExitInitializationMode, a call out
 * of order, an incompatible FMU state, a fixed parameter set after initialisation), and
 * it passes log messages to the importer only while debug logging is on.
 *
 * What: build_fmu.py installs this file, compiled, as binaries/linux64/<model>.so and
 * pythonfmu's wrapper beside it as <model>_pythonfmu.so (SHIM_INNER).  Every fmi2
 * function is forwarded.  After the calls at which the slave may refuse (setup,
 * initialisation, doStep answered with fmi2Discard, get* and set*, setFMUstate,
 * deserialise), the adapter asks the slave for its verdict through fmi2GetInteger on a
 * value reference outside the model description (SHIM_STATUS_VR; the Python side is
 * towedwheel.fmu_common.StatusSlave, which reads and clears it) and returns the worse
 * of the wrapper's status and the verdict.  Messages: the wrapper is instantiated with
 * debug logging on and this adapter forwards to the importer's logger every message of
 * an enabled log category, under the category of its status (SHIM_CATEGORIES: those
 * pythonfmu declares in modelDescription.xml; pythonfmu's wrapper gave its own messages
 * the undeclared category ""): at instantiation loggingOn = true enables every category,
 * loggingOn = false the status categories (the reason of a status other than OK is
 * logged, as FMI 3.0 asks and as TowedWheelNative does: tw_fmu.h); fmi2SetDebugLogging
 * switches the categories it lists (nCategories = 0: all; logAll: all) and refuses an
 * unknown one with fmi2Error naming it and the declared ones (before the twenty-third
 * session it switched only the OK messages and took any category with fmi2OK).  A '%' in
 * a message is doubled (the logger's message argument is a format string).
 *
 * Status inquiries (fmi2GetStatus and the typed ones) are answered here, as
 * TowedWheelNative answers them (fmi2Functions.c): fmi2LastSuccessfulTime (the slave's
 * last successful communication time, read through fmi2GetReal on SHIM_TIME_VR; before
 * initialisation fmi2Discard) and fmi2Terminated (true after a discarded doStep, until
 * the next successful one, a set state or a reset) are fmi2OK; every other status
 * kind, which these synchronous slaves cannot give, is fmi2Discard with a message (FMI
 * 2.0: "If a status is required which cannot be retrieved by the slave it returns
 * fmi2Discard").  pythonfmu's wrapper answered them inconsistently.
 *
 * Instances are reused (SHIM_POOL): pythonfmu 0.7.0's fmi2Instantiate re-executes the
 * slave's source file on every call (findClass: a new class object, and the list of its
 * MRO, its repr strings and the resources path in sys.path never released: about 10 KiB
 * per instantiation measured with tracemalloc, benchmarks/memory_per_instance.py).  So
 * fmi2FreeInstance resets the wrapper's instance (fmi2Reset: a fresh Python slave, the
 * old model released) and keeps up to SHIM_POOL of them; fmi2Instantiate of the same
 * FMU (GUID, resources, type, visibility) takes one of those instead of instantiating
 * anew.  Memory then is bounded by the most instances alive at once plus SHIM_POOL idle
 * ones; this binary pins itself (RTLD_NODELETE) so that the pool outlives an importer's
 * dlclose.  Messages carry the importer's instance name, not the pooled one's.
 *
 * No physics.  Headers: the FMI 2.0 headers that fmpy ships (fmpy/c-code), given with -I
 * by build_fmu.py.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <libgen.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef SHIM_INNER
#error "define SHIM_INNER, the file name of pythonfmu's wrapper beside this binary"
#endif
#ifndef SHIM_STATUS_VR
#error "define SHIM_STATUS_VR, the value reference of the slave's verdict"
#endif
#ifndef SHIM_TIME_VR
#error "define SHIM_TIME_VR, the value reference of the slave's last successful time"
#endif
#ifndef SHIM_MODEL
#define SHIM_MODEL "pythonfmu slave"
#endif
#ifndef SHIM_POOL
#define SHIM_POOL 16    /* idle wrapper instances kept for reuse */
#endif

/* -- the wrapper's functions ------------------------------------------------------- */
static struct {
    int loaded;
    void *handle;
    char error[4200];
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetDebugLoggingTYPE *SetDebugLogging;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2GetStringTYPE *GetString;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *GetDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *SetRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *GetRealOutputDerivatives;
    fmi2DoStepTYPE *DoStep;
    fmi2CancelStepTYPE *CancelStep;
    fmi2GetStatusTYPE *GetStatus;
    fmi2GetRealStatusTYPE *GetRealStatus;
    fmi2GetIntegerStatusTYPE *GetIntegerStatus;
    fmi2GetBooleanStatusTYPE *GetBooleanStatus;
    fmi2GetStringStatusTYPE *GetStringStatus;
} in;

static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;

#define LOAD(name)                                                                       \
    if (ok && !(in.name = (fmi2##name##TYPE *)dlsym(in.handle, "fmi2" #name))) {          \
        snprintf(in.error, sizeof in.error, "%s has no fmi2" #name, path);                \
        ok = 0;                                                                         \
    }

/* Load the wrapper beside this binary once per process; 1 on success. */
static int load_inner(void)
{
    pthread_mutex_lock(&load_lock);
    if (!in.loaded) {
        Dl_info info;
        char self[4096], path[4096];
        int ok = 1;
        if (!dladdr((void *)&load_inner, &info) || !info.dli_fname) {
            snprintf(in.error, sizeof in.error, "cannot locate the FMU binary (dladdr)");
            ok = 0;
        } else {
            /* pinned: the pool of instances below must outlive an importer's dlclose */
            if (!dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE)) {
                snprintf(in.error, sizeof in.error, "cannot pin %.4000s: %.150s",
                         info.dli_fname, dlerror());
                ok = 0;
            }
            snprintf(self, sizeof self, "%s", info.dli_fname);
            snprintf(path, sizeof path, "%s/%s", dirname(self), SHIM_INNER);
            in.handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
            if (!in.handle) {
                snprintf(in.error, sizeof in.error, "cannot load %.4000s: %.150s", path, dlerror());
                ok = 0;
            }
        }
        LOAD(Instantiate) LOAD(FreeInstance) LOAD(SetDebugLogging) LOAD(SetupExperiment)
        LOAD(EnterInitializationMode) LOAD(ExitInitializationMode) LOAD(Terminate)
        LOAD(Reset) LOAD(GetReal) LOAD(GetInteger) LOAD(GetBoolean) LOAD(GetString)
        LOAD(SetReal) LOAD(SetInteger) LOAD(SetBoolean) LOAD(SetString) LOAD(GetFMUstate)
        LOAD(SetFMUstate) LOAD(FreeFMUstate) LOAD(SerializedFMUstateSize)
        LOAD(SerializeFMUstate) LOAD(DeSerializeFMUstate) LOAD(GetDirectionalDerivative)
        LOAD(SetRealInputDerivatives) LOAD(GetRealOutputDerivatives) LOAD(DoStep)
        LOAD(CancelStep) LOAD(GetStatus) LOAD(GetRealStatus) LOAD(GetIntegerStatus)
        LOAD(GetBooleanStatus) LOAD(GetStringStatus)
        in.loaded = ok ? 1 : -1;
    }
    pthread_mutex_unlock(&load_lock);
    return in.loaded == 1;
}

/* -- log categories: pythonfmu's (Fmi2Slave.log_categories, declared in every
 * pythonfmu FMU's modelDescription.xml; tests/test_fmi_log_categories.py checks that the
 * two agree), by bit; a message goes under the category of its status ---------------- */
#define NCATS 5
static const char *const SHIM_CATEGORIES[NCATS] = {"logStatusWarning", "logStatusDiscard",
                                                   "logStatusError", "logStatusFatal",
                                                   "logAll"};
#define CAT_ALL (1u << (NCATS - 1))
#define CATS_EVERY ((1u << NCATS) - 1u)
#define CATS_STATUS (CATS_EVERY & ~CAT_ALL)

static unsigned category_bit(fmi2Status st)
{
    switch (st) {
    case fmi2Warning: return 1u << 0;
    case fmi2Discard: return 1u << 1;
    case fmi2Error: return 1u << 2;
    case fmi2Fatal: return 1u << 3;
    default: return CAT_ALL;       /* fmi2OK (and fmi2Pending, never answered) */
    }
}

static const char *category_name(unsigned bit)
{
    int i;
    for (i = 0; i < NCATS; i++)
        if (bit == 1u << i) return SHIM_CATEGORIES[i];
    return SHIM_CATEGORIES[NCATS - 1];
}

/* -- one instance ------------------------------------------------------------------- */
typedef struct {
    fmi2Component inner;
    fmi2CallbackFunctions user;   /* the importer's callbacks */
    fmi2CallbackFunctions mine;   /* handed to the wrapper: its logger is shim_logger */
    unsigned log_on;              /* the enabled log categories (bits of SHIM_CATEGORIES) */
    int discarded;                /* the last doStep answered fmi2Discard */
    char *name;
    /* what a pooled instance must match to be reused */
    fmi2Type type;
    fmi2Boolean visible;
    char *guid, *resources;
} Shim;

/* idle instances (reset), for reuse by fmi2Instantiate */
static struct {
    Shim *idle[SHIM_POOL];
    int n;
} pool;
static pthread_mutex_t pool_lock = PTHREAD_MUTEX_INITIALIZER;

static char *dup_str(const char *s)
{
    char *d = strdup(s ? s : "");
    return d;
}

static int same_str(const char *a, const char *b)
{
    return strcmp(a ? a : "", b ? b : "") == 0;
}

static void shim_destroy(Shim *s)
{
    if (s->inner) in.FreeInstance(s->inner);
    free(s->name);
    free(s->guid);
    free(s->resources);
    free(s);
}

static void shim_logger(fmi2ComponentEnvironment env, fmi2String instanceName,
                        fmi2Status status, fmi2String category, fmi2String message, ...)
{
    Shim *s = (Shim *)env;
    unsigned bit = category_bit(status);
    if (!s || !s->user.logger)
        return;
    if (!(s->log_on & bit))
        return;
    (void)category;       /* the status's own category: the wrapper's is "" (undeclared) */
    /* the message is the logger's format string: a '%' in the text is doubled, so an
     * importer that formats it and one that prints it as is both show the text */
    const char *m = message ? message : "";
    size_t n = strlen(m), k = 0;
    char *buf = (char *)malloc(2 * n + 1);
    if (!buf)
        return;
    for (size_t i = 0; i < n; i++) {
        buf[k++] = m[i];
        if (m[i] == '%')
            buf[k++] = '%';
    }
    buf[k] = 0;
    (void)instanceName;   /* a pooled wrapper instance keeps its first name: use ours */
    s->user.logger(s->user.componentEnvironment, s->name, status, category_name(bit), buf);
    free(buf);
}

/* The worse of the wrapper's status and the slave's verdict (read and cleared). */
static fmi2Status verdict(Shim *s, fmi2Status st)
{
    if (st >= fmi2Error)
        return st;
    const fmi2ValueReference vr = SHIM_STATUS_VR;
    fmi2Integer v = 0;
    fmi2Status q = in.GetInteger(s->inner, &vr, 1, &v);
    if (q != fmi2OK)
        return q > st ? q : st;
    if (v > (fmi2Integer)st && v <= (fmi2Integer)fmi2Error)
        return (fmi2Status)v;
    return st;
}

#define SHIM(c) ((Shim *)(c))
#define CHECK(c)                                                                        \
    if (!(c))                                                                           \
        return fmi2Error;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    if (!load_inner()) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", in.error);
        return NULL;
    }
    Shim *s = NULL;
    int i;
    /* a pooled instance of the same FMU: already reset at its fmi2FreeInstance */
    pthread_mutex_lock(&pool_lock);
    for (i = pool.n - 1; i >= 0; i--) {
        Shim *p = pool.idle[i];
        if (p->type == fmuType && p->visible == visible && same_str(p->guid, fmuGUID)
            && same_str(p->resources, fmuResourceLocation)) {
            s = p;
            pool.idle[i] = pool.idle[--pool.n];
            break;
        }
    }
    pthread_mutex_unlock(&pool_lock);
    if (s) {
        char *name = dup_str(instanceName);
        if (!name) {
            shim_destroy(s);
            return NULL;
        }
        free(s->name);
        s->name = name;
        s->user = functions ? *functions : (fmi2CallbackFunctions){0};
        s->mine = s->user;
        s->mine.logger = shim_logger;
        s->mine.componentEnvironment = s;
        s->log_on = loggingOn == fmi2True ? CATS_EVERY : CATS_STATUS;
        s->discarded = 0;
        return s;
    }
    s = (Shim *)calloc(1, sizeof(Shim));
    if (!s)
        return NULL;
    if (functions)
        s->user = *functions;
    s->mine = s->user;
    s->mine.logger = shim_logger;
    s->mine.componentEnvironment = s;
    s->log_on = loggingOn == fmi2True ? CATS_EVERY : CATS_STATUS;
    s->name = dup_str(instanceName);
    s->guid = dup_str(fmuGUID);
    s->resources = dup_str(fmuResourceLocation);
    s->type = fmuType;
    s->visible = visible;
    if (!s->name || !s->guid || !s->resources) {
        shim_destroy(s);
        return NULL;
    }
    s->inner = in.Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &s->mine,
                              visible, fmi2True);
    if (!s->inner) {
        shim_destroy(s);
        return NULL;
    }
    return s;
}

void fmi2FreeInstance(fmi2Component c)
{
    Shim *s = SHIM(c);
    int kept = 0;
    if (!s)
        return;
    /* reset (a fresh Python slave: the model is released now) and keep it for reuse;
     * its messages go nowhere until then */
    s->user.logger = NULL;
    s->log_on = 0;
    if (in.Reset(s->inner) == fmi2OK) {
        pthread_mutex_lock(&pool_lock);
        if (pool.n < SHIM_POOL) {
            pool.idle[pool.n++] = s;
            kept = 1;
        }
        pthread_mutex_unlock(&pool_lock);
    }
    if (!kept)
        shim_destroy(s);
}

static fmi2Status shim_log(Shim *s, fmi2Status st, const char *msg);

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Shim *s = SHIM(c);
    unsigned bits = 0;
    size_t i;
    int k;
    CHECK(c);
    if (nCategories == 0) {   /* "loggingOn applies to all log categories" (FMI 2.0, 2.1.5) */
        s->log_on = loggingOn == fmi2True ? CATS_EVERY : 0u;
        return fmi2OK;
    }
    for (i = 0; i < nCategories; i++) {
        const char *name = categories ? categories[i] : NULL;
        char msg[512];
        for (k = 0; k < NCATS && !(name && strcmp(name, SHIM_CATEGORIES[k]) == 0); k++)
            ;
        if (k == NCATS) {     /* all checked before any is applied: nothing changes */
            snprintf(msg, sizeof msg, "%s: fmi2SetDebugLogging: log category %s%.200s%s "
                     "(categories[%lu]) is not one of this FMU's categories "
                     "(modelDescription.xml, LogCategories): %s, %s, %s, %s, %s; logging "
                     "unchanged", SHIM_MODEL, name ? "'" : "", name ? name : "NULL",
                     name ? "'" : "", (unsigned long)i, SHIM_CATEGORIES[0],
                     SHIM_CATEGORIES[1], SHIM_CATEGORIES[2], SHIM_CATEGORIES[3],
                     SHIM_CATEGORIES[4]);
            return shim_log(s, fmi2Error, msg);
        }
        bits |= (1u << k) == CAT_ALL ? CATS_EVERY : 1u << k;   /* logAll: every category */
    }
    s->log_on = loggingOn == fmi2True ? (s->log_on | bits) : (s->log_on & ~bits);
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECK(c);
    return verdict(SHIM(c), in.SetupExperiment(SHIM(c)->inner, toleranceDefined, tolerance,
                                               startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK(c);
    return verdict(SHIM(c), in.EnterInitializationMode(SHIM(c)->inner));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK(c);
    return verdict(SHIM(c), in.ExitInitializationMode(SHIM(c)->inner));
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK(c);
    return verdict(SHIM(c), in.Terminate(SHIM(c)->inner));
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK(c);
    SHIM(c)->discarded = 0;
    return in.Reset(SHIM(c)->inner);
}

/* the getters ask for the verdict too: an unknown value reference or one of another
 * type is the slave's fmi2Error (StatusSlave._get; pythonfmu's wrapper alone answered
 * fmi2Fatal, probe22b session) */
#define GETTER(T, N)                                                                    \
    fmi2Status fmi2Get##N(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,    \
                          T value[])                                                    \
    {                                                                                   \
        CHECK(c);                                                                       \
        return verdict(SHIM(c), in.Get##N(SHIM(c)->inner, vr, nvr, value));             \
    }
#define SETTER(T, N)                                                                    \
    fmi2Status fmi2Set##N(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,    \
                          const T value[])                                              \
    {                                                                                   \
        CHECK(c);                                                                       \
        return verdict(SHIM(c), in.Set##N(SHIM(c)->inner, vr, nvr, value));             \
    }
GETTER(fmi2Real, Real)
GETTER(fmi2Integer, Integer)
GETTER(fmi2Boolean, Boolean)
GETTER(fmi2String, String)
SETTER(fmi2Real, Real)
SETTER(fmi2Integer, Integer)
SETTER(fmi2Boolean, Boolean)
SETTER(fmi2String, String)

/* A NULL argument of the FMU-state functions is fmi2Error with a message, as in
 * TowedWheelNative: pythonfmu's wrapper passes a NULL state on to Python (fmi2Fatal,
 * "NULL object passed to Py_BuildValue") and dereferences a NULL FMUstate pointer in
 * fmi2FreeFMUstate (a segfault of the importer); found by the probe22b session. */
static fmi2Status no_state(Shim *s, const char *fn, const char *what)
{
    char msg[256];
    snprintf(msg, sizeof msg, "%s: %s: %s is NULL; nothing done", SHIM_MODEL, fn, what);
    return shim_log(s, fmi2Error, msg);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    CHECK(c);
    if (!state) return no_state(SHIM(c), "fmi2GetFMUstate", "the FMUstate pointer");
    return in.GetFMUstate(SHIM(c)->inner, state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    fmi2Status st;
    CHECK(c);
    if (!state) return no_state(SHIM(c), "fmi2SetFMUstate", "the FMU state");
    st = verdict(SHIM(c), in.SetFMUstate(SHIM(c)->inner, state));
    if (st == fmi2OK) SHIM(c)->discarded = 0;
    return st;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    CHECK(c);
    if (!state) return no_state(SHIM(c), "fmi2FreeFMUstate", "the FMUstate pointer");
    if (!*state) return fmi2OK;   /* FMI 2.0: a NULL state is ignored */
    return in.FreeFMUstate(SHIM(c)->inner, state);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    CHECK(c);
    if (!state) return no_state(SHIM(c), "fmi2SerializedFMUstateSize", "the FMU state");
    if (!size) return no_state(SHIM(c), "fmi2SerializedFMUstateSize", "the size pointer");
    return in.SerializedFMUstateSize(SHIM(c)->inner, state, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    size_t need = 0;
    fmi2Status st;
    char msg[256];
    CHECK(c);
    if (!state) return no_state(SHIM(c), "fmi2SerializeFMUstate", "the FMU state");
    if (!bytes) return no_state(SHIM(c), "fmi2SerializeFMUstate", "the buffer");
    /* pythonfmu's wrapper copies `size` bytes whatever the state's length: a shorter
     * buffer got a silently truncated state (fmi2OK), a longer one bytes read past the
     * state's end; so the buffer is checked here and the state's own size copied */
    st = in.SerializedFMUstateSize(SHIM(c)->inner, state, &need);
    if (st >= fmi2Error) return st;
    if (size < need) {
        snprintf(msg, sizeof msg, "%s: fmi2SerializeFMUstate: buffer of %lu bytes is too "
                 "small (%lu needed: fmi2SerializedFMUstateSize); nothing written",
                 SHIM_MODEL, (unsigned long)size, (unsigned long)need);
        return shim_log(SHIM(c), fmi2Error, msg);
    }
    return in.SerializeFMUstate(SHIM(c)->inner, state, bytes, need);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    CHECK(c);
    if (!bytes) return no_state(SHIM(c), "fmi2DeSerializeFMUstate", "the buffer");
    if (!state) return no_state(SHIM(c), "fmi2DeSerializeFMUstate", "the FMUstate pointer");
    return verdict(SHIM(c), in.DeSerializeFMUstate(SHIM(c)->inner, bytes, size, state));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    CHECK(c);
    return in.GetDirectionalDerivative(SHIM(c)->inner, vUnknown, nUnknown, vKnown, nKnown,
                                       dvKnown, dvUnknown);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    CHECK(c);
    return in.SetRealInputDerivatives(SHIM(c)->inner, vr, nvr, order, value);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    CHECK(c);
    return in.GetRealOutputDerivatives(SHIM(c)->inner, vr, nvr, order, value);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    CHECK(c);
    fmi2Status st = in.DoStep(SHIM(c)->inner, currentCommunicationPoint,
                              communicationStepSize, noSetFMUStatePriorToCurrentPoint);
    /* the slave answers False for both a rejected input and a refused call, and True
     * for a step done with a warning (the accuracy monitor): ask */
    if (st <= fmi2Discard) st = verdict(SHIM(c), st);
    SHIM(c)->discarded = st == fmi2Discard;
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK(c);
    return in.CancelStep(SHIM(c)->inner);
}

/* -- status inquiries: as TowedWheelNative answers them (fmi2Functions.c) ------------- */

static fmi2Status shim_log(Shim *s, fmi2Status st, const char *msg)
{
    shim_logger(s, s->name, st, category_name(category_bit(st)), msg);
    return st;
}

static fmi2Status cannot(Shim *s, const char *fn, const char *why)
{
    char msg[512];
    snprintf(msg, sizeof msg, "%s: %s: %s (fmi2Discard: a status this slave cannot give)",
             SHIM_MODEL, fn, why);
    return shim_log(s, fmi2Discard, msg);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK(c);
    (void)s;
    (void)value;
    return cannot(SHIM(c), "fmi2GetStatus", "doStep is synchronous (never fmi2Pending)");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    const fmi2ValueReference vr = SHIM_TIME_VR;
    fmi2Real t = 0.0;
    CHECK(c);
    if (!value)
        return shim_log(SHIM(c), fmi2Error, SHIM_MODEL ": fmi2GetRealStatus: value NULL");
    if (s != fmi2LastSuccessfulTime)
        return cannot(SHIM(c), "fmi2GetRealStatus", "only fmi2LastSuccessfulTime");
    /* the slave's last successful communication time (NaN before initialisation) */
    if (in.GetReal(SHIM(c)->inner, &vr, 1, &t) != fmi2OK || t != t)
        return cannot(SHIM(c), "fmi2GetRealStatus",
                      "fmi2LastSuccessfulTime before initialisation");
    *value = t;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK(c);
    (void)s;
    (void)value;
    return cannot(SHIM(c), "fmi2GetIntegerStatus", "no integer status (FMI 2.0 defines none)");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK(c);
    if (!value)
        return shim_log(SHIM(c), fmi2Error, SHIM_MODEL ": fmi2GetBooleanStatus: value NULL");
    if (s != fmi2Terminated)
        return cannot(SHIM(c), "fmi2GetBooleanStatus", "only fmi2Terminated");
    /* true after a discarded doStep until the next successful one, a set state or a
     * reset, as TowedWheelNative (tw_fmu.h, twf_wants_to_terminate) */
    *value = SHIM(c)->discarded ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK(c);
    (void)s;
    (void)value;
    return cannot(SHIM(c), "fmi2GetStringStatus", "doStep is synchronous (no pending status)");
}
