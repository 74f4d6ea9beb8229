/* fmi3Functions.c: FMI 3.0 co-simulation interface of TowedWheelNative over twcore.
 *
 * The FMI 3.0 twin of fmi2Functions.c, in the same style (Reference-FMUs: one instance
 * struct, no globals, no allocation in doStep): the values, the life cycle, doStep and
 * its statuses, the FMU state and its serialisation are tw_fmu.c, shared with the FMI
 * 2.0 wrapper; this file maps the fmi3 calls to it.  What FMI 3.0 adds:
 *   - the variables of tw_vars.h with the same names, value references, units and
 *     ranges as Float64, UInt64 (n), Boolean and String;
 *   - the deformation q as an array output (value reference TWF_VR_Q) on its own output
 *     grid of nq points, the structural parameter nq (TWF_VR_NQ, UInt64, set in
 *     Configuration Mode: fmi3EnterConfigurationMode after fmi3Instantiate or fmi3Reset,
 *     checked against its range at the set), besides q_L, q_R and q_p00..q_p10;
 *   - the independent variable time (TWF_VR_TIME): the FMU's communication time.
 * Statuses: as the FMI 2.0 FMU (fmi2Functions.c); fmi3DoStep reports the last
 * successful time in its argument (FMI 3.0 has no status inquiries).  No event mode, no
 * intermediate update, no early return, no Model Exchange or Scheduled Execution: those
 * functions answer fmi3Error with a message (the instantiation functions NULL).
 * Compile with the FMI 3.0 headers on the include path (fmpy's c-code folder):
 *     cc -std=c99 -O2 -ffp-contract=off -fPIC -shared -I<fmi3 headers> \
 *        fmi3Functions.c tw_fmu.c tw_model.c twcore.c tw_rule.c tw_state.c tw_step.c \
 *        tw_transport.c tw_relax.c -o TowedWheelNative.so -lm
 *  (TowingVehicleNative: tv_model.c tvcore.c in place of tw_model.c and the core's files
 *  twcore.c ... tw_relax.c)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "tw_fmu.h"

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    twf m;
} Inst;

static void fmi3_log(void *env, const char *instance, int status, const char *category,
                     const char *message)
{
    Inst *c = (Inst *)env;
    (void)instance;   /* FMI 3.0's logger has no instance name argument */
    if (c->logger) c->logger(c->env, (fmi3Status)status, category, message);
}

static fmi3Status st(int s) { return (fmi3Status)s; }

#define INST(inst) Inst *c = (Inst *)(inst); if (!c) return fmi3Error
#define FAIL(...) st(twf_error(&c->m, "" __VA_ARGS__))
/* A function this FMU does not provide (as fmi2Functions.c's getters and setters, one
 * macro): fmi3Error with the message why.  args: the FMI signature's parameter list in
 * parentheses, the instance first; unused: the other parameters cast to void. */
#define STUB(fn, args, unused, why)                                                       \
    fmi3Status fn args                                                                   \
    {                                                                                    \
        INST(instance);                                                                  \
        unused;                                                                          \
        return FAIL(why);                                                                \
    }
