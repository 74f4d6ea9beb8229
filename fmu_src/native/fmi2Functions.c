/* fmi2Functions.c: FMI 2.0 co-simulation interface of TowedWheelNative over twcore.
 *
 * A thin adapter, like the pythonfmu slave fmu_src/TowedWheel.py: the variables come
 * from the generated table tw_vars.h (the same table as TowedWheel.fmu's), the model is
 * built when initialisation ends, doStep is the core's driver (tw_driver_do_step).  What
 * does not depend on the FMI version (values, life cycle, doStep and its statuses, the
 * FMU state and its serialisation) is tw_fmu.c, shared with the FMI 3.0 wrapper
 * fmi3Functions.c; this file maps the fmi2 calls to it.  No physics here.  Compile with
 * the FMI 2.0 headers on the include path (fmpy ships them in its c-code folder):
 *     cc -std=c99 -O2 -ffp-contract=off -fPIC -shared -I<fmi2 headers> \
 *        fmi2Functions.c tw_fmu.c tw_model.c twcore.c tw_rule.c tw_state.c tw_step.c \
 *        tw_transport.c tw_relax.c -o TowedWheelNative.so -lm
 *  (TowingVehicleNative: tv_model.c tvcore.c in place of tw_model.c and the core's files
 *  twcore.c ... tw_relax.c)
 *
 * Status semantics (the same as TowedWheel.fmu and the FMI 3.0 FMU):
 *   - a bad input (NaN, inf, out of range) makes doStep return fmi2Discard with a logged
 *     message, the state unchanged; so does a runaway step (the accuracy monitor: the
 *     state before it is kept), and a step less accurate than energy_tolerance asks is
 *     fmi2Warning, once;
 *   - a bad parameter is fmi2Error at fmi2ExitInitializationMode (logged), and doStep
 *     then is fmi2Error; a fixed parameter set after initialisation is fmi2Error, value
 *     unchanged; a call out of order is fmi2Error naming the call, the state the
 *     instance is in (tw_fmu.c, twf_state_name) and what to call first (also
 *     fmi2Terminate a second time or before fmi2ExitInitializationMode);
 *   - messages only under the log categories enabled (tw_fmu.h: loggingOn = false keeps
 *     the status categories; fmi2SetDebugLogging switches those listed, an unknown one
 *     is fmi2Error naming the declared ones);
 *   - fmi2SetFMUstate / fmi2DeSerializeFMUstate with a corrupted, truncated or foreign
 *     state (another n, other parameters, another build) is fmi2Error with a logged
 *     message, the previous state kept (the state's version, fingerprint and checksum:
 *     tw_fmu.h);
 *   - the status inquiries: fmi2LastSuccessfulTime (after initialisation) and
 *     fmi2Terminated (true after a discarded doStep, until the next successful one, a
 *     set state or a reset: the importer may go on with other inputs, one that only
 *     retries stops at the last successful time) are fmi2OK; every other status kind, which this
 *     synchronous slave cannot give, is fmi2Discard (FMI 2.0, fmi2GetStatus: "If a status
 *     is required which cannot be retrieved by the slave it returns fmi2Discard");
 *   - never fmi2Fatal.
 * Only the `fast` scheme: scheme = "reference" is fmi2Error at initialisation (use
 * TowedWheel.fmu for the paper's scheme).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "tw_fmu.h"

typedef struct {
    fmi2CallbackFunctions cb;
    twf m;
} Inst;

/* twf's logger: the fmi2 logger's message is a format string (hosts such as fmpy print
 * it as it is, without formatting): '%' doubled for those that do format */
static void fmi2_log(void *env, const char *instance, int status, const char *category,
                     const char *message)
{
    Inst *c = (Inst *)env;
    char esc[4 * TWF_MSG];
    size_t i, j = 0;
    if (!c->cb.logger) return;
    for (i = 0; message[i] && j + 2 < sizeof esc; i++) {
        esc[j++] = message[i];
        if (message[i] == '%') esc[j++] = '%';
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, instance, (fmi2Status)status, category, esc);
}

