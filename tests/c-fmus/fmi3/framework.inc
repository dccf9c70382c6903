/* exocosim test FMUs: generic FMI 3.0 Co-Simulation implementation shared by the models in
 * this folder. A model file defines, before including this file:
 *   MODEL_TOKEN               the instantiationToken of its modelDescription.xml
 *   N_VARS                    number of variables; value reference = index
 *   static const int var_types[N_VARS]   T_FLOAT32 … T_ENUM
 *   static void model_start(ModelInstance *m)
 *   static void model_calculate(ModelInstance *m)
 *   static fmi3Status model_step(ModelInstance *m, double t, double h, bool *terminate)
 *   static void model_exit_init(ModelInstance *m)
 * Every FMI 3.0 function is exported (some importers look them all up); the ones these
 * Co-Simulation models do not support log an error and return fmi3Error.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exo_fmi3.h"

#define EXO_STRLEN 256
#define EXO_BINLEN 64

#include "tags.h"

typedef struct {
    double f; /* Float32, Float64 */
    int64_t i; /* signed integers, enumerations */
    uint64_t u; /* unsigned integers */
    bool b;
    char s[EXO_STRLEN];
    uint8_t bin[EXO_BINLEN];
    size_t binlen;
} ExoValue;

typedef struct {
    double time;
    ExoValue v[N_VARS];
} ExoData;

typedef struct {
    char name[128];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    bool logging;
    bool in_error; /* a call returned fmi3Error (EXO_FAIL_EXIT_INIT) */
    ExoData d;
} ModelInstance;

static void exo_log(ModelInstance *m, fmi3Status status, const char *category,
                    const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!m->log || (!m->logging && status < fmi3Warning)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    m->log(m->env, status, category, buf);
}

static void model_start(ModelInstance *m);
static void model_calculate(ModelInstance *m);
static fmi3Status model_step(ModelInstance *m, double t, double h, bool *terminate);
static void model_exit_init(ModelInstance *m);

static int type_ok(int requested, int actual) {
    return requested == actual || (requested == T_INT64 && actual == T_ENUM);
}

/* The independent variable `time` (every model declares it with this value reference). */
#define EXO_VR_TIME 1000u

static int check_vrs(ModelInstance *m, const char *fn, const fmi3ValueReference vr[],
                     size_t nvr, size_t nValues, int type) {
    size_t i;
    int is_get = strncmp(fn, "fmi3Get", 7) == 0;
    if (nvr != nValues) {
        exo_log(m, fmi3Error, "logStatusError", "%s: nValues %zu != nValueReferences %zu", fn,
                nValues, nvr);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] == EXO_VR_TIME && type == T_FLOAT64 && is_get) continue;
        if (vr[i] >= N_VARS || !type_ok(type, var_types[vr[i]])) {
            exo_log(m, fmi3Error, "logStatusError", "%s: value reference %u has another type",
                    fn, (unsigned)vr[i]);
            return 0;
        }
    }
    return 1;
}