#define NO_CLOCKS(fn, args, unused) STUB(fn, args, unused, #fn ": this FMU has no clocks")
#define NO_ME(fn, args, unused) \
    STUB(fn, args, unused, #fn ": Model Exchange is not supported")
#define NO_EVENTS(fn, args, unused) \
    STUB(fn, args, unused, #fn ": no event mode (hasEventMode = false)")

/* ---------------------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

/* the instantiation of an interface type this FMU does not have: logged, NULL */
static void unsupported(fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                        const char *what)
{
    char buf[256];
    if (!log) return;
    snprintf(buf, sizeof buf, "%s: only Co-Simulation is supported (no %s)", TWF_MODEL.id,
             what);
    log(env, fmi3Error, "logStatusError", buf);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[])
{
    INST(instance);
    return st(twf_set_debug_logging(&c->m, loggingOn ? 1 : 0, nCategories,
                                    (const char *const *)categories, "fmi3SetDebugLogging"));
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    unsupported(instanceEnvironment, logMessage, "Model Exchange");
    (void)instanceName;
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName,
                                         fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Inst *c;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    c = (Inst *)calloc(1, sizeof *c);
    if (!c) return NULL;
    c->env = instanceEnvironment;
    c->logger = logMessage;
    twf_init(&c->m, &TWF_MODEL, "fmi3", 1, instanceName ? instanceName : TWF_MODEL.id, fmi3_log, c,
             NULL, NULL, loggingOn ? 1 : 0);
    if (!instantiationToken || strcmp(instantiationToken, TWF_MODEL.guid) != 0) {
        twf_error(&c->m, "instantiation token '%s' does not "
                "match this binary's '%s' (modelDescription.xml and binary from different "
                "builds)", instantiationToken ? instantiationToken : "(null)", TWF_MODEL.guid);
        free(c);
        return NULL;
    }
    if (eventModeUsed) {
        twf_error(&c->m, "event mode is not supported "
                "(hasEventMode = false): instantiate with eventModeUsed = false");
        free(c);
        return NULL;
    }
    return c;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    unsupported(instanceEnvironment, logMessage, "Scheduled Execution");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Inst *c = (Inst *)instance;
    if (!c) return;
    twf_free(&c->m);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    INST(instance);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (twf_start_time(&c->m, startTime, "fmi3EnterInitializationMode") != TWF_OK)
        return fmi3Error;
    return st(twf_enter_initialization(&c->m, "fmi3EnterInitializationMode"));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    INST(instance);
    return st(twf_exit_initialization(&c->m, "fmi3ExitInitializationMode"));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    INST(instance);
    return FAIL("fmi3EnterEventMode: no event mode (hasEventMode = false)");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    INST(instance);
    return st(twf_terminate(&c->m, "fmi3Terminate"));
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    INST(instance);
    return st(twf_reset(&c->m));
}

/* ---------------------------------------------------------------------------------- */
/* getters and setters: every value reference and the number of values checked before
 * anything is read or written, so a rejected call changes nothing */

/* the number of values of the variables vr (q: n values, every other: one) */
static size_t nvalues(const Inst *c, const fmi3ValueReference vr[], size_t nvr)
{
    size_t i, k = 0;
    for (i = 0; i < nvr; i++) k += vr[i] == twf_vr_array(&c->m) ? twf_q_size(&c->m) : 1;
    return k;
}

static fmi3Status check_call(Inst *c, const fmi3ValueReference vr[], size_t nvr,
                             const void *values, size_t nValues, char type, const char *fn,
                             int set)
{
    size_t need;
    if (twf_access(&c->m, vr, nvr, type, fn, set) != TWF_OK) return fmi3Error;
    need = nvalues(c, vr, nvr);
    if (nValues != need)
        return FAIL("%s: nValues = %lu, the variables have %lu values", fn,
                    (unsigned long)nValues, (unsigned long)need);
    if (need > 0 && !values) return FAIL("%s: values NULL", fn);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    size_t i, k = 0;
    INST(instance);
    if (check_call(c, vr, nvr, values, nValues, 'R', "fmi3GetFloat64", 0) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] == twf_vr_array(&c->m)) {
            twf_q(&c->m, values + k);
            k += twf_q_size(&c->m);
        } else {
            values[k++] = twf_value(&c->m, vr[i]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt64 values[], size_t nValues)
{
    size_t i;
    INST(instance);
    if (check_call(c, vr, nvr, values, nValues, 'I', "fmi3GetUInt64", 0) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) values[i] = (fmi3UInt64)twf_value(&c->m, vr[i]);
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
{
    size_t i;
    INST(instance);
    if (check_call(c, vr, nvr, values, nValues, 'B', "fmi3GetBoolean", 0) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) values[i] = twf_value(&c->m, vr[i]) != 0.0 ? fmi3True : fmi3False;
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nValues)
{
    size_t i;
    INST(instance);
    if (check_call(c, vr, nvr, values, nValues, 'S', "fmi3GetString", 0) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) values[i] = twf_string(&c->m, vr[i]);
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    size_t i;
    INST(instance);
    /* inputs are checked at doStep (fmi3Discard there, as the FMI 2.0 FMU) */
    if (check_call(c, vr, nvr, values, nValues, 'R', "fmi3SetFloat64", 1) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) twf_set_value(&c->m, vr[i], values[i]);
    return fmi3OK;
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt64 values[], size_t nValues)
{
    size_t i;
    INST(instance);
    if (check_call(c, vr, nvr, values, nValues, 'I', "fmi3SetUInt64", 1) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) {   /* all checked before any is set */
        /* nq out of range checked as an integer first: through a double a value beyond
         * 2^53 would be named rounded in the message (2^53 + 1 as 2^53) */
        if (vr[i] == twf_vr_nq(&c->m)
            && (values[i] < (fmi3UInt64)TWF_NQ_MIN || values[i] > (fmi3UInt64)TWF_NQ_MAX))
            return FAIL("fmi3SetUInt64: structural parameter 'nq' = %llu is out of range: "
                        "nq (the points of q's output grid) must be an integer in [%g, %g]; "
                        "value unchanged", (unsigned long long)values[i], TWF_NQ_MIN,
                        TWF_NQ_MAX);
        if (twf_check_structural(&c->m, vr[i], (double)values[i], "fmi3SetUInt64") != TWF_OK)
            return fmi3Error;
    }
    for (i = 0; i < nvr; i++) twf_set_value(&c->m, vr[i], (double)values[i]);
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    size_t i;
    INST(instance);
    if (check_call(c, vr, nvr, values, nValues, 'B', "fmi3SetBoolean", 1) != fmi3OK)
        return fmi3Error;
    for (i = 0; i < nvr; i++) twf_set_value(&c->m, vr[i], values[i] ? 1.0 : 0.0);
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues)
{
    INST(instance);
    if (nValues != nvr)
        return FAIL("fmi3SetString: nValues = %lu, the variables have %lu values",
                    (unsigned long)nValues, (unsigned long)nvr);
    return st(twf_set_strings(&c->m, vr, nvr, values, "fmi3SetString"));
}

/* the types this FMU has no variable of: every value reference is an error (named) */
#define NO_SUCH_TYPE(Dir, Name, T, CONST)                                                \
    fmi3Status fmi3##Dir##Name(fmi3Instance instance, const fmi3ValueReference vr[],    \
                               size_t nvr, CONST T values[], size_t nValues)             \
    {                                                                                    \
        INST(instance);                                                                  \
        (void)values; (void)nValues;                                                     \
        if (nvr == 0) return fmi3OK;                                                     \
        return st(twf_access(&c->m, vr, nvr, '-', "fmi3" #Dir #Name, 0));               \
    }
NO_SUCH_TYPE(Get, Float32, fmi3Float32, )
NO_SUCH_TYPE(Get, Int8, fmi3Int8, )
NO_SUCH_TYPE(Get, UInt8, fmi3UInt8, )
NO_SUCH_TYPE(Get, Int16, fmi3Int16, )
NO_SUCH_TYPE(Get, UInt16, fmi3UInt16, )
NO_SUCH_TYPE(Get, Int32, fmi3Int32, )
NO_SUCH_TYPE(Get, UInt32, fmi3UInt32, )
NO_SUCH_TYPE(Get, Int64, fmi3Int64, )
NO_SUCH_TYPE(Set, Float32, fmi3Float32, const)
NO_SUCH_TYPE(Set, Int8, fmi3Int8, const)
NO_SUCH_TYPE(Set, UInt8, fmi3UInt8, const)
NO_SUCH_TYPE(Set, Int16, fmi3Int16, const)
NO_SUCH_TYPE(Set, UInt16, fmi3UInt16, const)
NO_SUCH_TYPE(Set, Int32, fmi3Int32, const)
NO_SUCH_TYPE(Set, UInt32, fmi3UInt32, const)
NO_SUCH_TYPE(Set, Int64, fmi3Int64, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    INST(instance);
    (void)valueSizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    return st(twf_access(&c->m, vr, nvr, '-', "fmi3GetBinary", 0));
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[],
                         size_t nValues)
{
    INST(instance);
    (void)valueSizes; (void)values; (void)nValues;
    if (nvr == 0) return fmi3OK;
    return st(twf_access(&c->m, vr, nvr, '-', "fmi3SetBinary", 0));
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    INST(instance);
    (void)values;
    if (nvr == 0) return fmi3OK;
    return st(twf_access(&c->m, vr, nvr, '-', "fmi3GetClock", 0));
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    INST(instance);
    (void)values;
    if (nvr == 0) return fmi3OK;
    return st(twf_access(&c->m, vr, nvr, '-', "fmi3SetClock", 0));
}

/* Dependencies, as modelDescription.xml declares them (dependencies=""): no output (q
 * too) depends on an input at a communication point, each is the step's end computed
 * from the inputs held over the step; after initialisation every output has none.
 * Before it the outputs are initial unknowns, which depend on the inputs and parameters
 * set in Initialization Mode (their InitialUnknown lists none: every one), so the
 * functions refuse to answer there.  Before the probe22b session both answered
 * fmi3Error "modelDescription.xml gives none" whatever the variable. */
static const char *no_dependencies(const twf *m, fmi3ValueReference vr)
{
    int output = (m->model->array && vr == twf_vr_array(m))
                 || (vr < (unsigned)m->model->nvars && m->model->vars[vr].causality == 'o');
    if (!output)
        return "is not an output (the model description lists dependencies of outputs "
               "only)";
    if (m->phase != TWF_STEP && m->phase != TWF_TERMINATED)
        return "is an initial unknown before fmi3ExitInitializationMode: it depends on "
               "every input and parameter (InitialUnknown); after it, on none";
    return NULL;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    const char *why;
    INST(instance);
    if (!nDependencies)
        return FAIL("fmi3GetNumberOfVariableDependencies: nDependencies is NULL");
    why = no_dependencies(&c->m, valueReference);
    if (why)
        return FAIL("fmi3GetNumberOfVariableDependencies: value reference %u %s",
                    (unsigned)valueReference, why);
    *nDependencies = 0;
    return fmi3OK;
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    const char *why;
    INST(instance);
    (void)elementIndicesOfDependent;   /* nothing to write: no dependency */
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    why = no_dependencies(&c->m, dependent);
    if (why)
        return FAIL("fmi3GetVariableDependencies: value reference %u %s",
                    (unsigned)dependent, why);
    if (nDependencies != 0)
        return FAIL("fmi3GetVariableDependencies: value reference %u has no dependency, "
                    "%lu asked (fmi3GetNumberOfVariableDependencies)", (unsigned)dependent,
                    (unsigned long)nDependencies);
    return fmi3OK;
}

/* ---------------------------------------------------------------------------------- */
/* FMU state (tw_fmu.c: version, fingerprint, checksum; the same bytes as FMI 2.0's)  */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    INST(instance);
    return st(twf_get_state(&c->m, (void **)FMUState, "fmi3GetFMUState"));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    INST(instance);
    return st(twf_set_state(&c->m, FMUState, "fmi3SetFMUState"));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    INST(instance);
    return st(twf_free_state(&c->m, (void **)FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size)
{
    INST(instance);
    return st(twf_state_size(&c->m, FMUState, size, "fmi3SerializedFMUStateSize"));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    INST(instance);
    return st(twf_serialize(&c->m, FMUState, (unsigned char *)serializedState, size,
                            "fmi3SerializeFMUState"));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    INST(instance);
    return st(twf_deserialize(&c->m, (const unsigned char *)serializedState, size,
                              (void **)FMUState, "fmi3DeserializeFMUState"));
}

/* ---------------------------------------------------------------------------------- */
/* what this FMU does not provide                                                     */

STUB(fmi3GetDirectionalDerivative,
     (fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
      const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
      size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity),
     ((void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,
      (void)sensitivity, (void)nSensitivity),
     "directional derivatives are not supported (providesDirectionalDerivatives = false)")
STUB(fmi3GetAdjointDerivative,
     (fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
      const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
      size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity),
     ((void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,
      (void)sensitivity, (void)nSensitivity),
     "adjoint derivatives are not supported (providesAdjointDerivatives = false)")

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    INST(instance);
    return st(twf_enter_configuration(&c->m));
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    INST(instance);
    return st(twf_exit_configuration(&c->m));
}

NO_CLOCKS(fmi3GetIntervalDecimal,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]),
          ((void)vr, (void)nvr, (void)intervals, (void)qualifiers))
NO_CLOCKS(fmi3GetIntervalFraction,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           fmi3UInt64 counters[], fmi3UInt64 resolutions[],
           fmi3IntervalQualifier qualifiers[]),
          ((void)vr, (void)nvr, (void)counters, (void)resolutions, (void)qualifiers))
NO_CLOCKS(fmi3GetShiftDecimal,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           fmi3Float64 shifts[]),
          ((void)vr, (void)nvr, (void)shifts))
NO_CLOCKS(fmi3GetShiftFraction,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           fmi3UInt64 counters[], fmi3UInt64 resolutions[]),
          ((void)vr, (void)nvr, (void)counters, (void)resolutions))
NO_CLOCKS(fmi3SetIntervalDecimal,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           const fmi3Float64 intervals[]),
          ((void)vr, (void)nvr, (void)intervals))
NO_CLOCKS(fmi3SetIntervalFraction,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          ((void)vr, (void)nvr, (void)counters, (void)resolutions))
NO_CLOCKS(fmi3SetShiftDecimal,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           const fmi3Float64 shifts[]),
          ((void)vr, (void)nvr, (void)shifts))
