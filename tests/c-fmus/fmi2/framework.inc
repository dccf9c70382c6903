/* exocosim test FMUs: generic FMI 2.0 Co-Simulation implementation shared by the models in
 * this folder. A model file defines, before including this file:
 *   MODEL_GUID                the guid of its modelDescription.xml
 *   N_VARS                    number of variables; value reference = index
 *   static const int var_types[N_VARS]   EXO_REAL / EXO_INTEGER / EXO_BOOLEAN / EXO_STRING
 *   static void model_start(ModelInstance *m)           start values
 *   static void model_calculate(ModelInstance *m)       outputs from inputs (feedthrough)
 *   static fmi2Status model_step(ModelInstance *m, double t, double h)
 *   static void model_exit_init(ModelInstance *m)       called by ExitInitializationMode
 * and optionally EXO_OMIT_STATE_FUNCTIONS to build a binary without the FMU-state API.
 * Every function of the FMI 2.0 Co-Simulation API is exported (some importers look them
 * all up); the ones these models do not support log an error and return fmi2Error.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exo_fmi2.h"

#define EXO_STRLEN 256

typedef struct {
    double r;
    int i; /* Integer, Enumeration and Boolean */
    char s[EXO_STRLEN];
} ExoValue;

typedef struct {
    double time;
    int terminated;
    ExoValue v[N_VARS];
} ExoData;

typedef struct {
    char name[128];
    const fmi2CallbackFunctions *cb; /* kept: the importer must keep it alive */
    int logging;
    int in_init;
    int in_error; /* a call returned fmi2Error (EXO_FAIL_EXIT_INIT) */
    ExoData d;
} ModelInstance;

#define EXO_LOG(m, status, category, ...)                                                   \
    do {                                                                                     \
        if ((m)->cb && (m)->cb->logger && ((m)->logging || (status) >= fmi2Warning))        \
            (m)->cb->logger((m)->cb->componentEnvironment, (m)->name, (status), (category),  \
                            __VA_ARGS__);                                                    \
    } while (0)

enum { EXO_REAL, EXO_INTEGER, EXO_BOOLEAN, EXO_STRING };

static void model_start(ModelInstance *m);
static void model_calculate(ModelInstance *m);
static fmi2Status model_step(ModelInstance *m, double t, double h);
static void model_exit_init(ModelInstance *m);