#define EXO_GETSET(T, TAG, FIELD)                                                           \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,   \
                          fmi3##T values[], size_t nValues) {                                \
        ModelInstance *m = (ModelInstance *)instance;                                        \
        size_t i;                                                                            \
        if (!check_vrs(m, "fmi3Get" #T, vr, nvr, nValues, TAG)) return fmi3Error;           \
        model_calculate(m);                                                                  \
        for (i = 0; i < nvr; i++)                                                         \
            values[i] = vr[i] == EXO_VR_TIME ? (fmi3##T)m->d.time : (fmi3##T)m->d.v[vr[i]].FIELD; \
        return fmi3OK;                                                                       \
    }                                                                                        \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,   \
                          const fmi3##T values[], size_t nValues) {                          \
        ModelInstance *m = (ModelInstance *)instance;                                        \
        size_t i;                                                                            \
        if (!check_vrs(m, "fmi3Set" #T, vr, nvr, nValues, TAG)) return fmi3Error;           \
        for (i = 0; i < nvr; i++) m->d.v[vr[i]].FIELD = values[i];                          \
        return fmi3OK;                                                                       \
    }

EXO_GETSET(Float32, T_FLOAT32, f)
EXO_GETSET(Float64, T_FLOAT64, f)
EXO_GETSET(Int8, T_INT8, i)
EXO_GETSET(UInt8, T_UINT8, u)
EXO_GETSET(Int16, T_INT16, i)
EXO_GETSET(UInt16, T_UINT16, u)
EXO_GETSET(Int32, T_INT32, i)
EXO_GETSET(UInt32, T_UINT32, u)
EXO_GETSET(Int64, T_INT64, i)
EXO_GETSET(UInt64, T_UINT64, u)
EXO_GETSET(Boolean, T_BOOLEAN, b)

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nValues) {
    ModelInstance *m = (ModelInstance *)instance;
    size_t i;
    if (!check_vrs(m, "fmi3GetString", vr, nvr, nValues, T_STRING)) return fmi3Error;
    model_calculate(m);
    for (i = 0; i < nvr; i++) values[i] = m->d.v[vr[i]].s;
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues) {
    ModelInstance *m = (ModelInstance *)instance;
    size_t i;
    if (!check_vrs(m, "fmi3SetString", vr, nvr, nValues, T_STRING)) return fmi3Error;
    for (i = 0; i < nvr; i++)
        snprintf(m->d.v[vr[i]].s, EXO_STRLEN, "%s", values[i] ? values[i] : "");
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    ModelInstance *m = (ModelInstance *)instance;
    size_t i;
    if (!check_vrs(m, "fmi3GetBinary", vr, nvr, nValues, T_BINARY)) return fmi3Error;
    model_calculate(m);
    for (i = 0; i < nvr; i++) {
        valueSizes[i] = m->d.v[vr[i]].binlen;
        values[i] = m->d.v[vr[i]].bin;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    ModelInstance *m = (ModelInstance *)instance;
    size_t i;
    if (!check_vrs(m, "fmi3SetBinary", vr, nvr, nValues, T_BINARY)) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (valueSizes[i] > EXO_BINLEN) {
            exo_log(m, fmi3Error, "logStatusError", "fmi3SetBinary: %zu bytes is too long",
                    valueSizes[i]);
            return fmi3Error;
        }
        memcpy(m->d.v[vr[i]].bin, values[i], valueSizes[i]);
        m->d.v[vr[i]].binlen = valueSizes[i];
    }
    return fmi3OK;
}

const char *fmi3GetVersion(void) { return "3.0"; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    ((ModelInstance *)instance)->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    ModelInstance *m;
    (void)visible;
    (void)eventModeUsed;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    m = (ModelInstance *)calloc(1, sizeof(ModelInstance));
    if (!m) return NULL;
    snprintf(m->name, sizeof m->name, "%s", instanceName ? instanceName : "");
    m->env = instanceEnvironment;
    m->log = logMessage;
    m->logging = loggingOn;
    if (!instantiationToken || strcmp(instantiationToken, MODEL_TOKEN) != 0) {
        exo_log(m, fmi3Error, "logStatusError", "wrong instantiationToken %s",
                instantiationToken ? instantiationToken : "(null)");
        free(m);
        return NULL;
    }
    if (resourcePath && resourcePath[0] != '\0' &&
        resourcePath[strlen(resourcePath) - 1] != '/' &&
        resourcePath[strlen(resourcePath) - 1] != '\\') {
        exo_log(m, fmi3Error, "logStatusError", "resourcePath %s has no trailing separator",
                resourcePath);
        free(m);
        return NULL;
    }
    model_start(m);
    exo_log(m, fmi3OK, "logAll", "instantiated %s (%s)", m->name, MODEL_TOKEN);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    ((ModelInstance *)instance)->d.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ModelInstance *m = (ModelInstance *)instance;
    model_calculate(m);
    model_exit_init(m);
#ifdef EXO_FAIL_EXIT_INIT
    /* Built with EXO_FAIL_EXIT_INIT: fails here as an FMU refusing its parameters does. */
    m->in_error = true;
    exo_log(m, fmi3Error, "logStatusError", "fmi3ExitInitializationMode: refused (test build)");
    return fmi3Error;
#else
    return fmi3OK;
#endif
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ModelInstance *m = (ModelInstance *)instance;
    if (m->in_error) {
        /* FMI 3.0: after fmi3Error only getters, FMU-state calls, Reset and FreeInstance. */
        exo_log(m, fmi3Error, "logStatusError", "fmi3Terminate called in the Error state");
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ModelInstance *m = (ModelInstance *)instance;
    m->in_error = false;
    memset(&m->d, 0, sizeof m->d);
    model_start(m);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    ModelInstance *m = (ModelInstance *)instance;
    fmi3Status s;
    bool terminate = false;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = false;
    *earlyReturn = false;
    *terminateSimulation = false;
    *lastSuccessfulTime = m->d.time;
    if (fabs(currentCommunicationPoint - m->d.time) > 1e-9 * (1.0 + fabs(m->d.time))) {
        exo_log(m, fmi3Error, "logStatusError",
                "fmi3DoStep: currentCommunicationPoint %g is not the FMU time %g",
                currentCommunicationPoint, m->d.time);
        return fmi3Error;
    }
    if (communicationStepSize <= 0) {
        exo_log(m, fmi3Error, "logStatusError", "fmi3DoStep: step size %g is not positive",
                communicationStepSize);
        return fmi3Error;
    }
    s = model_step(m, currentCommunicationPoint, communicationStepSize, &terminate);
    *terminateSimulation = terminate;
    *lastSuccessfulTime = m->d.time;
    return s;
}

#define EXO_STATE_MAGIC 0x45584f33u /* "EXO3" */
typedef struct {
    unsigned magic;
    ExoData d;
} ExoState;

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ModelInstance *m = (ModelInstance *)instance;
    ExoState *s = (ExoState *)*FMUState;
    if (!s) {
        s = (ExoState *)calloc(1, sizeof(ExoState));
        if (!s) return fmi3Error;
        *FMUState = s;
    }
    s->magic = EXO_STATE_MAGIC;
    s->d = m->d;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ModelInstance *m = (ModelInstance *)instance;
    const ExoState *s = (const ExoState *)FMUState;
    if (!s || s->magic != EXO_STATE_MAGIC) {
        exo_log(m, fmi3Error, "logStatusError", "fmi3SetFMUState: not a state of this FMU");
        return fmi3Error;
    }
    m->d = s->d;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)instance;
    if (FMUState) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    (void)instance;
    (void)FMUState;
    *size = sizeof(ExoState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ModelInstance *m = (ModelInstance *)instance;
    if (size != sizeof(ExoState) || !FMUState) {
        exo_log(m, fmi3Error, "logStatusError", "fmi3SerializeFMUState: bad size %zu", size);
        return fmi3Error;
    }
    memcpy(serializedState, FMUState, sizeof(ExoState));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    ModelInstance *m = (ModelInstance *)instance;
    ExoState *s;
    ExoState tmp;
    if (size != sizeof(ExoState)) {
        exo_log(m, fmi3Error, "logStatusError", "fmi3DeserializeFMUState: bad size %zu", size);
        return fmi3Error;
    }
    memcpy(&tmp, serializedState, sizeof tmp);
    if (tmp.magic != EXO_STATE_MAGIC) {
        exo_log(m, fmi3Error, "logStatusError", "fmi3DeserializeFMUState: not a state of this FMU");
        return fmi3Error;
    }
    s = (ExoState *)(*FMUState ? *FMUState : calloc(1, sizeof(ExoState)));
    if (!s) return fmi3Error;
    *s = tmp;
    *FMUState = s;
    return fmi3OK;
}

/* ---- not supported by these Co-Simulation models ---- */
static fmi3Status unsupported(fmi3Instance instance, const char *fn) {
    if (instance) exo_log((ModelInstance *)instance, fmi3Error, "logStatusError",
                          "%s is not supported by this FMU", fn);
    return fmi3Error;
}
#define UNUSED(x) (void)(x)

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    UNUSED(instanceName); UNUSED(instantiationToken); UNUSED(resourcePath); UNUSED(visible);
    UNUSED(loggingOn);
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "this FMU has no Model Exchange interface");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    UNUSED(instanceName); UNUSED(instantiationToken); UNUSED(resourcePath); UNUSED(visible);
    UNUSED(loggingOn); UNUSED(clockUpdate); UNUSED(lockPreemption); UNUSED(unlockPreemption);
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "this FMU has no Scheduled Execution interface");
    return NULL;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterEventMode");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(values);
    return unsupported(instance, "fmi3GetClock");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(values);
    return unsupported(instance, "fmi3SetClock");
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    UNUSED(valueReference); UNUSED(nDependencies);
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    UNUSED(dependent); UNUSED(elementIndicesOfDependent); UNUSED(independents);
    UNUSED(elementIndicesOfIndependents); UNUSED(dependencyKinds); UNUSED(nDependencies);
    return unsupported(instance, "fmi3GetVariableDependencies");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    UNUSED(unknowns); UNUSED(nUnknowns); UNUSED(knowns); UNUSED(nKnowns); UNUSED(seed);
    UNUSED(nSeed); UNUSED(sensitivity); UNUSED(nSensitivity);
    return unsupported(instance, "fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    UNUSED(unknowns); UNUSED(nUnknowns); UNUSED(knowns); UNUSED(nKnowns); UNUSED(seed);
    UNUSED(nSeed); UNUSED(sensitivity); UNUSED(nSensitivity);
    return unsupported(instance, "fmi3GetAdjointDerivative");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterConfigurationMode");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3ExitConfigurationMode");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(intervals); UNUSED(qualifiers);
    return unsupported(instance, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(counters); UNUSED(resolutions);
    UNUSED(qualifiers);
    return unsupported(instance, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(shifts);
    return unsupported(instance, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance,
                                const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(counters); UNUSED(resolutions);
    return unsupported(instance, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(intervals);
    return unsupported(instance, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(counters); UNUSED(resolutions);
    return unsupported(instance, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(shifts);
    return unsupported(instance, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance,
                                const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(counters); UNUSED(resolutions);
    return unsupported(instance, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return unsupported(instance, "fmi3EvaluateDiscreteStates");
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    UNUSED(discreteStatesNeedUpdate); UNUSED(terminateSimulation);
    UNUSED(nominalsOfContinuousStatesChanged); UNUSED(valuesOfContinuousStatesChanged);
    UNUSED(nextEventTimeDefined); UNUSED(nextEventTime);
    return unsupported(instance, "fmi3UpdateDiscreteStates");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterContinuousTimeMode");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    UNUSED(noSetFMUStatePriorToCurrentPoint); UNUSED(enterEventMode);
    UNUSED(terminateSimulation);
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    UNUSED(time);
    return unsupported(instance, "fmi3SetTime");
}
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    UNUSED(continuousStates); UNUSED(nContinuousStates);
    return unsupported(instance, "fmi3SetContinuousStates");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    UNUSED(derivatives); UNUSED(nContinuousStates);
    return unsupported(instance, "fmi3GetContinuousStateDerivatives");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    UNUSED(eventIndicators); UNUSED(nEventIndicators);
    return unsupported(instance, "fmi3GetEventIndicators");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    UNUSED(continuousStates); UNUSED(nContinuousStates);
    return unsupported(instance, "fmi3GetContinuousStates");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    UNUSED(nominals); UNUSED(nContinuousStates);
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    UNUSED(nEventIndicators);
    return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    UNUSED(nContinuousStates);
    return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    /* Only reachable with eventModeUsed = true, which these FMUs do not support. */
    return unsupported(instance, "fmi3EnterStepMode");
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    UNUSED(valueReferences); UNUSED(nValueReferences); UNUSED(orders); UNUSED(values);
    UNUSED(nValues);
    return unsupported(instance, "fmi3GetOutputDerivatives");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    UNUSED(clockReference); UNUSED(activationTime);
    return unsupported(instance, "fmi3ActivateModelPartition");
}