NO_CLOCKS(fmi3SetShiftFraction,
          (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
           const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          ((void)vr, (void)nvr, (void)counters, (void)resolutions))

NO_EVENTS(fmi3EvaluateDiscreteStates, (fmi3Instance instance), (void)0)
NO_EVENTS(fmi3UpdateDiscreteStates,
          (fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
           fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
           fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
           fmi3Float64 *nextEventTime),
          ((void)discreteStatesNeedUpdate, (void)terminateSimulation,
           (void)nominalsOfContinuousStatesChanged, (void)valuesOfContinuousStatesChanged,
           (void)nextEventTimeDefined, (void)nextEventTime))

NO_ME(fmi3EnterContinuousTimeMode, (fmi3Instance instance), (void)0)
NO_ME(fmi3CompletedIntegratorStep,
      (fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation),
      ((void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode,
       (void)terminateSimulation))
NO_ME(fmi3SetTime, (fmi3Instance instance, fmi3Float64 time), (void)time)
NO_ME(fmi3SetContinuousStates,
      (fmi3Instance instance, const fmi3Float64 continuousStates[],
       size_t nContinuousStates),
      ((void)continuousStates, (void)nContinuousStates))
NO_ME(fmi3GetContinuousStateDerivatives,
      (fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates),
      ((void)derivatives, (void)nContinuousStates))
NO_ME(fmi3GetEventIndicators,
      (fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators),
      ((void)eventIndicators, (void)nEventIndicators))
NO_ME(fmi3GetContinuousStates,
      (fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates),
      ((void)continuousStates, (void)nContinuousStates))
NO_ME(fmi3GetNominalsOfContinuousStates,
      (fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates),
      ((void)nominals, (void)nContinuousStates))
NO_ME(fmi3GetNumberOfEventIndicators, (fmi3Instance instance, size_t *nEventIndicators),
      (void)nEventIndicators)
NO_ME(fmi3GetNumberOfContinuousStates, (fmi3Instance instance, size_t *nContinuousStates),
      (void)nContinuousStates)

STUB(fmi3EnterStepMode, (fmi3Instance instance), (void)0,
     "fmi3EnterStepMode: no event mode (hasEventMode = false): the FMU is in Step Mode "
     "after fmi3ExitInitializationMode")
STUB(fmi3GetOutputDerivatives,
     (fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
      const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues),
     ((void)vr, (void)nvr, (void)orders, (void)values, (void)nValues),
     "output derivatives are not supported (maxOutputDerivativeOrder = 0)")

/* ---------------------------------------------------------------------------------- */
/* co-simulation                                                                      */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    int rc;
    double t = currentCommunicationPoint;
    INST(instance);
    (void)noSetFMUStatePriorToCurrentPoint;
    rc = twf_do_step(&c->m, currentCommunicationPoint, communicationStepSize);
    twf_last_successful_time(&c->m, &t);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    /* after a rejected input, as fmi2Terminated (tw_fmu.h, twf_wants_to_terminate) */
    if (terminateSimulation)
        *terminateSimulation = twf_wants_to_terminate(&c->m) ? fmi3True : fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = t;
    return st(rc);
}

STUB(fmi3ActivateModelPartition,
     (fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime),
     ((void)clockReference, (void)activationTime),
     "fmi3ActivateModelPartition: Scheduled Execution is not supported")