static int check_vrs(ModelInstance *m, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                     int type) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARS || var_types[vr[i]] != type) {
            EXO_LOG(m, fmi2Error, "logStatusError", "%s: value reference %u has another type",
                    fn, vr[i]);
            return 0;
        }
    }
    return 1;
}

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ((ModelInstance *)c)->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    ModelInstance *m;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                          "logStatusError", "wrong fmuType %d or guid %s", (int)fmuType,
                          fmuGUID ? fmuGUID : "(null)");
        return NULL;
    }
    if (!fmuResourceLocation || strncmp(fmuResourceLocation, "file:", 5) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                          "logStatusError", "fmuResourceLocation is not a file URI: %s",
                          fmuResourceLocation ? fmuResourceLocation : "(null)");
        return NULL;
    }
    m = (ModelInstance *)calloc(1, sizeof(ModelInstance));
    if (!m) return NULL;
    snprintf(m->name, sizeof m->name, "%s", instanceName ? instanceName : "");
    m->cb = functions;
    m->logging = loggingOn;
    model_start(m);
    EXO_LOG(m, fmi2OK, "logAll", "instantiated %s (%s)", m->name, MODEL_GUID);
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    ModelInstance *m = (ModelInstance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    m->d.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((ModelInstance *)c)->in_init = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    m->in_init = 0;
    model_calculate(m);
    model_exit_init(m);
#ifdef EXO_FAIL_EXIT_INIT
    /* Built with EXO_FAIL_EXIT_INIT: fails here as an FMU refusing its parameters does. */
    m->in_error = 1;
    EXO_LOG(m, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: refused (test build)");
    return fmi2Error;
#else
    return fmi2OK;
#endif
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    if (m->in_error) {
        /* FMI 2.0: after fmi2Error only getters, FMU-state calls, Reset and FreeInstance. */
        EXO_LOG(m, fmi2Error, "logStatusError", "fmi2Terminate called in the Error state");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    m->in_error = 0;
    memset(&m->d, 0, sizeof m->d);
    model_start(m);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2GetReal", vr, nvr, EXO_REAL)) return fmi2Error;
    model_calculate(m);
    for (i = 0; i < nvr; i++) value[i] = m->d.v[vr[i]].r;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2GetInteger", vr, nvr, EXO_INTEGER)) return fmi2Error;
    model_calculate(m);
    for (i = 0; i < nvr; i++) value[i] = m->d.v[vr[i]].i;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2GetBoolean", vr, nvr, EXO_BOOLEAN)) return fmi2Error;
    model_calculate(m);
    for (i = 0; i < nvr; i++) value[i] = m->d.v[vr[i]].i;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2GetString", vr, nvr, EXO_STRING)) return fmi2Error;
    model_calculate(m);
    for (i = 0; i < nvr; i++) value[i] = m->d.v[vr[i]].s;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2SetReal", vr, nvr, EXO_REAL)) return fmi2Error;
    for (i = 0; i < nvr; i++) m->d.v[vr[i]].r = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2SetInteger", vr, nvr, EXO_INTEGER)) return fmi2Error;
    for (i = 0; i < nvr; i++) m->d.v[vr[i]].i = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2SetBoolean", vr, nvr, EXO_BOOLEAN)) return fmi2Error;
    for (i = 0; i < nvr; i++) m->d.v[vr[i]].i = value[i] ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ModelInstance *m = (ModelInstance *)c;
    size_t i;
    if (!check_vrs(m, "fmi2SetString", vr, nvr, EXO_STRING)) return fmi2Error;
    for (i = 0; i < nvr; i++) snprintf(m->d.v[vr[i]].s, EXO_STRLEN, "%s", value[i] ? value[i] : "");
    return fmi2OK;
}

#ifndef EXO_OMIT_STATE_FUNCTIONS
#define EXO_STATE_MAGIC 0x45584f32u /* "EXO2" */
typedef struct {
    unsigned magic;
    ExoData d;
} ExoState;

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ModelInstance *m = (ModelInstance *)c;
    ExoState *s = (ExoState *)*FMUstate;
    if (!s) {
        s = (ExoState *)calloc(1, sizeof(ExoState));
        if (!s) return fmi2Error;
        *FMUstate = s;
    }
    s->magic = EXO_STATE_MAGIC;
    s->d = m->d;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    ModelInstance *m = (ModelInstance *)c;
    const ExoState *s = (const ExoState *)FMUstate;
    if (!s || s->magic != EXO_STATE_MAGIC) {
        EXO_LOG(m, fmi2Error, "logStatusError", "fmi2SetFMUstate: not a state of this FMU");
        return fmi2Error;
    }
    m->d = s->d;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)c;
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)c;
    (void)FMUstate;
    *size = sizeof(ExoState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    ModelInstance *m = (ModelInstance *)c;
    if (size != sizeof(ExoState) || !FMUstate) {
        EXO_LOG(m, fmi2Error, "logStatusError", "fmi2SerializeFMUstate: bad size %d",
                (int)size);
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(ExoState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    ModelInstance *m = (ModelInstance *)c;
    ExoState *s;
    if (size != sizeof(ExoState) ||
        ((const ExoState *)(const void *)serializedState)->magic != EXO_STATE_MAGIC) {
        EXO_LOG(m, fmi2Error, "logStatusError", "fmi2DeSerializeFMUstate: not a state of this FMU");
        return fmi2Error;
    }
    s = (ExoState *)(*FMUstate ? *FMUstate : calloc(1, sizeof(ExoState)));
    if (!s) return fmi2Error;
    memcpy(s, serializedState, sizeof(ExoState));
    *FMUstate = s;
    return fmi2OK;
}
#endif

static fmi2Status unsupported(fmi2Component c, const char *fn) {
    ModelInstance *m = (ModelInstance *)c;
    EXO_LOG(m, fmi2Error, "logStatusError", "%s is not supported by this FMU", fn);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    ModelInstance *m = (ModelInstance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (fabs(currentCommunicationPoint - m->d.time) > 1e-9 * (1.0 + fabs(m->d.time))) {
        EXO_LOG(m, fmi2Error, "logStatusError",
                "fmi2DoStep: currentCommunicationPoint %g is not the FMU time %g",
                currentCommunicationPoint, m->d.time);
        return fmi2Error;
    }
    if (communicationStepSize <= 0) {
        EXO_LOG(m, fmi2Error, "logStatusError", "fmi2DoStep: step size %g is not positive",
                communicationStepSize);
        return fmi2Error;
    }
    return model_step(m, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ModelInstance *m = (ModelInstance *)c;
    if (s != fmi2LastSuccessfulTime) return unsupported(c, "fmi2GetRealStatus");
    *value = m->d.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ModelInstance *m = (ModelInstance *)c;
    if (s != fmi2Terminated) return unsupported(c, "fmi2GetBooleanStatus");
    *value = m->d.terminated;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