static fmi2Status st(int s) { return (fmi2Status)s; }

#define INST(comp) Inst *c = (Inst *)(comp); if (!c) return fmi2Error

/* ---------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    INST(comp);
    return st(twf_set_debug_logging(&c->m, loggingOn ? 1 : 0, nCategories,
                                    (const char *const *)categories, "fmi2SetDebugLogging"));
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Inst *c;
    (void)fmuResourceLocation; (void)visible;
    c = (Inst *)calloc(1, sizeof *c);
    if (!c) return NULL;
    if (functions) c->cb = *functions;
    twf_init(&c->m, &TWF_MODEL, "fmi2", 0, instanceName ? instanceName : TWF_MODEL.id, fmi2_log, c,
             c->cb.allocateMemory, c->cb.freeMemory, loggingOn ? 1 : 0);
    if (fmuType != fmi2CoSimulation) {
        twf_error(&c->m, "only co-simulation (fmi2CoSimulation) "
                "is supported");
        free(c);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, TWF_MODEL.guid) != 0) {
        twf_error(&c->m, "GUID '%s' does not match this binary's "
                "'%s' (modelDescription.xml and binary from different builds)",
                fmuGUID ? fmuGUID : "(null)", TWF_MODEL.guid);
        free(c);
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Inst *c = (Inst *)comp;
    if (!c) return;
    twf_free(&c->m);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    INST(comp);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    return st(twf_start_time(&c->m, startTime, "fmi2SetupExperiment"));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    INST(comp);
    return st(twf_enter_initialization(&c->m, "fmi2EnterInitializationMode"));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    INST(comp);
    return st(twf_exit_initialization(&c->m, "fmi2ExitInitializationMode"));
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    INST(comp);
    return st(twf_terminate(&c->m, "fmi2Terminate"));
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    INST(comp);
    return st(twf_reset(&c->m));
}

/* ---------------------------------------------------------------------------------- */
/* getters and setters: every value reference checked before anything is read or
 * written, so a rejected call changes nothing */

#define GETTER(Name, T, code, EXPR)                                                      \
    fmi2Status fmi2Get##Name(fmi2Component comp, const fmi2ValueReference vr[],         \
                             size_t nvr, T value[])                                      \
    {                                                                                    \
        size_t i;                                                                        \
        INST(comp);                                                                      \
        if (twf_access(&c->m, vr, nvr, code, "fmi2Get" #Name, 0) != TWF_OK)             \
            return fmi2Error;                                                            \
        if (nvr > 0 && !value) return st(twf_error(&c->m, ""  \
                                                  "fmi2Get" #Name ": values NULL"));      \
        for (i = 0; i < nvr; i++) value[i] = EXPR;                                       \
        return fmi2OK;                                                                   \
    }
GETTER(Real, fmi2Real, 'R', twf_value(&c->m, vr[i]))
GETTER(Integer, fmi2Integer, 'I', (fmi2Integer)twf_value(&c->m, vr[i]))
GETTER(Boolean, fmi2Boolean, 'B', twf_value(&c->m, vr[i]) != 0.0 ? fmi2True : fmi2False)
GETTER(String, fmi2String, 'S', twf_string(&c->m, vr[i]))

/* inputs are checked at doStep (fmi2Discard there, as TowedWheel.fmu) */
#define SETTER(Name, T, code, EXPR)                                                      \
    fmi2Status fmi2Set##Name(fmi2Component comp, const fmi2ValueReference vr[],         \
                             size_t nvr, const T value[])                                \
    {                                                                                    \
        size_t i;                                                                        \
        INST(comp);                                                                      \
        if (twf_access(&c->m, vr, nvr, code, "fmi2Set" #Name, 1) != TWF_OK)             \
            return fmi2Error;                                                            \
        if (nvr > 0 && !value) return st(twf_error(&c->m, ""  \
                                                  "fmi2Set" #Name ": values NULL"));      \
        for (i = 0; i < nvr; i++) twf_set_value(&c->m, vr[i], EXPR);                                \
        return fmi2OK;                                                                   \
    }
SETTER(Real, fmi2Real, 'R', value[i])
SETTER(Integer, fmi2Integer, 'I', (double)value[i])
SETTER(Boolean, fmi2Boolean, 'B', value[i] ? 1.0 : 0.0)

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    INST(comp);
    return st(twf_set_strings(&c->m, vr, nvr, value, "fmi2SetString"));
}

/* ---------------------------------------------------------------------------------- */
/* FMU state (tw_fmu.c: version, fingerprint, checksum)                               */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    INST(comp);
    return st(twf_get_state(&c->m, (void **)FMUstate, "fmi2GetFMUstate"));
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate)
{
    INST(comp);
    return st(twf_set_state(&c->m, FMUstate, "fmi2SetFMUstate"));
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    INST(comp);
    return st(twf_free_state(&c->m, (void **)FMUstate));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate,
                                      size_t *size)
{
    INST(comp);
    return st(twf_state_size(&c->m, FMUstate, size, "fmi2SerializedFMUstateSize"));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    INST(comp);
    return st(twf_serialize(&c->m, FMUstate, (unsigned char *)serializedState, size,
                            "fmi2SerializeFMUstate"));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    INST(comp);
    return st(twf_deserialize(&c->m, (const unsigned char *)serializedState, size,
                              (void **)FMUstate, "fmi2DeSerializeFMUstate"));
}

/* ---------------------------------------------------------------------------------- */
/* co-simulation                                                                      */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    INST(comp);
    (void)noSetFMUStatePriorToCurrentPoint;
    return st(twf_do_step(&c->m, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    INST(comp);
    return st(twf_error(&c->m, "fmi2CancelStep: doStep is "
                      "synchronous, nothing to cancel"));
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    INST(comp);
    (void)vr; (void)nvr; (void)order; (void)value;
    return st(twf_error(&c->m, "input derivatives are not "
                      "supported (canInterpolateInputs = false)"));
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    INST(comp);
    (void)vr; (void)nvr; (void)order; (void)value;
    return st(twf_error(&c->m, "output derivatives are not "
                      "supported (maxOutputDerivativeOrder = 0)"));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp,
                                        const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    INST(comp);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    return st(twf_error(&c->m, "directional derivatives are not "
                      "supported (providesDirectionalDerivative = false)"));
}

/* -- status inquiries: what a synchronous slave can tell, else fmi2Discard ----------- */

static fmi2Status cannot(Inst *c, const char *fn, const char *why)
{
    return st(twf_msg(&c->m, TWF_DISCARD, "%s: %s: %s (fmi2Discard: a status "
                      "this slave cannot give)", TWF_MODEL.id, fn, why));
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    INST(comp);
    (void)s; (void)value;
    return cannot(c, "fmi2GetStatus", "doStep is synchronous (never fmi2Pending)");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    double t;
    INST(comp);
    if (!value) return st(twf_error(&c->m, ""
                                  "fmi2GetRealStatus: value NULL"));
    if (s != fmi2LastSuccessfulTime)
        return cannot(c, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime");
    if (!twf_last_successful_time(&c->m, &t))
        return cannot(c, "fmi2GetRealStatus", "fmi2LastSuccessfulTime before initialisation");
    *value = t;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s,
                                fmi2Integer *value)
{
    INST(comp);
    (void)s; (void)value;
    return cannot(c, "fmi2GetIntegerStatus", "no integer status (FMI 2.0 defines none)");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s,
                                fmi2Boolean *value)
{
    INST(comp);
    if (!value) return st(twf_error(&c->m, ""
                                  "fmi2GetBooleanStatus: value NULL"));
    if (s != fmi2Terminated) return cannot(c, "fmi2GetBooleanStatus", "only fmi2Terminated");
    /* true after a discarded doStep (tw_fmu.h, twf_wants_to_terminate) */
    *value = twf_wants_to_terminate(&c->m) ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    INST(comp);
    (void)s; (void)value;
    return cannot(c, "fmi2GetStringStatus", "doStep is synchronous (no pending status)");
}
